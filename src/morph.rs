//! `zimorph morph`: two fonts in, one font out, every glyph a fraction t of the way from the
//! source style to the target style (paper §2.3).
//!
//! Per glyph, in parallel:
//! 1. both glyphs are read and placed in the template box ([`crate::placement`]);
//! 2. a hanzi with a template is cut into the template's strokes in both fonts
//!    ([`crate::strokes`]) and meshed with the template's triangulation ([`crate::mesh`]) —
//!    the *stroke* method; any other glyph, or a hanzi that could not be cut, gets the
//!    *generic* morph of its contours ([`crate::generic`]); where even that has no matching,
//!    the nearer endpoint glyph is used — the *fallback*, named as such in the report;
//! 3. the mesh pair is prepared for as-rigid-as-possible interpolation once
//!    ([`crate::arap`]) and evaluated at every requested t, checked for fold-overs at
//!    t = 0.1 … 0.9;
//! 4. the morphed polygons are united (non-zero), mapped from the template box to font units
//!    (the two fonts' placements interpolated), and refitted to curves ([`crate::fit`]).
//!
//! Advances and vertical metrics are interpolated the same way. The output's units per em are
//! the source's; the target is scaled to them. Results do not depend on the thread count.

use crate::arap::{inverted, Interpolator};
use crate::atomic;
use crate::charset::Charset;
use crate::error::{Error, Result};
use crate::fit::{fit_rings, Rough};
use crate::generic::generic_mesh;
use crate::geometry::{filled_area, perimeter, union};
use crate::input::{Font, FontFile, Glyph};
use crate::mesh::{compatible_triangulations, linked, stroke_rings, Mesh, MeshReport};
use crate::outline::Outline;
use crate::output::{build_font, point_count, FontMeta, Metrics, OutGlyph};
use crate::placement::Placement;
use crate::strokes::{decompose, DecomposeParams};
use crate::template::Templates;
use kurbo::{Affine, BezPath, Point};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

mod folds;
use folds::*;

/// Default fit accuracy of the output outlines, in font units per 1000 units per em (the
/// writer's quadratic conversion and grid rounding add at most about half a unit more).
///
/// The morphed boundary is a polygon; the fit trades closeness against points. Measured on
/// AR PL KaitiM GB → WenQuanYi Micro Hei (all GB2312, `bash scripts/bench-morph.sh`, relaxed
/// joins): accuracy 1.0 gives hanzi IoU t = 0 0.9758, t = 1 0.9697 and a t = 0.5 font 1.40 × the
/// inputs' mean size; 0.9 gives 0.9770, 0.9701 and 1.45 ×, the closest within the 1.5 × the
/// size may take. It is the coarsest a glyph is fitted by default; one whose inputs are drawn
/// with more points is fitted finer ([`Accuracy::Inputs`]). `--accuracy` sets one accuracy for
/// every glyph instead.
pub const FIT_ACCURACY: f64 = 0.9;

/// How closely the output outlines follow the morphed shape, in font units per 1000 units per
/// em.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Accuracy {
    /// Every glyph within this distance (`--accuracy`).
    Fixed(f64),
    /// The default: every glyph within [`FIT_ACCURACY`], and closer, down to half of it, as
    /// far as it keeps about as many points as its inputs have between them (their counts
    /// interpolated at t; see [`finer_accuracy`]). Where the inputs are drawn with many points
    /// (a Songti's serifs, a Kaiti's brush curves) the output follows the morph as closely as
    /// they were drawn; where they are drawn with few (a Heiti's straight sides), the glyph
    /// keeps the default accuracy and no more points.
    Inputs,
}

/// How a glyph's fitted point count grows as the accuracy gets finer: about as
/// accuracy^−0.38. Measured on the fonts-test SungtiL subset's hanzi at t = 0: 0.9 → 0.45
/// gives 1.30 × the points (2^0.38 = 1.30).
const POINTS_EXPONENT: f64 = 0.38;

/// The finer accuracy at which a glyph that has `points` points when fitted at `accuracy`
/// would have about `budget` (points ∝ accuracy^−[`POINTS_EXPONENT`]), no finer than half of
/// `accuracy`; `None` where that is not at least 5 % finer (the glyph already has about as
/// many points as its budget, or more).
///
/// Measured on all of GB2312 (`bash scripts/bench-morph.sh`), against every glyph at
/// [`FIT_ACCURACY`]: AR PL SungtiL GB → FandolHei hanzi IoU at t = 0 0.9686 → 0.9703 (p5
/// 0.9391 → 0.9400), t = 1 0.9804 → 0.9827, the t = 0.5 font 1.06 → 1.11 × the inputs' mean
/// size; AR PL KaitiM GB → WenQuanYi Micro Hei t = 0 0.9830 → 0.9854, t = 1 unchanged and the
/// t = 0.5 font still 1.45 × (WenQuanYi is drawn with fewer points than the default fit
/// makes, so a glyph halfway has no more to spend). Wall time is unchanged within the
/// machine's noise (`morph -t 0.5`, old and new builds in turn). Of the fonts-test SungtiL
/// subset's 331 hanzi at t = 0, 253 are fitted finer and 42 of those end above their budget,
/// by at most 7 %.
///
/// Spending 1.2 × the inputs' points instead gives SungtiL 0.9722 for 1.23 ×. Measured again
/// on 2026-12-22 against the current stroke fit: 1.2 × gives SungtiL → FandolHei t = 0 0.9702
/// → 0.9721 (p5 0.9394 → 0.9414) for 1.23 × and 23 % more outline CPU (29.5 → 36.4 s for
/// three t, `zimorph bench morph`, in turn), KaitiM → WenQuanYi t = 0 0.9854 → 0.9870 at
/// 1.46 × either way; 1.4 × gives 0.9725 for 1.30 × (most glyphs reach the half-accuracy
/// floor). Not taken: the morph's 60 s is not met reliably as it is, and the t = 0 figures
/// pass without it.
pub fn finer_accuracy(points: usize, budget: f64, accuracy: f64) -> Option<f64> {
    let finer =
        (accuracy * (points as f64 / budget).powf(1.0 / POINTS_EXPONENT)).max(accuracy / 2.0);
    (finer <= 0.95 * accuracy).then_some(finer)
}

/// A stroke morph is used only where the strokes reconstruct both glyphs at least this well
/// (IoU of their union against the glyph): below it the strokes were not found, and morphing
/// them would draw a broken glyph. Such glyphs get the generic morph or the fallback, and the
/// report says why.
pub const MIN_STROKE_IOU: f64 = 0.75;

/// A mesh whose interpolation moves some vertex farther than this (template-box units, 1024
/// per em) from the straight line between its two ends is not used: the strokes of two styles
/// of one character turn by a few degrees, and a point that swings a tenth of the em off its
/// path means the two meshes' points do not correspond (a stroke cut in the wrong place, or
/// its points slid along it), so the glyph would spin and blot between the ends. Such a glyph
/// gets the next method, and the report says why.
pub const MAX_DETOUR: f64 = 50.0;

/// A generic morph whose contours were matched by cutting a shape of one glyph among several
/// of the other's, or by opening a hole ([`crate::generic`]), is not used where its area
/// half-way differs from the mean of its ends' by more than this share. Of the 41 GB2312
/// symbols of the two benchmark pairs so cut, the four whose middle frames blot (プ in both
/// pairs, SungtiL → FandolHei's ふ and ㄢ) change by 21–31 %, the other 37 by −7 to +19 %.
const MAX_CUT_SWELL: f64 = 0.2;

/// A generic morph that opened a hole into its outline (a counter one font closes and the
/// other leaves open, [`crate::generic::Matching::opened`]) is not used where the outline of
/// its union half-way is shorter than this share of its ends' mean: the opened contour's
/// points then do not correspond with the other glyph's, and its counters fill as its strokes
/// merge. Of the 32 GB2312 symbols of the two benchmark pairs so opened that keep their area,
/// the 15 under 0.9 (0.69–0.85) blot half-way (KaitiM → WenQuanYi's β, ω, φ, ￠, ￡, ゃ, や,
/// れ; SungtiL → FandolHei's δ, ρ, ω, ね, ゃ, や, れ); of the 17 above none does, though five
/// fray at their edges (ゅ and ゆ in both pairs, KaitiM → WenQuanYi's ㄢ). Those figures are
/// for contours sampled by arc length; sampled along their alignment ([`crate::correspond`]),
/// KaitiM → WenQuanYi's ゃ, や, れ, β, ω and SungtiL → FandolHei's ね, や, れ, ω keep their
/// outline above 0.9 and morph without blotting, and ゅ and ゆ fray less.
const MIN_OPENED_OUTLINE: f64 = 0.9;

/// Why a generic morph whose contours were matched by cutting or opening shapes
/// ([`crate::generic::Matching`]) is not to be used, if it is not: with a hole opened, some of
/// its contours (`straight` of them) swung on their as-rigid-as-possible path and were set to
/// move on straight lines; its area half-way swells or shrinks by more than [`MAX_CUT_SWELL`];
/// or, with a hole opened, the outline half-way is shorter than [`MIN_OPENED_OUTLINE`] of its
/// ends'.
///
/// An opened contour that swings has points that do not correspond with the other glyph's
/// (matched along the wrong parts), and moved on straight lines it frays half-way: KaitiM →
/// WenQuanYi's ￠ and ￡ and SungtiL → FandolHei's ￥, which [`crate::correspond`]'s alignment
/// brings within the other limits, fray so (2026-12-25).
fn reshaped_refusal(
    mesh: &Mesh,
    arap: &Interpolator,
    matching: crate::generic::Matching,
    straight: usize,
) -> Option<String> {
    if straight > 0 && matching.opened > 0 {
        return Some(format!(
            "the shapes matched to them do not correspond: {straight} contour(s) swing on their as-rigid-as-possible path"
        ));
    }
    let mid = arap.at(0.5);
    let area = |points: &[Point]| filled_area(&mesh.polygons(points));
    let swell = area(&mid) / (0.5 * (area(&mesh.source) + area(&mesh.target)));
    if (swell - 1.0).abs() > MAX_CUT_SWELL {
        return Some(format!(
            "the shapes matched to them change area by {:.0} % half-way",
            (swell - 1.0) * 100.0
        ));
    }
    if matching.opened > 0 {
        let outline = |points: &[Point]| -> f64 {
            union(&mesh.polygons(points))
                .iter()
                .map(|r| perimeter(r))
                .sum()
        };
        let shorter = outline(&mid) / (0.5 * (outline(&mesh.source) + outline(&mesh.target)));
        if shorter < MIN_OPENED_OUTLINE {
            return Some(format!(
                "with the counter opened, the outline half-way is {:.0} % shorter than at the ends (the strokes merge)",
                (1.0 - shorter) * 100.0
            ));
        }
    }
    None
}

/// The intermediate t at which every mesh is checked for inverted triangles.
pub const FOLD_CHECK: [f64; 9] = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9];

/// How a glyph was morphed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Cut into the template's strokes in both fonts, stroke meshes interpolated.
    Stroke,
    /// Contours matched and interpolated, without strokes.
    Generic,
    /// No morph: the endpoint glyph nearer to t (or the only one there is).
    Fallback,
}

impl Method {
    pub const ALL: [Method; 3] = [Method::Stroke, Method::Generic, Method::Fallback];

    pub fn name(self) -> &'static str {
        match self {
            Method::Stroke => "stroke",
            Method::Generic => "generic",
            Method::Fallback => "fallback",
        }
    }
}

/// What a foundry needs to know about one glyph of a morph.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GlyphReport {
    pub ch: char,
    /// The code point, as U+XXXX.
    pub code: String,
    pub method: Method,
    /// Why a better method was not used.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Reconstruction IoU of the source glyph by its strokes (where it was decomposed).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub source_iou: Option<f64>,
    /// Reconstruction IoU of the target glyph by its strokes (where it was decomposed).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_iou: Option<f64>,
    /// Inverted triangles found and what was done about them.
    pub mesh: MeshReport,
    /// Some triangle of the mesh inverts at an intermediate t (0.1 … 0.9).
    pub fold_over: bool,
    /// The first intermediate t at which a triangle inverts, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub folds_at: Option<f64>,
    /// The farthest a mesh vertex strays from its straight path (template-box units, 1024 per
    /// em): see [`MAX_DETOUR`].
    pub detour: f64,
    /// Strokes (or contours) that move on straight lines because their as-rigid-as-possible
    /// path swings (see [`MAX_DETOUR`]).
    pub straight: usize,
    /// Points of the written glyph (at the first t written).
    pub points: usize,
    /// The accuracy its outline was fitted within at that t, in font units per 1000 units per
    /// em ([`Accuracy`]); none for a fallback, whose endpoint outline is written as it is.
    pub accuracy: Option<f64>,
    pub warnings: Vec<String>,
    /// Whether the glyph could be read from the source and from the target font.
    #[serde(skip)]
    pub read: (bool, bool),
    /// Seconds spent per stage: read, correspondence, mesh and ARAP set-up, fold check, outline.
    #[serde(skip)]
    pub seconds: [f64; 5],
}

impl GlyphReport {
    /// The report of a glyph not yet morphed (a fallback until a method succeeds); `read`
    /// says whether the source and the target glyph could be read.
    pub fn new(ch: char, read: (bool, bool)) -> GlyphReport {
        GlyphReport {
            ch,
            code: format!("U+{:04X}", ch as u32),
            method: Method::Fallback,
            reason: None,
            source_iou: None,
            target_iou: None,
            mesh: MeshReport::default(),
            fold_over: false,
            folds_at: None,
            detour: 0.0,
            straight: 0,
            points: 0,
            accuracy: None,
            warnings: Vec::new(),
            read,
            seconds: [0.0; 5],
        }
    }
}

/// Names of the stages in [`GlyphReport::seconds`].
pub const STAGES: [&str; 5] = [
    "read",
    "correspondence",
    "mesh+arap",
    "fold check",
    "outline",
];

/// What a morph did, glyph by glyph, with totals.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MorphReport {
    pub source: String,
    pub target: String,
    pub t: Vec<f64>,
    pub glyphs: usize,
    /// Glyphs per method.
    pub methods: std::collections::BTreeMap<Method, usize>,
    pub fold_overs: usize,
    /// Strokes (or contours) moved on straight lines, over all glyphs, and the glyphs with any.
    pub straight_rings: usize,
    pub straight_glyphs: usize,
    pub with_warnings: usize,
    /// Characters of the charset neither font has.
    pub missing: usize,
    /// Mean reconstruction IoU over the glyphs decomposed in both fonts, source and target.
    pub mean_source_iou: Option<f64>,
    pub mean_target_iou: Option<f64>,
    /// Wall-clock seconds of the whole morph.
    pub seconds: f64,
    /// CPU seconds per stage ([`STAGES`]), summed over glyphs and threads.
    pub stage_seconds: std::collections::BTreeMap<&'static str, f64>,
    pub per_glyph: Vec<GlyphReport>,
}

impl MorphReport {
    /// Glyphs morphed with `m`.
    pub fn count(&self, m: Method) -> usize {
        self.methods.get(&m).copied().unwrap_or(0)
    }

    /// The one-line summary printed at the end of a morph.
    pub fn summary(&self) -> String {
        let methods: Vec<String> = self
            .methods
            .iter()
            .map(|(m, n)| format!("{n} {}", m.name()))
            .collect();
        format!(
            "{} glyphs ({}), {} with warnings, {} fold-overs, {} with strokes moved straight, {} missing in both fonts, {:.1} s",
            self.glyphs,
            methods.join(", "),
            self.with_warnings,
            self.fold_overs,
            self.straight_glyphs,
            self.missing,
            self.seconds
        )
    }
}

/// What `morph` does besides interpolating.
#[derive(Debug, Clone)]
pub struct MorphOptions {
    pub charset: Charset,
    /// Family name of the output when one t is made; with several, the stem of each font's
    /// name ("STEM T"). Made from the inputs' names and t when `None`.
    pub family_name: Option<String>,
    /// Worker threads; rayon's default (one per core) when `None`.
    pub jobs: Option<usize>,
    /// Draw a progress bar on standard error.
    pub progress: bool,
    /// Refuse to make a font in which any glyph is a fallback.
    pub strict: bool,
    /// Fit accuracy of the output outlines ([`Accuracy::Inputs`] is the default).
    pub accuracy: Accuracy,
}

impl MorphOptions {
    /// The charset with every other option at its default: names made from the inputs, one
    /// thread per core, no progress bar, fallbacks allowed, [`Accuracy::Inputs`].
    pub fn new(charset: Charset) -> MorphOptions {
        MorphOptions {
            charset,
            family_name: None,
            jobs: None,
            progress: false,
            strict: false,
            accuracy: Accuracy::Inputs,
        }
    }
}

/// One input font of a morph, with its placement and its map from the template box to output
/// font units.
pub struct Side<'a> {
    pub font: &'a Font<'a>,
    pub placement: Placement,
    /// Output units per font unit (1 for the source).
    pub scale: f64,
    /// Template box → output font units.
    pub to_out: Affine,
}

impl<'a> Side<'a> {
    pub fn new(font: &'a Font<'a>, out_upem: u16) -> Side<'a> {
        let placement = Placement::estimate(font);
        let scale = out_upem as f64 / font.info.upem as f64;
        let to_out = Affine::scale(scale) * placement.to_font();
        Side {
            font,
            placement,
            scale,
            to_out,
        }
    }
}

/// A morph between two fonts, ready to make glyphs.
pub struct Morph<'a> {
    pub source: Side<'a>,
    pub target: Side<'a>,
    pub templates: &'static Templates,
    pub params: DecomposeParams,
    pub upem: u16,
    /// Fit accuracy of the outlines.
    pub accuracy: Accuracy,
}

/// The shape of a glyph prepared for interpolation.
pub(crate) enum Shape {
    Mesh {
        mesh: Mesh,
        arap: Box<Interpolator>,
        /// The source's and the target's glyph point counts, as written in TrueType.
        points: (usize, usize),
    },
    /// Fallback: the endpoint outlines in the template box (either may be missing).
    Endpoints(Option<BezPath>, Option<BezPath>),
}

/// One glyph prepared once, to be evaluated at any t.
pub(crate) struct Prepared {
    pub(crate) shape: Shape,
    /// Advance in output units at t = 0 and t = 1.
    advance: (f64, f64),
    /// Vertical advance and origin at t = 0 and t = 1.
    vertical: Option<((f64, f64), (f64, f64))>,
    pub(crate) report: GlyphReport,
}

impl Prepared {
    /// The glyph's metrics at `t`, rounded to font units.
    pub(crate) fn metrics_at(&self, t: f64) -> Metrics {
        let u = |v: f64| v.round().clamp(0.0, 65535.0) as u16;
        Metrics {
            advance: u(lerp(self.advance.0, self.advance.1, t)),
            vertical: self.vertical.map(|(a, b)| {
                (
                    u(lerp(a.0, b.0, t)),
                    lerp(a.1, b.1, t).round().clamp(-32768.0, 32767.0) as i16,
                )
            }),
        }
    }
}

fn lerp(a: f64, b: f64, t: f64) -> f64 {
    a + (b - a) * t
}

fn lerp_affine(a: Affine, b: Affine, t: f64) -> Affine {
    let (x, y) = (a.as_coeffs(), b.as_coeffs());
    Affine::new(std::array::from_fn(|i| lerp(x[i], y[i], t)))
}

/// A glyph read from one side: the glyph, and any error reading it.
fn read(side: &Side, ch: Option<char>, warnings: &mut Vec<String>) -> Option<Glyph> {
    match side.font.glyph_for_char(ch?) {
        Some(Ok(g)) => Some(g),
        Some(Err(e)) => {
            warnings.push(e.to_string());
            None
        }
        None => None,
    }
}

impl<'a> Morph<'a> {
    /// A morph from `source` to `target`; the output has the source's units per em.
    pub fn new(source: &'a Font<'a>, target: &'a Font<'a>) -> Result<Morph<'a>> {
        let upem = source.info.upem;
        Ok(Morph {
            source: Side::new(source, upem),
            target: Side::new(target, upem),
            templates: Templates::embedded()?,
            params: DecomposeParams::default(),
            upem,
            accuracy: Accuracy::Inputs,
        })
    }

    /// Template box → output units at `t`.
    pub fn to_out(&self, t: f64) -> Affine {
        lerp_affine(self.source.to_out, self.target.to_out, t)
    }

    pub(crate) fn prepare(
        &self,
        out_ch: char,
        src_ch: Option<char>,
        tgt_ch: Option<char>,
    ) -> Prepared {
        self.prepare_or_fall_back(out_ch, src_ch, tgt_ch, None)
    }

    /// The fallback of a slot whose pipeline failed (`reason` says how): its endpoint glyphs,
    /// read again without any morphing machinery. Should even reading panic, the glyph is
    /// left empty, with the reason.
    pub(crate) fn fallback_prepared(&self, s: &Slot, reason: String) -> Prepared {
        let again = || self.prepare_or_fall_back(s.out, s.source, s.target, Some(reason.clone()));
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(again)).unwrap_or_else(|_| {
            let mut report = GlyphReport::new(s.out, (false, false));
            report.reason = Some(reason);
            Prepared {
                shape: Shape::Endpoints(None, None),
                advance: (0.0, 0.0),
                vertical: None,
                report,
            }
        })
    }

    /// [`Morph::prepare`]; with `fall_back`, no mesh is tried and the glyph is the fallback
    /// for that reason.
    fn prepare_or_fall_back(
        &self,
        out_ch: char,
        src_ch: Option<char>,
        tgt_ch: Option<char>,
        fall_back: Option<String>,
    ) -> Prepared {
        let clock = Instant::now();
        let mut seconds = [0.0; 5];
        let mut warnings = Vec::new();
        let gs = read(&self.source, src_ch, &mut warnings);
        let gt = read(&self.target, tgt_ch, &mut warnings);
        let adv = |g: &Option<Glyph>, s: &Side| g.as_ref().map(|g| g.advance as f64 * s.scale);
        let (a0, a1) = (adv(&gs, &self.source), adv(&gt, &self.target));
        let advance = match (a0, a1) {
            (Some(a), Some(b)) => (a, b),
            (Some(a), None) => (a, a),
            (None, Some(b)) => (b, b),
            (None, None) => (0.0, 0.0),
        };
        let vert = |g: &Option<Glyph>, s: &Side| {
            g.as_ref()
                .and_then(|g| g.vertical)
                .map(|(a, o)| (a as f64 * s.scale, o as f64 * s.scale))
        };
        let vertical = match (vert(&gs, &self.source), vert(&gt, &self.target)) {
            (Some(a), Some(b)) => Some((a, b)),
            (Some(a), None) => Some((a, a)),
            (None, Some(b)) => Some((b, b)),
            (None, None) => None,
        };
        let in_box = |g: &Option<Glyph>, s: &Side| {
            g.as_ref().map(|g| {
                let mut p = g.path.clone();
                p.apply_affine(s.placement.to_box);
                p
            })
        };
        let mut report = GlyphReport::new(out_ch, (gs.is_some(), gt.is_some()));
        let fallback = |report: &mut GlyphReport, reason: String| {
            report.method = Method::Fallback;
            report.reason = Some(reason);
            Shape::Endpoints(in_box(&gs, &self.source), in_box(&gt, &self.target))
        };
        let shape = match (&gs, &gt) {
            _ if fall_back.is_some() => fallback(&mut report, fall_back.unwrap_or_default()),
            (None, None) => fallback(&mut report, "in neither font".into()),
            (Some(_), None) => fallback(&mut report, "only in the source font".into()),
            (None, Some(_)) => fallback(&mut report, "only in the target font".into()),
            (Some(s), Some(t)) => {
                let os = Outline::from_path(&s.path, self.source.placement.to_box);
                let ot = Outline::from_path(&t.path, self.target.placement.to_box);
                seconds[0] = clock.elapsed().as_secs_f64();
                match self.mesh(out_ch, &os, &ot, &mut report, &mut seconds) {
                    Ok((mesh, arap)) => Shape::Mesh {
                        mesh,
                        arap: Box::new(arap),
                        points: (point_count(&s.path), point_count(&t.path)),
                    },
                    Err(reason) => fallback(&mut report, reason),
                }
            }
        };
        report.fold_over = report.folds_at.is_some();
        report.warnings.extend(warnings);
        report.seconds = seconds;
        Prepared {
            shape,
            advance,
            vertical,
            report,
        }
    }

    /// The stroke mesh of a hanzi, else the generic mesh, checked for fold-overs
    /// (`report.folds_at`); `Err` with the reason for falling back when neither can be made.
    fn mesh(
        &self,
        ch: char,
        os: &Outline,
        ot: &Outline,
        report: &mut GlyphReport,
        seconds: &mut [f64; 5],
    ) -> std::result::Result<(Mesh, Interpolator), String> {
        if os.is_empty() && ot.is_empty() {
            report.method = Method::Generic;
            return Ok((Mesh::default(), empty_interpolator()));
        }
        if os.is_empty() || ot.is_empty() {
            return Err(format!(
                "the glyph is empty in the {} font",
                if os.is_empty() { "source" } else { "target" }
            ));
        }
        let mut why_not_strokes = None;
        if let Some(template) = self.templates.get(ch) {
            let clock = Instant::now();
            let ds = decompose(&template, os, &self.params);
            let dt = decompose(&template, ot, &self.params);
            seconds[1] = clock.elapsed().as_secs_f64();
            if let (Ok(ds), Ok(dt)) = (&ds, &dt) {
                report.source_iou = Some(ds.iou);
                report.target_iou = Some(dt.iou);
            }
            match (ds, dt) {
                (Ok(ds), Ok(dt)) if ds.iou.min(dt.iou) < MIN_STROKE_IOU => {
                    why_not_strokes = Some(format!(
                        "its strokes were not found (reconstruction IoU {:.3} in the source, {:.3} in the target)",
                        ds.iou, dt.iou
                    ));
                }
                (Ok(ds), Ok(dt)) => {
                    let clock = Instant::now();
                    for (side, d) in [("source", &ds), ("target", &dt)] {
                        let mut w: Vec<String> = d
                            .warnings
                            .iter()
                            .map(|w| format!("{side}: {}", w.kind()))
                            .collect();
                        w.dedup();
                        report.warnings.extend(w);
                    }
                    // The strokes' rings are made once; the glyph's mesh links them, and
                    // where that folds over or swings, they are tried apart.
                    let rings = stroke_rings(&template, &ds.strokes, &dt.strokes);
                    let build = |links: bool| {
                        let mesh = if links {
                            linked(rings.clone(), &template)
                        } else {
                            rings.clone()
                        };
                        Interpolator::new(&mesh.source, &mesh.target, &mesh.tris)
                            .map(|arap| (mesh, arap))
                    };
                    let built = build(true);
                    seconds[2] = clock.elapsed().as_secs_f64();
                    match built {
                        Ok((mut mesh, mut arap)) => {
                            // Connection triangles only glue strokes together; where the
                            // glued mesh folds over or swings, the strokes are interpolated
                            // apart.
                            let clock = Instant::now();
                            let mut check = check_path(&mesh, &arap);
                            // The strokes apart, solved and checked, where tried and not kept.
                            let mut apart = None;
                            if !check.clean()
                                && mesh.report.dropped_links < template.connections.len()
                            {
                                if let Ok((m, a)) = build(false) {
                                    let c = check_path(&m, &a);
                                    if c.clean() {
                                        report.warnings.push(
                                            "connection triangles left out to avoid a fold-over or a swing"
                                                .into(),
                                        );
                                        (mesh, arap, check) = (m, a, c);
                                    } else {
                                        apart = Some((m, a, c));
                                    }
                                }
                            }
                            // Strokes that still swing move on straight lines.
                            if check.detour > MAX_DETOUR {
                                let (unlinked, solved) = match apart {
                                    Some((m, a, c)) => (m, Some((a, c))),
                                    None => (rings.clone(), None),
                                };
                                if let Some((m, a, c, k)) = straighten(unlinked, solved) {
                                    report.warnings.push(format!(
                                        "{k} stroke(s) move on straight lines: their as-rigid-as-possible path swings (their points do not correspond)"
                                    ));
                                    report.straight = k;
                                    (mesh, arap, check) = (m, a, c);
                                }
                            }
                            mend_folds(
                                &mut mesh,
                                &mut arap,
                                &mut check,
                                "strokes",
                                &mut report.warnings,
                            );
                            seconds[3] += clock.elapsed().as_secs_f64();
                            report.folds_at = check.folds_at;
                            report.detour = check.detour;
                            if check.detour <= MAX_DETOUR {
                                report.method = Method::Stroke;
                                report.mesh = mesh.report;
                                return Ok((mesh, arap));
                            }
                            report.folds_at = None;
                            report.straight = 0;
                            why_not_strokes = Some(check.swing("stroke"));
                        }
                        Err(e) => why_not_strokes = Some(format!("stroke mesh: {e}")),
                    }
                }
                (Err(e), _) => why_not_strokes = Some(format!("source font: {e}")),
                (_, Err(e)) => why_not_strokes = Some(format!("target font: {e}")),
            }
        }
        let clock = Instant::now();
        let result = generic_mesh(os.contours(), ot.contours())
            .map_err(|e| e.to_string())
            .and_then(|(mesh, matching)| {
                Interpolator::new(&mesh.source, &mesh.target, &mesh.tris)
                    .map(|arap| (mesh, arap, matching))
                    .map_err(|e| format!("generic mesh: {e}"))
            });
        seconds[2] += clock.elapsed().as_secs_f64();
        let reason = |e: String| match &why_not_strokes {
            Some(w) => format!("{w}; {e}"),
            None => e,
        };
        match result {
            Ok((mut mesh, mut arap, matching)) => {
                let clock = Instant::now();
                // What the report says of this morph, dropped if it is refused.
                let warned = report.warnings.len();
                let mut check = check_path(&mesh, &arap);
                if check.detour > MAX_DETOUR {
                    if let Some((m, a, c, k)) = straighten(mesh.clone(), None) {
                        report.warnings.push(format!(
                            "{k} contour(s) move on straight lines: their as-rigid-as-possible path swings"
                        ));
                        report.straight = k;
                        (mesh, arap, check) = (m, a, c);
                    }
                }
                mend_folds(
                    &mut mesh,
                    &mut arap,
                    &mut check,
                    "contours",
                    &mut report.warnings,
                );
                seconds[3] += clock.elapsed().as_secs_f64();
                if check.detour > MAX_DETOUR {
                    report.straight = 0;
                    report.warnings.truncate(warned);
                    report.detour = check.detour;
                    return Err(reason(check.swing("contour")));
                }
                if matching.reshaped() {
                    if let Some(why) = reshaped_refusal(&mesh, &arap, matching, report.straight) {
                        report.straight = 0;
                        report.warnings.truncate(warned);
                        return Err(reason(format!(
                            "the glyphs have {} and {} contours, and {why}",
                            os.contours().len(),
                            ot.contours().len(),
                        )));
                    }
                    if matching.cut > 0 {
                        report.warnings.push(format!(
                            "the fonts draw it with different contours: {} shape(s) of one cut into pieces, one for each shape of the other it stands for",
                            matching.cut
                        ));
                    }
                    if matching.opened > 0 {
                        report.warnings.push(format!(
                            "one font closes a counter the other leaves open: {} hole(s) opened into the outline, to close as the morph runs",
                            matching.opened
                        ));
                    }
                }
                report.folds_at = check.folds_at;
                report.detour = check.detour;
                report.method = Method::Generic;
                report.reason = why_not_strokes;
                report.mesh = mesh.report;
                Ok((mesh, arap))
            }
            Err(e) => Err(reason(e)),
        }
    }

    /// The prepared glyph's outline at `t` in output units, and the accuracy it was fitted within
    /// (none for a fallback's endpoint outline).
    fn outline_at(&self, p: &Prepared, t: f64) -> (BezPath, Option<f64>) {
        let to_out = self.to_out(t);
        match &p.shape {
            Shape::Mesh { mesh, arap, points } => {
                if mesh.source.is_empty() {
                    return (BezPath::new(), None);
                }
                let pts = arap.at(t);
                let rings: Vec<Vec<Point>> = union(&mesh.polygons(&pts))
                    .into_iter()
                    .map(|r| r.into_iter().map(|q| to_out * q).collect())
                    .collect();
                // Accuracies are per 1000 units per em.
                let units = |accuracy: f64| accuracy * self.upem as f64 / 1000.0;
                let fit = |accuracy: f64| {
                    let mut path = BezPath::new();
                    fit_rings(&rings, units(accuracy), &mut path);
                    path
                };
                match self.accuracy {
                    Accuracy::Fixed(a) => (fit(a), Some(a)),
                    Accuracy::Inputs => {
                        // The points at the default accuracy are counted on the rough fit,
                        // which has the same pieces; the glyph is settled only at the accuracy
                        // it keeps (outline stage instructions -6 %, the fonts-test SungtiL ->
                        // FandolHei morph, callgrind).
                        let rough = Rough::fit(&rings, units(FIT_ACCURACY));
                        let budget = lerp(points.0 as f64, points.1 as f64, t);
                        match finer_accuracy(point_count(&rough.path()), budget, FIT_ACCURACY) {
                            Some(a) => (fit(a), Some(a)),
                            None => {
                                let mut path = BezPath::new();
                                rough.settle(&mut path);
                                (path, Some(FIT_ACCURACY))
                            }
                        }
                    }
                }
            }
            Shape::Endpoints(a, b) => {
                let pick = if t <= 0.5 {
                    a.as_ref().or(b.as_ref())
                } else {
                    b.as_ref().or(a.as_ref())
                };
                let mut path = pick.cloned().unwrap_or_default();
                path.apply_affine(to_out);
                (path, None)
            }
        }
    }

    /// Morphs one glyph at every t of `ts`.
    pub fn glyph(
        &self,
        out_ch: char,
        src_ch: Option<char>,
        tgt_ch: Option<char>,
        ts: &[f64],
    ) -> (GlyphReport, Vec<OutGlyph>) {
        self.evaluate(self.prepare(out_ch, src_ch, tgt_ch), ts)
    }

    /// A prepared glyph at every t of `ts`, with its report.
    fn evaluate(&self, mut p: Prepared, ts: &[f64]) -> (GlyphReport, Vec<OutGlyph>) {
        let clock = Instant::now();
        let mut accuracy = Vec::with_capacity(ts.len());
        let glyphs: Vec<OutGlyph> = ts
            .iter()
            .map(|&t| {
                let m = p.metrics_at(t);
                let (path, a) = self.outline_at(&p, t);
                accuracy.push(a);
                OutGlyph {
                    path,
                    advance: m.advance,
                    vertical: m.vertical,
                }
            })
            .collect();
        p.report.points = glyphs.first().map_or(0, |g| point_count(&g.path));
        p.report.accuracy = accuracy.first().copied().flatten();
        p.report.seconds[4] = clock.elapsed().as_secs_f64();
        (p.report, glyphs)
    }

    /// The fallback glyph of a slot at every t of `ts` (see [`Morph::fallback_prepared`]).
    pub fn fallback_glyph(
        &self,
        s: &Slot,
        ts: &[f64],
        reason: String,
    ) -> (GlyphReport, Vec<OutGlyph>) {
        self.evaluate(self.fallback_prepared(s, reason), ts)
    }

    /// Font-wide values at `t`: the metrics of the two fonts interpolated, names and
    /// permissions from both.
    pub fn meta(&self, t: f64, family: &str) -> FontMeta {
        let a = FontMeta::from_info(&self.source.font.info, family);
        let b = FontMeta::from_info(&self.target.font.info, family).rescaled(self.upem);
        let i = |x: i16, y: i16| lerp(x as f64, y as f64, t).round() as i16;
        let u = |x: u16, y: u16| lerp(x as f64, y as f64, t).round() as u16;
        let names = |f: &Font| f.info.family.clone();
        let copyright = format!(
            "Morphed by zimorph from {} ({}) and {} ({})",
            names(self.source.font),
            a.copyright,
            names(self.target.font),
            b.copyright
        );
        let join = |x: &Option<String>, y: &Option<String>| match (x, y) {
            (Some(x), Some(y)) if x == y => Some(x.clone()),
            (Some(x), Some(y)) => Some(format!("{x}\n\n{y}")),
            (x, y) => x.clone().or(y.clone()),
        };
        FontMeta {
            copyright,
            license: join(&a.license, &b.license),
            license_url: join(&a.license_url, &b.license_url),
            hhea: (
                i(a.hhea.0, b.hhea.0),
                i(a.hhea.1, b.hhea.1),
                i(a.hhea.2, b.hhea.2),
            ),
            typo: (
                i(a.typo.0, b.typo.0),
                i(a.typo.1, b.typo.1),
                i(a.typo.2, b.typo.2),
            ),
            win: (u(a.win.0, b.win.0), u(a.win.1, b.win.1)),
            weight: u(a.weight, b.weight).clamp(1, 1000),
            fs_type: strictest_fs_type(a.fs_type, b.fs_type),
            x_height: i(a.x_height, b.x_height),
            cap_height: i(a.cap_height, b.cap_height),
            vertical: match (a.vertical, b.vertical) {
                (Some(x), Some(y)) => Some((i(x.0, y.0), i(x.1, y.1), i(x.2, y.2))),
                (x, y) => x.or(y),
            },
            ..a
        }
    }
}

fn empty_interpolator() -> Interpolator {
    Interpolator::new(&[], &[], &[]).expect("an empty mesh is always valid")
}

/// The more restrictive of two OS/2 embedding permissions (restricted > preview & print >
/// editable > installable), with the no-subsetting and bitmap-only bits of either.
fn strictest_fs_type(a: u16, b: u16) -> u16 {
    let level = |v: u16| {
        if v & 0x2 != 0 {
            3
        } else if v & 0x4 != 0 {
            2
        } else if v & 0x8 != 0 {
            1
        } else {
            0
        }
    };
    let bits = [0u16, 0x8, 0x4, 0x2][level(a).max(level(b))];
    bits | ((a | b) & 0x0300)
}

/// One output glyph of a charset: the character written, and the character read from each font
/// (they differ only for the GB2312 cells two code points share).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Slot {
    pub out: char,
    pub source: Option<char>,
    pub target: Option<char>,
}

/// The charset's characters that either font has.
pub fn slots(charset: &Charset, source: &Font, target: &Font) -> (Vec<Slot>, usize) {
    let mut out = Vec::new();
    let mut missing = 0;
    for e in &charset.entries {
        let s = e.resolve(|c| source.has_char(c));
        let t = e.resolve(|c| target.has_char(c));
        match s.or(t) {
            Some(c) => out.push(Slot {
                out: c,
                source: s,
                target: t,
            }),
            None => missing += 1,
        }
    }
    (out, missing)
}

/// Morphed fonts at several t from one correspondence pass, with the report.
pub struct MorphOutput {
    /// Font bytes, one per t.
    pub fonts: Vec<Vec<u8>>,
    pub report: MorphReport,
}

/// Every glyph of a charset worked on in parallel: what [`run_glyphs`] gives the font writer.
pub struct GlyphRun<'a, T> {
    pub morph: Morph<'a>,
    pub slots: Vec<Slot>,
    /// Character → glyph index (glyph 0 is .notdef, glyph k + 1 is `slots[k]`).
    pub cmap: Vec<(char, u16)>,
    /// The .notdef glyph, from the source (or the target), in output units.
    pub notdef: OutGlyph,
    /// Per slot, what `work` made of it.
    pub items: Vec<T>,
    pub report: MorphReport,
}

/// Runs `work` on every glyph of the charset that either font has, in parallel (a panic inside
/// it is caught at the glyph boundary and turned into `on_panic`'s result), then checks the
/// run as a whole: a font none of whose glyphs could be read is an error, and with
/// `opts.strict` so is any fallback. `ts` is recorded in the report.
pub fn run_glyphs<'a, T: Send>(
    source: &'a Font<'a>,
    target: &'a Font<'a>,
    ts: &[f64],
    opts: &MorphOptions,
    work: impl Fn(&Morph<'a>, &Slot) -> (GlyphReport, T) + Sync,
    on_panic: impl Fn(&Morph<'a>, &Slot, String) -> (GlyphReport, T) + Sync,
) -> Result<GlyphRun<'a, T>> {
    let start = Instant::now();
    for &t in ts {
        check_t(t)?;
    }
    if let Accuracy::Fixed(a) = opts.accuracy {
        check_accuracy(a)?;
    }
    let mut morph = Morph::new(source, target)?;
    morph.accuracy = opts.accuracy;
    let (slots, missing) = slots(&opts.charset, source, target);
    if slots.is_empty() {
        return Err(Error::NoGlyphs {
            path: source.file.spec.path.clone(),
        });
    }
    let bar = progress_bar(opts.progress, slots.len() as u64);
    let each = || {
        // One glyph per task: rayon's default splitting can leave one thread with a long run of
        // hanzi at the end while the other idles (6 s of a 62 s KaitiM → WenQuanYi morph).
        slots
            .par_iter()
            .with_max_len(1)
            .map(|s| {
                let run = || work(&morph, s);
                let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(run)).unwrap_or_else(
                    |payload| {
                        let what = payload
                            .downcast_ref::<&str>()
                            .map(|s| s.to_string())
                            .or_else(|| payload.downcast_ref::<String>().cloned())
                            .unwrap_or_else(|| "unknown".into());
                        on_panic(
                            &morph,
                            s,
                            format!("internal error (please report it): {what}"),
                        )
                    },
                );
                bar.inc(1);
                r
            })
            .collect::<Vec<_>>()
    };
    let results = match opts.jobs {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build()
            .map_err(|e| Error::Argument(format!("cannot start {n} worker threads: {e}")))?
            .install(each),
        None => each(),
    };
    bar.finish_and_clear();
    // A font none of whose glyphs could be read is an error, not a morph of the other font.
    let read = |side: fn(&GlyphReport) -> bool| results.iter().any(|(r, _)| side(r));
    for (font, any) in [(source, read(|r| r.read.0)), (target, read(|r| r.read.1))] {
        if !any {
            return Err(Error::NoGlyphs {
                path: font.file.spec.path.clone(),
            });
        }
    }
    if opts.strict {
        let fallbacks: Vec<&GlyphReport> = results
            .iter()
            .map(|(r, _)| r)
            .filter(|r| r.method == Method::Fallback)
            .collect();
        if let Some(first) = fallbacks.first() {
            return Err(Error::Strict {
                count: fallbacks.len(),
                first: format!(
                    "{} {}: {}",
                    first.ch,
                    first.code,
                    first.reason.as_deref().unwrap_or("no reason given")
                ),
            });
        }
    }
    // .notdef from the source (or the target), then the charset in order.
    let notdef = |side: &Side| {
        side.font
            .glyph(0)
            .ok()
            .map(|g| OutGlyph::from(g).scaled(side.scale))
    };
    let notdef = notdef(&morph.source)
        .or_else(|| notdef(&morph.target))
        .unwrap_or_default();
    let mut cmap = Vec::new();
    for (k, s) in slots.iter().enumerate() {
        let gid = (k + 1) as u16;
        let mut chars = vec![s.out];
        chars.extend(s.source.iter().chain(&s.target).copied());
        chars.sort();
        chars.dedup();
        cmap.extend(chars.into_iter().map(|c| (c, gid)));
    }
    cmap.sort();
    let (per_glyph, items): (Vec<GlyphReport>, Vec<T>) = results.into_iter().unzip();
    let methods = Method::ALL
        .iter()
        .map(|&m| (m, per_glyph.iter().filter(|g| g.method == m).count()))
        .collect();
    let mean = |f: fn(&GlyphReport) -> Option<f64>| {
        let v: Vec<f64> = per_glyph.iter().filter_map(f).collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    let report = MorphReport {
        source: source.file.spec.path.display().to_string(),
        target: target.file.spec.path.display().to_string(),
        t: ts.to_vec(),
        glyphs: per_glyph.len(),
        methods,
        fold_overs: per_glyph.iter().filter(|g| g.fold_over).count(),
        straight_rings: per_glyph.iter().map(|g| g.straight).sum(),
        straight_glyphs: per_glyph.iter().filter(|g| g.straight > 0).count(),
        with_warnings: per_glyph.iter().filter(|g| !g.warnings.is_empty()).count(),
        missing,
        mean_source_iou: mean(|g| g.source_iou),
        mean_target_iou: mean(|g| g.target_iou),
        seconds: start.elapsed().as_secs_f64(),
        stage_seconds: STAGES
            .iter()
            .enumerate()
            .map(|(k, name)| (*name, per_glyph.iter().map(|g| g.seconds[k]).sum()))
            .collect(),
        per_glyph,
    };
    Ok(GlyphRun {
        morph,
        slots,
        cmap,
        notdef,
        items,
        report,
    })
}

/// The family name of the font at `t`: `opts.family_name` when one t is made, "STEM T" with
/// several, else made from the inputs' names.
pub fn family_name(
    opts: &MorphOptions,
    source: &Font,
    target: &Font,
    t: f64,
    several: bool,
) -> String {
    match &opts.family_name {
        Some(name) if !several => name.clone(),
        Some(stem) => format!("{stem} {}", t_label(t)),
        None => format!("{} to {} {:.2}", source.info.family, target.info.family, t),
    }
}

/// Morphs the charset's glyphs of two fonts at every t of `ts` (each in 0..=1).
pub fn morph_fonts<'a>(
    source: &'a Font<'a>,
    target: &'a Font<'a>,
    ts: &[f64],
    opts: &MorphOptions,
) -> Result<MorphOutput> {
    let start = Instant::now();
    let mut run = run_glyphs(
        source,
        target,
        ts,
        opts,
        |m, s| m.glyph(s.out, s.source, s.target, ts),
        |m, s, why| m.fallback_glyph(s, ts, why),
    )?;
    let mut fonts = Vec::with_capacity(ts.len());
    for (i, &t) in ts.iter().enumerate() {
        let family = family_name(opts, source, target, t, ts.len() > 1);
        let meta = run.morph.meta(t, &family);
        let mut glyphs = Vec::with_capacity(run.slots.len() + 1);
        glyphs.push(run.notdef.clone());
        glyphs.extend(run.items.iter_mut().map(|g| std::mem::take(&mut g[i])));
        fonts.push(build_font(&meta, &glyphs, &run.cmap)?);
    }
    run.report.seconds = start.elapsed().as_secs_f64();
    Ok(MorphOutput {
        fonts,
        report: run.report,
    })
}

/// Refuses a fit accuracy that is not a positive number of font units (per 1000 units per em)
/// of at most 10: finer than 0.05 only adds points, coarser than 10 visibly blunts the glyphs.
pub fn check_accuracy(a: f64) -> Result<()> {
    if (0.05..=10.0).contains(&a) {
        Ok(())
    } else {
        Err(Error::Argument(format!(
            "--accuracy {a} is outside 0.05..10 (font units per 1000 units per em)"
        )))
    }
}

/// Refuses a t outside 0..=1: zimorph interpolates, it does not extrapolate.
pub fn check_t(t: f64) -> Result<()> {
    if (0.0..=1.0).contains(&t) {
        Ok(())
    } else {
        Err(Error::Argument(format!(
            "t must be a number from 0 to 1, not {t}; zimorph interpolates between the two fonts and does not extrapolate"
        )))
    }
}

fn progress_bar(show: bool, len: u64) -> indicatif::ProgressBar {
    use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
    if !show {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template(
        "{spinner} morphing [{bar:40}] {pos}/{len} glyphs, {elapsed} elapsed, ~{eta} left",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// Reads both fonts, morphs them at `t` and writes `out` (and the report, if asked for)
/// atomically: on any error nothing is written.
pub fn run_morph(
    source_arg: &str,
    target_arg: &str,
    t: f64,
    out: &Path,
    report_path: Option<&Path>,
    opts: &MorphOptions,
) -> Result<MorphReport> {
    run_static(
        source_arg,
        target_arg,
        &[t],
        &[out.to_path_buf()],
        report_path,
        opts,
    )
}

/// The t of a family of `steps` fonts, evenly spaced from 0 to 1.
pub fn family_ts(steps: usize) -> Result<Vec<f64>> {
    if steps < 2 {
        return Err(Error::Argument(format!(
            "--steps {steps}: a family needs at least 2 fonts (t = 0 and t = 1)"
        )));
    }
    Ok((0..steps).map(|k| k as f64 / (steps - 1) as f64).collect())
}

/// `t` as written in file names: at most three decimals, no trailing zeros (0, 0.25, 1).
pub fn t_label(t: f64) -> String {
    let s = format!("{t:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() || s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// The path of the family member at `t`: `DIR/PREFIX-T.ttf`.
pub fn family_path(dir: &Path, prefix: &str, t: f64) -> PathBuf {
    dir.join(format!("{prefix}-{}.ttf", t_label(t)))
}

/// `zimorph family`: one font per t of `ts`, from a single correspondence pass (each glyph
/// decomposed once and its interpolation prepared once), written into `dir` (made if missing)
/// as `PREFIX-T.ttf`. Each font is byte-identical to `zimorph morph` at the same t.
pub fn run_family(
    source_arg: &str,
    target_arg: &str,
    ts: &[f64],
    dir: &Path,
    prefix: &str,
    report_path: Option<&Path>,
    opts: &MorphOptions,
) -> Result<(MorphReport, Vec<PathBuf>)> {
    if ts.is_empty() {
        return Err(Error::Argument("no t given for the family".into()));
    }
    for &t in ts {
        check_t(t)?;
    }
    if dir.exists() && !dir.is_dir() {
        return Err(Error::Output {
            path: dir.to_path_buf(),
            reason: "it is a file; give a folder for the family".into(),
        });
    }
    // The inputs are checked before the folder is made.
    FontFile::open(source_arg)?;
    FontFile::open(target_arg)?;
    std::fs::create_dir_all(dir).map_err(|e| Error::Output {
        path: dir.to_path_buf(),
        reason: format!("cannot make the folder ({e})"),
    })?;
    let outs: Vec<PathBuf> = ts.iter().map(|&t| family_path(dir, prefix, t)).collect();
    let report = run_static(source_arg, target_arg, ts, &outs, report_path, opts)?;
    Ok((report, outs))
}

/// Reads both fonts, makes the output files with `make` and writes them (`outs[i]` gets the
/// i-th) and the report: every output is checked before the work, and written only once all
/// are made.
pub fn run_job<R: serde::Serialize>(
    source_arg: &str,
    target_arg: &str,
    outs: &[PathBuf],
    report_path: Option<&Path>,
    make: impl FnOnce(&Font, &Font) -> Result<(Vec<Vec<u8>>, R)>,
) -> Result<R> {
    let sf = FontFile::open(source_arg)?;
    let tf = FontFile::open(target_arg)?;
    let outputs: Vec<&Path> = outs
        .iter()
        .map(|p| p.as_path())
        .chain(report_path)
        .collect();
    atomic::check_outputs(&outputs, &[&sf.spec.path, &tf.spec.path])?;
    let source = Font::parse(&sf)?;
    let target = Font::parse(&tf)?;
    let (files, report) = make(&source, &target)?;
    // Everything is made before anything is written.
    let json = report_path
        .map(|_| serde_json::to_vec_pretty(&report))
        .transpose()
        .map_err(|e| Error::Build(format!("report: {e}")))?;
    for (out, bytes) in outs.iter().zip(&files) {
        atomic::write_atomic(out, bytes)?;
    }
    if let (Some(r), Some(json)) = (report_path, json) {
        atomic::write_atomic(r, &json)?;
    }
    Ok(report)
}

/// [`run_job`] for static fonts at every t of `ts`.
fn run_static(
    source_arg: &str,
    target_arg: &str,
    ts: &[f64],
    outs: &[PathBuf],
    report_path: Option<&Path>,
    opts: &MorphOptions,
) -> Result<MorphReport> {
    for &t in ts {
        check_t(t)?;
    }
    run_job(source_arg, target_arg, outs, report_path, |s, t| {
        let r = morph_fonts(s, t, ts, opts)?;
        Ok((r.fonts, r.report))
    })
}
