//! SVG drawings for people to judge the pipeline by eye: template sheets (and, later, stroke
//! decompositions and morph sequences). Drawings are in the template box, y flipped for SVG.

use crate::error::{Error, Result};
use crate::template::{Template, Templates};
use kurbo::Point;
use std::fmt::Write;

/// Size of one character cell, in SVG pixels.
pub const CELL: f64 = 320.0;

/// A distinct colour for stroke `i` (golden-angle hues).
pub fn stroke_colour(i: usize) -> String {
    format!("hsl({:.0},70%,45%)", (i as f64 * 137.508) % 360.0)
}

/// Maps a template-box point to cell pixels (y down).
fn px(p: Point, ox: f64, oy: f64) -> (f64, f64) {
    let s = CELL / 1024.0;
    (ox + p.x * s, oy + (900.0 - p.y) * s)
}

fn poly_points(pts: &[Point], ox: f64, oy: f64) -> String {
    let mut s = String::new();
    for p in pts {
        let (x, y) = px(*p, ox, oy);
        let _ = write!(s, "{x:.2},{y:.2} ");
    }
    s
}

/// Draws one template into `svg` at cell origin (ox, oy).
pub fn draw_template(svg: &mut String, t: &Template, ox: f64, oy: f64) {
    let _ = writeln!(
        svg,
        r##"<rect x="{ox}" y="{oy}" width="{CELL}" height="{CELL}" fill="white" stroke="#ccc"/>"##
    );
    for (i, s) in t.strokes.iter().enumerate() {
        let c = stroke_colour(i);
        let _ = writeln!(
            svg,
            r#"<polygon points="{}" fill="{c}" fill-opacity="0.25" stroke="none"/>"#,
            poly_points(&s.outline, ox, oy)
        );
        for tri in &s.triangles {
            let pts: Vec<Point> = tri.iter().map(|&k| s.outline[k as usize]).collect();
            let _ = writeln!(
                svg,
                r#"<polygon points="{}" fill="none" stroke="{c}" stroke-opacity="0.35" stroke-width="0.4"/>"#,
                poly_points(&pts, ox, oy)
            );
        }
        // Outline edges: solid where visible, dashed where hidden inside another stroke.
        let n = s.outline.len();
        for k in 0..n {
            let (a, b) = (s.outline[k], s.outline[(k + 1) % n]);
            let hidden = !s.visible[k] || !s.visible[(k + 1) % n];
            let (x0, y0) = px(a, ox, oy);
            let (x1, y1) = px(b, ox, oy);
            let dash = if hidden {
                r#" stroke-dasharray="2,2""#
            } else {
                ""
            };
            let _ = writeln!(
                svg,
                r#"<line x1="{x0:.2}" y1="{y0:.2}" x2="{x1:.2}" y2="{y1:.2}" stroke="{c}" stroke-width="1.2"{dash}/>"#
            );
        }
        for &k in &s.key_points {
            let (x, y) = px(s.outline[k as usize], ox, oy);
            let _ = writeln!(
                svg,
                r#"<circle cx="{x:.2}" cy="{y:.2}" r="2.2" fill="{c}" stroke="black" stroke-width="0.5"/>"#
            );
        }
        let _ = writeln!(
            svg,
            r#"<polyline points="{}" fill="none" stroke="black" stroke-width="1.2" marker-end="url(#arrow)"/>"#,
            poly_points(&s.median, ox, oy)
        );
        if let Some(p) = s.median.first() {
            let (x, y) = px(*p, ox, oy);
            let _ = writeln!(
                svg,
                r#"<text x="{x:.1}" y="{y:.1}" font-size="11" font-family="sans-serif">{}</text>"#,
                i + 1
            );
        }
    }
    for c in &t.connections {
        let pts: Vec<Point> = c
            .iter()
            .map(|v| t.strokes[v.stroke as usize].outline[v.index as usize])
            .collect();
        let _ = writeln!(
            svg,
            r#"<polygon points="{}" fill="black" fill-opacity="0.5" stroke="black" stroke-width="0.6"/>"#,
            poly_points(&pts, ox, oy)
        );
    }
}

/// A sheet with the templates of `chars`, four to a row, with a legend.
pub fn template_sheet(templates: &Templates, chars: &str) -> Result<String> {
    let list: Vec<Template> = chars
        .chars()
        .filter(|c| !c.is_whitespace())
        .map(|c| {
            templates.get(c).ok_or_else(|| {
                Error::Argument(format!(
                    "no template for {c:?}; templates cover the 6763 GB2312 hanzi"
                ))
            })
        })
        .collect::<Result<_>>()?;
    let cols = list.len().clamp(1, 4);
    let rows = list.len().div_ceil(cols).max(1);
    let (w, h) = (cols as f64 * CELL, rows as f64 * CELL + 24.0);
    let mut svg = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#
    );
    svg.push_str(r#"<defs><marker id="arrow" markerWidth="6" markerHeight="6" refX="5" refY="3" orient="auto"><path d="M0,0 L6,3 L0,6 z"/></marker></defs>"#);
    let _ = writeln!(svg, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    for (k, t) in list.iter().enumerate() {
        draw_template(
            &mut svg,
            t,
            (k % cols) as f64 * CELL,
            (k / cols) as f64 * CELL,
        );
    }
    let _ = writeln!(
        svg,
        r#"<text x="4" y="{:.0}" font-size="12" font-family="sans-serif">strokes in colour (numbered, median arrows in writing direction) · dots: key points · dashed: hidden parts · thin lines: triangles · black: connection triangles</text>"#,
        h - 8.0
    );
    svg.push_str("</svg>\n");
    Ok(svg)
}

/// A sheet showing how glyphs were cut: per character the glyph with its strokes in colour, its
/// skeleton (thin black), the registered medians (dashed), the outline samples coloured by the
/// stroke they were given to (grey: none), and the template beside it. `truths[row]`, where
/// given, are outlines drawn over the glyph in thick dashed black: the true strokes of a
/// synthetic style where the stroke found is wrong.
pub fn decomposition_sheet(
    results: &[crate::decompose::GlyphResult],
    truths: &[Vec<crate::geometry::Polygon>],
) -> String {
    let rows = results.len().max(1);
    let (w, h) = (2.0 * CELL, rows as f64 * CELL + 24.0);
    let mut svg = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#
    );
    svg.push_str(r#"<defs><marker id="arrow" markerWidth="6" markerHeight="6" refX="5" refY="3" orient="auto"><path d="M0,0 L6,3 L0,6 z"/></marker></defs>"#);
    let _ = writeln!(svg, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    for (row, r) in results.iter().enumerate() {
        let (ox, oy) = (0.0, row as f64 * CELL);
        let _ = writeln!(
            svg,
            r##"<rect x="{ox}" y="{oy}" width="{CELL}" height="{CELL}" fill="white" stroke="#ccc"/>"##
        );
        if let Some(o) = &r.outline {
            let mut d = String::new();
            for c in o.contours() {
                d.push('M');
                d.push_str(&poly_points(c, ox, oy));
                d.push('Z');
            }
            let _ = writeln!(
                svg,
                r##"<path d="{d}" fill="#ddd" stroke="#999" stroke-width="0.6"/>"##
            );
        }
        match &r.result {
            Ok(dec) => {
                for (i, s) in dec.strokes.iter().enumerate() {
                    let c = stroke_colour(i);
                    let _ = writeln!(
                        svg,
                        r#"<polygon points="{}" fill="{c}" fill-opacity="0.3" stroke="{c}" stroke-width="1"/>"#,
                        poly_points(s, ox, oy)
                    );
                }
                for (p, l) in &dec.labels {
                    let (x, y) = px(*p, ox, oy);
                    let c = l
                        .map(|s| stroke_colour(s as usize))
                        .unwrap_or_else(|| "#888".into());
                    let _ = writeln!(
                        svg,
                        r#"<circle cx="{x:.1}" cy="{y:.1}" r="0.9" fill="{c}"/>"#
                    );
                }
                for b in &dec.skeleton.branches {
                    let _ = writeln!(
                        svg,
                        r#"<polyline points="{}" fill="none" stroke="black" stroke-width="0.7"/>"#,
                        poly_points(b, ox, oy)
                    );
                }
                for m in &dec.medians {
                    let _ = writeln!(
                        svg,
                        r#"<polyline points="{}" fill="none" stroke="black" stroke-width="1" stroke-dasharray="3,2" marker-end="url(#arrow)"/>"#,
                        poly_points(m, ox, oy)
                    );
                }
                for t in truths.get(row).into_iter().flatten() {
                    let _ = writeln!(
                        svg,
                        r#"<polygon points="{}" fill="none" stroke="black" stroke-width="1.6" stroke-dasharray="4,2"/>"#,
                        poly_points(t, ox, oy)
                    );
                }
                let kinds: Vec<&str> = dec.warnings.iter().map(|w| w.kind()).collect();
                let _ = writeln!(
                    svg,
                    r#"<text x="{:.0}" y="{:.0}" font-size="12" font-family="sans-serif">{} IoU {:.3} {}</text>"#,
                    ox + 4.0,
                    oy + 14.0,
                    r.ch,
                    dec.iou,
                    kinds.join(", ")
                );
            }
            Err(e) => {
                let _ = writeln!(
                    svg,
                    r#"<text x="{:.0}" y="{:.0}" font-size="12" font-family="sans-serif">{}: {e}</text>"#,
                    ox + 4.0,
                    oy + 14.0,
                    r.ch
                );
            }
        }
        if let Some(t) = &r.template {
            draw_template(&mut svg, t, CELL, oy);
        }
    }
    let _ = writeln!(
        svg,
        r#"<text x="4" y="{:.0}" font-size="12" font-family="sans-serif">left: glyph (grey), strokes found, skeleton, registered medians (dashed), outline samples by stroke{} · right: template</text>"#,
        h - 8.0,
        if truths.is_empty() {
            ""
        } else {
            ", true outline of a stroke found wrong (thick dashed)"
        }
    );
    svg.push_str("</svg>\n");
    svg
}
