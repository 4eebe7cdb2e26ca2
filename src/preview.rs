//! `zimorph preview`: a sheet with one row per character and one column per morph frame,
//! source (left) to target (right), as SVG or PNG, and an HTML page that loads a variable font
//! with a slider along its morph axis.
//!
//! The frames are the very glyphs `morph` writes (the same pipeline, at every t); PNG sheets
//! are filled with tiny-skia (non-zero rule), for people to look at — nothing in the pipeline
//! is rasterised.

use crate::charset::Charset;
use crate::error::{Error, Result};
use crate::input::{Font, FontFile};
use crate::morph::{run_glyphs, Method, MorphOptions, MorphReport};
use crate::output::OutGlyph;
use kurbo::{Affine, BezPath, PathEl};
use std::fmt::Write;
use std::path::Path;

/// Size of one frame, in pixels.
pub const FRAME: f64 = 96.0;
/// Gap around frames and the label column, in pixels.
const PAD: f64 = 8.0;
const LABEL: f64 = 150.0;

/// The morph frames of `chars` at `frames` evenly spaced t (the ends included), with the
/// report (which says per character how it was morphed).
pub struct Sheet {
    pub chars: Vec<char>,
    pub ts: Vec<f64>,
    /// Per character, per t: the glyph in output units.
    pub glyphs: Vec<Vec<OutGlyph>>,
    pub upem: f64,
    /// Output units above the baseline at the top of each frame.
    pub ascent: f64,
    pub report: MorphReport,
}

impl Sheet {
    pub fn make(
        source: &Font,
        target: &Font,
        chars: &str,
        frames: usize,
        jobs: Option<usize>,
    ) -> Result<Sheet> {
        if frames < 2 {
            return Err(Error::Argument(format!(
                "--frames {frames}: a preview needs at least 2 frames (source and target)"
            )));
        }
        let list: Vec<char> = chars.chars().filter(|c| !c.is_whitespace()).collect();
        if list.is_empty() {
            return Err(Error::Argument(
                "--chars is empty; give the characters to preview".into(),
            ));
        }
        let ts: Vec<f64> = (0..frames)
            .map(|k| k as f64 / (frames - 1) as f64)
            .collect();
        let opts = MorphOptions {
            jobs,
            ..MorphOptions::new(Charset::parse(&format!(
                "chars:{}",
                list.iter().collect::<String>()
            ))?)
        };
        let run = run_glyphs(
            source,
            target,
            &ts,
            &opts,
            |m, s| m.glyph(s.out, s.source, s.target, &ts),
            |m, s, why| m.fallback_glyph(s, &ts, why),
        )?;
        let upem = run.morph.upem as f64;
        let meta = run.morph.meta(0.5, "preview");
        Ok(Sheet {
            chars: run.slots.iter().map(|s| s.out).collect(),
            ts,
            glyphs: run.items,
            upem,
            ascent: meta.hhea.0.max(1) as f64,
            report: run.report,
        })
    }

    fn size(&self, left: f64) -> (f64, f64) {
        let w = left + self.ts.len() as f64 * (FRAME + PAD) + PAD;
        let h = PAD + 24.0 + self.chars.len() as f64 * (FRAME + PAD);
        (w, h)
    }

    /// Font units → pixels of the frame at (column, row), frames starting `left` pixels in.
    fn frame_map(&self, left: f64, col: usize, row: usize) -> Affine {
        let s = FRAME / (self.upem * 1.1);
        let ox = left + PAD + col as f64 * (FRAME + PAD) + 0.05 * FRAME;
        let oy = PAD + 24.0 + row as f64 * (FRAME + PAD);
        Affine::new([
            s,
            0.0,
            0.0,
            -s,
            ox,
            oy + (self.ascent + 0.05 * self.upem) * s,
        ])
    }

    fn label(&self, row: usize) -> String {
        let g = &self.report.per_glyph[row];
        let how = match g.method {
            Method::Stroke => "strokes".to_string(),
            Method::Generic => "contours".to_string(),
            Method::Fallback => "fallback".to_string(),
        };
        format!("{} U+{:04X} {how}", g.ch, g.ch as u32)
    }

    /// The sheet as SVG.
    pub fn svg(&self) -> String {
        let (w, h) = self.size(LABEL);
        let mut svg = String::new();
        let _ = writeln!(
            svg,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{h:.0}" viewBox="0 0 {w:.0} {h:.0}" font-family="sans-serif">"#
        );
        let _ = writeln!(svg, r#"<rect width="100%" height="100%" fill="white"/>"#);
        for (col, t) in self.ts.iter().enumerate() {
            let x = LABEL + PAD + col as f64 * (FRAME + PAD) + FRAME / 2.0;
            let _ = writeln!(
                svg,
                r##"<text x="{x:.1}" y="{:.1}" font-size="12" text-anchor="middle" fill="#555">t = {}</text>"##,
                PAD + 14.0,
                crate::morph::t_label(*t)
            );
        }
        for (row, frames) in self.glyphs.iter().enumerate() {
            let y = PAD + 24.0 + row as f64 * (FRAME + PAD) + FRAME / 2.0;
            let _ = writeln!(
                svg,
                r##"<text x="{PAD}" y="{y:.1}" font-size="13" fill="#333">{}</text>"##,
                self.label(row)
            );
            for (col, g) in frames.iter().enumerate() {
                let m = self.frame_map(LABEL, col, row);
                let x = LABEL + PAD + col as f64 * (FRAME + PAD);
                let _ = writeln!(
                    svg,
                    r##"<rect x="{x:.1}" y="{:.1}" width="{FRAME}" height="{FRAME}" fill="none" stroke="#ddd"/>"##,
                    y - FRAME / 2.0
                );
                let mut path = g.path.clone();
                path.apply_affine(m);
                let _ = writeln!(svg, r#"<path d="{}" fill="black"/>"#, path.to_svg());
            }
        }
        svg.push_str("</svg>\n");
        svg
    }

    /// The sheet as PNG: the frames only (labels and t are in the SVG; tiny-skia draws no
    /// text).
    pub fn png(&self) -> Result<Vec<u8>> {
        use tiny_skia::{FillRule, Paint, PathBuilder, Pixmap, Rect, Transform};
        let (w, h) = self.size(0.0);
        let mut pixmap = Pixmap::new(w.ceil() as u32, h.ceil() as u32)
            .ok_or_else(|| Error::Build(format!("a {w}×{h} picture is too large")))?;
        pixmap.fill(tiny_skia::Color::WHITE);
        let mut ink = Paint::default();
        ink.set_color_rgba8(0, 0, 0, 255);
        ink.anti_alias = true;
        let mut frame = Paint::default();
        frame.set_color_rgba8(221, 221, 221, 255);
        for (row, frames) in self.glyphs.iter().enumerate() {
            for (col, g) in frames.iter().enumerate() {
                let x = (PAD + col as f64 * (FRAME + PAD)) as f32;
                let y = (PAD + 24.0 + row as f64 * (FRAME + PAD)) as f32;
                for r in [
                    Rect::from_xywh(x, y, FRAME as f32, 1.0),
                    Rect::from_xywh(x, y + FRAME as f32 - 1.0, FRAME as f32, 1.0),
                    Rect::from_xywh(x, y, 1.0, FRAME as f32),
                    Rect::from_xywh(x + FRAME as f32 - 1.0, y, 1.0, FRAME as f32),
                ]
                .into_iter()
                .flatten()
                {
                    pixmap.fill_rect(r, &frame, Transform::identity(), None);
                }
                let mut path = g.path.clone();
                path.apply_affine(self.frame_map(0.0, col, row));
                if let Some(p) = skia_path(&path) {
                    let mut pb = PathBuilder::new();
                    pb.push_path(&p);
                    if let Some(p) = pb.finish() {
                        pixmap.fill_path(&p, &ink, FillRule::Winding, Transform::identity(), None);
                    }
                }
            }
        }
        pixmap
            .encode_png()
            .map_err(|e| Error::Build(format!("PNG: {e}")))
    }
}

fn skia_path(path: &BezPath) -> Option<tiny_skia::Path> {
    let mut pb = tiny_skia::PathBuilder::new();
    let f = |v: f64| v as f32;
    for el in path.elements() {
        match *el {
            PathEl::MoveTo(p) => pb.move_to(f(p.x), f(p.y)),
            PathEl::LineTo(p) => pb.line_to(f(p.x), f(p.y)),
            PathEl::QuadTo(a, p) => pb.quad_to(f(a.x), f(a.y), f(p.x), f(p.y)),
            PathEl::CurveTo(a, b, p) => pb.cubic_to(f(a.x), f(a.y), f(b.x), f(b.y), f(p.x), f(p.y)),
            PathEl::ClosePath => pb.close(),
        }
    }
    pb.finish()
}

/// `zimorph preview`: reads both fonts and writes the sheet (SVG or PNG, by the extension of
/// `out`) atomically.
pub fn run_preview(
    source_arg: &str,
    target_arg: &str,
    chars: &str,
    frames: usize,
    out: &Path,
    jobs: Option<usize>,
) -> Result<MorphReport> {
    let ext = out
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if ext != "svg" && ext != "png" {
        return Err(Error::Output {
            path: out.to_path_buf(),
            reason: "a preview is written as .svg or .png; end the name with one of them".into(),
        });
    }
    let sf = FontFile::open(source_arg)?;
    let tf = FontFile::open(target_arg)?;
    crate::atomic::check_output(out, &[&sf.spec.path, &tf.spec.path])?;
    let (source, target) = (Font::parse(&sf)?, Font::parse(&tf)?);
    let sheet = Sheet::make(&source, &target, chars, frames, jobs)?;
    let bytes = if ext == "png" {
        sheet.png()?
    } else {
        sheet.svg().into_bytes()
    };
    crate::atomic::write_atomic(out, &bytes)?;
    Ok(sheet.report)
}

/// The page of `zimorph preview --html DIR`: the variable font (embedded as a data URL, so the
/// page works opened straight from disk, where browsers refuse to load a font file beside it)
/// with a slider along its MRPH axis and sample text. The page's title reports whether the font
/// loaded; `?v=N` sets the slider at load (for tests and links).
pub fn html_page(font: &[u8], family: &str, sample: &str) -> String {
    use base64::Engine;
    let font_url = format!(
        "data:font/ttf;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(font)
    );
    let esc = |s: &str| {
        s.replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
            .replace('"', "&quot;")
    };
    format!(
        r#"<!DOCTYPE html>
<html lang="zh">
<head>
<meta charset="utf-8">
<title>zimorph: loading</title>
<style>
@font-face {{ font-family: "zimorph-morph"; src: url("{font_url}") format("truetype"); }}
body {{ font-family: sans-serif; margin: 2em; color: #222; background: #fff; }}
#sample {{ font-family: "zimorph-morph"; font-size: 96px; line-height: 1.25;
          font-variation-settings: "MRPH" 0; word-break: break-all; }}
label {{ font-size: 18px; }}
</style>
</head>
<body>
<h1>{family}</h1>
<label>Morph <input id="axis" type="range" min="0" max="100" step="1" value="0">
<output id="value">0</output></label>
<div id="sample" contenteditable="true">{sample}</div>
<script>
const axis = document.getElementById("axis");
const value = document.getElementById("value");
const sample = document.getElementById("sample");
function show() {{
  value.textContent = axis.value;
  sample.style.fontVariationSettings = '"MRPH" ' + axis.value;
}}
axis.addEventListener("input", show);
const v = new URLSearchParams(location.search).get("v");
if (v !== null) {{ axis.value = v; axis.dispatchEvent(new Event("input")); }}
document.fonts.load('96px "zimorph-morph"', sample.textContent).then(faces => {{
  document.title = faces.length > 0 && document.fonts.check('96px "zimorph-morph"', sample.textContent)
    ? "zimorph: font loaded" : "zimorph: font not loaded";
  document.body.dataset.loaded = faces.length > 0 ? "yes" : "no";
}}, () => {{ document.title = "zimorph: font failed"; }});
</script>
</body>
</html>
"#,
        family = esc(family),
        sample = esc(sample),
    )
}

/// `zimorph preview --html DIR`: the variable font of `chars` (`DIR/morph-VF.ttf`) and a page
/// showing it with a slider (`DIR/index.html`), written after both are made.
pub fn run_html(
    source_arg: &str,
    target_arg: &str,
    chars: &str,
    dir: &Path,
    opts: &crate::variable::VariableOptions,
) -> Result<crate::variable::VariableReport> {
    let list: String = chars.chars().filter(|c| !c.is_whitespace()).collect();
    if list.is_empty() {
        return Err(Error::Argument(
            "--chars is empty; give the characters to preview".into(),
        ));
    }
    if dir.exists() && !dir.is_dir() {
        return Err(Error::Output {
            path: dir.to_path_buf(),
            reason: "it is a file; give a folder for the page".into(),
        });
    }
    let sf = FontFile::open(source_arg)?;
    let tf = FontFile::open(target_arg)?;
    std::fs::create_dir_all(dir).map_err(|e| Error::Output {
        path: dir.to_path_buf(),
        reason: format!("cannot make the folder ({e})"),
    })?;
    let (font_out, page_out) = (dir.join("morph-VF.ttf"), dir.join("index.html"));
    crate::atomic::check_outputs(&[&font_out, &page_out], &[&sf.spec.path, &tf.spec.path])?;
    let (source, target) = (Font::parse(&sf)?, Font::parse(&tf)?);
    let mut opts = opts.clone();
    opts.morph.charset = Charset::parse(&format!("chars:{list}"))?;
    let (font, report) = crate::variable::variable_font(&source, &target, &opts)?;
    let family = format!("{} → {}", source.info.family, target.info.family);
    let page = html_page(&font, &family, &list);
    crate::atomic::write_atomic(&font_out, &font)?;
    crate::atomic::write_atomic(&page_out, page.as_bytes())?;
    Ok(report)
}
