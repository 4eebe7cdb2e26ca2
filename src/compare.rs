//! `zimorph compare`: how closely two fonts' glyphs agree, per character, by exact geometric IoU
//! (polygon booleans on the flattened outlines, never a raster). Outlines are compared in the
//! first font's units; the second font is scaled by the ratio of units per em.

use crate::charset::{Charset, Class};
use crate::geometry::path_iou;
use crate::input::Font;
use rayon::prelude::*;

/// Flattening tolerance for comparisons, in font units: fine enough that it does not show in
/// the third decimal of IoU.
pub const COMPARE_TOLERANCE: f64 = 0.01;

/// One character compared.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GlyphComparison {
    pub ch: char,
    pub class: Class,
    pub iou: f64,
}

/// Summary figures of a comparison.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Comparison {
    pub glyphs: Vec<GlyphComparison>,
    /// Characters of the charset that only one of the fonts has, or that cannot be read.
    pub unmatched: usize,
}

impl Comparison {
    /// Mean IoU over the glyphs of `class` (all glyphs when `None`).
    pub fn mean(&self, class: Option<Class>) -> f64 {
        let v: Vec<f64> = self.select(class);
        if v.is_empty() {
            f64::NAN
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    }

    /// The `p`-th percentile (0–100, nearest rank) of IoU over the glyphs of `class`.
    pub fn percentile(&self, class: Option<Class>, p: f64) -> f64 {
        percentile(&self.select(class), p)
    }

    fn select(&self, class: Option<Class>) -> Vec<f64> {
        self.glyphs
            .iter()
            .filter(|g| class.is_none_or(|c| g.class == c))
            .map(|g| g.iou)
            .collect()
    }

    /// The `n` worst glyphs.
    pub fn worst(&self, n: usize) -> Vec<&GlyphComparison> {
        let mut v: Vec<&GlyphComparison> = self.glyphs.iter().collect();
        v.sort_by(|a, b| a.iou.total_cmp(&b.iou));
        v.truncate(n);
        v
    }
}

/// Nearest-rank percentile of unsorted values; NaN for none.
pub fn percentile(values: &[f64], p: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut v = values.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    let rank = ((p / 100.0) * v.len() as f64).ceil().max(1.0) as usize;
    v[rank.min(v.len()) - 1]
}

/// Compares the charset's glyphs of two fonts.
pub fn compare_fonts(a: &Font, b: &Font, charset: &Charset) -> Comparison {
    let k = a.info.upem as f64 / b.info.upem as f64;
    let results: Vec<Option<GlyphComparison>> = charset
        .entries
        .par_iter()
        .map(|e| {
            let ca = e.resolve(|c| a.has_char(c))?;
            let cb = e.resolve(|c| b.has_char(c))?;
            let ga = a.glyph_for_char(ca)?.ok()?;
            let mut gb = b.glyph_for_char(cb)?.ok()?;
            gb.path.apply_affine(kurbo::Affine::scale(k));
            Some(GlyphComparison {
                ch: e.ch,
                class: e.class,
                iou: path_iou(&ga.path, &gb.path, COMPARE_TOLERANCE),
            })
        })
        .collect();
    let unmatched = results.iter().filter(|r| r.is_none()).count();
    Comparison {
        glyphs: results.into_iter().flatten().collect(),
        unmatched,
    }
}
