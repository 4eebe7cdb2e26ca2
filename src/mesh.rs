//! Mesh (paper §2.3, fig. 6): isomorphic triangulations of a source and a target shape whose
//! vertices correspond one to one.
//!
//! For a hanzi the mesh is the template's: each stroke polygon's triangulation and the
//! connection triangles that join the strokes, applied to both fonts' stroke polygons (which
//! have the template's vertex counts, so the two meshes are isomorphic by construction). A
//! triangle may still come out inverted or flat in one font — a stroke registered with a fold,
//! a connection triangle spanning strokes that moved apart differently. Interpolating through a
//! flip folds the morph over itself, so every such stroke is given a triangulation valid in
//! both shapes ([`compatible_triangulation`]): the constrained Delaunay triangulation of the
//! source polygon or of the target polygon when it is valid in the other, else ear clipping
//! that only cuts ears convex and empty in both. A connection triangle that is invalid is left
//! out (the strokes stay joined by the others). What was found and mended is counted in
//! [`MeshReport`]. For a stroke that folds over between the ends, the morph also tries
//! [`fattest_triangulation`] (the triangulation whose thinnest triangle is fattest in every
//! shape), through [`compatible_triangulations`].

use crate::geometry::{signed_area, Polygon};
use crate::template::Template;
use crate::triangulate::{triangle_area, triangulate_polygon_rounded};
use kurbo::Point;

/// A triangle whose area is at most this share of its longest edge squared is flat: its
/// corners are collinear up to rounding (samples along a straight side of a glyph). A flat
/// triangle is not a fold; it simply has no shape of its own to keep.
pub const FLAT: f64 = 1e-6;

/// How a triangle lies in one shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Orientation {
    /// Counter-clockwise with area.
    Positive,
    /// No area to speak of ([`FLAT`]).
    Flat,
    /// Clockwise: the mesh folds over here.
    Inverted,
}

/// How triangle `t` lies in the shape whose vertices are `p`.
pub fn orientation(p: &[Point], t: &[u32; 3]) -> Orientation {
    let (a, b, c) = (p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]);
    let area = triangle_area(a, b, c);
    let l2 = (b - a).hypot2().max((c - b).hypot2()).max((a - c).hypot2());
    if area > FLAT * l2 {
        Orientation::Positive
    } else if area >= -FLAT * l2 {
        Orientation::Flat
    } else {
        Orientation::Inverted
    }
}

/// What the mesh check found in one glyph.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct MeshReport {
    /// Triangles of the template mesh that were inverted in the source or the target.
    pub inverted: usize,
    /// Strokes (or contours) given a new triangulation valid in both shapes.
    pub retriangulated: usize,
    /// Rings (strokes or contours) for which no triangulation valid in both shapes was found —
    /// a polygon that crosses itself in one font, or two shapes too different for any
    /// triangulation without added points. They keep the triangles that are valid in both.
    pub unmended: usize,
    /// Triangles those rings lack (of the n − 2 a full triangulation has).
    pub left_out: usize,
    /// Connection triangles left out because they were inverted.
    pub dropped_links: usize,
    /// Triangles left out of the interpolation because they have no area in the source or the
    /// target (their corners lie on one straight side); not folds.
    pub flat: usize,
}

impl MeshReport {
    /// Adds another report's counts.
    pub fn add(&mut self, o: &MeshReport) {
        self.inverted += o.inverted;
        self.retriangulated += o.retriangulated;
        self.unmended += o.unmended;
        self.left_out += o.left_out;
        self.dropped_links += o.dropped_links;
        self.flat += o.flat;
    }
}

/// Two compatible meshes: corresponding vertices, one triangle list.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    pub source: Vec<Point>,
    pub target: Vec<Point>,
    pub tris: Vec<[u32; 3]>,
    /// The boundary rings: vertex ranges `rings[i]..rings[i + 1]` of `source`/`target`, each a
    /// closed polygon (a stroke, or a contour of a generic morph).
    pub rings: Vec<usize>,
    pub report: MeshReport,
}

impl Mesh {
    /// The rings of a shape whose vertices are `points` (source, target or intermediate).
    pub fn polygons(&self, points: &[Point]) -> Vec<Polygon> {
        self.rings
            .windows(2)
            .map(|w| points[w[0]..w[1]].to_vec())
            .collect()
    }

    /// Appends one ring pair with its own triangulation (indices local to the ring), checking
    /// it and mending it as the module describes.
    pub fn push_ring(&mut self, a: &[Point], b: &[Point], tris: Option<&[[u32; 3]]>) {
        debug_assert_eq!(a.len(), b.len());
        let base = self.source.len() as u32;
        if self.rings.is_empty() {
            self.rings.push(0);
        }
        self.source.extend_from_slice(a);
        self.target.extend_from_slice(b);
        self.rings.push(self.source.len());
        let bad = |t: &[[u32; 3]]| t.iter().filter(|t| !valid_in(a, b, t)).count();
        let given_bad = tris.map(bad);
        self.report.inverted += given_bad.unwrap_or(0);
        let local: Vec<[u32; 3]> = match (tris, given_bad) {
            (Some(t), Some(0)) => t.to_vec(),
            _ => match compatible(a, b) {
                Ok(fixed) => {
                    if tris.is_some() {
                        self.report.retriangulated += 1;
                    }
                    fixed
                }
                Err(own) => {
                    // No triangulation fits both: keep the valid triangles of the candidate
                    // (the given one, or either polygon's own) with the fewest invalid ones,
                    // so that nothing flips.
                    self.report.unmended += 1;
                    let best = tris
                        .map(|t| t.to_vec())
                        .into_iter()
                        .chain(own)
                        .min_by_key(|c| bad(c))
                        .unwrap_or_default();
                    let kept: Vec<[u32; 3]> =
                        best.into_iter().filter(|t| valid_in(a, b, t)).collect();
                    self.report.left_out += a.len().saturating_sub(2).saturating_sub(kept.len());
                    kept
                }
            },
        };
        for t in &local {
            self.push_triangle([base + t[0], base + t[1], base + t[2]]);
        }
    }
    /// Adds a triangle known not to be inverted in either shape: to the mesh if it has area in
    /// both, else it is only counted (a triangle flat in the source has no shape to keep, one
    /// flat in the target must vanish, which no rigid motion does).
    fn push_triangle(&mut self, t: [u32; 3]) {
        if orientation(&self.source, &t) == Orientation::Positive
            && orientation(&self.target, &t) == Orientation::Positive
        {
            self.tris.push(t);
        } else {
            self.report.flat += 1;
        }
    }

    /// Appends triangles on existing vertices (global indices), keeping the valid ones.
    pub fn push_links(&mut self, links: impl IntoIterator<Item = [u32; 3]>) {
        for t in links {
            if t.iter().all(|&v| (v as usize) < self.source.len())
                && valid_in(&self.source, &self.target, &t)
            {
                self.push_triangle(t);
            } else {
                self.report.inverted += 1;
                self.report.dropped_links += 1;
            }
        }
    }
}

/// Whether triangle `t` is inverted in neither `a` nor `b`.
fn valid_in(a: &[Point], b: &[Point], t: &[u32; 3]) -> bool {
    orientation(a, t) != Orientation::Inverted && orientation(b, t) != Orientation::Inverted
}

/// The template's mesh applied to a glyph's strokes in two fonts, without the connection
/// triangles ([`linked`] adds them): each stroke's triangulation, mended where invalid.
///
/// `source[i]` and `target[i]` must have the vertex count of template stroke `i`. Without
/// links the strokes stay separate pieces (each then moves with its own centroid). A glyph
/// whose linked mesh folds over is tried with its strokes apart, and both meshes share these
/// rings, which are most of a mesh's work.
pub fn stroke_rings(template: &Template, source: &[Polygon], target: &[Polygon]) -> Mesh {
    let mut mesh = Mesh::default();
    let mut local: Vec<[u32; 3]> = Vec::new();
    for (s, st) in template.strokes.iter().enumerate() {
        local.clear();
        local.extend(
            st.triangles
                .iter()
                .map(|t| [t[0] as u32, t[1] as u32, t[2] as u32]),
        );
        mesh.push_ring(&source[s], &target[s], Some(&local));
    }
    mesh
}

/// The stroke rings of [`stroke_rings`] with the template's connection triangles that join
/// the strokes (those invalid in either font dropped).
pub fn linked(mut mesh: Mesh, template: &Template) -> Mesh {
    let off = template.vertex_offsets();
    let g = |v: crate::template::VertexRef| (off[v.stroke as usize] + v.index as usize) as u32;
    mesh.push_links(
        template
            .connections
            .iter()
            .map(|c| [g(c[0]), g(c[1]), g(c[2])]),
    );
    mesh
}

/// A triangulation of the polygon pair `a`, `b` (same vertex count, vertices in
/// correspondence, no new points) none of whose triangles is inverted in either (flat ones
/// are allowed), or `None` when none was found. Tries the constrained Delaunay triangulation of each polygon,
/// then ear clipping in both at once. Clockwise pairs are handled by reversing the numbering.
pub fn compatible_triangulation(a: &[Point], b: &[Point]) -> Option<Vec<[u32; 3]>> {
    compatible(a, b).ok()
}

/// Every triangulation of the polygon pair `a`, `b` valid in both, without repeats: the
/// choices a glyph has when the one in use folds over between the ends. First the one whose
/// thinnest triangle is fattest in both shapes ([`fattest_triangulation`]), then the ones
/// [`compatible_triangulation`] would consider (each polygon's own constrained Delaunay
/// triangulation, then ear clipping in both at once).
pub fn compatible_triangulations(a: &[Point], b: &[Point]) -> Vec<Vec<[u32; 3]>> {
    let n = a.len();
    if n < 3 || b.len() != n {
        return Vec::new();
    }
    let (sa, sb) = (signed_area(a), signed_area(b));
    if sa * sb <= 0.0 {
        return Vec::new();
    }
    let mut out: Vec<Vec<[u32; 3]>> = Vec::new();
    let own = [a, b]
        .into_iter()
        .filter_map(|p| triangulate_polygon_rounded(p).ok());
    // Fattest in both ends, and in both ends and their average: a triangle that is thin or
    // inverted halfway is the one an interpolation flips.
    let mid: Vec<Point> = a.iter().zip(b).map(|(p, q)| p.midpoint(*q)).collect();
    let fattest = [
        fattest_triangulation(&[a, b], sa < 0.0),
        fattest_triangulation(&[a, b, &mid], sa < 0.0),
    ];
    for tris in fattest
        .into_iter()
        .flatten()
        .chain(own)
        .chain(ear_clip_both(a, b, sa < 0.0))
    {
        if tris.iter().all(|t| valid_in(a, b, t)) && !out.contains(&tris) {
            out.push(tris);
        }
    }
    out
}

/// [`crate::triangulate::fatness`] of triangle `t` in `p`.
fn fatness(p: &[Point], t: [usize; 3]) -> f64 {
    crate::triangulate::fatness(t.map(|k| p[k]))
}

/// Whether the chord from vertex `i` to vertex `j` of the simple polygon `p` runs inside it:
/// it meets no edge other than at its own ends, and its midpoint is inside.
fn chord_inside(p: &[Point], i: usize, j: usize) -> bool {
    let (a, b) = (p[i], p[j]);
    let at_ends = |e: usize, f: usize| e == i || e == j || f == i || f == j;
    !crate::simple::segment_meets_ring(a, b, p, at_ends)
        && crate::triangulate::winding(&[p], a.midpoint(b)) != 0
}

/// The triangulation of corresponding polygons `shapes` (same vertex count, no new points)
/// whose thinnest triangle, measured in whichever shape it is thinnest, is as fat as it can be
/// (ties: the largest sum of fatness), using only chords inside every polygon; `None` when no
/// triangulation is valid in all. `reversed` for clockwise polygons (the triangles returned are
/// counter-clockwise either way, as [`valid_in`] wants them).
///
/// Dynamic programming over the polygon's chords, O(n³) — used only for rings that fold over.
/// A triangle that is a sliver in either shape (three nearly collinear points along a straight
/// stroke side) has an ill-determined rotation in the as-rigid-as-possible fit and flips at
/// the slightest disagreement of its neighbours; the template's own triangulation, made for the
/// Kaiti shape, often has such triangles once the stroke's sides are straight.
pub fn fattest_triangulation(shapes: &[&[Point]], reversed: bool) -> Option<Vec<[u32; 3]>> {
    let n = shapes.first()?.len();
    if n < 3 || shapes.iter().any(|p| p.len() != n) || n > 400 {
        return None;
    }
    let id = |k: usize| if reversed { n - 1 - k } else { k };
    let ps: Vec<Vec<Point>> = shapes
        .iter()
        .map(|p| (0..n).map(|k| p[id(k)]).collect())
        .collect();
    // Chords usable in every shape (boundary edges always are).
    let mut ok = vec![false; n * n];
    for i in 0..n {
        for j in i + 1..n {
            ok[i * n + j] =
                j == i + 1 || (i == 0 && j == n - 1) || ps.iter().all(|p| chord_inside(p, i, j));
        }
    }
    // best[i][j]: (thinnest, sum) over the sub-polygon i..=j; choice[i][j]: its apex.
    let mut best = vec![(f64::NEG_INFINITY, 0.0); n * n];
    let mut choice = vec![usize::MAX; n * n];
    for i in 0..n - 1 {
        best[i * n + i + 1] = (f64::INFINITY, 0.0);
    }
    for len in 2..n {
        for i in 0..n - len {
            let j = i + len;
            if !ok[i * n + j] {
                continue;
            }
            for k in i + 1..j {
                let (l, r) = (best[i * n + k], best[k * n + j]);
                if l.0 == f64::NEG_INFINITY || r.0 == f64::NEG_INFINITY {
                    continue;
                }
                // The candidate's thinnest triangle is no fatter than the two sides' thinnest:
                // where one of those is thinner than the best so far, the apex cannot win, and
                // its triangle's fatness is not needed.
                if l.0.min(r.0) < best[i * n + j].0 {
                    continue;
                }
                let q = ps
                    .iter()
                    .map(|p| fatness(p, [i, k, j]))
                    .fold(f64::INFINITY, f64::min);
                if q <= 0.0 {
                    continue;
                }
                let cand = (q.min(l.0).min(r.0), q + l.1 + r.1);
                let cur = best[i * n + j];
                if cand.0 > cur.0 || (cand.0 == cur.0 && cand.1 > cur.1) {
                    best[i * n + j] = cand;
                    choice[i * n + j] = k;
                }
            }
        }
    }
    if choice[n - 1] == usize::MAX {
        return None;
    }
    let mut tris = Vec::with_capacity(n - 2);
    let mut stack = vec![(0, n - 1)];
    while let Some((i, j)) = stack.pop() {
        if j <= i + 1 {
            continue;
        }
        let k = choice[i * n + j];
        tris.push([id(i), id(k), id(j)].map(|v| v as u32));
        stack.push((i, k));
        stack.push((k, j));
    }
    Some(tris)
}

/// [`compatible_triangulation`], or on failure the polygons' own triangulations that were
/// tried (for the caller to salvage the valid part of).
fn compatible(a: &[Point], b: &[Point]) -> Result<Vec<[u32; 3]>, Vec<Vec<[u32; 3]>>> {
    let n = a.len();
    if n < 3 || b.len() != n {
        return Err(Vec::new());
    }
    let (sa, sb) = (signed_area(a), signed_area(b));
    // Mirror images: then no triangulation can fit both.
    let mirrored = sa * sb <= 0.0;
    // Each polygon's own triangulation in turn; the second is made only if the first does
    // not fit both.
    let mut own = Vec::new();
    for p in [a, b] {
        if let Ok(tris) = triangulate_polygon_rounded(p) {
            if !mirrored && tris.iter().all(|t| valid_in(a, b, t)) {
                return Ok(tris);
            }
            own.push(tris);
        }
    }
    if mirrored {
        return Err(own);
    }
    ear_clip_both(a, b, sa < 0.0).ok_or(own)
}

/// A candidate ear of [`ear_clip_both`] in one shape, and the test of whether a vertex lies
/// in it: on the left of (or on) each of its sides.
struct Ear {
    corners: [Point; 3],
    /// The corners' bounding box, (x0, y0, x1, y1), for an ear that is not flat
    /// ([`Orientation::Positive`]): no vertex outside the box is in it, and most vertices of
    /// a ring are outside. `None` for a flat ear: its side tests are zero, give or take
    /// rounding, along the whole line through it and not only between its corners, so a
    /// vertex farther along a straight side blocks it. That is kept, because letting flat
    /// ears be cut more often (bounding them by the box too) made more glyphs fold over:
    /// SungtiL → FandolHei 62 → 75 of 7445.
    bounds: Option<(f64, f64, f64, f64)>,
}

impl Ear {
    fn new(corners: [Point; 3]) -> Ear {
        let positive = orientation(&corners, &[0, 1, 2]) == Orientation::Positive;
        let bounds = positive.then(|| crate::geometry::bbox(&corners));
        Ear { corners, bounds }
    }

    fn holds(&self, q: Point) -> bool {
        if let Some((x0, y0, x1, y1)) = self.bounds {
            if q.x < x0 || q.x > x1 || q.y < y0 || q.y > y1 {
                return false;
            }
        }
        left_of_every_side(self.corners, q)
    }
}

/// Whether `q` is on the left of (or on) each side of the triangle `corners`, taken in order.
fn left_of_every_side([x, y, z]: [Point; 3], q: Point) -> bool {
    triangle_area(x, y, q) >= 0.0 && triangle_area(y, z, q) >= 0.0 && triangle_area(z, x, q) >= 0.0
}

/// Ear clipping of two polygons at once: an ear is cut only where it is convex and contains
/// no other remaining vertex in both. `reversed` walks clockwise polygons backwards.
fn ear_clip_both(a: &[Point], b: &[Point], reversed: bool) -> Option<Vec<[u32; 3]>> {
    let n = a.len();
    let mut ring: Vec<u32> = (0..n as u32).collect();
    if reversed {
        ring.reverse();
    }
    let mut tris = Vec::with_capacity(n - 2);
    let ear = |p: &[Point], t: [u32; 3]| Ear::new(t.map(|k| p[k as usize]));
    // Why each candidate ear (by its middle vertex) was last passed over, with its corners
    // then: inverted in a shape (which holds while the ear is the same), or a vertex inside it
    // (which blocks it while that vertex stays). Such an ear is passed over again without its
    // tests, instead of being searched after every cut elsewhere; the cuts are those that
    // searching every ear every time makes.
    let mut passed: Vec<Option<([u32; 3], Option<u32>)>> = vec![None; n];
    let mut in_ring = vec![true; n];
    let mut start = 0;
    while ring.len() > 3 {
        let m = ring.len();
        let mut cut = None;
        for k in 0..m {
            let i = (start + k) % m;
            let t = [ring[(i + m - 1) % m], ring[i], ring[(i + 1) % m]];
            let mid = t[1] as usize;
            match passed[mid] {
                Some((e, None)) if e == t => continue,
                Some((e, Some(v))) if e == t && in_ring[v as usize] => continue,
                _ => {}
            }
            if !valid_in(a, b, &t) {
                passed[mid] = Some((t, None));
                continue;
            }
            let (ea, eb) = (ear(a, t), ear(b, t));
            let blocker = ring.iter().find(|&&v| {
                (ea.holds(a[v as usize]) || eb.holds(b[v as usize])) && !t.contains(&v)
            });
            match blocker {
                Some(&v) => passed[mid] = Some((t, Some(v))),
                None => {
                    cut = Some((i, t));
                    break;
                }
            }
        }
        let (i, t) = cut?;
        tris.push(t);
        in_ring[ring.remove(i) as usize] = false;
        start = i % ring.len();
    }
    let t = [ring[0], ring[1], ring[2]];
    valid_in(a, b, &t).then(|| {
        tris.push(t);
        tris
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pts(v: &[(f64, f64)]) -> Vec<Point> {
        v.iter().map(|&(x, y)| Point::new(x, y)).collect()
    }

    #[test]
    fn the_alternatives_are_distinct_valid_triangulations_and_none_for_a_mirror() {
        // An L in two poses: the source's and the target's own triangulations differ.
        let a = pts(&[
            (0.0, 0.0),
            (100.0, 0.0),
            (100.0, 20.0),
            (20.0, 20.0),
            (20.0, 100.0),
            (0.0, 100.0),
        ]);
        let b = pts(&[
            (0.0, 0.0),
            (120.0, 10.0),
            (118.0, 32.0),
            (25.0, 25.0),
            (30.0, 90.0),
            (5.0, 95.0),
        ]);
        let alts = compatible_triangulations(&a, &b);
        assert!(!alts.is_empty());
        for (k, t) in alts.iter().enumerate() {
            assert_eq!(t.len(), a.len() - 2);
            assert!(all_valid(&a, &b, t));
            assert!(!alts[..k].contains(t), "a repeat");
        }
        let mirror: Vec<Point> = a.iter().map(|p| Point::new(-p.x, p.y)).collect();
        assert!(compatible_triangulations(&a, &mirror).is_empty());
    }

    /// A bar whose sides carry several vertices, bent in one shape and straight in the other:
    /// the fattest triangulation has no triangle of three vertices of one side (a sliver in the
    /// straight shape) and is valid in both.
    #[test]
    fn the_fattest_triangulation_avoids_slivers_in_both_shapes() {
        let side = |y: f64, bend: f64| -> Vec<(f64, f64)> {
            (0..=8)
                .map(|k| {
                    let x = k as f64 * 25.0;
                    (x, y + bend * (x / 200.0 * std::f64::consts::PI).sin())
                })
                .collect()
        };
        let ring = |bend: f64| {
            let mut v = side(0.0, bend);
            v.extend(side(30.0, bend).into_iter().rev());
            pts(&v)
        };
        let (bent, straight) = (ring(40.0), ring(0.3));
        let tris = fattest_triangulation(&[&bent, &straight], false).expect("a triangulation");
        assert_eq!(tris.len(), bent.len() - 2);
        assert!(all_valid(&bent, &straight, &tris));
        let thinnest = |tris: &[[u32; 3]], p: &[Point]| {
            tris.iter()
                .map(|t| fatness(p, t.map(|v| v as usize)))
                .fold(f64::INFINITY, f64::min)
        };
        for p in [&bent, &straight] {
            assert!(thinnest(&tris, p) > 0.05, "{}", thinnest(&tris, p));
        }
        // A fan from one corner has slivers along the far side.
        let fan: Vec<[u32; 3]> = (1..bent.len() as u32 - 1).map(|k| [0, k, k + 1]).collect();
        assert!(thinnest(&fan, &straight) < 0.01);
        // Clockwise numbering gives the same triangles, counter-clockwise.
        let (rb, rs): (Vec<Point>, Vec<Point>) = (
            bent.iter().rev().copied().collect(),
            straight.iter().rev().copied().collect(),
        );
        let rev = fattest_triangulation(&[&rb, &rs], true).unwrap();
        assert!(all_valid(&rb, &rs, &rev));
        assert!((thinnest(&rev, &rs) - thinnest(&tris, &straight)).abs() < 1e-12);
    }

    /// An ear's bounding box only answers sooner: on random triangles and points (many of
    /// them on the corners' lines), `holds` is the plain three-sided test, flat ears included.
    #[test]
    fn an_ears_box_changes_no_answer() {
        let mut next = crate::geometry::numbers(11);
        let mut grid = || (next() % 9) as f64;
        for _ in 0..20000 {
            let corners = [(); 3].map(|_| Point::new(grid(), grid()));
            let q = Point::new(grid(), grid());
            let plain = left_of_every_side(corners, q);
            assert_eq!(Ear::new(corners).holds(q), plain, "{corners:?} {q:?}");
        }
    }

    /// Ear clipping that searches every candidate ear afresh after each cut, as
    /// [`ear_clip_both`] is specified.
    fn ear_clip_searching_all(a: &[Point], b: &[Point], reversed: bool) -> Option<Vec<[u32; 3]>> {
        let n = a.len();
        let mut ring: Vec<u32> = (0..n as u32).collect();
        if reversed {
            ring.reverse();
        }
        let mut tris = Vec::new();
        let ear = |p: &[Point], t: [u32; 3]| Ear::new(t.map(|k| p[k as usize]));
        let mut start = 0;
        while ring.len() > 3 {
            let m = ring.len();
            let (i, t) = (0..m).find_map(|k| {
                let i = (start + k) % m;
                let t = [ring[(i + m - 1) % m], ring[i], ring[(i + 1) % m]];
                let (ea, eb) = (ear(a, t), ear(b, t));
                let blocked = ring.iter().any(|&v| {
                    !t.contains(&v) && (ea.holds(a[v as usize]) || eb.holds(b[v as usize]))
                });
                (valid_in(a, b, &t) && !blocked).then_some((i, t))
            })?;
            tris.push(t);
            ring.remove(i);
            start = i % ring.len();
        }
        let t = [ring[0], ring[1], ring[2]];
        valid_in(a, b, &t).then(|| {
            tris.push(t);
            tris
        })
    }

    /// Passing over the ears found inverted or blocked before cuts what searching them all
    /// again cuts: on star-shaped rings and their jittered, sheared copies (many ears blocked,
    /// some inverted in one shape), clockwise and counter-clockwise.
    #[test]
    fn ear_clipping_cuts_what_a_full_search_cuts() {
        let mut next = crate::geometry::numbers(5);
        let mut rand = || next() as f64 / (1u64 << 31) as f64;
        let (mut found, mut none) = (0, 0);
        for _ in 0..300 {
            let n = 6 + (rand() * 40.0) as usize;
            let spiky = rand();
            let a: Vec<Point> = (0..n)
                .map(|k| {
                    let ang = k as f64 / n as f64 * std::f64::consts::TAU;
                    let r = 50.0 * (1.0 - spiky * 0.8 * rand());
                    Point::new(r * ang.cos(), r * ang.sin())
                })
                .collect();
            let shear = rand() - 0.5;
            let b: Vec<Point> = a
                .iter()
                .map(|p| Point::new(p.x + shear * p.y + 6.0 * rand(), p.y + 6.0 * rand()))
                .collect();
            for (a, b, reversed) in [(a.clone(), b.clone(), false), {
                let (mut a, mut b) = (a.clone(), b.clone());
                a.reverse();
                b.reverse();
                (a, b, true)
            }] {
                let fast = ear_clip_both(&a, &b, reversed);
                assert_eq!(fast, ear_clip_searching_all(&a, &b, reversed));
                match fast {
                    Some(_) => found += 1,
                    None => none += 1,
                }
            }
        }
        assert!(found > 100 && none > 10, "{found} clipped, {none} not");
    }

    fn all_valid(a: &[Point], b: &[Point], tris: &[[u32; 3]]) -> bool {
        tris.iter().all(|t| valid_in(a, b, t))
    }

    #[test]
    fn a_triangulation_valid_in_both_is_found_where_each_ones_own_is_not() {
        // An L whose inner corner moves across the diagonal: the Delaunay triangulations of
        // the two shapes differ, and one must be chosen that fits both.
        let a = pts(&[
            (0.0, 0.0),
            (40.0, 0.0),
            (40.0, 10.0),
            (10.0, 10.0),
            (10.0, 40.0),
            (0.0, 40.0),
        ]);
        let b = pts(&[
            (0.0, 0.0),
            (40.0, 0.0),
            (40.0, 30.0),
            (30.0, 30.0),
            (30.0, 40.0),
            (0.0, 40.0),
        ]);
        let tris = compatible_triangulation(&a, &b).expect("a compatible triangulation exists");
        assert_eq!(tris.len(), a.len() - 2);
        assert!(all_valid(&a, &b, &tris));
        let area = crate::triangulate::triangles_area(&a, &tris);
        assert!((area - signed_area(&a)).abs() < 1e-9);
    }

    #[test]
    fn a_mirrored_pair_has_no_compatible_triangulation() {
        let a = pts(&[(0.0, 0.0), (10.0, 0.0), (0.0, 10.0)]);
        let b: Vec<Point> = a.iter().map(|p| Point::new(-p.x, p.y)).collect();
        assert_eq!(compatible_triangulation(&a, &b), None);
    }

    #[test]
    fn inverted_template_triangles_are_found_and_mended() {
        // A square triangulated along one diagonal; in the target the square is pushed into a
        // dart, so that diagonal leaves the shape and its triangles flip.
        let a = pts(&[(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)]);
        let b = pts(&[(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (8.0, 2.0)]);
        let tris = [[0, 1, 2], [0, 2, 3]];
        let mut mesh = Mesh::default();
        mesh.push_ring(&a, &b, Some(&tris));
        assert_eq!(mesh.report.inverted, 1);
        assert_eq!(mesh.report.retriangulated, 1);
        assert_eq!(mesh.report.unmended, 0);
        assert!(all_valid(&mesh.source, &mesh.target, &mesh.tris));
        assert_eq!(mesh.tris.len(), 2);
    }

    #[test]
    fn invalid_links_are_dropped_and_counted() {
        let a = pts(&[(0.0, 0.0), (10.0, 0.0), (0.0, 10.0)]);
        let mut mesh = Mesh::default();
        mesh.push_ring(&a, &a, None);
        let c: Vec<Point> = a.iter().map(|p| Point::new(p.x + 20.0, p.y)).collect();
        mesh.push_ring(&c, &c, None);
        mesh.push_links([[1, 3, 2], [1, 2, 3]]);
        assert_eq!(mesh.tris.len(), 3);
        assert_eq!(mesh.report.dropped_links, 1);
        assert_eq!(mesh.polygons(&mesh.source).len(), 2);
    }
}
