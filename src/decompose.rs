//! Decomposing a font: every requested hanzi of a font read, placed in the template box and cut
//! into its template's strokes (in parallel, one glyph per task).

use crate::charset;
use crate::input::Font;
use crate::outline::Outline;
use crate::placement::Placement;
use crate::strokes::{decompose, DecomposeParams, Decomposition};
use crate::template::{Template, Templates};
use rayon::prelude::*;

/// One glyph's decomposition, or why there is none.
pub struct GlyphResult {
    pub ch: char,
    pub template: Option<Template>,
    pub outline: Option<Outline>,
    pub result: Result<Decomposition, String>,
    /// Seconds spent reading and flattening the glyph.
    pub read_time: f64,
}

/// Decomposes the glyphs of `chars` that have templates.
pub fn decompose_chars(
    font: &Font,
    placement: &Placement,
    templates: &Templates,
    chars: &[char],
    params: &DecomposeParams,
) -> Vec<GlyphResult> {
    decompose_chars_with(font, placement, templates, chars, params, |r| r)
}

/// As [`decompose_chars`], each result handed to `keep` on the thread that made it, and only
/// what `keep` returns held: a caller that needs a glyph's figures, not its strokes and
/// skeleton, decomposes a whole font in one pass without holding them all.
///
/// One glyph per task: with the glyphs split into a few long runs, or decomposed in chunks
/// that each wait for their slowest glyph, one thread idles while the other finishes.
pub fn decompose_chars_with<T: Send>(
    font: &Font,
    placement: &Placement,
    templates: &Templates,
    chars: &[char],
    params: &DecomposeParams,
    keep: impl Fn(GlyphResult) -> T + Sync,
) -> Vec<T> {
    chars
        .par_iter()
        .with_max_len(1)
        .map(|&ch| {
            let t0 = std::time::Instant::now();
            let template = templates.get(ch);
            let glyph = font.glyph_for_char(ch);
            let outline = match &glyph {
                Some(Ok(g)) => Some(Outline::from_path(&g.path, placement.to_box)),
                _ => None,
            };
            let read_time = t0.elapsed().as_secs_f64();
            let result = match (&template, &glyph, &outline) {
                (None, _, _) => Err("no template".to_string()),
                (_, None, _) => Err("not in the font".to_string()),
                (_, Some(Err(e)), _) => Err(e.to_string()),
                (Some(t), _, Some(o)) => decompose(t, o, params).map_err(|e| e.to_string()),
                _ => Err("unreadable".to_string()),
            };
            keep(GlyphResult {
                ch,
                template,
                outline,
                result,
                read_time,
            })
        })
        .collect()
}

/// The GB2312 hanzi a font has.
pub fn font_hanzi(font: &Font) -> Vec<char> {
    charset::gb2312_hanzi()
        .filter(|&c| font.has_char(c))
        .collect()
}
