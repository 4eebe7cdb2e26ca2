//! The skeleton of a glyph, recovered from its outline (never from pixels): the chordal axis of a
//! constrained Delaunay triangulation of the evenly resampled outline (Prasad 1997).
//!
//! Triangles inside the glyph are classified by how many of their edges are internal (shared
//! with another inside triangle, not on the outline): *terminal* (1), *sleeve* (2), *junction*
//! (3). The axis joins the midpoints of internal edges through sleeves, meets at junction
//! centroids, and ends at the centroid of terminals. Short branches from a terminal to a junction
//! (spurs made by the outline's corners) are pruned when shorter than the stroke width there.

use crate::outline::Outline;
use crate::triangulate::triangulate_rings;
use kurbo::{Point, Vec2};
use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};

/// Outline sample spacing for the triangulation, template units.
pub const OUTLINE_STEP: f64 = 6.0;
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
    // Rounding to the grid can make two constraints meet; another spacing avoids it.
    for step in [
        OUTLINE_STEP,
        OUTLINE_STEP * 0.93,
        OUTLINE_STEP * 1.07,
        OUTLINE_STEP * 0.81,
    ] {
        if let Some(s) = skeleton_at(outline, step) {
            return s;
        }
    }
    Skeleton::default()
}

fn skeleton_at(outline: &Outline, step: f64) -> Option<Skeleton> {
    let rings = outline.resampled(step);
    // Snap to a 1/64 grid and drop repeats so that constraints never meet in a point.
    let rings: Vec<Vec<Point>> = rings
        .into_iter()
        .map(|r| {
            let mut r: Vec<Point> = r
                .into_iter()
                .map(|p| Point::new((p.x * 64.0).round() / 64.0, (p.y * 64.0).round() / 64.0))
                .collect();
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
    let tris = triangulate_rings(&refs).ok()?;
    Some(chordal_axis(&pts, &tris))
}

fn key(a: u32, b: u32) -> (u32, u32) {
    (a.min(b), a.max(b))
}

/// Chordal axis of a triangulated region.
pub fn chordal_axis(pts: &[Point], tris: &[[u32; 3]]) -> Skeleton {
    let mut edge_tris: HashMap<(u32, u32), Vec<usize>> = HashMap::default();
    for (t, tri) in tris.iter().enumerate() {
        for k in 0..3 {
            edge_tris
                .entry(key(tri[k], tri[(k + 1) % 3]))
                .or_default()
                .push(t);
        }
    }
    let internal = |a: u32, b: u32| edge_tris.get(&key(a, b)).is_some_and(|v| v.len() == 2);
    let mid = |a: u32, b: u32| pts[a as usize].midpoint(pts[b as usize]);
    // Graph nodes: internal edge midpoints (by edge key) and junction/terminal centres (by tri).
    #[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
    enum Node {
        Edge((u32, u32)),
        Centre(usize),
    }
    let mut pos: HashMap<Node, Point> = HashMap::default();
    let mut adj: HashMap<Node, Vec<Node>> = HashMap::default();
    let mut width: HashMap<Node, f64> = HashMap::default();
    let link = |a: Node, b: Node, adj: &mut HashMap<Node, Vec<Node>>| {
        adj.entry(a).or_default().push(b);
        adj.entry(b).or_default().push(a);
    };
    for (t, tri) in tris.iter().enumerate() {
        let edges: Vec<(u32, u32)> = (0..3)
            .map(|k| (tri[k], tri[(k + 1) % 3]))
            .filter(|&(a, b)| internal(a, b))
            .collect();
        let centre = Point::new(
            (pts[tri[0] as usize].x + pts[tri[1] as usize].x + pts[tri[2] as usize].x) / 3.0,
            (pts[tri[0] as usize].y + pts[tri[1] as usize].y + pts[tri[2] as usize].y) / 3.0,
        );
        for &(a, b) in &edges {
            pos.insert(Node::Edge(key(a, b)), mid(a, b));
            width.insert(
                Node::Edge(key(a, b)),
                (pts[a as usize] - pts[b as usize]).hypot(),
            );
        }
        match edges.len() {
            2 => link(
                Node::Edge(key(edges[0].0, edges[0].1)),
                Node::Edge(key(edges[1].0, edges[1].1)),
                &mut adj,
            ),
            1 | 3 => {
                let c = Node::Centre(t);
                pos.insert(c, centre);
                let w = (0..3)
                    .map(|k| (pts[tri[k] as usize] - pts[tri[(k + 1) % 3] as usize]).hypot())
                    .fold(0.0, f64::max);
                width.insert(c, w);
                adj.entry(c).or_default();
                for &(a, b) in &edges {
                    link(c, Node::Edge(key(a, b)), &mut adj);
                }
            }
            _ => {}
        }
    }
    // Prune spurs: a branch from a degree-1 node to the first node of degree ≥ 3, shorter than
    // the width there.
    let mut removed: HashSet<Node> = HashSet::default();
    let mut ends: Vec<Node> = adj
        .iter()
        .filter(|(_, v)| v.len() == 1)
        .map(|(k, _)| *k)
        .collect();
    ends.sort_by(|a, b| {
        let (pa, pb) = (pos[a], pos[b]);
        pa.x.total_cmp(&pb.x).then(pa.y.total_cmp(&pb.y))
    });
    for end in ends {
        let mut path = vec![end];
        let mut len = 0.0;
        let mut prev: Option<Node> = None;
        let mut cur = end;
        loop {
            let next: Vec<Node> = adj[&cur]
                .iter()
                .copied()
                .filter(|n| Some(*n) != prev && !removed.contains(n))
                .collect();
            if next.len() != 1 {
                break;
            }
            let n = next[0];
            len += (pos[&n] - pos[&cur]).hypot();
            prev = Some(cur);
            cur = n;
            if adj[&cur].iter().filter(|m| !removed.contains(m)).count() >= 3 {
                break;
            }
            path.push(cur);
        }
        let is_junction = adj[&cur].iter().filter(|m| !removed.contains(m)).count() >= 3;
        if is_junction && len < width.get(&cur).copied().unwrap_or(0.0) {
            removed.extend(path);
        }
    }
    // Trim free ends: near a stroke's end the midpoints drift towards one of its corners; cut each
    // free end back by most of the stroke width, measured as the median chord along the branch.
    let mut ends: Vec<Node> = adj
        .keys()
        .copied()
        .filter(|n| {
            !removed.contains(n) && adj[n].iter().filter(|m| !removed.contains(m)).count() == 1
        })
        .collect();
    ends.sort_by(|a, b| {
        let (pa, pb) = (pos[a], pos[b]);
        pa.x.total_cmp(&pb.x).then(pa.y.total_cmp(&pb.y))
    });
    for end in ends {
        // The branch's chords, up to the first junction.
        let mut chords = Vec::new();
        {
            let (mut prev, mut cur) = (None::<Node>, end);
            loop {
                if let (Node::Edge(_), Some(w)) = (cur, width.get(&cur)) {
                    chords.push(*w);
                }
                let next: Vec<Node> = adj[&cur]
                    .iter()
                    .copied()
                    .filter(|n| Some(*n) != prev && !removed.contains(n))
                    .collect();
                if next.len() != 1 || chords.len() > 200 {
                    break;
                }
                prev = Some(cur);
                cur = next[0];
            }
        }
        chords.sort_by(|a, b| a.total_cmp(b));
        let stroke_width = chords.get(chords.len() / 2).copied().unwrap_or(0.0);
        let mut path = Vec::new();
        let mut prev: Option<Node> = None;
        let mut cur = end;
        let mut len = 0.0;
        loop {
            let live_next: Vec<Node> = adj[&cur]
                .iter()
                .copied()
                .filter(|n| Some(*n) != prev && !removed.contains(n))
                .collect();
            let deg = adj[&cur].iter().filter(|m| !removed.contains(m)).count();
            if deg > 2 || live_next.len() != 1 {
                break;
            }
            if len >= 0.75 * stroke_width {
                break;
            }
            path.push(cur);
            let n = live_next[0];
            len += (pos[&n] - pos[&cur]).hypot();
            prev = Some(cur);
            cur = n;
        }
        // Keep at least the node where trimming stopped.
        removed.extend(path);
    }
    // Walk the remaining graph into branches (polylines between nodes of degree ≠ 2).
    let live = |n: &Node| !removed.contains(n);
    let degree = |n: &Node| adj[n].iter().filter(|m| live(m)).count();
    let mut visited: HashSet<(Node, Node)> = HashSet::default();
    let mut nodes: Vec<Node> = adj.keys().copied().filter(|n| live(n)).collect();
    nodes.sort_by(|a, b| {
        let (pa, pb) = (pos[a], pos[b]);
        pa.x.total_cmp(&pb.x).then(pa.y.total_cmp(&pb.y))
    });
    let mut branches = Vec::new();
    for start in nodes
        .iter()
        .copied()
        .filter(|n| degree(n) != 2)
        .chain(nodes.iter().copied())
    {
        for &first in adj[&start].iter().filter(|m| live(m)) {
            if visited.contains(&(start, first)) {
                continue;
            }
            let mut line = vec![pos[&start]];
            let (mut prev, mut cur) = (start, first);
            visited.insert((prev, cur));
            visited.insert((cur, prev));
            loop {
                line.push(pos[&cur]);
                if degree(&cur) != 2 || cur == start {
                    break;
                }
                let Some(&next) = adj[&cur].iter().find(|m| live(m) && **m != prev) else {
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
    for (n, p) in &pos {
        if live(n) && degree(n) == 0 {
            branches.push(vec![*p]);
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
        Outline {
            contours: rings
                .into_iter()
                .map(|r| r.into_iter().map(|(x, y)| Point::new(x, y)).collect())
                .collect(),
        }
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
}
