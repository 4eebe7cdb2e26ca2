//! Constrained Delaunay triangulation (spade) of polygons given as rings of points: the
//! triangles that lie inside (non-zero winding), with their corners as indices into the rings'
//! concatenated points, counter-clockwise. No points are added, so every vertex of the mesh is a
//! point whose position is known in both fonts of a morph.

use crate::geometry::{net_area, signed_area, Polygon};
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
    #[error("the rings do not nest as a region's contours do")]
    Nesting,
    #[error("polygon edges run along each other")]
    Overlap,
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
    // Where two constraints lie along each other (a ring of three points on a line, as
    // rounding leaves a speck; a ring doubling back on itself), spade keeps one edge for both
    // and the fill flips once where it should flip twice, so that it counts counters and the
    // space round the rings as inside. Their area tells: the triangles must cover what the
    // rings enclose.
    let pts: Vec<Point> = rings.iter().flat_map(|r| r.iter().copied()).collect();
    let (covered, enclosed) = (triangles_area(&pts, &tris), net_area(rings).abs());
    if (covered - enclosed).abs() > 1e-6 * enclosed.max(1.0) {
        return Err(TriangulateError::Overlap);
    }
    Ok(tris)
}

/// [`triangulate_rings`] for rings whose points lie on a grid of `1 / scale` units, as the
/// skeleton's resampled outline does: the same triangles where the constrained Delaunay
/// triangulation is unique (where four points share a circle, either diagonal is Delaunay and
/// the two may choose differently), made by i_triangle on the grid's integers, several times
/// faster than spade. The rings must be simple and apart ([`crate::simple::rings_simple`],
/// checked here), outer rings counter-clockwise and holes clockwise, each hole in a filled part
/// and each outer ring outside one (a union's contours, checked here before i_triangle's
/// unchecked sweep sees them: it reads out of bounds on rings that do not nest); the result is
/// checked against both, so a ring the other way gives an error, never a wrong mesh or a crash.
///
/// Measured on the first 1500 GB2312 hanzi of AR PL SungtiL GB (1.73 M points): 1.53 s with
/// spade, 0.39–0.48 s here; every triangulation of both is Delaunay (no edge that is not a
/// constraint has a point inside its triangles' circles, exact integer test), and 69 glyphs'
/// differ in the diagonals of cocircular points (WenQuanYi Micro Hei: 875, with its many
/// exact rectangles).
pub fn triangulate_on_grid(
    rings: &[&[Point]],
    scale: f64,
) -> Result<Vec<[u32; 3]>, TriangulateError> {
    use i_triangle::i_overlay::i_float::int::point::IntPoint;
    use i_triangle::int::unchecked::IntUncheckedTriangulatable;
    // Within i_overlay's range for i32 (±2³⁰) with room to spare; the skeleton's points are
    // a thousand units or so from the origin, 64 to the unit.
    const LIMIT: f64 = (1u32 << 28) as f64;
    let mut index = rustc_hash::FxHashMap::default();
    let mut contours: Vec<Vec<IntPoint<i32>>> = Vec::with_capacity(rings.len());
    // Twice the rings' signed area, exact in integers (a product of two coordinates within
    // the limit fits an i64, their sums are kept in i128), and the number of triangles a
    // triangulation of them without added points has: n − 2 for each outer ring, n + 2 for
    // each hole.
    let (mut enclosed, mut expected) = (0i128, 0i64);
    let mut clockwise = Vec::with_capacity(rings.len());
    for ring in rings {
        let mut c = Vec::with_capacity(ring.len());
        for p in ring.iter() {
            let (x, y) = (p.x * scale, p.y * scale);
            if !(x.abs() <= LIMIT && y.abs() <= LIMIT) || x != x.round() || y != y.round() {
                return Err(TriangulateError::BadPoint);
            }
            let q = IntPoint::new(x as i32, y as i32);
            if index.insert((q.x, q.y), index.len() as u32).is_some() {
                return Err(TriangulateError::Duplicate);
            }
            c.push(q);
        }
        let n = c.len();
        let area: i128 = (0..n)
            .map(|i| {
                let (p, q) = (c[i], c[(i + 1) % n]);
                (p.x as i64 * q.y as i64 - q.x as i64 * p.y as i64) as i128
            })
            .sum();
        enclosed += area;
        expected += n as i64 + if area > 0 { -2 } else { 2 };
        clockwise.push(area < 0);
        contours.push(c);
    }
    if !crate::simple::rings_simple(rings) {
        return Err(TriangulateError::Crossing);
    }
    if !nested(rings, &clockwise) {
        return Err(TriangulateError::Nesting);
    }
    // One shape of every ring: the sweep fills by the rings' orientation, so which outer ring
    // a hole lies in need not be known.
    let raw = vec![contours]
        .uncheck_triangulate()
        .into_delaunay()
        .into_raw();
    let points = raw.points();
    let corners: Vec<u32> = raw.triangle_indices();
    let mut tris = Vec::with_capacity(corners.len() / 3);
    // Every triangle counter-clockwise, together the rings' area, and as many as expected.
    let twice = |a: IntPoint<i32>, b: IntPoint<i32>, c: IntPoint<i32>| {
        ((b.x as i64 - a.x as i64) * (c.y as i64 - a.y as i64)
            - (c.x as i64 - a.x as i64) * (b.y as i64 - a.y as i64)) as i128
    };
    let mut covered = 0i128;
    for t in corners.chunks_exact(3) {
        let [a, b, c] = [0, 1, 2].map(|k| points[t[k] as usize]);
        let area = twice(a, b, c);
        if area <= 0 {
            return Err(TriangulateError::Crossing);
        }
        covered += area;
        let at = |p: IntPoint<i32>| index.get(&(p.x, p.y)).copied();
        match (at(a), at(b), at(c)) {
            (Some(a), Some(b), Some(c)) => tris.push([a, b, c]),
            _ => return Err(TriangulateError::Crossing),
        }
    }
    if covered != enclosed || tris.len() as i64 != expected {
        return Err(TriangulateError::Crossing);
    }
    Ok(tris)
}

/// Whether simple rings that neither cross nor touch nest as a region's contours do, as
/// i_triangle's unchecked sweep assumes (it reads out of bounds where they do not: a speck of
/// FandolKai's 棉, resampled to three points and rounded to the grid, turned clockwise outside
/// every other ring and crashed it): every hole (`clockwise`) inside a filled part, every
/// outer ring outside one. Apart, a ring lies wholly inside or outside each other one, so
/// the others' winding number ([`winding`]) at one of its points decides; only the rings whose
/// boxes hold that point are counted. On the grid the products [`winding`] forms are exact for
/// rings within 2²⁶ grid units of each other (a glyph's are within 2¹⁷).
fn nested(rings: &[&[Point]], clockwise: &[bool]) -> bool {
    let boxes: Vec<_> = rings
        .iter()
        .map(|r| crate::geometry::bbox(r.iter()))
        .collect();
    rings.iter().enumerate().all(|(k, ring)| {
        let p = ring[0];
        let others: i32 = (0..rings.len())
            .filter(|&j| j != k && crate::geometry::box_holds(boxes[j], p))
            .map(|j| winding(&[rings[j]], p))
            .sum();
        others == i32::from(clockwise[k])
    })
}

/// Triangulates one simple polygon.
pub fn triangulate_polygon(poly: &[Point]) -> Result<Vec<[u32; 3]>, TriangulateError> {
    triangulate_rings(&[poly])
}

/// `p` rounded to the nearest point of a grid of `1 / scale` units.
pub fn on_grid(p: Point, scale: f64) -> Point {
    Point::new((p.x * scale).round() / scale, (p.y * scale).round() / scale)
}

/// [`triangulate_rings`] made on the rings' points rounded to a grid of `1 / scale` units
/// ([`triangulate_on_grid`]): the triangles of the rounded rings, numbered as their points,
/// counter-clockwise. Rings whose areas sum below zero (a clockwise polygon) are read
/// backwards and their corners numbered back. Where rounding makes two points one or the
/// rings cross, or the grid cannot take them (rings that touch, where spade splits the
/// constraint; a slit flattened to a line, which the grid would fill with flat triangles),
/// spade triangulates the rings as they are. Points already on the grid stay where they are.
pub fn triangulate_rings_rounded(
    rings: &[&[Point]],
    scale: f64,
) -> Result<Vec<[u32; 3]>, TriangulateError> {
    let mut snapped: Vec<Polygon> = rings
        .iter()
        .map(|r| r.iter().map(|&p| on_grid(p, scale)).collect())
        .collect();
    let backwards = snapped.iter().map(|r| signed_area(r)).sum::<f64>() < 0.0;
    if backwards {
        snapped.iter_mut().for_each(|r| r.reverse());
    }
    let refs: Vec<&[Point]> = snapped.iter().map(|r| r.as_slice()).collect();
    let Ok(mut tris) = triangulate_on_grid(&refs, scale) else {
        return triangulate_rings(rings);
    };
    if backwards {
        // Point i of a reversed ring of n points starting at s is point s + n − 1 − i of the
        // ring as given; renumbering moves no point, so the triangles stay counter-clockwise.
        let mut back = Vec::with_capacity(refs.iter().map(|r| r.len()).sum());
        for r in &refs {
            let (s, n) = (back.len() as u32, r.len() as u32);
            back.extend((0..n).map(|i| s + n - 1 - i));
        }
        for t in &mut tris {
            *t = t.map(|v| back[v as usize]);
        }
    }
    Ok(tris)
}

/// [`triangulate_rings_rounded`] of one polygon at 1/1024 of a unit, for the mesh, which
/// triangulates every stroke of every glyph of both fonts. A triangle of the rounded polygon
/// may be flat or turned in the polygon itself, where three points are within a thousandth
/// of a unit of a line; the mesh tests every triangle it uses in both fonts' shapes.
pub fn triangulate_polygon_rounded(poly: &[Point]) -> Result<Vec<[u32; 3]>, TriangulateError> {
    triangulate_rings_rounded(&[poly], 1024.0)
}

/// Signed area of triangle `abc` (positive when counter-clockwise).
pub fn triangle_area(a: Point, b: Point, c: Point) -> f64 {
    0.5 * ((b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y))
}

/// The summed signed area of the triangles `tris` over the points `pts`.
pub fn triangles_area(pts: &[Point], tris: &[[u32; 3]]) -> f64 {
    tris.iter()
        .map(|t| triangle_area(pts[t[0] as usize], pts[t[1] as usize], pts[t[2] as usize]))
        .sum()
}

/// Per triangle, the triangles that share one of its edges (found by sorting (edge, triangle)
/// pairs), in the order of those edges' sorted corners.
pub fn neighbours(tris: &[[u32; 3]]) -> Vec<Vec<u32>> {
    let mut edge_tris: Vec<((u32, u32), u32)> = Vec::with_capacity(3 * tris.len());
    for (i, t) in tris.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            edge_tris.push(((a.min(b), a.max(b)), i as u32));
        }
    }
    edge_tris.sort_unstable();
    let mut across: Vec<Vec<u32>> = vec![Vec::new(); tris.len()];
    for run in edge_tris.chunk_by(|x, y| x.0 == y.0) {
        for &(_, i) in run {
            for &(_, j) in run {
                if i != j {
                    across[i as usize].push(j);
                }
            }
        }
    }
    across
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
    use crate::geometry::rect;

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
        let area = triangles_area(&poly, &tris);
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
        let area = triangles_area(&pts, &tris);
        assert!((area - 12.0).abs() < 1e-12);
    }

    /// Wavy rings on the 1/64 grid: an outer ring round (cx, cy) with a hole in it, and an
    /// island in the hole, their radii varied at random so that no four points share a circle.
    fn wavy_rings(next: &mut impl FnMut() -> u64, cx: f64, cy: f64) -> Vec<Polygon> {
        let mut ring = |r: f64, n: usize, ccw: bool| -> Polygon {
            let mut p: Polygon = (0..n)
                .map(|k| {
                    let a = k as f64 / n as f64 * std::f64::consts::TAU;
                    let r = r * (1.0 + 0.06 * (next() % 1000) as f64 / 1000.0);
                    on_grid(Point::new(cx + r * a.cos(), cy + r * a.sin()), 64.0)
                })
                .collect();
            if !ccw {
                p.reverse();
            }
            p
        };
        vec![
            ring(100.0, 90, true),
            ring(60.0, 50, false),
            ring(25.0, 20, true),
        ]
    }

    fn sorted(tris: &[[u32; 3]]) -> Vec<[u32; 3]> {
        let mut t: Vec<[u32; 3]> = tris
            .iter()
            .map(|t| {
                // Rotated to start at the lowest corner, which keeps the orientation.
                let k = (0..3).min_by_key(|&k| t[k]).unwrap();
                [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
            })
            .collect();
        t.sort_unstable();
        t
    }

    /// Where the constrained Delaunay triangulation is unique, the grid's triangulation is
    /// spade's, triangle for triangle and each counter-clockwise: on shapes of two outer rings
    /// (one with a hole holding an island) and on the test region.
    #[test]
    fn grid_triangulation_is_spades() {
        let mut next = crate::geometry::numbers(5);
        for _ in 0..40 {
            let mut rings = wavy_rings(&mut next, 0.0, 0.0);
            rings.extend(wavy_rings(&mut next, 300.0, 40.0));
            let refs: Vec<&[Point]> = rings.iter().map(|r| r.as_slice()).collect();
            let grid = triangulate_on_grid(&refs, 64.0).unwrap();
            assert_eq!(sorted(&grid), sorted(&triangulate_rings(&refs).unwrap()));
        }
        let region = crate::geometry::test_region();
        let refs: Vec<&[Point]> = region.iter().map(|r| r.as_slice()).collect();
        let grid = triangulate_on_grid(&refs, 64.0).unwrap();
        // The region's rectangles have cocircular corners: the count and the area are the
        // same, whichever diagonals are chosen.
        let pts: Vec<Point> = region.iter().flatten().copied().collect();
        let area = |t: &[u32; 3]| {
            triangle_area(pts[t[0] as usize], pts[t[1] as usize], pts[t[2] as usize])
        };
        assert_eq!(grid.len(), triangulate_rings(&refs).unwrap().len());
        assert!(grid.iter().all(|t| area(t) > 0.0));
        assert_eq!(
            grid.iter().map(area).sum::<f64>(),
            100.0 * 90.0 - 40.0 * 30.0 + 20.0 * 40.0
        );
    }

    /// What the grid's triangulation cannot take is an error, not a mesh: a point off the
    /// grid, a repeated point, rings that cross or touch, a hole the wrong way round.
    #[test]
    fn grid_triangulation_refuses_what_it_cannot_take() {
        let mut next = crate::geometry::numbers(9);
        let rings = wavy_rings(&mut next, 0.0, 0.0);
        let with = |f: &dyn Fn(&mut Vec<Polygon>)| {
            let mut r = rings.clone();
            f(&mut r);
            let refs: Vec<&[Point]> = r.iter().map(|r| r.as_slice()).collect();
            triangulate_on_grid(&refs, 64.0)
        };
        assert!(with(&|_| ()).is_ok());
        assert_eq!(
            with(&|r| r[0][3].x += 1.0 / 128.0),
            Err(TriangulateError::BadPoint)
        );
        assert_eq!(
            with(&|r| r[2][5] = r[1][7]),
            Err(TriangulateError::Duplicate)
        );
        // The island pushed out through the hole's edge, and the hole turned the wrong way.
        assert_eq!(
            with(&|r| r[2][0].x += 50.0),
            Err(TriangulateError::Crossing)
        );
        assert_eq!(with(&|r| r[1].reverse()), Err(TriangulateError::Nesting));
        // A speck turned clockwise outside every ring, as rounding a three-point ring can make
        // it (FandolKai's 棉): the sweep read out of bounds on it and crashed the process.
        let (x, y, _, _) = crate::geometry::bbox(&rings[0]);
        let speck = |r: &mut Vec<Polygon>| {
            r.push(vec![
                Point::new(x - 10.0, y - 10.0),
                Point::new(x - 10.0 - 15.0 / 64.0, y - 10.0 + 5.0 / 64.0),
                Point::new(x - 10.0 - 14.0 / 64.0, y - 10.0 + 5.0 / 64.0),
            ])
        };
        assert_eq!(with(&speck), Err(TriangulateError::Nesting));
        // A hole without its island still nests; an island without its hole lies in a filled
        // part, and does not.
        assert!(with(&|r| drop(r.remove(2))).is_ok());
        assert_eq!(with(&|r| drop(r.remove(1))), Err(TriangulateError::Nesting));
    }

    /// A ring whose edges lie along each other (three points on a line, as rounding leaves a
    /// speck) is refused, not filled by a parity that it breaks (FandolKai's 厨, with such a
    /// ring beside its strokes, came out with counters and the space round it inside).
    #[test]
    fn spade_refuses_rings_whose_edges_lie_along_each_other() {
        let mut next = crate::geometry::numbers(9);
        let rings = wavy_rings(&mut next, 0.0, 0.0);
        let enclosed = net_area(&rings);
        // What the triangles cover; `None` where they are refused.
        let covered = |r: &[Polygon]| {
            let refs: Vec<&[Point]> = r.iter().map(|r| r.as_slice()).collect();
            let pts: Vec<Point> = r.iter().flatten().copied().collect();
            match triangulate_rings(&refs) {
                Ok(tris) => Some(triangles_area(&pts, &tris)),
                Err(e) => {
                    assert_eq!(e, TriangulateError::Overlap);
                    None
                }
            }
        };
        let whole = covered(&rings).unwrap();
        assert!((whole - enclosed).abs() < 1e-6 * enclosed);
        // A flat ring of three points on a line at places across the rings (outside, in the
        // filled part, in the hole, on the island): where it is taken, the triangles cover
        // what the rings enclose, and somewhere it breaks the fill and is refused.
        let mut refused = 0;
        for y in [-104.53, -99.0, -80.0, -61.0, -40.0, -26.0, 0.0] {
            let mut r = rings.clone();
            r.push(vec![
                Point::new(3.0, y),
                Point::new(3.0 - 0.09375, y),
                Point::new(3.0 - 0.078125, y),
            ]);
            match covered(&r) {
                Some(area) => assert!((area - enclosed).abs() < 1e-6 * enclosed, "at y {y}"),
                None => refused += 1,
            }
        }
        assert!(refused > 0);
    }

    /// The mesh's rounded triangulation is spade's for polygons off the grid, run either way
    /// round; where rounding would merge two points, it is spade's on the polygon as it is.
    #[test]
    fn rounded_triangulation_is_spades_either_way_round() {
        let mut next = crate::geometry::numbers(3);
        let mut rand = || next() as f64 / (1u64 << 31) as f64;
        for k in 0..60 {
            let n = 8 + k % 40;
            let mut poly: Polygon = (0..n)
                .map(|i| {
                    let a = i as f64 / n as f64 * std::f64::consts::TAU;
                    let r = 50.0 + 30.0 * rand();
                    Point::new(r * a.cos() + rand() * 1e-3, 0.4 * r * a.sin())
                })
                .collect();
            if k % 2 == 1 {
                poly.reverse();
            }
            let rounded = triangulate_polygon_rounded(&poly).unwrap();
            assert_eq!(
                sorted(&rounded),
                sorted(&triangulate_polygon(&poly).unwrap())
            );
        }
        let mut close = rect(0.0, 0.0, 40.0, 10.0);
        close.insert(1, Point::new(1e-5, 0.0));
        let snapped: Polygon = close.iter().map(|&p| on_grid(p, 1024.0)).collect();
        assert_eq!(
            triangulate_on_grid(&[&snapped], 1024.0),
            Err(TriangulateError::Duplicate)
        );
        assert_eq!(
            sorted(&triangulate_polygon_rounded(&close).unwrap()),
            sorted(&triangulate_polygon(&close).unwrap())
        );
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
