//! As-rigid-as-possible shape interpolation (Alexa, Cohen-Or & Levin 2000; paper §2.3).
//!
//! For each triangle the affine map from source to target has linear part A (eq. 1), split by
//! polar decomposition into a rotation and a symmetric stretch, A = R(γ)S (eq. 2). Its ideal
//! path is A(t) = R(tγ)((1−t)I + tS) (eq. 3). The intermediate vertices minimise
//! Σᵢ ‖Aᵢ(t) − Bᵢ(V)‖²_F (eq. 5), Bᵢ(V) being the linear part of the map from the source triangle
//! to the current one (eq. 4). Bᵢ is linear in V, and x and y decouple, so the minimum solves one
//! normal system LV = b(t) (eq. 6) whose matrix L depends only on the source mesh: it is factored
//! once (sparse Cholesky) and every t costs two back-substitutions.
//!
//! Translation is free in eq. 5. One vertex per connected component is pinned to make L
//! definite, and the solution is then translated so that each component's centroid moves
//! linearly from source to target (Baxter, Saint-Pierre, Stoll 2008) — the same minimiser as a
//! centroid constraint, without a dense row in L. Rotation angles γ are made consistent between
//! neighbouring triangles (no 2π jumps), so neighbours turn the same way.

use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use kurbo::{Point, Vec2};
use nalgebra::Matrix2;

/// Why an interpolation cannot be set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArapError {
    #[error("source and target have {0} and {1} vertices")]
    Mismatch(usize, usize),
    #[error("triangle {0} refers to a vertex that does not exist")]
    BadIndex(usize),
    #[error("triangle {0} has no area in the source")]
    Degenerate(usize),
    #[error("triangle {0} is inverted between source and target")]
    Inverted(usize),
    #[error("the normal matrix could not be factored")]
    Singular,
}

/// A source/target mesh pair ready to be evaluated at any t.
pub struct Interpolator {
    source: Vec<Point>,
    target: Vec<Point>,
    tris: Vec<[u32; 3]>,
    /// Per triangle, its weight in eq. 5 (1 unless [`Interpolator::weighted`] says otherwise).
    weights: Vec<f64>,
    /// Per triangle, the gradients g₀, g₁, g₂ of its barycentric basis: B(V) = Σₖ vₖ gₖᵀ.
    grads: Vec<[Vec2; 3]>,
    /// Per triangle, the rotation angle γ (made consistent) and the stretch S.
    angle: Vec<f64>,
    stretch: Vec<Matrix2<f64>>,
    /// Column of each vertex in the reduced system; `None` for pinned or isolated vertices.
    column: Vec<Option<usize>>,
    /// Per component: its vertices.
    components: Vec<Vec<usize>>,
    /// Number of free vertices (columns of the reduced system).
    free: usize,
    /// Cholesky factor of L (eq. 6) over the free vertices, with faer's fill-reducing (AMD)
    /// ordering: the natural order numbers each stroke's ring around its boundary, so
    /// opposite sides of a stroke, which share triangles, sit far apart and fill the factor in.
    chol: Option<faer::sparse::linalg::solvers::Llt<usize, f64>>,
    /// L restricted to (free rows, pinned columns), for the pinned vertices' part of b.
    pinned_coupling: Vec<(usize, usize, f64)>,
}

/// The closest rotation to a 2×2 matrix with positive determinant, as an angle, and the
/// symmetric factor: A = R(θ)S with θ = atan2(c − b, a + d).
pub fn polar(a: &Matrix2<f64>) -> (f64, Matrix2<f64>) {
    let theta = (a[(1, 0)] - a[(0, 1)]).atan2(a[(0, 0)] + a[(1, 1)]);
    let (s, c) = theta.sin_cos();
    let rt = Matrix2::new(c, s, -s, c); // R(θ)ᵀ
    let mut sym = rt * a;
    let off = 0.5 * (sym[(0, 1)] + sym[(1, 0)]);
    sym[(0, 1)] = off;
    sym[(1, 0)] = off;
    (theta, sym)
}

fn rotation(theta: f64) -> Matrix2<f64> {
    let (s, c) = theta.sin_cos();
    Matrix2::new(c, -s, s, c)
}

fn edges(p: &[Point], t: &[u32; 3]) -> Matrix2<f64> {
    let (a, b, c) = (p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]);
    Matrix2::new(b.x - a.x, c.x - a.x, b.y - a.y, c.y - a.y)
}

impl Interpolator {
    /// Prepares the interpolation between two compatible meshes (same triangles, vertices in
    /// correspondence). Fails on a triangle that is degenerate in the source or inverted in the
    /// target: the caller should mend the triangulation rather than interpolate through a flip.
    pub fn new(
        source: &[Point],
        target: &[Point],
        tris: &[[u32; 3]],
    ) -> Result<Interpolator, ArapError> {
        Interpolator::weighted(source, target, tris, &vec![1.0; tris.len()])
    }

    /// As [`Interpolator::new`], with each triangle's term of eq. 5 weighted: Σᵢ wᵢ‖Aᵢ(t) −
    /// Bᵢ(V)‖²_F. A heavier triangle keeps closer to its own ideal path Aᵢ(t), whose
    /// determinant is positive at every t, so weighting a triangle that inverts mid-way makes
    /// its neighbours give way instead.
    pub fn weighted(
        source: &[Point],
        target: &[Point],
        tris: &[[u32; 3]],
        weights: &[f64],
    ) -> Result<Interpolator, ArapError> {
        debug_assert_eq!(weights.len(), tris.len());
        let n = source.len();
        if target.len() != n {
            return Err(ArapError::Mismatch(n, target.len()));
        }
        let mut grads = Vec::with_capacity(tris.len());
        let mut angle = Vec::with_capacity(tris.len());
        let mut stretch = Vec::with_capacity(tris.len());
        for (i, t) in tris.iter().enumerate() {
            if t.iter().any(|&v| v as usize >= n) {
                return Err(ArapError::BadIndex(i));
            }
            let e = edges(source, t);
            let det = e.determinant();
            if det.abs() < 1e-12 {
                return Err(ArapError::Degenerate(i));
            }
            let inv = e.try_inverse().ok_or(ArapError::Degenerate(i))?;
            let a = edges(target, t) * inv; // eq. 1
                                            // det A = det F / det E: negative exactly when the triangle flips.
            if a.determinant() <= 0.0 {
                return Err(ArapError::Inverted(i));
            }
            let (theta, s) = polar(&a); // eq. 2
            let g1 = Vec2::new(inv[(0, 0)], inv[(0, 1)]);
            let g2 = Vec2::new(inv[(1, 0)], inv[(1, 1)]);
            grads.push([-(g1 + g2), g1, g2]);
            angle.push(theta);
            stretch.push(s);
        }
        // Consistent angles. Each triangle's rotation is taken as the representative θ + 2πk
        // nearest the mean rotation of its edge-connected part (area-weighted circular mean),
        // so that neighbours agree and no rotation chain can build up a whole turn: walking
        // from triangle to triangle and choosing each angle nearest its neighbour's lets one
        // badly matched triangle pass a 2π offset to every triangle after it, which then spins
        // through a full turn as t goes from 0 to 1. Triangles sharing an edge are neighbours
        // ([`crate::triangulate::neighbours`]).
        let across = crate::triangulate::neighbours(tris);
        let mut seen = vec![false; tris.len()];
        let mut stack = Vec::new();
        let mut part = Vec::new();
        for start in 0..tris.len() {
            if seen[start] {
                continue;
            }
            seen[start] = true;
            stack.push(start);
            part.clear();
            while let Some(i) = stack.pop() {
                part.push(i);
                for &j in &across[i] {
                    let j = j as usize;
                    if !seen[j] {
                        seen[j] = true;
                        stack.push(j);
                    }
                }
            }
            let (mut sx, mut cx) = (0.0, 0.0);
            for &i in &part {
                let w = edges(source, &tris[i]).determinant().abs();
                sx += w * angle[i].sin();
                cx += w * angle[i].cos();
            }
            let mean = sx.atan2(cx);
            let turn = std::f64::consts::TAU;
            for &i in &part {
                angle[i] += turn * ((mean - angle[i]) / turn).round();
            }
        }
        // Connected components over vertices.
        let mut sets = crate::disjoint::DisjointSets::new(n);
        let mut used = vec![false; n];
        for t in tris {
            for &v in t {
                used[v as usize] = true;
            }
            for &v in &t[1..] {
                sets.union(v as usize, t[0] as usize);
            }
        }
        let components = sets.groups(|v| used[v]);
        // Pin the first vertex of each component; number the free ones.
        let mut column = vec![None; n];
        let mut pinned = vec![false; n];
        for c in &components {
            pinned[c[0]] = true;
        }
        let mut free = 0;
        for v in 0..n {
            if used[v] && !pinned[v] {
                column[v] = Some(free);
                free += 1;
            }
        }
        // L = Σᵢ Σₖₗ (gₖ·gₗ) eₖeₗᵀ (eq. 6), split into free×free and free×pinned parts.
        let mut entries = Vec::with_capacity(9 * tris.len());
        let mut coupling = Vec::new();
        for ((t, g), &wt) in tris.iter().zip(&grads).zip(weights) {
            for k in 0..3 {
                let Some(r) = column[t[k] as usize] else {
                    continue;
                };
                for l in 0..3 {
                    let w = wt * g[k].dot(g[l]);
                    match column[t[l] as usize] {
                        // The lower triangle is what the factorisation reads.
                        Some(c) if c <= r => entries.push(Triplet::new(r, c, w)),
                        Some(_) => {}
                        None => coupling.push((r, t[l] as usize, w)),
                    }
                }
            }
        }
        let chol = if free > 0 {
            let l = SparseColMat::<usize, f64>::try_new_from_triplets(free, free, &entries)
                .map_err(|_| ArapError::Singular)?;
            Some(
                l.sp_cholesky(faer::Side::Lower)
                    .map_err(|_| ArapError::Singular)?,
            )
        } else {
            None
        };
        Ok(Interpolator {
            source: source.to_vec(),
            target: target.to_vec(),
            tris: tris.to_vec(),
            weights: weights.to_vec(),
            grads,
            angle,
            stretch,
            column,
            components,
            free,
            chol,
            pinned_coupling: coupling,
        })
    }

    /// The intermediate shape at `t` (0 = source, 1 = target).
    pub fn at(&self, t: f64) -> Vec<Point> {
        self.at_each(&[t]).pop().unwrap_or_default()
    }

    /// The intermediate shapes at each of `ts`, as [`Interpolator::at`] gives them one by one:
    /// their right-hand sides are solved together, in one pass over the factor (the fold check
    /// reads nine of them per glyph).
    pub fn at_each(&self, ts: &[f64]) -> Vec<Vec<Point>> {
        let n = self.source.len();
        // b(t) of eq. 6, one column per coordinate and t, solved in place for the free
        // vertices.
        let mut x = faer::Mat::<f64>::zeros(self.free, 2 * ts.len());
        let ident = Matrix2::identity();
        for (j, &t) in ts.iter().enumerate() {
            let (cx, cy) = (2 * j, 2 * j + 1);
            for (((tri, g), (gamma, s)), &w) in self
                .tris
                .iter()
                .zip(&self.grads)
                .zip(self.angle.iter().zip(&self.stretch))
                .zip(&self.weights)
            {
                let a = rotation(t * gamma) * (ident * (1.0 - t) + s * t) * w; // eq. 3
                for k in 0..3 {
                    if let Some(r) = self.column[tri[k] as usize] {
                        // Row c of A(t) dotted with gₖ.
                        x[(r, cx)] += a[(0, 0)] * g[k].x + a[(0, 1)] * g[k].y;
                        x[(r, cy)] += a[(1, 0)] * g[k].x + a[(1, 1)] * g[k].y;
                    }
                }
            }
            // Pinned vertices sit at their source positions; move their part to the right
            // side.
            for &(r, v, w) in &self.pinned_coupling {
                x[(r, cx)] -= w * self.source[v].x;
                x[(r, cy)] -= w * self.source[v].y;
            }
        }
        if let Some(c) = &self.chol {
            c.solve_in_place(x.as_mut());
        }
        // Vertices in no triangle (not solved for, nor a component's first) move linearly.
        let linear: Vec<usize> = (0..n)
            .filter(|&v| self.column[v].is_none() && !self.components.iter().any(|c| c[0] == v))
            .collect();
        ts.iter()
            .enumerate()
            .map(|(j, &t)| {
                let mut out: Vec<Point> = (0..n)
                    .map(|v| match self.column[v] {
                        Some(r) => Point::new(x[(r, 2 * j)], x[(r, 2 * j + 1)]),
                        None => self.source[v],
                    })
                    .collect();
                // Each component's centroid moves linearly.
                for comp in &self.components {
                    let k = comp.len() as f64;
                    let mean =
                        |p: &[Point]| comp.iter().fold(Vec2::ZERO, |a, &v| a + p[v].to_vec2()) / k;
                    let want = mean(&self.source).lerp(mean(&self.target), t);
                    let shift = want - mean(&out);
                    for &v in comp {
                        out[v] += shift;
                    }
                }
                for &v in &linear {
                    out[v] = self.source[v].lerp(self.target[v], t);
                }
                out
            })
            .collect()
    }
}

/// Indices of the triangles whose orientation in `points` is the opposite of their orientation
/// in `reference`, beyond rounding (a triangle that only becomes flat is not counted; see
/// [`crate::mesh::FLAT`]).
pub fn inverted(reference: &[Point], points: &[Point], tris: &[[u32; 3]]) -> Vec<usize> {
    use crate::mesh::{orientation, Orientation};
    let flipped = |t: &[u32; 3]| [t[0], t[2], t[1]];
    tris.iter()
        .enumerate()
        .filter(|(_, t)| {
            let reversed = orientation(reference, t) == Orientation::Inverted;
            let t = if reversed { flipped(t) } else { **t };
            orientation(points, &t) == Orientation::Inverted
        })
        .map(|(i, _)| i)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::triangulate::triangles_area;

    /// A triangulated grid, w×h cells, 40 units each.
    fn grid(w: usize, h: usize) -> (Vec<Point>, Vec<[u32; 3]>) {
        let mut pts = Vec::new();
        for j in 0..=h {
            for i in 0..=w {
                pts.push(Point::new(i as f64 * 40.0, j as f64 * 40.0));
            }
        }
        let id = |i: usize, j: usize| (j * (w + 1) + i) as u32;
        let mut tris = Vec::new();
        for j in 0..h {
            for i in 0..w {
                tris.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                tris.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        (pts, tris)
    }

    fn warp(p: Point) -> Point {
        // A smooth bend plus a rotation and a shift.
        let q = Point::new(p.x + 15.0 * (p.y / 60.0).sin(), p.y * 1.2 + 0.1 * p.x);
        let (s, c) = 0.7f64.sin_cos();
        Point::new(c * q.x - s * q.y + 100.0, s * q.x + c * q.y - 30.0)
    }

    #[test]
    fn endpoints_are_reproduced() {
        let (src, tris) = grid(6, 4);
        let dst: Vec<Point> = src.iter().map(|p| warp(*p)).collect();
        let arap = Interpolator::new(&src, &dst, &tris).unwrap();
        for (t, want) in [(0.0, &src), (1.0, &dst)] {
            let got = arap.at(t);
            let err = got
                .iter()
                .zip(want.iter())
                .map(|(a, b)| (*a - *b).hypot())
                .fold(0.0, f64::max);
            assert!(err < 1e-9, "t={t}: max error {err}");
        }
    }

    /// Weights scale each triangle's term of eq. 5: equal weights change nothing, the ends are
    /// still reproduced, and a heavy triangle keeps closer to its own ideal path A(t) (eq. 3).
    #[test]
    fn a_heavier_triangle_keeps_closer_to_its_own_path() {
        let (src, tris) = grid(6, 4);
        let mut dst: Vec<Point> = src.iter().map(|p| warp(*p)).collect();
        let heavy = 17;
        // One corner of the heavy triangle pulled aside, so that its ideal path and its
        // neighbours' disagree.
        dst[tris[heavy][1] as usize] += Vec2::new(14.0, -9.0);
        let plain = Interpolator::new(&src, &dst, &tris).unwrap();
        let even = Interpolator::weighted(&src, &dst, &tris, &vec![5.0; tris.len()]).unwrap();
        let gap = |a: &[Point], b: &[Point]| {
            a.iter()
                .zip(b)
                .map(|(p, q)| (*p - *q).hypot())
                .fold(0.0, f64::max)
        };
        assert!(gap(&plain.at(0.4), &even.at(0.4)) < 1e-9);

        let mut weights = vec![1.0; tris.len()];
        weights[heavy] = 1000.0;
        let weighted = Interpolator::weighted(&src, &dst, &tris, &weights).unwrap();
        assert!(gap(&weighted.at(0.0), &src) < 1e-9);
        assert!(gap(&weighted.at(1.0), &dst) < 1e-9);
        // How far the triangle's linear part at t = 0.5 is from its ideal one (Frobenius).
        let t = &tris[heavy];
        let ideal = rotation(0.5 * plain.angle[heavy])
            * (Matrix2::identity() * 0.5 + plain.stretch[heavy] * 0.5);
        let off = |pts: &[Point]| {
            let b = edges(pts, t) * edges(&src, t).try_inverse().unwrap();
            (b - ideal).norm()
        };
        let (before, after) = (off(&plain.at(0.5)), off(&weighted.at(0.5)));
        assert!(
            before > 1e-3,
            "the plain solution is not already ideal there: {before}"
        );
        assert!(after < 0.1 * before, "{after} against {before}");
    }

    #[test]
    fn a_rigid_rotation_keeps_its_area_where_linear_interpolation_shrinks() {
        let (src, tris) = grid(5, 2);
        let (s, c) = 2.4f64.sin_cos(); // 137.5°
        let dst: Vec<Point> = src
            .iter()
            .map(|p| Point::new(c * p.x - s * p.y, s * p.x + c * p.y))
            .collect();
        let arap = Interpolator::new(&src, &dst, &tris).unwrap();
        let mid = arap.at(0.5);
        let area = |p: &[Point]| triangles_area(p, &tris);
        let a0 = area(&src);
        assert!(
            (area(&mid) - a0).abs() / a0 < 1e-9,
            "{} vs {a0}",
            area(&mid)
        );
        let linear: Vec<Point> = src.iter().zip(&dst).map(|(a, b)| a.lerp(*b, 0.5)).collect();
        assert!(
            area(&linear) < 0.2 * a0,
            "linear interpolation keeps {}",
            area(&linear) / a0
        );
        assert!(inverted(&src, &mid, &tris).is_empty());
    }

    #[test]
    fn vertex_order_does_not_matter() {
        let (src, tris) = grid(4, 3);
        let dst: Vec<Point> = src.iter().map(|p| warp(*p)).collect();
        let n = src.len();
        // Reverse the vertex numbering.
        let perm: Vec<usize> = (0..n).rev().collect();
        let src2: Vec<Point> = perm.iter().map(|&v| src[v]).collect();
        let dst2: Vec<Point> = perm.iter().map(|&v| dst[v]).collect();
        let inv: Vec<u32> = {
            let mut inv = vec![0u32; n];
            for (new, &old) in perm.iter().enumerate() {
                inv[old] = new as u32;
            }
            inv
        };
        let tris2: Vec<[u32; 3]> = tris
            .iter()
            .map(|t| [inv[t[0] as usize], inv[t[1] as usize], inv[t[2] as usize]])
            .collect();
        let a = Interpolator::new(&src, &dst, &tris).unwrap().at(0.37);
        let b = Interpolator::new(&src2, &dst2, &tris2).unwrap().at(0.37);
        for (new, &old) in perm.iter().enumerate() {
            assert!((a[old] - b[new]).hypot() < 1e-9);
        }
    }

    #[test]
    fn an_inverted_triangle_is_refused() {
        let (src, tris) = grid(2, 1);
        let mut dst = src.clone();
        dst[4] = Point::new(40.0, -30.0); // fold the top middle vertex below the bottom row
        assert!(matches!(
            Interpolator::new(&src, &dst, &tris),
            Err(ArapError::Inverted(_))
        ));
        assert!(!inverted(&src, &dst, &tris).is_empty());
    }

    /// Shapes solved together are the shapes solved one by one, to the bit, on a small mesh
    /// and on one the size of a glyph's.
    #[test]
    fn shapes_solved_together_are_those_solved_one_by_one() {
        for (w, h) in [(4, 3), (40, 30)] {
            let (src, tris) = grid(w, h);
            let dst: Vec<Point> = src.iter().map(|p| warp(*p)).collect();
            let arap = Interpolator::new(&src, &dst, &tris).unwrap();
            let ts = [0.0, 0.1, 0.35, 0.5, 0.9, 1.0];
            let together = arap.at_each(&ts);
            assert_eq!(together.len(), ts.len());
            for (t, got) in ts.iter().zip(&together) {
                assert_eq!(got, &arap.at(*t), "{w}x{h} at t = {t}");
            }
            assert_ne!(together[1], together[2]);
        }
    }

    #[test]
    fn separate_pieces_each_keep_their_centroid_path() {
        let (a, ta) = grid(2, 1);
        let mut src = a.clone();
        let mut tris = ta.clone();
        let off = src.len() as u32;
        src.extend(a.iter().map(|p| Point::new(p.x + 500.0, p.y)));
        tris.extend(ta.iter().map(|t| [t[0] + off, t[1] + off, t[2] + off]));
        let dst: Vec<Point> = src.iter().map(|p| warp(*p)).collect();
        let arap = Interpolator::new(&src, &dst, &tris).unwrap();
        let got = arap.at(1.0);
        let err = got
            .iter()
            .zip(&dst)
            .map(|(a, b)| (*a - *b).hypot())
            .fold(0.0, f64::max);
        assert!(err < 1e-9, "{err}");
    }
}
