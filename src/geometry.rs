//! Plane geometry shared by every stage: polygons from curves, signed areas, and exact
//! (polygon-boolean, never raster) areas, unions and intersection-over-union.
//!
//! Conventions: y up; a counter-clockwise polygon has positive signed area. Fill is non-zero, as
//! in TrueType and CFF, so overlapping contours of one orientation add up rather than cancel.

use i_overlay::core::fill_rule::FillRule;
use i_overlay::core::overlay_rule::OverlayRule;
use i_overlay::float::simplify::SimplifyShape;
use i_overlay::float::single::SingleFloatOverlay;
use kurbo::{BezPath, PathEl, Point};

/// A closed polygon; the last point is not a repeat of the first.
pub type Polygon = Vec<Point>;

/// Flattens a path into closed polygons within `tolerance` (kurbo's flattening), dropping
/// repeated closing points and contours with fewer than three distinct points.
///
/// kurbo 0.13's flattening can emit NaN points for a nearly straight cubic at a fine tolerance
/// (FandolFang has two such curves at 0.01 units), and a NaN would make every later measure
/// fail. A path where that happens is flattened again with its curves cut evenly instead
/// ([`flatten_evenly`]); every other path is kurbo's, point for point.
pub fn flatten(path: &BezPath, tolerance: f64) -> Vec<Polygon> {
    let mut finite = true;
    let polys = polygons_of(|sink| {
        kurbo::flatten(path.iter(), tolerance, |el| {
            if let PathEl::MoveTo(p) | PathEl::LineTo(p) = el {
                finite &= p.is_finite();
            }
            sink(el)
        })
    });
    if finite {
        polys
    } else {
        polygons_of(|sink| flatten_evenly(path, tolerance, sink))
    }
}

/// As [`flatten`], with the points along each curve moved off it so that the polygon keeps the
/// curve's area: what a glyph's outline is read as for the decomposition.
///
/// A chord of length L across an arc that strays s from it (at most `tolerance`) misses about
/// ⅔·L·s of area, always on the side the curve bulges to: flattened plainly, every convex
/// curve comes out a little thin and every concave one a little full. AR PL SungtiL GB's
/// hanzi flattened to 0.25 template units agree with their curves (flattened to 0.01) only to
/// IoU 0.9964 on average, AR PL KaitiM GB's brush curves 0.9944 — more than the output fit
/// loses at its finest accuracy. Moving each point along a curve outward (along the bisector
/// of its two chords, away from the turn) by a third of the two chords' sags, each estimated
/// from the turn at the point as κ·L²/8 with κ the turn over the chords' mean length, puts back
/// each chord's missing area on the whole (⅔·s on both of its ends) and keeps the chords within
/// about s/3 of the curve instead of s. A point is moved where both its chords lie on curves:
/// inside a curve, or where two curves join smoothly (a TrueType outline's implied on-curve
/// points, between its many short quadratic pieces); a corner, and the end of a curve at a
/// straight side, stay on the outline. The points are kurbo's, one for one; only where kurbo's
/// flattening gives a point that is not finite is the path flattened plainly ([`flatten`]).
pub fn flatten_keeping_area(path: &BezPath, tolerance: f64) -> Vec<Polygon> {
    // The direction a curve leaves its start and reaches its end (zero for a line).
    let tangents = |from: Point, el: PathEl| match el {
        PathEl::QuadTo(c, p) => (c - from, p - c),
        PathEl::CurveTo(c1, c2, p) => (
            if c1 != from { c1 - from } else { c2 - from },
            if c2 != p { p - c2 } else { p - c1 },
        ),
        _ => (kurbo::Vec2::ZERO, kurbo::Vec2::ZERO),
    };
    // Whether a curve reaching a point along `a` goes on smoothly along `b` (within about 2°).
    let smooth = |a: kurbo::Vec2, b: kurbo::Vec2| {
        let (la, lb) = (a.hypot(), b.hypot());
        la > 0.0 && lb > 0.0 && a.dot(b) > 0.0 && a.cross(b).abs() < 0.035 * la * lb
    };
    // Each ring's points, and whether each may move (both its chords on curves).
    let mut rings = Vec::new();
    let mut ring: (Polygon, Vec<bool>) = Default::default();
    let (mut last, mut start, mut finite) = (Point::ZERO, Point::ZERO, true);
    // How the last element reached `last` (zero after a line), and how the ring's first element
    // left `start` (zero for a line).
    let (mut reached, mut left_start) = (kurbo::Vec2::ZERO, kurbo::Vec2::ZERO);
    for &el in path.elements() {
        let (leaves, reaches) = tangents(last, el);
        match el {
            PathEl::MoveTo(p) => {
                finish_keeping_area(&mut ring, false, tolerance, &mut rings);
                ring.0.push(p);
                ring.1.push(false);
                start = p;
                left_start = kurbo::Vec2::ZERO;
            }
            PathEl::LineTo(p) => {
                ring.0.push(p);
                ring.1.push(false);
            }
            PathEl::QuadTo(..) | PathEl::CurveTo(..) => {
                if ring.0.len() == 1 {
                    left_start = leaves;
                } else if smooth(reached, leaves) {
                    *ring.1.last_mut().expect("a ring has its start") = true;
                }
                let mut chords = Vec::new();
                kurbo::flatten([PathEl::MoveTo(last), el], tolerance, |e| {
                    if let PathEl::LineTo(p) = e {
                        chords.push(p);
                    }
                });
                let n = chords.len();
                for (k, p) in chords.into_iter().enumerate() {
                    finite &= p.is_finite();
                    ring.0.push(p);
                    ring.1.push(k + 1 < n);
                }
            }
            PathEl::ClosePath => {
                // The ring closes smoothly where its last curve ends at its start and goes on
                // into its first.
                let closes = last == start && smooth(reached, left_start);
                finish_keeping_area(&mut ring, closes, tolerance, &mut rings);
                last = start;
            }
        }
        reached = reaches;
        if let Some(p) = el.end_point() {
            last = p;
        }
    }
    finish_keeping_area(&mut ring, false, tolerance, &mut rings);
    if finite {
        rings
    } else {
        flatten(path, tolerance)
    }
}

/// Closes the ring being flattened by [`flatten_keeping_area`] (its repeated points dropped: a
/// point that may move and one that may not count as one that may not; its start may move if
/// it `closes_smoothly`), moves the points that may, and files it if it has three or more. A
/// chord's sag is taken as at most the flattening's `tolerance`, which kurbo keeps it within:
/// the estimate from the turn runs over it only where a curve turns sharply within a few
/// chords (a cusp), and the point is then moved no farther than ⅔ of the tolerance.
fn finish_keeping_area(
    ring: &mut (Polygon, Vec<bool>),
    closes_smoothly: bool,
    tolerance: f64,
    rings: &mut Vec<Polygon>,
) {
    let (pts, movable) = (std::mem::take(&mut ring.0), std::mem::take(&mut ring.1));
    let mut kept: Vec<(Point, bool)> = Vec::with_capacity(pts.len());
    for (p, m) in pts.into_iter().zip(movable) {
        match kept.last_mut() {
            Some(last) if last.0 == p => last.1 &= m,
            _ => kept.push((p, m)),
        }
    }
    while kept.len() > 1 && kept.first().map(|f| f.0) == kept.last().map(|l| l.0) {
        kept.pop();
    }
    let n = kept.len();
    if n < 3 {
        return;
    }
    kept[0].1 = closes_smoothly;
    let moved = (0..n)
        .map(|i| {
            let (v, movable) = kept[i];
            let (a, b) = (kept[(i + n - 1) % n].0, kept[(i + 1) % n].0);
            let (d1, d2) = (a - v, b - v);
            let (l1, l2) = (d1.hypot(), d2.hypot());
            if !movable || l1 <= 0.0 || l2 <= 0.0 {
                return v;
            }
            let (u1, u2) = (d1 / l1, d2 / l2);
            // The turn from the incoming chord to the outgoing one; the bisector of the two
            // chords points into it, towards the centre of curvature.
            let turn = (-u1).cross(u2).atan2((-u1).dot(u2)).abs();
            let bisector = u1 + u2;
            let length = bisector.hypot();
            if length < 1e-12 {
                return v;
            }
            let curvature = turn / (0.5 * (l1 + l2));
            let sag = |l: f64| (curvature * l * l / 8.0).min(tolerance);
            let shift = (sag(l1) + sag(l2)) / 3.0;
            v - bisector * (shift / length)
        })
        .collect();
    rings.push(moved);
}

/// Closed polygons from a stream of move, line and close elements (see [`flatten`]).
fn polygons_of(emit: impl FnOnce(&mut dyn FnMut(PathEl))) -> Vec<Polygon> {
    let mut out = Vec::new();
    let mut cur: Polygon = Vec::new();
    let finish = |cur: &mut Polygon, out: &mut Vec<Polygon>| {
        while cur.len() > 1 && cur.first() == cur.last() {
            cur.pop();
        }
        cur.dedup();
        if cur.len() >= 3 {
            out.push(std::mem::take(cur));
        } else {
            cur.clear();
        }
    };
    emit(&mut |el| match el {
        PathEl::MoveTo(p) => {
            finish(&mut cur, &mut out);
            cur.push(p);
        }
        PathEl::LineTo(p) => cur.push(p),
        PathEl::ClosePath => finish(&mut cur, &mut out),
        _ => {}
    });
    finish(&mut cur, &mut out);
    out
}

/// Flattening by even steps in each curve's parameter, as many as keep every chord within
/// `tolerance` of its curve: a chord of step h strays at most h²·max|B″|/8 from the curve, and
/// |B″| is at most 2·|p0 − 2p1 + p2| on a quadratic, 6·max(|p0 − 2p1 + p2|, |p1 − 2p2 + p3|)
/// on a cubic. Plain arithmetic on finite control points, so its points are finite; more of
/// them than kurbo's adaptive flattening needs.
fn flatten_evenly(path: &BezPath, tolerance: f64, sink: &mut dyn FnMut(PathEl)) {
    use kurbo::ParamCurve;
    let steps = |bound: f64| ((bound / (8.0 * tolerance)).sqrt().ceil() as usize).clamp(1, 10_000);
    let bend =
        |a: Point, b: Point, c: Point| (a.to_vec2() - b.to_vec2() * 2.0 + c.to_vec2()).hypot();
    // The current point, and where its subpath started (where a close returns to).
    let (mut last, mut start) = (Point::ZERO, Point::ZERO);
    for &el in path.elements() {
        match el {
            PathEl::MoveTo(p) => {
                start = p;
                sink(el)
            }
            PathEl::LineTo(_) => sink(el),
            PathEl::ClosePath => {
                last = start;
                sink(el)
            }
            PathEl::QuadTo(p1, p2) => {
                let q = kurbo::QuadBez::new(last, p1, p2);
                let n = steps(2.0 * bend(last, p1, p2));
                (1..n).for_each(|k| sink(PathEl::LineTo(q.eval(k as f64 / n as f64))));
                sink(PathEl::LineTo(p2));
            }
            PathEl::CurveTo(p1, p2, p3) => {
                let c = kurbo::CubicBez::new(last, p1, p2, p3);
                let n = steps(6.0 * bend(last, p1, p2).max(bend(p1, p2, p3)));
                (1..n).for_each(|k| sink(PathEl::LineTo(c.eval(k as f64 / n as f64))));
                sink(PathEl::LineTo(p3));
            }
        }
        if let Some(p) = el.end_point() {
            last = p;
        }
    }
}

fn arc_lengths(line: &[Point]) -> Vec<f64> {
    let mut s = vec![0.0];
    for w in line.windows(2) {
        s.push(s[s.len() - 1] + (w[1] - w[0]).hypot());
    }
    s
}

/// Evenly spaced points along an open polyline (both ends kept), at most `step` apart.
pub fn resample_open(line: &[Point], step: f64) -> Vec<Point> {
    let s = arc_lengths(line);
    let total = *s.last().unwrap_or(&0.0);
    if line.len() < 2 || total <= 0.0 {
        return line.iter().take(1).chain(line.last()).copied().collect();
    }
    let m = (total / step).ceil().max(1.0) as usize;
    points_along(line, &s, m)
}

/// `m + 1` points evenly spaced along an open polyline, both ends included (`m` ≥ 1).
pub fn resample_open_n(line: &[Point], m: usize) -> Vec<Point> {
    let s = arc_lengths(line);
    if line.len() < 2 || *s.last().unwrap_or(&0.0) <= 0.0 {
        return vec![line[0]; m + 1];
    }
    points_along(line, &s, m)
}

/// The points at arc lengths total·k/m, k = 0..=m, of `line` (with arc lengths `s`).
fn points_along(line: &[Point], s: &[f64], m: usize) -> Vec<Point> {
    let total = s[s.len() - 1];
    (0..=m)
        .map(|k| {
            let t = total * k as f64 / m as f64;
            let i = s.partition_point(|&v| v <= t).clamp(1, line.len() - 1) - 1;
            let seg = s[i + 1] - s[i];
            line[i].lerp(line[i + 1], if seg > 0.0 { (t - s[i]) / seg } else { 0.0 })
        })
        .collect()
}

/// A closed ring resampled to points about `step` apart along its length (at least 3).
pub fn resample_closed(ring: &[Point], step: f64) -> Polygon {
    let n = ring.len();
    let mut s = vec![0.0];
    for i in 0..n {
        s.push(s[i] + (ring[(i + 1) % n] - ring[i]).hypot());
    }
    let total = s[n];
    let m = ((total / step).round() as usize).max(3);
    (0..m)
        .map(|k| {
            let t = total * k as f64 / m as f64;
            let i = s.partition_point(|&v| v <= t).clamp(1, n) - 1;
            let seg = s[i + 1] - s[i];
            ring[i].lerp(
                ring[(i + 1) % n],
                if seg > 0.0 { (t - s[i]) / seg } else { 0.0 },
            )
        })
        .collect()
}

/// The ring with every edge longer than `step` split evenly into pieces no longer: the same
/// boundary, point for point, with points along its straight runs (where the skeleton's
/// triangulation needs them, and where the generic morph's openings may end).
pub fn split_edges(ring: &[Point], step: f64) -> Polygon {
    let n = ring.len();
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let (a, b) = (ring[i], ring[(i + 1) % n]);
        let pieces = ((b - a).hypot() / step).ceil().max(1.0) as usize;
        out.extend((0..pieces).map(|k| a.lerp(b, k as f64 / pieces as f64)));
    }
    out
}

/// The distance from `p` to the nearest edge of `rings` (infinite for no edges).
pub fn distance_to_rings<R: AsRef<[Point]>>(rings: &[R], p: Point) -> f64 {
    use kurbo::ParamCurveNearest;
    rings
        .iter()
        .flat_map(|r| {
            let r = r.as_ref();
            (0..r.len()).map(move |k| kurbo::Line::new(r[k], r[(k + 1) % r.len()]))
        })
        .map(|e| e.nearest(p, 1e-9).distance_sq)
        .fold(f64::INFINITY, f64::min)
        .sqrt()
}

/// The scales, x and y, that lay the box `from` on the box `onto` (each `(x0, y0, x1, y1)`);
/// 1 on an axis on which either box has no extent.
pub fn box_scales(from: (f64, f64, f64, f64), onto: (f64, f64, f64, f64)) -> (f64, f64) {
    let scale = |lo_a: f64, hi_a: f64, lo_b: f64, hi_b: f64| {
        let (sa, sb) = (hi_a - lo_a, hi_b - lo_b);
        if sb > 1e-9 && sa > 1e-9 {
            sa / sb
        } else {
            1.0
        }
    };
    let (a, b) = (onto, from);
    (scale(a.0, a.2, b.0, b.2), scale(a.1, a.3, b.1, b.3))
}

/// The map that lays the box `from` on the box `onto`, each axis scaled apart
/// ([`box_scales`]).
pub fn box_onto(from: (f64, f64, f64, f64), onto: (f64, f64, f64, f64)) -> impl Fn(Point) -> Point {
    let (sx, sy) = box_scales(from, onto);
    let (a, b) = (onto, from);
    move |p: Point| Point::new(a.0 + (p.x - b.0) * sx, a.1 + (p.y - b.1) * sy)
}

/// Indices of the vertices of a closed ring where the boundary turns by more than `deg`
/// degrees (its corners).
pub fn corners(ring: &[Point], deg: f64) -> Vec<usize> {
    let n = ring.len();
    let cos = deg.to_radians().cos();
    (0..n)
        .filter(|&i| {
            let d0 = (ring[i] - ring[(i + n - 1) % n]).normalize();
            let d1 = (ring[(i + 1) % n] - ring[i]).normalize();
            d0.dot(d1) < cos
        })
        .collect()
}

/// Signed area (shoelace): positive for counter-clockwise in y-up coordinates.
pub fn signed_area(poly: &[Point]) -> f64 {
    let n = poly.len();
    let mut a = 0.0;
    for i in 0..n {
        let p = poly[i];
        let q = poly[(i + 1) % n];
        a += p.x * q.y - q.x * p.y;
    }
    0.5 * a
}

/// The length of a closed ring's boundary.
pub fn perimeter(ring: &[Point]) -> f64 {
    let n = ring.len();
    (0..n).map(|i| (ring[(i + 1) % n] - ring[i]).hypot()).sum()
}

/// Sum of signed areas: for a set of non-overlapping contours with holes reversed, its area.
pub fn net_area<R: AsRef<[Point]>>(polys: &[R]) -> f64 {
    polys.iter().map(|p| signed_area(p.as_ref())).sum()
}

/// Area moments of a region bounded by rings (holes reversed), by Green's theorem over its
/// edges: ∫1, ∫x, ∫y, ∫x², ∫xy, ∫y² dA.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Moments {
    pub area: f64,
    sx: f64,
    sy: f64,
    sxx: f64,
    sxy: f64,
    syy: f64,
}

impl Moments {
    /// The moments of the region `rings` bound (counter-clockwise outside, holes reversed).
    pub fn of<P: AsRef<[Point]>>(rings: &[P]) -> Moments {
        let mut m = Moments::default();
        for ring in rings {
            let ring = ring.as_ref();
            let n = ring.len();
            for i in 0..n {
                let (p, q) = (ring[i], ring[(i + 1) % n]);
                let c = p.x * q.y - q.x * p.y;
                m.area += c / 2.0;
                m.sx += (p.x + q.x) * c / 6.0;
                m.sy += (p.y + q.y) * c / 6.0;
                m.sxx += (p.x * p.x + p.x * q.x + q.x * q.x) * c / 12.0;
                m.syy += (p.y * p.y + p.y * q.y + q.y * q.y) * c / 12.0;
                m.sxy += (p.x * q.y + 2.0 * p.x * p.y + 2.0 * q.x * q.y + q.x * p.y) * c / 24.0;
            }
        }
        m
    }

    /// The centroid (the region must have area).
    pub fn centroid(&self) -> Point {
        Point::new(self.sx / self.area, self.sy / self.area)
    }

    /// The covariance about the centroid, [xx, xy, yy].
    pub fn covariance(&self) -> [f64; 3] {
        let c = self.centroid();
        [
            self.sxx / self.area - c.x * c.x,
            self.sxy / self.area - c.x * c.y,
            self.syy / self.area - c.y * c.y,
        ]
    }
}

fn to_rings(polys: &[Polygon]) -> Vec<Vec<[f64; 2]>> {
    polys
        .iter()
        .map(|p| p.iter().map(|q| [q.x, q.y]).collect())
        .collect()
}

fn from_shapes(shapes: Vec<Vec<Vec<[f64; 2]>>>) -> Vec<Polygon> {
    shapes
        .into_iter()
        .flatten()
        .map(|ring| ring.into_iter().map(|[x, y]| Point::new(x, y)).collect())
        .collect()
}

fn shapes_area(shapes: &[Vec<Vec<[f64; 2]>>]) -> f64 {
    shapes
        .iter()
        .flatten()
        .map(|ring| {
            let n = ring.len();
            (0..n)
                .map(|i| {
                    let [x0, y0] = ring[i];
                    let [x1, y1] = ring[(i + 1) % n];
                    x0 * y1 - x1 * y0
                })
                .sum::<f64>()
                * 0.5
        })
        .sum()
}

/// The union of polygons under the non-zero rule, as simple contours: outer boundaries
/// counter-clockwise, holes clockwise.
pub fn union(polys: &[Polygon]) -> Vec<Polygon> {
    if polys.is_empty() {
        return Vec::new();
    }
    from_shapes(to_rings(polys).simplify_shape(FillRule::NonZero))
}

/// Area covered by the polygons under the non-zero rule (overlaps counted once).
pub fn filled_area(polys: &[Polygon]) -> f64 {
    if polys.is_empty() {
        return 0.0;
    }
    shapes_area(&to_rings(polys).simplify_shape(FillRule::NonZero))
}

/// Area covered by both `a` and `b` (each filled with the non-zero rule).
pub fn intersection_area(a: &[Polygon], b: &[Polygon]) -> f64 {
    if a.is_empty() || b.is_empty() {
        return 0.0;
    }
    // Simplify each side first so that the non-zero rule applies within a side, not across both.
    let sa = to_rings(&union(a));
    let sb = to_rings(&union(b));
    shapes_area(&sa.overlay(&sb, OverlayRule::Intersect, FillRule::NonZero))
}

/// The bounding box (x0, y0, x1, y1) of points; infinite and inverted for none.
pub fn bbox<'a>(points: impl IntoIterator<Item = &'a Point>) -> (f64, f64, f64, f64) {
    points.into_iter().fold(
        (
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ),
        box_with,
    )
}

/// The box (x0, y0, x1, y1) grown to hold `q`.
pub fn box_with((x0, y0, x1, y1): (f64, f64, f64, f64), q: &Point) -> (f64, f64, f64, f64) {
    (x0.min(q.x), y0.min(q.y), x1.max(q.x), y1.max(q.y))
}

/// Whether the box (x0, y0, x1, y1) holds `p`, its sides included: a closed ring is wound
/// round no point outside its box.
pub fn box_holds((x0, y0, x1, y1): (f64, f64, f64, f64), p: Point) -> bool {
    (x0..=x1).contains(&p.x) && (y0..=y1).contains(&p.y)
}

/// The rings whose bounding box meets the box (x0, y0, x1, y1): a ring farther off has
/// winding number 0 everywhere in the box, so it adds nothing to an area measured there.
fn rings_near(
    rings: &[Polygon],
    (bx0, by0, bx1, by1): (f64, f64, f64, f64),
) -> impl Iterator<Item = &Polygon> {
    rings.iter().filter(move |r| {
        let (x0, y0, x1, y1) = bbox(r.iter());
        x0 <= bx1 && bx0 <= x1 && y0 <= by1 && by0 <= y1
    })
}

/// Vertices per run in [`RingBoxes`].
const CLIP_RUN: usize = 8;

/// The bounding boxes of a region's rings and of each run of [`CLIP_RUN`] edges of them, which
/// [`rings_within`] reads to pass over the parts of a ring far from its window: made once for a
/// region measured in many small windows (a glyph's outline, measured stroke by stroke).
#[derive(Debug, Clone, PartialEq)]
pub struct RingBoxes {
    rings: Vec<RunBoxes>,
}

#[derive(Debug, Clone, PartialEq)]
struct RunBoxes {
    whole: (f64, f64, f64, f64),
    /// Run k holds vertices k·CLIP_RUN ..= (k + 1)·CLIP_RUN (the last one wrapping to 0).
    runs: Vec<(f64, f64, f64, f64)>,
}

impl RingBoxes {
    pub fn of(rings: &[Polygon]) -> RingBoxes {
        let rings = rings
            .iter()
            .map(|r| {
                let n = r.len();
                let runs: Vec<_> = (0..n)
                    .step_by(CLIP_RUN)
                    .map(|start| {
                        let end = (start + CLIP_RUN).min(n);
                        bbox(r[start..end].iter().chain(std::iter::once(&r[end % n])))
                    })
                    .collect();
                let whole = runs.iter().fold(bbox([]), |a, b| {
                    (a.0.min(b.0), a.1.min(b.1), a.2.max(b.2), a.3.max(b.3))
                });
                RunBoxes { whole, runs }
            })
            .collect();
        RingBoxes { rings }
    }
}

/// Whether [`clip_to_box`] keeps nothing of a run of edges within the bounding box `b` but
/// the points where the ring enters and leaves it: every vertex of the run lies inside the
/// sides clipped before some side, and strictly outside that side. Such a run's vertices
/// reach that side's pass unchanged and in order, where none of its edges gives a point, so
/// dropping the vertices between the run's ends (its chord gives none either) leaves every
/// pass's result the same to the bit.
fn run_clipped_away(
    (rx0, ry0, rx1, ry1): (f64, f64, f64, f64),
    (x0, y0, x1, y1): (f64, f64, f64, f64),
) -> bool {
    // The sides in clip_to_box's order: x ≥ x0, x ≤ x1, y ≥ y0, y ≤ y1.
    rx1 < x0
        || (rx0 >= x0 && rx0 > x1)
        || (rx0 >= x0 && rx1 <= x1 && (ry1 < y0 || (ry0 >= y0 && ry0 > y1)))
}

/// An integer that sorts as `x` does in IEEE total order ([`f64::total_cmp`]), for packing a
/// coordinate with an index into one key that compares in a few instructions.
pub fn total_key(x: f64) -> u64 {
    let bits = x.to_bits();
    if bits >> 63 == 1 {
        !bits
    } else {
        bits | 1 << 63
    }
}

/// Area shared by the polygon `p` (non-zero fill) and the region `rings` (simple,
/// non-overlapping contours, holes reversed — a union) whose boxes are `boxes`; contours whose
/// bounding boxes miss `p`'s are skipped, the rest clipped to that box. Measured by
/// [`crate::boolean_area`], with an overlay only where that finds its crossings inconsistent.
/// `simple`: `p` is known to be simple ([`crate::simple::is_simple`]), so its edges need not be
/// tested against each other ([`crate::boolean_area::simple_inside_area`]).
pub fn overlap_area(p: &[Point], rings: &[Polygon], boxes: &RingBoxes, simple: bool) -> f64 {
    let (px0, py0, px1, py1) = bbox(p);
    // Only the rings' part inside p's box (a margin wide) matters, and the measure's cost
    // grows with the glyph's whole outline otherwise. Clipping keeps every winding number
    // inside the box; the edges it doubles along the box's sides lie outside p, where they
    // cross nothing of p's and cancel in any ray that passes them.
    let m = 1.0;
    let near = rings_within(rings, boxes, (px0 - m, py0 - m, px1 + m, py1 + m));
    if near.is_empty() {
        return 0.0;
    }
    let measured = if simple {
        crate::boolean_area::simple_inside_area(p, &near)
    } else {
        crate::boolean_area::union_and_intersection(&[p], &near).map(|m| m.1)
    };
    if let Some(inter) = measured {
        return inter;
    }
    let a = [p.to_vec()];
    shapes_area(&to_rings(&a).overlay(&to_rings(&near), OverlayRule::Intersect, FillRule::NonZero))
}

/// The part of the region `rings` (with their `boxes`) within the box `window`: the rings
/// that reach into it, clipped to it ([`clip_to_box`]). Every winding number inside the box is
/// kept, so any area measure of the region within the box can be made on these, which are far
/// shorter than a glyph's whole outline.
///
/// The clipping passes over the runs of a ring that [`run_clipped_away`] finds (all but
/// their ends) and copies a ring wholly inside the box: both give what clipping the whole
/// ring gives, to the bit.
pub fn rings_within(
    rings: &[Polygon],
    boxes: &RingBoxes,
    window: (f64, f64, f64, f64),
) -> Vec<Polygon> {
    debug_assert_eq!(rings.len(), boxes.rings.len());
    let (x0, y0, x1, y1) = window;
    let mut kept = Vec::new();
    rings
        .iter()
        .zip(&boxes.rings)
        .filter_map(|(r, b)| {
            let (rx0, ry0, rx1, ry1) = b.whole;
            if !(rx0 <= x1 && x0 <= rx1 && ry0 <= y1 && y0 <= ry1) {
                return None;
            }
            if rx0 >= x0 && rx1 <= x1 && ry0 >= y0 && ry1 <= y1 {
                return Some(r.clone());
            }
            kept.clear();
            let n = r.len();
            for (k, &run) in b.runs.iter().enumerate() {
                let start = k * CLIP_RUN;
                if run_clipped_away(run, window) {
                    kept.push(r[start]);
                } else {
                    kept.extend_from_slice(&r[start..(start + CLIP_RUN).min(n)]);
                }
            }
            Some(clip_to_box(&kept, window))
        })
        .filter(|r| r.len() >= 3)
        .collect()
}

/// A ring clipped to the box (x0, y0, x1, y1) (Sutherland–Hodgman, one side at a time). Every
/// point strictly inside the box keeps its winding number; where the ring leaves the box its
/// clipped copy runs along the box's side, so a ring may come back with edges doubled there.
pub fn clip_to_box(ring: &[Point], (x0, y0, x1, y1): (f64, f64, f64, f64)) -> Polygon {
    // One closure type for the four sides, so that the clipping loop is compiled for it.
    let side = |y: bool, low: bool, c: f64| {
        move |p: Point| {
            let v = if y { p.y } else { p.x };
            if low {
                v - c
            } else {
                c - v
            }
        }
    };
    clip_to_sides(
        ring,
        [
            side(false, true, x0),
            side(false, false, x1),
            side(true, true, y0),
            side(true, false, y1),
        ],
    )
}

/// A ring clipped to the intersection of half-planes, each given by a function that is ≥ 0 on
/// its inside and affine in the point (so that an edge meets the side where it is zero):
/// Sutherland–Hodgman, one side at a time, with the properties [`clip_to_box`] states.
fn clip_to_sides<S: Fn(Point) -> f64, const N: usize>(ring: &[Point], sides: [S; N]) -> Polygon {
    let mut cur: Vec<Point> = ring.to_vec();
    let mut next: Vec<Point> = Vec::with_capacity(ring.len() + 4);
    for side in sides {
        if cur.is_empty() {
            break;
        }
        next.clear();
        // Edges in ring order from the first vertex, each side value taken once.
        let (mut a, mut da) = (cur[0], side(cur[0]));
        for &b in cur[1..].iter().chain(std::iter::once(&cur[0])) {
            let db = side(b);
            if da >= 0.0 {
                next.push(a);
            }
            if (da >= 0.0) != (db >= 0.0) {
                next.push(a.lerp(b, da / (da - db)));
            }
            (a, da) = (b, db);
        }
        std::mem::swap(&mut cur, &mut next);
    }
    cur
}

/// Area shared by the triangle `t` (counter-clockwise) and the region `rings` (a union: simple
/// contours, holes reversed). Each ring near the triangle is clipped to it; clipping to a
/// convex region keeps every winding number inside it, so the clipped rings' signed areas sum
/// to the region's area within the triangle, with no overlay.
pub fn triangle_overlap_area(t: &[Point; 3], rings: &[Polygon]) -> f64 {
    let side = |a: Point, b: Point| move |p: Point| (b - a).cross(p - a);
    let (s0, s1, s2) = (side(t[0], t[1]), side(t[1], t[2]), side(t[2], t[0]));
    rings_near(rings, bbox(t.iter()))
        .map(|r| signed_area(&clip_to_sides(r, [s0, s1, s2])))
        .sum::<f64>()
        .max(0.0)
}

/// Intersection over union of two filled regions, computed exactly with polygon booleans.
/// Two empty regions count as identical (1.0).
pub fn iou(a: &[Polygon], b: &[Polygon]) -> f64 {
    let ua = union(a);
    let ub = union(b);
    let area_a = net_area(&ua);
    let area_b = net_area(&ub);
    if area_a <= 0.0 && area_b <= 0.0 {
        return 1.0;
    }
    let inter = if ua.is_empty() || ub.is_empty() {
        0.0
    } else {
        shapes_area(&to_rings(&ua).overlay(
            &to_rings(&ub),
            OverlayRule::Intersect,
            FillRule::NonZero,
        ))
    };
    let uni = area_a + area_b - inter;
    if uni <= 0.0 {
        0.0
    } else {
        (inter / uni).clamp(0.0, 1.0)
    }
}

/// How polygons cover a region: their IoU with it, and the parts of it they leave uncovered.
pub struct Cover {
    pub iou: f64,
    /// The area of the polygons' union outside the region (infinite where it could not be
    /// measured).
    pub outside: f64,
    /// The uncovered parts as shapes (outer contour counter-clockwise, holes clockwise); empty
    /// unless asked for.
    pub gaps: Vec<Vec<Polygon>>,
}

/// How the polygons `a` (filled with the non-zero rule, overlaps counted once) cover `region`,
/// which is a union already: simple contours that neither overlap nor cross, holes reversed (as
/// [`crate::outline::Outline`] holds a glyph). [`crate::boolean_area::measure`] gives their
/// intersection, the union of `a` and, if `gaps`, the region less `a`; only where it finds its
/// crossings inconsistent does one overlay graph of the two (it counts the winding of each side
/// apart) give them instead.
pub fn cover(region: &[Polygon], a: &[Polygon], gaps: bool) -> Cover {
    use i_overlay::core::extract::BooleanExtractionBuffer;
    use i_overlay::float::overlay::FloatOverlay;
    let area_region = net_area(region);
    if a.is_empty() || region.is_empty() {
        let area_a = filled_area(a);
        return Cover {
            outside: if region.is_empty() { area_a } else { 0.0 },
            iou: if area_a <= 0.0 && area_region <= 0.0 {
                1.0
            } else {
                0.0
            },
            gaps: if gaps {
                vec![region.to_vec()]
            } else {
                Vec::new()
            },
        };
    }
    let iou_of = |area_a: f64, inter: f64| {
        let uni = area_a + area_region - inter;
        if uni <= 0.0 {
            0.0
        } else {
            (inter / uni).clamp(0.0, 1.0)
        }
    };
    if let Some(m) = crate::boolean_area::measure(a, region, gaps) {
        return Cover {
            iou: iou_of(m.union_a, m.inter),
            outside: (m.union_a - m.inter).max(0.0),
            gaps: m.gaps,
        };
    }
    let (subj, clip) = (to_rings(region), to_rings(a));
    let mut overlay = FloatOverlay::with_subj_and_clip(&subj, &clip);
    let Some(graph) = overlay.build_graph_view(FillRule::NonZero) else {
        return Cover {
            iou: 0.0,
            outside: f64::INFINITY,
            gaps: Vec::new(),
        };
    };
    let mut buffer = BooleanExtractionBuffer::default();
    let inter = shapes_area(&graph.extract_shapes(OverlayRule::Intersect, &mut buffer));
    let area_a = shapes_area(&graph.extract_shapes(OverlayRule::Clip, &mut buffer));
    let gaps = if gaps {
        graph
            .extract_shapes(OverlayRule::Difference, &mut buffer)
            .into_iter()
            .map(|shape| from_shapes(vec![shape]))
            .collect()
    } else {
        Vec::new()
    };
    Cover {
        iou: iou_of(area_a, inter),
        outside: (area_a - inter).max(0.0),
        gaps,
    }
}

/// Intersection over union of two outlines, flattened to `tolerance` first.
pub fn path_iou(a: &BezPath, b: &BezPath, tolerance: f64) -> f64 {
    iou(&flatten(a, tolerance), &flatten(b, tolerance))
}

/// A deterministic stream of pseudo-random 31-bit numbers, for tests.
#[cfg(test)]
pub(crate) fn numbers(mut seed: u64) -> impl FnMut() -> u64 {
    move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        seed >> 33
    }
}

/// The axis-aligned rectangle from (x0, y0) to (x1, y1), counter-clockwise from its first
/// corner: the shape most tests are built from.
#[cfg(test)]
pub(crate) fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Polygon {
    [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
        .map(|(x, y)| Point::new(x, y))
        .to_vec()
}

/// A region as the area tests use it: a square (0..100 × 0..90) with a hole (30..70 × 30..60),
/// and apart from it a bar (120..140 × 0..40).
#[cfg(test)]
pub(crate) fn test_region() -> Vec<Polygon> {
    let mut hole = rect(30.0, 30.0, 70.0, 60.0);
    hole.reverse();
    vec![
        rect(0.0, 0.0, 100.0, 90.0),
        hole,
        rect(120.0, 0.0, 140.0, 40.0),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A circle (four cubic arcs joined smoothly) and a rounded rectangle (four arcs between
    /// straight sides), flattened to 0.25: plainly, the polygon is thin by about ⅔ of the
    /// tolerance along every curve; keeping the area, the circle is within a tenth of that and
    /// its points within the tolerance of the curve, the rectangle (whose arcs' first and last
    /// chords keep their ends on the sides) within a fifth, the points where an arc meets a
    /// straight side kept.
    #[test]
    fn flattening_keeps_the_curves_area() {
        use kurbo::Shape;
        let circle = kurbo::Circle::new((300.0, 200.0), 100.0);
        let exact = std::f64::consts::PI * 100.0 * 100.0;
        let plain = net_area(&flatten(&circle.to_path(0.001), 0.25));
        let kept_rings = flatten_keeping_area(&circle.to_path(0.001), 0.25);
        let kept = net_area(&kept_rings);
        let perimeter = 2.0 * std::f64::consts::PI * 100.0;
        assert!(
            exact - plain > 0.1 * 0.25 * perimeter,
            "plain {plain} of {exact}"
        );
        assert!(
            (kept - exact).abs() < 0.1 * (exact - plain),
            "kept {kept}, plain {plain}, exact {exact}"
        );
        for p in &kept_rings[0] {
            let r = (*p - Point::new(300.0, 200.0)).hypot();
            assert!((r - 100.0).abs() <= 0.25, "{p:?} at {r}");
        }
        let square = kurbo::RoundedRect::new(0.0, 0.0, 400.0, 300.0, 60.0).to_path(0.001);
        let exact = 400.0 * 300.0 - (4.0 - std::f64::consts::PI) * 60.0 * 60.0;
        let plain = net_area(&flatten(&square, 0.25));
        let kept = flatten_keeping_area(&square, 0.25);
        assert!(
            (net_area(&kept) - exact).abs() < 0.2 * (exact - plain),
            "{} {plain} {exact}",
            net_area(&kept)
        );
        // Where an arc meets a straight side (x = 60 on the bottom side), the point is kept.
        assert!(kept[0]
            .iter()
            .any(|p| (p.x - 60.0).abs() < 1e-9 && p.y.abs() < 1e-9));
    }

    /// A rectangle's moments are its area, its centre and its spread w² / 12, h² / 12; a hole
    /// takes its moments away; two rectangles apart spread about their common centre.
    #[test]
    fn moments_of_rectangles() {
        let r = rect(10.0, 20.0, 70.0, 40.0);
        let m = Moments::of(std::slice::from_ref(&r));
        assert!((m.area - 1200.0).abs() < 1e-9);
        assert!((m.centroid() - Point::new(40.0, 30.0)).hypot() < 1e-9);
        let c = m.covariance();
        assert!(
            (c[0] - 300.0).abs() < 1e-6 && c[1].abs() < 1e-6 && (c[2] - 400.0 / 12.0).abs() < 1e-6
        );
        let mut hole = rect(30.0, 25.0, 50.0, 35.0);
        hole.reverse();
        let framed = Moments::of(&[r.clone(), hole.clone()]);
        assert!((framed.area - 1000.0).abs() < 1e-9);
        assert!((framed.centroid() - Point::new(40.0, 30.0)).hypot() < 1e-9);
        let both = Moments::of(&[r.clone(), rect(100.0, 20.0, 160.0, 40.0)]);
        assert!((both.centroid() - Point::new(85.0, 30.0)).hypot() < 1e-9);
        assert!((both.covariance()[0] - (300.0 + 45.0 * 45.0)).abs() < 1e-6);
    }

    /// The integer key orders numbers as `f64::total_cmp` does: negatives, both zeros,
    /// subnormals and infinities included.
    #[test]
    fn total_key_sorts_as_total_order() {
        let mut next = numbers(7);
        let mut v: Vec<f64> = vec![
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE / 4.0,
            -f64::MIN_POSITIVE / 4.0,
            1.0,
            -1.0,
        ];
        v.extend((0..200).map(|_| (next() as f64 - 1e9) * 1e-3));
        for a in &v {
            for b in &v {
                assert_eq!(total_key(*a).cmp(&total_key(*b)), a.total_cmp(b), "{a} {b}");
            }
        }
    }

    #[test]
    fn areas_and_orientation() {
        let r = rect(0.0, 0.0, 4.0, 2.0);
        assert_eq!(signed_area(&r), 8.0);
        let mut rev = r.clone();
        rev.reverse();
        assert_eq!(signed_area(&rev), -8.0);
    }

    #[test]
    fn iou_of_overlapping_squares() {
        let a = vec![rect(0.0, 0.0, 2.0, 2.0)];
        let b = vec![rect(1.0, 0.0, 3.0, 2.0)];
        assert!((iou(&a, &b) - 2.0 / 6.0).abs() < 1e-9);
        assert!((iou(&a, &a) - 1.0).abs() < 1e-12);
        assert_eq!(iou(&a, &[]), 0.0);
    }

    #[test]
    fn nonzero_fill_is_what_a_rasteriser_shows() {
        // Same direction: the overlap is covered once.
        let polys = vec![rect(0.0, 0.0, 2.0, 2.0), rect(1.0, 0.0, 3.0, 2.0)];
        assert!((filled_area(&polys) - 6.0).abs() < 1e-9);
        assert!((net_area(&union(&polys)) - 6.0).abs() < 1e-9);
        // Opposite directions: winding numbers cancel in the overlap, which is left empty.
        let mut b = rect(1.0, 0.0, 3.0, 2.0);
        b.reverse();
        let polys = vec![rect(0.0, 0.0, 2.0, 2.0), b];
        assert!((filled_area(&polys) - 4.0).abs() < 1e-9);
    }

    /// Clipping a region's rings to a window over their run boxes gives, to the bit, what
    /// clipping each whole ring gives: for wavy rings of many vertices (runs outside every side
    /// in turn, rings inside the window, beside it, around it) and windows of every size.
    #[test]
    fn clipping_over_run_boxes_is_clipping_the_whole_rings() {
        let wavy = |cx: f64, cy: f64, r: f64, n: usize, waves: f64, cw: bool| -> Polygon {
            let mut ring: Polygon = (0..n)
                .map(|k| {
                    let a = k as f64 / n as f64 * std::f64::consts::TAU;
                    let rr = r * (1.0 + 0.2 * (waves * a).sin());
                    Point::new(cx + rr * a.cos(), cy + rr * a.sin())
                })
                .collect();
            if cw {
                ring.reverse();
            }
            ring
        };
        let rings = vec![
            wavy(100.0, 100.0, 90.0, 997, 7.0, false),
            wavy(100.0, 100.0, 40.0, 301, 5.0, true),
            wavy(260.0, 60.0, 30.0, 129, 3.0, false),
            rect(240.0, 150.0, 250.0, 160.0),
        ];
        let boxes = RingBoxes::of(&rings);
        let mut next = numbers(11);
        let mut rand = |lo: f64, hi: f64| lo + next() as f64 / (1u64 << 31) as f64 * (hi - lo);
        let (mut skipped, mut whole) = (0, 0);
        for _ in 0..2000 {
            let (x0, y0) = (rand(-20.0, 300.0), rand(-20.0, 220.0));
            let (w, h) = (rand(0.5, 150.0), rand(0.5, 150.0));
            let window = (x0, y0, x0 + w, y0 + h);
            let plain: Vec<Polygon> = rings_near(&rings, window)
                .map(|r| clip_to_box(r, window))
                .filter(|r| r.len() >= 3)
                .collect();
            let fast = rings_within(&rings, &boxes, window);
            assert_eq!(fast, plain, "window {window:?}");
            for b in &boxes.rings {
                let away = b.runs.iter().filter(|&&run| run_clipped_away(run, window));
                skipped += away.count();
                let (rx0, ry0, rx1, ry1) = b.whole;
                whole += (rx0 >= x0 && rx1 <= x0 + w && ry0 >= y0 && ry1 <= y0 + h) as usize;
            }
        }
        assert!(
            skipped > 10_000 && whole > 20,
            "{skipped} runs passed over, {whole} rings whole"
        );
    }

    /// Clipping to a triangle gives the area `overlap_area` gives (to 1e-5 of the triangle's:
    /// that moves vertices by up to 1e-7, see `boolean_area`), for triangles across a ring with
    /// a hole, inside it, over the hole and outside it.
    #[test]
    fn a_triangle_overlap_is_the_measured_overlap() {
        let region = test_region();
        let mut next = numbers(3);
        let mut rand = || next() as f64 / (1u64 << 31) as f64 * 180.0 - 20.0;
        let (mut partial, mut tested) = (0, 0);
        while tested < 300 {
            let t = [0.0; 6].map(|_| rand());
            let mut tri = [
                Point::new(t[0], t[1]),
                Point::new(t[2], t[3]),
                Point::new(t[4], t[5]),
            ];
            if signed_area(&tri).abs() < 1.0 {
                continue;
            }
            if signed_area(&tri) < 0.0 {
                tri.swap(1, 2);
            }
            let (clipped, overlay) = (
                triangle_overlap_area(&tri, &region),
                overlap_area(&tri, &region, &RingBoxes::of(&region), false),
            );
            assert!(
                (clipped - overlay).abs() < 1e-5 * signed_area(&tri).max(1.0),
                "{tri:?}: {clipped} vs {overlay}"
            );
            if clipped > 1.0 && clipped < signed_area(&tri) - 1.0 {
                partial += 1;
            }
            tested += 1;
        }
        assert!(partial > 50, "{partial} triangles partly inside");
    }

    #[test]
    fn holes_are_respected() {
        let mut hole = rect(1.0, 1.0, 3.0, 3.0);
        hole.reverse();
        let ring = vec![rect(0.0, 0.0, 4.0, 4.0), hole];
        assert!((filled_area(&ring) - 12.0).abs() < 1e-9);
        let full = vec![rect(0.0, 0.0, 4.0, 4.0)];
        assert!((iou(&ring, &full) - 12.0 / 16.0).abs() < 1e-9);
    }

    /// A nearly straight cubic from FandolFang, which kurbo 0.13 flattens at 0.01 units with
    /// NaN points: flattened evenly instead, every point is finite and on the curve (within
    /// the tolerance), and the shape's area is the one a coarser flattening finds.
    #[test]
    fn a_curve_kurbo_flattens_to_nan_is_flattened_evenly() {
        use kurbo::ParamCurveNearest;
        let c = kurbo::CubicBez::new((131.0, -3.0), (134.0, 2.0), (136.0, 7.0), (139.0, 12.0));
        let mut p = BezPath::new();
        p.move_to(c.p0);
        p.curve_to(c.p1, c.p2, c.p3);
        p.line_to((100.0, 12.0));
        p.close_path();
        let mut kurbo_nan = false;
        kurbo::flatten(p.iter(), 0.01, |el| {
            if let PathEl::LineTo(q) = el {
                kurbo_nan |= !q.is_finite();
            }
        });
        let polys = flatten(&p, 0.01);
        assert_eq!(polys.len(), 1);
        assert!(polys[0].len() > 3, "the curve is cut into chords");
        for q in &polys[0] {
            assert!(
                q.is_finite(),
                "{q:?} (kurbo's own points had NaN: {kurbo_nan})"
            );
            let on_curve = c.nearest(*q, 1e-9).distance_sq.sqrt() <= 0.01;
            let on_line = (q.y - 12.0).abs() < 1e-9 || (*q - c.p0).hypot() < 1e-9;
            assert!(on_curve || on_line, "{q:?} is off the outline");
        }
        let coarse = flatten(&p, 0.25);
        assert!((filled_area(&polys) - filled_area(&coarse)).abs() < 0.5);
    }

    #[test]
    fn flatten_drops_closing_duplicates() {
        let mut p = BezPath::new();
        p.move_to((0.0, 0.0));
        p.line_to((10.0, 0.0));
        p.quad_to((10.0, 10.0), (0.0, 10.0));
        p.line_to((0.0, 0.0));
        p.close_path();
        let polys = flatten(&p, 0.1);
        assert_eq!(polys.len(), 1);
        assert_ne!(polys[0].first(), polys[0].last());
    }
}
