//! Writing a complete TrueType font (write-fonts): head, hhea, maxp, OS/2, hmtx, cmap (format 4),
//! name, post (v3), glyf/loca, and vhea/vmtx when vertical metrics are given.
//!
//! Glyphs come in as kurbo paths in font units. Cubic segments are converted to quadratic
//! splines within [`CUBIC_TOLERANCE`]; contours are put in TrueType direction (outer contours
//! clockwise in y-up space). The tables write-fonts does not compute (maxp maxima, hhea extents,
//! head bbox, OS/2 averages and character range) are computed here.

use crate::error::{Error, GlyphError, Result};
use kurbo::{BezPath, PathEl, Shape};
use write_fonts::tables::cmap::Cmap;
use write_fonts::tables::glyf::{Bbox, GlyfLocaBuilder, Glyph as WGlyph, SimpleGlyph};
use write_fonts::tables::head::{Flags, Head, MacStyle};
use write_fonts::tables::hhea::Hhea;
use write_fonts::tables::hmtx::Hmtx;
use write_fonts::tables::maxp::Maxp;
use write_fonts::tables::name::{Name, NameRecord};
use write_fonts::tables::os2::{Os2, SelectionFlags};
use write_fonts::tables::post::Post;
use write_fonts::tables::vhea::Vhea;
use write_fonts::tables::vmtx::{LongMetric, Vmtx};
use write_fonts::types::{
    FWord, Fixed, GlyphId, LongDateTime, NameId, Tag, UfWord, Version16Dot16,
};
use write_fonts::FontBuilder;

/// Maximum distance, in font units, between a cubic and the quadratic spline that replaces it.
pub const CUBIC_TOLERANCE: f64 = 0.1;

/// One output glyph.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OutGlyph {
    /// Outline in font units; any contour direction (it is normalised), cubics allowed.
    pub path: BezPath,
    pub advance: u16,
    /// Vertical advance and vertical origin y, when the font has vertical metrics.
    pub vertical: Option<(u16, i16)>,
}

impl From<crate::input::Glyph> for OutGlyph {
    fn from(g: crate::input::Glyph) -> OutGlyph {
        OutGlyph {
            path: g.path,
            advance: g.advance,
            vertical: g.vertical,
        }
    }
}

impl OutGlyph {
    /// The glyph scaled by `k` (outline, advances and vertical origin).
    pub fn scaled(&self, k: f64) -> OutGlyph {
        let mut path = self.path.clone();
        path.apply_affine(kurbo::Affine::scale(k));
        let u = |v: u16| (v as f64 * k).round().clamp(0.0, 65535.0) as u16;
        OutGlyph {
            path,
            advance: u(self.advance),
            vertical: self
                .vertical
                .map(|(a, o)| (u(a), (o as f64 * k).round().clamp(-32768.0, 32767.0) as i16)),
        }
    }
}

/// Font-wide values for the output.
#[derive(Debug, Clone, PartialEq)]
pub struct FontMeta {
    pub family: String,
    pub subfamily: String,
    pub version: String,
    pub copyright: String,
    pub license: Option<String>,
    pub license_url: Option<String>,
    pub upem: u16,
    /// hhea ascender, descender, line gap.
    pub hhea: (i16, i16, i16),
    /// OS/2 typo ascender, descender, line gap.
    pub typo: (i16, i16, i16),
    pub win: (u16, u16),
    pub weight: u16,
    pub fs_type: u16,
    pub x_height: i16,
    pub cap_height: i16,
    /// vhea ascender, descender, line gap; `Some` writes vhea and vmtx.
    pub vertical: Option<(i16, i16, i16)>,
    pub created: i64,
    pub modified: i64,
    /// Further name records (id ≥ 256: axis and instance names of a variable font).
    pub extra_names: Vec<(u16, String)>,
}

/// Converts a path to lines and quadratics only, in TrueType contour direction, on the integer
/// grid ([`to_quadratic`], then [`snap_to_grid`]).
pub fn to_truetype_path(path: &BezPath) -> BezPath {
    snap_to_grid(&to_quadratic(path))
}

/// Converts cubic segments to quadratic splines within [`CUBIC_TOLERANCE`] and puts contours in
/// TrueType direction (outer clockwise). Coordinates are not rounded.
pub fn to_quadratic(path: &BezPath) -> BezPath {
    let mut out = BezPath::new();
    let mut last = kurbo::Point::ZERO;
    for el in path.elements() {
        match *el {
            PathEl::CurveTo(c1, c2, p) => {
                let cubic = kurbo::CubicBez::new(last, c1, c2, p);
                match cubic.approx_spline(CUBIC_TOLERANCE) {
                    Some(spline) => {
                        for q in spline.to_quads() {
                            out.quad_to(q.p1, q.p2);
                        }
                    }
                    None => {
                        for (_, _, q) in cubic.to_quads(CUBIC_TOLERANCE) {
                            out.quad_to(q.p1, q.p2);
                        }
                    }
                }
                last = p;
            }
            other => {
                if let Some(p) = other.end_point() {
                    last = p;
                }
                out.push(other);
            }
        }
    }
    // Outer contours clockwise: if the glyph as a whole winds counter-clockwise, reverse it.
    if out.area() > 0.0 {
        out = out.reverse_subpaths();
    }
    out
}

/// Rounds a line/quadratic path to integer coordinates the way that moves its area least.
///
/// Plain rounding moves each off-curve point up to half a unit in any direction; for a thin
/// glyph that is a visible share of its area. Here each off-curve point goes to the one of its
/// four grid neighbours that moves the curve least along the curve's normal (a move along the
/// curve costs almost no area); an on-curve point that is the midpoint of two off-curve points
/// stays their exact midpoint, so TrueType implies it and it is never rounded at all, and any
/// other on-curve point goes to the neighbour that moves its two sides least.
pub fn snap_to_grid(path: &BezPath) -> BezPath {
    let mut out = BezPath::new();
    let els = path.elements();
    let mut i = 0;
    while i < els.len() {
        let PathEl::MoveTo(start) = els[i] else {
            i += 1;
            continue;
        };
        let mut j = i + 1;
        while j < els.len() && !matches!(els[j], PathEl::MoveTo(_)) {
            j += 1;
        }
        snap_subpath(start, &els[i + 1..j], &mut out);
        i = j;
    }
    out
}

fn snap_subpath(start: kurbo::Point, els: &[PathEl], out: &mut BezPath) {
    use kurbo::{Point, Vec2};
    let closed = matches!(els.last(), Some(PathEl::ClosePath));
    let segs: Vec<PathEl> = els
        .iter()
        .copied()
        .filter(|e| !matches!(e, PathEl::ClosePath))
        .collect();
    let n = segs.len();
    let ctrl = |k: usize| match segs[k] {
        PathEl::QuadTo(c, _) => Some(c),
        _ => None,
    };
    let end = |k: usize| segs[k].end_point().unwrap_or(start);
    // The unit normal of a direction; zero for none.
    let normal_of = |d: Vec2| {
        if d.hypot2() > 1e-12 {
            Vec2::new(-d.y, d.x).normalize()
        } else {
            Vec2::ZERO
        }
    };
    // Off-curve points, each moved to its best grid neighbour across its chord.
    let mut snapped: Vec<Option<Point>> = vec![None; n];
    for k in 0..n {
        if let Some(c) = ctrl(k) {
            let p0 = if k == 0 { start } else { end(k - 1) };
            let d = end(k) - p0;
            let d = if d.hypot2() > 1e-12 { d } else { c - p0 };
            snapped[k] = Some(nearest_grid_point(c, &[normal_of(d)]));
        }
    }
    // Each remaining on-curve point goes to the grid neighbour that moves its two sides least
    // along their normals: along a smooth curve that is a move along the curve; at a corner of
    // two axis-aligned sides, plain rounding.
    // The points before and after the on-curve point ending segment k (for k = n: the start),
    // in the contour's sequence of on- and off-curve points.
    let before = |k: usize| ctrl(k).unwrap_or(if k == 0 { start } else { end(k - 1) });
    let after = |k: usize| ctrl(k).unwrap_or(end(k));
    // Whether the last segment ends on the start (else a closed contour's last side is the
    // line back to it).
    let returns = closed && n > 0 && end(n - 1) == start;
    let snap_on = |k: usize| -> Point {
        let p = if k == n { start } else { end(k) };
        let prev = if k < n {
            Some(before(k))
        } else if returns {
            Some(before(n - 1))
        } else if closed && n > 0 {
            Some(end(n - 1))
        } else {
            None
        };
        let next = if k == n || (returns && k + 1 == n) {
            (n > 0).then(|| after(0))
        } else if k + 1 < n {
            Some(after(k + 1))
        } else if closed {
            Some(start)
        } else {
            None
        };
        let normals = [
            prev.map_or(Vec2::ZERO, |q| normal_of(p - q)),
            next.map_or(Vec2::ZERO, |q| normal_of(q - p)),
        ];
        nearest_grid_point(p, &normals)
    };
    // An on-curve point between two off-curve points that is their midpoint stays implied.
    let implied = |k: usize| -> Option<Point> {
        let next = if k + 1 < n {
            k + 1
        } else if closed {
            0
        } else {
            return None;
        };
        let (Some(c0), Some(c1)) = (ctrl(k), ctrl(next)) else {
            return None;
        };
        let p = end(k);
        ((p - c0.midpoint(c1)).hypot() < 1e-6)
            .then(|| snapped[k].unwrap().midpoint(snapped[next].unwrap()))
    };
    let first = if returns { implied(n - 1) } else { None };
    let start_point = first.unwrap_or_else(|| snap_on(n));
    out.move_to(start_point);
    for k in 0..n {
        let p = if closed && k == n - 1 && end(k) == start {
            start_point
        } else {
            implied(k).unwrap_or_else(|| snap_on(k))
        };
        match (segs[k], snapped[k]) {
            (PathEl::QuadTo(..), Some(c)) => out.quad_to(c, p),
            _ => out.line_to(p),
        }
    }
    if closed {
        out.close_path();
    }
}

/// The one of `p`'s four grid neighbours that moves it least along `normals` (summed; a zero
/// normal counts for nothing), a plain distance breaking ties; plain rounding where every
/// normal is zero.
fn nearest_grid_point(p: kurbo::Point, normals: &[kurbo::Vec2]) -> kurbo::Point {
    use kurbo::Point;
    if normals.iter().all(|n| n.hypot2() == 0.0) {
        return p.round();
    }
    let (fx, fy) = (p.x.floor(), p.y.floor());
    let mut best = (f64::INFINITY, p.round());
    for (x, y) in [
        (fx, fy),
        (fx + 1.0, fy),
        (fx, fy + 1.0),
        (fx + 1.0, fy + 1.0),
    ] {
        let q = Point::new(x, y);
        let cost =
            normals.iter().map(|n| (q - p).dot(*n).abs()).sum::<f64>() + 1e-3 * (q - p).hypot();
        if cost < best.0 {
            best = (cost, q);
        }
    }
    best.1
}

/// How many points (on- and off-curve, implied on-curve points left out) a glyph with this
/// outline has once written.
pub fn point_count(path: &BezPath) -> usize {
    match simple_glyph(0, path) {
        Ok(WGlyph::Simple(g)) => g.contours.iter().map(|c| c.len()).sum(),
        _ => 0,
    }
}

/// The glyf form of a path in font units (cubics to quadratics, TrueType direction, rounded);
/// `Empty` for a path without contours.
pub fn simple_glyph(gid: u16, path: &BezPath) -> Result<WGlyph, GlyphError> {
    if path.elements().is_empty() {
        return Ok(WGlyph::Empty);
    }
    let tt = to_truetype_path(path);
    let mut g = SimpleGlyph::from_bezpath(&tt).map_err(|e| GlyphError::Unwritable {
        gid,
        reason: format!("{e:?}"),
    })?;
    g.recompute_bounding_box();
    if g.contours.is_empty() {
        return Ok(WGlyph::Empty);
    }
    Ok(WGlyph::Simple(g))
}

fn name_records(meta: &FontMeta) -> Vec<NameRecord> {
    let postscript: String = format!("{}-{}", meta.family, meta.subfamily)
        .chars()
        .filter(|c| c.is_ascii_alphanumeric() || *c == '-')
        .take(63)
        .collect();
    let postscript = if postscript.trim_matches('-').is_empty() {
        "zimorph-Regular".to_string()
    } else {
        postscript
    };
    let mut entries: Vec<(u16, String)> = vec![
        (0, meta.copyright.clone()),
        (1, meta.family.clone()),
        (2, meta.subfamily.clone()),
        (3, format!("{};{}", postscript, meta.version)),
        (4, format!("{} {}", meta.family, meta.subfamily)),
        (5, format!("Version {}", meta.version)),
        (6, postscript),
    ];
    if let Some(l) = &meta.license {
        entries.push((13, l.clone()));
    }
    if let Some(u) = &meta.license_url {
        entries.push((14, u.clone()));
    }
    entries.extend(meta.extra_names.iter().cloned());
    let mut records: Vec<NameRecord> = entries
        .into_iter()
        .filter(|(_, s)| !s.is_empty())
        .map(|(id, s)| NameRecord::new(3, 1, 0x409, NameId::new(id), s.into()))
        .collect();
    records.sort_by_key(|r| (r.platform_id, r.encoding_id, r.language_id, r.name_id));
    records
}

/// Builds the font. Glyph 0 is `.notdef` and must be the first entry of `glyphs`; `cmap` maps
/// characters to indices into `glyphs`.
pub fn build_font(meta: &FontMeta, glyphs: &[OutGlyph], cmap: &[(char, u16)]) -> Result<Vec<u8>> {
    let written = glyphs
        .iter()
        .enumerate()
        .map(|(gid, g)| simple_glyph(gid as u16, &g.path))
        .collect::<std::result::Result<Vec<_>, _>>()
        .map_err(|e| Error::Build(e.to_string()))?;
    let metrics: Vec<Metrics> = glyphs
        .iter()
        .map(|g| Metrics {
            advance: g.advance,
            vertical: g.vertical,
        })
        .collect();
    assemble(meta, &metrics, &written, cmap, &[])
}

/// The advance and vertical metrics of one glyph.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Metrics {
    pub advance: u16,
    /// Vertical advance and vertical origin (top), where the font has vertical metrics.
    pub vertical: Option<(u16, i16)>,
}

/// Builds the font from glyphs already in glyf form (`glyphs[i]` with `metrics[i]`), adding
/// `extra` tables as they are (fvar, gvar, STAT of a variable font).
pub fn assemble(
    meta: &FontMeta,
    metrics: &[Metrics],
    written: &[WGlyph],
    cmap: &[(char, u16)],
    extra: &[(Tag, Vec<u8>)],
) -> Result<Vec<u8>> {
    let err = |e: String| Error::Build(e);
    if written.is_empty() || written.len() > u16::MAX as usize || metrics.len() != written.len() {
        return Err(err(format!(
            "a font needs 1 to 65535 glyphs, got {} (with {} metrics)",
            written.len(),
            metrics.len()
        )));
    }
    let glyphs = metrics;
    let mut builder = GlyfLocaBuilder::new();
    let mut bbox: Option<Bbox> = None;
    let (mut max_points, mut max_contours) = (0u16, 0u16);
    let mut lsbs = Vec::with_capacity(glyphs.len());
    let mut extents = Vec::with_capacity(glyphs.len());
    for (gid, wg) in written.iter().enumerate() {
        match wg {
            WGlyph::Simple(s) => {
                let points: usize = s.contours.iter().map(|c| c.len()).sum();
                max_points = max_points.max(points.min(u16::MAX as usize) as u16);
                max_contours = max_contours.max(s.contours.len().min(u16::MAX as usize) as u16);
                let b = s.bbox;
                bbox = Some(match bbox {
                    None => b,
                    Some(a) => Bbox {
                        x_min: a.x_min.min(b.x_min),
                        y_min: a.y_min.min(b.y_min),
                        x_max: a.x_max.max(b.x_max),
                        y_max: a.y_max.max(b.y_max),
                    },
                });
                lsbs.push(b.x_min);
                extents.push(Some((b.x_min, b.x_max, b.y_min, b.y_max)));
            }
            _ => {
                lsbs.push(0);
                extents.push(None);
            }
        }
        match wg {
            WGlyph::Simple(s) => builder.add_glyph(s),
            _ => builder.add_glyph(&WGlyph::Empty),
        }
        .map_err(|e| err(format!("glyph {gid}: {e:?}")))?;
    }
    let (glyf, loca, loca_format) = builder.build();
    let bbox = bbox.unwrap_or_default();
    let num_glyphs = glyphs.len() as u16;

    let mut head = Head::new(
        Fixed::from_f64(1.0),
        0,
        Flags::BASELINE_AT_Y_0 | Flags::LSB_AT_X_0,
        meta.upem,
        LongDateTime::new(meta.created),
        LongDateTime::new(meta.modified),
        bbox.x_min,
        bbox.y_min,
        bbox.x_max,
        bbox.y_max,
        MacStyle::empty(),
        8,
        loca_format as i16,
    );
    head.font_direction_hint = 2;

    let advance_max = glyphs.iter().map(|g| g.advance).max().unwrap_or(0);
    let mut min_lsb = i16::MAX;
    let mut min_rsb = i16::MAX;
    let mut max_extent = i16::MIN;
    for (g, e) in glyphs.iter().zip(&extents) {
        if let Some((x0, x1, _, _)) = e {
            min_lsb = min_lsb.min(*x0);
            min_rsb = min_rsb.min((g.advance as i32 - *x1 as i32).clamp(-32768, 32767) as i16);
            max_extent = max_extent.max(*x1);
        }
    }
    if max_extent == i16::MIN {
        (min_lsb, min_rsb, max_extent) = (0, 0, 0);
    }
    let hhea = Hhea::new(
        FWord::new(meta.hhea.0),
        FWord::new(meta.hhea.1),
        FWord::new(meta.hhea.2),
        UfWord::new(advance_max),
        FWord::new(min_lsb),
        FWord::new(min_rsb),
        FWord::new(max_extent),
        1,
        0,
        0,
        num_glyphs,
    );
    let hmtx = Hmtx::new(
        glyphs
            .iter()
            .zip(&lsbs)
            .map(|(g, &lsb)| LongMetric::new(g.advance, lsb))
            .collect(),
        Vec::new(),
    );
    let mut maxp = Maxp::new(num_glyphs);
    maxp.max_points = Some(max_points);
    maxp.max_contours = Some(max_contours);
    maxp.max_composite_points = Some(0);
    maxp.max_composite_contours = Some(0);
    maxp.max_zones = Some(2);
    maxp.max_twilight_points = Some(0);
    maxp.max_storage = Some(0);
    maxp.max_function_defs = Some(0);
    maxp.max_instruction_defs = Some(0);
    maxp.max_stack_elements = Some(0);
    maxp.max_size_of_instructions = Some(0);
    maxp.max_component_elements = Some(0);
    maxp.max_component_depth = Some(0);

    let mut mappings: Vec<(char, GlyphId)> = Vec::with_capacity(cmap.len());
    for &(ch, gid) in cmap {
        if gid as usize >= glyphs.len() {
            return Err(err(format!(
                "cmap maps U+{:04X} to missing glyph {gid}",
                ch as u32
            )));
        }
        mappings.push((ch, GlyphId::new(gid as u32)));
    }
    let cmap_table =
        Cmap::from_mappings(mappings.iter().copied()).map_err(|e| err(format!("{e:?}")))?;
    let first_char = cmap
        .iter()
        .map(|c| c.0 as u32)
        .min()
        .unwrap_or(0)
        .min(0xFFFF) as u16;
    let last_char = cmap
        .iter()
        .map(|c| c.0 as u32)
        .max()
        .unwrap_or(0)
        .min(0xFFFF) as u16;

    let widths: Vec<u32> = glyphs
        .iter()
        .map(|g| g.advance as u32)
        .filter(|&a| a > 0)
        .collect();
    let avg = if widths.is_empty() {
        0
    } else {
        widths.iter().sum::<u32>() / widths.len() as u32
    };
    let (u1, u2, u3) = unicode_ranges(cmap.iter().map(|c| c.0));
    let os2 = Os2 {
        x_avg_char_width: avg.min(i16::MAX as u32) as i16,
        us_weight_class: meta.weight.clamp(1, 1000),
        us_width_class: 5,
        fs_type: meta.fs_type,
        y_subscript_x_size: (meta.upem as i32 * 65 / 100) as i16,
        y_subscript_y_size: (meta.upem as i32 * 60 / 100) as i16,
        y_subscript_x_offset: 0,
        y_subscript_y_offset: (meta.upem as i32 * 7 / 100) as i16,
        y_superscript_x_size: (meta.upem as i32 * 65 / 100) as i16,
        y_superscript_y_size: (meta.upem as i32 * 60 / 100) as i16,
        y_superscript_x_offset: 0,
        y_superscript_y_offset: (meta.upem as i32 * 35 / 100) as i16,
        y_strikeout_size: (meta.upem as i32 / 20) as i16,
        y_strikeout_position: (meta.upem as i32 * 22 / 100) as i16,
        s_family_class: 0,
        panose_10: [0; 10],
        ul_unicode_range_1: u1,
        ul_unicode_range_2: u2,
        ul_unicode_range_3: u3,
        ul_unicode_range_4: 0,
        ach_vend_id: Tag::new(b"NONE"),
        fs_selection: SelectionFlags::REGULAR | SelectionFlags::USE_TYPO_METRICS,
        us_first_char_index: first_char,
        us_last_char_index: last_char,
        s_typo_ascender: meta.typo.0,
        s_typo_descender: meta.typo.1,
        s_typo_line_gap: meta.typo.2,
        us_win_ascent: meta.win.0,
        us_win_descent: meta.win.1,
        // Bit 18: Chinese Simplified (GB2312 / code page 936).
        ul_code_page_range_1: Some(1 << 18),
        ul_code_page_range_2: Some(0),
        sx_height: Some(meta.x_height),
        s_cap_height: Some(meta.cap_height),
        us_default_char: Some(0),
        us_break_char: Some(32),
        us_max_context: Some(0),
        us_lower_optical_point_size: None,
        us_upper_optical_point_size: None,
    };
    let name = Name::new(name_records(meta));
    let post = Post {
        version: Version16Dot16::VERSION_3_0,
        underline_position: FWord::new(-(meta.upem as i32 / 10) as i16),
        underline_thickness: FWord::new((meta.upem as i32 / 20) as i16),
        ..Post::default()
    };

    let mut fb = FontBuilder::new();
    let add = |e: write_fonts::BuilderError| err(format!("{e:?}"));
    fb.add_table(&head).map_err(add)?;
    fb.add_table(&hhea).map_err(add)?;
    fb.add_table(&maxp).map_err(add)?;
    fb.add_table(&os2).map_err(add)?;
    fb.add_table(&hmtx).map_err(add)?;
    fb.add_table(&cmap_table).map_err(add)?;
    fb.add_table(&name).map_err(add)?;
    fb.add_table(&post).map_err(add)?;
    fb.add_table(&glyf).map_err(add)?;
    fb.add_table(&loca).map_err(add)?;
    for (tag, data) in extra {
        fb.add_raw(*tag, data.as_slice());
    }
    if let Some((asc, desc, gap)) = meta.vertical {
        let mut min_tsb = i16::MAX;
        let mut min_bsb = i16::MAX;
        let mut max_y_extent = i16::MIN;
        let mut metrics = Vec::with_capacity(glyphs.len());
        for (g, e) in glyphs.iter().zip(&extents) {
            let (adv, origin) = g.vertical.unwrap_or((meta.upem, meta.hhea.0));
            let tsb = match e {
                Some((_, _, y0, y1)) => {
                    let tsb = (origin as i32 - *y1 as i32).clamp(-32768, 32767) as i16;
                    let bsb = (adv as i32 - tsb as i32 - (*y1 as i32 - *y0 as i32))
                        .clamp(-32768, 32767) as i16;
                    min_tsb = min_tsb.min(tsb);
                    min_bsb = min_bsb.min(bsb);
                    max_y_extent = max_y_extent
                        .max((tsb as i32 + (*y1 as i32 - *y0 as i32)).clamp(-32768, 32767) as i16);
                    tsb
                }
                None => 0,
            };
            metrics.push(LongMetric::new(adv, tsb));
        }
        if max_y_extent == i16::MIN {
            (min_tsb, min_bsb, max_y_extent) = (0, 0, 0);
        }
        let vhea = Vhea {
            version: Version16Dot16::VERSION_1_1,
            ascender: FWord::new(asc),
            descender: FWord::new(desc),
            line_gap: FWord::new(gap),
            advance_height_max: UfWord::new(metrics.iter().map(|m| m.advance).max().unwrap_or(0)),
            min_top_side_bearing: FWord::new(min_tsb),
            min_bottom_side_bearing: FWord::new(min_bsb),
            y_max_extent: FWord::new(max_y_extent),
            caret_slope_rise: 0,
            caret_slope_run: 1,
            caret_offset: 0,
            number_of_long_ver_metrics: num_glyphs,
        };
        let vmtx = Vmtx::new(metrics, Vec::new());
        fb.add_table(&vhea).map_err(add)?;
        fb.add_table(&vmtx).map_err(add)?;
    }
    Ok(fb.build())
}

/// OS/2 ulUnicodeRange bits for the blocks GB2312 fonts cover.
fn unicode_ranges(chars: impl Iterator<Item = char>) -> (u32, u32, u32) {
    const RANGES: &[(u32, u32, u32)] = &[
        (0x0000, 0x007F, 0),
        (0x0080, 0x00FF, 1),
        (0x0100, 0x017F, 2),
        (0x0250, 0x02AF, 4),
        (0x02B0, 0x02FF, 5),
        (0x0370, 0x03FF, 7),
        (0x0400, 0x04FF, 9),
        (0x2000, 0x206F, 31),
        (0x20A0, 0x20CF, 33),
        (0x2100, 0x214F, 34),
        (0x2150, 0x218F, 35),
        (0x2190, 0x21FF, 36),
        (0x2200, 0x22FF, 37),
        (0x2300, 0x23FF, 38),
        (0x2460, 0x24FF, 40),
        (0x2500, 0x257F, 43),
        (0x25A0, 0x25FF, 45),
        (0x2600, 0x26FF, 46),
        (0x3000, 0x303F, 48),
        (0x3040, 0x309F, 49),
        (0x30A0, 0x30FF, 50),
        (0x3100, 0x312F, 51),
        (0x3200, 0x32FF, 54),
        (0x4E00, 0x9FFF, 59),
        (0xFF00, 0xFFEF, 68),
    ];
    let mut bits = [0u32; 3];
    for c in chars {
        let c = c as u32;
        if let Some(&(_, _, bit)) = RANGES.iter().find(|(lo, hi, _)| (*lo..=*hi).contains(&c)) {
            bits[(bit / 32) as usize] |= 1 << (bit % 32);
        }
    }
    (bits[0], bits[1], bits[2])
}

impl FontMeta {
    /// The same font at another units-per-em: every metric scaled by `upem / self.upem`.
    pub fn rescaled(&self, upem: u16) -> FontMeta {
        let k = upem as f64 / self.upem as f64;
        let i = |v: i16| (v as f64 * k).round().clamp(-32768.0, 32767.0) as i16;
        let u = |v: u16| (v as f64 * k).round().clamp(0.0, 65535.0) as u16;
        FontMeta {
            upem,
            hhea: (i(self.hhea.0), i(self.hhea.1), i(self.hhea.2)),
            typo: (i(self.typo.0), i(self.typo.1), i(self.typo.2)),
            win: (u(self.win.0), u(self.win.1)),
            x_height: i(self.x_height),
            cap_height: i(self.cap_height),
            vertical: self.vertical.map(|(a, d, g)| (i(a), i(d), i(g))),
            ..self.clone()
        }
    }

    /// Font-wide values taken from one input font, under a new family name.
    pub fn from_info(info: &crate::input::FontInfo, family: &str) -> FontMeta {
        let (asc, desc, gap) = info.hhea;
        FontMeta {
            family: family.to_string(),
            subfamily: "Regular".into(),
            version: format!("1.000; zimorph {}", env!("CARGO_PKG_VERSION")),
            copyright: info.copyright.clone().unwrap_or_default(),
            license: info.license.clone(),
            license_url: info.license_url.clone(),
            upem: info.upem,
            hhea: info.hhea,
            typo: info.typo.unwrap_or((asc, desc, gap)),
            win: info.win.unwrap_or((asc.max(0) as u16, desc.unsigned_abs())),
            weight: info.weight,
            fs_type: info.fs_type,
            x_height: info.x_height.unwrap_or((info.upem as i32 / 2) as i16),
            cap_height: info
                .cap_height
                .unwrap_or((info.upem as i32 * 7 / 10) as i16),
            vertical: info.vertical.map(|v| (v.ascender, v.descender, v.line_gap)),
            created: info.created,
            modified: info.modified,
            extra_names: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kurbo::{Point, Vec2};

    fn on_curve_points(path: &BezPath) -> Vec<Point> {
        path.elements()
            .iter()
            .filter_map(|e| e.end_point())
            .collect()
    }

    /// An on-curve point along a straight diagonal side moves along the side, not across it;
    /// the corners of an axis-aligned box round plainly.
    #[test]
    fn on_curve_points_snap_along_their_sides() {
        let mut p = BezPath::new();
        p.move_to((0.0, 0.0));
        p.line_to((10.4, 10.6)); // the middle of the side from (0, 0) to (20.8, 21.2)
        p.line_to((20.8, 21.2));
        p.line_to((20.8, 0.0));
        p.close_path();
        let snapped = on_curve_points(&snap_to_grid(&p));
        let side = Vec2::new(20.8, 21.2).normalize();
        let normal = Vec2::new(-side.y, side.x);
        let across = |q: Point| (q - Point::new(10.4, 10.6)).dot(normal).abs();
        let plain = Point::new(10.4, 10.6).round();
        assert!(
            across(snapped[1]) < 0.5 * across(plain),
            "{:?} moves {} across the side, plain rounding {}",
            snapped[1],
            across(snapped[1]),
            across(plain)
        );
        let mut b = BezPath::new();
        b.move_to((0.4, 0.6));
        b.line_to((10.4, 0.6));
        b.line_to((10.4, 20.6));
        b.line_to((0.4, 20.6));
        b.close_path();
        let corners = on_curve_points(&snap_to_grid(&b));
        let plain: Vec<Point> = on_curve_points(&b).iter().map(|q| q.round()).collect();
        assert_eq!(corners, plain);
    }
}
