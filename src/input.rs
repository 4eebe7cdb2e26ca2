//! Reading fonts: a font argument (`path` or `path.ttc#N`), its bytes, and its glyphs as kurbo
//! curves in font units (ttf-parser; TrueType glyf with composites flattened, CFF and CFF2).
//!
//! Fonts are not trusted. A font that cannot be parsed at all is an [`Error`] naming the file; a
//! single glyph that cannot be read is a [`GlyphError`] for that glyph. Nothing here panics on font
//! data.

use crate::error::{Error, GlyphError, Result};
use kurbo::{Affine, BezPath, Point, Shape};
use std::path::{Path, PathBuf};
use ttf_parser::{name_id, Face, GlyphId, OutlineBuilder, PlatformId};

/// A font argument: a file and the face within it (0 for a plain font file).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FontSpec {
    pub path: PathBuf,
    pub index: u32,
}

impl FontSpec {
    /// Parses `PATH` or `PATH#N`. A path that exists as written wins over a `#N` suffix, so a
    /// file whose name contains `#` still works.
    pub fn parse(arg: &str) -> Result<Self> {
        if let Some((path, n)) = arg.rsplit_once('#') {
            if !Path::new(arg).exists() {
                let index = n.parse::<u32>().map_err(|_| Error::FontSpec {
                    arg: arg.to_string(),
                    reason: format!("{n:?} is not a face index"),
                })?;
                return Ok(FontSpec {
                    path: PathBuf::from(path),
                    index,
                });
            }
        }
        Ok(FontSpec {
            path: PathBuf::from(arg),
            index: 0,
        })
    }
}

impl std::fmt::Display for FontSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.index == 0 {
            write!(f, "{}", self.path.display())
        } else {
            write!(f, "{}#{}", self.path.display(), self.index)
        }
    }
}

/// The bytes of a font file, read once. [`Font::parse`] borrows them.
#[derive(Debug, Clone)]
pub struct FontFile {
    pub spec: FontSpec,
    pub data: Vec<u8>,
}

impl FontFile {
    pub fn read(spec: &FontSpec) -> Result<Self> {
        let data = std::fs::read(&spec.path).map_err(|source| Error::Read {
            path: spec.path.clone(),
            source,
        })?;
        Ok(FontFile {
            spec: spec.clone(),
            data,
        })
    }

    /// Reads the file named by a font argument (`PATH` or `PATH#N`).
    pub fn open(arg: &str) -> Result<Self> {
        Self::read(&FontSpec::parse(arg)?)
    }
}

/// How a font stores its outlines.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum OutlineFormat {
    /// TrueType quadratic outlines (glyf), possibly composite.
    Glyf,
    /// PostScript cubic outlines (CFF or CFF2).
    Cff,
}

/// Vertical metrics of a font that has vhea/vmtx.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VerticalMetrics {
    pub ascender: i16,
    pub descender: i16,
    pub line_gap: i16,
}

/// What the writer needs to know about an input font besides its glyphs.
#[derive(Debug, Clone, PartialEq)]
pub struct FontInfo {
    pub family: String,
    pub copyright: Option<String>,
    pub license: Option<String>,
    pub license_url: Option<String>,
    pub upem: u16,
    pub format: OutlineFormat,
    /// hhea ascender, descender, line gap (raw values, not USE_TYPO_METRICS-adjusted).
    pub hhea: (i16, i16, i16),
    /// OS/2 typo ascender, descender, line gap, and win ascent, descent, where OS/2 exists.
    pub typo: Option<(i16, i16, i16)>,
    pub win: Option<(u16, u16)>,
    pub weight: u16,
    pub fs_type: u16,
    pub x_height: Option<i16>,
    pub cap_height: Option<i16>,
    pub vertical: Option<VerticalMetrics>,
    pub created: i64,
    pub modified: i64,
}

/// One glyph read from a font, in font units, y up.
#[derive(Debug, Clone, PartialEq)]
pub struct Glyph {
    pub gid: u16,
    /// The outline; empty for a blank glyph such as a space. Contour direction is the font's.
    pub path: BezPath,
    pub advance: u16,
    /// Vertical advance and vertical origin y (tsb + yMax), where the font has vmtx.
    pub vertical: Option<(u16, i16)>,
}

/// A parsed font face. Borrows the bytes of a [`FontFile`].
pub struct Font<'a> {
    pub file: &'a FontFile,
    pub face: Face<'a>,
    pub info: FontInfo,
    cff_scale: Option<Affine>,
}

fn face_names(data: &[u8], count: u32) -> String {
    (0..count)
        .map(|i| match Face::parse(data, i) {
            Ok(face) => format!(
                "#{i} {}",
                family_name(&face).unwrap_or_else(|| "(unnamed)".into())
            ),
            Err(_) => format!("#{i} (unreadable)"),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn name_string(face: &Face, id: u16) -> Option<String> {
    let mut best: Option<(u8, String)> = None;
    for name in face.names() {
        if name.name_id != id {
            continue;
        }
        let (rank, text) = if name.is_unicode() {
            let english = name.platform_id == PlatformId::Windows && name.language_id == 0x409;
            (if english { 0 } else { 1 }, name.to_string())
        } else if name.platform_id == PlatformId::Macintosh
            && name.encoding_id == 0
            && name.name.is_ascii()
        {
            (2, Some(String::from_utf8_lossy(name.name).into_owned()))
        } else {
            continue;
        };
        if let Some(text) = text.filter(|t| !t.trim().is_empty()) {
            if best.as_ref().is_none_or(|(r, _)| rank < *r) {
                best = Some((rank, text.trim().to_string()));
            }
        }
    }
    best.map(|(_, s)| s)
}

fn family_name(face: &Face) -> Option<String> {
    name_string(face, name_id::TYPOGRAPHIC_FAMILY).or_else(|| name_string(face, name_id::FAMILY))
}

impl<'a> Font<'a> {
    /// Parses the face named by the file's spec and checks that it has what zimorph needs:
    /// outlines (glyf, CFF or CFF2) and a Unicode character map.
    pub fn parse(file: &'a FontFile) -> Result<Self> {
        let path = &file.spec.path;
        let not_font = |reason: String| Error::NotAFont {
            path: path.clone(),
            reason,
        };
        let count = ttf_parser::fonts_in_collection(&file.data);
        if let Some(count) = count {
            if file.spec.index >= count {
                return Err(Error::FaceOutOfRange {
                    path: path.clone(),
                    index: file.spec.index,
                    count,
                    faces: face_names(&file.data, count),
                });
            }
        } else if file.spec.index != 0 {
            return Err(Error::FaceOutOfRange {
                path: path.clone(),
                index: file.spec.index,
                count: 1,
                faces: face_names(&file.data, 1),
            });
        }
        let face = Face::parse(&file.data, file.spec.index).map_err(|e| not_font(e.to_string()))?;
        let tables = face.tables();
        let format = if tables.glyf.is_some() {
            OutlineFormat::Glyf
        } else if tables.cff.is_some() || tables.cff2.is_some() {
            OutlineFormat::Cff
        } else {
            return Err(not_font("it has no glyf, CFF or CFF2 outlines".into()));
        };
        let has_unicode_cmap = tables
            .cmap
            .map(|c| c.subtables.into_iter().any(|s| s.is_unicode()))
            .unwrap_or(false);
        if !has_unicode_cmap {
            return Err(not_font("it has no Unicode character map (cmap)".into()));
        }
        let upem = face.units_per_em();
        if !(16..=16384).contains(&upem) {
            return Err(not_font(format!(
                "its units per em ({upem}) are out of range"
            )));
        }
        // CFF glyphs are in the space of the FontMatrix; ttf-parser does not apply it.
        let cff_scale = tables.cff.and_then(|cff| {
            let m = cff.matrix();
            let usual = (m.sx - 0.001).abs() < 1e-7
                && (m.sy - 0.001).abs() < 1e-7
                && m.kx == 0.0
                && m.ky == 0.0;
            (!usual && m.sx.is_finite() && m.sy.is_finite() && m.sx != 0.0 && m.sy != 0.0).then(
                || {
                    let k = upem as f64;
                    Affine::new([
                        m.sx as f64 * k,
                        m.ky as f64 * k,
                        m.kx as f64 * k,
                        m.sy as f64 * k,
                        m.tx as f64 * k,
                        m.ty as f64 * k,
                    ])
                },
            )
        });
        let hhea = tables.hhea;
        let os2 = tables.os2;
        let vertical = tables.vhea.map(|v| VerticalMetrics {
            ascender: v.ascender,
            descender: v.descender,
            line_gap: v.line_gap,
        });
        let info = FontInfo {
            family: family_name(&face).unwrap_or_else(|| {
                path.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default()
            }),
            copyright: name_string(&face, name_id::COPYRIGHT_NOTICE),
            license: name_string(&face, name_id::LICENSE),
            license_url: name_string(&face, name_id::LICENSE_URL),
            upem,
            format,
            hhea: (hhea.ascender, hhea.descender, hhea.line_gap),
            typo: os2.map(|o| {
                (
                    o.typographic_ascender(),
                    o.typographic_descender(),
                    o.typographic_line_gap(),
                )
            }),
            win: os2.map(|o| {
                (
                    o.windows_ascender().max(0) as u16,
                    o.windows_descender().unsigned_abs(),
                )
            }),
            weight: os2.map(|o| o.weight().to_number()).unwrap_or(400),
            fs_type: raw_table(&face, b"OS/2")
                .and_then(|t| t.get(8..10))
                .map(|b| u16::from_be_bytes([b[0], b[1]]))
                .unwrap_or(0),
            x_height: os2.and_then(|o| o.x_height()),
            cap_height: os2.and_then(|o| o.capital_height()),
            vertical,
            created: head_date(&face, 20),
            modified: head_date(&face, 28),
        };
        Ok(Font {
            file,
            face,
            info,
            cff_scale,
        })
    }

    /// The glyph the font maps `ch` to, if any (glyph 0 counts as missing).
    pub fn glyph_index(&self, ch: char) -> Option<u16> {
        self.face.glyph_index(ch).map(|g| g.0).filter(|&g| g != 0)
    }

    /// Number of glyphs in the font.
    pub fn num_glyphs(&self) -> u16 {
        self.face.number_of_glyphs()
    }

    /// Whether the font maps `ch` to a glyph.
    pub fn has_char(&self, ch: char) -> bool {
        self.glyph_index(ch).is_some()
    }

    /// Reads one glyph's outline and metrics. An empty outline (a space) is not an error.
    pub fn glyph(&self, gid: u16) -> Result<Glyph, GlyphError> {
        if gid >= self.face.number_of_glyphs() {
            return Err(GlyphError::Unreadable { gid });
        }
        let id = GlyphId(gid);
        let mut builder = PathSink::default();
        let outlined = self.face.outline_glyph(id, &mut builder);
        let mut path = builder.finish();
        if outlined.is_none() {
            // ttf-parser returns None both for blank glyphs and for broken ones; a broken one
            // usually leaves partial output behind, a blank one leaves nothing.
            if !path.elements().is_empty() {
                return Err(GlyphError::Unreadable { gid });
            }
            path = BezPath::new();
        }
        if let Some(m) = self.cff_scale {
            path.apply_affine(m);
        }
        let in_range = |p: Point| {
            p.x.is_finite() && p.y.is_finite() && p.x.abs() < 65536.0 && p.y.abs() < 65536.0
        };
        if !path
            .elements()
            .iter()
            .all(|el| el.end_point().is_none_or(in_range))
        {
            return Err(GlyphError::OutOfRange { gid });
        }
        let advance = self.face.glyph_hor_advance(id).unwrap_or(0);
        let vertical = match (self.info.vertical, self.face.glyph_ver_advance(id)) {
            (Some(_), Some(adv)) => {
                let tsb = self.face.glyph_ver_side_bearing(id).unwrap_or(0) as i32;
                let y_max = if path.elements().is_empty() {
                    0.0
                } else {
                    path.bounding_box().y1
                };
                Some((
                    adv,
                    (tsb + y_max.round() as i32).clamp(i16::MIN as i32, i16::MAX as i32) as i16,
                ))
            }
            _ => None,
        };
        Ok(Glyph {
            gid,
            path,
            advance,
            vertical,
        })
    }

    /// The glyph for a character, if the font maps it.
    pub fn glyph_for_char(&self, ch: char) -> Option<Result<Glyph, GlyphError>> {
        self.glyph_index(ch).map(|g| self.glyph(g))
    }
}

fn raw_table<'a>(face: &Face<'a>, tag: &[u8; 4]) -> Option<&'a [u8]> {
    face.raw_face().table(ttf_parser::Tag::from_bytes(tag))
}

/// head.created / head.modified (LongDateTime) at `offset` in the head table; 0 if absent.
fn head_date(face: &Face, offset: usize) -> i64 {
    raw_table(face, b"head")
        .and_then(|t| t.get(offset..offset + 8))
        .map(|b| i64::from_be_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]))
        .unwrap_or(0)
}

/// Collects ttf-parser's outline callbacks into a kurbo path, dropping the explicit closing
/// segment that glyf contours end with (it would be a zero-length segment after `close`).
#[derive(Default)]
struct PathSink {
    path: BezPath,
    start: Option<Point>,
    last: Option<Point>,
}

impl PathSink {
    fn finish(mut self) -> BezPath {
        self.close();
        self.path
    }
}

impl OutlineBuilder for PathSink {
    fn move_to(&mut self, x: f32, y: f32) {
        if self.start.is_some() {
            self.close();
        }
        let p = Point::new(x as f64, y as f64);
        self.path.move_to(p);
        self.start = Some(p);
        self.last = Some(p);
    }
    fn line_to(&mut self, x: f32, y: f32) {
        let p = Point::new(x as f64, y as f64);
        if self.last == Some(p) {
            return;
        }
        self.path.line_to(p);
        self.last = Some(p);
    }
    fn quad_to(&mut self, x1: f32, y1: f32, x: f32, y: f32) {
        let p = Point::new(x as f64, y as f64);
        self.path.quad_to(Point::new(x1 as f64, y1 as f64), p);
        self.last = Some(p);
    }
    fn curve_to(&mut self, x1: f32, y1: f32, x2: f32, y2: f32, x: f32, y: f32) {
        let p = Point::new(x as f64, y as f64);
        self.path.curve_to(
            Point::new(x1 as f64, y1 as f64),
            Point::new(x2 as f64, y2 as f64),
            p,
        );
        self.last = Some(p);
    }
    fn close(&mut self) {
        if self.start.is_none() {
            return;
        }
        // Remove a trailing line back to the start: `close` draws it implicitly.
        if let (Some(start), Some(kurbo::PathEl::LineTo(p))) =
            (self.start, self.path.elements().last().copied())
        {
            if p == start {
                self.path.pop();
            }
        }
        self.path.close_path();
        self.start = None;
        self.last = None;
    }
}
