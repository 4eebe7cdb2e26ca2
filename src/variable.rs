//! `zimorph variable`: one TrueType variable font whose axis `MRPH` (0 = source … 100 = target)
//! walks the as-rigid-as-possible path of every glyph.
//!
//! A variable font interpolates linearly between masters, and an ARAP path (paper eqs. 1–6)
//! is not linear: rotations turn the strokes. So each glyph gets its own intermediate masters
//! (gvar intermediate regions, one tent per master): the path is sampled at every whole axis
//! value 0, 1, …, 100, and masters are added greedily where the piecewise-linear font is
//! farthest from the true ARAP shape, until it is within the tolerance everywhere (or the
//! master budget is spent, which the report counts). The deviation is measured on the font as
//! written — rounded base coordinates and rounded deltas — as the largest distance of a vertex
//! from its true position.
//!
//! Strokes stay separate, overlapping contours (the OVERLAP_SIMPLE flag is set), so every
//! master has the same point structure and none needs a union. A glyph the method could not
//! morph (the fallback) holds both endpoint outlines and switches between them at axis 50:
//! the hidden one is collapsed to a point. Advances (and vertical metrics) vary with the
//! phantom points.

use crate::error::{Error, Result};
use crate::geometry::signed_area;
use crate::morph::{
    run_glyphs, run_job, GlyphReport, Method, Morph, MorphOptions, MorphReport, Prepared, Shape,
    Slot,
};
use crate::output::{assemble, simple_glyph, FontMeta, Metrics};
use kurbo::{Affine, BezPath, PathEl, Point, Vec2};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;
use write_fonts::read::tables::glyf::CurvePoint;
use write_fonts::tables::fvar::InstanceRecord;
use write_fonts::tables::fvar::{AxisInstanceArrays, Fvar, VariationAxisRecord};
use write_fonts::tables::glyf::{Bbox, Contour, Glyph as WGlyph, SimpleGlyph};
use write_fonts::tables::gvar::{GlyphDelta, GlyphDeltas, GlyphVariations, Gvar, Tent};
use write_fonts::tables::stat::{AxisRecord, AxisValue, AxisValueTableFlags, Stat};
use write_fonts::types::{F2Dot14, Fixed, GlyphId, NameId, Tag};

/// The axis tag: a private (upper-case) tag for "morph".
pub const AXIS: Tag = Tag::new(b"MRPH");

/// Axis values at which the ARAP path is sampled and the deviation measured: 0, 1, …, 100.
pub const SAMPLES: usize = 101;

/// The largest deviation from the ARAP shape the font may show, in font units.
pub const MAX_DEVIATION: f64 = 2.0;

/// Vertices within this distance (font units) of their neighbours' segment at every axis
/// value are left out of the variable font's outline.
pub const SIMPLIFY: f64 = 0.5;

/// Deltas a renderer can infer within this distance (font units) are not stored.
pub const IUP_TOLERANCE: f64 = 0.5;

/// Named instances (axis values).
pub const INSTANCES: [u16; 5] = [0, 25, 50, 75, 100];

/// Name IDs: the axis, then one per instance.
const AXIS_NAME_ID: u16 = 256;

/// What `variable` does besides what `morph` does.
#[derive(Debug, Clone)]
pub struct VariableOptions {
    pub morph: MorphOptions,
    /// At most this many masters per glyph, the two ends included.
    pub max_masters: usize,
    /// Masters are added until no vertex is farther than this from its ARAP position at any
    /// whole axis value (font units; at most [`MAX_DEVIATION`]).
    pub tolerance: f64,
}

impl Default for VariableOptions {
    fn default() -> Self {
        VariableOptions {
            morph: MorphOptions::new(crate::charset::Charset::gb2312()),
            max_masters: 16,
            tolerance: 1.5,
        }
    }
}

/// What a variable-font build did.
#[derive(Debug, Clone, serde::Serialize)]
pub struct VariableReport {
    /// Glyphs whose outlines move along the ARAP path.
    pub moving_glyphs: usize,
    /// Fallback glyphs that switch from the source outline to the target's at axis 50.
    pub switching_glyphs: usize,
    /// Moving glyphs per number of masters (the two ends included).
    pub masters: BTreeMap<usize, usize>,
    /// Largest deviation from the ARAP shape over all moving glyphs and axis values (font units).
    pub max_deviation: f64,
    /// Per axis value 0 … 100, the largest deviation over all moving glyphs.
    pub deviation_at: Vec<f64>,
    /// Moving glyphs whose deviation exceeds [`MAX_DEVIATION`] (master budget spent).
    pub over_limit: usize,
    /// Size of the font and of its gvar table, in bytes.
    pub bytes: usize,
    pub gvar_bytes: usize,
    /// Outline points over all glyphs (the phantom points not counted).
    pub points: usize,
    pub seconds: f64,
    pub morph: MorphReport,
}

impl VariableReport {
    pub fn summary(&self) -> String {
        let masters: Vec<String> = self
            .masters
            .iter()
            .map(|(m, n)| format!("{n}×{m}"))
            .collect();
        format!(
            "{} moving glyphs (masters: {}), {} switching at 50, max deviation {:.2} units, {} over {MAX_DEVIATION}; {} bytes ({} gvar); {}",
            self.moving_glyphs,
            masters.join(" "),
            self.switching_glyphs,
            self.max_deviation,
            self.over_limit,
            self.bytes,
            self.gvar_bytes,
            self.morph.summary()
        )
    }
}

/// One glyph of the variable font: its default outline and metrics, and its variations.
#[derive(Debug, Clone, Default)]
pub struct VarGlyph {
    pub glyph: Option<SimpleGlyph>,
    pub metrics: Metrics,
    pub variations: Vec<GlyphDeltas>,
    /// Masters of a moving glyph, and its deviation at each sample.
    pub moving: Option<(usize, Vec<f64>)>,
    pub switching: bool,
}

/// A master: where on the axis (normalised, 0..1), the points (outline, in glyf order) and
/// the metrics there.
struct Master {
    at: f64,
    points: Vec<(i16, i16)>,
    metrics: Metrics,
}

fn f2dot14(t: f64) -> F2Dot14 {
    F2Dot14::from_f32(t as f32)
}

fn round_point(p: Point) -> (i16, i16) {
    let r = |v: f64| v.round().clamp(-32768.0, 32767.0) as i16;
    (r(p.x), r(p.y))
}

fn delta(a: i16, b: i16) -> i16 {
    (b as i32 - a as i32).clamp(-32768, 32767) as i16
}

/// The gvar tuples of a glyph with these masters (sorted by position, the first at 0 and the
/// default): master j gets the tent (at[j-1], at[j], at[j+1]) — the last (at[j-1], 1, 1) — so
/// the font between two neighbouring masters is their linear blend. Masters equal to the
/// default are left out (their tuple would add nothing). With `iup` = (tolerance, contour
/// ends), deltas a renderer can infer within the tolerance are left out (write-fonts' IUP
/// optimisation). Also returns, per master, the outline deltas as a renderer applies them.
fn tuples(masters: &[Master], iup: Option<(f64, &[usize])>) -> (Vec<GlyphDeltas>, Vec<Vec<Vec2>>) {
    let base = &masters[0];
    let q: Vec<F2Dot14> = masters.iter().map(|m| f2dot14(m.at)).collect();
    let n = base.points.len();
    let mut out = Vec::new();
    let mut applied = vec![vec![Vec2::ZERO; n]];
    let phantom = |m: &Metrics| -> [Point; 4] {
        let (adv, top) = m.vertical.map_or((0.0, 0.0), |v| (v.0 as f64, v.1 as f64));
        [
            Point::ZERO,
            Point::new(m.advance as f64, 0.0),
            Point::new(0.0, top),
            Point::new(0.0, top - adv),
        ]
    };
    let coords: Vec<Point> = base
        .points
        .iter()
        .map(|p| Point::new(p.0 as f64, p.1 as f64))
        .chain(phantom(&base.metrics))
        .collect();
    for j in 1..masters.len() {
        let m = &masters[j];
        let full: Vec<Vec2> = base
            .points
            .iter()
            .zip(&m.points)
            .map(|(a, b)| Vec2::new(delta(a.0, b.0) as f64, delta(a.1, b.1) as f64))
            .chain(
                phantom(&base.metrics)
                    .iter()
                    .zip(phantom(&m.metrics))
                    .map(|(a, b)| (b - *a).round()),
            )
            .collect();
        let as_delta = |d: &Vec2| {
            GlyphDelta::required(
                d.x.clamp(-32768.0, 32767.0) as i16,
                d.y.clamp(-32768.0, 32767.0) as i16,
            )
        };
        if full.iter().all(|d| d.x == 0.0 && d.y == 0.0) {
            applied.push(vec![Vec2::ZERO; n]);
            continue;
        }
        let deltas: Vec<GlyphDelta> = match iup {
            Some((tolerance, ends)) if n > 0 => write_fonts::tables::gvar::iup::iup_delta_optimize(
                full.clone(),
                coords.clone(),
                tolerance,
                ends,
            )
            .unwrap_or_else(|_| full.iter().map(as_delta).collect()),
            _ => full.iter().map(as_delta).collect(),
        };
        applied.push(match iup {
            Some((_, ends)) if n > 0 => infer_deltas(&coords[..n], &deltas[..n], ends),
            _ => full[..n].to_vec(),
        });
        let max = if j + 1 < masters.len() {
            q[j + 1]
        } else {
            q[j]
        };
        out.push(GlyphDeltas::new(
            vec![Tent::new(q[j], Some((q[j - 1], max)))],
            deltas,
        ));
    }
    (out, applied)
}

/// The default outline: `points` split at `ends` (last index of each contour), with on-curve
/// flags, the overlap flag set when there is more than one contour.
fn simple(points: &[(i16, i16)], on_curve: &[bool], ends: &[usize]) -> Option<SimpleGlyph> {
    if points.is_empty() {
        return None;
    }
    let mut contours = Vec::with_capacity(ends.len());
    let mut start = 0;
    for &end in ends {
        let c: Vec<CurvePoint> = (start..=end)
            .map(|i| CurvePoint::new(points[i].0, points[i].1, on_curve[i]))
            .collect();
        contours.push(Contour::from(c));
        start = end + 1;
    }
    let mut g = SimpleGlyph {
        bbox: Bbox::default(),
        contours,
        instructions: Vec::new(),
        overlaps: ends.len() > 1,
    };
    g.recompute_bounding_box();
    Some(g)
}

/// The points of a path as TrueType contours (cubics made quadratic, clockwise outers): the
/// points, their on-curve flags and the last index of each contour.
fn contour_points(path: &BezPath) -> (Vec<Point>, Vec<bool>, Vec<usize>) {
    let q = crate::output::to_quadratic(path);
    let (mut pts, mut on, mut ends) = (Vec::new(), Vec::new(), Vec::new());
    let mut start = 0;
    let close = |pts: &mut Vec<Point>, on: &mut Vec<bool>, ends: &mut Vec<usize>, start: usize| {
        if pts.len() > start + 1 && pts[pts.len() - 1] == pts[start] && on[pts.len() - 1] {
            pts.pop();
            on.pop();
        }
        if pts.len() > start {
            ends.push(pts.len() - 1);
        }
    };
    for el in q.elements() {
        match *el {
            PathEl::MoveTo(p) => {
                close(&mut pts, &mut on, &mut ends, start);
                start = pts.len();
                pts.push(p);
                on.push(true);
            }
            PathEl::LineTo(p) => {
                pts.push(p);
                on.push(true);
            }
            PathEl::QuadTo(c, p) => {
                pts.extend([c, p]);
                on.extend([false, true]);
            }
            PathEl::CurveTo(..) => {}
            PathEl::ClosePath => {}
        }
    }
    close(&mut pts, &mut on, &mut ends, start);
    (pts, on, ends)
}

/// Sample index ↔ normalised axis position, as the font stores it (F2Dot14).
fn position(k: usize) -> f64 {
    f2dot14(k as f64 / (SAMPLES - 1) as f64).to_f32() as f64
}

/// Distance from `p` to the segment `a`–`b`.
fn to_segment(p: Point, a: Point, b: Point) -> f64 {
    let ab = b - a;
    let len2 = ab.hypot2();
    let u = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * u)).hypot()
}

/// Which vertices of each ring (`ends`: last index of each) the font keeps: a vertex is left
/// out when, at every sample, it lies within `eps` of the segment between its kept neighbours
/// (Douglas–Peucker run on all samples at once, so the point structure is the same at every
/// axis value).
fn simplify(samples: &[Vec<Point>], ends: &[usize], eps: f64) -> Vec<bool> {
    let n = samples[0].len();
    let mut keep = vec![false; n];
    let far = |i: usize, j: usize, ring: &[usize]| -> Option<(usize, f64)> {
        let mut best: Option<(usize, f64)> = None;
        for &k in &ring[i + 1..j] {
            let d = samples
                .iter()
                .map(|s| to_segment(s[k], s[ring[i]], s[ring[j]]))
                .fold(0.0, f64::max);
            if best.is_none_or(|b| d > b.1) {
                best = Some((k, d));
            }
        }
        best
    };
    let mut start = 0;
    for &end in ends {
        let len = end + 1 - start;
        if len <= 4 {
            keep[start..=end].iter_mut().for_each(|k| *k = true);
            start = end + 1;
            continue;
        }
        // Anchors: the first vertex and the one farthest from it; the ring as a path
        // through both, closed by the first again.
        let first = start;
        let opposite = (start..=end)
            .max_by(|&a, &b| {
                let d = |k: usize| (samples[0][k] - samples[0][first]).hypot2();
                d(a).total_cmp(&d(b))
            })
            .unwrap_or(first);
        let ring: Vec<usize> = (start..=end).chain(std::iter::once(start)).collect();
        keep[first] = true;
        keep[opposite] = true;
        let mut stack = vec![(0, opposite - start), (opposite - start, len)];
        while let Some((i, j)) = stack.pop() {
            if j <= i + 1 {
                continue;
            }
            if let Some((k, d)) = far(i, j, &ring) {
                if d > eps {
                    keep[k] = true;
                    let m = k - start;
                    stack.push((i, m));
                    stack.push((m, j));
                }
            }
        }
        start = end + 1;
    }
    keep
}

/// How the font's outline relates to the full vertex list: the kept vertices, and for each
/// vertex the kept neighbours it lies between (itself twice when kept).
struct Structure {
    kept: Vec<usize>,
    /// Per vertex: positions in `kept` of the kept vertex before and after it on its ring.
    between: Vec<(usize, usize)>,
    /// Last index in `kept` of each contour.
    ends: Vec<usize>,
}

impl Structure {
    fn new(keep: &[bool], ring_ends: &[usize]) -> Structure {
        let mut kept = Vec::new();
        let mut between = vec![(0, 0); keep.len()];
        let mut ends = Vec::new();
        let mut start = 0;
        for &end in ring_ends {
            let first = kept.len();
            for v in start..=end {
                if keep[v] {
                    kept.push(v);
                }
            }
            let last = kept.len() - 1;
            // Walk the ring: each vertex lies between the last kept one and the next.
            let mut prev = last;
            for v in start..=end {
                if keep[v] {
                    prev = kept[first..=last].iter().position(|&k| k == v).unwrap() + first;
                    between[v] = (prev, prev);
                } else {
                    let next = if prev == last { first } else { prev + 1 };
                    between[v] = (prev, next);
                }
            }
            ends.push(last);
            start = end + 1;
        }
        Structure {
            kept,
            between,
            ends,
        }
    }
}

/// Per sample, the largest distance of a true vertex (`samples[k]`, all vertices) from the
/// font's outline there: the masters at sample indices `at` with kept points `masters[j]`
/// (as the font stores them: rounded, deltas inferred where IUP left them out), blended
/// linearly between neighbouring masters. A kept vertex is measured to its own point, a
/// left-out one to the segment of its kept neighbours.
fn deviations(
    samples: &[Vec<Point>],
    st: &Structure,
    at: &[usize],
    masters: &[Vec<Point>],
) -> Vec<f64> {
    let mut out = vec![0.0; samples.len()];
    let mut blend = vec![Point::ZERO; st.kept.len()];
    for w in 0..at.len() - 1 {
        let (a, b) = (at[w], at[w + 1]);
        let (qa, qb) = (position(a), position(b));
        for (k, dev) in out.iter_mut().enumerate().take(b + 1).skip(a) {
            let u = if qb > qa {
                (position(k) - qa) / (qb - qa)
            } else {
                0.0
            };
            for (x, (pa, pb)) in blend.iter_mut().zip(masters[w].iter().zip(&masters[w + 1])) {
                *x = pa.lerp(*pb, u);
            }
            let mut worst: f64 = 0.0;
            for (v, truth) in samples[k].iter().enumerate() {
                let (i, j) = st.between[v];
                let d = if i == j {
                    (blend[i] - *truth).hypot()
                } else {
                    to_segment(*truth, blend[i], blend[j])
                };
                worst = worst.max(d);
            }
            *dev = worst;
        }
    }
    out
}

/// The masters of a moving glyph: sample indices, greedily added at the worst sample until
/// every deviation is within `tolerance` or there are `max` masters; with the deviation per
/// sample of the result.
fn place_masters(
    samples: &[Vec<Point>],
    st: &Structure,
    tolerance: f64,
    max: usize,
) -> (Vec<usize>, Vec<f64>) {
    let round = |k: usize| -> Vec<Point> {
        st.kept
            .iter()
            .map(|&v| {
                let (x, y) = round_point(samples[k][v]);
                Point::new(x as f64, y as f64)
            })
            .collect()
    };
    let mut at = vec![0, samples.len() - 1];
    let mut rounded = vec![round(0), round(samples.len() - 1)];
    loop {
        let dev = deviations(samples, st, &at, &rounded);
        let (worst, &d) = dev
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .expect("samples are never empty");
        if d <= tolerance || at.len() >= max.max(2) || at.contains(&worst) {
            return (at, dev);
        }
        let i = at.partition_point(|&a| a < worst);
        at.insert(i, worst);
        rounded.insert(i, round(worst));
    }
}

/// The deltas a renderer infers for the points a tuple leaves out (gvar "inferred deltas for
/// un-referenced point numbers"): per contour, each coordinate interpolated between the
/// nearest referenced points before and after, or the nearer one's delta outside their range.
fn infer_deltas(coords: &[Point], deltas: &[GlyphDelta], ends: &[usize]) -> Vec<Vec2> {
    let mut out: Vec<Vec2> = deltas
        .iter()
        .map(|d| Vec2::new(d.x as f64, d.y as f64))
        .collect();
    let mut start = 0;
    for &end in ends {
        let idx: Vec<usize> = (start..=end).filter(|&i| deltas[i].required).collect();
        if idx.is_empty() {
            for d in &mut out[start..=end] {
                *d = Vec2::ZERO;
            }
        } else if idx.len() < end + 1 - start {
            let n = end + 1 - start;
            for (w, &r1) in idx.iter().enumerate() {
                let r2 = idx[(w + 1) % idx.len()];
                // The points strictly between r1 and r2, going round the contour.
                let mut i = if r1 == end { start } else { r1 + 1 };
                let mut guard = 0;
                while i != r2 && guard < n {
                    let c = coords[i];
                    let (c1, c2) = (coords[r1], coords[r2]);
                    let (d1, d2) = (out[r1], out[r2]);
                    let axis = |x: f64, x1: f64, x2: f64, d1: f64, d2: f64| -> f64 {
                        let (lo, hi, dl, dh) = if x1 <= x2 {
                            (x1, x2, d1, d2)
                        } else {
                            (x2, x1, d2, d1)
                        };
                        if x <= lo {
                            dl
                        } else if x >= hi {
                            dh
                        } else if hi > lo {
                            dl + (x - lo) / (hi - lo) * (dh - dl)
                        } else {
                            dl
                        }
                    };
                    out[i] = Vec2::new(
                        axis(c.x, c1.x, c2.x, d1.x, d2.x),
                        axis(c.y, c1.y, c2.y, d1.y, d2.y),
                    );
                    i = if i == end { start } else { i + 1 };
                    guard += 1;
                }
            }
        }
        start = end + 1;
    }
    out
}

impl VarGlyph {
    /// A glyph whose mesh moves along the ARAP path.
    fn moving(
        morph: &Morph,
        p: &Prepared,
        mesh: &crate::mesh::Mesh,
        arap: &crate::arap::Interpolator,
        opts: &VariableOptions,
    ) -> VarGlyph {
        let metrics = p.metrics_at(0.0);
        if mesh.source.is_empty() {
            let masters = [
                Master {
                    at: 0.0,
                    points: vec![],
                    metrics,
                },
                Master {
                    at: 1.0,
                    points: vec![],
                    metrics: p.metrics_at(1.0),
                },
            ];
            return VarGlyph {
                glyph: None,
                metrics,
                variations: tuples(&masters, None).0,
                moving: None,
                switching: false,
            };
        }
        let samples: Vec<Vec<Point>> = (0..SAMPLES)
            .map(|k| {
                let t = k as f64 / (SAMPLES - 1) as f64;
                let to_out = morph.to_out(t);
                arap.at(t).into_iter().map(|q| to_out * q).collect()
            })
            .collect();
        // Contour order: TrueType direction (clockwise outers). Strokes are separate filled
        // shapes, each made clockwise; a generic morph keeps its holes, so it is turned as a whole.
        let rings: Vec<std::ops::Range<usize>> =
            mesh.rings.windows(2).map(|w| w[0]..w[1]).collect();
        let area = |r: &std::ops::Range<usize>| signed_area(&samples[0][r.clone()]);
        let whole = rings.iter().map(area).sum::<f64>() > 0.0;
        let mut order = Vec::with_capacity(mesh.source.len());
        let mut ends = Vec::with_capacity(rings.len());
        for r in &rings {
            let flip = if p.report.method == Method::Stroke {
                area(r) > 0.0
            } else {
                whole
            };
            if flip {
                order.extend(r.clone().rev());
            } else {
                order.extend(r.clone());
            }
            ends.push(order.len() - 1);
        }
        let samples: Vec<Vec<Point>> = samples
            .into_iter()
            .map(|s| order.iter().map(|&i| s[i]).collect())
            .collect();
        let keep = simplify(&samples, &ends, SIMPLIFY);
        let st = Structure::new(&keep, &ends);
        let (at, plain_dev) = place_masters(&samples, &st, opts.tolerance, opts.max_masters);
        let masters: Vec<Master> = at
            .iter()
            .map(|&k| Master {
                at: position(k),
                points: st
                    .kept
                    .iter()
                    .map(|&v| round_point(samples[k][v]))
                    .collect(),
                metrics: p.metrics_at(k as f64 / (SAMPLES - 1) as f64),
            })
            .collect();
        // With IUP, measured on the deltas as a renderer infers them; kept only within the limit.
        let base: Vec<Point> = masters[0]
            .points
            .iter()
            .map(|q| Point::new(q.0 as f64, q.1 as f64))
            .collect();
        let (iup, applied) = tuples(&masters, Some((IUP_TOLERANCE, &st.ends)));
        let effective: Vec<Vec<Point>> = applied
            .iter()
            .map(|d| base.iter().zip(d).map(|(b, d)| *b + *d).collect())
            .collect();
        let iup_dev = deviations(&samples, &st, &at, &effective);
        let worst = |d: &[f64]| d.iter().copied().fold(0.0, f64::max);
        let (variations, dev) = if worst(&iup_dev) <= MAX_DEVIATION.max(worst(&plain_dev)) {
            (iup, iup_dev)
        } else {
            (tuples(&masters, None).0, plain_dev)
        };
        VarGlyph {
            glyph: simple(&masters[0].points, &vec![true; st.kept.len()], &st.ends),
            metrics,
            variations,
            moving: Some((at.len(), dev)),
            switching: false,
        }
    }

    /// A fallback glyph: the source outline `a` up to axis 50, the target's `b` after it (in
    /// the template box, carried to output units by `to_out(t)` as the static fallback is);
    /// with only one of them, that one throughout.
    fn switching(
        a: Option<&BezPath>,
        b: Option<&BezPath>,
        to_out: impl Fn(f64) -> Affine,
        metrics: impl Fn(f64) -> Metrics,
    ) -> VarGlyph {
        let (pa, oa, ea) = a.map(contour_points).unwrap_or_default();
        let (pb, ob, eb) = b.map(contour_points).unwrap_or_default();
        let master = |at: f64, points: &[Point]| {
            let m = to_out(at);
            Master {
                at,
                points: points.iter().map(|&q| round_point(m * q)).collect(),
                metrics: metrics(at),
            }
        };
        let both = a.is_some() && b.is_some() && pa != pb;
        let (on, ends, masters) = if !both {
            let (pts, on, ends) = if a.is_some() {
                (pa, oa, ea)
            } else {
                (pb, ob, eb)
            };
            (on, ends, vec![master(0.0, &pts), master(1.0, &pts)])
        } else {
            // The source shown and the target collapsed to one point, then the reverse, one
            // F2Dot14 step after the middle of the axis. An empty side collapses nothing.
            let at_a = |p: &[Point]| p.first().copied().unwrap_or(Point::ZERO);
            let (ca, cb) = (at_a(&pa), at_a(&pb));
            let show_a: Vec<Point> = pa.iter().copied().chain(pb.iter().map(|_| cb)).collect();
            let show_b: Vec<Point> = pa.iter().map(|_| ca).chain(pb.iter().copied()).collect();
            let on: Vec<bool> = oa.into_iter().chain(ob).collect();
            let ends: Vec<usize> = ea
                .iter()
                .copied()
                .chain(eb.iter().map(|e| e + pa.len()))
                .collect();
            let after = 0.5 + 1.0 / 16384.0;
            let masters = vec![
                master(0.0, &show_a),
                master(0.5, &show_a),
                master(after, &show_b),
                master(1.0, &show_b),
            ];
            (on, ends, masters)
        };
        VarGlyph {
            glyph: simple(&masters[0].points, &on, &ends),
            metrics: masters[0].metrics,
            switching: masters.len() > 2,
            variations: tuples(&masters, None).0,
            moving: None,
        }
    }

    /// The variable glyph of one slot.
    fn make(morph: &Morph, s: &Slot, opts: &VariableOptions) -> (GlyphReport, VarGlyph) {
        VarGlyph::from_prepared(morph, morph.prepare(s.out, s.source, s.target), opts)
    }

    /// The fallback of a slot whose pipeline failed: the endpoint outlines, switching at 50.
    fn after_panic(
        morph: &Morph,
        s: &Slot,
        why: String,
        opts: &VariableOptions,
    ) -> (GlyphReport, VarGlyph) {
        VarGlyph::from_prepared(morph, morph.fallback_prepared(s, why), opts)
    }

    fn from_prepared(
        morph: &Morph,
        mut p: Prepared,
        opts: &VariableOptions,
    ) -> (GlyphReport, VarGlyph) {
        let clock = Instant::now();
        let g = match &p.shape {
            Shape::Mesh { mesh, arap, .. } => VarGlyph::moving(morph, &p, mesh, arap, opts),
            Shape::Endpoints(a, b) => VarGlyph::switching(
                a.as_ref(),
                b.as_ref(),
                |t| morph.to_out(t),
                |t| p.metrics_at(t),
            ),
        };
        p.report.points = g
            .glyph
            .as_ref()
            .map_or(0, |g| g.contours.iter().map(|c| c.len()).sum());
        p.report.seconds[4] = clock.elapsed().as_secs_f64();
        (p.report, g)
    }
}

/// Builds the variable font of the charset's glyphs of two fonts.
pub fn variable_font<'a>(
    source: &'a crate::input::Font<'a>,
    target: &'a crate::input::Font<'a>,
    opts: &VariableOptions,
) -> Result<(Vec<u8>, VariableReport)> {
    let start = Instant::now();
    if !(opts.tolerance > 0.0 && opts.tolerance <= MAX_DEVIATION) {
        return Err(Error::Argument(format!(
            "--tolerance {}: give a deviation above 0 and at most {MAX_DEVIATION} font units",
            opts.tolerance
        )));
    }
    if opts.max_masters < 2 {
        return Err(Error::Argument(format!(
            "--masters {}: a variable font needs at least 2 masters (the two ends)",
            opts.max_masters
        )));
    }
    let run = run_glyphs(
        source,
        target,
        &[0.0, 1.0],
        &opts.morph,
        |m, s| VarGlyph::make(m, s, opts),
        |m, s, why| VarGlyph::after_panic(m, s, why, opts),
    )?;
    let family = opts
        .morph
        .family_name
        .clone()
        .unwrap_or_else(|| format!("{} to {}", source.info.family, target.info.family));
    let mut meta: FontMeta = run.morph.meta(0.0, &family);
    meta.extra_names.push((AXIS_NAME_ID, "Morph".into()));
    for (k, v) in INSTANCES.iter().enumerate() {
        meta.extra_names
            .push((AXIS_NAME_ID + 1 + k as u16, format!("Morph {v}")));
    }
    // Glyph 0 (.notdef) does not vary.
    let notdef = match simple_glyph(0, &run.notdef.path) {
        Ok(WGlyph::Simple(g)) => Some(g),
        _ => None,
    };
    let notdef = VarGlyph {
        glyph: notdef,
        metrics: Metrics {
            advance: run.notdef.advance,
            vertical: run.notdef.vertical,
        },
        ..Default::default()
    };
    let glyphs: Vec<&VarGlyph> = std::iter::once(&notdef).chain(&run.items).collect();
    let written: Vec<WGlyph> = glyphs
        .iter()
        .map(|g| g.glyph.clone().map_or(WGlyph::Empty, WGlyph::Simple))
        .collect();
    let metrics: Vec<Metrics> = glyphs.iter().map(|g| g.metrics).collect();
    let variations: Vec<GlyphVariations> = glyphs
        .iter()
        .enumerate()
        .map(|(gid, g)| GlyphVariations::new(GlyphId::new(gid as u32), g.variations.clone()))
        .collect();
    let err = |what: &str, e: String| Error::Build(format!("{what}: {e}"));
    let gvar = Gvar::new(variations, 1).map_err(|e| err("gvar", format!("{e:?}")))?;
    let gvar = write_fonts::dump_table(&gvar).map_err(|e| err("gvar", format!("{e:?}")))?;
    let fvar = Fvar::new(AxisInstanceArrays::new(
        vec![VariationAxisRecord::new(
            AXIS,
            Fixed::from_f64(0.0),
            Fixed::from_f64(0.0),
            Fixed::from_f64(100.0),
            0,
            NameId::new(AXIS_NAME_ID),
        )],
        INSTANCES
            .iter()
            .enumerate()
            .map(|(k, &v)| InstanceRecord {
                subfamily_name_id: NameId::new(AXIS_NAME_ID + 1 + k as u16),
                flags: 0,
                coordinates: vec![Fixed::from_f64(v as f64)],
                post_script_name_id: None,
            })
            .collect(),
    ));
    let fvar = write_fonts::dump_table(&fvar).map_err(|e| err("fvar", format!("{e:?}")))?;
    let stat = Stat {
        design_axes: vec![AxisRecord::new(AXIS, NameId::new(AXIS_NAME_ID), 0)].into(),
        offset_to_axis_values: Some(
            INSTANCES
                .iter()
                .enumerate()
                .map(|(k, &v)| {
                    AxisValue::format_1(
                        0,
                        AxisValueTableFlags::empty(),
                        NameId::new(AXIS_NAME_ID + 1 + k as u16),
                        Fixed::from_f64(v as f64),
                    )
                    .into()
                })
                .collect(),
        )
        .into(),
        elided_fallback_name_id: Some(NameId::new(2)),
    };
    let stat = write_fonts::dump_table(&stat).map_err(|e| err("STAT", format!("{e:?}")))?;
    let gvar_bytes = gvar.len();
    let font = assemble(
        &meta,
        &metrics,
        &written,
        &run.cmap,
        &[
            (Tag::new(b"fvar"), fvar),
            (Tag::new(b"gvar"), gvar),
            (Tag::new(b"STAT"), stat),
        ],
    )?;
    let mut masters = BTreeMap::new();
    let mut deviation_at = vec![0.0f64; SAMPLES];
    let mut over_limit = 0;
    for g in &run.items {
        if let Some((m, dev)) = &g.moving {
            *masters.entry(*m).or_insert(0) += 1;
            for (d, x) in deviation_at.iter_mut().zip(dev) {
                *d = d.max(*x);
            }
            if dev.iter().any(|&d| d > MAX_DEVIATION) {
                over_limit += 1;
            }
        }
    }
    let report = VariableReport {
        moving_glyphs: run.items.iter().filter(|g| g.moving.is_some()).count(),
        switching_glyphs: run.items.iter().filter(|g| g.switching).count(),
        masters,
        max_deviation: deviation_at.iter().copied().fold(0.0, f64::max),
        deviation_at,
        over_limit,
        bytes: font.len(),
        gvar_bytes,
        points: written
            .iter()
            .map(|g| match g {
                WGlyph::Simple(s) => s.contours.iter().map(|c| c.len()).sum(),
                _ => 0,
            })
            .sum(),
        seconds: start.elapsed().as_secs_f64(),
        morph: run.report,
    };
    Ok((font, report))
}

/// Reads both fonts, builds the variable font and writes it (and the report) atomically.
pub fn run_variable(
    source_arg: &str,
    target_arg: &str,
    out: &Path,
    report_path: Option<&Path>,
    opts: &VariableOptions,
) -> Result<VariableReport> {
    let outs: Vec<PathBuf> = vec![out.to_path_buf()];
    run_job(source_arg, target_arg, &outs, report_path, |s, t| {
        let (font, report) = variable_font(s, t, opts)?;
        Ok((vec![font], report))
    })
}
