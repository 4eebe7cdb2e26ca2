//! Constrained Delaunay triangulation (spade) of polygons given as rings of points: the
//! triangles that lie inside (non-zero winding), with their corners as indices into the rings'
//! concatenated points, counter-clockwise. No points are added, so every vertex of the mesh is a
//! point whose position is known in both fonts of a morph.

use kurbo::Point;
use spade::handles::FixedVertexHandle;
use spade::{ConstrainedDelaunayTriangulation, HasPosition, Point2, Triangulation};

/// Why a triangulation failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TriangulateError {
    #[error("a point is not finite or out of range")]
    BadPoint,
    #[error("two points coincide")]
    Duplicate,
    #[error("polygon edges cross")]
    Crossing,
}

struct Vertex {
    pos: Point2<f64>,
    index: u32,
}

impl HasPosition for Vertex {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.pos
    }
}

/// Winding number of closed rings around `p`.
pub fn winding<R: AsRef<[Point]>>(rings: &[R], p: Point) -> i32 {
    rings
        .iter()
        .map(|ring| {
            let ring = ring.as_ref();
            let n = ring.len();
            (0..n)
                .map(|i| crossing(ring[i], ring[(i + 1) % n], p))
                .sum::<i32>()
        })
        .sum()
}

/// What the edge a → b adds to the winding number around `p`: ±1 where it crosses the
/// horizontal ray from `p` to the right (upwards +1), the lower end counted, the upper not.
fn crossing(a: Point, b: Point, p: Point) -> i32 {
    let cross = (b.x - a.x) * (p.y - a.y) - (p.x - a.x) * (b.y - a.y);
    if a.y <= p.y {
        (b.y > p.y && cross > 0.0) as i32
    } else {
        -((b.y <= p.y && cross < 0.0) as i32)
    }
}

/// Closed rings with their edges sorted into horizontal bands, for many winding-number queries
/// against the same rings (a glyph's outline, asked about every stroke vertex): a query reads
/// only the edges whose y-range meets its band, the only ones [`winding`] counts, so it gives
/// the same number.
pub struct Banded {
    y0: f64,
    height: f64,
    bands: Vec<Vec<(Point, Point)>>,
}

impl Banded {
    /// The rings' edges in bands `height` units tall.
    pub fn new(rings: &[&[Point]], height: f64) -> Banded {
        let (mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in rings.iter().flat_map(|r| r.iter()) {
            (y0, y1) = (y0.min(p.y), y1.max(p.y));
        }
        // `min` and `max` pass over NaN, so the two are numbers: infinite only with no points.
        if y0 > y1 {
            return Banded {
                y0: 0.0,
                height,
                bands: Vec::new(),
            };
        }
        let count = (((y1 - y0) / height) as usize + 1).min(4096);
        let band = |y: f64| (((y - y0) / height) as usize).min(count - 1);
        let mut bands = vec![Vec::new(); count];
        for ring in rings {
            let n = ring.len();
            for i in 0..n {
                let (a, b) = (ring[i], ring[(i + 1) % n]);
                for edges in &mut bands[band(a.y.min(b.y))..=band(a.y.max(b.y))] {
                    edges.push((a, b));
                }
            }
        }
        Banded { y0, height, bands }
    }

    /// Winding number of the rings around `p`, as [`winding`] gives it.
    pub fn winding(&self, p: Point) -> i32 {
        let k = (p.y - self.y0) / self.height;
        if k.is_nan() || k < 0.0 || self.bands.is_empty() {
            return 0;
        }
        let band = &self.bands[(k as usize).min(self.bands.len() - 1)];
        band.iter().map(|&(a, b)| crossing(a, b, p)).sum()
    }
}

/// Triangulates the region enclosed by `rings`. Edges of the rings are constraints; the rings
/// must be simple, must not cross or touch each other, and must not be nested with the same
/// orientation (then parity and the non-zero rule agree, and parity is what is used).
pub fn triangulate_rings(rings: &[&[Point]]) -> Result<Vec<[u32; 3]>, TriangulateError> {
    let mut vertices = Vec::new();
    let mut edges = Vec::new();
    let mut base = 0usize;
    for ring in rings {
        let n = ring.len();
        for (i, p) in ring.iter().enumerate() {
            if !(p.x.is_finite() && p.y.is_finite()) || p.x.abs() > 1e7 || p.y.abs() > 1e7 {
                return Err(TriangulateError::BadPoint);
            }
            vertices.push(Vertex {
                pos: Point2::new(p.x, p.y),
                index: (base + i) as u32,
            });
            edges.push([base + i, base + (i + 1) % n]);
        }
        base += n;
    }
    let count = vertices.len();
    let mut crossing = false;
    let cdt: ConstrainedDelaunayTriangulation<Vertex> =
        ConstrainedDelaunayTriangulation::try_bulk_load_cdt(vertices, edges, |_| crossing = true)
            .map_err(|_| TriangulateError::BadPoint)?;
    if crossing {
        return Err(TriangulateError::Crossing);
    }
    if cdt.num_vertices() != count {
        return Err(TriangulateError::Duplicate);
    }
    let index = |h: FixedVertexHandle| cdt.vertex(h).data().index;
    // Inside or outside, by parity: a flood fill from the outer face that flips at every
    // constraint edge (the rings are simple and do not overlap, so parity is the non-zero rule).
    let faces = cdt.num_all_faces();
    let mut inside: Vec<Option<bool>> = vec![None; faces];
    let outer = cdt.outer_face();
    inside[outer.fix().index()] = Some(false);
    let mut stack = vec![outer.fix()];
    while let Some(f) = stack.pop() {
        let here = inside[f.index()].unwrap_or(false);
        let face = cdt.face(f);
        // Edges seen from this face (hull edges in whichever direction has this face on its
        // side); an inner face's three without allocating, since there are thousands.
        let (three, hull);
        let edges = if let Some(inner) = face.as_inner() {
            three = inner.adjacent_edges();
            &three[..]
        } else {
            hull = cdt
                .convex_hull()
                .map(|e| if e.face().fix() == f { e } else { e.rev() })
                .collect::<Vec<_>>();
            &hull[..]
        };
        for &e in edges {
            let other = e.rev().face().fix();
            if inside[other.index()].is_none() {
                let flip = cdt.is_constraint_edge(e.as_undirected().fix());
                inside[other.index()] = Some(here ^ flip);
                stack.push(other);
            }
        }
    }
    let mut tris = Vec::new();
    for face in cdt.inner_faces() {
        if inside[face.fix().index()] == Some(true) {
            let [a, b, c] = face.vertices();
            // spade's faces are counter-clockwise.
            tris.push([index(a.fix()), index(b.fix()), index(c.fix())]);
        }
    }
    Ok(tris)
}

/// Triangulates one simple polygon.
pub fn triangulate_polygon(poly: &[Point]) -> Result<Vec<[u32; 3]>, TriangulateError> {
    triangulate_rings(&[poly])
}

/// Signed area of triangle `abc` (positive when counter-clockwise).
pub fn triangle_area(a: Point, b: Point, c: Point) -> f64 {
    0.5 * ((b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y))
}

/// Shape quality of a triangle: twice its signed area over its longest edge squared (√3/2 for
/// an equilateral triangle, 0 for a flat or degenerate one, negative if inverted).
pub fn fatness([a, b, c]: [Point; 3]) -> f64 {
    let longest = (b - a).hypot2().max((c - b).hypot2()).max((a - c).hypot2());
    if longest <= 0.0 {
        return 0.0;
    }
    2.0 * triangle_area(a, b, c) / longest
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::signed_area;

    /// The banded rings give the winding number the plain count gives, at random points and at
    /// points level with vertices and band edges (where the half-open rule decides), inside,
    /// outside, in a hole, where rings overlap and beyond the rings' height.
    #[test]
    fn banded_winding_is_the_plain_winding() {
        let region = crate::geometry::test_region();
        let star: Vec<Point> = (0..10)
            .map(|k| {
                let (r, a) = (if k % 2 == 0 { 40.0 } else { 15.0 }, k as f64 * 0.6283);
                Point::new(200.0 + r * a.cos(), 50.0 + r * a.sin())
            })
            .collect();
        // The region's square (with its hole and bar), the star, and the square once more.
        let mut rings: Vec<&[Point]> = region.iter().map(|r| r.as_slice()).collect();
        rings.extend([star.as_slice(), region[0].as_slice()]);
        let banded = Banded::new(&rings, 8.0);
        let mut next = crate::geometry::numbers(11);
        let mut rand = |lo: f64, hi: f64| lo + next() as f64 / (1u64 << 31) as f64 * (hi - lo);
        let mut probes: Vec<Point> = (0..2000)
            .map(|_| Point::new(rand(-20.0, 260.0), rand(-20.0, 120.0)))
            .collect();
        for y in [
            0.0, 8.0, 30.0, 60.0, 90.0, 50.0, star[3].y, -0.5, 95.0, 200.0,
        ] {
            probes.extend([10.0, 50.0, 100.0, 200.0, 230.0].map(|x| Point::new(x, y)));
        }
        let mut counts = std::collections::BTreeMap::new();
        for p in probes {
            let w = winding(&rings, p);
            assert_eq!(banded.winding(p), w, "at {p:?}");
            *counts.entry(w).or_insert(0) += 1;
        }
        assert!(counts.len() >= 3, "windings seen: {counts:?}");
    }

    #[test]
    fn l_shape_is_covered_exactly() {
        let poly: Vec<Point> = [
            (0.0, 0.0),
            (4.0, 0.0),
            (4.0, 1.0),
            (1.0, 1.0),
            (1.0, 3.0),
            (0.0, 3.0),
        ]
        .iter()
        .map(|&(x, y)| Point::new(x, y))
        .collect();
        let tris = triangulate_polygon(&poly).unwrap();
        assert_eq!(tris.len(), poly.len() - 2);
        let area: f64 = tris
            .iter()
            .map(|t| {
                triangle_area(
                    poly[t[0] as usize],
                    poly[t[1] as usize],
                    poly[t[2] as usize],
                )
            })
            .sum();
        assert!((area - signed_area(&poly)).abs() < 1e-12);
        assert!(tris.iter().all(|t| triangle_area(
            poly[t[0] as usize],
            poly[t[1] as usize],
            poly[t[2] as usize]
        ) > 0.0));
    }

    #[test]
    fn holes_are_left_out() {
        let outer: Vec<Point> = [(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)]
            .iter()
            .map(|&(x, y)| Point::new(x, y))
            .collect();
        let hole: Vec<Point> = [(1.0, 1.0), (1.0, 3.0), (3.0, 3.0), (3.0, 1.0)]
            .iter()
            .map(|&(x, y)| Point::new(x, y))
            .collect();
        let tris = triangulate_rings(&[&outer, &hole]).unwrap();
        let pts: Vec<Point> = outer.iter().chain(&hole).copied().collect();
        let area: f64 = tris
            .iter()
            .map(|t| triangle_area(pts[t[0] as usize], pts[t[1] as usize], pts[t[2] as usize]))
            .sum();
        assert!((area - 12.0).abs() < 1e-12);
    }

    #[test]
    fn crossing_edges_are_an_error() {
        let bow: Vec<Point> = [(0.0, 0.0), (2.0, 2.0), (2.0, 0.0), (0.0, 2.0)]
            .iter()
            .map(|&(x, y)| Point::new(x, y))
            .collect();
        assert_eq!(triangulate_polygon(&bow), Err(TriangulateError::Crossing));
    }
}
