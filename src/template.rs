//! Stroke templates: for each GB2312 hanzi, the paper's four parts (§2.1), generated from the
//! Make Me a Hanzi stroke data by [`crate::template_build`] and embedded in the binary.
//!
//! - *strokes*: each stroke's outline as a closed counter-clockwise simple polygon whose vertices
//!   are *key points* (salient corners) and points sampled evenly between them;
//! - *skeleton*: each stroke's median in writing direction, resampled evenly;
//! - *visibility*: whether each outline point lies on the character's boundary or inside another
//!   stroke (a hidden part);
//! - *mesh*: a constrained Delaunay triangulation of each stroke polygon, and *connection
//!   triangles* that join the strokes into one connected mesh.
//!
//! All points are in the template box (1024 units, y up, y from −124 to 900), stored to 1/8 unit.
//!
//! The file format (`templates/gb2312.zmt`): magic `ZMTP`, a u16 version, a u16 zero, a u32
//! template count and six section lengths (little-endian u32), then one zstd frame holding the
//! six sections one after the other; homogeneous sections compress much better than interleaved
//! records. Numbers in the sections are LEB128 varints (signed ones zigzag-coded):
//! 1. per template its code point and stroke count;
//! 2. per stroke its outline: count, then x and y in 1/4 units as second differences (the samples
//!    lie evenly along smooth curves, so these are mostly near zero);
//! 3. per stroke the key-point and visibility bitmasks;
//! 4. per stroke the source median: count, then first differences;
//! 5. per stroke the triangles: count, each rotated to start at its smallest index, sorted,
//!    written as differences;
//! 6. per template the connection triangles: count, then (stroke, index) triples.

use crate::error::{Error, Result};
use kurbo::Point;
use std::io::{Read, Write};

/// Storage precision of template outline coordinates: 1/4 unit (outline edges are up to 16 units
/// long, so this is far below the polygon's own approximation of the curves).
pub const SCALE: f64 = 4.0;
/// Spacing of the resampled median points.
pub const MEDIAN_STEP: f64 = 12.0;
const MAGIC: &[u8; 4] = b"ZMTP";
const VERSION: u16 = 4;

/// A vertex of a character's mesh: point `index` of stroke `stroke`'s outline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct VertexRef {
    pub stroke: u16,
    pub index: u16,
}

/// One stroke of a template.
#[derive(Debug, Clone, PartialEq)]
pub struct StrokeTemplate {
    /// Outline polygon, counter-clockwise, simple, not closed (last ≠ first).
    pub outline: Vec<Point>,
    /// Indices into `outline` of the key points, ascending.
    pub key_points: Vec<u16>,
    /// Per outline point: on the character's boundary (true) or inside another stroke.
    pub visible: Vec<bool>,
    /// The stroke's median in writing direction, evenly resampled ([`MEDIAN_STEP`] apart).
    pub median: Vec<Point>,
    /// The median as the source data draws it (integer points); `median` is derived from it.
    pub median_source: Vec<Point>,
    /// Triangulation of `outline`: counter-clockwise triangles of outline indices.
    pub triangles: Vec<[u16; 3]>,
}

/// The template of one character.
#[derive(Debug, Clone, PartialEq)]
pub struct Template {
    pub ch: char,
    pub strokes: Vec<StrokeTemplate>,
    /// Triangles joining different strokes, counter-clockwise in the template.
    pub connections: Vec<[VertexRef; 3]>,
}

impl Template {
    /// Offset of each stroke's first vertex in the character's global vertex numbering.
    pub fn vertex_offsets(&self) -> Vec<usize> {
        let mut off = Vec::with_capacity(self.strokes.len() + 1);
        let mut n = 0;
        for s in &self.strokes {
            off.push(n);
            n += s.outline.len();
        }
        off.push(n);
        off
    }

    /// The whole mesh: all outline points in stroke order and all triangles (per-stroke, then
    /// connection triangles) as global indices.
    pub fn mesh(&self) -> (Vec<Point>, Vec<[u32; 3]>) {
        let off = self.vertex_offsets();
        let points: Vec<Point> = self
            .strokes
            .iter()
            .flat_map(|s| s.outline.iter().copied())
            .collect();
        let mut tris = Vec::new();
        for (s, st) in self.strokes.iter().enumerate() {
            let o = off[s] as u32;
            tris.extend(
                st.triangles
                    .iter()
                    .map(|t| [o + t[0] as u32, o + t[1] as u32, o + t[2] as u32]),
            );
        }
        let g = |v: VertexRef| (off[v.stroke as usize] + v.index as usize) as u32;
        tris.extend(self.connections.iter().map(|c| [g(c[0]), g(c[1]), g(c[2])]));
        (points, tris)
    }
}

/// All templates. They are kept as the file's compact sections with an index, and each template
/// is decoded when asked for (microseconds), so loading costs one decompression and one walk.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Templates {
    /// The characters, ascending, with the start of each one's records in every section.
    index: Vec<(char, [u32; SECTIONS])>,
    sections: [Vec<u8>; SECTIONS],
}

static EMBEDDED: &[u8] = include_bytes!("../templates/gb2312.zmt");

impl Templates {
    /// The templates built into the binary.
    pub fn embedded() -> Result<&'static Templates> {
        static CELL: std::sync::OnceLock<std::result::Result<Templates, String>> =
            std::sync::OnceLock::new();
        CELL.get_or_init(|| {
            Templates::decode(EMBEDDED).map_err(|e| match e {
                Error::Templates(m) => m,
                other => other.to_string(),
            })
        })
        .as_ref()
        .map_err(|e| Error::Templates(e.clone()))
    }

    pub fn from_vec(mut items: Vec<Template>) -> Templates {
        items.sort_by_key(|t| t.ch);
        items.dedup_by_key(|t| t.ch);
        let mut out = Templates::default();
        for t in &items {
            let starts: [u32; SECTIONS] = std::array::from_fn(|k| out.sections[k].len() as u32);
            out.index.push((t.ch, starts));
            encode_one(t, &mut out.sections);
        }
        out
    }

    /// The template of `ch`, decoded.
    pub fn get(&self, ch: char) -> Option<Template> {
        let i = self.index.binary_search_by_key(&ch, |e| e.0).ok()?;
        self.decode_at(i)
    }

    fn decode_at(&self, i: usize) -> Option<Template> {
        let starts = self.index.get(i)?.1;
        let mut readers: Vec<Reader> = (0..SECTIONS)
            .map(|k| Reader {
                data: &self.sections[k],
                pos: starts[k] as usize,
            })
            .collect();
        template(&mut readers)
    }

    /// The characters that have templates, ascending.
    pub fn chars(&self) -> impl Iterator<Item = char> + '_ {
        self.index.iter().map(|e| e.0)
    }

    /// Every template, decoded, in character order.
    pub fn iter(&self) -> impl Iterator<Item = Template> + '_ {
        (0..self.index.len()).filter_map(|i| self.decode_at(i))
    }

    pub fn len(&self) -> usize {
        self.index.len()
    }

    pub fn is_empty(&self) -> bool {
        self.index.is_empty()
    }

    /// Serialises to the `.zmt` format.
    pub fn encode(&self) -> Vec<u8> {
        let mut out = Vec::new();
        out.extend_from_slice(MAGIC);
        put_u16(&mut out, VERSION);
        put_u16(&mut out, 0);
        put_u32(&mut out, self.index.len() as u32);
        for s in &self.sections {
            put_u32(&mut out, s.len() as u32);
        }
        out.extend_from_slice(&compress(&self.sections.concat()));
        out
    }

    /// Parses the `.zmt` format; any inconsistency is an error, never a panic.
    pub fn decode(data: &[u8]) -> Result<Templates> {
        let bad = |what: &str| {
            Error::Templates(format!("{what}; rebuild with `zimorph templates build`"))
        };
        let header = 12 + 4 * SECTIONS;
        if data.len() < header || &data[..4] != MAGIC {
            return Err(bad(
                "the template file is missing or not a zimorph template file",
            ));
        }
        let version = u16::from_le_bytes([data[4], data[5]]);
        if version != VERSION {
            return Err(bad(&format!(
                "template file version {version}, expected {VERSION}"
            )));
        }
        let word = |i: usize| {
            u32::from_le_bytes([data[i], data[i + 1], data[i + 2], data[i + 3]]) as usize
        };
        let count = word(8);
        let lens: Vec<usize> = (0..SECTIONS).map(|k| word(12 + 4 * k)).collect();
        let body = decompress(&data[header..], lens.iter().sum())
            .ok_or_else(|| bad("the template data is corrupt"))?;
        if body.len() != lens.iter().sum::<usize>() {
            return Err(bad("the template data has the wrong length"));
        }
        let mut sections: [Vec<u8>; SECTIONS] = Default::default();
        let mut at = 0;
        for (k, &len) in lens.iter().enumerate() {
            sections[k] = body[at..at + len].to_vec();
            at += len;
        }
        // Walk the records once to index and check them, without keeping what they decode to.
        let mut index = Vec::with_capacity(count.min(100_000));
        {
            let mut readers: Vec<Reader> = sections
                .iter()
                .map(|s| Reader { data: s, pos: 0 })
                .collect();
            let mut last: Option<char> = None;
            for _ in 0..count {
                let starts: [u32; SECTIONS] = std::array::from_fn(|k| readers[k].pos as u32);
                let ch = skip_template(&mut readers)
                    .ok_or_else(|| bad("the template data is truncated or inconsistent"))?;
                if last.is_some_and(|l| l >= ch) {
                    return Err(bad("the templates are not in character order"));
                }
                last = Some(ch);
                index.push((ch, starts));
            }
            if readers.iter().any(|r| r.pos != r.data.len()) {
                return Err(bad("the template data has trailing bytes"));
            }
        }
        Ok(Templates { index, sections })
    }
}

/// Appends one template's records to the sections.
fn encode_one(t: &Template, sec: &mut [Vec<u8>; SECTIONS]) {
    let [head, outlines, bits, medians, tris, conns] = sec;
    put_var(head, t.ch as u64);
    put_var(head, t.strokes.len() as u64);
    for s in &t.strokes {
        put_points(outlines, &s.outline, 2);
        let mut key = vec![false; s.outline.len()];
        for &k in &s.key_points {
            key[k as usize] = true;
        }
        put_bits(bits, &key);
        put_bits(bits, &s.visible);
        put_points(medians, &s.median_source, 1);
        let mut sorted: Vec<[u16; 3]> = s.triangles.iter().map(|t| canonical(*t)).collect();
        sorted.sort_unstable();
        put_var(tris, sorted.len() as u64);
        let mut prev = 0i64;
        for t in &sorted {
            put_svar(tris, t[0] as i64 - prev);
            put_svar(tris, t[1] as i64 - t[0] as i64);
            put_svar(tris, t[2] as i64 - t[1] as i64);
            prev = t[0] as i64;
        }
    }
    put_var(conns, t.connections.len() as u64);
    for c in &t.connections {
        for v in c {
            put_var(conns, v.stroke as u64);
            put_var(conns, v.index as u64);
        }
    }
}

/// Sections of the file body: records' heads, outlines, bitmasks, medians, triangles, connections.
const SECTIONS: usize = 6;

/// zstd at its strongest level with a long window: the templates are built once and read often.
fn compress(body: &[u8]) -> Vec<u8> {
    let mut z = zstd::stream::Encoder::new(Vec::new(), 22).expect("zstd encoder");
    z.long_distance_matching(true).expect("zstd option");
    z.window_log(27).expect("zstd option");
    z.include_checksum(true).expect("zstd option");
    z.write_all(body).expect("writing to memory");
    z.finish().expect("writing to memory")
}

fn decompress(data: &[u8], expected: usize) -> Option<Vec<u8>> {
    let mut d = zstd::stream::Decoder::new(data).ok()?;
    d.window_log_max(27).ok()?;
    let mut body = Vec::with_capacity(expected.min(1 << 28));
    d.take(expected as u64 + 1).read_to_end(&mut body).ok()?;
    Some(body)
}

/// Rounds a point to the storage grid (what a decoded template holds).
pub fn quantize(p: Point) -> Point {
    Point::new((p.x * SCALE).round() / SCALE, (p.y * SCALE).round() / SCALE)
}

fn put_u16(out: &mut Vec<u8>, v: u16) {
    out.extend_from_slice(&v.to_le_bytes());
}
fn put_u32(out: &mut Vec<u8>, v: u32) {
    out.extend_from_slice(&v.to_le_bytes());
}
fn put_var(out: &mut Vec<u8>, mut v: u64) {
    loop {
        let b = (v & 0x7f) as u8;
        v >>= 7;
        if v == 0 {
            out.push(b);
            return;
        }
        out.push(b | 0x80);
    }
}
fn put_svar(out: &mut Vec<u8>, v: i64) {
    put_var(out, ((v << 1) ^ (v >> 63)) as u64);
}
/// Points in 1/8 units as differences of order `order` (1 or 2).
fn put_points(out: &mut Vec<u8>, pts: &[Point], order: usize) {
    put_var(out, pts.len() as u64);
    for axis in 0..2 {
        let v: Vec<i64> = pts
            .iter()
            .map(|p| ((if axis == 0 { p.x } else { p.y }) * SCALE).round() as i64)
            .collect();
        let (mut p1, mut d1) = (0i64, 0i64);
        for (i, &x) in v.iter().enumerate() {
            let d = x - p1;
            let code = if order == 2 && i >= 2 { d - d1 } else { d };
            put_svar(out, code);
            p1 = x;
            d1 = d;
        }
    }
}
fn put_bits(out: &mut Vec<u8>, bits: &[bool]) {
    for chunk in bits.chunks(8) {
        out.push(
            chunk
                .iter()
                .enumerate()
                .fold(0u8, |b, (i, &v)| b | ((v as u8) << i)),
        );
    }
}
/// A triangle rotated (keeping its orientation) to start at its smallest index.
fn canonical(t: [u16; 3]) -> [u16; 3] {
    let k = (0..3).min_by_key(|&k| t[k]).unwrap_or(0);
    [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
}

struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Option<&[u8]> {
        let s = self.data.get(self.pos..self.pos.checked_add(n)?)?;
        self.pos += n;
        Some(s)
    }
    fn var(&mut self) -> Option<u64> {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let b = *self.data.get(self.pos)?;
            self.pos += 1;
            v |= ((b & 0x7f) as u64) << shift;
            if b & 0x80 == 0 {
                return Some(v);
            }
        }
        None
    }
    fn skip_vars(&mut self, count: usize) -> Option<()> {
        let mut left = count;
        while left > 0 {
            let b = *self.data.get(self.pos)?;
            self.pos += 1;
            if b & 0x80 == 0 {
                left -= 1;
            }
        }
        Some(())
    }
    fn svar(&mut self) -> Option<i64> {
        let v = self.var()?;
        Some((v >> 1) as i64 ^ -((v & 1) as i64))
    }
    fn small(&mut self, max: u64) -> Option<usize> {
        self.var().filter(|&v| v <= max).map(|v| v as usize)
    }
    fn points(&mut self, order: usize) -> Option<Vec<Point>> {
        let n = self.small(u16::MAX as u64)?;
        let mut axes = [Vec::with_capacity(n), Vec::with_capacity(n)];
        for axis in &mut axes {
            let (mut p1, mut d1) = (0i64, 0i64);
            for i in 0..n {
                let code = self.svar()?;
                let d = if order == 2 && i >= 2 {
                    code.checked_add(d1)?
                } else {
                    code
                };
                let x = p1.checked_add(d)?;
                if x.abs() > 1 << 24 {
                    return None;
                }
                axis.push(x as f64 / SCALE);
                p1 = x;
                d1 = d;
            }
        }
        Some(
            axes[0]
                .iter()
                .zip(&axes[1])
                .map(|(&x, &y)| Point::new(x, y))
                .collect(),
        )
    }
    fn bits(&mut self, n: usize) -> Option<Vec<bool>> {
        let raw = self.take(n.div_ceil(8))?;
        Some((0..n).map(|i| raw[i / 8] >> (i % 8) & 1 == 1).collect())
    }
}

/// Moves the readers past one template, checking its counts and lengths (a full check is
/// [`Templates::get`], which decodes), and returns its character.
fn skip_template(r: &mut [Reader]) -> Option<char> {
    let [head, outlines, bits, medians, tris, conns] = r else {
        return None;
    };
    let ch = char::from_u32(u32::try_from(head.var()?).ok()?)?;
    let n = head.small(255)?;
    for _ in 0..n {
        let m = outlines.small(u16::MAX as u64)?;
        outlines.skip_vars(2 * m)?;
        bits.take(2 * m.div_ceil(8))?;
        let k = medians.small(u16::MAX as u64)?;
        medians.skip_vars(2 * k)?;
        let nt = tris.small(4 * m as u64 + 4)?;
        tris.skip_vars(3 * nt)?;
    }
    let nc = conns.small(1024)?;
    conns.skip_vars(6 * nc)?;
    Some(ch)
}

fn template(r: &mut [Reader]) -> Option<Template> {
    let [head, outlines, bits, medians, tris, conns] = r else {
        return None;
    };
    let ch = char::from_u32(u32::try_from(head.var()?).ok()?)?;
    let n = head.small(255)?;
    let mut strokes = Vec::with_capacity(n);
    for _ in 0..n {
        let outline = outlines.points(2)?;
        let m = outline.len();
        let key_points = bits
            .bits(m)?
            .iter()
            .enumerate()
            .filter(|(_, &k)| k)
            .map(|(i, _)| i as u16)
            .collect();
        let visible = bits.bits(m)?;
        let median_source = medians.points(1)?;
        if median_source.len() < 2 {
            return None;
        }
        let median = crate::geometry::resample_open(&median_source, MEDIAN_STEP);
        let nt = tris.small(4 * m as u64 + 4)?;
        let mut triangles = Vec::with_capacity(nt);
        let mut prev = 0i64;
        for _ in 0..nt {
            let a = prev.checked_add(tris.svar()?)?;
            let b = a.checked_add(tris.svar()?)?;
            let c = b.checked_add(tris.svar()?)?;
            if [a, b, c].iter().any(|&v| v < 0 || v as usize >= m) {
                return None;
            }
            triangles.push([a as u16, b as u16, c as u16]);
            prev = a;
        }
        strokes.push(StrokeTemplate {
            outline,
            key_points,
            visible,
            median,
            median_source,
            triangles,
        });
    }
    let nc = conns.small(1024)?;
    let mut connections = Vec::with_capacity(nc);
    for _ in 0..nc {
        let mut tri = [VertexRef {
            stroke: 0,
            index: 0,
        }; 3];
        for v in &mut tri {
            let stroke = conns.small(255)? as u16;
            let index = conns.small(u16::MAX as u64)? as u16;
            if strokes
                .get(stroke as usize)
                .is_none_or(|s| index as usize >= s.outline.len())
            {
                return None;
            }
            *v = VertexRef { stroke, index };
        }
        connections.push(tri);
    }
    Some(Template {
        ch,
        strokes,
        connections,
    })
}
