//! Correspondence (paper §2.2): cutting a glyph into the template's strokes.
//!
//! 1. *Stroke extraction.* The template's medians are registered to the glyph's skeleton with
//!    CPD, affine then non-rigid. The non-rigid field is smooth and defined everywhere, so it
//!    carries the template's whole stroke outlines (hidden parts included) into the glyph.
//! 2. *Cutting.* Every outline sample of the glyph is labelled with the carried stroke whose
//!    boundary is nearest and faces the same way (normals agreeing), so crossings are cut by
//!    direction, not by distance alone.
//! 3. *Stroke registration.* Each visible key point is snapped to the nearest sample of its own
//!    stroke's part of the outline, and the samples between two snapped key points are placed
//!    evenly along the real outline between them (a visible stretch may pass from one contour
//!    to another inside the glyph, where this font's strokes join and the template's do not;
//!    where the outline between them runs round a stroke that joins this one, the way cuts
//!    across the join instead, see [`Samples::way`]); hidden points follow the visible ones,
//!    growing with a stroke wider than the template's ([`follow_hidden`]). A stroke whose
//!    outline cannot be fitted that way is rebuilt as its registered median swept with the
//!    glyph's own width (`sweep`), and only failing that kept as the field carried it. Each
//!    stroke is fitted twice, with its end caps' key points and without them (the cap then
//!    follows this font's outline between the key points beside it), and the fit that runs
//!    along more of the stroke's own outline is kept ([`along_own`]).
//!
//! The result has one polygon per template stroke with exactly the template's vertex count, so
//! two fonts decomposed against the same template are compatible by construction.
//!
//! This module runs the steps in order ([`decompose`]); their parts live in three submodules:
//! `samples` (the outline as the fit reads it, and the grids over it), `runs` (one stroke
//! fitted onto its part of the outline) and `grow` (the corners and gaps the fitted strokes
//! leave, and strokes fitted mostly outside the glyph, given back to them).

use crate::cpd::{self, Affine2, CpdParams, CpdStats};
use crate::geometry::resample_closed;
use crate::geometry::{cover, signed_area, Polygon};
use crate::outline::Outline;
use crate::simple::{is_simple, stays_simple};
use crate::skeleton::{skeleton, Skeleton};
use crate::template::Template;
use crate::triangulate::{fatness, Banded};
use kurbo::{Affine, Point, Vec2};

mod grow;
mod runs;
mod samples;
use grow::*;
use runs::*;
use samples::*;

/// Outline sample spacing for cutting and snapping.
const SAMPLE_STEP: f64 = 3.0;
/// At most this many points of each set go into the character-level registration.
const MAX_SKELETON_POINTS: usize = 220;
const MAX_MEDIAN_POINTS: usize = 110;
/// The affine registration sees every second skeleton point: its six parameters need fewer
/// than the field does. Measured on the first 1500 hanzi against all of them: affine CPU −57 %;
/// reconstruction IoU WenQuanYi 0.9791 → 0.9789 (p5 0.9184 → 0.9159), SungtiL 0.9579 →
/// 0.9578; synthetic strong 92.07 → 91.80 %, medium 99.47 → 99.53 %.
const AFFINE_POINTS: usize = 110;
/// A visible point is snapped only to outline within this distance (template units).
const SNAP_DISTANCE: f64 = 40.0;
/// The radius searched first when labelling an outline sample (see `register_and_fit`).
const NEAR_LABEL: f64 = 12.0;

/// A fitted stroke with more than this share of its area outside the glyph is not used as it
/// is (see [`outside_share`]), nor a stroke moved by [`relocate_lost`].
///
/// A Songti stroke is thin: a fit that runs along its outline a unit or two off on one side is
/// already a tenth outside. Measured on the first 1000 hanzi against 0.12 (together with
/// [`register_and_fit`]'s clamped candidate): reconstruction IoU SungtiL 0.9696 → 0.9707
/// (p5 0.9104 → 0.9191), WenQuanYi 0.9840 → 0.9843, FandolHei 0.9841 → 0.9844, KaitiM the
/// same; 0.25 gives the same as 0.18 and 0.35 less (SungtiL 0.9695).
const MAX_OUTSIDE: f64 = 0.18;
/// A settled fit with less than this share of the carried stroke's area has collapsed onto a
/// sliver of the outline (its runs snapped to one side of the stroke: AR PL SungtiL GB's 氧,
/// whose 乚 came out a sliver of 821 square units against its 52244 carried, all three
/// registrations alike, IoU 0.69): the stand-in takes its place where it fits the glyph. The
/// glyph's other nine strokes fitted at 0.56–0.84 of their carried area.
const COLLAPSED_FIT: f64 = 0.1;
/// The most of the area a stroke gains in [`take_corners`] or [`fill_gaps`] that may lie
/// outside the glyph (as a share of what it gains inside, or of its area).
const GROWN_OUTSIDE: f64 = 0.12;

/// A hash of a polygon's coordinates (their bits), for telling candidates apart quickly.
fn fingerprint(p: &[Point]) -> u64 {
    use std::hash::Hasher;
    let mut h = rustc_hash::FxHasher::default();
    for q in p {
        h.write_u64(q.x.to_bits());
        h.write_u64(q.y.to_bits());
    }
    h.finish()
}

/// Whether a stroke polygon can stand as it is: simple, counter-clockwise and with no more
/// than [`MAX_OUTSIDE`] of its area outside the glyph.
fn fits_glyph(p: &[Point], glyph: &Outline) -> bool {
    // Known simple, its edges are not tested against each other (instructions decomposing the
    // first 150 SungtiL hanzi 8.696 G -> 8.637 G, callgrind).
    is_simple(p) && outside_share(p, glyph, true) <= MAX_OUTSIDE
}

/// The share of the counter-clockwise polygon `p`'s area that lies outside the glyph (a union
/// already, so neither side needs simplifying first); 1 for a polygon with no area. `simple`:
/// `p` is known to be simple ([`Outline::overlap_area`]).
fn outside_share(p: &[Point], glyph: &Outline, simple: bool) -> f64 {
    let area = signed_area(p);
    if area <= 0.0 {
        return 1.0;
    }
    let inside = glyph.overlap_area(p, simple);
    ((area - inside) / area).max(0.0)
}

/// Something a user should know about a decomposition.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Warning {
    /// A registration stopped at its iteration limit.
    NotConverged { stage: &'static str },
    /// A stroke's polygon came out with (almost) no area.
    StrokeCollapsed { stroke: usize },
    /// A stroke's polygon crosses itself; the stroke was kept as the field carried it.
    SelfIntersecting { stroke: usize },
    /// A stroke found no part of the outline facing its own way.
    StrokeNotFound { stroke: usize },
    /// A stroke fitted with much of its area outside the glyph was moved onto an uncovered part
    /// beside it ([`relocate_lost`]): its outline there is matched by area moments, not fitted.
    StrokeRelocated { stroke: usize },
}

impl Warning {
    /// A short name for counting warnings by kind.
    pub fn kind(&self) -> &'static str {
        match self {
            Warning::NotConverged { .. } => "registration not converged",
            Warning::StrokeCollapsed { .. } => "stroke collapsed",
            Warning::SelfIntersecting { .. } => "stroke self-intersects",
            Warning::StrokeNotFound { .. } => "stroke not found on the outline",
            Warning::StrokeRelocated { .. } => "stroke relocated",
        }
    }
}

/// Why a glyph could not be decomposed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DecomposeError {
    #[error("the glyph is empty")]
    EmptyGlyph,
    #[error("no skeleton could be found in the glyph")]
    NoSkeleton,
}

/// A glyph cut into the template's strokes, in the template box.
#[derive(Debug, Clone, PartialEq)]
pub struct Decomposition {
    /// One polygon per template stroke, with the template stroke's vertex count.
    pub strokes: Vec<Polygon>,
    /// IoU of the union of `strokes` against the glyph.
    pub iou: f64,
    /// The IoU a retry is judged by: before the strokes' ends were stretched
    /// ([`stretch_ends`]).
    retry_iou: f64,
    pub warnings: Vec<Warning>,
    /// What it was registered against, for drawings.
    pub skeleton: Skeleton,
    /// The template's medians after registration.
    pub medians: Vec<Vec<Point>>,
    /// The glyph's outline samples and the stroke each was given to.
    pub labels: Vec<(Point, Option<u16>)>,
    /// Seconds spent in: skeleton, affine registration, non-rigid registration, stroke fitting.
    pub timings: [f64; 4],
    /// EM iterations of the affine and the non-rigid registration.
    pub iterations: [usize; 2],
    /// The registrations made and which was kept.
    pub tries: Tries,
}

/// The registrations [`decompose`] made for a glyph, for the benchmark's report.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Tries {
    /// Registrations made: 1 to 1 + [`RETRIES`].
    pub made: u8,
    /// Which was kept (0-based).
    pub kept: u8,
    /// Each registration made, in order (the first `made`).
    pub each: [Try; RETRIES + 1],
}

/// One registration and the strokes fitted after it, as [`decompose`] judged it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Try {
    /// The IoU a further retry is decided by ([`Decomposition`]'s `retry_iou`).
    pub retry_iou: f64,
    /// The IoU the best try is chosen by.
    pub iou: f64,
    /// CPU seconds of its registrations and stroke fit.
    pub seconds: f64,
}

/// Whether a further registration is made after one whose strokes reconstruct the glyph with
/// `retry_iou`: below [`DecomposeParams::retry_below`], or a NaN, were a measure to give one.
fn retry_wanted(retry_iou: f64, below: f64) -> bool {
    retry_iou < below || retry_iou.is_nan()
}

impl Tries {
    /// CPU seconds spent after the first registration (the retries' registrations and fits).
    pub fn retry_seconds(&self) -> f64 {
        self.each[1..self.made as usize]
            .iter()
            .map(|t| t.seconds)
            .sum()
    }

    /// The IoU kept and the seconds spent had the retries been made only below `below`
    /// (at most the `retry_below` they were made with: the tries made then are the first of
    /// these, and chosen by the same rule), for weighing the retries' cost against their gain.
    pub fn replay(&self, below: f64) -> (f64, f64) {
        let tries = &self.each[..self.made as usize];
        let mut best = tries[0];
        let mut seconds = best.seconds;
        for other in &tries[1..] {
            if !retry_wanted(best.retry_iou, below) {
                break;
            }
            seconds += other.seconds;
            if other.iou > best.iou {
                best = *other;
            }
        }
        (best.iou, seconds)
    }
}

/// How many further registrations [`DecomposeParams::retry`] holds.
pub const RETRIES: usize = 2;

/// Parameters of the registrations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecomposeParams {
    pub affine: CpdParams,
    pub nonrigid: CpdParams,
    /// Further registrations (affine, non-rigid), each tried in turn while the best one's
    /// strokes so far reconstruct the glyph with an IoU below `retry_below`; the best is kept.
    /// CPD finds a local optimum, and a glyph far from its template can fall into a wrong one.
    pub retry: [Option<(CpdParams, CpdParams)>; RETRIES],
    pub retry_below: f64,
}

impl Default for DecomposeParams {
    fn default() -> Self {
        // Both stop when the objective changes by less than 1e-4 of itself. Measured on the
        // first 1500 hanzi against 1e-5: CPD CPU time −22 %, decomposition wall −8 %;
        // reconstruction IoU WenQuanYi 0.9794 → 0.9791 (p5 0.9165 → 0.9186), SungtiL 0.9581 →
        // 0.9579, FandolHei 0.9782 → 0.9785, KaitiM 0.9913 (unchanged; strokes against the
        // template 0.9789 → 0.9791); synthetic medium / strong 99.53 / 91.80 → 99.47 / 92.07 %.
        let tolerance = 1e-4;
        let (affine, nonrigid) = (
            // Placement has aligned the ink boxes: start at a misalignment of ~0.3 (about 75
            // template units), not at the spread of the whole character.
            CpdParams {
                w: 0.1,
                max_iterations: 50,
                tolerance,
                sigma2: Some(0.09),
                ridge: 0.01,
                ..CpdParams::default()
            },
            CpdParams {
                w: 0.1,
                beta: 1.0,
                lambda: 2.0,
                max_iterations: 60,
                tolerance,
                // Against 40: reconstruction IoU within ±0.0001 on the first 1500 hanzi of
                // WenQuanYi, SungtiL and FandolHei (24 costs SungtiL 0.0007); instructions
                // −4.6 % decomposing the first 150 WenQuanYi hanzi (callgrind).
                rank: 30,
                sigma2: Some(0.03),
                ridge: 0.0,
            },
        );
        DecomposeParams {
            affine,
            nonrigid,
            // Two retries. One makes the field more local (β 0.5) to follow a radical drawn
            // unlike the template's (a Songti 阝 or 口); it reuses the first try's affine
            // registration. The other keeps the affine part nearer the identity and the field
            // stiffer (ridge 0.1, λ 4). Measured on the first 1000 hanzi of WenQuanYi Micro Hei
            // and AR PL SungtiL GB, the stiffer one alone raises the IoU mean by 0.004 and 0.005
            // and the 5th percentile by 0.02 for 10 % more time; as the first try it does worse
            // than the pair together. The local one, added as a third try, measured on the first
            // 1500 hanzi against two tries: reconstruction IoU SungtiL 0.9674 → 0.9696 (p5
            // 0.9018 → 0.9095, min 0.7286 → 0.7789), WenQuanYi 0.9832 → 0.9839 (p5 0.9291 →
            // 0.9310), FandolHei 0.9834 → 0.9843 (p5 0.9343 → 0.9372); synthetic (1500)
            // unchanged. β 0.3–0.7 and λ 1–4 do about as well.
            //
            // The local one goes first: after it, fewer glyphs still need the other. Against
            // the other order, on all GB2312 hanzi: glyphs fitted three times SungtiL 752 → 520,
            // WenQuanYi 316 → 278, FandolHei 284 → 246; reconstruction IoU SungtiL 0.9783 →
            // 0.9784 (p5 0.9483 the same), WenQuanYi 0.9889 → 0.9890 (p5 0.9581 → 0.9586),
            // FandolHei 0.9881 (p5 0.9585 → 0.9588), KaitiM the same; instructions decomposing
            // the first 300 SungtiL hanzi 21.78 G → 21.20 G (−2.6 %, callgrind); synthetic (1500)
            // the same (strong 93.67 % correct, mean stroke IoU 0.9717 → 0.9716). The benchmark
            // morphs (`bench morph`): fold-overs KaitiM → WenQuanYi 19 → 21, SungtiL → FandolHei
            // 62 → 66 (0.26 / 0.83 % → 0.28 / 0.89 %); hanzi IoU t = 0 SungtiL 0.9703 → 0.9704,
            // t = 1 p5 0.9546 → 0.9550 and 0.9535 → 0.9539, KaitiM at t = 0 the same.
            retry: [
                Some((
                    affine,
                    CpdParams {
                        beta: 0.5,
                        ..nonrigid
                    },
                )),
                Some((
                    CpdParams {
                        ridge: 0.1,
                        ..affine
                    },
                    CpdParams {
                        lambda: 4.0,
                        ..nonrigid
                    },
                )),
            ],
            // The tries are made below 0.95. Measured on the first 1000 hanzi against 0.9:
            // reconstruction IoU SungtiL 0.9714 → 0.9745 (p5 0.9212 → 0.9379), WenQuanYi
            // 0.9849 → 0.9865 (p5 0.9402 → 0.9543), FandolHei 0.9849 → 0.9864 (p5 0.9414 →
            // 0.9532), KaitiM the same; CPU +47 % on SungtiL, +18 % on WenQuanYi, none on
            // KaitiM (whose glyphs all reconstruct above it). 0.93 gains about half as much
            // (SungtiL 0.9733, p5 0.9354) for a third of the time.
            retry_below: 0.95,
        }
    }
}

fn thin<T: Clone>(v: &[T], max: usize) -> Vec<T> {
    let step = v.len().div_ceil(max).max(1);
    v.iter().step_by(step).cloned().collect()
}

/// Cuts `outline` (a glyph in the template box) into the strokes of `template`.
pub fn decompose(
    template: &Template,
    outline: &Outline,
    params: &DecomposeParams,
) -> Result<Decomposition, DecomposeError> {
    if outline.is_empty() {
        return Err(DecomposeError::EmptyGlyph);
    }
    let clock = std::time::Instant::now();
    let skel = skeleton(outline);
    let skeleton_time = clock.elapsed().as_secs_f64();
    if skel.points.len() < 3 {
        return Err(DecomposeError::NoSkeleton);
    }
    let clock = std::time::Instant::now();
    // The points both registrations move between: the skeleton's, and the template medians'.
    let x: Vec<Point> = thin(
        &skel.points.iter().map(|p| p.0).collect::<Vec<_>>(),
        MAX_SKELETON_POINTS,
    );
    let all_median: Vec<Point> = template
        .strokes
        .iter()
        .flat_map(|s| s.median.iter().copied())
        .collect();
    let y = thin(&all_median, MAX_MEDIAN_POINTS);
    let snapper = Snapper::new(outline);
    // Counted with the stroke fit, which the samples are for.
    let setup_time = clock.elapsed().as_secs_f64();
    // A try whose affine parameters an earlier try had gets the same affine registration: it
    // is kept rather than found again (the third try's is the first's).
    let mut affines: Vec<(CpdParams, (Affine2, CpdStats))> = Vec::new();
    let mut register = |affine: &CpdParams, nonrigid: &CpdParams| {
        let clock = std::time::Instant::now();
        let aff = match affines.iter().find(|(p, _)| p == affine) {
            Some((_, a)) => *a,
            None => {
                let a = cpd::affine(&thin(&x, AFFINE_POINTS), &y, affine);
                affines.push((*affine, a));
                a
            }
        };
        let seconds = clock.elapsed().as_secs_f64();
        let mut d = register_and_fit(template, outline, &snapper, &x, &y, aff, nonrigid);
        d.timings[1] = seconds;
        d
    };
    let judged = |d: &Decomposition| Try {
        retry_iou: d.retry_iou,
        iou: d.iou,
        seconds: d.timings.iter().sum(),
    };
    let mut best = register(&params.affine, &params.nonrigid);
    let mut tries = Tries {
        made: 1,
        ..Tries::default()
    };
    tries.each[0] = judged(&best);
    for (affine, nonrigid) in params.retry.iter().flatten() {
        if !retry_wanted(best.retry_iou, params.retry_below) {
            break;
        }
        let other = register(affine, nonrigid);
        let spent = [best.timings, other.timings];
        tries.each[tries.made as usize] = judged(&other);
        if other.iou > best.iou {
            best = other;
            tries.kept = tries.made;
        }
        tries.made += 1;
        for (k, t) in best.timings.iter_mut().enumerate() {
            *t = spent[0][k] + spent[1][k];
        }
    }
    best.timings[0] = skeleton_time;
    best.timings[3] += setup_time;
    best.tries = tries;
    best.skeleton = skel;
    Ok(best)
}

/// One registration of the template medians `y` to the skeleton points `x` (the affine part
/// given, found by the caller), the non-rigid part, and the strokes fitted after it onto the
/// outline's samples in `snapper` (the returned skeleton is left empty, and the affine time
/// is the caller's to fill in).
fn register_and_fit(
    template: &Template,
    outline: &Outline,
    snapper: &Snapper,
    x: &[Point],
    y: &[Point],
    (aff, st): (Affine2, CpdStats),
    nonrigid: &CpdParams,
) -> Decomposition {
    let mut warnings = Vec::new();
    let mut timings = [0.0; 4];
    let mut clock = std::time::Instant::now();
    let mut lap = |k: usize, timings: &mut [f64; 4]| {
        timings[k] += clock.elapsed().as_secs_f64();
        clock = std::time::Instant::now();
    };
    // 1. Medians registered to the skeleton: affine (given), then non-rigid.
    let mut iterations = [st.iterations, 0];
    if !st.converged {
        warnings.push(Warning::NotConverged { stage: "affine" });
    }
    let ya: Vec<Point> = y.iter().map(|p| aff.apply(*p)).collect();
    let (field, _, st) = cpd::nonrigid(x, &ya, nonrigid);
    iterations[1] = st.iterations;
    if !st.converged {
        warnings.push(Warning::NotConverged { stage: "non-rigid" });
    }
    lap(2, &mut timings);
    // Every median and outline point of the template, carried at once.
    let parts = || {
        let medians = template.strokes.iter().map(|s| s.median.as_slice());
        medians.chain(template.strokes.iter().map(|s| s.outline.as_slice()))
    };
    let all: Vec<Point> = parts().flatten().map(|p| aff.apply(*p)).collect();
    let mut moved = field.apply_all(&all).into_iter();
    let mut carried: Vec<Polygon> = parts()
        .map(|part| moved.by_ref().take(part.len()).collect())
        .collect();
    let medians: Vec<Vec<Point>> = carried.drain(..template.strokes.len()).collect();

    // 2. Cut the outline: each sample goes to the nearest carried stroke boundary that faces
    //    the same way.
    let Snapper {
        glyph,
        grid,
        samples,
    } = snapper;
    let edges = EdgeGrid::new(&carried, 32.0);
    let mut nearest = NearestEdges::new(carried.len());
    let mut label = |p: Point, nrm: Vec2, radius: f64| -> Option<(f64, u16)> {
        edges.nearest_per_stroke(p, radius, &mut nearest);
        let mut best: Option<(f64, u16)> = None;
        // Only the strokes with an edge near (1.3 of a glyph's 11 on average, first 300 hanzi
        // of SungtiL), in order, so the first of equal costs wins as over all of them.
        for (s, d2, n2) in nearest.found() {
            let agree = nrm.dot(n2);
            if agree < 0.3 {
                continue;
            }
            let d = d2.sqrt();
            if d > SNAP_DISTANCE {
                continue;
            }
            let cost = d + 10.0 * (1.0 - agree);
            if best.is_none_or(|(c, _)| cost < c) {
                best = Some((cost, s as u16));
            }
        }
        best
    };
    // A stroke's cost is at least its distance, so a best cost within a small radius cannot be
    // beaten by a stroke farther off: the full radius is searched only when it is not found near
    // (for 92 % of KaitiM's samples it is, 62 % of SungtiL's, 44 % of WenQuanYi's). Against one
    // search of the full radius, on the first 150 hanzi: instructions −3.7 % on KaitiM,
    // +0.5 % on WenQuanYi (callgrind).
    let labels: Vec<Option<u16>> = samples
        .pts
        .iter()
        .zip(&samples.normal)
        .map(|(p, nrm)| {
            label(*p, *nrm, NEAR_LABEL)
                .filter(|(c, _)| *c <= NEAR_LABEL)
                .or_else(|| label(*p, *nrm, SNAP_DISTANCE))
                .map(|b| b.1)
        })
        .collect();
    let mut by_stroke: Vec<Vec<usize>> = vec![Vec::new(); template.strokes.len()];
    for (i, l) in labels.iter().enumerate() {
        if let Some(s) = l {
            by_stroke[*s as usize].push(i);
        }
    }

    // 3. Register each stroke to its part of the outline.
    let mut strokes = Vec::with_capacity(template.strokes.len());
    for (s, st) in template.strokes.iter().enumerate() {
        let c = &carried[s];

        if by_stroke[s].is_empty() {
            warnings.push(Warning::StrokeNotFound { stroke: s });
            strokes.push(c.clone());
            continue;
        }
        let normals = vertex_normals(c);
        // Snap a point to the stroke's own samples (normal-aware); returns the sample index.
        // Every fit of the stroke snaps the same anchors again: the answers are kept.
        // The stroke's samples are read from one array of their own, in sample order.
        let snapped: std::cell::RefCell<Vec<(Point, Vec2, Option<usize>)>> = Default::default();
        let own_samples: Vec<(Point, Vec2, usize)> = by_stroke[s]
            .iter()
            .map(|&i| (samples.pts[i], samples.normal[i], i))
            .collect();
        let snap = |p: Point, nrm: Vec2| -> Option<usize> {
            if let Some(&(_, _, i)) = snapped.borrow().iter().find(|e| e.0 == p && e.1 == nrm) {
                return i;
            }
            let mut best: Option<(f64, usize)> = None;
            for &(q, normal, i) in &own_samples {
                let d2 = (q - p).hypot2();
                if d2 > SNAP_DISTANCE * SNAP_DISTANCE {
                    continue;
                }
                let agree = normal.dot(nrm);
                if agree < 0.3 {
                    continue;
                }
                let cost = d2.sqrt() + 10.0 * (1.0 - agree);
                if best.is_none_or(|(b, _)| cost < b) {
                    best = Some((cost, i));
                }
            }
            let i = best.map(|b| b.1);
            snapped.borrow_mut().push((p, nrm, i));
            i
        };
        // A sample labelled to another stroke, or to none, is not this stroke's outline.
        let claim = |i: usize| match labels[i] {
            Some(l) if l == s as u16 => Claim::Own,
            Some(_) => Claim::Other,
            None => Claim::Nobody,
        };
        // Fit every visible run, first with its tails stopped where the outline turns off onto
        // another stroke, then with them walking on (see `fit_run`). If the result crosses
        // itself, leave out the one run whose fit causes it; failing that, add runs one at a
        // time, keeping those that stay simple.
        //
        // Measured on the first 1500 hanzi, against tails that always walk on: synthetic none /
        // mild / medium / strong correct 99.67 / 99.33 / 98.07 / 87.73 % → 99.87 / 99.87 /
        // 99.53 / 91.80 %; reconstruction IoU WenQuanYi 0.9780 → 0.9794 (p5 0.9182 → 0.9165),
        // SungtiL 0.9569 → 0.9581. Stopped tails alone, never walking on when they cross
        // themselves: 91.93 % strong, but WenQuanYi 0.9779 and SungtiL 0.9556 (a stroke
        // longer than the field carried it folds back on itself).
        // Each candidate is judged with its hidden runs following the visible points at their
        // ends, as they will: judged with hidden parts where the field left them, a good fit
        // of the visible outline can seem to cross them.
        // A stroke lies inside its glyph (its hidden parts under other strokes, too): a fit
        // with much of its area outside has snapped across a counter or onto another stroke.
        // The same candidate is often judged twice (when chosen, and again below, or in both of
        // the fits below); the last few verdicts are kept, since the area measure behind them
        // is the costly part.
        // Each is filed with a fingerprint of its points, so that a lookup compares whole
        // candidates (which share most of their points) only where the fingerprints agree.
        let verdicts: std::cell::RefCell<Vec<(u64, Vec<Point>, bool)>> = Default::default();
        let ok = |p: &[Point]| {
            let key = fingerprint(p);
            if let Some((.., v)) = verdicts
                .borrow()
                .iter()
                .find(|(k, q, _)| *k == key && q == p)
            {
                return *v;
            }
            let v = fits_glyph(p, outline);
            let mut cache = verdicts.borrow_mut();
            if cache.len() >= 8 {
                cache.remove(0);
            }
            cache.push((key, p.to_vec(), v));
            v
        };
        let in_glyph = |p: Point| glyph.winding(p) != 0;
        let settle = |p: Vec<Point>| -> Option<Vec<Point>> {
            let followed = follow_hidden(c, &normals, &p, &st.visible, &in_glyph);
            if ok(&followed) {
                Some(followed)
            } else if ok(&p) {
                Some(p)
            } else {
                // A fit a little outside the glyph (off the outline on a thin stroke, or with
                // its hidden end beyond a thin crossing stroke) has its outside vertices moved
                // onto the outline before it is given up.
                let clamped = clamp_inside(&followed, glyph, grid, samples);
                (clamped != followed && ok(&clamped)).then_some(clamped)
            }
        };
        let runs = visible_runs(&st.visible);
        // What stands in for a failed fit: the median swept with the glyph's width, or failing
        // that the carried template stroke (the same for both fits).
        let stand_in = std::cell::OnceCell::new();
        let make_stand_in = || {
            sweep(c, &medians[s], &st.visible, outline, glyph)
                .filter(|p| ok(p))
                .unwrap_or_else(|| c.clone())
        };
        let fit_stroke = |free_caps: &[Point]| -> (Vec<Point>, bool) {
            let fit_runs = |stop_tails: bool| -> (Vec<Vec<Point>>, bool) {
                let mut stopped = false;
                let fitted = runs
                    .iter()
                    .map(|run| {
                        let mut o = c.clone();
                        stopped |= fit_run(
                            run,
                            c,
                            &normals,
                            &st.key_points,
                            free_caps,
                            samples,
                            &snap,
                            &claim,
                            glyph,
                            stop_tails,
                            &mut o,
                        );
                        o
                    })
                    .collect();
                (fitted, stopped)
            };
            let (stopped_runs, any_stopped) = fit_runs(true);
            let combine = |skip: Option<usize>, fitted_runs: &[Vec<Point>]| -> Vec<Point> {
                let mut o = c.clone();
                for (r, run) in runs.iter().enumerate() {
                    if Some(r) != skip {
                        for &v in &run.0 {
                            o[v] = fitted_runs[r][v];
                        }
                    }
                }
                o
            };
            let mut reverted = false;
            let first = settle(combine(None, &stopped_runs));
            // The walking tails, only where a stopped one made the fit fail; the runs are the same
            // where no tail stopped.
            let walked_runs = (first.is_none() && any_stopped).then(|| fit_runs(false).0);
            let fitted_runs: &[Vec<Point>] = walked_runs.as_deref().unwrap_or(&stopped_runs);
            // `settled`: the fit passed `settle`, so it is simple and counter-clockwise already.
            let (mut out, settled) = match first.or_else(|| {
                walked_runs
                    .is_some()
                    .then(|| settle(combine(None, fitted_runs)))
                    .flatten()
            }) {
                Some(p) => (p, true),
                None => {
                    reverted = true;
                    match (0..runs.len()).find_map(|r| settle(combine(Some(r), fitted_runs))) {
                        Some(p) => (p, true),
                        None => {
                            let mut o = c.clone();
                            for (r, run) in runs.iter().enumerate() {
                                let mut trial = o.clone();
                                for &v in &run.0 {
                                    trial[v] = fitted_runs[r][v];
                                }
                                if ok(&trial) {
                                    o = trial;
                                }
                            }
                            match settle(o.clone()) {
                                Some(p) => (p, true),
                                None => (o, false),
                            }
                        }
                    }
                }
            };
            let stand_in = || stand_in.get_or_init(make_stand_in).clone();
            if !settled && (!is_simple(&out) || signed_area(&out) <= 0.0) {
                out = stand_in();
            } else if out == *c || !ok(&out) || signed_area(&out) < COLLAPSED_FIT * signed_area(c) {
                let alt = stand_in();
                if ok(&alt) {
                    out = alt;
                }
            }
            // No stroke reaches outside the glyph: a vertex left outside (a reverted run, or a
            // point hidden in the template's font but exposed in this one) moves onto the outline.
            let clamped = clamp_inside(&out, glyph, grid, samples);
            if clamped != out && is_simple(&clamped) && signed_area(&clamped) > 0.0 {
                out = clamped;
            }
            // Where this font's stroke is longer or wider than the template's, its end or corner
            // goes out to the outline.
            let pushed = push_out(&out, &st.visible, glyph, grid, samples);
            if pushed != out && ok(&pushed) {
                out = pushed;
            }
            (out, reverted)
        };
        // Two readings of the stroke's ends: its end caps shaped by the template's key points
        // there, or left free to follow this font's outline between the key points beside them
        // (a Songti head or serif, an end longer than the template's, which the cap's key points
        // would snap short of); the fit that runs along more of the stroke's own outline is
        // kept.
        //
        // Measured on the first 1000 hanzi against the key points always kept: reconstruction
        // IoU KaitiM 0.9907 → 0.9949 (p5 0.9867 → 0.9929; its strokes against the template
        // 0.9782 → 0.9825), SungtiL 0.9579 → 0.9675 (p5 0.8829 → 0.9015), WenQuanYi 0.9786 →
        // 0.9832 (p5 0.9220 → 0.9337), FandolHei 0.9776 → 0.9833 (p5 0.9253 → 0.9348);
        // synthetic (1500) none / mild / medium / strong correct 100.00 / 99.93 / 99.27 /
        // 92.13 % → 99.93 / 99.93 / 99.67 / 93.13 %, mean stroke IoU +0.005 each. Stroke fitting
        // takes about 28 % more CPU. Always freed instead (radius 15): KaitiM and SungtiL as
        // well, WenQuanYi and FandolHei worse than kept (0.9753, 0.9763): a square end needs
        // its corners. A radius of 10 gains half as much; 25 as much as 20.
        let (mut out, mut reverted) = fit_stroke(&[]);
        let ends = [medians[s][0], medians[s][medians[s].len() - 1]];
        let has_cap = st.key_points.iter().any(|&k| in_cap(c[k as usize], &ends));
        // A pinned fit that already runs along every one of the stroke's own samples cannot
        // be bettered: the freed fit is not made (a quarter of KaitiM's strokes with a cap).
        let own = s as u16;
        let pinned_along = has_cap.then(|| along_own(&out, own, &labels, grid, samples));
        if let Some(pinned) = pinned_along.filter(|&a| a < by_stroke[s].len()) {
            let (free, free_reverted) = fit_stroke(&ends);
            if free != out && along_own(&free, own, &labels, grid, samples) > pinned {
                out = free;
                reverted = free_reverted;
            }
        }
        if reverted {
            warnings.push(Warning::SelfIntersecting { stroke: s });
        }
        if signed_area(&out).abs() < 1.0 {
            warnings.push(Warning::StrokeCollapsed { stroke: s });
        }
        strokes.push(out);
    }
    take_corners(&mut strokes, outline);
    // The gaps and the IoU come from one measure of the strokes against the glyph; it is made
    // again (the IoU alone) only if a stroke grew.
    let mut before = cover(outline.contours(), &strokes, true);
    let moved = relocate_lost(&mut strokes, template, outline, &before, snapper);
    if !moved.is_empty() {
        before = cover(outline.contours(), &strokes, true);
        warnings.extend(
            moved
                .into_iter()
                .map(|s| Warning::StrokeRelocated { stroke: s }),
        );
    }
    // Retries are judged on the IoU before the ends are stretched: a stretch makes up for
    // the ends' length, not for a registration that put strokes in the wrong places, and the
    // retry may find a better one.
    let gaps = Gaps::new(before.gaps);
    let mut fidelity = before.iou;
    if !gaps.is_empty() && fill_gaps(&mut strokes, template, outline, &gaps) {
        fidelity = cover(outline.contours(), &strokes, false).iou;
    }
    let retry_iou = fidelity;
    if !gaps.is_empty() && stretch_ends(&mut strokes, template, outline, &gaps) {
        fidelity = cover(outline.contours(), &strokes, false).iou;
    }
    let labels = samples.pts.iter().copied().zip(labels).collect();
    lap(3, &mut timings);
    Decomposition {
        strokes,
        iou: fidelity,
        retry_iou,
        warnings,
        skeleton: Skeleton::default(),
        medians,
        labels,
        timings,
        iterations,
        tries: Tries::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::iou;
    use crate::geometry::rect as square;
    use crate::template::StrokeTemplate;

    /// The cast-based grid indices are the floor-based ones, on either side of the origin, at
    /// cell borders and beyond the grid.
    #[test]
    fn grid_indices_are_the_floors() {
        for k in -4000..4000 {
            let v = k as f64 * 0.37;
            assert_eq!(floor_i64(v), v.floor() as i64, "{v}");
            let floored = ((v - 3.0) / 16.0).floor().max(0.0) as usize;
            assert_eq!(cell_index(v, 3.0, 16.0, 50), floored.min(49), "{v}");
        }
        for v in [-0.0, 16.0, -16.0, 1e300, -1e300, f64::NAN] {
            assert_eq!(floor_i64(v), v.floor() as i64, "{v}");
        }
    }

    /// A template of one stroke per polygon, each triangulated, for the steps that read the
    /// template's triangles.
    fn template_of(strokes: &[Polygon]) -> Template {
        Template {
            ch: '丁',
            strokes: strokes
                .iter()
                .map(|p| StrokeTemplate {
                    outline: p.clone(),
                    key_points: vec![0],
                    visible: vec![true; p.len()],
                    median: vec![p[0], p[p.len() / 2]],
                    median_source: vec![p[0], p[p.len() / 2]],
                    triangles: crate::triangulate::triangulate_rings(&[p.as_slice()])
                        .unwrap()
                        .into_iter()
                        .map(|t| t.map(|v| v as u16))
                        .collect(),
                })
                .collect(),
            connections: Vec::new(),
        }
    }

    /// The sample grid's nearest sample is the nearest of all the samples, for points inside
    /// the outline, beside it, in its cells' corners and far outside it.
    #[test]
    fn the_grids_nearest_sample_is_the_nearest_of_all() {
        let glyph = glyph_of(&[
            square(100.0, 100.0, 400.0, 160.0),
            square(220.0, 40.0, 280.0, 520.0),
            square(500.0, 300.0, 530.0, 330.0),
        ]);
        let samples = Samples::new(&glyph);
        let grid = SampleGrid::new(&samples, 16.0);
        let mut next = crate::geometry::numbers(5);
        for _ in 0..3000 {
            let mut coord = || (next() % 8000) as f64 / 10.0 - 100.0;
            let p = Point::new(coord(), coord());
            let brute = samples
                .pts
                .iter()
                .map(|q| (*q - p).hypot2())
                .fold(f64::INFINITY, f64::min);
            let found = grid.nearest(&samples, p).expect("a sample");
            assert_eq!((found - p).hypot2(), brute, "{p:?}");
        }
    }

    /// A glyph drawn as these parts: its contours are their union, as Outline makes them.
    fn glyph_of(parts: &[Polygon]) -> Outline {
        Outline::new(crate::geometry::union(parts))
    }

    /// Fits one run of `carried` onto `glyph` with the fit's own steps: the outline samples at
    /// points `own` accepts are this stroke's (all others another's), and a carried point snaps
    /// (to the nearest own sample whose normal agrees, within the snap distance) only where
    /// `snaps` accepts it. Returns the fitted polygon and whether a tail was stopped.
    #[allow(clippy::too_many_arguments)] // one run's inputs, as the fit receives them
    fn fit_on(
        glyph: &Outline,
        carried: &Polygon,
        run: &(Vec<usize>, bool),
        key_points: &[u16],
        free_caps: &[Point],
        own: &dyn Fn(Point) -> bool,
        snaps: &dyn Fn(Point) -> bool,
        stop_tails: bool,
    ) -> (Polygon, bool) {
        let samples = Samples::new(glyph);
        let own = |i: usize| own(samples.pts[i]);
        let snap = |p: Point, nrm: Vec2| {
            snaps(p).then_some(())?;
            (0..samples.pts.len())
                .filter(|&i| own(i) && samples.normal[i].dot(nrm) > 0.3)
                .map(|i| ((samples.pts[i] - p).hypot(), i))
                .filter(|&(d, _)| d < SNAP_DISTANCE)
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(_, i)| i)
        };
        let claim = |i: usize| if own(i) { Claim::Own } else { Claim::Other };
        let rings: Vec<&[Point]> = glyph.contours().iter().map(|c| c.as_slice()).collect();
        let mut out = carried.clone();
        let stopped = fit_run(
            run,
            carried,
            &vertex_normals(carried),
            key_points,
            free_caps,
            &samples,
            &snap,
            &claim,
            &Banded::new(&rings, 8.0),
            stop_tails,
            &mut out,
        );
        (out, stopped)
    }

    fn gaps_of(glyph: &Outline, strokes: &[Polygon]) -> Vec<Vec<Polygon>> {
        cover(glyph.contours(), strokes, true).gaps
    }

    /// The moment map carries one covariance exactly onto the other, keeps orientation, and is
    /// the identity between equal spreads; for an ellipse turned by an angle, it is that turn,
    /// and for one turned by 150°, the turn back by 30° (an axis has no direction).
    #[test]
    fn the_moment_map_carries_one_spread_onto_another() {
        // The linear part as rows: [[a, c], [b, d]] of kurbo's [a b c d e f].
        let rows = |m: Affine| {
            let [a, b, c, d, _, _] = m.as_coeffs();
            [[a, c], [b, d]]
        };
        let apply = |m: [[f64; 2]; 2], c: [f64; 3]| {
            // M Σ Mᵀ, as [xx, xy, yy].
            let s = [[c[0], c[1]], [c[1], c[2]]];
            let ms = |i: usize, j: usize| m[i][0] * s[0][j] + m[i][1] * s[1][j];
            let e = |i: usize, j: usize| ms(i, 0) * m[j][0] + ms(i, 1) * m[j][1];
            [e(0, 0), e(0, 1), e(1, 1)]
        };
        let (from, to) = ([400.0, 30.0, 90.0], [50.0, -20.0, 700.0]);
        let m = rows(moment_map(from, to).unwrap());
        let got = apply(m, from);
        for k in 0..3 {
            assert!(
                (got[k] - to[k]).abs() < 1e-9 * 700.0,
                "{got:?} against {to:?}"
            );
        }
        assert!(
            m[0][0] * m[1][1] - m[0][1] * m[1][0] > 0.0,
            "no mirror image"
        );
        let same = rows(moment_map(from, from).unwrap());
        let id = [[1.0, 0.0], [0.0, 1.0]];
        for i in 0..2 {
            for j in 0..2 {
                assert!((same[i][j] - id[i][j]).abs() < 1e-9, "{same:?}");
            }
        }
        // An ellipse 400 × 25 along x, turned by 30°: the map is the turn.
        let (sin, cos) = 30f64.to_radians().sin_cos();
        let turned = [
            400.0 * cos * cos + 25.0 * sin * sin,
            (400.0 - 25.0) * sin * cos,
            400.0 * sin * sin + 25.0 * cos * cos,
        ];
        let r = rows(moment_map([400.0, 0.0, 25.0], turned).unwrap());
        let want = [[cos, -sin], [sin, cos]];
        for i in 0..2 {
            for j in 0..2 {
                assert!((r[i][j] - want[i][j]).abs() < 1e-9, "{r:?}");
            }
        }
        let back = [turned[0], -turned[1], turned[2]]; // turned by −30°, that is by 150°
        let r = rows(moment_map([400.0, 0.0, 25.0], back).unwrap());
        let want = [[cos, sin], [-sin, cos]];
        for i in 0..2 {
            for j in 0..2 {
                assert!((r[i][j] - want[i][j]).abs() < 1e-9, "{r:?}");
            }
        }
        assert!(
            moment_map([1.0, 1.0, 1.0], to).is_none(),
            "a degenerate spread"
        );
    }

    /// A dot that the fit left beside the glyph's own dot (none of it inside) is moved onto
    /// it, with its vertex count kept and the glyph's IoU raised; a stroke that lies inside the
    /// glyph is left alone.
    #[test]
    fn a_stroke_left_beside_its_dot_is_moved_onto_it() {
        let bar = square(0.0, 0.0, 40.0, 300.0);
        let dot = square(150.0, 200.0, 190.0, 250.0);
        let glyph = glyph_of(&[bar.clone(), dot.clone()]);
        // The stroke: a slanted quadrilateral, 110 units right of the dot.
        let off: Polygon = crate::geometry::resample_closed(
            &[
                Point::new(260.0, 210.0),
                Point::new(300.0, 200.0),
                Point::new(310.0, 250.0),
                Point::new(270.0, 260.0),
            ],
            8.0,
        );
        let template = template_of(&[bar.clone(), off.clone()]);
        let mut strokes = vec![bar.clone(), off.clone()];
        let snapper = Snapper::new(&glyph);
        let before = cover(glyph.contours(), &strokes, true);
        let moved = relocate_lost(&mut strokes, &template, &glyph, &before, &snapper);
        assert_eq!(moved, vec![1]);
        assert_eq!(strokes[0], bar, "the bar lies inside the glyph");
        assert_eq!(strokes[1].len(), off.len());
        assert!(is_simple(&strokes[1]) && signed_area(&strokes[1]) > 0.0);
        let after = iou(&strokes, glyph.contours());
        assert!(
            before.iou < 0.85 && after > 0.97,
            "IoU {} -> {after}",
            before.iou
        );

        // Nothing uncovered within reach: the stroke stays where it is.
        let far: Polygon = off.iter().map(|p| *p + Vec2::new(400.0, 0.0)).collect();
        let mut strokes = vec![bar.clone(), dot.clone(), far.clone()];
        let template = template_of(&[bar.clone(), dot.clone(), far.clone()]);
        let before = cover(glyph.contours(), &strokes, true);
        assert!(relocate_lost(&mut strokes, &template, &glyph, &before, &snapper).is_empty());
        assert_eq!(strokes[2], far);
    }

    /// A horizontal stroke that stops short of the vertical it joins grows across the gap, with
    /// its vertex count kept; a gap wider than the reach is left alone.
    #[test]
    fn a_stroke_grows_across_a_gap_to_the_stroke_it_joins() {
        let glyph = glyph_of(&[
            square(100.0, 0.0, 140.0, 300.0),
            square(0.0, 130.0, 120.0, 170.0),
        ]);
        let vertical = square(100.0, 0.0, 140.0, 300.0);
        let short = crate::geometry::resample_closed(&square(0.0, 130.0, 80.0, 170.0), 10.0);
        let template = template_of(&[vertical.clone(), short.clone()]);
        let mut strokes = vec![vertical.clone(), short.clone()];
        let before = iou(&strokes, glyph.contours());
        let gaps = Gaps::new(gaps_of(&glyph, &strokes));
        assert!(fill_gaps(&mut strokes, &template, &glyph, &gaps));
        let after = iou(&strokes, glyph.contours());
        assert_eq!(strokes[1].len(), short.len());
        assert!(is_simple(&strokes[1]));
        assert_eq!(
            strokes[0], vertical,
            "nothing borders the vertical's own gap"
        );
        assert!(before < 0.955 && after > 0.97, "IoU {before} -> {after}");

        let far = crate::geometry::resample_closed(&square(0.0, 130.0, 30.0, 170.0), 10.0);
        let vertical = square(150.0, 0.0, 190.0, 300.0);
        let template = template_of(&[vertical.clone(), far.clone()]);
        let glyph = glyph_of(&[vertical.clone(), square(0.0, 130.0, 170.0, 170.0)]);
        let mut strokes = vec![vertical.clone(), far.clone()];
        let gaps = Gaps::new(gaps_of(&glyph, &strokes));
        assert!(!fill_gaps(&mut strokes, &template, &glyph, &gaps));
        assert_eq!(strokes[1], far, "a gap of 120 units is beyond the reach");
    }

    /// A horizontal stroke with a square end (one edge across it, whose two vertices' normals
    /// point off its corners) that stops short of the vertical it joins: the vertices alone
    /// cannot fill the gap, the stretched end does, with the vertex count kept, its far end
    /// where it was and no template triangle turned thin.
    #[test]
    fn a_square_end_is_stretched_across_a_gap() {
        let vertical = square(100.0, 0.0, 140.0, 300.0);
        let glyph = glyph_of(&[vertical.clone(), square(0.0, 130.0, 120.0, 170.0)]);
        let side = |y: f64, xs: &mut dyn Iterator<Item = i32>| -> Vec<Point> {
            xs.map(|x| Point::new(x as f64 * 10.0, y)).collect()
        };
        let mut short = side(130.0, &mut (0..=8));
        short.extend(side(170.0, &mut (0..=8).rev()));
        let template = template_of(&[vertical.clone(), short.clone()]);
        let mut strokes = vec![vertical.clone(), short.clone()];
        let before = iou(&strokes, glyph.contours());
        let gaps = Gaps::new(gaps_of(&glyph, &strokes));
        assert!(!fill_gaps(&mut strokes, &template, &glyph, &gaps));
        assert!(stretch_ends(&mut strokes, &template, &glyph, &gaps));
        let after = iou(&strokes, glyph.contours());
        assert!(before < 0.96 && after > 0.995, "IoU {before} -> {after}");
        let end = &strokes[1];
        assert_eq!(end.len(), short.len());
        assert!(is_simple(end));
        assert_eq!(
            (end[0], end[17]),
            (short[0], short[17]),
            "the far end stays"
        );
        assert!((end[8].x - 100.0).abs() <= 1.5 && (end[9].x - 100.0).abs() <= 1.5);
        let thin = template.strokes[1]
            .triangles
            .iter()
            .filter(|t| fatness(t.map(|k| end[k as usize])) < FILL_MIN_FATNESS)
            .count();
        let thin_before = template.strokes[1]
            .triangles
            .iter()
            .filter(|t| fatness(t.map(|k| short[k as usize])) < FILL_MIN_FATNESS)
            .count();
        assert!(
            thin <= thin_before,
            "{thin} thin triangles, {thin_before} before"
        );
    }

    /// A stroke whose side is cut across a counter's corner (the chord from its last visible
    /// point to its first hidden one) gives the corner up: the vertex whose move takes the
    /// outside part back without losing inside moves onto the corner.
    #[test]
    fn a_concave_corner_is_given_up_by_the_stroke_reaching_over_it() {
        let glyph = glyph_of(&[square(0.0, 0.0, 40.0, 300.0), square(0.0, 0.0, 200.0, 40.0)]);
        let chord: Polygon = [
            (0.0, 0.0),
            (40.0, 0.0),
            (60.0, 40.0),
            (40.0, 60.0),
            (40.0, 300.0),
            (0.0, 300.0),
        ]
        .map(|(x, y)| Point::new(x, y))
        .to_vec();
        let bar = square(0.0, 0.0, 200.0, 40.0);
        let mut strokes = vec![chord.clone(), bar.clone()];
        let outside = |s: &[Polygon]| cover(glyph.contours(), s, false).outside;
        assert!(
            (outside(&strokes) - 200.0).abs() < 1e-3,
            "outside {}",
            outside(&strokes)
        );
        take_corners(&mut strokes, &glyph);
        assert_eq!(strokes[1], bar, "the bar does not reach over the corner");
        assert_eq!(strokes[0].len(), chord.len());
        assert!(outside(&strokes) < 1e-3, "outside {}", outside(&strokes));
        assert_eq!(
            strokes[0][2], chord[2],
            "the vertex whose move would lose inside stays"
        );
        assert_eq!(strokes[0][3], Point::new(40.0, 40.0));
    }

    /// Where another stroke joins this one's side, the way along the outline between two
    /// points of this side cuts across the join instead of running round the other stroke; a
    /// foreign stretch not much longer than its chord is kept.
    #[test]
    fn a_way_along_the_outline_cuts_across_a_joining_stroke() {
        let glyph = glyph_of(&[
            square(0.0, 0.0, 40.0, 300.0),
            square(30.0, 130.0, 200.0, 170.0),
        ]);
        let samples = Samples::new(&glyph);
        assert_eq!(samples.rings.len(), 1);
        let nearest = |p: Point| {
            (0..samples.pts.len())
                .min_by(|&i, &j| {
                    (samples.pts[i] - p)
                        .hypot()
                        .total_cmp(&(samples.pts[j] - p).hypot())
                })
                .unwrap()
        };
        // The bar's right edge runs upwards (counter-clockwise).
        let (a0, mut a1) = (
            samples.arc[nearest(Point::new(40.0, 50.0))],
            samples.arc[nearest(Point::new(40.0, 250.0))],
        );
        if a1 < a0 {
            a1 += samples.rings[0].2;
        }
        let on_arm = |i: usize| {
            if samples.pts[i].x > 41.0 {
                Claim::Other
            } else {
                Claim::Own
            }
        };
        let way = samples.way(0, a0, a1, &on_arm);
        assert!((way.length - 200.0).abs() < 4.0, "length {}", way.length);
        for k in 0..=20 {
            let p = way.at(&samples, k as f64 / 20.0);
            assert!((p.x - 40.0).abs() < 1.0, "{p:?} leaves the bar's edge");
        }
        let walked = samples.way(0, a0, a1, &|_| Claim::Own);
        assert!(
            (walked.length - 520.0).abs() < 4.0,
            "length {}",
            walked.length
        );

        // Round the arm's end (60 units against a chord of 40), all of it labelled to a
        // neighbour: too short a way round to be a detour, so it is kept, not cut.
        let (b0, mut b1) = (
            samples.arc[nearest(Point::new(190.0, 130.0))],
            samples.arc[nearest(Point::new(190.0, 170.0))],
        );
        if b1 < b0 {
            b1 += samples.rings[0].2;
        }
        let kept = samples.way(0, b0, b1, &|_| Claim::Other);
        assert!((kept.length - 60.0).abs() < 4.0, "length {}", kept.length);
    }

    /// A stroke drawn 10 units wider than its template has its hidden end grown with it, round
    /// the cap; where the grown end would leave the glyph, or the stroke is thinner, it keeps
    /// the plain blend.
    #[test]
    fn a_hidden_end_grows_with_its_stroke() {
        // A vertical bar 40 wide whose top cap (y > 200) is hidden, counter-clockwise.
        let carried: Polygon = [
            (0.0, 0.0),
            (40.0, 0.0),
            (40.0, 100.0),
            (40.0, 200.0),
            (30.0, 215.0),
            (20.0, 220.0),
            (10.0, 215.0),
            (0.0, 200.0),
            (0.0, 100.0),
        ]
        .map(|(x, y)| Point::new(x, y))
        .to_vec();
        let visible: Vec<bool> = (0..carried.len()).map(|v| !(4..=6).contains(&v)).collect();
        let normals = vertex_normals(&carried);
        // The visible sides, 10 units further out on each side.
        let fitted: Polygon = carried
            .iter()
            .enumerate()
            .map(|(v, p)| {
                if visible[v] {
                    Point::new(if p.x < 20.0 { p.x - 10.0 } else { p.x + 10.0 }, p.y)
                } else {
                    *p
                }
            })
            .collect();
        let grown = follow_hidden(&carried, &normals, &fitted, &visible, &|_| true);
        assert!(
            grown[5].y > 225.0,
            "the cap's apex moves out: {:?}",
            grown[5]
        );
        assert!((grown[5].x - 20.0).abs() < 1e-9);
        let plain = follow_hidden(&carried, &normals, &fitted, &visible, &|_| false);
        assert!((plain[5] - carried[5]).hypot() < 1.0, "{:?}", plain[5]);
        for v in (0..carried.len()).filter(|&v| visible[v]) {
            assert_eq!(grown[v], fitted[v]);
            assert_eq!(plain[v], fitted[v]);
        }
        // Drawn thinner, the hidden end keeps the plain blend.
        let thinner: Polygon = carried
            .iter()
            .zip(&fitted)
            .map(|(c, f)| *c - (*f - *c) * 0.5)
            .collect();
        let kept = follow_hidden(&carried, &normals, &thinner, &visible, &|_| true);
        assert!((kept[5] - carried[5]).hypot() < 1.0, "{:?}", kept[5]);
    }

    /// A stroke visible all round in its template whose end, in this glyph, is joined by
    /// another stroke: its outline is a stretch of the larger contour, and the fit follows that
    /// stretch from the join round to the join, cutting straight across the join itself.
    #[test]
    fn a_stroke_joined_at_its_end_is_fitted_along_its_stretch_of_outline() {
        let bar = square(0.0, 0.0, 100.0, 40.0);
        let glyph = glyph_of(&[bar.clone(), square(90.0, -100.0, 130.0, 140.0)]);
        assert_eq!(glyph.contours().len(), 1);
        // Carried thinner and shorter than the glyph draws it, visible all round, with a key
        // point every third vertex, the first one on the bottom edge.
        let carried = crate::geometry::resample_closed(&square(12.0, 6.0, 100.0, 34.0), 10.0);
        let n = carried.len();
        let first = (0..n)
            .find(|&v| carried[v].x > 40.0 && carried[v].y < 10.0)
            .unwrap();
        let carried: Polygon = (0..n).map(|k| carried[(first + k) % n]).collect();
        let key_points: Vec<u16> = (0..n as u16).step_by(3).collect();
        let (out, _) = fit_on(
            &glyph,
            &carried,
            &((0..n).collect(), true),
            &key_points,
            &[],
            &|p| p.x < 89.0,
            &|_| true,
            true,
        );
        assert!(is_simple(&out));
        for (c, o) in carried.iter().zip(&out) {
            if c.x < 13.0 && (12.0..28.0).contains(&c.y) {
                assert!(
                    o.x.abs() < 1.5,
                    "the left end goes out to the outline: {o:?}"
                );
            } else if (20.0..80.0).contains(&c.x) {
                let edge = if c.y < 20.0 { 0.0 } else { 40.0 };
                assert!(
                    (o.y - edge).abs() < 1.5,
                    "a side goes out to the outline: {o:?}"
                );
            }
            assert!(o.x < 101.0, "{o:?} runs round the joining stroke");
        }
    }

    /// A stroke whose end in this glyph reaches past the template's, with a head the template
    /// does not have (a Songti serif): the end cap's key points snap short of it onto the sides,
    /// but freed from them the cap follows the outline round the head. The freed fit runs along
    /// more of the stroke's own outline, which is how the fit chooses between the two.
    #[test]
    fn a_freed_end_cap_follows_a_head_the_template_lacks() {
        // The glyph: a bar 40 wide up to y = 270, with a head reaching right to x = 55 at its
        // top.
        let glyph = glyph_of(&[
            square(0.0, 0.0, 40.0, 270.0),
            square(0.0, 255.0, 55.0, 270.0),
        ]);
        // Carried as a bar ending at y = 240 under a round cap, counter-clockwise from the
        // bottom left; key points at the bottom corners, along the sides and round the cap.
        let carried: Polygon = [
            (0.0, 0.0),
            (40.0, 0.0),
            (40.0, 80.0),
            (40.0, 160.0),
            (40.0, 240.0),
            (30.0, 255.0),
            (20.0, 260.0),
            (10.0, 255.0),
            (0.0, 240.0),
            (0.0, 160.0),
            (0.0, 80.0),
        ]
        .map(|(x, y)| Point::new(x, y))
        .to_vec();
        let n = carried.len();
        let key_points: Vec<u16> = vec![0, 1, 3, 4, 5, 6, 7, 8, 9];
        // The carried median's ends: the cap's three key points lie within the radius of its
        // top end, the corners beside them do not.
        let ends = [Point::new(20.0, 5.0), Point::new(20.0, 250.0)];
        let cap: Vec<usize> = (0..n).filter(|&v| in_cap(carried[v], &ends)).collect();
        assert_eq!(cap, vec![5, 6, 7]);
        let run = ((0..n).collect(), true);
        let fit = |free: &[Point]| {
            fit_on(
                &glyph,
                &carried,
                &run,
                &key_points,
                free,
                &|_| true,
                &|_| true,
                true,
            )
            .0
        };
        let (pinned, freed) = (fit(&[]), fit(&ends));
        assert!(is_simple(&pinned) && is_simple(&freed));
        let (a, b) = (
            iou(std::slice::from_ref(&pinned), glyph.contours()),
            iou(std::slice::from_ref(&freed), glyph.contours()),
        );
        assert!(b > a + 0.015, "IoU pinned {a:.4}, freed {b:.4}");
        assert!(
            freed.iter().any(|p| p.x > 54.0),
            "the freed cap reaches the head's end"
        );
        // Every sample is this stroke's: the freed fit runs along more of them.
        let samples = Samples::new(&glyph);
        let labels = vec![Some(0u16); samples.pts.len()];
        let grid = SampleGrid::new(&samples, 16.0);
        let along = |p: &Polygon| along_own(p, 0, &labels, &grid, &samples);
        assert!(
            along(&freed) > along(&pinned),
            "{} vs {}",
            along(&freed),
            along(&pinned)
        );
    }

    /// A run whose end was not found continues along the outline past its last anchor; where
    /// the outline there turns off along the stroke this one joins, a stopped tail goes on in
    /// the carried shape instead of running down the other stroke's side.
    #[test]
    fn a_tail_stops_where_the_outline_turns_off_onto_another_stroke() {
        let glyph = glyph_of(&[
            square(0.0, 130.0, 100.0, 170.0),
            square(100.0, 0.0, 140.0, 300.0),
        ]);
        // Carried 30 units longer than the glyph's bar, its far end hidden; only points left
        // of x = 50 find the outline.
        let carried = crate::geometry::resample_closed(&square(0.0, 130.0, 130.0, 170.0), 10.0);
        let n = carried.len();
        let visible: Vec<bool> = carried.iter().map(|p| p.x < 125.0).collect();
        let runs = visible_runs(&visible);
        assert_eq!(runs.len(), 1);
        let key_points: Vec<u16> = (0..n as u16).step_by(2).collect();
        let fit = |stop_tails: bool| {
            fit_on(
                &glyph,
                &carried,
                &runs[0],
                &key_points,
                &[],
                &|p| p.x < 99.5 && (129.0..=171.0).contains(&p.y),
                &|p| p.x < 50.0,
                stop_tails,
            )
        };
        let (stopped, did_stop) = fit(true);
        assert!(did_stop);
        for (v, p) in stopped.iter().enumerate() {
            assert!(
                (129.0..=171.0).contains(&p.y),
                "vertex {v} at {p:?} leaves the bar"
            );
        }
        let (walked, did_stop) = fit(false);
        assert!(!did_stop);
        assert!(
            walked.iter().any(|p| p.y < 115.0),
            "a walking tail runs down the vertical's side"
        );
    }

    /// A square stroke whose corners were cut (a round template cap fitted to a square end)
    /// takes the glyph's corners back; a corner beyond the reach of every stroke is left.
    #[test]
    fn uncovered_corners_are_taken_by_the_nearest_stroke() {
        let glyph = Outline::new(vec![square(0.0, 0.0, 100.0, 100.0)]);
        let cut: Polygon = [
            (10.0, 0.0),
            (50.0, 0.0),
            (90.0, 0.0),
            (100.0, 10.0),
            (100.0, 90.0),
            (90.0, 100.0),
            (10.0, 100.0),
            (0.0, 90.0),
            (0.0, 10.0),
        ]
        .map(|(x, y)| Point::new(x, y))
        .to_vec();
        let mut strokes = vec![cut.clone()];
        take_corners(&mut strokes, &glyph);
        assert_eq!(strokes[0].len(), cut.len(), "the vertex count is kept");
        let v = iou(&strokes, glyph.contours());
        assert!(v > 0.999, "every corner taken: IoU {v}");
        assert!(iou(&[cut], glyph.contours()) < 0.99);

        // A stroke far from the corner it does not cover leaves it.
        let glyph = Outline::new(vec![square(0.0, 0.0, 400.0, 100.0)]);
        let short = square(0.0, 0.0, 200.0, 100.0);
        let mut strokes = vec![short.clone()];
        take_corners(&mut strokes, &glyph);
        assert_eq!(strokes[0], short);
    }
}
