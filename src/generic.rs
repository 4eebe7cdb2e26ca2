//! Generic morph for glyphs without a stroke template (the GB2312 symbols, or a hanzi that could
//! not be cut into strokes in one of the fonts).
//!
//! The two glyphs' contours (simple, outer counter-clockwise, holes clockwise) are matched one
//! to one: same orientation, nearest by centroid and size. Each matched pair is resampled to the
//! same number of points — every corner kept as a sample, the rest spread by arc length between
//! corners — and the target ring is turned to the cyclic start that fits the source best. Each
//! pair is then triangulated compatibly ([`crate::mesh`]) and interpolated like a stroke. When
//! the contour counts differ (or orientations do not pair up) there is no matching, and the
//! caller falls back to the nearer endpoint glyph.

use crate::geometry::{corners, perimeter, resample_open_n, signed_area, Polygon};
use crate::mesh::Mesh;
use kurbo::{Point, Vec2};

/// Sample spacing along contours (template units).
const STEP: f64 = 4.0;
/// Bounds on the samples of one contour.
const MIN_POINTS: usize = 8;
const MAX_POINTS: usize = 800;
/// A vertex turning by more than this is a corner and is kept as a sample.
const CORNER_DEG: f64 = 30.0;

/// Why two glyphs have no generic morph.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum GenericError {
    #[error("the glyphs have {0} and {1} contours")]
    ContourCount(usize, usize),
    #[error("outer contours and holes do not pair up")]
    Orientation,
    #[error("one of the glyphs is empty")]
    Empty,
}

/// The compatible mesh of two glyphs' contours.
pub fn generic_mesh(source: &[Polygon], target: &[Polygon]) -> Result<Mesh, GenericError> {
    if source.is_empty() || target.is_empty() {
        return Err(GenericError::Empty);
    }
    if source.len() != target.len() {
        return Err(GenericError::ContourCount(source.len(), target.len()));
    }
    let pairs = match_contours(source, target)?;
    let mut mesh = Mesh::default();
    for (i, j) in pairs {
        let (a, b) = (&source[i], &target[j]);
        let len = perimeter(a).max(perimeter(b));
        let corners = corners(a, CORNER_DEG)
            .len()
            .max(corners(b, CORNER_DEG).len());
        let n = ((len / STEP).round() as usize)
            .max(corners * 2)
            .clamp(MIN_POINTS, MAX_POINTS);
        let ra = resample_keeping_corners(a, n);
        let rb = best_cyclic_start(&ra, resample_keeping_corners(b, n));
        mesh.push_ring(&ra, &rb, None);
    }
    Ok(mesh)
}

fn centroid(p: &[Point]) -> Vec2 {
    p.iter().fold(Vec2::ZERO, |a, q| a + q.to_vec2()) / p.len() as f64
}

/// Pairs each source contour with a target contour of the same orientation, cheapest first
/// (centroid distance plus the difference of the square roots of the areas).
fn match_contours(
    source: &[Polygon],
    target: &[Polygon],
) -> Result<Vec<(usize, usize)>, GenericError> {
    let mut costs = Vec::new();
    for (i, a) in source.iter().enumerate() {
        for (j, b) in target.iter().enumerate() {
            let (sa, sb) = (signed_area(a), signed_area(b));
            if sa.signum() != sb.signum() {
                continue;
            }
            let cost =
                (centroid(a) - centroid(b)).hypot() + (sa.abs().sqrt() - sb.abs().sqrt()).abs();
            costs.push((cost, i, j));
        }
    }
    costs.sort_by(|x, y| x.0.total_cmp(&y.0).then((x.1, x.2).cmp(&(y.1, y.2))));
    let (mut used_a, mut used_b) = (vec![false; source.len()], vec![false; target.len()]);
    let mut pairs = Vec::new();
    for (_, i, j) in costs {
        if !used_a[i] && !used_b[j] {
            used_a[i] = true;
            used_b[j] = true;
            pairs.push((i, j));
        }
    }
    if pairs.len() != source.len() {
        return Err(GenericError::Orientation);
    }
    pairs.sort();
    Ok(pairs)
}

/// `n` points along a closed ring: its corners (up to `n`), and the others spread over the
/// runs between corners in proportion to their length.
fn resample_keeping_corners(ring: &[Point], n: usize) -> Vec<Point> {
    let m = ring.len();
    let mut corners = corners(ring, CORNER_DEG);
    if corners.is_empty() {
        corners.push(0);
    }
    corners.truncate(n);
    let k = corners.len();
    // Runs from each corner to the next.
    let runs: Vec<Vec<Point>> = (0..k)
        .map(|c| {
            let (from, to) = (corners[c], corners[(c + 1) % k]);
            let len = if k == 1 { m } else { (to + m - from) % m };
            (0..=len).map(|j| ring[(from + j) % m]).collect()
        })
        .collect();
    let lengths: Vec<f64> = runs
        .iter()
        .map(|r| r.windows(2).map(|w| (w[1] - w[0]).hypot()).sum())
        .collect();
    let total: f64 = lengths.iter().sum::<f64>().max(1e-12);
    // Interior samples per run (largest remainder, so they add up to n − k exactly).
    let spare = n - k;
    let share: Vec<f64> = lengths.iter().map(|l| l / total * spare as f64).collect();
    let mut counts: Vec<usize> = share.iter().map(|s| s.floor() as usize).collect();
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&a, &b| {
        (share[b] - share[b].floor())
            .total_cmp(&(share[a] - share[a].floor()))
            .then(a.cmp(&b))
    });
    let mut left = spare - counts.iter().sum::<usize>();
    for &r in order.iter().cycle() {
        if left == 0 {
            break;
        }
        counts[r] += 1;
        left -= 1;
    }
    let mut out = Vec::with_capacity(n);
    for (run, &c) in runs.iter().zip(&counts) {
        // The run's first point (a corner) and c more spread evenly, its end left to the next.
        out.extend_from_slice(&resample_open_n(run, c + 1)[..=c]);
    }
    out
}

/// `b` rotated cyclically to the start that puts its points nearest to `a`'s (after moving
/// both centroids to the origin).
fn best_cyclic_start(a: &[Point], b: Vec<Point>) -> Vec<Point> {
    let n = a.len();
    let (ca, cb) = (centroid(a), centroid(&b));
    let mut best = (f64::INFINITY, 0);
    for k in 0..n {
        let mut cost = 0.0;
        for i in 0..n {
            cost += ((a[i].to_vec2() - ca) - (b[(i + k) % n].to_vec2() - cb)).hypot2();
            if cost >= best.0 {
                break;
            }
        }
        if cost < best.0 {
            best = (cost, k);
        }
    }
    let k = best.1;
    (0..n).map(|i| b[(i + k) % n]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::rect;

    #[test]
    fn corners_are_kept_and_counts_are_exact() {
        let r = rect(0.0, 0.0, 100.0, 40.0);
        let s = resample_keeping_corners(&r, 37);
        assert_eq!(s.len(), 37);
        for c in &r {
            assert!(s.contains(c));
        }
        assert!((signed_area(&s) - signed_area(&r)).abs() < 1e-9);
    }

    #[test]
    fn a_square_with_a_hole_morphs_contour_to_contour() {
        let mut hole = rect(30.0, 30.0, 70.0, 70.0);
        hole.reverse();
        let a = vec![rect(0.0, 0.0, 100.0, 100.0), hole.clone()];
        // Target: listed the other way round, the hole smaller, the square shifted.
        let mut hole2 = rect(40.0, 40.0, 60.0, 60.0);
        hole2.reverse();
        let b = vec![hole2, rect(10.0, 0.0, 110.0, 100.0)];
        let mesh = generic_mesh(&a, &b).unwrap();
        assert_eq!(mesh.rings.len(), 3);
        assert_eq!(mesh.report.unmended, 0);
        let rings = mesh.polygons(&mesh.target);
        assert!(signed_area(&rings[0]) > 0.0 && signed_area(&rings[1]) < 0.0);
        // The rotation was chosen so that corresponding points are near each other.
        let far = mesh
            .source
            .iter()
            .zip(&mesh.target)
            .map(|(p, q)| (*p - *q).hypot())
            .fold(0.0, f64::max);
        assert!(far < 25.0, "{far}");
    }

    #[test]
    fn different_contour_counts_have_no_matching() {
        let a = vec![rect(0.0, 0.0, 10.0, 10.0)];
        let b = vec![rect(0.0, 0.0, 10.0, 10.0), rect(20.0, 0.0, 30.0, 10.0)];
        assert_eq!(generic_mesh(&a, &b), Err(GenericError::ContourCount(1, 2)));
    }
}
