//! Point correspondence between two closed rings, for the generic morph ([`crate::generic`]).
//!
//! Two fonts draw one contour with its features (a bowl, a stroke end, the opening of a
//! counter) at different shares of its length, so rings sampled each by its own arc length put
//! a feature of one against the wrong part of the other, and the morph frays there half-way.
//! Here the rings are aligned first: both are sampled densely, the second laid over the first's
//! box, and a dynamic time warping (a monotone path through the grid of their sample pairs, from
//! the cyclic start that fits best back round to it) pairs each part of one with the nearest part
//! of the other running the same way. The `n` output points are then spread along that path, so
//! that a stretch of one ring that has no counterpart in the other (the sides of an opening one
//! font leaves and the other closes) is shared out over the other's nearest stretch instead of
//! being squeezed into a point. Every corner of either ring is one of the points, exactly.

use crate::geometry::{bbox, box_onto, box_scales, corners};
use kurbo::{Point, Vec2};

/// Spacing of the dense samples the alignment is found on (template units).
const DENSE_STEP: f64 = 4.0;
/// At most this many dense samples per ring (the alignment costs their product).
const MAX_DENSE: usize = 600;
/// A sample of one ring is paired only with samples of the other within this share of its
/// length of the same place along it: the band keeps the alignment from wrapping a ring's
/// features onto the far side of the other.
const BAND: f64 = 0.25;
/// Weight of the tangents' disagreement in the cost of a pair, as a squared distance (template
/// units²) for tangents at right angles (40 units, the distance the stroke fit snaps within):
/// keeps the two sides of a thin stroke, which run opposite ways, from being paired with each
/// other. Chosen on the GB2312 symbols of the two benchmark pairs with a first form of this
/// alignment (before the marks were kept in order and the cuts closed), against 100, 400, 3200
/// and 6400: fold-overs 1 and 3 (3 and 4, 3 and 5, 1 and 2, 2 and 1), glyphs with a warning 68
/// and 51 (64 and 60, 60 and 59, 62 and 58, 67 and 56). A cost on the steps that advance one
/// ring alone (25, 100, 400 units²) changed nothing that counts (fold-overs 0 and 0–1).
const TANGENT_WEIGHT: f64 = 1600.0;

/// `n` corresponding points along each of the closed rings `a` and `b` (same orientation), the
/// first of each paired with the first of the other: every corner (turning by more than
/// `corner_deg`) of either ring among them, the rest spread along their alignment.
pub fn correspond(a: &[Point], b: &[Point], n: usize, corner_deg: f64) -> (Vec<Point>, Vec<Point>) {
    let (ra, rb) = (Ring::new(a), Ring::new(b));
    if ra.length <= 0.0 || rb.length <= 0.0 || n < 3 {
        return (ra.even(n, 0.0), rb.even(n, 0.0));
    }
    // B laid over A's box, for comparing places.
    let (ba, bb) = (bbox(a), bbox(b));
    let lay = box_onto(bb, ba);
    let (sx, sy) = box_scales(bb, ba);
    let na = ((ra.length / DENSE_STEP).round() as usize).clamp(8, MAX_DENSE);
    let nb = ((rb.length * sx.max(sy) / DENSE_STEP).round() as usize).clamp(8, MAX_DENSE);
    let da = ra.dense(na, 0.0, &|p| p);
    let start = best_start(&da, &rb, nb, &lay);
    let db = rb.dense(nb, start, &lay);
    let path = align(&da, &db);
    // The path as fractions of each ring's length, one entry per step, ramped across the
    // stretches where one ring holds still while the other moves on (so that both advance at
    // every step, and no two points of a ring coincide).
    let steps = path.len() - 1;
    let fa = ramped(&path.iter().map(|p| p.0).collect::<Vec<_>>(), na);
    let fb = ramped(&path.iter().map(|p| p.1).collect::<Vec<_>>(), nb);
    // Corners: each ring's own (and the ends of its cuts), by arc length, and where along the
    // path they fall.
    let mut marks: Vec<(f64, Option<f64>, Option<f64>)> = Vec::new();
    for c in ra.corners(corner_deg) {
        marks.push((inverse(&fa, ra.s[c] / ra.length), Some(ra.s[c]), None));
    }
    for c in rb.corners(corner_deg) {
        let f = (rb.s[c] - start).rem_euclid(rb.length) / rb.length;
        marks.push((inverse(&fb, f), None, Some(rb.s[c])));
    }
    marks.sort_by(|x, y| x.0.total_cmp(&y.0));
    // A corner of one ring joins the other's at (almost) the same place along the path (within
    // half an output point's share of it, or a few of its steps): one point of each.
    let near = (0.5 / n as f64).max(2.5 / steps as f64);
    let mut merged: Vec<(f64, Option<f64>, Option<f64>)> = Vec::new();
    for m in marks {
        match merged.last_mut() {
            Some(last)
                if m.0 - last.0 < near
                    && (m.1.is_none() || last.1.is_none())
                    && (m.2.is_none() || last.2.is_none()) =>
            {
                last.1 = last.1.or(m.1);
                last.2 = last.2.or(m.2);
            }
            _ => merged.push(m),
        }
    }
    merged.truncate(n);
    if merged.is_empty() {
        merged.push((0.0, None, None));
    }
    // The other points spread between the marks in proportion to the path between them.
    let k = merged.len();
    let gaps: Vec<f64> = (0..k)
        .map(|c| {
            let next = if c + 1 < k {
                merged[c + 1].0
            } else {
                merged[0].0 + 1.0
            };
            next - merged[c].0
        })
        .collect();
    let counts = largest_remainder(&gaps, n - k);
    // Each ring's arc length at path place u (beyond 1, round the ring again), and at the marks:
    // a corner's own, taken round to the nearest of its values, so that a ring's points between
    // two marks can be fitted between the two, in order, wherever the other ring's corner that a
    // mark joined had put it.
    let raw_a = |u: f64| u.floor() * ra.length + at(&fa, u.fract()) * ra.length;
    let raw_b = |u: f64| start + u.floor() * rb.length + at(&fb, u.fract()) * rb.length;
    let nearest = |raw: f64, exact: Option<f64>, len: f64| match exact {
        Some(x) => raw + ((x - raw) + len / 2.0).rem_euclid(len) - len / 2.0,
        None => raw,
    };
    let (mut arcs_a, mut arcs_b) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for c in 0..k {
        let (u0, u1) = (merged[c].0, merged[c].0 + gaps[c]);
        let next = &merged[(c + 1) % k];
        for (arcs, raw, exact0, exact1, len) in [
            (
                &mut arcs_a,
                &raw_a as &dyn Fn(f64) -> f64,
                merged[c].1,
                next.1,
                ra.length,
            ),
            (&mut arcs_b, &raw_b, merged[c].2, next.2, rb.length),
        ] {
            let (r0, r1) = (raw(u0), raw(u1));
            let (m0, m1) = (nearest(r0, exact0, len), nearest(r1, exact1, len));
            // A corner's own arc length as it is, so that its point is the vertex exactly.
            arcs.push(exact0.unwrap_or(m0));
            for j in 1..=counts[c] {
                let r = raw(u0 + gaps[c] * j as f64 / (counts[c] + 1) as f64);
                arcs.push(if r1 > r0 {
                    m0 + (r - r0) * (m1 - m0) / (r1 - r0)
                } else {
                    r
                });
            }
        }
    }
    (ra.mended(arcs_a), rb.mended(arcs_b))
}

/// A closed ring with the arc length at each vertex (`s[k]` at vertex k, `s[len]` the whole).
struct Ring<'a> {
    pts: &'a [Point],
    s: Vec<f64>,
    length: f64,
    /// Its cuts: pairs of edges (e, f), e < f, that run between the same two vertices in
    /// opposite directions (edge k runs from vertex k to k + 1), as [`crate::generic`] opens a
    /// hole into its outer contour with.
    cuts: Vec<(usize, usize)>,
}

impl<'a> Ring<'a> {
    fn new(pts: &'a [Point]) -> Ring<'a> {
        let n = pts.len();
        let mut s = Vec::with_capacity(n + 1);
        s.push(0.0);
        for k in 0..n {
            s.push(s[k] + (pts[(k + 1) % n] - pts[k]).hypot());
        }
        let length = s[n];
        let key = |p: Point| (p.x.to_bits(), p.y.to_bits());
        let mut by_ends = std::collections::HashMap::new();
        let mut cuts = Vec::new();
        for e in 0..n {
            let (p, q) = (key(pts[e]), key(pts[(e + 1) % n]));
            if let Some(&f) = by_ends.get(&(q, p)) {
                cuts.push((f, e));
            }
            by_ends.entry((p, q)).or_insert(e);
        }
        Ring {
            pts,
            s,
            length,
            cuts,
        }
    }

    /// The point at arc length `t` (taken round the ring).
    fn point(&self, t: f64) -> Point {
        let n = self.pts.len();
        if self.length <= 0.0 {
            return self.pts[0];
        }
        let t = t.rem_euclid(self.length);
        let k = self.s.partition_point(|&v| v <= t).clamp(1, n) - 1;
        let seg = self.s[k + 1] - self.s[k];
        let f = if seg > 0.0 {
            (t - self.s[k]) / seg
        } else {
            0.0
        };
        self.pts[k].lerp(self.pts[(k + 1) % n], f)
    }

    /// Its corners (turning by more than `deg`), and the ends of its cuts ([`Ring::cuts`](Ring)).
    fn corners(&self, deg: f64) -> Vec<usize> {
        let m = self.pts.len();
        let mut c = corners(self.pts, deg);
        for &(e, f) in &self.cuts {
            c.extend([e, (e + 1) % m, f, (f + 1) % m]);
        }
        c.sort_unstable();
        c.dedup();
        c
    }

    /// The points at arc lengths `arcs` (in ring order), with each cut's two sides given the
    /// same points: a cut of no width stays closed. Where one side holds more of the points
    /// than the other, the extra ones move past the far end of that side, onto the ring beyond
    /// it; then both sides' points are spread evenly along the cut, the one side's the other's
    /// in reverse.
    fn mended(&self, mut arcs: Vec<f64>) -> Vec<Point> {
        let n = arcs.len();
        let (m, len) = (self.pts.len(), self.length);
        let eps = 1e-9 * len.max(1.0);
        // Position along the ring from arc `from`, in [0, len).
        let from = |x: f64, o: f64| (x - o).rem_euclid(len);
        // The points strictly inside edge e, in ring order (consecutive indices, cyclically).
        let inside = |arcs: &[f64], e: usize| -> Vec<usize> {
            let l = self.s[e + 1] - self.s[e];
            let mut ks: Vec<usize> = (0..n)
                .filter(|&k| {
                    let x = from(arcs[k], self.s[e]);
                    x > eps && x < l - eps
                })
                .collect();
            ks.sort_by(|&i, &j| from(arcs[i], self.s[e]).total_cmp(&from(arcs[j], self.s[e])));
            ks
        };
        for &(e, f) in &self.cuts {
            let (side_e, side_f) = (inside(&arcs, e), inside(&arcs, f));
            // The side with more points gives its extra ones to the ring past its far end.
            let (long, keep, edge) = match side_e.len().cmp(&side_f.len()) {
                std::cmp::Ordering::Greater => (side_e, side_f.len(), e),
                std::cmp::Ordering::Less => (side_f, side_e.len(), f),
                std::cmp::Ordering::Equal => continue,
            };
            let end = self.s[edge + 1];
            let last = *long.last().expect("a longer side has points");
            // The run: this side's points, then those at its far end, up to the first point
            // beyond it.
            let mut run = long;
            let mut k = (last + 1) % n;
            while run.len() < n && (from(arcs[k], end) < eps || from(arcs[k], end) > len - eps) {
                run.push(k);
                k = (k + 1) % n;
            }
            let beyond = from(arcs[k], end).max(eps);
            let l = end - self.s[edge];
            for (j, &r) in run.iter().enumerate() {
                arcs[r] = if j < keep {
                    self.s[edge] + l * (j + 1) as f64 / (keep + 1) as f64
                } else if j == keep {
                    end
                } else {
                    end + beyond * (j - keep) as f64 / (run.len() - keep) as f64
                };
            }
        }
        let mut pts: Vec<Point> = arcs.iter().map(|&x| self.point(x)).collect();
        for &(e, f) in &self.cuts {
            let (side_e, side_f) = (inside(&arcs, e), inside(&arcs, f));
            let k = side_e.len().min(side_f.len());
            let (p, q) = (self.pts[e], self.pts[(e + 1) % m]);
            for j in 0..k {
                let point = p.lerp(q, (j + 1) as f64 / (k + 1) as f64);
                pts[side_e[j]] = point;
                pts[side_f[k - 1 - j]] = point;
            }
        }
        pts
    }

    /// The unit tangent at arc length `t`.
    fn tangent(&self, t: f64) -> Vec2 {
        let h = (self.length * 1e-3).max(1e-9);
        let d = self.point(t + h) - self.point(t - h);
        let l = d.hypot();
        if l > 0.0 {
            d / l
        } else {
            Vec2::ZERO
        }
    }

    /// `n` points evenly along the ring from arc length `start`.
    fn even(&self, n: usize, start: f64) -> Vec<Point> {
        (0..n)
            .map(|k| self.point(start + self.length * k as f64 / n as f64))
            .collect()
    }

    /// `n + 1` dense samples from arc length `start` round to it again, mapped by `lay`, with
    /// their unit tangents (mapped the same way).
    fn dense(&self, n: usize, start: f64, lay: &dyn Fn(Point) -> Point) -> Vec<(Point, Vec2)> {
        (0..=n)
            .map(|k| {
                let t = start + self.length * k as f64 / n as f64;
                let p = self.point(t);
                let d = lay(p + self.tangent(t)) - lay(p);
                let l = d.hypot();
                (lay(p), if l > 0.0 { d / l } else { Vec2::ZERO })
            })
            .collect()
    }
}

/// The arc length along `b` to start it from: the cyclic shift of `nb` even samples of it (laid
/// over by `lay`) that puts them, taken at `a`'s dense fractions, nearest to `a`'s samples.
fn best_start(a: &[(Point, Vec2)], b: &Ring, nb: usize, lay: &dyn Fn(Point) -> Point) -> f64 {
    let na = a.len() - 1;
    let m = na.min(nb).min(200);
    let pa: Vec<Point> = (0..m).map(|k| a[k * na / m].0).collect();
    let pb: Vec<Point> = b.even(m, 0.0).into_iter().map(lay).collect();
    b.length * cyclic_shift(&pa, &pb) as f64 / m as f64
}

/// The cyclic shift k that puts `b[(i + k) % n]` nearest to `a[i]`, summed over i (squared
/// distances; the first of equal ones).
pub(crate) fn cyclic_shift(a: &[Point], b: &[Point]) -> usize {
    let n = a.len();
    let mut best = (f64::INFINITY, 0);
    for shift in 0..n {
        let mut cost = 0.0;
        for k in 0..n {
            cost += (a[k] - b[(k + shift) % n]).hypot2();
            if cost >= best.0 {
                break;
            }
        }
        if cost < best.0 {
            best = (cost, shift);
        }
    }
    best.1
}

/// The warping path from (0, 0) to (na, nb) through pairs of `a`'s and `b`'s dense samples
/// (`na + 1` and `nb + 1` of them, each ring's last its first again), each step advancing one
/// or both, of least summed cost (squared distance plus the tangents' disagreement), within
/// [`BAND`] of the even pairing.
fn align(a: &[(Point, Vec2)], b: &[(Point, Vec2)]) -> Vec<(usize, usize)> {
    let (na, nb) = (a.len() - 1, b.len() - 1);
    let cols = nb + 1;
    let cost = |i: usize, j: usize| {
        let (pa, ta) = a[i];
        let (pb, tb) = b[j];
        (pa - pb).hypot2() + TANGENT_WEIGHT * (1.0 - ta.dot(tb))
    };
    let band = |i: usize| {
        let centre = i as f64 * nb as f64 / na as f64;
        let half = BAND * nb as f64 + 1.0;
        let lo = (centre - half).ceil().max(0.0) as usize;
        let hi = ((centre + half).floor() as usize).min(nb);
        (lo, hi)
    };
    // Summed cost to each pair, and the step that reached it (0 diagonal, 1 from above in a,
    // 2 from the left in b).
    let mut total = vec![f64::INFINITY; (na + 1) * cols];
    let mut from = vec![0u8; (na + 1) * cols];
    total[0] = cost(0, 0);
    for i in 0..=na {
        let (lo, hi) = band(i);
        for j in lo..=hi {
            if i == 0 && j == 0 {
                continue;
            }
            let mut best = (f64::INFINITY, 0u8);
            if i > 0 && j > 0 {
                best = (total[(i - 1) * cols + j - 1], 0);
            }
            if i > 0 && total[(i - 1) * cols + j] < best.0 {
                best = (total[(i - 1) * cols + j], 1);
            }
            if j > 0 && total[i * cols + j - 1] < best.0 {
                best = (total[i * cols + j - 1], 2);
            }
            if best.0.is_finite() {
                total[i * cols + j] = best.0 + cost(i, j);
                from[i * cols + j] = best.1;
            }
        }
    }
    let mut path = vec![(na, nb)];
    let (mut i, mut j) = (na, nb);
    while i > 0 || j > 0 {
        match from[i * cols + j] {
            0 if i > 0 && j > 0 => {
                i -= 1;
                j -= 1;
            }
            1 if i > 0 => i -= 1,
            _ if j > 0 => j -= 1,
            _ => i -= 1,
        }
        path.push((i, j));
    }
    path.reverse();
    path
}

/// A warping path's steps along one ring (`index`, non-decreasing from 0 to `n`) as fractions
/// of its length that rise at every step: each run of steps at one index is pinned at its middle
/// step to that index's fraction (the first run at the first step, the last at the last), and the
/// steps between pins are interpolated linearly.
fn ramped(index: &[usize], n: usize) -> Vec<f64> {
    let last = index.len() - 1;
    let mut pins: Vec<(f64, f64)> = Vec::new();
    let mut k = 0;
    while k <= last {
        let mut e = k;
        while e < last && index[e + 1] == index[k] {
            e += 1;
        }
        let at = if k == 0 {
            0.0
        } else if e == last {
            last as f64
        } else {
            (k + e) as f64 / 2.0
        };
        pins.push((at, index[k] as f64 / n as f64));
        k = e + 1;
    }
    let mut out = Vec::with_capacity(last + 1);
    let mut p = 0;
    for k in 0..=last {
        let x = k as f64;
        while p + 2 < pins.len() && pins[p + 1].0 <= x {
            p += 1;
        }
        let (a, b) = (pins[p], pins[(p + 1).min(pins.len() - 1)]);
        out.push(if b.0 > a.0 {
            a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0)
        } else {
            a.1
        });
    }
    out
}

/// The value at `u` ∈ [0, 1] of the piecewise linear function with values `f` at equal steps.
fn at(f: &[f64], u: f64) -> f64 {
    let steps = (f.len() - 1) as f64;
    let x = (u * steps).clamp(0.0, steps);
    let k = (x.floor() as usize).min(f.len() - 2);
    f[k] + (f[k + 1] - f[k]) * (x - k as f64)
}

/// Where in [0, 1] the increasing piecewise linear function with values `f` at equal steps
/// reaches `v`.
fn inverse(f: &[f64], v: f64) -> f64 {
    let steps = f.len() - 1;
    let k = f.partition_point(|&x| x <= v).clamp(1, steps) - 1;
    let d = f[k + 1] - f[k];
    let x = if d > 0.0 {
        ((v - f[k]) / d).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (k as f64 + x) / steps as f64
}

/// `total` shared out in proportion to `weights` (largest remainder: the shares add up exactly;
/// ties to the earlier).
pub(crate) fn largest_remainder(weights: &[f64], total: usize) -> Vec<usize> {
    let sum: f64 = weights.iter().sum::<f64>().max(1e-12);
    let share: Vec<f64> = weights.iter().map(|w| w / sum * total as f64).collect();
    let mut counts: Vec<usize> = share.iter().map(|s| s.floor() as usize).collect();
    let mut order: Vec<usize> = (0..weights.len()).collect();
    order.sort_by(|&x, &y| {
        (share[y] - share[y].floor())
            .total_cmp(&(share[x] - share[x].floor()))
            .then(x.cmp(&y))
    });
    let mut left = total.saturating_sub(counts.iter().sum::<usize>());
    for &r in order.iter().cycle() {
        if left == 0 {
            break;
        }
        counts[r] += 1;
        left -= 1;
    }
    counts
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{rect, signed_area};

    /// Rings with `k` corners of the other among the points: every corner of both kept.
    #[test]
    fn every_corner_of_both_rings_is_a_point() {
        let a = rect(0.0, 0.0, 100.0, 50.0);
        // A pentagon: the rectangle with its top right corner cut off.
        let b: Vec<Point> = [
            (5.0, 0.0),
            (110.0, 0.0),
            (110.0, 30.0),
            (90.0, 55.0),
            (5.0, 55.0),
        ]
        .map(|(x, y)| Point::new(x, y))
        .to_vec();
        let (pa, pb) = correspond(&a, &b, 40, 30.0);
        assert_eq!((pa.len(), pb.len()), (40, 40));
        for c in &a {
            assert!(pa.contains(c), "{c:?}");
        }
        for c in &b {
            assert!(pb.contains(c), "{c:?}");
        }
        assert!((signed_area(&pa) - signed_area(&a)).abs() < 1e-9);
        assert!((signed_area(&pb) - signed_area(&b)).abs() < 1e-9);
    }

    /// A bump drawn at a quarter of one ring's length and at a third of the other's: aligned, the
    /// bump's tip in one is paired with the tip in the other, where the even parametrisation
    /// pairs it with a point far along the flat.
    #[test]
    fn a_feature_at_different_shares_of_the_length_is_paired_with_itself() {
        // A long flat bottom with a tall narrow spike; the spike's place along the bottom
        // differs, and the other ring has a longer tail on the right.
        let spike = |x: f64, right: f64| -> Vec<Point> {
            [
                (0.0, 0.0),
                (x - 5.0, 0.0),
                (x, 80.0),
                (x + 5.0, 0.0),
                (right, 0.0),
                (right, 20.0),
                (0.0, 20.0),
            ]
            .map(|(x, y)| Point::new(x, y))
            .to_vec()
        };
        let a = spike(50.0, 200.0);
        let b = spike(50.0, 400.0);
        let (pa, pb) = correspond(&a, &b, 120, 30.0);
        let tip_a = pa
            .iter()
            .position(|p| *p == Point::new(50.0, 80.0))
            .unwrap();
        // The tip of b, laid over a's box, lies at x = 25; its own point is (50, 80).
        assert_eq!(pb[tip_a], Point::new(50.0, 80.0));
        // Every pair's points lie on the same side of the bump (both left or both right of it)
        // or on the bump in both.
        for (p, q) in pa.iter().zip(&pb) {
            let side = |p: &Point| (p.x - 50.0).signum() * (p.y < 20.0) as i32 as f64;
            assert!(side(p) * side(q) >= 0.0, "{p:?} against {q:?}");
        }
    }

    #[test]
    fn identical_rings_correspond_point_for_point() {
        let a = crate::geometry::resample_closed(&rect(0.0, 0.0, 60.0, 40.0), 3.0);
        let (pa, pb) = correspond(&a, &a, 50, 30.0);
        for (p, q) in pa.iter().zip(&pb) {
            assert!((*p - *q).hypot() < 1e-6, "{p:?} {q:?}");
        }
    }
}
