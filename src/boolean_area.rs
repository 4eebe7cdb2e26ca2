//! Exact areas of boolean combinations of two polygon sets, and the parts of a region a set
//! leaves uncovered, without a polygon overlay: what the reconstruction IoU, the gaps that
//! `fill_gaps` fills and the "outside the glyph" checks need, at a fraction of an overlay's
//! cost.
//!
//! By Green's theorem a region's area is ½∮ (x dy − y dx) over its boundary. The boundary of a
//! region defined by the winding numbers of the two sets — {w_A ≠ 0} for A's union (non-zero
//! fill), {w_A ≠ 0 ∧ w_B ≠ 0} for the intersection, {w_A = 0 ∧ w_B ≠ 0} for the gaps — is made
//! of the pieces of the input edges, split where edges cross, across which that predicate
//! changes. So each piece P→Q adds ½·cross(P, Q)·([f(left)] − [f(right)]) to the area; the
//! gaps' pieces are linked into contours at the points where they meet.
//!
//! The winding numbers beside every piece come from walking each ring in order: just right of
//! an edge they change by ±1 where it crosses another edge (the crossed edge's set, by the side
//! it comes from), and not at a vertex, where the right-hand sides of the edges before and after
//! are one wedge. One ray cast per ring, from the middle of its longest piece, gives their values
//! there; left of an edge its own set's winding is one more than right of it. The second set is
//! a union (a glyph's outline), so its own winding is 0 right of its edges and 1 left of them,
//! and its edges are never tested against each other.
//!
//! Inputs in special position (a vertex on another edge, collinear overlapping edges, a vertex
//! shared by two polygons, as snapping onto the same outline makes them) would break that count,
//! so every vertex is first moved by its own deterministic offset of at most `JITTER` (1e-7) units.
//! That changes an area by about the perimeter times the offset (below 1e-9 of a glyph's area).
//! Where two edges cross, both are split at one computed point, so that the two sides of a
//! sliver (edges crossing at a shallow angle) cancel. Crossings are decided with exact
//! orientation predicates (`robust`), so the decisions agree with each other. A ring whose
//! winding numbers do not come back to their start when it closes, or a gap contour that does
//! not close (crossings that nearly coincide, ordered differently along two edges), makes the
//! result `None`, and callers fall back to an overlay.

use crate::geometry::{signed_area, Polygon};
use kurbo::Point;

/// The largest offset a vertex is moved by before its areas are measured (template units).
const JITTER: f64 = 1e-7;

/// The two sets of an area computation.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Set {
    A,
    B,
}

struct Edge {
    a: Point,
    b: Point,
    set: Set,
    ring: u32,
}

/// What [`measure`] finds.
pub struct Measure {
    /// The area of `a`'s union (non-zero fill).
    pub union_a: f64,
    /// The area of its intersection with the region `b`.
    pub inter: f64,
    /// If asked for, the parts of `b` that `a` leaves uncovered, as shapes (an outer contour
    /// counter-clockwise, then its holes clockwise).
    pub gaps: Vec<Vec<Polygon>>,
}

/// Areas of `a`'s union (non-zero fill) and of its intersection with the region `b`, in that
/// order. `b` must be a union already, as [`crate::geometry::union`] makes it and
/// [`crate::outline::Outline`] holds a glyph: contours that neither cross nor overlap, holes
/// reversed, so that every edge of `b` has the region on its left and nothing on its right.
/// Then `b`'s edges need not be tested against each other, nor its winding followed along
/// them. `None` if the walk found its crossing decisions inconsistent (see the module's
/// documentation).
pub fn union_and_intersection<P: AsRef<[Point]>, Q: AsRef<[Point]>>(
    a: &[P],
    b: &[Q],
) -> Option<(f64, f64)> {
    measure(a, b, false).map(|m| (m.union_a, m.inter))
}

/// The area of the simple polygon `p` inside the region `b` (a union, as for
/// [`union_and_intersection`]). `p`'s edges are not tested against each other: a simple
/// polygon's edges meet only where they join, so this is the intersection
/// [`union_and_intersection`] gives, except where two of `p`'s edges pass within the jitter
/// (`JITTER`) of each other and the jitter makes them cross: the full measure counts that tiny
/// loop, this one does not (the areas differ in their last digits; AR PL SungtiL GB's mean
/// reconstruction IoU moved by 0.0001). The caller must know `p` to be simple
/// ([`crate::simple::is_simple`]); for a polygon that crosses itself the result is not its
/// non-zero area.
pub fn simple_inside_area<Q: AsRef<[Point]>>(p: &[Point], b: &[Q]) -> Option<f64> {
    with_scratch(|scratch| measure_with(&[p], b, false, true, scratch)).map(|m| m.inter)
}

/// As [`union_and_intersection`], and if `gaps`, also the parts of `b` that `a` does not cover,
/// linked up from the same pieces (the gap's boundary is where w_A = 0 ∧ w_B ≠ 0 changes).
pub fn measure<P: AsRef<[Point]>, Q: AsRef<[Point]>>(
    a: &[P],
    b: &[Q],
    gaps: bool,
) -> Option<Measure> {
    with_scratch(|scratch| measure_with(a, b, gaps, false, scratch))
}

/// Runs `f` with this thread's [`Scratch`]: the buffers are taken for the call and put back
/// after it (a call that panics leaves fresh ones behind).
fn with_scratch<R>(f: impl FnOnce(&mut Scratch) -> R) -> R {
    let mut scratch = SCRATCH.take();
    let r = f(&mut scratch);
    SCRATCH.set(scratch);
    r
}

thread_local! {
    /// Each thread's [`Scratch`] for [`measure`].
    static SCRATCH: std::cell::Cell<Scratch> = std::cell::Cell::new(Scratch::default());
}

/// [`measure`]'s working buffers, kept between calls: it is called tens of times per glyph
/// (every candidate stroke is measured against the glyph), and allocating them afresh each
/// time cost more than the arithmetic of a small measure.
#[derive(Default)]
struct Scratch {
    edges: Vec<Edge>,
    rings: Vec<std::ops::Range<usize>>,
    pts: Vec<Point>,
    order: Vec<u128>,
    active: [Vec<Vec<Active>>; 2],
    near: Vec<(u32, u32)>,
    crossings: Vec<Crossing>,
    /// The crossings dealt out by edge, before they are swapped into `crossings`.
    dealt: Vec<Crossing>,
    /// Where each edge's next crossing goes in `dealt`.
    cursor: Vec<usize>,
    first: Vec<usize>,
    boxes: Vec<(f64, f64, f64, f64)>,
}

/// `a_simple`: `a` is one simple ring, whose edges need not be tested against each other.
fn measure_with<P: AsRef<[Point]>, Q: AsRef<[Point]>>(
    a: &[P],
    b: &[Q],
    gaps: bool,
    a_simple: bool,
    scratch: &mut Scratch,
) -> Option<Measure> {
    let Scratch {
        edges,
        rings,
        pts,
        order,
        active,
        near,
        crossings,
        dealt,
        cursor,
        first,
        boxes,
    } = scratch;
    edges.clear();
    // Each ring's edges, in order, as a range of `edges`.
    rings.clear();
    let sets = a
        .iter()
        .map(|p| (Set::A, p.as_ref()))
        .chain(b.iter().map(|p| (Set::B, p.as_ref())));
    for (set, poly) in sets {
        let r = rings.len() as u32;
        pts.clear();
        for &p in poly {
            if pts.last() != Some(&p) {
                pts.push(p);
            }
        }
        while pts.len() > 1 && pts.first() == pts.last() {
            pts.pop();
        }
        if pts.len() < 3 {
            continue;
        }
        for (k, p) in pts.iter_mut().enumerate() {
            *p += jitter((r as u64) << 32 | k as u64);
        }
        let start = edges.len();
        let n = pts.len();
        edges.extend((0..n).map(|k| Edge {
            a: pts[k],
            b: pts[(k + 1) % n],
            set,
            ring: r,
        }));
        rings.push(start..edges.len());
    }
    if edges.is_empty() {
        return Some(Measure {
            union_a: 0.0,
            inter: 0.0,
            gaps: Vec::new(),
        });
    }
    let adjacent = |i: usize, j: usize| {
        let (ei, ej) = (&edges[i], &edges[j]);
        if ei.ring != ej.ring {
            return false;
        }
        let r = &rings[ei.ring as usize];
        let n = r.len();
        let (ki, kj) = (i - r.start, j - r.start);
        (ki + 1) % n == kj || (kj + 1) % n == ki
    };

    // Every crossing, from a sweep in x: each edge is tested against the earlier edges whose
    // x-range it meets. Only B's edges within A's bounding box can cross A's.
    let min_x = |e: &Edge| e.a.x.min(e.b.x);
    let max_x = |e: &Edge| e.a.x.max(e.b.x);
    let (ax0, ay0, ax1, ay1) =
        crate::geometry::bbox(edges.iter().filter(|e| e.set == Set::A).map(|e| &e.a));
    order.clear();
    order.extend(
        edges
            .iter()
            .enumerate()
            .filter(|(_, e)| {
                e.set == Set::A
                    || (max_x(e) >= ax0
                        && min_x(e) <= ax1
                        && e.a.y.max(e.b.y) >= ay0
                        && e.a.y.min(e.b.y) <= ay1)
            })
            .map(|(k, e)| (crate::geometry::total_key(min_x(e)) as u128) << 32 | k as u128),
    );
    // By left end, then index: one integer sort of the two packed (the index in the low bits).
    order.sort_unstable();
    crossings.clear();
    // The edges of each set whose x-range reaches the sweep, with that range's end and their
    // y-range, kept beside the index so that most pairs are rejected without reading the edge.
    // They are filed in horizontal bands, each edge in every band its y-range meets, so that an
    // edge is tested only against those near it in y; a pair is taken up in the first band
    // both meet, and the pairs of one edge in the order the edges entered the sweep, so that
    // the crossings (and the nodes they are numbered by) come in the order one list would give.
    let bands = Bands::new(order.iter().map(|&v| &edges[v as u32 as usize]));
    for lists in active.iter_mut() {
        lists.resize_with(lists.len().max(bands.count), Vec::new);
        for list in &mut lists[..bands.count] {
            list.clear();
        }
    }
    for (rank, &v) in order.iter().enumerate() {
        let i = v as u32;
        let ei = &edges[i as usize];
        let x = min_x(ei);
        let (y0, y1) = (ei.a.y.min(ei.b.y), ei.a.y.max(ei.b.y));
        let (lo, hi) = (bands.of(y0), bands.of(y1));
        for set in [Set::A, Set::B] {
            if set == ei.set && (set == Set::B || a_simple) {
                continue;
            }
            near.clear();
            for (b, list) in active[set as usize][lo..=hi].iter_mut().enumerate() {
                list.retain(|a| a.end >= x);
                for a in list.iter() {
                    if a.y1 < y0 || a.y0 > y1 || a.lo.max(lo) != lo + b {
                        continue;
                    }
                    near.push((a.rank, a.edge));
                }
            }
            near.sort_unstable();
            for &(_, j) in near.iter() {
                let ej = &edges[j as usize];
                let (o1, o2) = (orient(ei.a, ei.b, ej.a), orient(ei.a, ei.b, ej.b));
                if (o1 > 0.0) == (o2 > 0.0) {
                    continue;
                }
                let (o3, o4) = (orient(ej.a, ej.b, ei.a), orient(ej.a, ej.b, ei.b));
                if (o3 > 0.0) == (o4 > 0.0) || adjacent(i as usize, j as usize) {
                    continue;
                }
                let (di, dj) = (ei.b - ei.a, ej.b - ej.a);
                let den = di.cross(dj);
                let ti = ((ej.a - ei.a).cross(dj) / den).clamp(0.0, 1.0);
                // Both edges' pieces end at the one point: where two edges cross at a shallow
                // angle (one side of a sliver, as snapping makes them) the point is placed
                // poorly along them, but the pieces' areas then still cancel.
                let p = ei.a.lerp(ei.b, ti);
                let tj = ((p - ej.a).dot(dj) / dj.hypot2()).clamp(0.0, 1.0);
                // Walking along i across j: from j's right to its left (+1) when j comes from
                // i's left, since then j points to i's right.
                let node = (edges.len() + crossings.len() / 2) as u32;
                crossings.push((i, ti, p, ej.set, if o1 > 0.0 { 1 } else { -1 }, node));
                crossings.push((j, tj, p, ei.set, if o3 > 0.0 { 1 } else { -1 }, node));
            }
        }
        let entry = Active {
            end: max_x(ei),
            y0,
            y1,
            lo,
            rank: rank as u32,
            edge: i,
        };
        for list in &mut active[ei.set as usize][lo..=hi] {
            list.push(entry);
        }
    }
    // Each edge's crossings, as a range of `crossings`, sorted by their parameter along it
    // (ties in the order they were found): counted by edge, dealt out in that order, and each
    // edge's few sorted stably, which gives what one stable sort of them all by edge and
    // parameter gives, in linear time.
    first.clear();
    first.resize(edges.len() + 1, 0);
    for c in crossings.iter() {
        first[c.0 as usize + 1] += 1;
    }
    for k in 0..edges.len() {
        first[k + 1] += first[k];
    }
    cursor.clear();
    cursor.extend_from_slice(&first[..edges.len()]);
    // Sized to take them; every entry is overwritten below.
    dealt.clear();
    dealt.extend_from_slice(crossings);
    for c in crossings.iter() {
        let at = &mut cursor[c.0 as usize];
        dealt[*at] = *c;
        *at += 1;
    }
    std::mem::swap(crossings, dealt);
    for k in 0..edges.len() {
        crossings[first[k]..first[k + 1]].sort_by(|x, y| x.1.total_cmp(&y.1));
    }

    let origin = edges[0].a;
    // Each ring's bounding box, so that a ray skips the rings it cannot cross.
    boxes.clear();
    boxes.extend(
        rings
            .iter()
            .map(|r| crate::geometry::bbox(edges[r.clone()].iter().map(|e| &e.a))),
    );
    let (mut union_a, mut inter) = (0.0, 0.0);
    // The gaps' boundary pieces, directed with the gap on their left: (from, start node, end
    // node); a ring vertex is the node numbered by the edge it ends.
    let mut gap_pieces: Vec<(Point, u32, u32)> = Vec::new();
    for ring in rings.iter() {
        // The windings are counted from the ring's longest piece, the one least affected by
        // how precisely the crossings are placed along it.
        let mut w = [0i32; 2];
        let mut longest: Option<(f64, usize, Point, [i32; 2])> = None;
        each_piece(ring, edges, crossings, first, |piece| {
            let (e, from, to, change, ..) = piece;
            let len = (to - from).hypot2();
            if longest.is_none_or(|l| len > l.0) {
                longest = Some((len, e, from.midpoint(to), w));
            }
            if let Some((set, d)) = change {
                w[set as usize] += d;
            }
        });
        let (_, e, m, at) = longest.expect("a ring has edges");
        // Right of B's own edges, w_B is 0 (B is a union), and its edges are not tested
        // against each other.
        let right = winding_right_of(edges, rings, boxes, e, m, edges[e].set == Set::A);
        let start = [right[0] - at[0], right[1] - at[1]];
        let mut w = start;
        each_piece(ring, edges, crossings, first, |piece| {
            let (e, from, to, change, from_node, to_node) = piece;
            let left = match edges[e].set {
                Set::A => [w[0] + 1, w[1]],
                Set::B => [w[0], w[1] + 1],
            };
            let cross = 0.5 * (from - origin).cross(to - origin);
            let in_union = |w: [i32; 2]| (w[0] != 0) as i32;
            let in_inter = |w: [i32; 2]| (w[0] != 0 && w[1] != 0) as i32;
            union_a += cross * (in_union(left) - in_union(w)) as f64;
            inter += cross * (in_inter(left) - in_inter(w)) as f64;
            if gaps {
                let in_gap = |w: [i32; 2]| w[0] == 0 && w[1] != 0;
                match (in_gap(left), in_gap(w)) {
                    (true, false) => gap_pieces.push((from, from_node, to_node)),
                    (false, true) => gap_pieces.push((to, to_node, from_node)),
                    _ => {}
                }
            }
            if let Some((set, d)) = change {
                w[set as usize] += d;
            }
        });
        if w != start {
            return None;
        }
    }
    let gaps = if gaps {
        link_gaps(gap_pieces)?
    } else {
        Vec::new()
    };
    Some(Measure {
        union_a,
        inter,
        gaps,
    })
}

/// A crossing found by [`measure`]'s sweep, once for each of its two edges: (edge, parameter
/// along it, point, set crossed, winding change, node); the node names the crossing point, the
/// same for both edges, so that the gaps' contours can be linked up there.
type Crossing = (u32, f64, Point, Set, i32, u32);

/// A piece of a ring between crossings: its edge, its ends, the winding change met at its end
/// (none at the edge's own end) and its two nodes.
type Piece = (usize, Point, Point, Option<(Set, i32)>, u32, u32);

/// Calls `f` on each piece of `ring` in order; `crossings` are sorted by edge and parameter,
/// edge `e`'s being `crossings[first[e]..first[e + 1]]`. A ring vertex is the node numbered by
/// the edge it ends.
fn each_piece(
    ring: &std::ops::Range<usize>,
    edges: &[Edge],
    crossings: &[Crossing],
    first: &[usize],
    mut f: impl FnMut(Piece),
) {
    for e in ring.clone() {
        let before = (if e == ring.start { ring.end - 1 } else { e - 1 }) as u32;
        let (mut from, mut from_node) = (edges[e].a, before);
        for c in &crossings[first[e]..first[e + 1]] {
            f((e, from, c.2, Some((c.3, c.4)), from_node, c.5));
            (from, from_node) = (c.2, c.5);
        }
        f((e, from, edges[e].b, None, from_node, e as u32));
    }
}

/// An edge in the sweep of [`measure`]: where its x-range ends, its y-range, the first band it
/// is filed in, when it entered the sweep, and its index.
#[derive(Clone, Copy)]
struct Active {
    end: f64,
    y0: f64,
    y1: f64,
    lo: usize,
    rank: u32,
    edge: u32,
}

/// Equal horizontal bands over the y-range of a set of edges, about one for every 32 edges
/// (at most 64).
struct Bands {
    y0: f64,
    scale: f64,
    count: usize,
}

impl Bands {
    fn new<'a>(edges: impl Iterator<Item = &'a Edge>) -> Bands {
        let (mut y0, mut y1, mut n) = (f64::INFINITY, f64::NEG_INFINITY, 0usize);
        for e in edges {
            y0 = y0.min(e.a.y.min(e.b.y));
            y1 = y1.max(e.a.y.max(e.b.y));
            n += 1;
        }
        let count = (n / 32).clamp(1, 64);
        let span = y1 - y0;
        let scale = if span > 0.0 { count as f64 / span } else { 0.0 };
        Bands { y0, scale, count }
    }

    /// The band holding height `y` (the first or last for heights beyond the range).
    fn of(&self, y: f64) -> usize {
        let b = (y - self.y0) * self.scale;
        if b > 0.0 {
            (b as usize).min(self.count - 1)
        } else {
            0
        }
    }
}

/// The gaps' contours from their boundary pieces (each directed with the gap on its left, and
/// named by the nodes it runs between): each piece is followed by one that starts where it
/// ends, until the contour closes; then every hole (a clockwise contour) goes with the smallest
/// counter-clockwise contour around it. `None` if a contour does not close.
fn link_gaps(pieces: Vec<(Point, u32, u32)>) -> Option<Vec<Vec<Polygon>>> {
    let mut by_start: Vec<u32> = (0..pieces.len() as u32).collect();
    by_start.sort_unstable_by_key(|&k| pieces[k as usize].1);
    let starting_at = |node: u32| {
        let lo = by_start.partition_point(|&k| pieces[k as usize].1 < node);
        let hi = by_start.partition_point(|&k| pieces[k as usize].1 <= node);
        &by_start[lo..hi]
    };
    let mut used = vec![false; pieces.len()];
    let mut contours: Vec<Polygon> = Vec::new();
    for k in 0..pieces.len() {
        if used[k] {
            continue;
        }
        let mut contour = Vec::new();
        let mut cur = k;
        loop {
            used[cur] = true;
            contour.push(pieces[cur].0);
            let end = pieces[cur].2;
            match starting_at(end).iter().find(|&&n| !used[n as usize]) {
                Some(&next) => cur = next as usize,
                None if end == pieces[k].1 => break,
                None => return None,
            }
        }
        contours.push(contour);
    }
    let (outer, holes): (Vec<Polygon>, Vec<Polygon>) =
        contours.into_iter().partition(|c| signed_area(c) > 0.0);
    let area: Vec<f64> = outer.iter().map(|c| signed_area(c)).collect();
    // A contour's winding number is 0 round a point outside its bounding box: the boxes
    // spare most of the winding counts (a glyph's gaps are many and small).
    let boxes: Vec<_> = outer.iter().map(crate::geometry::bbox).collect();
    let around: Vec<Option<usize>> = holes
        .iter()
        .map(|c| {
            let probe = c[0].midpoint(c[1 % c.len()]);
            (0..outer.len())
                .filter(|&o| {
                    crate::geometry::box_holds(boxes[o], probe)
                        && crate::triangulate::winding(&[&outer[o]], probe) != 0
                })
                .min_by(|&x, &y| area[x].total_cmp(&area[y]))
        })
        .collect();
    let mut shapes: Vec<Vec<Polygon>> = outer.into_iter().map(|c| vec![c]).collect();
    for (hole, o) in holes.into_iter().zip(around) {
        if let Some(o) = o {
            shapes[o].push(hole);
        }
    }
    Some(shapes)
}

/// Winding numbers of sets A and B just right of edge `e` at its point `m` (B's left at 0 unless
/// `count_b`): a ray from `m` along the axis direction nearest to the edge's right normal,
/// counting the edges it crosses (all but `e`), +1 for each crossing it from right to left.
/// A ring whose bounding box (`boxes`) the ray's line misses, or which lies wholly behind `m`,
/// is skipped: each of its edges would be rejected by the same test.
fn winding_right_of(
    edges: &[Edge],
    rings: &[std::ops::Range<usize>],
    boxes: &[(f64, f64, f64, f64)],
    e: usize,
    m: Point,
    count_b: bool,
) -> [i32; 2] {
    let d = edges[e].b - edges[e].a;
    // The right normal is (d.y, −d.x); `axis` is the nearest of ±x, ±y.
    let (u, along_x) = if d.y.abs() >= d.x.abs() {
        (kurbo::Vec2::new(d.y.signum(), 0.0), true)
    } else {
        (kurbo::Vec2::new(0.0, -d.x.signum()), false)
    };
    let ahead = m + u;
    let cm = if along_x { m.y } else { m.x };
    let lm = if along_x { m.x * u.x } else { m.y * u.y };
    let mut w = [0i32; 2];
    for (ring, &(x0, y0, x1, y1)) in rings.iter().zip(boxes) {
        let (c0, c1, l0, l1) = if along_x {
            (y0, y1, x0 * u.x, x1 * u.x)
        } else {
            (x0, x1, y0 * u.y, y1 * u.y)
        };
        if c1 < cm || c0 > cm || l0.max(l1) < lm || (!count_b && edges[ring.start].set == Set::B) {
            continue;
        }
        for k in ring.clone() {
            let edge = &edges[k];
            if k == e {
                continue;
            }
            let (a, b) = (edge.a, edge.b);
            // Cheap rejection: the edge must reach the ray's line and lie partly ahead of m.
            let (ca, cb, la, lb) = if along_x {
                (a.y, b.y, a.x * u.x, b.x * u.x)
            } else {
                (a.x, b.x, a.y * u.y, b.y * u.y)
            };
            if ca.max(cb) < cm || ca.min(cb) > cm || la.max(lb) < lm {
                continue;
            }
            let (sa, sb) = (orient(m, ahead, a), orient(m, ahead, b));
            if (sa > 0.0) == (sb > 0.0) {
                continue;
            }
            // a → b crosses the ray's line from its right (sa ≤ 0) to its left, or back.
            let right_to_left = sb > 0.0;
            let o = orient(a, b, m);
            let is_ahead = if right_to_left { o > 0.0 } else { o < 0.0 };
            if is_ahead {
                w[edge.set as usize] += if right_to_left { 1 } else { -1 };
            }
        }
    }
    w
}

/// Exact orientation of c against the line a → b: positive to its left.
fn orient(a: Point, b: Point, c: Point) -> f64 {
    let p = |q: Point| robust::Coord { x: q.x, y: q.y };
    robust::orient2d(p(a), p(b), p(c))
}

/// The offset a vertex with the key `key` is moved by: a hash of it (splitmix64), at most
/// [`JITTER`] a side.
fn jitter(key: u64) -> kurbo::Vec2 {
    let mut z = key.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    let unit = |bits: u64| (bits as f64 / (1u64 << 32) as f64) * 2.0 - 1.0;
    kurbo::Vec2::new(unit(z >> 32), unit(z & 0xFFFF_FFFF)) * JITTER
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{filled_area, intersection_area, rect};

    /// Checks the areas (and the gaps' area, if they were linked up: returns whether they were)
    /// against the overlay's.
    fn check(a: &[Polygon], b: &[Polygon]) -> bool {
        let (u, i) = union_and_intersection(a, b).expect("consistent");
        let (u0, i0) = (filled_area(a), intersection_area(a, b));
        // The overlay rounds to its integer grid; the jitter moves each edge by up to
        // JITTER·√2 sideways.
        let perimeter: f64 = a
            .iter()
            .chain(b)
            .map(|r| {
                (0..r.len())
                    .map(|k| (r[(k + 1) % r.len()] - r[k]).hypot())
                    .sum::<f64>()
            })
            .sum();
        let tol = 1e-6 * (1.0 + u0) + 2.0 * JITTER * perimeter;
        assert!((u - u0).abs() < tol, "union {u} against the overlay's {u0}");
        assert!(
            (i - i0).abs() < tol,
            "intersection {i} against the overlay's {i0}"
        );
        // Linking the gaps' contours up can fail where crossings nearly coincide (then the
        // caller's overlay gives them); where it succeeds, they are the region less the union.
        let Some(m) = measure(a, b, true) else {
            return false;
        };
        let gap_area: f64 = m.gaps.iter().flatten().map(|r| signed_area(r)).sum();
        let expected = crate::geometry::net_area(b) - i0;
        assert!(
            (gap_area - expected).abs() < tol,
            "gaps {gap_area} against {expected}"
        );
        true
    }

    /// Cases in special position, which the jitter must resolve: shared edges and vertices,
    /// identical polygons, a polygon touching the other's boundary from inside, a hole, a
    /// clockwise (negative) ring, a bow-tie crossing itself.
    #[test]
    fn special_positions_agree_with_the_overlay() {
        let sq = rect(0.0, 0.0, 10.0, 10.0);
        let mut hole = rect(3.0, 3.0, 7.0, 7.0);
        hole.reverse();
        let cases: Vec<(Vec<Polygon>, Vec<Polygon>)> = vec![
            (vec![sq.clone()], vec![sq.clone()]),
            (
                vec![sq.clone(), sq.clone()],
                vec![rect(5.0, 0.0, 15.0, 10.0)],
            ),
            (
                vec![rect(0.0, 0.0, 5.0, 10.0), rect(5.0, 0.0, 10.0, 10.0)],
                vec![sq.clone()],
            ),
            (
                vec![rect(0.0, 0.0, 5.0, 5.0)],
                vec![sq.clone(), hole.clone()],
            ),
            (
                vec![rect(2.0, 2.0, 8.0, 8.0)],
                vec![sq.clone(), hole.clone()],
            ),
            (
                vec![rect(3.0, 3.0, 7.0, 7.0)],
                vec![sq.clone(), hole.clone()],
            ),
            (vec![rect(10.0, 0.0, 20.0, 10.0)], vec![sq.clone()]),
            (vec![rect(10.0, 10.0, 20.0, 20.0)], vec![sq.clone()]),
            (vec![hole.clone()], vec![sq.clone()]),
            (
                vec![[(0.0, 0.0), (10.0, 10.0), (10.0, 0.0), (0.0, 10.0)]
                    .map(|(x, y)| Point::new(x, y))
                    .to_vec()],
                vec![rect(0.0, 0.0, 10.0, 5.0)],
            ),
            (vec![], vec![sq.clone()]),
            (vec![sq.clone()], vec![]),
        ];
        for (a, b) in &cases {
            assert!(check(a, b), "gaps linked up");
        }
    }

    /// The gaps are the region less the union: same area as the overlay's difference, every
    /// point of a gap inside the region and outside every polygon, holes inside their outer
    /// contour.
    #[test]
    fn gaps_are_the_region_less_the_union() {
        let region = crate::geometry::test_region();
        // Two crossing bars over the square and its hole, an island in the square's lower left
        // and a bar sharing the separate bar's left side.
        let a = vec![
            rect(0.0, 40.0, 100.0, 60.0),
            rect(40.0, 0.0, 60.0, 100.0),
            rect(10.0, 10.0, 20.0, 20.0),
            rect(120.0, 0.0, 130.0, 50.0),
        ];
        let m = measure(&a, &region, true).expect("consistent");
        let gap_area: f64 = m.gaps.iter().flatten().map(|r| signed_area(r)).sum();
        let expected = crate::geometry::net_area(&region) - intersection_area(&a, &region);
        assert!(
            (gap_area - expected).abs() < 1e-4,
            "{gap_area} vs {expected}"
        );
        let with_hole = m.gaps.iter().filter(|g| g.len() == 2).count();
        assert_eq!(with_hole, 1, "the island is a hole of the lower-left gap");
        for g in &m.gaps {
            assert!(signed_area(&g[0]) > 0.0 && g[1..].iter().all(|h| signed_area(h) < 0.0));
            let rings: Vec<&[Point]> = g.iter().map(|r| r.as_slice()).collect();
            for probe in [
                Point::new(5.0, 5.0),
                Point::new(25.0, 25.0),
                Point::new(135.0, 25.0),
            ] {
                if crate::triangulate::winding(&rings, probe) != 0 {
                    assert!(a
                        .iter()
                        .all(|p| crate::triangulate::winding(&[p], probe) == 0));
                }
            }
        }
        let gap_at = |p: Point| {
            m.gaps.iter().any(|g| {
                let rings: Vec<&[Point]> = g.iter().map(|r| r.as_slice()).collect();
                crate::triangulate::winding(&rings, p) != 0
            })
        };
        assert!(gap_at(Point::new(5.0, 5.0)) && gap_at(Point::new(135.0, 25.0)));
        assert!(!gap_at(Point::new(15.0, 15.0)) && !gap_at(Point::new(50.0, 50.0)));
        assert!(gap_at(Point::new(65.0, 75.0)), "above the hole");
        assert!(!gap_at(Point::new(65.0, 35.0)), "the hole is no gap");
    }

    /// A xorshift generator from `seed`: each call gives a number below its argument.
    fn below(mut state: u64) -> impl FnMut(u64) -> u64 {
        move |n: u64| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state % n
        }
    }

    /// Random polygons on a coarse grid, so that vertices, edges and whole sides often coincide,
    /// several of them overlapping and crossing themselves (the region the union of such),
    /// against the overlay.
    #[test]
    fn random_polygons_agree_with_the_overlay() {
        let mut next = below(0x2545_F491_4F6C_DD1D);
        let mut linked = 0;
        for _ in 0..300 {
            let mut poly = |rings: u64| -> Vec<Polygon> {
                (0..1 + next(rings))
                    .map(|_| {
                        (0..3 + next(6))
                            .map(|_| Point::new(next(9) as f64 * 10.0, next(9) as f64 * 10.0))
                            .collect()
                    })
                    .collect()
            };
            let a = poly(4);
            let b = crate::geometry::union(&poly(3));
            linked += check(&a, &b) as usize;
        }
        // On this grid three edges often cross at one point to within the jitter; a glyph's
        // outline, whose vertices are not on a grid, needed the overlay once in 7068 covers
        // (the first 1000 hanzi of four fonts).
        assert!(linked >= 270, "gaps linked up in {linked} of 300 cases");
    }

    /// A simple polygon's area inside a region, its edges not tested against each other, is
    /// the intersection the full measure gives, on random polygons of a coarse grid (vertices
    /// often on the region's edges) that `is_simple` accepts, in either direction.
    #[test]
    fn a_simple_polygons_area_inside_is_the_full_measures() {
        let mut next = below(0x9E37_79B9_7F4A_7C15);
        let mut simple = 0;
        for _ in 0..2000 {
            let mut ring = |most: u64| -> Polygon {
                let len = 3 + next(most);
                (0..len)
                    .map(|_| Point::new(next(9) as f64 * 10.0, next(9) as f64 * 10.0))
                    .collect()
            };
            let p = ring(8);
            let rings = [ring(5), ring(5), ring(5)];
            let region: Vec<Polygon> = rings[..1 + (p.len() % 3)].to_vec();
            let region = crate::geometry::union(&region);
            if !crate::simple::is_simple(&p) || region.is_empty() {
                continue;
            }
            simple += 1;
            for p in [p.clone(), p.iter().rev().copied().collect()] {
                let full = union_and_intersection(&[&p], &region).map(|m| m.1);
                let fast = simple_inside_area(&p, &region);
                assert_eq!(fast.is_some(), full.is_some());
                if let (Some(a), Some(b)) = (fast, full) {
                    assert!((a - b).abs() < 1e-9, "{a} against {b} for {p:?}");
                }
            }
        }
        assert!(simple >= 300, "{simple} simple polygons");
    }
}
