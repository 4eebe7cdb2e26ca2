//! What the fitted strokes leave of the glyph, given to them: sharp corners no stroke reached
//! ([`take_corners`]), the gaps between strokes ([`fill_gaps`], [`stretch_ends`]), and a stroke
//! fitted mostly outside the glyph moved onto an uncovered part beside it ([`relocate_lost`]).

use super::*;
use crate::geometry::{box_holds, box_with};

/// Convex corners of the outline sharper than this (turn, degrees) must belong to a stroke.
const CORNER_TURN: f64 = 35.0;
/// The turn at an outline vertex is measured over this length of contour on either side
/// (template units), so that a slightly rounded corner still counts.
const CORNER_SPAN: f64 = 6.0;
/// How far a stroke vertex may move to take an uncovered corner (template units).
const CORNER_REACH: f64 = 60.0;

/// The sharp corners of the glyph's outline: each corner's point, whether it is convex (the
/// glyph's inside turns less than half round it, as at a stroke's square end) or concave (a
/// counter's corner, where two strokes meet), and a point 2 units off it on its bisector:
/// inside the glyph at a convex corner, outside at a concave one.
fn sharp_corners(outline: &Outline) -> Vec<(Point, bool, Point)> {
    let cos = CORNER_TURN.to_radians().cos();
    let mut corners = Vec::new();
    for c in outline.contours() {
        let n = c.len();
        if n < 3 {
            continue;
        }
        // The turn at each vertex, measured between the points CORNER_SPAN before and after it
        // along the contour: a corner the font rounds slightly is flattened into several small
        // turns, none sharp on its own.
        let along = |i: usize, forward: bool| -> Point {
            let mut len = 0.0;
            let mut k = i;
            for _ in 0..n - 1 {
                let next = if forward {
                    (k + 1) % n
                } else {
                    (k + n - 1) % n
                };
                len += (c[next] - c[k]).hypot();
                k = next;
                if len >= CORNER_SPAN {
                    break;
                }
            }
            c[k]
        };
        // Sharpness (1 − cos of the turn) with the turn's sense, and the directions in and out.
        let turn: Vec<(f64, bool, Vec2, Vec2)> = (0..n)
            .map(|i| {
                let (a, q, b) = (along(i, false), c[i], along(i, true));
                let (d0, d1) = ((q - a).normalize(), (b - q).normalize());
                (1.0 - d0.dot(d1), d0.cross(d1) > 0.0, d0, d1)
            })
            .collect();
        for i in 0..n {
            let (sharp, convex, d0, d1) = turn[i];
            // A neighbour within the span belongs to the same corner: only the sharpest of
            // them counts.
            let (prev, next) = ((i + n - 1) % n, (i + 1) % n);
            let near = |k: usize| (c[k] - c[i]).hypot() < CORNER_SPAN && turn[k].1 == convex;
            let before = if near(prev) { turn[prev].0 } else { 0.0 };
            let after = if near(next) { turn[next].0 } else { 0.0 };
            if sharp <= 1.0 - cos || sharp <= before || sharp < after {
                continue; // not sharp, or not the sharpest point of its corner
            }
            // The bisector of the two sides' inward normals points into the glyph at either
            // kind of corner.
            let inward = Vec2::new(-d0.y - d1.y, d0.x + d1.x).normalize();
            let side = if convex { 2.0 } else { -2.0 };
            corners.push((c[i], convex, c[i] + inward * side));
        }
    }
    corners
}

/// How much better a stroke fits the glyph with its vertex `v` moved to `q`: the area it gains
/// inside the glyph less the area it gains outside, and the area gained outside alone. Moving
/// one vertex changes the stroke by the triangle (prev, q, next) less the triangle (prev, p,
/// next), as signed regions, so no overlay of the whole stroke is needed.
///
/// `rings` is the glyph's outline, or its part within a box that holds both triangles
/// ([`crate::geometry::rings_within`]).
fn vertex_move_gain(poly: &[Point], v: usize, q: Point, rings: &[Polygon]) -> (f64, f64) {
    let n = poly.len();
    let (prev, p, next) = (poly[(v + n - 1) % n], poly[v], poly[(v + 1) % n]);
    let gained = signed_area(&[prev, q, next]) - signed_area(&[prev, p, next]);
    let gained_inside =
        signed_inside(&[prev, q, next], rings) - signed_inside(&[prev, p, next], rings);
    let gained_outside = gained - gained_inside;
    (gained_inside - gained_outside, gained_outside)
}

/// The glyph's outline within the box of the corner `q` and the candidate vertices (stroke,
/// vertex) with their neighbours: every triangle [`vertex_move_gain`] measures for moving one
/// of them onto `q` lies in it, so the measures need no more of the outline.
fn local_outline(
    outline: &Outline,
    strokes: &[Vec<Point>],
    candidates: impl Iterator<Item = (usize, usize)>,
    q: Point,
) -> Vec<Polygon> {
    let mut around = vec![q];
    for (s, v) in candidates {
        let poly = &strokes[s];
        let n = poly.len();
        around.extend([poly[(v + n - 1) % n], poly[v], poly[(v + 1) % n]]);
    }
    let (x0, y0, x1, y1) = crate::geometry::bbox(&around);
    outline.within((x0 - 1.0, y0 - 1.0, x1 + 1.0, y1 + 1.0))
}

/// The glyph's sharp corners are made the strokes' own. A convex corner that no stroke covers
/// is taken by a stroke near it: of the [`CONVEX_CANDIDATES`] stroke vertices nearest to it, the
/// one whose move onto the corner gains most moves there, if its stroke stays simple and covers
/// more of the glyph (and little more outside it). A concave
/// corner that a stroke reaches over is given up by it: the one of its vertices near the
/// corner whose move onto the corner takes most of the stroke back inside the glyph moves
/// there, if the stroke stays simple and loses less inside than it gives up outside.
///
/// A Heiti or Songti stroke ends square, a serif has corners; the template's Kaiti strokes end
/// round. The fit snaps the cap's vertices to the outline near the cap, but the corner itself
/// falls between two of them, and the triangle beyond their chord is left to no stroke. Where
/// two strokes meet at a right angle, the visible side of one ends a little before the corner
/// and its hidden part goes on under the other: the chord between them cuts across the
/// counter's corner.
pub(super) fn take_corners(strokes: &mut [Vec<Point>], outline: &Outline) {
    let corners = sharp_corners(outline);
    // Each stroke's box, grown as its vertices move onto corners (a box that holds the stroke
    // is all the test needs): a point outside it is not covered, without a winding count.
    let mut boxes: Vec<(f64, f64, f64, f64)> = strokes.iter().map(crate::geometry::bbox).collect();
    let covers = |poly: &[Point], p: Point| crate::triangulate::winding(&[poly], p) != 0;
    let mut simple: Vec<Option<bool>> = vec![None; strokes.len()];
    // A vertex placed on one corner keeps it.
    let mut placed: Vec<(usize, usize)> = Vec::new();
    for &(q, convex, probe) in &corners {
        if !convex
            || strokes
                .iter()
                .zip(&boxes)
                .any(|(s, &b)| box_holds(b, probe) && covers(s, probe))
        {
            continue;
        }
        // The nearest vertices of any stroke within reach.
        let mut near: Vec<(f64, usize, usize)> = Vec::new();
        for (s, poly) in strokes.iter().enumerate() {
            for (v, &p) in poly.iter().enumerate() {
                let d = (p - q).hypot();
                if d <= CORNER_REACH && !placed.contains(&(s, v)) {
                    near.push((d, s, v));
                }
            }
        }
        near.sort_by(|a, b| a.0.total_cmp(&b.0));
        near.truncate(CONVEX_CANDIDATES);
        let local = local_outline(outline, strokes, near.iter().map(|&(_, s, v)| (s, v)), q);
        let mut best: Option<(f64, usize, usize)> = None;
        for &(_, s, v) in &near {
            let poly = &strokes[s];
            let (net, outside) = vertex_move_gain(poly, v, q, &local);
            let gained_inside = net + outside;
            if gained_inside <= 0.0
                || outside > GROWN_OUTSIDE * gained_inside
                || best.is_some_and(|b| b.0 >= net)
                || !*simple[s].get_or_insert_with(|| is_simple(poly))
                || !stays_simple(poly, v, q)
            {
                continue;
            }
            best = Some((net, s, v));
        }
        let Some((_, s, v)) = best else { continue };
        strokes[s][v] = q;
        boxes[s] = box_with(boxes[s], &q);
        placed.push((s, v));
    }
    for &(q, convex, probe) in &corners {
        if convex {
            continue;
        }
        for s in 0..strokes.len() {
            let poly = &strokes[s];
            if !box_holds(boxes[s], probe)
                || !covers(poly, probe)
                || !*simple[s].get_or_insert_with(|| is_simple(poly))
            {
                continue;
            }
            // The candidates are the vertices within reach whose move takes some of the
            // stroke's area (as giving up outside area must).
            let n = poly.len();
            let shrinks = |v: usize| {
                let (prev, next) = (poly[(v + n - 1) % n], poly[(v + 1) % n]);
                signed_area(&[prev, q, next]) < signed_area(&[prev, poly[v], next])
            };
            let near: Vec<(f64, usize)> = (0..n)
                .map(|v| ((poly[v] - q).hypot2(), v))
                .filter(|&(d2, v)| {
                    d2 <= CONCAVE_REACH * CONCAVE_REACH && !placed.contains(&(s, v)) && shrinks(v)
                })
                .collect();
            if near.is_empty() {
                continue;
            }
            let local = local_outline(outline, strokes, near.iter().map(|&(_, v)| (s, v)), q);
            let best = near
                .iter()
                .map(|&(_, v)| (vertex_move_gain(poly, v, q, &local), v))
                .filter(|&((net, outside), _)| net > 0.0 && outside < 0.0)
                .max_by(|a, b| a.0 .0.total_cmp(&b.0 .0));
            let Some((_, v)) = best else { continue };
            if stays_simple(poly, v, q) {
                strokes[s][v] = q;
                boxes[s] = box_with(boxes[s], &q);
                placed.push((s, v));
            }
        }
    }
}

/// How many vertices nearest an uncovered convex corner are tried on it.
const CONVEX_CANDIDATES: usize = 4;
/// How far a stroke vertex may move to give up a concave corner (template units).
const CONCAVE_REACH: f64 = 90.0;

/// The farthest a stroke vertex moves to fill a gap (template units): a gap wider than this is
/// not a stroke's missing margin but a stroke of its own (or a part no stroke was found for).
/// On the first 1500 hanzi of WenQuanYi Micro Hei, 30 units raise the IoU mean from 0.970 to
/// 0.974, 60 to 0.976, 90 to 0.977; SungtiL gains 0.003 at each. With the concave corners of
/// [`take_corners`] and [`stretch_ends`], 90 against 60: WenQuanYi 0.9891 → 0.9896, FandolHei
/// 0.9886 → 0.9894, SungtiL 0.9805 → 0.9806, KaitiM 0.9950 both; the synthetic styles' share
/// correct stays.
const FILL_REACH: f64 = 90.0;
/// The farthest a stroke end is stretched across a gap (template units).
const STRETCH_REACH: f64 = FILL_REACH;
/// The least fatness (2·area / longest edge²) a template triangle at a moved vertex keeps.
pub(super) const FILL_MIN_FATNESS: f64 = 0.02;
/// Gaps with less area than this are left (square template units).
const FILL_MIN_AREA: f64 = 4.0;

/// Parts of the glyph that no stroke covers are filled by the strokes that border them: each
/// stroke vertex whose outward normal enters such a gap moves along it across the gap (to the
/// outline, or to the stroke beyond), if the gap's far side is within [`FILL_REACH`], the
/// stroke stays simple and its template triangles at the vertex stay upright; a stroke that
/// would then lie too much outside the glyph is left as it was.
///
/// The gaps are where this font's strokes are wider, longer or differently joined than the
/// template's: a stroke end hidden under a crossing stroke in the template stops short of it
/// here, a square end or a corner beyond the reach of [`take_corners`], a margin along a
/// side the fit left inside the outline.
pub(super) fn fill_gaps(
    strokes: &mut [Vec<Point>],
    template: &Template,
    outline: &Outline,
    gaps: &Gaps,
) -> bool {
    let mut changed = false;
    for (poly, st) in strokes.iter_mut().zip(&template.strokes) {
        if poly.len() < 3 || !is_simple(poly) {
            continue;
        }
        let mut around: Vec<Vec<[u16; 3]>> = vec![Vec::new(); poly.len()];
        for t in &st.triangles {
            for &k in t {
                if let Some(a) = around.get_mut(k as usize) {
                    a.push(*t);
                }
            }
        }
        let normals = vertex_normals(poly);
        let mut out = poly.clone();
        let mut moved = false;
        for (v, (&p, &nrm)) in poly.iter().zip(&normals).enumerate() {
            let probe = p + nrm;
            let Some(g) = gaps.find(probe) else {
                continue;
            };
            let Some(t) = ray_to_boundary(&gaps.shapes[g], probe, nrm) else {
                continue;
            };
            let q = probe + nrm * t;
            // The template's triangles at the vertex must stay upright and not turn into
            // slivers: the morph's mesh is built on them.
            let upright = |t: &[u16; 3]| {
                let at = |k: u16| if k as usize == v { q } else { out[k as usize] };
                fatness([at(t[0]), at(t[1]), at(t[2])]) >= FILL_MIN_FATNESS
            };
            if t + 1.0 > FILL_REACH || !around[v].iter().all(upright) || !stays_simple(&out, v, q) {
                continue;
            }
            out[v] = q;
            moved = true;
        }
        if moved && fits_grown(&out, outline) {
            *poly = out;
            changed = true;
        }
    }
    changed
}

/// A stroke grown into a gap may be kept: it is counter-clockwise and has no more than
/// [`GROWN_OUTSIDE`] of its area outside the glyph.
fn fits_grown(p: &[Point], outline: &Outline) -> bool {
    signed_area(p) > 0.0 && outside_share(p, outline, false) <= GROWN_OUTSIDE
}

/// The parts of a glyph no stroke covers, as [`fill_gaps`] and [`stretch_ends`] read them:
/// those with at least [`FILL_MIN_AREA`], each with its bounding box.
pub(super) struct Gaps {
    shapes: Vec<Vec<Polygon>>,
    boxes: Vec<(f64, f64, f64, f64)>,
}

impl Gaps {
    pub(super) fn new(gaps: Vec<Vec<Polygon>>) -> Gaps {
        let shapes: Vec<Vec<Polygon>> = gaps
            .into_iter()
            .filter(|g| crate::geometry::net_area(g) >= FILL_MIN_AREA)
            .collect();
        let boxes = shapes
            .iter()
            .map(|g| crate::geometry::bbox(g.iter().flatten()))
            .collect();
        Gaps { shapes, boxes }
    }

    pub(super) fn is_empty(&self) -> bool {
        self.shapes.is_empty()
    }

    /// The gap the point lies in.
    fn find(&self, p: Point) -> Option<usize> {
        (0..self.shapes.len()).find(|&g| {
            box_holds(self.boxes[g], p) && crate::triangulate::winding(&self.shapes[g], p) != 0
        })
    }
}

/// The strokes' ends that stop short of a gap's far side are moved across it as a whole (see
/// [`stretched`]), if the stroke stays simple, none of its template triangles turns thin (or
/// thinner, if it was), little of it lies outside the glyph and it gains more inside the
/// glyph than outside.
///
/// [`fill_gaps`] cannot fill these: at a square end, the vertices' normals miss the gap (they
/// point off the corners), and a long move of the end's vertices alone folds their triangles.
/// It runs after [`fill_gaps`], on the same gaps.
pub(super) fn stretch_ends(
    strokes: &mut [Vec<Point>],
    template: &Template,
    outline: &Outline,
    gaps: &Gaps,
) -> bool {
    let no_thinner = |before: &[Point], after: &[Point], t: &[u16; 3]| {
        let (b, a) = (t.map(|k| before[k as usize]), t.map(|k| after[k as usize]));
        fatness(a) >= FILL_MIN_FATNESS || fatness(a) >= fatness(b) - 1e-9
    };
    // The stretched stroke `after` has little outside the glyph, and gains more of the glyph
    // than of its outside, against `before`.
    let closer = |before: &[Point], after: &[Point]| {
        let inside = |p: &[Point]| outline.overlap_area(p, false);
        let a1 = signed_area(after);
        let i1 = inside(after);
        if a1 <= 0.0 || a1 - i1 > GROWN_OUTSIDE * a1 {
            return false;
        }
        let (a0, i0) = (signed_area(before), inside(before));
        i1 - i0 > (a1 - i1) - (a0 - i0)
    };
    let mut changed = false;
    for (poly, st) in strokes.iter_mut().zip(&template.strokes) {
        if poly.len() < 3 || !is_simple(poly) {
            continue;
        }
        // Either end, the one before the widest gap first.
        for _ in 0..2 {
            let Some((i, d)) = end_into_gap(poly, gaps) else {
                break;
            };
            let out = stretched(poly, i, d);
            if !(st.triangles.iter().all(|t| no_thinner(poly, &out, t))
                && is_simple(&out)
                && closer(poly, &out))
            {
                break;
            }
            *poly = out;
            changed = true;
        }
    }
    changed
}

/// The least distance across a gap for which a stroke's end is stretched (template units).
const STRETCH_LEAST: f64 = 8.0;
/// The part of a stretched stroke beside the moved edge that moves with it in full, as a
/// length along the polygon either way (template units): a stroke end's cap.
const STRETCH_CAP: f64 = 20.0;

/// The edge of the stroke `poly` that ends it against a gap, and how the end moves across
/// the gap: along the stroke's axis there, as far as the gap reaches. Of several such edges,
/// the one with the widest gap before it.
fn end_into_gap(poly: &[Point], gaps: &Gaps) -> Option<(usize, Vec2)> {
    let n = poly.len();
    let mut best: Option<(usize, Vec2)> = None;
    for i in 0..n {
        let m = poly[i].midpoint(poly[(i + 1) % n]);
        let Some(base) = end_base(poly, i) else {
            continue;
        };
        let u = (m - base).normalize();
        let probe = m + u;
        let reach = gaps
            .find(probe)
            .and_then(|g| ray_to_boundary(&gaps.shapes[g], probe, u))
            .map(|t| t + 1.0)
            .filter(|&t| (STRETCH_LEAST..=STRETCH_REACH).contains(&t));
        if let Some(t) = reach {
            if best.is_none_or(|(_, d)| t > d.hypot()) {
                best = Some((i, u * t));
            }
        }
    }
    best
}

/// The middle of the two points [`STRETCH_AXIS`] along the polygon `poly` back from its edge
/// `i` (from vertex i, and from vertex i + 1 the other way), if they lie near each other
/// ([`STRETCH_TIP`]): then the edge is at a stroke's end, and from that middle to the edge is
/// the stroke's axis.
fn end_base(poly: &[Point], i: usize) -> Option<Point> {
    let walk = |dir: Walk| {
        let (mut before, mut last) = (0.0, poly[edge_start(poly, i, dir)]);
        for (a, prev, k) in walk_from_edge(poly, i, dir) {
            let step = (poly[k] - poly[prev]).hypot();
            if before + step >= STRETCH_AXIS {
                return poly[prev].lerp(poly[k], (STRETCH_AXIS - before) / step.max(1e-12));
            }
            (before, last) = (a, poly[k]);
        }
        last
    };
    let (a, b) = (walk(Walk::Forward), walk(Walk::Back));
    ((a - b).hypot() < STRETCH_TIP * STRETCH_AXIS).then(|| a.midpoint(b))
}

/// Which way [`walk_from_edge`] goes round a polygon.
#[derive(Clone, Copy)]
enum Walk {
    /// From the edge's second vertex onwards.
    Forward,
    /// From the edge's first vertex backwards.
    Back,
}

/// The vertex a walk from edge `i` starts at.
fn edge_start(poly: &[Point], i: usize, dir: Walk) -> usize {
    match dir {
        Walk::Forward => (i + 1) % poly.len(),
        Walk::Back => i,
    }
}

/// The vertices of `poly` met walking away from its edge `i` one way, at most half round:
/// (length walked to the vertex, the vertex before it, the vertex).
fn walk_from_edge(
    poly: &[Point],
    i: usize,
    dir: Walk,
) -> impl Iterator<Item = (f64, usize, usize)> + '_ {
    let n = poly.len();
    let step = match dir {
        Walk::Forward => 1,
        Walk::Back => n - 1,
    };
    let mut k = edge_start(poly, i, dir);
    let mut a = 0.0;
    (0..n / 2).map(move |_| {
        let prev = k;
        k = (k + step) % n;
        a += (poly[k] - poly[prev]).hypot();
        (a, prev, k)
    })
}

/// Two points [`STRETCH_AXIS`] back from an edge either way lie within this many times that
/// of each other if the edge ends a stroke (across a stroke as wide as that, and far wider
/// apart along a side or round a corner).
const STRETCH_TIP: f64 = 1.2;

/// How far back along a stroke's polygon its axis at an end is read (template units).
const STRETCH_AXIS: f64 = 60.0;

/// The polygon `poly` with its edge `i` (vertices i and i + 1) moved by `d`, and the vertices
/// near it along the polygon moved with it: in full within [`STRETCH_CAP`] of it, then less
/// and less, to not at all at twice |d| farther on. A stroke whose end stops short of the
/// stroke it joins (the template's end hidden under it, this font's shown) reaches it so, its
/// sides sliding along themselves, where moving the end's vertices alone would fold its
/// triangles.
fn stretched(poly: &[Point], i: usize, d: Vec2) -> Vec<Point> {
    let n = poly.len();
    let fade = 2.0 * d.hypot();
    let weight = |a: f64| (1.0 - (a - STRETCH_CAP).max(0.0) / fade).max(0.0);
    let mut out = poly.to_vec();
    out[i] = poly[i] + d;
    out[(i + 1) % n] = poly[(i + 1) % n] + d;
    for dir in [Walk::Forward, Walk::Back] {
        for (a, _, k) in walk_from_edge(poly, i, dir) {
            let w = weight(a);
            if w <= 0.0 {
                break;
            }
            // Either way round reaches this vertex: the nearer way's weight counts.
            let moved = poly[k] + d * w;
            if (out[k] - poly[k]).hypot2() < (d * w).hypot2() {
                out[k] = moved;
            }
        }
    }
    out
}

/// A fitted stroke with more than this share of its area outside the glyph may lie beside the
/// part of the glyph that is its own (the field carried it off, and the fit found nothing of
/// it): [`relocate_lost`] tries to move it. On the first 1000 hanzi, 0.3 raises the SungtiL
/// IoU to 0.9714 (p5 0.9212) against 0.9711 (0.9195) at 0.5; 0.2 and 0.1 add nothing more.
const LOST_OUTSIDE: f64 = 0.3;
/// How far from a lost stroke's centroid the centroid of the part it is moved onto may lie
/// (template units).
const RELOCATE_REACH: f64 = 200.0;
/// The part a lost stroke is moved onto has between 1 / this and this many times its area.
const RELOCATE_AREA: f64 = 10.0;

/// The linear map (no translation) that carries a region with covariance `from` onto one with
/// covariance `to` ([xx, xy, yy] each, M Σf Mᵀ = Σt): the turn of `from`'s principal axes onto
/// `to`'s (by the smaller of the two turns that do it), with each axis stretched to the other's
/// spread. A spread round within 5 % has no axes of its own and takes the other's. `None` for a
/// degenerate covariance.
pub(super) fn moment_map(from: [f64; 3], to: [f64; 3]) -> Option<Affine> {
    // Principal spreads (larger first), the larger one's direction, and the anisotropy.
    let axes = |[a, b, c]: [f64; 3]| {
        let (mean, half) = ((a + c) / 2.0, ((a - c) / 2.0).hypot(b));
        let (l1, l2) = (mean + half, mean - half);
        (
            l1,
            l2,
            0.5 * (2.0 * b).atan2(a - c),
            half / mean.max(1e-300),
        )
    };
    let (f1, f2, mut phi_f, round_f) = axes(from);
    let (t1, t2, mut phi_t, round_t) = axes(to);
    if !(f2 > 1e-9 * f1 && t2 > 1e-9 * t1) {
        return None;
    }
    if round_f < 0.05 {
        phi_f = phi_t;
    } else if round_t < 0.05 {
        phi_t = phi_f;
    }
    // The turn from one major axis to the other, within a quarter turn either way (an axis
    // has no direction).
    let mut turn = phi_t - phi_f;
    while turn > std::f64::consts::FRAC_PI_2 {
        turn -= std::f64::consts::PI;
    }
    while turn <= -std::f64::consts::FRAC_PI_2 {
        turn += std::f64::consts::PI;
    }
    // M = R(φf + turn) · diag(√(t1 / f1), √(t2 / f2)) · R(−φf).
    Some(
        Affine::rotate(phi_f + turn)
            * Affine::scale_non_uniform((t1 / f1).sqrt(), (t2 / f2).sqrt())
            * Affine::rotate(-phi_f),
    )
}

/// Strokes with much of their area outside the glyph ([`LOST_OUTSIDE`]) are moved onto a part
/// of the glyph beside them that no stroke covers: the stroke is mapped by [`moment_map`] so
/// that its area's centroid and spread are the part's, then its vertices left outside move onto the
/// outline ([`clamp_inside`]) and those the template shows on the boundary out to it
/// ([`push_out`]). Each candidate part (within [`RELOCATE_REACH`] and [`RELOCATE_AREA`]) is
/// tried; the move that raises the glyph's IoU most is kept, if the stroke stays simple and
/// inside the glyph. Returns the strokes moved.
///
/// Such a stroke is mostly a dot or a short stroke that this font draws in another place or
/// direction than the template (the dot of 亠 upright on its horizontal in Songti, slanting
/// beside it in the template's Kaiti): the field carries it near, but not onto its outline,
/// whose samples then go to the strokes around it. The part the stroke belongs on may be only
/// what those strokes left of it, so the stroke is also tried mapped at its own size, and
/// moved without a change of shape.
///
/// Measured on the first 1000 hanzi (with [`MAX_OUTSIDE`] at 0.18 and the clamped fit already
/// in): reconstruction IoU SungtiL 0.9710 → 0.9714 (p5 0.9190 → 0.9212), WenQuanYi 0.9846 →
/// 0.9849 (0.9389 → 0.9402), FandolHei 0.9845 → 0.9849 (0.9393 → 0.9414), KaitiM the same;
/// 国's dot, which the field leaves 140 units off, 0.93 → 0.99. The synthetic styles' stroke
/// correctness is unchanged (500 characters, strong 91.60 %).
pub(super) fn relocate_lost(
    strokes: &mut [Vec<Point>],
    template: &Template,
    outline: &Outline,
    before: &crate::geometry::Cover,
    snapper: &Snapper,
) -> Vec<usize> {
    use crate::geometry::Moments;
    // A stroke's part outside the glyph is part of the union's, so a stroke too large for
    // LOST_OUTSIDE of it to fit in the union's outside area is not measured.
    let lost: Vec<usize> = (0..strokes.len())
        .filter(|&s| {
            let area = signed_area(&strokes[s]);
            strokes[s].len() >= 3
                && area > 0.0
                && area * LOST_OUTSIDE < before.outside
                && outside_share(&strokes[s], outline, false) > LOST_OUTSIDE
        })
        .collect();
    if lost.is_empty() {
        return Vec::new();
    }
    let parts: Vec<Moments> = before
        .gaps
        .iter()
        .map(|g| Moments::of(g))
        .filter(|m| m.area >= FILL_MIN_AREA)
        .collect();
    let mut iou = before.iou;
    let mut moved = Vec::new();
    for s in lost {
        let from = Moments::of(&[&strokes[s]]);
        let (cf, sf) = (from.centroid(), from.covariance());
        let mut best: Option<(f64, Vec<Point>)> = None;
        for part in &parts {
            let ratio = part.area / from.area;
            let ct = part.centroid();
            if !(1.0 / RELOCATE_AREA..=RELOCATE_AREA).contains(&ratio)
                || (ct - cf).hypot() > RELOCATE_REACH
            {
                continue;
            }
            let Some(m) = moment_map(sf, part.covariance()) else {
                continue;
            };
            // The part may be only what the strokes round it left of the stroke: besides the
            // map onto it, the map at the stroke's own size and the move alone are tried.
            let maps = [m, Affine::scale(ratio.sqrt().recip()) * m, Affine::IDENTITY];
            for m in maps {
                let place = Affine::translate(ct.to_vec2()) * m * Affine::translate(-cf.to_vec2());
                let mapped: Vec<Point> = strokes[s].iter().map(|&p| place * p).collect();
                let clamped =
                    clamp_inside(&mapped, &snapper.glyph, &snapper.grid, &snapper.samples);
                let pushed = push_out(
                    &clamped,
                    &template.strokes[s].visible,
                    &snapper.glyph,
                    &snapper.grid,
                    &snapper.samples,
                );
                let Some(poly) = [pushed, clamped, mapped]
                    .into_iter()
                    .find(|p| fits_glyph(p, outline))
                else {
                    continue;
                };
                let old = std::mem::replace(&mut strokes[s], poly);
                let v = cover(outline.contours(), strokes, false).iou;
                let poly = std::mem::replace(&mut strokes[s], old);
                if v > best.as_ref().map_or(iou, |b| b.0) {
                    best = Some((v, poly));
                }
            }
        }
        if let Some((v, poly)) = best {
            strokes[s] = poly;
            iou = v;
            moved.push(s);
        }
    }
    moved
}

/// The area of triangle `t` inside the glyph, signed by the triangle's orientation.
fn signed_inside(t: &[Point; 3], contours: &[Polygon]) -> f64 {
    let a = signed_area(t);
    if a.abs() < 1e-9 {
        0.0
    } else if a > 0.0 {
        crate::geometry::triangle_overlap_area(t, contours)
    } else {
        -crate::geometry::triangle_overlap_area(&[t[0], t[2], t[1]], contours)
    }
}
