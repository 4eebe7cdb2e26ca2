//! The skeleton of a glyph, recovered from its outline (never from pixels): the chordal axis of a
//! constrained Delaunay triangulation of the evenly resampled outline (Prasad 1997).
//!
//! Triangles inside the glyph are classified by how many of their edges are internal (shared
//! with another inside triangle, not on the outline): *terminal* (1), *sleeve* (2), *junction*
//! (3). The axis joins the midpoints of internal edges through sleeves, meets at junction
//! centroids, and ends at the centroid of terminals. Short branches from a terminal to a junction
//! (spurs made by the outline's corners) are pruned when shorter than the stroke width there.

use crate::geometry::{split_edges, Polygon};
use crate::outline::Outline;
use crate::triangulate::{on_grid, triangulate_rings_rounded};
use kurbo::{Point, Vec2};
use rustc_hash::FxHashSet as HashSet;

/// Outline sample spacing for the triangulation, template units. Measured on the first 1500
/// hanzi against 6: skeleton CPU −32 %; reconstruction IoU KaitiM 0.9913 → 0.9907,
/// WenQuanYi 0.9789 → 0.9788 (p5 0.9159 → 0.9205), SungtiL 0.9578 → 0.9576, FandolHei 0.9784 →
/// 0.9780; synthetic strong 91.80 → 92.13 %.
pub const OUTLINE_STEP: f64 = 8.0;
/// The grid the resampled outline is snapped to, points per template unit.
const GRID: f64 = 64.0;
/// Spacing of the returned skeleton points.
pub const SKELETON_STEP: f64 = 10.0;

/// A skeleton: polylines (branches) and evenly spaced points along them with their direction.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Skeleton {
    pub branches: Vec<Vec<Point>>,
    /// Points along the branches about [`SKELETON_STEP`] apart, with unit tangents.
    pub points: Vec<(Point, Vec2)>,
}

/// The chordal axis of an outline.
pub fn skeleton(outline: &Outline) -> Skeleton {
    // Rounding to the grid can make two constraints meet, and where two contours nearly touch
    // the chords of a coarse spacing can cross; another spacing, then a finer one, avoids it
    // (AR PL KaitiM GB's 悱 needs one of the finer).
    if let Some(s) = spacings().find_map(|step| skeleton_of(outline.resampled(step))) {
        return s;
    }
    // Where two contours pass closer than a chord strays from its curve, every resampling
    // crosses them (FandolKai's 菏 and 羌): the outline's own points, with long edges split,
    // follow it exactly. Contours of the union may touch in a point (WenQuanYi Zen Hei's 翠
    // and 醺): one of them gives way there.
    let mut split: Vec<Polygon> = outline
        .contours()
        .iter()
        .map(|c| {
            split_edges(c, OUTLINE_STEP)
                .into_iter()
                .map(|p| on_grid(p, GRID))
                .collect()
        })
        .collect();
    part_touching(&mut split);
    skeleton_of(split).unwrap_or_default()
}

/// The outline spacings [`skeleton`] tries in turn: [`OUTLINE_STEP`] and a little either side,
/// then the same three quarters as fine.
fn spacings() -> impl Iterator<Item = f64> {
    [OUTLINE_STEP, OUTLINE_STEP * 0.75]
        .into_iter()
        .flat_map(|base| [1.0, 0.93, 1.07, 0.81].map(|f| base * f))
}

/// Moves each point of a ring that an earlier ring has too (points on the [`GRID`]) one grid
/// step towards the middle of its neighbours, into its own ring's side of the point where the
/// two touch, so that the rings no longer share it.
fn part_touching(rings: &mut [Polygon]) {
    let mut seen: HashSet<(i64, i64)> = HashSet::default();
    let cell = |p: Point| ((p.x * GRID).round() as i64, (p.y * GRID).round() as i64);
    for ring in rings.iter_mut() {
        let n = ring.len();
        let shared: Vec<usize> = (0..n).filter(|&i| seen.contains(&cell(ring[i]))).collect();
        for i in shared {
            let (p, m) = (ring[i], ring[(i + n - 1) % n].midpoint(ring[(i + 1) % n]));
            let (d, len) = (m - p, (m - p).hypot());
            if len > 0.0 {
                ring[i] = on_grid(p + d * (1.5 / (len * GRID)), GRID);
            }
        }
        seen.extend(ring.iter().map(|&p| cell(p)));
    }
}

fn skeleton_of(rings: Vec<Polygon>) -> Option<Skeleton> {
    // Snap to a 1/64 grid and drop repeats so that constraints never meet in a point.
    let rings: Vec<Vec<Point>> = rings
        .into_iter()
        .map(|r| {
            let mut r: Vec<Point> = r.into_iter().map(|p| on_grid(p, GRID)).collect();
            r.dedup();
            while r.len() > 1 && r.first() == r.last() {
                r.pop();
            }
            r
        })
        .filter(|r| r.len() >= 3)
        .collect();
    let refs: Vec<&[Point]> = rings.iter().map(|r| r.as_slice()).collect();
    let pts: Vec<Point> = rings.iter().flatten().copied().collect();
    // On the grid, or by spade for the one glyph in a thousand whose rings the grid refuses.
    let tris = triangulate_rings_rounded(&refs, GRID).ok()?;
    Some(chordal_axis(&pts, &tris))
}

fn key(a: u32, b: u32) -> (u32, u32) {
    (a.min(b), a.max(b))
}

/// Chordal axis of a triangulated region.
///
/// The graph's nodes are the internal edges' midpoints and the junction and terminal
/// triangles' centres, numbered densely (edges first, in order of their corner indices; then
/// centres, in triangle order), so that every walk below visits them in a fixed order.
pub fn chordal_axis(pts: &[Point], tris: &[[u32; 3]]) -> Skeleton {
    // Internal edges: a triangle side that a second triangle shares. The sides are put in the
    // order of (low corner, high corner, side index) by bucketing them by their low corner (a
    // counting sort) and sorting each bucket, a corner's few sides, by the rest: the order one
    // sort of all of them gives, in linear time.
    let n = pts.len();
    let filed: Vec<(u32, (u32, u32))> = (0..tris.len() * 3)
        .map(|side| {
            let tri = tris[side / 3];
            let (a, b) = key(tri[side % 3], tri[(side % 3 + 1) % 3]);
            (a, (b, side as u32))
        })
        .collect();
    let (start, mut sides) = crate::buckets::buckets(n, filed);
    const NONE: u32 = u32::MAX;
    // Per triangle side (t·3 + k): the node of its internal edge, or NONE.
    let mut side_node = vec![NONE; tris.len() * 3];
    let mut pos: Vec<Point> = Vec::new();
    let mut width: Vec<f64> = Vec::new();
    for a in 0..n {
        let bucket = &mut sides[start[a] as usize..start[a + 1] as usize];
        bucket.sort_unstable();
        let mut i = 0;
        while i < bucket.len() {
            let mut j = i + 1;
            while j < bucket.len() && bucket[j].0 == bucket[i].0 {
                j += 1;
            }
            if j - i == 2 {
                let (pa, pb) = (pts[a], pts[bucket[i].0 as usize]);
                let id = pos.len() as u32;
                pos.push(pa.midpoint(pb));
                width.push((pa - pb).hypot());
                side_node[bucket[i].1 as usize] = id;
                side_node[bucket[i + 1].1 as usize] = id;
            }
            i = j;
        }
    }
    let edge_nodes = pos.len();
    // Adjacency: no node has more than three neighbours.
    let mut adj: Vec<([u32; 3], u8)> = vec![([NONE; 3], 0); pos.len()];
    let link = |a: u32, b: u32, adj: &mut Vec<([u32; 3], u8)>| {
        for (x, y) in [(a, b), (b, a)] {
            let e = &mut adj[x as usize];
            if (e.1 as usize) < 3 {
                e.0[e.1 as usize] = y;
                e.1 += 1;
            }
        }
    };
    for (t, tri) in tris.iter().enumerate() {
        let edges: Vec<u32> = (0..3)
            .map(|k| side_node[t * 3 + k])
            .filter(|&e| e != NONE)
            .collect();
        match edges.len() {
            2 => link(edges[0], edges[1], &mut adj),
            1 | 3 => {
                let c = pos.len() as u32;
                let [p, q, r] = tri.map(|v| pts[v as usize]);
                pos.push(Point::new((p.x + q.x + r.x) / 3.0, (p.y + q.y + r.y) / 3.0));
                width.push((p - q).hypot().max((q - r).hypot()).max((r - p).hypot()));
                adj.push(([NONE; 3], 0));
                for &e in &edges {
                    link(c, e, &mut adj);
                }
            }
            _ => {}
        }
    }
    let nbrs = |n: u32| -> &[u32] {
        let e = &adj[n as usize];
        &e.0[..e.1 as usize]
    };
    let by_position = |a: &u32, b: &u32| {
        let (pa, pb) = (pos[*a as usize], pos[*b as usize]);
        pa.x.total_cmp(&pb.x).then(pa.y.total_cmp(&pb.y))
    };
    let mut removed = vec![false; pos.len()];
    let live_degree =
        |n: u32, removed: &[bool]| nbrs(n).iter().filter(|&&m| !removed[m as usize]).count();
    // Prune spurs: a branch from a degree-1 node to the first node of degree ≥ 3, shorter than
    // the width there.
    let mut ends: Vec<u32> = (0..pos.len() as u32)
        .filter(|&n| nbrs(n).len() == 1)
        .collect();
    ends.sort_by(by_position);
    for end in ends {
        let mut path = vec![end];
        let mut len = 0.0;
        let mut prev = NONE;
        let mut cur = end;
        loop {
            let mut next = nbrs(cur)
                .iter()
                .copied()
                .filter(|&n| n != prev && !removed[n as usize]);
            let (Some(n), None) = (next.next(), next.next()) else {
                break;
            };
            len += (pos[n as usize] - pos[cur as usize]).hypot();
            prev = cur;
            cur = n;
            if live_degree(cur, &removed) >= 3 {
                break;
            }
            path.push(cur);
        }
        let is_junction = live_degree(cur, &removed) >= 3;
        if is_junction && len < width[cur as usize] {
            for n in path {
                removed[n as usize] = true;
            }
        }
    }
    // Trim free ends: near a stroke's end the midpoints drift towards one of its corners; cut each
    // free end back by most of the stroke width, measured as the median chord along the branch.
    let mut ends: Vec<u32> = (0..pos.len() as u32)
        .filter(|&n| !removed[n as usize] && live_degree(n, &removed) == 1)
        .collect();
    ends.sort_by(by_position);
    for end in ends {
        // The branch's chords (internal edges only), up to the first junction.
        let mut chords = Vec::new();
        {
            let (mut prev, mut cur) = (NONE, end);
            loop {
                if (cur as usize) < edge_nodes {
                    chords.push(width[cur as usize]);
                }
                let mut next = nbrs(cur)
                    .iter()
                    .copied()
                    .filter(|&n| n != prev && !removed[n as usize]);
                let (Some(n), None) = (next.next(), next.next()) else {
                    break;
                };
                if chords.len() > 200 {
                    break;
                }
                prev = cur;
                cur = n;
            }
        }
        chords.sort_by(|a, b| a.total_cmp(b));
        let stroke_width = chords.get(chords.len() / 2).copied().unwrap_or(0.0);
        let mut path = Vec::new();
        let mut prev = NONE;
        let mut cur = end;
        let mut len = 0.0;
        loop {
            let mut live_next = nbrs(cur)
                .iter()
                .copied()
                .filter(|&n| n != prev && !removed[n as usize]);
            let (Some(n), None) = (live_next.next(), live_next.next()) else {
                break;
            };
            if live_degree(cur, &removed) > 2 || len >= 0.75 * stroke_width {
                break;
            }
            path.push(cur);
            len += (pos[n as usize] - pos[cur as usize]).hypot();
            prev = cur;
            cur = n;
        }
        // Keep at least the node where trimming stopped.
        for n in path {
            removed[n as usize] = true;
        }
    }
    // Walk the remaining graph into branches (polylines between nodes of degree ≠ 2).
    let live = |n: u32| !removed[n as usize];
    let degree = |n: u32| live_degree(n, &removed);
    let mut visited: HashSet<(u32, u32)> = HashSet::default();
    let mut nodes: Vec<u32> = (0..pos.len() as u32).filter(|&n| live(n)).collect();
    nodes.sort_by(by_position);
    let mut branches = Vec::new();
    for start in nodes
        .iter()
        .copied()
        .filter(|&n| degree(n) != 2)
        .chain(nodes.iter().copied())
    {
        for &first in nbrs(start).iter().filter(|&&m| live(m)) {
            if visited.contains(&(start, first)) {
                continue;
            }
            let mut line = vec![pos[start as usize]];
            let (mut prev, mut cur) = (start, first);
            visited.insert((prev, cur));
            visited.insert((cur, prev));
            loop {
                line.push(pos[cur as usize]);
                if degree(cur) != 2 || cur == start {
                    break;
                }
                let Some(&next) = nbrs(cur).iter().find(|&&m| live(m) && m != prev) else {
                    break;
                };
                if visited.contains(&(cur, next)) {
                    break;
                }
                visited.insert((cur, next));
                visited.insert((next, cur));
                prev = cur;
                cur = next;
            }
            branches.push(line);
        }
    }
    for n in nodes {
        if degree(n) == 0 {
            branches.push(vec![pos[n as usize]]);
        }
    }
    let mut points = Vec::new();
    for b in &branches {
        points.extend(sample_polyline(b, SKELETON_STEP));
    }
    Skeleton { branches, points }
}

/// Points along a polyline at most `step` apart (both ends kept), with unit tangents.
pub fn sample_polyline(line: &[Point], step: f64) -> Vec<(Point, Vec2)> {
    let pts = crate::geometry::resample_open(line, step);
    let n = pts.len();
    (0..n)
        .map(|i| {
            let d = pts[(i + 1).min(n - 1)] - pts[i.saturating_sub(1)];
            let tangent = if d.hypot() > 1e-12 {
                d / d.hypot()
            } else {
                Vec2::ZERO
            };
            (pts[i], tangent)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outline(rings: Vec<Vec<(f64, f64)>>) -> Outline {
        Outline::new(
            rings
                .into_iter()
                .map(|r| r.into_iter().map(|(x, y)| Point::new(x, y)).collect())
                .collect(),
        )
    }

    #[test]
    fn a_bar_has_its_centre_line_as_axis() {
        let o = outline(vec![vec![
            (0.0, 0.0),
            (400.0, 0.0),
            (400.0, 40.0),
            (0.0, 40.0),
        ]]);
        let s = skeleton(&o);
        assert!(!s.points.is_empty());
        for (p, _) in &s.points {
            assert!((p.y - 20.0).abs() < 4.0, "{p:?} off the centre line");
        }
        let (x0, x1) = s
            .points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, (p, _)| {
                (a.0.min(p.x), a.1.max(p.x))
            });
        assert!(x0 < 30.0 && x1 > 370.0, "axis spans {x0}..{x1}");
    }

    #[test]
    fn a_cross_has_a_junction_and_four_arms() {
        let o = outline(vec![vec![
            (180.0, 0.0),
            (220.0, 0.0),
            (220.0, 180.0),
            (400.0, 180.0),
            (400.0, 220.0),
            (220.0, 220.0),
            (220.0, 400.0),
            (180.0, 400.0),
            (180.0, 220.0),
            (0.0, 220.0),
            (0.0, 180.0),
            (180.0, 180.0),
        ]]);
        let s = skeleton(&o);
        for (p, _) in &s.points {
            let on_h = (p.y - 200.0).abs() < 8.0;
            let on_v = (p.x - 200.0).abs() < 8.0;
            assert!(on_h || on_v, "{p:?} is off both bars");
        }
        // All four arms reach near their ends.
        for end in [
            Point::new(20.0, 200.0),
            Point::new(380.0, 200.0),
            Point::new(200.0, 20.0),
            Point::new(200.0, 380.0),
        ] {
            assert!(
                s.points.iter().any(|(p, _)| (*p - end).hypot() < 30.0),
                "no axis near {end:?}"
            );
        }
    }

    #[test]
    fn a_ring_has_a_closed_axis() {
        // Square ring 40 wide: axis is the square at 20 inside the outer boundary.
        let outer = vec![(0.0, 0.0), (300.0, 0.0), (300.0, 300.0), (0.0, 300.0)];
        let inner = vec![(40.0, 40.0), (40.0, 260.0), (260.0, 260.0), (260.0, 40.0)];
        let s = skeleton(&outline(vec![outer, inner]));
        for (p, _) in &s.points {
            let d = (p.x - 20.0)
                .abs()
                .min((p.x - 280.0).abs())
                .min((p.y - 20.0).abs())
                .min((p.y - 280.0).abs());
            assert!(d < 8.0, "{p:?} is off the ring's axis");
        }
    }

    /// A contour inside a slot a unit wide: every even resampling cuts across the slot's
    /// bottom and through it, so the skeleton is made from the outline's own points, where two
    /// contours that touch in a point are parted.
    #[test]
    fn a_contour_in_a_narrow_slot_still_has_a_skeleton() {
        let o = outline(vec![
            vec![
                (0.0, 0.0),
                (100.0, 0.0),
                (100.0, 100.0),
                (51.0, 100.0),
                (51.0, 60.0),
                (50.0, 60.0),
                (50.0, 100.0),
                (0.0, 100.0),
            ],
            vec![(50.2, 60.2), (50.8, 60.2), (50.8, 99.0), (50.2, 99.0)],
            // Two squares touching at a corner, as a union's contours may.
            vec![(200.0, 0.0), (250.0, 0.0), (250.0, 50.0), (200.0, 50.0)],
            vec![(250.0, 50.0), (300.0, 50.0), (300.0, 100.0), (250.0, 100.0)],
        ]);
        for step in spacings() {
            assert!(skeleton_of(o.resampled(step)).is_none(), "step {step}");
        }
        let s = skeleton(&o);
        assert!(s.points.len() >= 10, "{} points", s.points.len());
        // Its points lie in the ink: the square's or the sliver's.
        for (p, _) in &s.points {
            assert_ne!(crate::triangulate::winding(o.contours(), *p), 0, "{p:?}");
        }
    }
}
