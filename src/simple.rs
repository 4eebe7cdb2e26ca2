//! Whether polygons are simple: no two edges that are not neighbours touch or cross. The
//! stroke fit asks it of every candidate stroke ([`is_simple`]) and of every single vertex it
//! moves ([`stays_simple`]); the mesh asks it of its chords against a ring
//! ([`segment_meets_ring`]).

use kurbo::Point;

/// Whether the segment ab touches or crosses an edge of the ring `ring` (edge e runs from
/// vertex e to vertex f, the next one, the last edge back to vertex 0), leaving out the edges
/// `skip(e, f)` names: [`segments_cross`] for each edge in order, behind a bounding-box test
/// (ab's box made once) that rejects most edges at once.
pub fn segment_meets_ring(
    a: Point,
    b: Point,
    ring: &[Point],
    skip: impl Fn(usize, usize) -> bool,
) -> bool {
    let n = ring.len();
    let ab = segment_box(a, b);
    (0..n).any(|e| {
        let f = if e + 1 == n { 0 } else { e + 1 };
        !skip(e, f) && {
            let (c, d) = (ring[e], ring[f]);
            !boxes_apart(ab, c, d) && segments_cross(a, b, c, d)
        }
    })
}

/// The bounding box of the segment ab: (x min, x max, y min, y max).
fn segment_box(a: Point, b: Point) -> (f64, f64, f64, f64) {
    (a.x.min(b.x), a.x.max(b.x), a.y.min(b.y), a.y.max(b.y))
}

/// Whether the segment cd's bounding box lies clear of the box `(x0, x1, y0, y1)`.
fn boxes_apart((x0, x1, y0, y1): (f64, f64, f64, f64), c: Point, d: Point) -> bool {
    x1 < c.x.min(d.x) || c.x.max(d.x) < x0 || y1 < c.y.min(d.y) || c.y.max(d.y) < y0
}

fn segments_cross(a: Point, b: Point, c: Point, d: Point) -> bool {
    let o = |p: Point, q: Point, r: Point| (q - p).cross(r - p);
    let (d1, d2, d3, d4) = (o(c, d, a), o(c, d, b), o(a, b, c), o(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let on = |p: Point, q: Point, r: Point| {
        o(p, q, r) == 0.0
            && r.x >= p.x.min(q.x)
            && r.x <= p.x.max(q.x)
            && r.y >= p.y.min(q.y)
            && r.y <= p.y.max(q.y)
    };
    on(c, d, a) || on(c, d, b) || on(a, b, c) || on(a, b, d)
}

/// Whether a closed polygon has no two non-adjacent edges that touch or cross, and no repeated
/// points ([`no_edges_meet`] over its edges).
pub fn is_simple(poly: &[Point]) -> bool {
    let n = poly.len();
    if n < 3 {
        return false;
    }
    let edge = |i: usize| (poly[i], poly[if i + 1 == n { 0 } else { i + 1 }]);
    let neighbours = |lo: usize, hi: usize| hi == lo + 1 || (lo == 0 && hi == n - 1);
    no_edges_meet(n, edge, neighbours)
}

/// Whether closed rings are simple and apart: no two edges that are not neighbours in one ring
/// touch or cross, whether of one ring or of two, and no point repeats ([`no_edges_meet`] over
/// the rings' edges, numbered ring after ring). What a triangulation that adds no points
/// needs of its constraints.
pub fn rings_simple(rings: &[&[Point]]) -> bool {
    if rings.iter().any(|r| r.len() < 3) {
        return false;
    }
    // Edge k's ring, by the rings' first edges.
    let starts: Vec<usize> = rings
        .iter()
        .scan(0, |at, r| {
            let s = *at;
            *at += r.len();
            Some(s)
        })
        .collect();
    let total = starts
        .last()
        .map_or(0, |s| s + rings[rings.len() - 1].len());
    let ring_of = |k: usize| starts.partition_point(|&s| s <= k) - 1;
    let edge = |k: usize| {
        let r = ring_of(k);
        let (ring, i) = (rings[r], k - starts[r]);
        (ring[i], ring[if i + 1 == ring.len() { 0 } else { i + 1 }])
    };
    let neighbours = |lo: usize, hi: usize| {
        let r = ring_of(lo);
        let (first, last) = (starts[r], starts[r] + rings[r].len() - 1);
        hi <= last && (hi == lo + 1 || (lo == first && hi == last))
    };
    no_edges_meet(total, edge, neighbours)
}

/// Whether no two of `n` edges (`edge(i)`, none of zero length) touch or cross, except pairs
/// that `neighbours(lo, hi)` (lo < hi) says share a vertex by construction. The edges are swept
/// in order of their left ends, so only pairs whose x-ranges overlap are tested (about
/// O(n log n) for a stroke, where testing every pair is O(n²)); of those, pairs whose y-ranges
/// miss are rejected from the edges' stored extents, before their points are read. The answer
/// does not depend on the order of edges with equal left ends.
fn no_edges_meet(
    n: usize,
    edge: impl Fn(usize) -> (Point, Point),
    neighbours: impl Fn(usize, usize) -> bool,
) -> bool {
    /// An edge's extent and its index.
    #[derive(Clone, Copy)]
    struct Extent {
        x0: f64,
        x1: f64,
        y0: f64,
        y1: f64,
        i: usize,
    }
    let mut extents: Vec<Extent> = Vec::with_capacity(n);
    for i in 0..n {
        let (a, b) = edge(i);
        if a == b {
            return false;
        }
        extents.push(Extent {
            x0: a.x.min(b.x),
            x1: a.x.max(b.x),
            y0: a.y.min(b.y),
            y1: a.y.max(b.y),
            i,
        });
    }
    // By left end, compared as integers (IEEE total order), the index in the low bits: one
    // sort of 16-byte integers, the extents then laid out in that order.
    let mut keys: Vec<u128> = extents
        .iter()
        .map(|e| (crate::geometry::total_key(e.x0) as u128) << 64 | e.i as u128)
        .collect();
    keys.sort_unstable();
    let order: Vec<Extent> = keys.iter().map(|&k| extents[k as u64 as usize]).collect();
    for (k, e) in order.iter().enumerate() {
        let (a, b) = edge(e.i);
        for f in &order[k + 1..] {
            if f.x0 > e.x1 {
                break;
            }
            // The x-ranges overlap (f starts within e), so where the y-ranges do too this is
            // the bounding-box test of `segment_meets_ring` passed.
            if f.y0 > e.y1 || f.y1 < e.y0 {
                continue;
            }
            if neighbours(e.i.min(f.i), e.i.max(f.i)) {
                continue;
            }
            let (c, d) = edge(f.i);
            if segments_cross(a, b, c, d) {
                return false;
            }
        }
    }
    true
}

/// Whether the simple polygon `poly` stays simple with vertex `v` moved to `q`: only the two
/// edges at `v` change, so only they are tested, against every edge they do not share a vertex
/// with (O(n) where [`is_simple`] is O(n²)).
pub fn stays_simple(poly: &[Point], v: usize, q: Point) -> bool {
    let n = poly.len();
    let (prev, next) = (poly[(v + n - 1) % n], poly[(v + 1) % n]);
    if poly.contains(&q) {
        return false;
    }
    let crosses = |a: Point, b: Point, skip: [usize; 3]| {
        segment_meets_ring(a, b, poly, |j, _| skip.contains(&j))
    };
    // Edge j runs from vertex j to j + 1; the new edges are v − 1 → v and v → v + 1.
    let (e1, e2) = ((v + n - 1) % n, v);
    n == 3
        || !(crosses(prev, q, [(v + n - 2) % n, e1, e2]) || crosses(q, next, [e1, e2, (v + 1) % n]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::numbers;

    /// Whether segments ab and cd touch or cross, pair by pair: the reference the sweeps are
    /// checked against.
    fn segments_meet(a: Point, b: Point, c: Point, d: Point) -> bool {
        !boxes_apart(segment_box(a, b), c, d) && segments_cross(a, b, c, d)
    }

    /// Runs `trial` (which returns whether its polygon was simple) `n` times and checks that
    /// both outcomes came up often enough for the agreement tested to mean something.
    fn both_outcomes(n: usize, mut trial: impl FnMut(usize) -> bool) {
        let simple = (0..n).filter(|&k| trial(k)).count();
        let crossing = n - simple;
        assert!(
            crossing > 100 && simple > 100,
            "{crossing} crossing, {simple} simple"
        );
    }

    /// For a simple polygon, the O(n) test of one moved vertex agrees with the full test.
    #[test]
    fn stays_simple_agrees_with_is_simple() {
        let star: Vec<Point> = (0..12)
            .map(|k| {
                let a = k as f64 / 12.0 * std::f64::consts::TAU;
                let r = if k % 2 == 0 { 100.0 } else { 40.0 };
                Point::new(r * a.cos(), r * a.sin())
            })
            .collect();
        assert!(is_simple(&star));
        let mut next = numbers(7);
        let mut rand = || (next() as f64 / (1u64 << 31) as f64) * 240.0 - 120.0;
        both_outcomes(2000, |k| {
            let v = k % star.len();
            let q = Point::new(rand(), rand());
            let mut moved = star.clone();
            moved[v] = q;
            let full = is_simple(&moved);
            assert_eq!(stays_simple(&star, v, q), full, "vertex {v} to {q:?}");
            full
        });
    }

    /// The sweep finds a crossing exactly where testing every pair of edges does, on polygons
    /// with one or two vertices moved at random (touching and collinear cases included, since
    /// the moves land on a coarse grid).
    #[test]
    fn the_sweep_agrees_with_testing_every_pair() {
        let every_pair = |poly: &[Point]| {
            let n = poly.len();
            (0..n).all(|i| poly[i] != poly[(i + 1) % n])
                && (0..n).all(|i| {
                    (i + 2..n).all(|j| {
                        (i == 0 && j == n - 1)
                            || !segments_meet(
                                poly[i],
                                poly[(i + 1) % n],
                                poly[j],
                                poly[(j + 1) % n],
                            )
                    })
                })
        };
        let ring: Vec<Point> = (0..16)
            .map(|k| {
                let a = k as f64 / 16.0 * std::f64::consts::TAU;
                Point::new((100.0 * a.cos()).round(), (60.0 * a.sin()).round())
            })
            .collect();
        let mut next = numbers(11);
        let mut rand = || next() as usize;
        both_outcomes(3000, |_| {
            let mut poly = ring.clone();
            for _ in 0..1 + rand() % 2 {
                let v = rand() % poly.len();
                poly[v] = Point::new(
                    (rand() % 13) as f64 * 20.0 - 120.0,
                    (rand() % 9) as f64 * 20.0 - 80.0,
                );
            }
            let expected = every_pair(&poly);
            assert_eq!(is_simple(&poly), expected, "{poly:?}");
            expected
        });
    }

    /// Across rings too: the sweep over several rings finds a meeting exactly where testing
    /// every pair of edges does (a pair of one ring's neighbours excepted), on two rings with a
    /// vertex moved at random, so that they cross, touch, nest or lie apart.
    #[test]
    fn rings_meet_where_some_pair_of_edges_does() {
        let every_pair = |rings: &[Vec<Point>]| {
            let edges: Vec<(usize, usize, Point, Point)> = rings
                .iter()
                .enumerate()
                .flat_map(|(r, ring)| {
                    let n = ring.len();
                    (0..n).map(move |i| (r, i, ring[i], ring[(i + 1) % n]))
                })
                .collect();
            edges.iter().all(|e| e.2 != e.3)
                && edges.iter().enumerate().all(|(k, e)| {
                    edges[k + 1..].iter().all(|f| {
                        let n = rings[e.0].len();
                        let neighbours =
                            e.0 == f.0 && (f.1 == e.1 + 1 || (e.1 == 0 && f.1 == n - 1));
                        neighbours || !segments_meet(e.2, e.3, f.2, f.3)
                    })
                })
        };
        let ring = |cx: f64, r: f64| -> Vec<Point> {
            (0..12)
                .map(|k| {
                    let a = k as f64 / 12.0 * std::f64::consts::TAU;
                    Point::new((cx + r * a.cos()).round(), (r * 0.7 * a.sin()).round())
                })
                .collect()
        };
        let mut next = numbers(13);
        let mut rand = || next() as usize;
        both_outcomes(3000, |k| {
            let mut rings = vec![ring(0.0, 100.0), ring([0.0, 60.0, 230.0][k % 3], 40.0)];
            let (r, v) = (rand() % 2, rand() % 12);
            rings[r][v] = Point::new(
                (rand() % 15) as f64 * 20.0 - 120.0,
                (rand() % 9) as f64 * 20.0 - 80.0,
            );
            let expected = every_pair(&rings);
            let refs: Vec<&[Point]> = rings.iter().map(|r| r.as_slice()).collect();
            assert_eq!(rings_simple(&refs), expected, "{rings:?}");
            expected
        });
    }
}
