//! Placement: a per-font affine map from font units into the template box (the 1024-unit box of
//! the stroke data, y up, y from −124 to 900), and back.
//!
//! Vertical metrics are not trusted (Fandol's ink sits ~85 units below its own metrics). Instead
//! the map is estimated from ink statistics: the median ink box of the font's GB2312 hanzi (the
//! median of each side separately) is mapped onto the median ink box of the templates,
//! [`TEMPLATE_INK_BOX`]. Scale may differ in x and y; what remains is left to the affine stage of
//! registration.

use crate::charset;
use crate::input::Font;
use kurbo::{Affine, Rect, Shape};

/// Median ink box of the GB2312 templates (equivalently of AR PL KaitiM GB, whose units are the
/// template box), measured over all 6763 hanzi. A test checks it against the templates.
pub const TEMPLATE_INK_BOX: Rect = Rect::new(78.0, -27.0, 939.0, 828.0);

/// Fewer hanzi than this and ink statistics are not trusted.
const MIN_SAMPLES: usize = 8;
/// At most this many hanzi are measured (evenly spread over GB2312); enough for a stable median.
const MAX_SAMPLES: usize = 1200;

/// How a placement was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Basis {
    /// From the median ink box of this many hanzi.
    InkStatistics { hanzi: usize },
    /// The font has too few hanzi: scaled by units per em, centred on the em box.
    UnitsPerEm,
}

/// The map between one font's units and the template box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    pub to_box: Affine,
    pub basis: Basis,
    /// The font's median ink box in font units (where measured).
    pub ink_box: Option<Rect>,
}

impl Placement {
    /// The inverse map, template box to font units.
    pub fn to_font(&self) -> Affine {
        self.to_box.inverse()
    }

    /// Estimates the placement of `font` from the ink boxes of its GB2312 hanzi.
    pub fn estimate(font: &Font) -> Placement {
        let present: Vec<u16> = charset::gb2312_hanzi()
            .filter_map(|c| font.glyph_index(c))
            .collect();
        let step = present.len().div_ceil(MAX_SAMPLES).max(1);
        let mut boxes: Vec<Rect> = present
            .iter()
            .step_by(step)
            .filter_map(|&gid| font.glyph(gid).ok())
            .filter(|g| !g.path.elements().is_empty())
            .map(|g| g.path.bounding_box())
            .filter(|b| b.width() > 0.0 && b.height() > 0.0)
            .collect();
        if boxes.len() < MIN_SAMPLES {
            let s = 1024.0 / font.info.upem as f64;
            // Centre the em box (baseline-relative: descender at −124 for a 1024 em).
            return Placement {
                to_box: Affine::new([s, 0.0, 0.0, s, 0.0, 0.0]),
                basis: Basis::UnitsPerEm,
                ink_box: None,
            };
        }
        let ink = median_box(&mut boxes);
        Placement {
            to_box: map_rect(ink, TEMPLATE_INK_BOX),
            basis: Basis::InkStatistics { hanzi: boxes.len() },
            ink_box: Some(ink),
        }
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The box whose sides are the medians of the boxes' sides.
pub fn median_box(boxes: &mut [Rect]) -> Rect {
    let side = |f: fn(&Rect) -> f64| median(&mut boxes.iter().map(f).collect::<Vec<_>>());
    Rect::new(
        side(|r| r.x0),
        side(|r| r.y0),
        side(|r| r.x1),
        side(|r| r.y1),
    )
}

/// The axis-aligned affine map taking rectangle `from` onto `to`.
pub fn map_rect(from: Rect, to: Rect) -> Affine {
    let sx = to.width() / from.width();
    let sy = to.height() / from.height();
    Affine::new([sx, 0.0, 0.0, sy, to.x0 - sx * from.x0, to.y0 - sy * from.y0])
}

#[cfg(test)]
mod tests {
    use super::*;
    use kurbo::Point;

    #[test]
    fn map_rect_and_inverse() {
        let a = Rect::new(0.0, -100.0, 1000.0, 900.0);
        let m = map_rect(a, TEMPLATE_INK_BOX);
        let p = m * Point::new(0.0, -100.0);
        assert!((p - Point::new(TEMPLATE_INK_BOX.x0, TEMPLATE_INK_BOX.y0)).hypot() < 1e-9);
        let q = m.inverse() * (m * Point::new(123.0, 456.0));
        assert!((q - Point::new(123.0, 456.0)).hypot() < 1e-9);
    }
}
