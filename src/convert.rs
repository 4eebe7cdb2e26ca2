//! `zimorph convert`: the chosen characters of one font, written as a TrueType font. The writer's
//! first user and its round-trip test, and a job of its own (a GB2312 TrueType of a CFF font).

use crate::atomic;
use crate::charset::Charset;
use crate::error::Result;
use crate::input::{Font, FontFile};
use crate::output::{build_font, FontMeta, OutGlyph};
use std::path::Path;

/// What `convert` does besides copying outlines.
#[derive(Debug, Clone)]
pub struct ConvertOptions {
    pub charset: Charset,
    /// Family name of the output; the input's family name when `None`.
    pub family_name: Option<String>,
    /// Units per em of the output; the input's when `None`. A finer grid than the input's keeps
    /// cubic (CFF) outlines closer once their quadratic control points are rounded to integers.
    pub upem: Option<u16>,
}

/// What a conversion wrote, and what it could not.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ConvertSummary {
    /// Characters written.
    pub written: usize,
    /// Characters of the charset the font does not have.
    pub missing: usize,
    /// Characters whose glyph could not be read, with the reason.
    pub failed: Vec<(char, String)>,
}

/// Converts the charset's characters of `font` into TrueType font bytes.
pub fn convert_font(font: &Font, opts: &ConvertOptions) -> Result<(Vec<u8>, ConvertSummary)> {
    let mut summary = ConvertSummary::default();
    let notdef = font.glyph(0).map(OutGlyph::from);
    let mut glyphs = vec![notdef.unwrap_or_default()];
    let mut cmap = Vec::new();
    for entry in &opts.charset.entries {
        let Some(ch) = entry.resolve(|c| font.has_char(c)) else {
            summary.missing += 1;
            continue;
        };
        match font.glyph_for_char(ch) {
            Some(Ok(g)) => {
                cmap.push((ch, glyphs.len() as u16));
                glyphs.push(OutGlyph::from(g));
                summary.written += 1;
            }
            Some(Err(e)) => summary.failed.push((ch, e.to_string())),
            None => summary.missing += 1,
        }
    }
    if summary.written == 0 {
        return Err(crate::error::Error::NoGlyphs {
            path: font.file.spec.path.clone(),
        });
    }
    let family = opts
        .family_name
        .clone()
        .unwrap_or_else(|| font.info.family.clone());
    let mut meta = FontMeta::from_info(&font.info, &family);
    if let Some(upem) = opts.upem.filter(|&u| u != meta.upem) {
        if !(16..=16384).contains(&upem) {
            return Err(crate::error::Error::Argument(format!(
                "--upem {upem} is out of range; use 16 to 16384"
            )));
        }
        let k = upem as f64 / meta.upem as f64;
        glyphs = glyphs.iter().map(|g| g.scaled(k)).collect();
        meta = meta.rescaled(upem);
    }
    Ok((build_font(&meta, &glyphs, &cmap)?, summary))
}

/// Reads `font_arg`, converts it and writes `out` atomically.
pub fn run_convert(font_arg: &str, out: &Path, opts: &ConvertOptions) -> Result<ConvertSummary> {
    let file = FontFile::open(font_arg)?;
    atomic::check_output(out, &[&file.spec.path])?;
    let font = Font::parse(&file)?;
    let (bytes, summary) = convert_font(&font, opts)?;
    atomic::write_atomic(out, &bytes)?;
    Ok(summary)
}
