//! Building the templates from Make Me a Hanzi stroke data (the npm package `hanzi-writer-data`):
//! one JSON file per character with `strokes` (SVG paths, one closed subpath per stroke, in stroke
//! order) and `medians` (each stroke's centre line in writing direction), in the template box.
//!
//! Per stroke: the outline is resampled densely (1 unit, keeping every segment joint exactly);
//! *key points* are the corners, where the outline turns by more than [`CORNER_DEG`] over a
//! 3-unit window (local maxima), plus the outline points nearest the median's two ends (stroke
//! tips, which are often round); between consecutive key points points are sampled evenly, so that
//! no edge is longer than [`MAX_EDGE`]. Points are rounded to the 1/8-unit storage grid before
//! anything is derived from them, so what is checked is what is stored. A stroke whose polygon
//! is not simple after sampling is sampled again with shorter edges.
//! Visibility: an outline point is hidden when it lies more than [`VISIBILITY_MARGIN`] inside
//! another stroke. Mesh: each stroke polygon is triangulated (constrained Delaunay, no added
//! points), and the strokes are joined along a minimum spanning tree of their nearest-vertex
//! distances, one well-shaped connection triangle per tree edge.

use crate::charset;
use crate::error::{Error, Result};
use crate::geometry::signed_area;
use crate::geometry::{distance_to_rings, resample_open};
use crate::simple::is_simple;
use crate::template::{quantize, StrokeTemplate, Template, Templates, VertexRef, MEDIAN_STEP};
use crate::triangulate::{triangle_area, triangulate_polygon, winding};
use kurbo::{BezPath, ParamCurve, PathSeg, Point};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Longest allowed outline edge, in template units.
pub const MAX_EDGE: f64 = 16.0;
/// Largest allowed distance between an outline edge and the curve it replaces: a run between two
/// key points gets as many even samples as it needs to stay this close (round tips need more).
pub const MAX_DEVIATION: f64 = 0.6;
/// A turn sharper than this (degrees, over a 3-unit window each side) is a corner.
pub const CORNER_DEG: f64 = 35.0;
/// How deep inside another stroke a point must be to count as hidden.
pub const VISIBILITY_MARGIN: f64 = 1.5;
/// The hanzi-writer-data version the committed templates were built from.
pub const DATA_VERSION: &str = "2.0.1";

#[derive(serde::Deserialize)]
struct RawChar {
    strokes: Vec<String>,
    medians: Vec<Vec<[f64; 2]>>,
}

/// Figures of a template build.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct BuildReport {
    pub characters: usize,
    pub strokes: usize,
    /// Strokes that had to be sampled more finely than [`MAX_EDGE`] to stay simple.
    pub refined_strokes: usize,
    pub key_points_mean: f64,
    pub key_points_max: usize,
    pub points_mean: f64,
    pub points_max: usize,
    pub connections: usize,
}

/// Finds the package folder: DATA_DIR itself, or DATA_DIR/hanzi-writer-data, or
/// DATA_DIR/node_modules/hanzi-writer-data.
pub fn locate_data(dir: &Path) -> Result<PathBuf> {
    for cand in [
        dir.to_path_buf(),
        dir.join("hanzi-writer-data"),
        dir.join("node_modules/hanzi-writer-data"),
    ] {
        if cand.join("永.json").is_file() {
            return Ok(cand);
        }
    }
    Err(Error::Templates(format!(
        "{} holds no hanzi-writer-data files (such as 永.json); run `npm install hanzi-writer-data@{DATA_VERSION}` and give its folder",
        dir.display()
    )))
}

/// Builds the templates of all 6763 GB2312 hanzi from the package folder `dir`.
pub fn build_all(dir: &Path) -> Result<(Templates, BuildReport)> {
    let dir = locate_data(dir)?;
    let chars: Vec<char> = charset::gb2312_hanzi().collect();
    let built: Vec<Result<(Template, usize)>> = chars
        .par_iter()
        .map(|&ch| {
            let path = dir.join(format!("{ch}.json"));
            let text = std::fs::read_to_string(&path)
                .map_err(|e| Error::Templates(format!("cannot read {}: {e}", path.display())))?;
            let raw: RawChar = serde_json::from_str(&text)
                .map_err(|e| Error::Templates(format!("{}: {e}", path.display())))?;
            build_template(ch, &raw.strokes, &raw.medians)
                .map_err(|e| Error::Templates(format!("{ch} (U+{:04X}): {e}", ch as u32)))
        })
        .collect();
    let mut items = Vec::with_capacity(built.len());
    let mut report = BuildReport::default();
    let (mut keys, mut points) = (0usize, 0usize);
    for b in built {
        let (t, refined) = b?;
        report.refined_strokes += refined;
        report.strokes += t.strokes.len();
        report.connections += t.connections.len();
        for s in &t.strokes {
            keys += s.key_points.len();
            points += s.outline.len();
            report.key_points_max = report.key_points_max.max(s.key_points.len());
            report.points_max = report.points_max.max(s.outline.len());
        }
        items.push(t);
    }
    report.characters = items.len();
    report.key_points_mean = keys as f64 / report.strokes.max(1) as f64;
    report.points_mean = points as f64 / report.strokes.max(1) as f64;
    Ok((Templates::from_vec(items), report))
}

/// Builds one character's template from its SVG stroke paths and medians. Returns the template
/// and how many strokes needed finer sampling.
pub fn build_template(
    ch: char,
    strokes: &[String],
    medians: &[Vec<[f64; 2]>],
) -> std::result::Result<(Template, usize), String> {
    if strokes.is_empty() || strokes.len() != medians.len() || strokes.len() > 255 {
        return Err(format!(
            "{} strokes and {} medians",
            strokes.len(),
            medians.len()
        ));
    }
    let mut out = Vec::with_capacity(strokes.len());
    let mut refined = 0;
    for (k, (svg, med)) in strokes.iter().zip(medians).enumerate() {
        let path = BezPath::from_svg(svg).map_err(|e| format!("stroke {k}: bad SVG path: {e}"))?;
        let median: Vec<Point> = med.iter().map(|&[x, y]| Point::new(x, y)).collect();
        if median.len() < 2 {
            return Err(format!("stroke {k}: median has {} points", median.len()));
        }
        let mut dense = dense_outline(&path).ok_or_else(|| format!("stroke {k}: empty outline"))?;
        let mut done = None;
        // A few source outlines loop over themselves (a cubic overshooting its end); if no
        // sampling of the outline is simple, sample the outer boundary of its union instead.
        for pass in 0..2 {
            let (keys, corners) = key_points(&dense, &median);
            for attempt in 0..4 {
                let (outline, key_idx) =
                    sample(&dense, &keys, &corners, MAX_EDGE / (1 << attempt) as f64);
                if outline.len() >= 3 && is_simple(&outline) && signed_area(&outline) > 0.0 {
                    if attempt > 0 || pass > 0 {
                        refined += 1;
                    }
                    done = Some((outline, key_idx));
                    break;
                }
            }
            if done.is_some() || pass == 1 {
                break;
            }
            dense =
                outer_boundary(&dense).ok_or_else(|| format!("stroke {k}: outline has no area"))?;
        }
        let (outline, key_points) =
            done.ok_or_else(|| format!("stroke {k}: outline is not a simple polygon"))?;
        if outline.len() > u16::MAX as usize {
            return Err(format!("stroke {k}: too many points"));
        }
        let triangles = triangulate_polygon(&outline)
            .map_err(|e| format!("stroke {k}: {e}"))?
            .into_iter()
            .map(|t| [t[0] as u16, t[1] as u16, t[2] as u16])
            .collect();
        out.push(StrokeTemplate {
            visible: Vec::new(),
            median: resample_open(&median, MEDIAN_STEP),
            median_source: median.clone(),
            outline,
            key_points,
            triangles,
        });
    }
    // Visibility needs every stroke's final polygon.
    for i in 0..out.len() {
        let visible = out[i]
            .outline
            .iter()
            .map(|&p| {
                !out.iter()
                    .enumerate()
                    .any(|(j, o)| j != i && inside_by(&o.outline, p, VISIBILITY_MARGIN))
            })
            .collect();
        out[i].visible = visible;
    }
    let connections = connection_triangles(&out);
    Ok((
        Template {
            ch,
            strokes: out,
            connections,
        },
        refined,
    ))
}

/// The outline densely resampled (≈1 unit apart, every segment joint kept), counter-clockwise.
fn dense_outline(path: &BezPath) -> Option<Vec<Point>> {
    // Take the subpath with the largest area (the data has one per stroke).
    let mut best: Option<(f64, Vec<Point>)> = None;
    let mut cur: Vec<Point> = Vec::new();
    let flush = |cur: &mut Vec<Point>, best: &mut Option<(f64, Vec<Point>)>| {
        while cur.len() > 1 && cur.first() == cur.last() {
            cur.pop();
        }
        cur.dedup();
        if cur.len() >= 3 {
            let a = signed_area(cur).abs();
            if best.as_ref().is_none_or(|(b, _)| a > *b) {
                *best = Some((a, std::mem::take(cur)));
            }
        }
        cur.clear();
    };
    for seg in path.segments() {
        let (p0, p1) = (seg.start(), seg.end());
        if cur.last() != Some(&p0) {
            flush(&mut cur, &mut best);
            cur.push(p0);
        }
        let len = match seg {
            PathSeg::Line(_) => (p1 - p0).hypot(),
            _ => kurbo::ParamCurveArclen::arclen(&seg, 0.05),
        };
        let n = (len.ceil() as usize).clamp(1, 4096);
        for i in 1..=n {
            cur.push(seg.eval(i as f64 / n as f64));
        }
    }
    flush(&mut cur, &mut best);
    let (_, mut ring) = best?;
    if signed_area(&ring) < 0.0 {
        ring.reverse();
    }
    remove_spikes(&mut ring);
    (ring.len() >= 3).then_some(ring)
}

/// Removes points where the outline doubles back on itself (a turn of more than ~170°): the
/// source data has a few zero-width spikes of a unit or two, which no polygon can keep simple.
fn remove_spikes(ring: &mut Vec<Point>) {
    loop {
        let n = ring.len();
        if n < 4 {
            return;
        }
        let spike = (0..n).find(|&i| {
            let (a, b, c) = (ring[(i + n - 1) % n], ring[i], ring[(i + 1) % n]);
            let (d0, d1) = (b - a, c - b);
            let (l0, l1) = (d0.hypot(), d1.hypot());
            l0 < 1e-9 || l1 < 1e-9 || (d0.dot(d1) < 0.0 && d0.cross(d1).abs() < 0.17 * l0 * l1)
        });
        match spike {
            Some(i) => {
                ring.remove(i);
            }
            None => return,
        }
    }
}

/// The largest outer ring of the non-zero union of a ring, counter-clockwise, ≈1 unit apart.
fn outer_boundary(ring: &[Point]) -> Option<Vec<Point>> {
    let union = crate::geometry::union(&[ring.to_vec()]);
    let outer = union
        .into_iter()
        .filter(|r| signed_area(r) > 0.0)
        .max_by(|a, b| signed_area(a).total_cmp(&signed_area(b)))?;
    // Re-densify: union corners can be far apart on straight runs.
    let mut dense = Vec::new();
    let n = outer.len();
    for i in 0..n {
        let (a, b) = (outer[i], outer[(i + 1) % n]);
        let m = ((b - a).hypot().ceil() as usize).max(1);
        for j in 0..m {
            dense.push(a.lerp(b, j as f64 / m as f64));
        }
    }
    Some(dense)
}

fn cumulative(ring: &[Point]) -> Vec<f64> {
    let n = ring.len();
    let mut s = Vec::with_capacity(n + 1);
    s.push(0.0);
    for i in 0..n {
        let d = (ring[(i + 1) % n] - ring[i]).hypot();
        s.push(s[i] + d);
    }
    s
}

/// Indices into `dense` of the key points, ascending, and of those that are corners.
fn key_points(dense: &[Point], median: &[Point]) -> (Vec<usize>, Vec<usize>) {
    let n = dense.len();
    let s = cumulative(dense);
    let total = s[n];
    let arc = |i: usize, j: usize| -> f64 {
        // Forward arc length from i to j.
        let d = s[j] - s[i];
        if d >= 0.0 {
            d
        } else {
            d + total
        }
    };
    // Turning angle at each dense point over a 3-unit window on each side.
    let w = 3.0;
    let mut turn = vec![0.0f64; n];
    for i in 0..n {
        let mut a = i;
        let mut steps = 0;
        while arc(a, i) < w && steps < n {
            a = (a + n - 1) % n;
            steps += 1;
        }
        let mut b = i;
        steps = 0;
        while arc(i, b) < w && steps < n {
            b = (b + 1) % n;
            steps += 1;
        }
        let d0 = dense[i] - dense[a];
        let d1 = dense[b] - dense[i];
        if d0.hypot() > 1e-9 && d1.hypot() > 1e-9 {
            turn[i] = d0.cross(d1).atan2(d0.dot(d1)).abs().to_degrees();
        }
    }
    let mut keys: Vec<usize> = Vec::new();
    for i in 0..n {
        if turn[i] < CORNER_DEG {
            continue;
        }
        // Local maximum within 6 units (ties broken by index).
        let is_max = (1..n).take_while(|&k| arc(i, (i + k) % n) <= 6.0).all(|k| {
            let j = (i + k) % n;
            turn[j] < turn[i]
        }) && (1..n)
            .take_while(|&k| arc((i + n - k) % n, i) <= 6.0)
            .all(|k| turn[(i + n - k) % n] <= turn[i]);
        if is_max {
            keys.push(i);
        }
    }
    let corners = keys.clone();
    let near =
        |keys: &[usize], i: usize, d: f64| keys.iter().any(|&k| arc(k, i).min(arc(i, k)) < d);
    // Stroke tips: the outline points nearest to the median's ends.
    for end in [median[0], median[median.len() - 1]] {
        let i = (0..n)
            .min_by(|&a, &b| {
                (dense[a] - end)
                    .hypot2()
                    .total_cmp(&(dense[b] - end).hypot2())
            })
            .unwrap_or(0);
        if !near(&keys, i, 8.0) {
            keys.push(i);
        }
    }
    keys.sort_unstable();
    keys.dedup();
    // At least three key points: add the points halfway along the longest gaps.
    while keys.len() < 3 {
        let m = keys.len();
        let (g, _) = (0..m)
            .map(|k| (k, arc(keys[k], keys[(k + 1) % m])))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, total));
        let start = keys[g];
        let half = if m == 1 {
            total / 3.0
        } else {
            arc(start, keys[(g + 1) % m]) / 2.0
        };
        let mut j = start;
        while arc(start, j) < half {
            j = (j + 1) % n;
        }
        keys.push(j);
        keys.sort_unstable();
        keys.dedup();
    }
    (keys, corners)
}

/// Samples the polygon: key points plus even samples between them, rounded to the storage grid.
fn sample(
    dense: &[Point],
    keys: &[usize],
    corners: &[usize],
    max_edge: f64,
) -> (Vec<Point>, Vec<u16>) {
    let n = dense.len();
    let s = cumulative(dense);
    let total = s[n];
    let keys = &refine_keys(dense, &s, keys, max_edge);
    // Even samples as arc positions, key points marked, corners fixed.
    let mut arcs: Vec<(f64, bool)> = Vec::new();
    let mut fixed: Vec<bool> = Vec::new();
    for k in 0..keys.len() {
        let a = s[keys[k]];
        let mut b = s[keys[(k + 1) % keys.len()]];
        if b <= a {
            b += total;
        }
        let m = ((b - a) / max_edge).ceil().max(1.0) as usize;
        arcs.push((a, true));
        fixed.push(corners.binary_search(&keys[k]).is_ok());
        for j in 1..m {
            arcs.push((a + (b - a) * j as f64 / m as f64, false));
            fixed.push(false);
        }
    }
    let placed = compensate(dense, &s, &arcs, &fixed);
    let mut pts = Vec::new();
    let mut key_idx = Vec::new();
    for (p, &(_, is_key)) in placed.iter().zip(&arcs) {
        if is_key {
            key_idx.push(pts.len() as u16);
        }
        pts.push(quantize(*p));
    }
    // Drop repeats made by rounding, keeping key points.
    let mut out: Vec<Point> = Vec::with_capacity(pts.len());
    let mut out_keys = Vec::with_capacity(key_idx.len());
    let mut ki = 0;
    for (i, p) in pts.iter().enumerate() {
        let is_key = key_idx.get(ki) == Some(&(i as u16));
        if is_key {
            ki += 1;
        }
        if out.last() == Some(p) {
            if is_key {
                // Replace the sample with the key point.
                if out_keys.last() != Some(&((out.len() - 1) as u16)) {
                    out_keys.push((out.len() - 1) as u16);
                }
            }
            continue;
        }
        if is_key {
            out_keys.push(out.len() as u16);
        }
        out.push(*p);
    }
    while out.len() > 1 && out.first() == out.last() {
        out.pop();
        out_keys.retain(|&k| (k as usize) < out.len());
    }
    (out, out_keys)
}

/// Places the samples at arc positions `arcs` and moves each one that is not a corner along its normal so that
/// the polygon keeps the curve's area locally: a chord of length `l` whose curve bulges `h` beyond
/// it (positive outward) leaves out about ⅔·h·l of area, which its two ends make up by moving out
/// by ⅔·(h₀l₀ + h₁l₁)/(l₀ + l₁) (a corner, where the outline has no tangent, stays put). Inscribed chords lose area on
/// every convex part of an outline; area-true ones cross the curve and lose far less.
fn compensate(dense: &[Point], s: &[f64], arcs: &[(f64, bool)], fixed: &[bool]) -> Vec<Point> {
    let n = dense.len();
    let total = s[n];
    let m = arcs.len();
    let pts: Vec<Point> = arcs.iter().map(|&(t, _)| point_at(dense, s, t)).collect();
    // Signed bulge of the curve beyond each chord i → i+1 (positive: outward, to the right of a
    // counter-clockwise outline).
    let bulge: Vec<f64> = (0..m)
        .map(|i| {
            let (t0, mut t1) = (arcs[i].0, arcs[(i + 1) % m].0);
            if t1 <= t0 {
                t1 += total;
            }
            let (p0, p1) = (pts[i], pts[(i + 1) % m]);
            let d = p1 - p0;
            let l = d.hypot();
            if l < 1e-9 {
                return 0.0;
            }
            let mut best: f64 = 0.0;
            let j0 = s.partition_point(|&v| v <= t0.rem_euclid(total));
            for j in j0..j0 + n {
                let mut tj = s[j % n];
                while tj <= t0 {
                    tj += total;
                }
                if tj >= t1 {
                    break;
                }
                let h = -d.cross(dense[j % n] - p0) / l; // right of the chord = outward
                if h.abs() > best.abs() {
                    best = h;
                }
            }
            best
        })
        .collect();
    (0..m)
        .map(|i| {
            if fixed[i] {
                return pts[i];
            }
            let (prev, next) = ((i + m - 1) % m, (i + 1) % m);
            let (l0, l1) = ((pts[i] - pts[prev]).hypot(), (pts[next] - pts[i]).hypot());
            let tangent = pts[next] - pts[prev];
            if tangent.hypot() < 1e-9 || l0 + l1 < 1e-9 {
                return pts[i];
            }
            let outward = kurbo::Vec2::new(tangent.y, -tangent.x).normalize();
            let d = 2.0 / 3.0 * (bulge[prev] * l0 + bulge[i] * l1) / (l0 + l1);
            pts[i] + outward * d
        })
        .collect()
}

/// Point at arc length `t` (taken modulo the perimeter) along a ring with cumulative lengths `s`.
fn point_at(dense: &[Point], s: &[f64], t: f64) -> Point {
    let n = dense.len();
    let t = t.rem_euclid(s[n]);
    let i = s.partition_point(|&v| v <= t).clamp(1, n) - 1;
    let seg = s[i + 1] - s[i];
    let f = if seg > 0.0 { (t - s[i]) / seg } else { 0.0 };
    dense[i].lerp(dense[(i + 1) % n], f)
}

/// The dense point of the run from key `ka` to key `kb` farthest from the chords of the run's
/// even sampling (`max_edge` apart), with its distance.
fn worst_point(dense: &[Point], s: &[f64], ka: usize, kb: usize, max_edge: f64) -> (usize, f64) {
    let n = dense.len();
    let total = s[n];
    let a = s[ka];
    let mut b = s[kb];
    if b <= a {
        b += total;
    }
    let m = ((b - a) / max_edge).ceil().max(1.0) as usize;
    let step = (b - a) / m as f64;
    let mut worst = (ka, 0.0f64);
    let mut i = (ka + 1) % n;
    for j in 0..m {
        let end = a + step * (j + 1) as f64;
        let chord = kurbo::Line::new(
            point_at(dense, s, a + step * j as f64),
            point_at(dense, s, end),
        );
        while i != kb {
            let mut t = s[i];
            if t < a {
                t += total;
            }
            if t > end {
                break;
            }
            let d = chord.nearest(dense[i], 1e-9).distance_sq.sqrt();
            if d > worst.1 {
                worst = (i, d);
            }
            i = (i + 1) % n;
        }
    }
    worst
}

/// Adds key points until the even sampling of every run between key points stays within
/// [`MAX_DEVIATION`] of the curve: where a run strays, its farthest point becomes a key point
/// (Douglas–Peucker on the sampled runs). These are the outline's salient points: tight bends
/// and rounded corners that the turning-angle test alone misses.
fn refine_keys(dense: &[Point], s: &[f64], keys: &[usize], max_edge: f64) -> Vec<usize> {
    let mut keys = keys.to_vec();
    for _ in 0..64 {
        let m = keys.len();
        let mut add = Vec::new();
        for k in 0..m {
            let (ka, kb) = (keys[k], keys[(k + 1) % m]);
            let (i, d) = worst_point(dense, s, ka, kb, max_edge);
            if d > MAX_DEVIATION && i != ka && i != kb {
                add.push(i);
            }
        }
        if add.is_empty() {
            break;
        }
        keys.extend(add);
        keys.sort_unstable();
        keys.dedup();
    }
    keys
}

use kurbo::ParamCurveNearest;

/// Whether `p` lies inside `ring` by more than `margin`.
fn inside_by(ring: &[Point], p: Point, margin: f64) -> bool {
    let (x0, y0, x1, y1) = crate::geometry::bbox(ring);
    if p.x <= x0 || p.x >= x1 || p.y <= y0 || p.y >= y1 {
        return false;
    }
    winding(&[ring], p) != 0 && distance_to_rings(&[ring], p) > margin
}

fn min_angle_deg(a: Point, b: Point, c: Point) -> f64 {
    let ang = |p: Point, q: Point, r: Point| {
        let u = q - p;
        let v = r - p;
        u.cross(v).abs().atan2(u.dot(v)).to_degrees()
    };
    ang(a, b, c).min(ang(b, c, a)).min(ang(c, a, b))
}

/// One connection triangle per edge of a minimum spanning tree over the strokes (weights: the
/// nearest distance between their vertices).
fn connection_triangles(strokes: &[StrokeTemplate]) -> Vec<[VertexRef; 3]> {
    let m = strokes.len();
    let mut pairs = Vec::new();
    for a in 0..m {
        for b in a + 1..m {
            let mut best = (f64::INFINITY, 0, 0);
            for (i, p) in strokes[a].outline.iter().enumerate() {
                for (j, q) in strokes[b].outline.iter().enumerate() {
                    let d = (*p - *q).hypot2();
                    if d < best.0 {
                        best = (d, i, j);
                    }
                }
            }
            pairs.push((best.0, a, b));
        }
    }
    pairs.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
    let mut sets = crate::disjoint::DisjointSets::new(m);
    pairs
        .into_iter()
        .filter(|&(_, a, b)| sets.union(a, b))
        .map(|(_, a, b)| connect(strokes, a, b))
        .collect()
}

/// The best-shaped triangle with one or two corners on each of strokes `a` and `b`, near where
/// they come closest.
fn connect(strokes: &[StrokeTemplate], a: usize, b: usize) -> [VertexRef; 3] {
    let (pa, pb) = (&strokes[a].outline, &strokes[b].outline);
    let mut close: Vec<(f64, usize, usize)> = Vec::new();
    for (i, p) in pa.iter().enumerate() {
        for (j, q) in pb.iter().enumerate() {
            close.push(((*p - *q).hypot2(), i, j));
        }
    }
    close.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
    let v = |stroke: usize, index: usize| VertexRef {
        stroke: stroke as u16,
        index: index as u16,
    };
    let pos = |r: VertexRef| strokes[r.stroke as usize].outline[r.index as usize];
    let mut best: Option<(f64, [VertexRef; 3])> = None;
    for &(_, i, j) in close.iter().take(16) {
        let (na, nb) = (pa.len(), pb.len());
        let thirds = [
            v(a, (i + 1) % na),
            v(a, (i + na - 1) % na),
            v(b, (j + 1) % nb),
            v(b, (j + nb - 1) % nb),
        ];
        for t in thirds {
            let tri = [v(a, i), v(b, j), t];
            let (p, q, r) = (pos(tri[0]), pos(tri[1]), pos(tri[2]));
            let area = triangle_area(p, q, r).abs();
            // Prefer well-shaped triangles of some size; never a degenerate one if avoidable.
            let score = if area >= 4.0 {
                min_angle_deg(p, q, r)
            } else {
                area / 4.0 - 1.0
            };
            if best.as_ref().is_none_or(|(s, _)| score > *s) {
                best = Some((score, tri));
            }
        }
    }
    let mut tri = best
        .map(|b| b.1)
        .unwrap_or([v(a, 0), v(b, 0), v(a, 1 % pa.len())]);
    if triangle_area(pos(tri[0]), pos(tri[1]), pos(tri[2])) < 0.0 {
        tri.swap(1, 2);
    }
    tri
}
