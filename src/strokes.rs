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

use crate::cpd::{self, Affine2, CpdParams, CpdStats};
use crate::geometry::resample_closed;
use crate::geometry::{cover, signed_area, Polygon};
use crate::outline::Outline;
use crate::skeleton::{skeleton, Skeleton};
use crate::template::Template;
use crate::template_build::{is_simple, stays_simple};
use crate::triangulate::{fatness, Banded};
use kurbo::{Affine, Point, Vec2};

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
/// The most of the area a stroke gains in [`take_corners`] or [`fill_gaps`] that may lie
/// outside the glyph (as a share of what it gains inside, or of its area).
const GROWN_OUTSIDE: f64 = 0.12;

/// Whether a stroke polygon can stand as it is: simple, counter-clockwise and with no more
/// than [`MAX_OUTSIDE`] of its area outside the glyph.
fn fits_glyph(p: &[Point], contours: &[Polygon]) -> bool {
    is_simple(p) && signed_area(p) > 0.0 && outside_share(p, contours) <= MAX_OUTSIDE
}

/// The share of the simple, counter-clockwise polygon `p`'s area that lies outside the glyph
/// `contours` (a union already, so neither side needs simplifying first).
fn outside_share(p: &[Point], contours: &[Polygon]) -> f64 {
    let area = signed_area(p);
    if area <= 0.0 {
        return 1.0;
    }
    let inside = crate::geometry::overlap_area(p, contours);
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
}

/// Parameters of the registrations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecomposeParams {
    pub affine: CpdParams,
    pub nonrigid: CpdParams,
    /// Further registrations (affine, non-rigid), each tried in turn while the best one's
    /// strokes so far reconstruct the glyph with an IoU below `retry_below`; the best is kept.
    /// CPD finds a local optimum, and a glyph far from its template can fall into a wrong one.
    pub retry: [Option<(CpdParams, CpdParams)>; 2],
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
            // The second try keeps the affine part nearer the identity and the field stiffer.
            // Measured on the first 1000 hanzi of WenQuanYi Micro Hei and AR PL SungtiL GB it
            // raises the IoU mean by 0.004 and 0.005 and the 5th percentile by 0.02 for 10 %
            // more time; as the first try it does worse than the pair together.
            //
            // The third, where the second has not helped either, makes the field more local
            // (β 0.5) to follow a radical drawn unlike the template's (a Songti 阝 or 口).
            // Measured on the first 1500 hanzi against two tries: reconstruction IoU SungtiL
            // 0.9674 → 0.9696 (p5 0.9018 → 0.9095, min 0.7286 → 0.7789), WenQuanYi 0.9832 →
            // 0.9839 (p5 0.9291 → 0.9310), FandolHei 0.9834 → 0.9843 (p5 0.9343 → 0.9372);
            // synthetic (1500) unchanged. β 0.3–0.7 and λ 1–4 do about as well.
            retry: [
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
                Some((
                    affine,
                    CpdParams {
                        beta: 0.5,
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

/// Outline samples with their contour, arc position and outward normal.
struct Samples {
    pts: Vec<Point>,
    normal: Vec<Vec2>,
    contour: Vec<usize>,
    arc: Vec<f64>,
    /// Per contour: first sample index, sample count, length.
    rings: Vec<(usize, usize, f64)>,
}

impl Samples {
    fn new(outline: &Outline) -> Samples {
        let mut s = Samples {
            pts: Vec::new(),
            normal: Vec::new(),
            contour: Vec::new(),
            arc: Vec::new(),
            rings: Vec::new(),
        };
        for (ci, c) in outline.contours.iter().enumerate() {
            let ring = resample_closed(c, SAMPLE_STEP);
            let n = ring.len();
            let start = s.pts.len();
            let mut len = 0.0;
            for i in 0..n {
                let (prev, next) = (ring[(i + n - 1) % n], ring[(i + 1) % n]);
                let d = next - prev;
                let l = d.hypot().max(1e-12);
                s.pts.push(ring[i]);
                s.normal.push(Vec2::new(d.y / l, -d.x / l));
                s.contour.push(ci);
                s.arc.push(len);
                len += (next - ring[i]).hypot();
            }
            s.rings.push((start, n, len));
        }
        s
    }

    /// The samples of contour `c` strictly between arc lengths `a0` and `a1` (`a0 <= a1`,
    /// unwrapped: `a1` may pass the contour's length), with their unwrapped arc lengths.
    fn between(&self, c: usize, a0: f64, a1: f64) -> impl Iterator<Item = (usize, f64)> + '_ {
        let (start, n, len) = self.rings[c];
        let arcs = &self.arc[start..start + n];
        let lap = (a0 / len).floor();
        let first = arcs.partition_point(|&v| v <= a0 - lap * len);
        (first..)
            .map(move |k| {
                let (turns, i) = (k / n, k % n);
                (start + i, arcs[i] + (lap + turns as f64) * len)
            })
            .take_while(move |&(_, a)| a < a1)
            .take(n)
    }

    /// The way from arc length `a0` to `a1` along contour `c` (unwrapped, `a0 <= a1`), with
    /// every detour through samples that `claim` says are not this stroke's cut off by its
    /// chord.
    ///
    /// Where another stroke joins this one, the glyph's outline leaves this stroke's edge,
    /// runs round the other stroke and comes back: walking it would wrap this stroke round the
    /// other one. A stretch not this stroke's counts as a detour only when it is much longer
    /// than its chord (so an edge merely labelled to a neighbour, running about straight, is
    /// kept) and mostly claimed by other strokes ([`DETOUR_CLAIMED`]; samples no carried
    /// stroke fits are as often this stroke's own, where the field carried it poorly).
    ///
    /// Measured on the first 1500 hanzi (bench synthetic; bench decompose): with no cut,
    /// synthetic none / mild / medium / strong correct 98.47 / 97.27 / 94.87 / 81.53 %; cutting
    /// every detour not this stroke's 99.67 / 99.33 / 97.73 / 83.80 % but WenQuanYi's
    /// reconstruction IoU 0.9760 → 0.9696 (strokes no longer wrapped round a neighbour the
    /// registration lost); with the 0.7 claimed share 99.67 / 99.40 / 97.80 / 84.07 %,
    /// WenQuanYi 0.9761, SungtiL 0.9523 → 0.9541.
    fn way(&self, c: usize, a0: f64, a1: f64, claim: &dyn Fn(usize) -> Claim) -> Way {
        let mut pieces = Vec::new();
        // The start of the stretch of outline not yet emitted; where the current run of
        // samples not this stroke's began (the arc of the last own sample before it), with its
        // sample count and how many of those another stroke claims.
        let mut from = a0;
        let mut run: Option<(f64, usize, usize)> = None;
        let close = |pieces: &mut Vec<Piece>,
                     (start, n, other): (f64, usize, usize),
                     end: f64,
                     from: &mut f64| {
            let (p, q) = (self.at(c, start), self.at(c, end));
            let chord = (q - p).hypot();
            if end - start > 2.0 * chord + DETOUR_SLACK && other as f64 >= DETOUR_CLAIMED * n as f64
            {
                if start > *from {
                    pieces.push(Piece::Along(*from, start));
                }
                pieces.push(Piece::Chord(p, q));
                *from = end;
            }
        };
        for (i, a) in self.between(c, a0, a1) {
            let k = claim(i);
            match (&mut run, k) {
                (None, Claim::Own) => {}
                (None, _) => {
                    run = Some(((a - SAMPLE_STEP).max(a0), 1, (k == Claim::Other) as usize))
                }
                (Some(r), Claim::Own) => {
                    close(&mut pieces, *r, a, &mut from);
                    run = None;
                }
                (Some(r), _) => {
                    r.1 += 1;
                    r.2 += (k == Claim::Other) as usize;
                }
            }
        }
        if let Some(r) = run {
            close(&mut pieces, r, a1, &mut from);
        }
        if a1 > from || pieces.is_empty() {
            pieces.push(Piece::Along(from, a1));
        }
        Way {
            contour: c,
            length: pieces.iter().map(|p| p.length()).sum(),
            pieces,
        }
    }

    /// The sample at or just before arc length `a` (wrapped) along contour `c`.
    fn sample_at(&self, c: usize, a: f64) -> usize {
        let (start, n, len) = self.rings[c];
        let a = a.rem_euclid(len);
        let arcs = &self.arc[start..start + n];
        start + arcs.partition_point(|&v| v <= a).clamp(1, n) - 1
    }

    /// The point at arc length `a` (wrapped) along contour `c`.
    fn at(&self, c: usize, a: f64) -> Point {
        let (start, n, len) = self.rings[c];
        let a = a.rem_euclid(len);
        let arcs = &self.arc[start..start + n];
        let i = self.sample_at(c, a) - start;
        let next_arc = if i + 1 < n { arcs[i + 1] } else { len };
        let f = if next_arc > arcs[i] {
            (a - arcs[i]) / (next_arc - arcs[i])
        } else {
            0.0
        };
        self.pts[start + i].lerp(self.pts[start + (i + 1) % n], f)
    }
}

/// How many of stroke `own`'s outline samples lie on `poly`'s boundary (within
/// [`ON_OUTLINE`]): how much of its own part of the glyph's outline a fit of the stroke runs
/// along.
fn along_own(
    poly: &[Point],
    own: u16,
    labels: &[Option<u16>],
    grid: &SampleGrid,
    samples: &Samples,
) -> usize {
    let n = poly.len();
    let mut on = vec![false; samples.pts.len()];
    for k in 0..n {
        let (a, b) = (poly[k], poly[(k + 1) % n]);
        let edge = kurbo::Line::new(a, b);
        let r = (b - a).hypot() / 2.0 + ON_OUTLINE;
        grid.within(a.midpoint(b), r, |i| {
            if !on[i]
                && labels[i] == Some(own)
                && kurbo::ParamCurveNearest::nearest(&edge, samples.pts[i], 1e-9).distance_sq
                    <= ON_OUTLINE * ON_OUTLINE
            {
                on[i] = true;
            }
        });
    }
    on.iter().filter(|&&v| v).count()
}

/// A sample this near a stroke's boundary lies on it (template units).
const ON_OUTLINE: f64 = 1.5;

/// Key points this near a carried median's end (template units) shape the stroke's end cap:
/// see [`register_and_fit`], where a stroke is fitted with and without them.
const CAP_RADIUS: f64 = 20.0;

/// Whether `p` lies in an end cap: within [`CAP_RADIUS`] of one of the median's `ends`.
fn in_cap(p: Point, ends: &[Point]) -> bool {
    ends.iter().any(|e| (p - *e).hypot() < CAP_RADIUS)
}

/// A foreign stretch of outline this much longer than twice its chord is a detour round
/// another stroke (template units).
const DETOUR_SLACK: f64 = 10.0;

/// At least this share of a detour's samples must be claimed by another stroke (the rest by
/// none), so that a stretch of this stroke's own outline that no carried stroke fits is kept.
const DETOUR_CLAIMED: f64 = 0.7;

/// Whose an outline sample is, seen from one stroke.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Claim {
    Own,
    Other,
    Nobody,
}

/// A part of a [`Way`]: a stretch of one contour (unwrapped arc lengths), or a straight chord.
enum Piece {
    Along(f64, f64),
    Chord(Point, Point),
}

impl Piece {
    fn length(&self) -> f64 {
        match self {
            Piece::Along(a, b) => b - a,
            Piece::Chord(p, q) => (*q - *p).hypot(),
        }
    }
}

/// A way along a contour with detours round other strokes cut short ([`Samples::way`]).
struct Way {
    contour: usize,
    pieces: Vec<Piece>,
    length: f64,
}

impl Way {
    /// The point at fraction `f` of the way's length.
    fn at(&self, samples: &Samples, f: f64) -> Point {
        let mut rest = f * self.length;
        for (k, piece) in self.pieces.iter().enumerate() {
            let l = piece.length();
            if rest <= l || k + 1 == self.pieces.len() {
                let u = if l > 0.0 {
                    (rest / l).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                return match piece {
                    Piece::Along(a, b) => samples.at(self.contour, a + (b - a) * u),
                    Piece::Chord(p, q) => p.lerp(*q, u),
                };
            }
            rest -= l;
        }
        samples.at(self.contour, 0.0)
    }
}

/// Outward normals of a counter-clockwise polygon at its vertices.
fn vertex_normals(poly: &[Point]) -> Vec<Vec2> {
    let n = poly.len();
    (0..n)
        .map(|i| {
            let d = poly[(i + 1) % n] - poly[(i + n - 1) % n];
            let l = d.hypot().max(1e-12);
            Vec2::new(d.y / l, -d.x / l)
        })
        .collect()
}

/// One polygon edge as the cutting step measures it: its start, its vector and squared length,
/// and its outward normal (for a counter-clockwise polygon), worked out once per edge rather
/// than at every query that meets it.
#[derive(Clone, Copy)]
struct Edge {
    a: Point,
    ab: Vec2,
    l2: f64,
    normal: Vec2,
    poly: u16,
    index: u32,
}

impl Edge {
    fn new(a: Point, b: Point, poly: u16, index: u32) -> Edge {
        let ab = b - a;
        let l2 = ab.hypot2();
        let l = l2.sqrt().max(1e-12);
        Edge {
            a,
            ab,
            l2,
            normal: Vec2::new(ab.y / l, -ab.x / l),
            poly,
            index,
        }
    }

    /// Squared distance from `p`.
    fn distance2(&self, p: Point) -> f64 {
        let t = if self.l2 > 0.0 {
            ((p - self.a).dot(self.ab) / self.l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (p - (self.a + self.ab * t)).hypot2()
    }
}

/// A uniform grid over the edges of several polygons, for "nearest edge of each polygon
/// within a radius" queries (the cutting step asks this for every outline sample).
struct EdgeGrid {
    origin: Point,
    cell: f64,
    cols: usize,
    rows: usize,
    /// Per cell: the edges whose bounding box meets the cell.
    cells: Vec<Vec<Edge>>,
}

impl EdgeGrid {
    fn new(polys: &[Polygon], cell: f64) -> EdgeGrid {
        let mut bounds = kurbo::Rect::new(
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        );
        for q in polys.iter().flatten() {
            bounds = bounds.union_pt(*q);
        }
        if !(bounds.x0.is_finite() && bounds.x1.is_finite()) {
            return EdgeGrid {
                origin: Point::ZERO,
                cell,
                cols: 0,
                rows: 0,
                cells: Vec::new(),
            };
        }
        let cols = (((bounds.x1 - bounds.x0) / cell).floor() as usize + 1).min(1024);
        let rows = (((bounds.y1 - bounds.y0) / cell).floor() as usize + 1).min(1024);
        let mut grid = EdgeGrid {
            origin: Point::new(bounds.x0, bounds.y0),
            cell,
            cols,
            rows,
            cells: vec![Vec::new(); cols * rows],
        };
        for (s, poly) in polys.iter().enumerate() {
            let n = poly.len();
            for i in 0..n {
                let (a, b) = (poly[i], poly[(i + 1) % n]);
                let edge = Edge::new(a, b, s as u16, i as u32);
                let (cx0, cy0) = grid.cell_of(Point::new(a.x.min(b.x), a.y.min(b.y)));
                let (cx1, cy1) = grid.cell_of(Point::new(a.x.max(b.x), a.y.max(b.y)));
                for cy in cy0..=cy1 {
                    for cx in cx0..=cx1 {
                        grid.cells[cy * cols + cx].push(edge);
                    }
                }
            }
        }
        grid
    }

    fn cell_of(&self, p: Point) -> (usize, usize) {
        (
            cell_index(p.x, self.origin.x, self.cell, self.cols),
            cell_index(p.y, self.origin.y, self.cell, self.rows),
        )
    }

    /// For every polygon, its nearest edge to `p` among those within `radius` (squared
    /// distance, edge index, outward normal), or infinity. Ties go to the lower edge index, so
    /// the answer is the one a full scan of each polygon would give.
    fn nearest_per_stroke(&self, p: Point, radius: f64, out: &mut [(f64, u32, Vec2)]) {
        out.fill((f64::INFINITY, 0, Vec2::ZERO));
        if self.cols == 0 {
            return;
        }
        let lo = Point::new(p.x - radius, p.y - radius);
        let hi = Point::new(p.x + radius, p.y + radius);
        if hi.x < self.origin.x
            || hi.y < self.origin.y
            || lo.x > self.origin.x + self.cols as f64 * self.cell
            || lo.y > self.origin.y + self.rows as f64 * self.cell
        {
            return;
        }
        let (cx0, cy0) = self.cell_of(lo);
        let (cx1, cy1) = self.cell_of(hi);
        for cy in cy0..=cy1 {
            for cx in cx0..=cx1 {
                for e in &self.cells[cy * self.cols + cx] {
                    let d = e.distance2(p);
                    let best = &mut out[e.poly as usize];
                    if d < best.0 || (d == best.0 && e.index < best.1) {
                        *best = (d, e.index, e.normal);
                    }
                }
            }
        }
    }
}

/// The polygon with every vertex that lies outside the glyph moved to the nearest outline sample.
fn clamp_inside(
    poly: &[Point],
    glyph: &Banded,
    grid: &SampleGrid,
    samples: &Samples,
) -> Vec<Point> {
    poly.iter()
        .map(|&p| {
            // Inside, or on the outline already (within a unit): stays. The winding number is
            // the cheaper question and settles most vertices.
            if glyph.winding(p) != 0 {
                return p;
            }
            match grid.nearest(samples, p) {
                Some(q) if (q - p).hypot2() >= 1.0 => q,
                _ => p,
            }
        })
        .collect()
}

/// How far a visible vertex left inside the glyph is pushed out to the outline (template
/// units), and how far from its outward normal (degrees). Measured on the first 1000 hanzi of
/// WenQuanYi Micro Hei: 25 units raise the reconstruction IoU mean from 0.949 to 0.955, 40 to
/// 0.956, 60 to 0.957; the synthetic styles' stroke accuracy is best at 25–40.
const PUSH_DISTANCE: f64 = 40.0;
const PUSH_ANGLE: f64 = 25.0;

/// The polygon with every vertex that the template shows on the boundary, but that lies inside
/// the glyph here, moved outwards onto the outline: to the nearest sample ahead of it (within
/// [`PUSH_ANGLE`] of its outward normal and [`PUSH_DISTANCE`]) that faces the same way. Such vertices are
/// left where a stroke of this font is longer or wider than the template's (an end cap, a
/// corner), and the part of the glyph beyond them would belong to no stroke.
fn push_out(
    poly: &[Point],
    visible: &[bool],
    glyph: &Banded,
    grid: &SampleGrid,
    samples: &Samples,
) -> Vec<Point> {
    let normals = vertex_normals(poly);
    let cos_max = PUSH_ANGLE.to_radians().cos();
    poly.iter()
        .zip(visible)
        .zip(&normals)
        .map(|((&p, &vis), &n)| {
            if !vis {
                return p;
            }
            // Outside, or on the outline already (within two units): stays.
            if glyph.winding(p) == 0 {
                return p;
            }
            if let Some(q) = grid.nearest(samples, p) {
                if (q - p).hypot() <= 2.0 {
                    return p;
                }
            }
            let mut best: Option<(f64, Point)> = None;
            grid.within(p, PUSH_DISTANCE, |i| {
                let q = samples.pts[i];
                let d = q - p;
                let l = d.hypot();
                if l < 1e-9 || l > PUSH_DISTANCE {
                    return;
                }
                if d.dot(n) / l >= cos_max
                    && samples.normal[i].dot(n) >= 0.5
                    && best.is_none_or(|b| l < b.0)
                {
                    best = Some((l, q));
                }
            });
            best.map_or(p, |b| b.1)
        })
        .collect()
}

/// Convex corners of the outline sharper than this (turn, degrees) must belong to a stroke.
const CORNER_TURN: f64 = 35.0;
/// The turn at an outline vertex is measured over this length of contour on either side
/// (template units), so that a slightly rounded corner still counts.
const CORNER_SPAN: f64 = 6.0;
/// How far a stroke vertex may move to take an uncovered corner (template units).
const CORNER_REACH: f64 = 60.0;

/// The sharp corners of the glyph's outline: each corner's point, whether it is convex (the
/// glyph's inside turns less than half round it, as at a stroke's square end) or concave (a
/// counter's corner, where two strokes meet), and a point 2 units off it on its bisector:
/// inside the glyph at a convex corner, outside at a concave one.
fn sharp_corners(outline: &Outline) -> Vec<(Point, bool, Point)> {
    let cos = CORNER_TURN.to_radians().cos();
    let mut corners = Vec::new();
    for c in &outline.contours {
        let n = c.len();
        if n < 3 {
            continue;
        }
        // The turn at each vertex, measured between the points CORNER_SPAN before and after it
        // along the contour: a corner the font rounds slightly is flattened into several small
        // turns, none sharp on its own.
        let along = |i: usize, forward: bool| -> Point {
            let mut len = 0.0;
            let mut k = i;
            for _ in 0..n - 1 {
                let next = if forward {
                    (k + 1) % n
                } else {
                    (k + n - 1) % n
                };
                len += (c[next] - c[k]).hypot();
                k = next;
                if len >= CORNER_SPAN {
                    break;
                }
            }
            c[k]
        };
        // Sharpness (1 − cos of the turn) with the turn's sense, and the directions in and out.
        let turn: Vec<(f64, bool, Vec2, Vec2)> = (0..n)
            .map(|i| {
                let (a, q, b) = (along(i, false), c[i], along(i, true));
                let (d0, d1) = ((q - a).normalize(), (b - q).normalize());
                (1.0 - d0.dot(d1), d0.cross(d1) > 0.0, d0, d1)
            })
            .collect();
        for i in 0..n {
            let (sharp, convex, d0, d1) = turn[i];
            // A neighbour within the span belongs to the same corner: only the sharpest of
            // them counts.
            let (prev, next) = ((i + n - 1) % n, (i + 1) % n);
            let near = |k: usize| (c[k] - c[i]).hypot() < CORNER_SPAN && turn[k].1 == convex;
            let before = if near(prev) { turn[prev].0 } else { 0.0 };
            let after = if near(next) { turn[next].0 } else { 0.0 };
            if sharp <= 1.0 - cos || sharp <= before || sharp < after {
                continue; // not sharp, or not the sharpest point of its corner
            }
            // The bisector of the two sides' inward normals points into the glyph at either
            // kind of corner.
            let inward = Vec2::new(-d0.y - d1.y, d0.x + d1.x).normalize();
            let side = if convex { 2.0 } else { -2.0 };
            corners.push((c[i], convex, c[i] + inward * side));
        }
    }
    corners
}

/// How much better a stroke fits the glyph with its vertex `v` moved to `q`: the area it gains
/// inside the glyph less the area it gains outside, and the area gained outside alone. Moving
/// one vertex changes the stroke by the triangle (prev, q, next) less the triangle (prev, p,
/// next), as signed regions, so no overlay of the whole stroke is needed.
///
/// `rings` is the glyph's outline, or its part within a box that holds both triangles
/// ([`crate::geometry::rings_within`]).
fn vertex_move_gain(poly: &[Point], v: usize, q: Point, rings: &[Polygon]) -> (f64, f64) {
    let n = poly.len();
    let (prev, p, next) = (poly[(v + n - 1) % n], poly[v], poly[(v + 1) % n]);
    let gained = signed_area(&[prev, q, next]) - signed_area(&[prev, p, next]);
    let gained_inside =
        signed_inside(&[prev, q, next], rings) - signed_inside(&[prev, p, next], rings);
    let gained_outside = gained - gained_inside;
    (gained_inside - gained_outside, gained_outside)
}

/// The glyph's outline within the box of the corner `q` and the candidate vertices (stroke,
/// vertex) with their neighbours: every triangle [`vertex_move_gain`] measures for moving one
/// of them onto `q` lies in it, so the measures need no more of the outline.
fn local_outline(
    outline: &Outline,
    strokes: &[Vec<Point>],
    candidates: impl Iterator<Item = (usize, usize)>,
    q: Point,
) -> Vec<Polygon> {
    let mut around = vec![q];
    for (s, v) in candidates {
        let poly = &strokes[s];
        let n = poly.len();
        around.extend([poly[(v + n - 1) % n], poly[v], poly[(v + 1) % n]]);
    }
    let (x0, y0, x1, y1) = crate::geometry::bbox(&around);
    crate::geometry::rings_within(&outline.contours, (x0 - 1.0, y0 - 1.0, x1 + 1.0, y1 + 1.0))
}

/// The glyph's sharp corners are made the strokes' own. A convex corner that no stroke covers
/// is taken by a stroke near it: of the [`CONVEX_CANDIDATES`] stroke vertices nearest to it, the
/// one whose move onto the corner gains most moves there, if its stroke stays simple and covers
/// more of the glyph (and little more outside it). A concave
/// corner that a stroke reaches over is given up by it: the one of its vertices near the
/// corner whose move onto the corner takes most of the stroke back inside the glyph moves
/// there, if the stroke stays simple and loses less inside than it gives up outside.
///
/// A Heiti or Songti stroke ends square, a serif has corners; the template's Kaiti strokes end
/// round. The fit snaps the cap's vertices to the outline near the cap, but the corner itself
/// falls between two of them, and the triangle beyond their chord is left to no stroke. Where
/// two strokes meet at a right angle, the visible side of one ends a little before the corner
/// and its hidden part goes on under the other: the chord between them cuts across the
/// counter's corner.
fn take_corners(strokes: &mut [Vec<Point>], outline: &Outline) {
    let corners = sharp_corners(outline);
    let covers = |poly: &[Point], p: Point| crate::triangulate::winding(&[poly], p) != 0;
    let mut simple: Vec<Option<bool>> = vec![None; strokes.len()];
    // A vertex placed on one corner keeps it.
    let mut placed: Vec<(usize, usize)> = Vec::new();
    for &(q, convex, probe) in &corners {
        if !convex || strokes.iter().any(|s| covers(s, probe)) {
            continue;
        }
        // The nearest vertices of any stroke within reach.
        let mut near: Vec<(f64, usize, usize)> = Vec::new();
        for (s, poly) in strokes.iter().enumerate() {
            for (v, &p) in poly.iter().enumerate() {
                let d = (p - q).hypot();
                if d <= CORNER_REACH && !placed.contains(&(s, v)) {
                    near.push((d, s, v));
                }
            }
        }
        near.sort_by(|a, b| a.0.total_cmp(&b.0));
        near.truncate(CONVEX_CANDIDATES);
        let local = local_outline(outline, strokes, near.iter().map(|&(_, s, v)| (s, v)), q);
        let mut best: Option<(f64, usize, usize)> = None;
        for &(_, s, v) in &near {
            let poly = &strokes[s];
            let (net, outside) = vertex_move_gain(poly, v, q, &local);
            let gained_inside = net + outside;
            if gained_inside <= 0.0
                || outside > GROWN_OUTSIDE * gained_inside
                || best.is_some_and(|b| b.0 >= net)
                || !*simple[s].get_or_insert_with(|| is_simple(poly))
                || !stays_simple(poly, v, q)
            {
                continue;
            }
            best = Some((net, s, v));
        }
        let Some((_, s, v)) = best else { continue };
        strokes[s][v] = q;
        placed.push((s, v));
    }
    for &(q, convex, probe) in &corners {
        if convex {
            continue;
        }
        for s in 0..strokes.len() {
            let poly = &strokes[s];
            let (x0, y0, x1, y1) = crate::geometry::bbox(poly);
            let in_box = (x0..=x1).contains(&probe.x) && (y0..=y1).contains(&probe.y);
            if !in_box || !covers(poly, probe) || !*simple[s].get_or_insert_with(|| is_simple(poly))
            {
                continue;
            }
            // The candidates are the vertices within reach whose move takes some of the
            // stroke's area (as giving up outside area must).
            let n = poly.len();
            let shrinks = |v: usize| {
                let (prev, next) = (poly[(v + n - 1) % n], poly[(v + 1) % n]);
                signed_area(&[prev, q, next]) < signed_area(&[prev, poly[v], next])
            };
            let near: Vec<(f64, usize)> = (0..n)
                .map(|v| ((poly[v] - q).hypot2(), v))
                .filter(|&(d2, v)| {
                    d2 <= CONCAVE_REACH * CONCAVE_REACH && !placed.contains(&(s, v)) && shrinks(v)
                })
                .collect();
            if near.is_empty() {
                continue;
            }
            let local = local_outline(outline, strokes, near.iter().map(|&(_, v)| (s, v)), q);
            let best = near
                .iter()
                .map(|&(_, v)| (vertex_move_gain(poly, v, q, &local), v))
                .filter(|&((net, outside), _)| net > 0.0 && outside < 0.0)
                .max_by(|a, b| a.0 .0.total_cmp(&b.0 .0));
            let Some((_, v)) = best else { continue };
            if stays_simple(poly, v, q) {
                strokes[s][v] = q;
                placed.push((s, v));
            }
        }
    }
}

/// How many vertices nearest an uncovered convex corner are tried on it.
const CONVEX_CANDIDATES: usize = 4;
/// How far a stroke vertex may move to give up a concave corner (template units).
const CONCAVE_REACH: f64 = 90.0;

/// The farthest a stroke vertex moves to fill a gap (template units): a gap wider than this is
/// not a stroke's missing margin but a stroke of its own (or a part no stroke was found for).
/// On the first 1500 hanzi of WenQuanYi Micro Hei, 30 units raise the IoU mean from 0.970 to
/// 0.974, 60 to 0.976, 90 to 0.977; SungtiL gains 0.003 at each. With the concave corners of
/// [`take_corners`] and [`stretch_ends`], 90 against 60: WenQuanYi 0.9891 → 0.9896, FandolHei
/// 0.9886 → 0.9894, SungtiL 0.9805 → 0.9806, KaitiM 0.9950 both; the synthetic styles' share
/// correct stays.
const FILL_REACH: f64 = 90.0;
/// The farthest a stroke end is stretched across a gap (template units).
const STRETCH_REACH: f64 = FILL_REACH;
/// The least fatness (2·area / longest edge²) a template triangle at a moved vertex keeps.
const FILL_MIN_FATNESS: f64 = 0.02;
/// Gaps with less area than this are left (square template units).
const FILL_MIN_AREA: f64 = 4.0;

/// Parts of the glyph that no stroke covers are filled by the strokes that border them: each
/// stroke vertex whose outward normal enters such a gap moves along it across the gap (to the
/// outline, or to the stroke beyond), if the gap's far side is within [`FILL_REACH`], the
/// stroke stays simple and its template triangles at the vertex stay upright; a stroke that
/// would then lie too much outside the glyph is left as it was.
///
/// The gaps are where this font's strokes are wider, longer or differently joined than the
/// template's: a stroke end hidden under a crossing stroke in the template stops short of it
/// here, a square end or a corner beyond the reach of [`take_corners`], a margin along a
/// side the fit left inside the outline.
fn fill_gaps(
    strokes: &mut [Vec<Point>],
    template: &Template,
    outline: &Outline,
    gaps: &Gaps,
) -> bool {
    let mut changed = false;
    for (poly, st) in strokes.iter_mut().zip(&template.strokes) {
        if poly.len() < 3 || !is_simple(poly) {
            continue;
        }
        let mut around: Vec<Vec<[u16; 3]>> = vec![Vec::new(); poly.len()];
        for t in &st.triangles {
            for &k in t {
                if let Some(a) = around.get_mut(k as usize) {
                    a.push(*t);
                }
            }
        }
        let normals = vertex_normals(poly);
        let mut out = poly.clone();
        let mut moved = false;
        for (v, (&p, &nrm)) in poly.iter().zip(&normals).enumerate() {
            let probe = p + nrm;
            let Some(g) = gaps.find(probe) else {
                continue;
            };
            let Some(t) = ray_to_boundary(&gaps.shapes[g], probe, nrm) else {
                continue;
            };
            let q = probe + nrm * t;
            // The template's triangles at the vertex must stay upright and not turn into
            // slivers: the morph's mesh is built on them.
            let upright = |t: &[u16; 3]| {
                let at = |k: u16| if k as usize == v { q } else { out[k as usize] };
                fatness([at(t[0]), at(t[1]), at(t[2])]) >= FILL_MIN_FATNESS
            };
            if t + 1.0 > FILL_REACH || !around[v].iter().all(upright) || !stays_simple(&out, v, q) {
                continue;
            }
            out[v] = q;
            moved = true;
        }
        if moved && fits_grown(&out, outline) {
            *poly = out;
            changed = true;
        }
    }
    changed
}

/// A stroke grown into a gap may be kept: it is counter-clockwise and has no more than
/// [`GROWN_OUTSIDE`] of its area outside the glyph.
fn fits_grown(p: &[Point], outline: &Outline) -> bool {
    signed_area(p) > 0.0 && outside_share(p, &outline.contours) <= GROWN_OUTSIDE
}

/// The parts of a glyph no stroke covers, as [`fill_gaps`] and [`stretch_ends`] read them:
/// those with at least [`FILL_MIN_AREA`], each with its bounding box.
struct Gaps {
    shapes: Vec<Vec<Polygon>>,
    boxes: Vec<(f64, f64, f64, f64)>,
}

impl Gaps {
    fn new(gaps: Vec<Vec<Polygon>>) -> Gaps {
        let shapes: Vec<Vec<Polygon>> = gaps
            .into_iter()
            .filter(|g| crate::geometry::net_area(g) >= FILL_MIN_AREA)
            .collect();
        let boxes = shapes
            .iter()
            .map(|g| crate::geometry::bbox(g.iter().flatten()))
            .collect();
        Gaps { shapes, boxes }
    }

    fn is_empty(&self) -> bool {
        self.shapes.is_empty()
    }

    /// The gap the point lies in.
    fn find(&self, p: Point) -> Option<usize> {
        (0..self.shapes.len()).find(|&g| {
            let (x0, y0, x1, y1) = self.boxes[g];
            (x0..=x1).contains(&p.x)
                && (y0..=y1).contains(&p.y)
                && crate::triangulate::winding(&self.shapes[g], p) != 0
        })
    }
}

/// The strokes' ends that stop short of a gap's far side are moved across it as a whole (see
/// [`stretched`]), if the stroke stays simple, none of its template triangles turns thin (or
/// thinner, if it was), little of it lies outside the glyph and it gains more inside the
/// glyph than outside.
///
/// [`fill_gaps`] cannot fill these: at a square end, the vertices' normals miss the gap (they
/// point off the corners), and a long move of the end's vertices alone folds their triangles.
/// It runs after [`fill_gaps`], on the same gaps.
fn stretch_ends(
    strokes: &mut [Vec<Point>],
    template: &Template,
    outline: &Outline,
    gaps: &Gaps,
) -> bool {
    let no_thinner = |before: &[Point], after: &[Point], t: &[u16; 3]| {
        let (b, a) = (t.map(|k| before[k as usize]), t.map(|k| after[k as usize]));
        fatness(a) >= FILL_MIN_FATNESS || fatness(a) >= fatness(b) - 1e-9
    };
    // The stretched stroke `after` has little outside the glyph, and gains more of the glyph
    // than of its outside, against `before`.
    let closer = |before: &[Point], after: &[Point]| {
        let inside = |p: &[Point]| crate::geometry::overlap_area(p, &outline.contours);
        let a1 = signed_area(after);
        let i1 = inside(after);
        if a1 <= 0.0 || a1 - i1 > GROWN_OUTSIDE * a1 {
            return false;
        }
        let (a0, i0) = (signed_area(before), inside(before));
        i1 - i0 > (a1 - i1) - (a0 - i0)
    };
    let mut changed = false;
    for (poly, st) in strokes.iter_mut().zip(&template.strokes) {
        if poly.len() < 3 || !is_simple(poly) {
            continue;
        }
        // Either end, the one before the widest gap first.
        for _ in 0..2 {
            let Some((i, d)) = end_into_gap(poly, gaps) else {
                break;
            };
            let out = stretched(poly, i, d);
            if !(st.triangles.iter().all(|t| no_thinner(poly, &out, t))
                && is_simple(&out)
                && closer(poly, &out))
            {
                break;
            }
            *poly = out;
            changed = true;
        }
    }
    changed
}

/// The least distance across a gap for which a stroke's end is stretched (template units).
const STRETCH_LEAST: f64 = 8.0;
/// The part of a stretched stroke beside the moved edge that moves with it in full, as a
/// length along the polygon either way (template units): a stroke end's cap.
const STRETCH_CAP: f64 = 20.0;

/// The edge of the stroke `poly` that ends it against a gap, and how the end moves across
/// the gap: along the stroke's axis there, as far as the gap reaches. Of several such edges,
/// the one with the widest gap before it.
fn end_into_gap(poly: &[Point], gaps: &Gaps) -> Option<(usize, Vec2)> {
    let n = poly.len();
    let mut best: Option<(usize, Vec2)> = None;
    for i in 0..n {
        let m = poly[i].midpoint(poly[(i + 1) % n]);
        let Some(base) = end_base(poly, i) else {
            continue;
        };
        let u = (m - base).normalize();
        let probe = m + u;
        let reach = gaps
            .find(probe)
            .and_then(|g| ray_to_boundary(&gaps.shapes[g], probe, u))
            .map(|t| t + 1.0)
            .filter(|&t| (STRETCH_LEAST..=STRETCH_REACH).contains(&t));
        if let Some(t) = reach {
            if best.is_none_or(|(_, d)| t > d.hypot()) {
                best = Some((i, u * t));
            }
        }
    }
    best
}

/// The middle of the two points [`STRETCH_AXIS`] along the polygon `poly` back from its edge
/// `i` (from vertex i, and from vertex i + 1 the other way), if they lie near each other
/// ([`STRETCH_TIP`]): then the edge is at a stroke's end, and from that middle to the edge is
/// the stroke's axis.
fn end_base(poly: &[Point], i: usize) -> Option<Point> {
    let walk = |dir: Walk| {
        let (mut before, mut last) = (0.0, poly[edge_start(poly, i, dir)]);
        for (a, prev, k) in walk_from_edge(poly, i, dir) {
            let step = (poly[k] - poly[prev]).hypot();
            if before + step >= STRETCH_AXIS {
                return poly[prev].lerp(poly[k], (STRETCH_AXIS - before) / step.max(1e-12));
            }
            (before, last) = (a, poly[k]);
        }
        last
    };
    let (a, b) = (walk(Walk::Forward), walk(Walk::Back));
    ((a - b).hypot() < STRETCH_TIP * STRETCH_AXIS).then(|| a.midpoint(b))
}

/// Which way [`walk_from_edge`] goes round a polygon.
#[derive(Clone, Copy)]
enum Walk {
    /// From the edge's second vertex onwards.
    Forward,
    /// From the edge's first vertex backwards.
    Back,
}

/// The vertex a walk from edge `i` starts at.
fn edge_start(poly: &[Point], i: usize, dir: Walk) -> usize {
    match dir {
        Walk::Forward => (i + 1) % poly.len(),
        Walk::Back => i,
    }
}

/// The vertices of `poly` met walking away from its edge `i` one way, at most half round:
/// (length walked to the vertex, the vertex before it, the vertex).
fn walk_from_edge(
    poly: &[Point],
    i: usize,
    dir: Walk,
) -> impl Iterator<Item = (f64, usize, usize)> + '_ {
    let n = poly.len();
    let step = match dir {
        Walk::Forward => 1,
        Walk::Back => n - 1,
    };
    let mut k = edge_start(poly, i, dir);
    let mut a = 0.0;
    (0..n / 2).map(move |_| {
        let prev = k;
        k = (k + step) % n;
        a += (poly[k] - poly[prev]).hypot();
        (a, prev, k)
    })
}

/// Two points [`STRETCH_AXIS`] back from an edge either way lie within this many times that
/// of each other if the edge ends a stroke (across a stroke as wide as that, and far wider
/// apart along a side or round a corner).
const STRETCH_TIP: f64 = 1.2;

/// How far back along a stroke's polygon its axis at an end is read (template units).
const STRETCH_AXIS: f64 = 60.0;

/// The polygon `poly` with its edge `i` (vertices i and i + 1) moved by `d`, and the vertices
/// near it along the polygon moved with it: in full within [`STRETCH_CAP`] of it, then less
/// and less, to not at all at twice |d| farther on. A stroke whose end stops short of the
/// stroke it joins (the template's end hidden under it, this font's shown) reaches it so, its
/// sides sliding along themselves, where moving the end's vertices alone would fold its
/// triangles.
fn stretched(poly: &[Point], i: usize, d: Vec2) -> Vec<Point> {
    let n = poly.len();
    let fade = 2.0 * d.hypot();
    let weight = |a: f64| (1.0 - (a - STRETCH_CAP).max(0.0) / fade).max(0.0);
    let mut out = poly.to_vec();
    out[i] = poly[i] + d;
    out[(i + 1) % n] = poly[(i + 1) % n] + d;
    for dir in [Walk::Forward, Walk::Back] {
        for (a, _, k) in walk_from_edge(poly, i, dir) {
            let w = weight(a);
            if w <= 0.0 {
                break;
            }
            // Either way round reaches this vertex: the nearer way's weight counts.
            let moved = poly[k] + d * w;
            if (out[k] - poly[k]).hypot2() < (d * w).hypot2() {
                out[k] = moved;
            }
        }
    }
    out
}

/// A fitted stroke with more than this share of its area outside the glyph may lie beside the
/// part of the glyph that is its own (the field carried it off, and the fit found nothing of
/// it): [`relocate_lost`] tries to move it. On the first 1000 hanzi, 0.3 raises the SungtiL
/// IoU to 0.9714 (p5 0.9212) against 0.9711 (0.9195) at 0.5; 0.2 and 0.1 add nothing more.
const LOST_OUTSIDE: f64 = 0.3;
/// How far from a lost stroke's centroid the centroid of the part it is moved onto may lie
/// (template units).
const RELOCATE_REACH: f64 = 200.0;
/// The part a lost stroke is moved onto has between 1 / this and this many times its area.
const RELOCATE_AREA: f64 = 10.0;

/// What moves a point onto the glyph's outline: the glyph, and its outline samples in a grid.
/// Made once per glyph: they depend on the outline alone, not on a registration.
struct Snapper {
    glyph: Banded,
    grid: SampleGrid,
    samples: Samples,
}

impl Snapper {
    fn new(outline: &Outline) -> Snapper {
        let samples = Samples::new(outline);
        let grid = SampleGrid::new(&samples, 16.0);
        let rings: Vec<&[Point]> = outline.contours.iter().map(|c| c.as_slice()).collect();
        // Whether a point is inside the glyph is asked for every stroke vertex, several times.
        let glyph = Banded::new(&rings, 8.0);
        Snapper {
            glyph,
            grid,
            samples,
        }
    }
}

/// The linear map (no translation) that carries a region with covariance `from` onto one with
/// covariance `to` ([xx, xy, yy] each, M Σf Mᵀ = Σt): the turn of `from`'s principal axes onto
/// `to`'s (by the smaller of the two turns that do it), with each axis stretched to the other's
/// spread. A spread round within 5 % has no axes of its own and takes the other's. `None` for a
/// degenerate covariance.
fn moment_map(from: [f64; 3], to: [f64; 3]) -> Option<Affine> {
    // Principal spreads (larger first), the larger one's direction, and the anisotropy.
    let axes = |[a, b, c]: [f64; 3]| {
        let (mean, half) = ((a + c) / 2.0, ((a - c) / 2.0).hypot(b));
        let (l1, l2) = (mean + half, mean - half);
        (
            l1,
            l2,
            0.5 * (2.0 * b).atan2(a - c),
            half / mean.max(1e-300),
        )
    };
    let (f1, f2, mut phi_f, round_f) = axes(from);
    let (t1, t2, mut phi_t, round_t) = axes(to);
    if !(f2 > 1e-9 * f1 && t2 > 1e-9 * t1) {
        return None;
    }
    if round_f < 0.05 {
        phi_f = phi_t;
    } else if round_t < 0.05 {
        phi_t = phi_f;
    }
    // The turn from one major axis to the other, within a quarter turn either way (an axis
    // has no direction).
    let mut turn = phi_t - phi_f;
    while turn > std::f64::consts::FRAC_PI_2 {
        turn -= std::f64::consts::PI;
    }
    while turn <= -std::f64::consts::FRAC_PI_2 {
        turn += std::f64::consts::PI;
    }
    // M = R(φf + turn) · diag(√(t1 / f1), √(t2 / f2)) · R(−φf).
    Some(
        Affine::rotate(phi_f + turn)
            * Affine::scale_non_uniform((t1 / f1).sqrt(), (t2 / f2).sqrt())
            * Affine::rotate(-phi_f),
    )
}

/// Strokes with much of their area outside the glyph ([`LOST_OUTSIDE`]) are moved onto a part
/// of the glyph beside them that no stroke covers: the stroke is mapped by [`moment_map`] so
/// that its area's centroid and spread are the part's, then its vertices left outside move onto the
/// outline ([`clamp_inside`]) and those the template shows on the boundary out to it
/// ([`push_out`]). Each candidate part (within [`RELOCATE_REACH`] and [`RELOCATE_AREA`]) is
/// tried; the move that raises the glyph's IoU most is kept, if the stroke stays simple and
/// inside the glyph. Returns the strokes moved.
///
/// Such a stroke is mostly a dot or a short stroke that this font draws in another place or
/// direction than the template (the dot of 亠 upright on its horizontal in Songti, slanting
/// beside it in the template's Kaiti): the field carries it near, but not onto its outline,
/// whose samples then go to the strokes around it. The part the stroke belongs on may be only
/// what those strokes left of it, so the stroke is also tried mapped at its own size, and
/// moved without a change of shape.
///
/// Measured on the first 1000 hanzi (with [`MAX_OUTSIDE`] at 0.18 and the clamped fit already
/// in): reconstruction IoU SungtiL 0.9710 → 0.9714 (p5 0.9190 → 0.9212), WenQuanYi 0.9846 →
/// 0.9849 (0.9389 → 0.9402), FandolHei 0.9845 → 0.9849 (0.9393 → 0.9414), KaitiM the same;
/// 国's dot, which the field leaves 140 units off, 0.93 → 0.99. The synthetic styles' stroke
/// correctness is unchanged (500 characters, strong 91.60 %).
fn relocate_lost(
    strokes: &mut [Vec<Point>],
    template: &Template,
    outline: &Outline,
    before: &crate::geometry::Cover,
    snapper: &Snapper,
) -> Vec<usize> {
    use crate::geometry::Moments;
    // A stroke's part outside the glyph is part of the union's, so a stroke too large for
    // LOST_OUTSIDE of it to fit in the union's outside area is not measured.
    let lost: Vec<usize> = (0..strokes.len())
        .filter(|&s| {
            let area = signed_area(&strokes[s]);
            strokes[s].len() >= 3
                && area > 0.0
                && area * LOST_OUTSIDE < before.outside
                && outside_share(&strokes[s], &outline.contours) > LOST_OUTSIDE
        })
        .collect();
    if lost.is_empty() {
        return Vec::new();
    }
    let parts: Vec<Moments> = before
        .gaps
        .iter()
        .map(|g| Moments::of(g))
        .filter(|m| m.area >= FILL_MIN_AREA)
        .collect();
    let mut iou = before.iou;
    let mut moved = Vec::new();
    for s in lost {
        let from = Moments::of(&[&strokes[s]]);
        let (cf, sf) = (from.centroid(), from.covariance());
        let mut best: Option<(f64, Vec<Point>)> = None;
        for part in &parts {
            let ratio = part.area / from.area;
            let ct = part.centroid();
            if !(1.0 / RELOCATE_AREA..=RELOCATE_AREA).contains(&ratio)
                || (ct - cf).hypot() > RELOCATE_REACH
            {
                continue;
            }
            let Some(m) = moment_map(sf, part.covariance()) else {
                continue;
            };
            // The part may be only what the strokes round it left of the stroke: besides the
            // map onto it, the map at the stroke's own size and the move alone are tried.
            let maps = [m, Affine::scale(ratio.sqrt().recip()) * m, Affine::IDENTITY];
            for m in maps {
                let place = Affine::translate(ct.to_vec2()) * m * Affine::translate(-cf.to_vec2());
                let mapped: Vec<Point> = strokes[s].iter().map(|&p| place * p).collect();
                let clamped =
                    clamp_inside(&mapped, &snapper.glyph, &snapper.grid, &snapper.samples);
                let pushed = push_out(
                    &clamped,
                    &template.strokes[s].visible,
                    &snapper.glyph,
                    &snapper.grid,
                    &snapper.samples,
                );
                let Some(poly) = [pushed, clamped, mapped]
                    .into_iter()
                    .find(|p| fits_glyph(p, &outline.contours))
                else {
                    continue;
                };
                let old = std::mem::replace(&mut strokes[s], poly);
                let v = cover(&outline.contours, strokes, false).iou;
                let poly = std::mem::replace(&mut strokes[s], old);
                if v > best.as_ref().map_or(iou, |b| b.0) {
                    best = Some((v, poly));
                }
            }
        }
        if let Some((v, poly)) = best {
            strokes[s] = poly;
            iou = v;
            moved.push(s);
        }
    }
    moved
}

/// The area of triangle `t` inside the glyph, signed by the triangle's orientation.
fn signed_inside(t: &[Point; 3], contours: &[Polygon]) -> f64 {
    let a = signed_area(t);
    if a.abs() < 1e-9 {
        0.0
    } else if a > 0.0 {
        crate::geometry::triangle_overlap_area(t, contours)
    } else {
        -crate::geometry::triangle_overlap_area(&[t[0], t[2], t[1]], contours)
    }
}

/// The column (or row) of a grid of `n` cells of size `cell` from `origin` that holds `v`,
/// clamped to the grid: ⌊(v − origin) / cell⌋ limited to 0..n. The cast truncates and takes
/// negatives to 0, which is the floor clamped at 0, without a call to libm (the baseline x86-64
/// target has no rounding instruction, so `floor` is a call).
fn cell_index(v: f64, origin: f64, cell: f64, n: usize) -> usize {
    (((v - origin) / cell) as usize).min(n - 1)
}

/// ⌊v⌋ as an integer (saturating), as `v.floor() as i64` gives it, without a call to libm.
fn floor_i64(v: f64) -> i64 {
    let t = v as i64;
    t.saturating_sub((v < t as f64) as i64)
}

/// A uniform grid over the outline samples for nearest-sample queries.
struct SampleGrid {
    origin: Point,
    cell: f64,
    cols: usize,
    rows: usize,
    cells: Vec<Vec<u32>>,
}

impl SampleGrid {
    fn new(samples: &Samples, cell: f64) -> SampleGrid {
        let (x0, y0, x1, y1) = crate::geometry::bbox(&samples.pts);
        if !x0.is_finite() {
            return SampleGrid {
                origin: Point::ZERO,
                cell,
                cols: 0,
                rows: 0,
                cells: Vec::new(),
            };
        }
        let cols = (((x1 - x0) / cell).floor() as usize + 1).min(4096);
        let rows = (((y1 - y0) / cell).floor() as usize + 1).min(4096);
        let mut cells = vec![Vec::new(); cols * rows];
        for (i, p) in samples.pts.iter().enumerate() {
            let (cx, cy) = (
                cell_index(p.x, x0, cell, cols),
                cell_index(p.y, y0, cell, rows),
            );
            cells[cy * cols + cx].push(i as u32);
        }
        SampleGrid {
            origin: Point::new(x0, y0),
            cell,
            cols,
            rows,
            cells,
        }
    }

    /// Calls `f` with every sample in the cells within `r` of `p` (a superset of the samples
    /// within `r`).
    fn within(&self, p: Point, r: f64, mut f: impl FnMut(usize)) {
        if self.cols == 0 {
            return;
        }
        let (o, c) = (self.origin, self.cell);
        let (cx0, cx1) = (
            cell_index(p.x - r, o.x, c, self.cols),
            cell_index(p.x + r, o.x, c, self.cols),
        );
        let (cy0, cy1) = (
            cell_index(p.y - r, o.y, c, self.rows),
            cell_index(p.y + r, o.y, c, self.rows),
        );
        for cy in cy0..=cy1 {
            for cx in cx0..=cx1 {
                for &i in &self.cells[cy * self.cols + cx] {
                    f(i as usize);
                }
            }
        }
    }

    /// The nearest sample to `p`: rings of cells outwards until one more ring cannot improve it.
    fn nearest(&self, samples: &Samples, p: Point) -> Option<Point> {
        if self.cols == 0 {
            return None;
        }
        let cx = floor_i64((p.x - self.origin.x) / self.cell);
        let cy = floor_i64((p.y - self.origin.y) / self.cell);
        // How far `p` is from the nearest side of its own cell: every sample outside the
        // rings read so far, up to ring r, is at least r·cell + this far.
        let inset = {
            let (x0, y0) = (
                self.origin.x + cx as f64 * self.cell,
                self.origin.y + cy as f64 * self.cell,
            );
            let (dx, dy) = (p.x - x0, p.y - y0);
            dx.min(self.cell - dx).min(dy).min(self.cell - dy).max(0.0)
        };
        let mut best: Option<(f64, Point)> = None;
        for r in 0..(self.cols.max(self.rows) as i64 + 2) {
            for gy in cy - r..=cy + r {
                for gx in cx - r..=cx + r {
                    if (gx - cx).abs() != r && (gy - cy).abs() != r {
                        continue;
                    }
                    if gx < 0 || gy < 0 || gx >= self.cols as i64 || gy >= self.rows as i64 {
                        continue;
                    }
                    for &i in &self.cells[gy as usize * self.cols + gx as usize] {
                        let q = samples.pts[i as usize];
                        let d = (q - p).hypot2();
                        if best.is_none_or(|(b, _)| d < b) {
                            best = Some((d, q));
                        }
                    }
                }
            }
            if let Some((d, _)) = best {
                if d.sqrt() <= r as f64 * self.cell + inset {
                    break;
                }
            }
        }
        best.map(|b| b.1)
    }
}

/// Maximal runs of consecutive visible vertices of a polygon, in order (cyclic). A polygon that
/// is visible all round is one run that starts at vertex 0 and is marked closed.
fn visible_runs(visible: &[bool]) -> Vec<(Vec<usize>, bool)> {
    let n = visible.len();
    if visible.iter().all(|&v| v) {
        return vec![((0..n).collect(), true)];
    }
    let Some(start) = (0..n).find(|&i| !visible[i]) else {
        return Vec::new();
    };
    let mut runs = Vec::new();
    let mut cur = Vec::new();
    for k in 1..=n {
        let i = (start + k) % n;
        if visible[i] {
            cur.push(i);
        } else if !cur.is_empty() {
            runs.push((std::mem::take(&mut cur), false));
        }
    }
    if !cur.is_empty() {
        runs.push((cur, false));
    }
    runs
}

/// Moves each hidden run of a fitted polygon by the displacements (fitted − carried) of the
/// visible points at its two ends, blended linearly along the run, so that the hidden part of a
/// stroke stays attached to its visible parts.
///
/// Where the stroke is wider than the carried template at the run's ends, each end's move is
/// split into its part across the stroke (the growth, up to [`WIDTH_CHANGE`]) and the rest; a
/// hidden point takes the blended growth along its own normal, so that a hidden end grows with
/// the stroke round its cap instead of keeping the template's width there. Where that would
/// put a point outside the glyph (by more than [`INSIDE_SLACK`]: a thick stroke's end under a
/// thin one), the point takes half the growth, failing that the plain blend of the two moves.
/// A thinner stroke's hidden end keeps the plain blend: shrinking it too folded meshes.
///
/// Measured on the first 1500 hanzi, against the plain blend (WenQuanYi 0.9761, SungtiL
/// 0.9541; synthetic none / mild / medium / strong 99.67 / 99.40 / 97.80 / 84.07 %): growing
/// and shrinking by up to 20 units 0.9763, 0.9532, 99.60 / 99.20 / 98.20 / 86.40 %; growing
/// only, up to 30 (with the retried anchor groups of [`fit_run`]) 0.9775, 0.9556,
/// 99.60 / 99.27 / 98.07 / 87.27 %. On the 76 SungtiL → FandolHei glyphs that folded with
/// shrinking allowed, 53 still fold with growth alone, 42 with the plain blend.
fn follow_hidden(
    carried: &[Point],
    normals: &[Vec2],
    fitted: &[Point],
    visible: &[bool],
    inside: &dyn Fn(Point) -> bool,
) -> Vec<Point> {
    let n = carried.len();
    let mut out = fitted.to_vec();
    if visible.iter().all(|&v| v) || !visible.iter().any(|&v| v) {
        return out;
    }
    let mut i = 0;
    while i < n {
        if visible[i] || !visible[(i + n - 1) % n] {
            i += 1;
            continue;
        }
        // A hidden run starts at i, after the visible vertex a.
        let a = (i + n - 1) % n;
        let mut len = 0;
        while !visible[(i + len) % n] {
            len += 1;
        }
        let b = (i + len) % n;
        let (da, db) = (fitted[a] - carried[a], fitted[b] - carried[b]);
        let across = |d: Vec2, nrm: Vec2| d.dot(nrm).clamp(0.0, WIDTH_CHANGE);
        let (wa, wb) = (across(da, normals[a]), across(db, normals[b]));
        let (ta, tb) = (da - normals[a] * wa, db - normals[b] * wb);
        for k in 0..len {
            let u = (k + 1) as f64 / (len + 1) as f64;
            let v = (i + k) % n;
            let along = carried[v] + ta * (1.0 - u) + tb * u;
            if wa == 0.0 && wb == 0.0 {
                // No growth at either end: the plain blend, with no point to test.
                out[v] = along;
                continue;
            }
            let grown = normals[v] * (wa * (1.0 - u) + wb * u);
            let plain = normals[a] * (wa * (1.0 - u)) + normals[b] * (wb * u);
            out[v] = [1.0, 0.5]
                .iter()
                .map(|&f| along + grown * f + plain * (1.0 - f))
                .find(|&p| inside(p - normals[v] * INSIDE_SLACK))
                .unwrap_or(along + plain);
        }
        i += len.max(1);
    }
    out
}

/// The most a hidden point moves across its stroke with the stroke's change of width
/// (template units; see [`follow_hidden`]).
const WIDTH_CHANGE: f64 = 30.0;

/// A grown hidden point may lie this far outside the glyph (template units): the glyph's
/// outline passes through the visible ends it grows from, so the first points of a hidden run
/// sit on it.
const INSIDE_SLACK: f64 = 5.0;

/// Indices (into `v`) of a longest strictly increasing subsequence.
fn longest_increasing(v: &[f64]) -> Vec<usize> {
    let n = v.len();
    let mut len = vec![1usize; n];
    let mut prev = vec![usize::MAX; n];
    for i in 0..n {
        for j in 0..i {
            if v[j] < v[i] && len[j] + 1 > len[i] {
                len[i] = len[j] + 1;
                prev[i] = j;
            }
        }
    }
    let Some(mut i) = (0..n).max_by_key(|&i| (len[i], usize::MAX - i)) else {
        return Vec::new();
    };
    let mut out = vec![i];
    while prev[i] != usize::MAX {
        i = prev[i];
        out.push(i);
    }
    out.reverse();
    out
}

/// Anchors of a visible run kept on one contour: the contour, the arc length the positions are
/// measured from, and the kept anchors (position in the run, arc from `base`), in order.
struct Group {
    contour: usize,
    base: f64,
    /// Never empty.
    keep: Vec<(usize, f64)>,
}

impl Group {
    fn first(&self) -> (usize, f64) {
        self.keep[0]
    }

    fn last(&self) -> (usize, f64) {
        self.keep[self.keep.len() - 1]
    }
}

/// Fits one visible run of a carried stroke polygon onto the real outline. Its anchors (run
/// ends and key points) are snapped; consecutive anchors on one contour form a group, and in
/// each group the anchors in order along the contour are kept and the points between them are
/// spaced evenly along the outline (cutting across where the outline runs round a stroke that
/// joins this one, [`Samples::way`]). A run can pass from one contour to another where the
/// glyph's strokes join differently from the template's (an edge running past a counter, then
/// along the outside): the points between two groups go straight from one to the other. Points
/// before the first and after the last group (the run's tails) continue along their contour;
/// with `stop_tails`, only until the outline becomes another stroke's, and from there keep the
/// carried shape. Returns whether a tail was stopped.
///
/// Key points within [`CAP_RADIUS`] of a point of `free_caps` (the carried median's ends, or
/// none) are not anchors: the end cap there is spaced along the outline between the anchors
/// beside it, wherever this font's stroke ends.
///
/// A run visible all round in the template is read from its join, where the glyph joins the
/// stroke to another; two groups that a stray snap broke apart join again. Measured on the
/// first 1500 hanzi, against neither: synthetic none / mild / medium / strong 99.60 / 99.27 /
/// 98.07 / 87.27 % correct → 99.67 / 99.33 / 98.07 / 87.73 %, reconstruction IoU WenQuanYi
/// 0.9775 → 0.9780, SungtiL 0.9556 → 0.9569. Breaking groups wherever the outline between two
/// anchors runs much longer than the carried run lowered all of them (strong 85.07 %,
/// WenQuanYi 0.9733): mostly the stroke is longer there than the field carried it.
#[allow(clippy::too_many_arguments)] // the stroke's carried data and the glyph's outline, apart
fn fit_run(
    run: &(Vec<usize>, bool),
    carried: &[Point],
    normals: &[Vec2],
    key_points: &[u16],
    free_caps: &[Point],
    samples: &Samples,
    snap: &dyn Fn(Point, Vec2) -> Option<usize>,
    claim: &dyn Fn(usize) -> Claim,
    glyph: &Banded,
    stop_tails: bool,
    out: &mut [Point],
) -> bool {
    let (idx, closed) = run;
    let m = idx.len();
    let is_key = |v: usize| key_points.binary_search(&(v as u16)).is_ok();
    let mut anchors: Vec<(usize, usize)> = Vec::new(); // (position in run, sample)
    for (k, &v) in idx.iter().enumerate() {
        let end = !closed && (k == 0 || k + 1 == m);
        if (is_key(v) && !in_cap(carried[v], free_caps)) || end {
            if let Some(sm) = snap(carried[v], normals[v]) {
                anchors.push((k, sm));
            }
        }
    }
    let step = |v: usize, w: usize| (carried[w] - carried[v]).hypot();
    // The carried length of `steps` edges of the run read in order `idx`, from position `from`
    // (cyclic).
    let along_run = |idx: &[usize], from: usize, steps: usize| -> f64 {
        (from..from + steps)
            .map(|k| step(idx[k % m], idx[(k + 1) % m]))
            .sum()
    };
    // A stroke visible all round in the template may, in this glyph, join another stroke: its
    // outline is then a stretch of a larger contour, and its anchors run along that stretch
    // from wherever it starts. The closed run is read from the anchor after the one gap the
    // outline cannot close at about the carried length (the join).
    let rotated: Vec<usize>;
    let idx: &[usize] = if *closed && anchors.len() >= 2 {
        let n = anchors.len();
        let gap = |i: usize| {
            let (a, b) = (anchors[i], anchors[(i + 1) % n]);
            let c = samples.contour[a.1];
            if c != samples.contour[b.1] {
                return f64::INFINITY;
            }
            let len = samples.rings[c].2;
            let along = (samples.arc[b.1] - samples.arc[a.1]).rem_euclid(len);
            if len - along <= GAP_SLACK {
                return 0.0;
            }
            along / along_run(idx, a.0, (b.0 + m - a.0) % m).max(1e-9)
        };
        let (i, worst) = (0..n)
            .map(|i| (i, gap(i)))
            .max_by(|x, y| x.1.total_cmp(&y.1))
            .expect("two anchors");
        let start = anchors[(i + 1) % n].0;
        if worst > MAX_STRETCH && start > 0 {
            rotated = (0..m).map(|k| idx[(start + k) % m]).collect();
            for a in &mut anchors {
                a.0 = (a.0 + m - start) % m;
            }
            anchors.sort_by_key(|a| a.0);
            &rotated
        } else {
            idx
        }
    } else {
        idx
    };
    let carried_len = |a: usize, b: usize| along_run(idx, a, b - a);
    // Groups: runs of consecutive anchors on one contour.
    let mut groups: Vec<&[(usize, usize)]> = Vec::new();
    let mut from = 0;
    for i in 1..=anchors.len() {
        if i == anchors.len() || samples.contour[anchors[i].1] != samples.contour[anchors[from].1] {
            groups.push(&anchors[from..i]);
            from = i;
        }
    }
    let mut fitted: Vec<Group> = Vec::new();
    for group in groups {
        let contour = samples.contour[group[0].1];
        let len = samples.rings[contour].2;
        // The anchors kept are the longest run in order along the contour, measured from the
        // first. If that is implausible, the run's first end snapped past a junction (onto the
        // joining stroke's outline) may be what spoils it: the group is tried again without it.
        //
        // Measured on the first 1500 hanzi: never retried, WenQuanYi 0.9763, SungtiL 0.9530,
        // synthetic mild / medium / strong 99.20 / 98.20 / 86.73 %; retried without the first
        // end 0.9772, 0.9544, 99.00 / 97.93 / 86.53 %; also without the last end 0.9775,
        // 0.9550, 98.67 / 97.67 / 85.87 %; from any anchor, keeping at least 70 % of the
        // group, 0.9776, 0.9548, 98.73 / 97.60 / 85.53 %.
        let tries = if !*closed && group[0].0 == 0 && group.len() > 1 {
            2
        } else {
            1
        };
        let best = (0..tries).find_map(|from| {
            let part = &group[from..];
            let base = samples.arc[part[0].1];
            let unwrapped: Vec<f64> = part
                .iter()
                .map(|a| (samples.arc[a.1] - base).rem_euclid(len))
                .collect();
            let keep: Vec<(usize, f64)> = longest_increasing(&unwrapped)
                .into_iter()
                .map(|i| (part[i].0, unwrapped[i]))
                .collect();
            // Plausibility: the outline between the first and last kept anchors should be
            // about as long as the carried run between them.
            let (f, l) = (keep[0], keep[keep.len() - 1]);
            let ratio = (l.1 - f.1) / carried_len(f.0, l.0).max(1e-9);
            (l.0 == f.0 || (1.0 / MAX_STRETCH..=MAX_STRETCH).contains(&ratio)).then_some(Group {
                contour,
                base,
                keep,
            })
        });
        fitted.extend(best);
    }
    // A lone anchor on a contour between others is more likely a stray snap than a passage.
    if fitted.len() > 1 {
        fitted.retain(|g| g.keep.len() >= 2);
    }
    // Two groups on one contour that a stray snap between them broke apart join again where
    // the outline from the one on to the other is about as long as the carried run between.
    let mut i = 0;
    while i + 1 < fitted.len() {
        let (a, b) = (&fitted[i], &fitted[i + 1]);
        let ((ka, ua), (kb, ub)) = (a.last(), b.first());
        let on = (b.base + ub - a.base - ua).rem_euclid(samples.rings[a.contour].2);
        if a.contour == b.contour && on <= MAX_STRETCH * carried_len(ka, kb) + GAP_SLACK {
            let b = fitted.remove(i + 1);
            let shift = ua + on - ub;
            fitted[i]
                .keep
                .extend(b.keep.iter().map(|&(k, u)| (k, u + shift)));
        } else {
            i += 1;
        }
    }
    // A passage between contours runs inside the glyph (under a joining stroke); one that
    // would cut across a counter or outside means a group snapped where it should not: the
    // smaller of the two goes.
    let end_point = |g: &Group, last: bool| {
        let a = if last { g.last().1 } else { g.first().1 };
        samples.at(g.contour, g.base + a)
    };
    let inside = |a: Point, b: Point| {
        [0.25, 0.5, 0.75]
            .iter()
            .filter(|&&f| glyph.winding(a.lerp(b, f)) == 0)
            .count()
            < 2
    };
    loop {
        let n = fitted.len();
        let pairs = if *closed && n >= 2 {
            n
        } else {
            n.saturating_sub(1)
        };
        let Some(i) = (0..pairs).find(|&i| {
            !inside(
                end_point(&fitted[i], true),
                end_point(&fitted[(i + 1) % n], false),
            )
        }) else {
            break;
        };
        let j = (i + 1) % n;
        let drop = if fitted[i].keep.len() < fitted[j].keep.len() {
            i
        } else {
            j
        };
        fitted.remove(drop);
    }
    if fitted.is_empty() {
        return false;
    }
    for Group {
        contour,
        base,
        keep,
    } in &fitted
    {
        for w in keep.windows(2) {
            let ((ka, aa), (kb, ab)) = (w[0], w[1]);
            let steps = kb - ka;
            let way = samples.way(*contour, base + aa, base + ab, claim);
            for j in 0..=steps {
                out[idx[ka + j]] = way.at(samples, j as f64 / steps as f64);
            }
        }
        if let [(k, a)] = keep[..] {
            out[idx[k]] = samples.at(*contour, base + a);
        }
    }
    // Between groups: straight from one to the next, spaced as carried.
    let bridge = |ka: usize, kb: usize, out: &mut [Point]| {
        let steps = (kb + m - ka) % m;
        let (pa, pb) = (out[idx[ka]], out[idx[kb]]);
        let lens: Vec<f64> = (0..steps)
            .map(|j| (carried[idx[(ka + j + 1) % m]] - carried[idx[(ka + j) % m]]).hypot())
            .collect();
        let total = lens.iter().sum::<f64>().max(1e-9);
        let mut acc = 0.0;
        for j in 1..steps {
            acc += lens[j - 1];
            out[idx[(ka + j) % m]] = pa.lerp(pb, acc / total);
        }
    };
    for w in fitted.windows(2) {
        bridge(w[0].last().0, w[1].first().0, out);
    }
    let (first, last) = (&fitted[0], &fitted[fitted.len() - 1]);
    let ((kf, af), (kl, al)) = (first.first(), last.last());
    if *closed && (fitted.len() >= 2 || first.keep.len() >= 2) {
        // A closed run on one contour spans from its last kept anchor round to its first,
        // unless the outline there runs far longer than the carried stroke: then the way
        // round is another stroke's outline (the glyph joins them there), and, as between
        // groups, the points go straight across.
        let steps = m - kl + kf;
        if fitted.len() == 1 {
            let len = samples.rings[first.contour].2;
            let way = samples.way(first.contour, first.base + al, first.base + af + len, claim);
            if way.length <= MAX_STRETCH * along_run(idx, kl, steps).max(1e-9) {
                for j in 1..steps {
                    out[idx[(kl + j) % m]] = way.at(samples, j as f64 / steps as f64);
                }
                return false;
            }
        }
        bridge(kl, kf, out);
        return false;
    }
    // Points before the first and after the last kept anchor continue along the contour with
    // the carried spacing (monotone, so never onto one another). With `stop_tails`, a tail
    // stops following the outline where the outline becomes another stroke's (there it turns
    // off along the stroke this one joins): from there on its points keep the carried shape,
    // moved as the last point placed on the outline.
    let mut tail =
        |ks: &mut dyn Iterator<Item = (usize, usize)>, g: &Group, mut a: f64, dir: f64| {
            let mut shift = None;
            for (k, prev) in ks {
                a += dir * step(idx[prev], idx[k]);
                let at = g.base + a;
                if stop_tails
                    && shift.is_none()
                    && claim(samples.sample_at(g.contour, at)) == Claim::Other
                {
                    shift = Some(out[idx[prev]] - carried[idx[prev]]);
                }
                out[idx[k]] = match shift {
                    Some(d) => carried[idx[k]] + d,
                    None => samples.at(g.contour, at),
                };
            }
            shift.is_some()
        };
    let after = tail(&mut (kl + 1..m).map(|k| (k, k - 1)), last, al, 1.0);
    let before = tail(&mut (0..kf).rev().map(|k| (k, k + 1)), first, af, -1.0);
    after || before
}

/// The most the outline between two anchors may be longer (or, inverted, shorter) than the
/// carried stroke between them before the anchors are taken for a bad snap.
const MAX_STRETCH: f64 = 2.5;

/// Outline allowed between two anchors beyond [`MAX_STRETCH`] times the carried run, and the
/// most one anchor may step back from the one before it without the step counting as a gap
/// (template units): anchors snapped a few units apart are about one place.
const GAP_SLACK: f64 = 30.0;

/// The nearest point to `p` on the polyline `line` (at least one point).
fn nearest_on_polyline(line: &[Point], p: Point) -> Point {
    if line.len() < 2 {
        return line[0];
    }
    let mut best = (f64::INFINITY, line[0]);
    for w in line.windows(2) {
        let ab = w[1] - w[0];
        let l2 = ab.hypot2();
        let t = if l2 > 0.0 {
            ((p - w[0]).dot(ab) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let q = w[0].lerp(w[1], t);
        let d = (p - q).hypot2();
        if d < best.0 {
            best = (d, q);
        }
    }
    best.1
}

/// Distance from `o` along the unit direction `u` to the first crossing of `rings`.
fn ray_to_boundary(rings: &[Polygon], o: Point, u: Vec2) -> Option<f64> {
    let mut best: Option<f64> = None;
    for ring in rings {
        let n = ring.len();
        for i in 0..n {
            let (a, b) = (ring[i], ring[(i + 1) % n]);
            let e = b - a;
            let den = u.cross(e);
            if den.abs() < 1e-12 {
                continue;
            }
            let ao = a - o;
            let t = ao.cross(e) / den;
            let s = ao.cross(u) / den;
            if t > 1e-9 && (0.0..=1.0).contains(&s) && best.is_none_or(|b| t < b) {
                best = Some(t);
            }
        }
    }
    best
}

/// A stroke rebuilt as its registered median swept with the glyph's own width (for strokes
/// whose outline could not be fitted). Each vertex of the carried stroke keeps its direction
/// from the nearest point of the carried median; its distance becomes the distance along that
/// ray to the glyph's boundary where the template shows the vertex on the boundary and the ray
/// meets it plausibly near (the glyph's strokes may merge where the template's do not), and
/// otherwise the carried distance scaled by the stroke's typical ratio of the two.
fn sweep(
    carried: &[Point],
    median: &[Point],
    visible: &[bool],
    outline: &Outline,
    glyph: &Banded,
) -> Option<Vec<Point>> {
    if median.is_empty() {
        return None;
    }
    let rays: Vec<(Point, Vec2, f64, Option<f64>)> = carried
        .iter()
        .zip(visible)
        .map(|(&p, &vis)| {
            let m = nearest_on_polyline(median, p);
            let d = (p - m).hypot();
            if d < 1e-6 {
                return (m, Vec2::ZERO, 0.0, None);
            }
            let u = (p - m) / d;
            let hit = if vis && glyph.winding(m) != 0 {
                ray_to_boundary(&outline.contours, m, u)
            } else {
                None
            };
            (m, u, d, hit)
        })
        .collect();
    let mut ratios: Vec<f64> = rays
        .iter()
        .filter(|r| r.2 > 3.0)
        .filter_map(|r| r.3.map(|h| h / r.2))
        .collect();
    if ratios.is_empty() {
        return None;
    }
    ratios.sort_by(|a, b| a.total_cmp(b));
    let q = ratios[ratios.len() / 2].clamp(0.4, 3.0);
    Some(
        rays.iter()
            .map(|&(m, u, d, hit)| {
                let r = match hit {
                    Some(h) if h <= 1.6 * q * d + 4.0 => h,
                    _ => q * d,
                };
                m + u * r
            })
            .collect(),
    )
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
    let mut best = register(&params.affine, &params.nonrigid);
    for (affine, nonrigid) in params.retry.iter().flatten() {
        if best.retry_iou >= params.retry_below {
            break;
        }
        let other = register(affine, nonrigid);
        let spent = [best.timings, other.timings];
        if other.iou > best.iou {
            best = other;
        }
        for (k, t) in best.timings.iter_mut().enumerate() {
            *t = spent[0][k] + spent[1][k];
        }
    }
    best.timings[0] = skeleton_time;
    best.timings[3] += setup_time;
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
    let mut nearest = vec![(f64::INFINITY, 0u32, Vec2::ZERO); carried.len()];
    let mut label = |p: Point, nrm: Vec2, radius: f64| -> Option<(f64, u16)> {
        edges.nearest_per_stroke(p, radius, &mut nearest);
        let mut best: Option<(f64, u16)> = None;
        for (s, &(d2, _, n2)) in nearest.iter().enumerate() {
            // A stroke with no edge within the radius has a zero normal: it fails here,
            // before its distance is taken.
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
        let snapped: std::cell::RefCell<Vec<(Point, Vec2, Option<usize>)>> = Default::default();
        let snap = |p: Point, nrm: Vec2| -> Option<usize> {
            if let Some(&(_, _, i)) = snapped.borrow().iter().find(|e| e.0 == p && e.1 == nrm) {
                return i;
            }
            let mut best: Option<(f64, usize)> = None;
            for &i in &by_stroke[s] {
                let d2 = (samples.pts[i] - p).hypot2();
                let agree = samples.normal[i].dot(nrm);
                if d2 > SNAP_DISTANCE * SNAP_DISTANCE || agree < 0.3 {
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
        let verdicts: std::cell::RefCell<Vec<(Vec<Point>, bool)>> = Default::default();
        let ok = |p: &[Point]| {
            if let Some((_, v)) = verdicts.borrow().iter().find(|(q, _)| q == p) {
                return *v;
            }
            let v = fits_glyph(p, &outline.contours);
            let mut cache = verdicts.borrow_mut();
            if cache.len() >= 8 {
                cache.remove(0);
            }
            cache.push((p.to_vec(), v));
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
            let mut out = match first.or_else(|| {
                walked_runs
                    .is_some()
                    .then(|| settle(combine(None, fitted_runs)))
                    .flatten()
            }) {
                Some(p) => p,
                None => {
                    reverted = true;
                    match (0..runs.len()).find_map(|r| settle(combine(Some(r), fitted_runs))) {
                        Some(p) => p,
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
                            settle(o.clone()).unwrap_or(o)
                        }
                    }
                }
            };
            let stand_in = || stand_in.get_or_init(make_stand_in).clone();
            if !is_simple(&out) || signed_area(&out) <= 0.0 {
                out = stand_in();
            } else if out == *c || !ok(&out) {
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
    let mut before = cover(&outline.contours, &strokes, true);
    let moved = relocate_lost(&mut strokes, template, outline, &before, snapper);
    if !moved.is_empty() {
        before = cover(&outline.contours, &strokes, true);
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
        fidelity = cover(&outline.contours, &strokes, false).iou;
    }
    let retry_iou = fidelity;
    if !gaps.is_empty() && stretch_ends(&mut strokes, template, outline, &gaps) {
        fidelity = cover(&outline.contours, &strokes, false).iou;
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
        Outline {
            contours: crate::geometry::union(parts),
        }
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
        let rings: Vec<&[Point]> = glyph.contours.iter().map(|c| c.as_slice()).collect();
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
        cover(&glyph.contours, strokes, true).gaps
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
            &vec![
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
        let before = cover(&glyph.contours, &strokes, true);
        let moved = relocate_lost(&mut strokes, &template, &glyph, &before, &snapper);
        assert_eq!(moved, vec![1]);
        assert_eq!(strokes[0], bar, "the bar lies inside the glyph");
        assert_eq!(strokes[1].len(), off.len());
        assert!(is_simple(&strokes[1]) && signed_area(&strokes[1]) > 0.0);
        let after = iou(&strokes, &glyph.contours);
        assert!(
            before.iou < 0.85 && after > 0.97,
            "IoU {} -> {after}",
            before.iou
        );

        // Nothing uncovered within reach: the stroke stays where it is.
        let far: Polygon = off.iter().map(|p| *p + Vec2::new(400.0, 0.0)).collect();
        let mut strokes = vec![bar.clone(), dot.clone(), far.clone()];
        let template = template_of(&[bar.clone(), dot.clone(), far.clone()]);
        let before = cover(&glyph.contours, &strokes, true);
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
        let before = iou(&strokes, &glyph.contours);
        let gaps = Gaps::new(gaps_of(&glyph, &strokes));
        assert!(fill_gaps(&mut strokes, &template, &glyph, &gaps));
        let after = iou(&strokes, &glyph.contours);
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
        let before = iou(&strokes, &glyph.contours);
        let gaps = Gaps::new(gaps_of(&glyph, &strokes));
        assert!(!fill_gaps(&mut strokes, &template, &glyph, &gaps));
        assert!(stretch_ends(&mut strokes, &template, &glyph, &gaps));
        let after = iou(&strokes, &glyph.contours);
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
        let outside = |s: &[Polygon]| cover(&glyph.contours, s, false).outside;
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
        assert_eq!(glyph.contours.len(), 1);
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
            iou(&[pinned.clone()], &glyph.contours),
            iou(&[freed.clone()], &glyph.contours),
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
        let glyph = Outline {
            contours: vec![square(0.0, 0.0, 100.0, 100.0)],
        };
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
        let v = iou(&strokes, &glyph.contours);
        assert!(v > 0.999, "every corner taken: IoU {v}");
        assert!(iou(&[cut], &glyph.contours) < 0.99);

        // A stroke far from the corner it does not cover leaves it.
        let glyph = Outline {
            contours: vec![square(0.0, 0.0, 400.0, 100.0)],
        };
        let short = square(0.0, 0.0, 200.0, 100.0);
        let mut strokes = vec![short.clone()];
        take_corners(&mut strokes, &glyph);
        assert_eq!(strokes[0], short);
    }
}
