//! Synthetic styles with known strokes: the correspondence checked on known answers.
//!
//! Reconstruction IoU only says that the strokes found cover the glyph, not that each was cut in
//! the right place. Here a character's template strokes are moved by a known transformation —
//! an affine part (scale, shear, offset), a smooth random displacement field, and a change of
//! stroke weight (each stroke offset outward or inward, with round or mitred joins) — and the
//! glyph is the union of the moved strokes. The moved strokes are the ground truth: the glyph
//! is decomposed by the normal pipeline ([`crate::strokes::decompose`]) and each recovered stroke
//! is compared with its true stroke (exact IoU). A character is *correct* when every stroke's
//! IoU is at least [`CORRECT_IOU`]. Everything is seeded and deterministic.

use crate::geometry::{iou, union, Polygon};
use crate::outline::Outline;
use crate::strokes::{decompose, DecomposeParams};
use crate::template::Template;
use i_overlay::mesh::float::outline::offset::OutlineOffset;
use i_overlay::mesh::float::style::{LineJoin, OutlineStyle};
use kurbo::{Affine, BezPath, Point, Vec2};

/// A character counts as correct when every recovered stroke overlaps its true stroke at least
/// this much.
pub const CORRECT_IOU: f64 = 0.8;

/// How far a synthetic style departs from the template.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Strength {
    /// No change at all: the glyph is the union of the template strokes (a baseline).
    None,
    Mild,
    Medium,
    Strong,
}

impl Strength {
    pub const ALL: [Strength; 3] = [Strength::Mild, Strength::Medium, Strength::Strong];
    /// The baseline (no change) and the three strengths.
    pub const WITH_BASELINE: [Strength; 4] = [
        Strength::None,
        Strength::Mild,
        Strength::Medium,
        Strength::Strong,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Strength::None => "none",
            Strength::Mild => "mild",
            Strength::Medium => "medium",
            Strength::Strong => "strong",
        }
    }

    /// The ranges the style's parameters are drawn from.
    pub fn params(self) -> StyleRanges {
        match self {
            Strength::None => StyleRanges {
                scale: 0.0,
                shear: 0.0,
                shift: 0.0,
                warp: 0.0,
                wavelength: 1000.0,
                thicker: 0.0,
                thinner: 0.0,
            },
            Strength::Mild => StyleRanges {
                scale: 0.05,
                shear: 0.05,
                shift: 20.0,
                warp: 12.0,
                wavelength: 1000.0,
                thicker: 6.0,
                thinner: 3.0,
            },
            Strength::Medium => StyleRanges {
                scale: 0.10,
                shear: 0.10,
                shift: 40.0,
                warp: 25.0,
                wavelength: 1000.0,
                thicker: 12.0,
                thinner: 6.0,
            },
            Strength::Strong => StyleRanges {
                scale: 0.18,
                shear: 0.18,
                shift: 60.0,
                warp: 45.0,
                wavelength: 1000.0,
                thicker: 25.0,
                thinner: 10.0,
            },
        }
    }
}

/// Parameter ranges of a synthetic style (template-box units, 1024 per em).
#[derive(Debug, Clone, Copy)]
pub struct StyleRanges {
    /// Largest relative change of width and height.
    pub scale: f64,
    /// Largest shear, each way.
    pub shear: f64,
    /// Largest offset of the whole character, each way.
    pub shift: f64,
    /// Largest displacement of the smooth field (three waves of at most a third of it each).
    pub warp: f64,
    /// The waves' shortest wavelength: with it the field's gradient stays below
    /// 2π·warp/wavelength (0.08, 0.16, 0.28 for mild, medium, strong), so the warp bends
    /// strokes without folding or crushing them.
    pub wavelength: f64,
    /// Largest outward and inward offset of each stroke (weight change).
    pub thicker: f64,
    pub thinner: f64,
}

/// A small deterministic generator (64-bit LCG), uniform in [0, 1).
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Rng {
        let mut r = Rng(seed ^ 0x9E37_79B9_7F4A_7C15);
        r.next();
        r
    }
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [-a, a].
    fn sym(&mut self, a: f64) -> f64 {
        (self.next() * 2.0 - 1.0) * a
    }
}

/// One synthetic style of one character: the transformation drawn for it.
#[derive(Debug, Clone)]
pub struct Style {
    affine: Affine,
    /// Displacement waves: direction of travel (unit), displacement direction (unit),
    /// amplitude, wave number, phase.
    waves: Vec<(Vec2, Vec2, f64, f64, f64)>,
    /// Stroke offset (positive: heavier).
    pub weight: f64,
    pub round_joins: bool,
}

/// Centre of the template's ink box, about which the affine part acts.
const CENTRE: Point = Point::new(512.0, 388.0);

impl Style {
    /// The style drawn for character `ch` at `strength` (the same every time).
    pub fn new(ch: char, strength: Strength) -> Style {
        let r = strength.params();
        let mut rng = Rng::new((ch as u64) << 8 | strength as u64);
        let (sx, sy) = (1.0 + rng.sym(r.scale), 1.0 + rng.sym(r.scale));
        let (hx, hy) = (rng.sym(r.shear), rng.sym(r.shear));
        let shift = Vec2::new(rng.sym(r.shift), rng.sym(r.shift));
        let linear = Affine::new([sx, hy, hx, sy, 0.0, 0.0]);
        let affine = Affine::translate(CENTRE.to_vec2() + shift)
            * linear
            * Affine::translate(-CENTRE.to_vec2());
        let waves = (0..3)
            .map(|_| {
                let a = rng.next() * std::f64::consts::TAU;
                let b = rng.next() * std::f64::consts::TAU;
                let k = std::f64::consts::TAU / (r.wavelength * (1.0 + rng.next()));
                (
                    Vec2::new(a.cos(), a.sin()),
                    Vec2::new(b.cos(), b.sin()),
                    r.warp / 3.0 * (0.5 + 0.5 * rng.next()),
                    k,
                    rng.next() * std::f64::consts::TAU,
                )
            })
            .collect();
        let weight = if rng.next() < 0.5 {
            -rng.next() * r.thinner
        } else {
            rng.next() * r.thicker
        };
        Style {
            affine,
            waves,
            weight,
            round_joins: rng.next() < 0.5,
        }
    }

    /// Where the style moves a point of the template box.
    pub fn warp(&self, p: Point) -> Point {
        let mut q = self.affine * p;
        for &(dir, disp, amp, k, phase) in &self.waves {
            q += disp * (amp * (k * dir.dot(p.to_vec2()) + phase).sin());
        }
        q
    }

    /// The true strokes of `template` in this style: each template stroke warped, then offset
    /// by the weight change (one or more rings each; empty where a stroke thinned away).
    pub fn strokes(&self, template: &Template) -> Vec<Vec<Polygon>> {
        template
            .strokes
            .iter()
            .map(|s| {
                let warped: Vec<[f64; 2]> = s
                    .outline
                    .iter()
                    .map(|&p| {
                        let q = self.warp(p);
                        [q.x, q.y]
                    })
                    .collect();
                if self.weight.abs() < 0.5 {
                    return vec![warped.iter().map(|&[x, y]| Point::new(x, y)).collect()];
                }
                let join = if self.round_joins {
                    LineJoin::Round(0.2)
                } else {
                    LineJoin::Miter(0.5)
                };
                let style = OutlineStyle::new(self.weight).line_join(join);
                warped
                    .outline(&style)
                    .into_iter()
                    .flatten()
                    .map(|ring| ring.into_iter().map(|[x, y]| Point::new(x, y)).collect())
                    .collect()
            })
            .collect()
    }
}

/// The glyph outline (in the template box) whose strokes are `strokes`: their union.
pub fn glyph(strokes: &[Vec<Polygon>]) -> BezPath {
    let all: Vec<Polygon> = strokes.iter().flatten().cloned().collect();
    let mut path = BezPath::new();
    for ring in union(&all) {
        if let Some((first, rest)) = ring.split_first() {
            path.move_to(*first);
            for p in rest {
                path.line_to(*p);
            }
            path.close_path();
        }
    }
    path
}

/// How one synthetic character was decomposed.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Trial {
    pub ch: char,
    pub strength: Strength,
    /// Per stroke, the IoU of the recovered stroke against the true one (empty when the
    /// glyph could not be decomposed).
    pub stroke_iou: Vec<f64>,
    /// Why the glyph could not be decomposed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    pub seconds: f64,
}

impl Trial {
    /// Every stroke found within [`CORRECT_IOU`] of the truth.
    pub fn correct(&self) -> bool {
        self.error.is_none() && self.stroke_iou.iter().all(|&v| v >= CORRECT_IOU)
    }

    /// The worst stroke (index and IoU).
    pub fn worst(&self) -> Option<(usize, f64)> {
        self.stroke_iou
            .iter()
            .copied()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }
}

/// Per stroke, the IoU of the stroke found against the true one (a stroke with no true
/// outline counts as found).
fn stroke_ious(found: &[Polygon], truth: &[Vec<Polygon>]) -> Vec<f64> {
    found
        .iter()
        .zip(truth)
        .map(|(found, real)| {
            if real.is_empty() {
                1.0
            } else {
                iou(std::slice::from_ref(found), real)
            }
        })
        .collect()
}

/// Makes the synthetic glyph of `template` at `strength`, decomposes it, and scores each
/// stroke against its truth.
pub fn trial(ch: char, template: &Template, strength: Strength, params: &DecomposeParams) -> Trial {
    let clock = std::time::Instant::now();
    let style = Style::new(ch, strength);
    let truth = style.strokes(template);
    let outline = Outline::from_path(&glyph(&truth), Affine::IDENTITY);
    let (stroke_iou, error) = match decompose(template, &outline, params) {
        Ok(d) => (stroke_ious(&d.strokes, &truth), None),
        Err(e) => (Vec::new(), Some(e.to_string())),
    };
    Trial {
        ch,
        strength,
        stroke_iou,
        error,
        seconds: clock.elapsed().as_secs_f64(),
    }
}

/// Figures over many trials of one strength.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Summary {
    pub strength: Strength,
    pub characters: usize,
    /// Share of characters with every stroke correct.
    pub correct: f64,
    /// Mean per-stroke IoU over all strokes of all decomposed characters.
    pub mean_stroke_iou: f64,
    pub failed: usize,
    /// Mean seconds per character (CPU, one thread).
    pub seconds_per_char: f64,
}

pub fn summarise(strength: Strength, trials: &[Trial]) -> Summary {
    let strokes: Vec<f64> = trials
        .iter()
        .flat_map(|t| t.stroke_iou.iter().copied())
        .collect();
    let n = trials.len().max(1) as f64;
    Summary {
        strength,
        characters: trials.len(),
        correct: trials.iter().filter(|t| t.correct()).count() as f64 / n,
        mean_stroke_iou: strokes.iter().sum::<f64>() / strokes.len().max(1) as f64,
        failed: trials.iter().filter(|t| t.error.is_some()).count(),
        seconds_per_char: trials.iter().map(|t| t.seconds).sum::<f64>() / n,
    }
}

/// One synthetic glyph decomposed, for [`crate::draw::decomposition_sheet`].
pub struct Drawing {
    pub result: crate::decompose::GlyphResult,
    /// Each found stroke's IoU against its true stroke (empty when the glyph could not be
    /// decomposed).
    pub stroke_iou: Vec<f64>,
    /// The true strokes, each the polygons of one template stroke in this style.
    pub truth: Vec<Vec<Polygon>>,
}

/// The synthetic glyphs of `chars` at `strength` with their decompositions.
pub fn drawings(
    templates: &crate::template::Templates,
    chars: &str,
    strength: Strength,
) -> Vec<Drawing> {
    chars
        .chars()
        .filter_map(|ch| templates.get(ch).map(|t| (ch, t)))
        .map(|(ch, template)| {
            let truth = Style::new(ch, strength).strokes(&template);
            let outline = Outline::from_path(&glyph(&truth), Affine::IDENTITY);
            let result = decompose(&template, &outline, &DecomposeParams::default())
                .map_err(|e| e.to_string());
            let stroke_iou = result
                .as_ref()
                .map(|d| stroke_ious(&d.strokes, &truth))
                .unwrap_or_default();
            let result = crate::decompose::GlyphResult {
                ch,
                template: Some(template),
                outline: Some(outline),
                result,
                read_time: 0.0,
            };
            Drawing {
                result,
                stroke_iou,
                truth,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn styles_are_deterministic_and_grow_with_strength() {
        let p = Point::new(300.0, 600.0);
        let d = |s: Strength| (Style::new('永', s).warp(p) - p).hypot();
        assert_eq!(
            Style::new('永', Strength::Medium).warp(p),
            Style::new('永', Strength::Medium).warp(p)
        );
        // Over many characters the strong styles move points farther than the mild ones.
        let mean = |s: Strength| {
            ('一'..='丑')
                .map(|c| (Style::new(c, s).warp(p) - p).hypot())
                .sum::<f64>()
        };
        assert!(mean(Strength::Mild) < mean(Strength::Medium));
        assert!(mean(Strength::Medium) < mean(Strength::Strong));
        assert!(d(Strength::Mild).is_finite());
    }

    #[test]
    fn an_undistorted_square_stroke_is_its_own_truth() {
        let sq: Polygon = vec![
            Point::new(0.0, 0.0),
            Point::new(100.0, 0.0),
            Point::new(100.0, 100.0),
            Point::new(0.0, 100.0),
        ];
        let g = glyph(&[vec![sq.clone()]]);
        assert!((kurbo::Shape::area(&g).abs() - 10000.0).abs() < 1e-6);
        assert!((iou(std::slice::from_ref(&sq), std::slice::from_ref(&sq)) - 1.0).abs() < 1e-9);
    }
}
