//! Mutation test: deterministic corruptions of the test fonts — truncations, bit flips, smashed
//! bytes and table-level damage (contents zeroed or filled, lengths and offsets out of range,
//! a cut inside a table) — are read, every glyph's outline is read, a glyph is decomposed, and
//! a quarter of them are morphed against an intact font. None may panic (a panic caught at a
//! glyph boundary counts: its report says "internal error"), none may run away, and each ends
//! in a one-line error or a font that reads back.

mod common;
use common::*;
use rayon::prelude::*;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use zimorph::charset::Charset;
use zimorph::input::{Font, FontFile, FontSpec};
use zimorph::morph::{morph_fonts, MorphOptions};
use zimorph::placement::Placement;
use zimorph::strokes::{decompose, DecomposeParams};
use zimorph::template::Templates;

/// A small deterministic generator (64-bit LCG, high bits).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 33
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

fn be32(d: &[u8], at: usize) -> u32 {
    u32::from_be_bytes([d[at], d[at + 1], d[at + 2], d[at + 3]])
}

/// The table directory of an sfnt: (tag, record position, offset, length).
fn tables(d: &[u8]) -> Vec<(String, usize, usize, usize)> {
    let n = u16::from_be_bytes([d[4], d[5]]) as usize;
    (0..n)
        .map(|i| {
            let rec = 12 + 16 * i;
            let tag = String::from_utf8_lossy(&d[rec..rec + 4]).into_owned();
            (
                tag,
                rec,
                be32(d, rec + 8) as usize,
                be32(d, rec + 12) as usize,
            )
        })
        .collect()
}

/// The mutants of one font, named.
fn mutants(font: &[u8], seed: u64) -> Vec<(String, Vec<u8>)> {
    let mut rng = Lcg(seed);
    let mut out = Vec::new();
    let len = font.len();
    // Truncations: the header, the directory, and cuts all through the file.
    for cut in [0, 1, 4, 11, 12, 13, 20, 28, 60, 100, 200] {
        out.push((format!("cut at {cut}"), font[..cut.min(len)].to_vec()));
    }
    for k in 1..40 {
        let cut = len * k / 40;
        out.push((format!("cut at {cut}"), font[..cut].to_vec()));
    }
    // Single bit flips: a third in the header and directory, the rest anywhere.
    let dir_end = 12 + 16 * tables(font).len();
    for i in 0..150 {
        let at = if i % 3 == 0 {
            rng.below(dir_end)
        } else {
            rng.below(len)
        };
        let bit = rng.below(8);
        let mut m = font.to_vec();
        m[at] ^= 1 << bit;
        out.push((format!("bit {bit} of byte {at}"), m));
    }
    // Runs of random bytes.
    for _ in 0..40 {
        let at = rng.below(len);
        let n = 1 + rng.below(64);
        let mut m = font.to_vec();
        for b in m.iter_mut().skip(at).take(n) {
            *b = rng.next() as u8;
        }
        out.push((format!("{n} random bytes at {at}"), m));
    }
    // Table-level damage.
    for (tag, rec, off, tlen) in tables(font) {
        let end = (off + tlen).min(len);
        let mut zero = font.to_vec();
        zero[off.min(len)..end].iter_mut().for_each(|b| *b = 0);
        out.push((format!("{tag} zeroed"), zero));
        let mut ff = font.to_vec();
        ff[off.min(len)..end].iter_mut().for_each(|b| *b = 0xFF);
        out.push((format!("{tag} filled with 0xFF"), ff));
        for (what, field, value) in [
            ("length 0", 12, 0u32),
            ("length huge", 12, 0xFFFF_FFF0),
            ("length +1", 12, tlen as u32 + 1),
            ("offset past the end", 8, len as u32 + 16),
            ("offset 0", 8, 0),
        ] {
            let mut m = font.to_vec();
            m[rec + field..rec + field + 4].copy_from_slice(&value.to_be_bytes());
            out.push((format!("{tag} {what}"), m));
        }
        let mid = off + tlen / 2;
        if mid < len {
            out.push((format!("cut inside {tag}"), font[..mid].to_vec()));
        }
        // The first bytes of the table (its header fields) randomised.
        let mut m = font.to_vec();
        for b in m.iter_mut().skip(off).take(16.min(tlen)) {
            *b = rng.next() as u8;
        }
        out.push((format!("{tag} header randomised"), m));
    }
    out
}

fn file(name: &str, data: Vec<u8>) -> FontFile {
    FontFile {
        spec: FontSpec {
            path: PathBuf::from(name),
            index: 0,
        },
        data,
    }
}

/// What one mutant did; `Err` names a failure of zimorph (a panic or a bad error).
fn run_case(
    data: Vec<u8>,
    good: &Font,
    morph_too: bool,
    templates: &Templates,
) -> Result<&'static str, String> {
    let f = file("mutant.ttf", data);
    let font = match Font::parse(&f) {
        Ok(font) => font,
        Err(e) => {
            let msg = e.to_string();
            if msg.is_empty() || msg.contains('\n') || !msg.contains("mutant.ttf") {
                return Err(format!("unclear error: {msg:?}"));
            }
            return Ok("refused");
        }
    };
    // Every glyph's outline.
    for gid in 0..font.num_glyphs().min(2000) {
        let _ = font.glyph(gid);
    }
    let placement = Placement::estimate(&font);
    if let (Some(Ok(g)), Some(t)) = (font.glyph_for_char('永'), templates.get('永')) {
        let outline = zimorph::outline::Outline::from_path(&g.path, placement.to_box);
        let _ = decompose(&t, &outline, &DecomposeParams::default());
    }
    if !morph_too {
        return Ok("read");
    }
    let opts = MorphOptions::new(Charset::parse("chars:永国，A").unwrap());
    match morph_fonts(&font, good, &[0.5], &opts) {
        Err(e) => {
            let msg = e.to_string();
            if msg.is_empty() || msg.contains('\n') {
                return Err(format!("unclear error: {msg:?}"));
            }
            Ok("morph refused")
        }
        Ok(out) => {
            if let Some(g) = out.report.per_glyph.iter().find(|g| {
                g.reason
                    .as_deref()
                    .is_some_and(|r| r.contains("internal error"))
            }) {
                return Err(format!("panic caught in glyph {}: {:?}", g.ch, g.reason));
            }
            let back = file("out.ttf", out.fonts[0].clone());
            Font::parse(&back).map_err(|e| format!("the written font does not read back: {e}"))?;
            Ok("morphed")
        }
    }
}

#[test]
fn a_thousand_corrupted_fonts_give_a_clear_error_or_a_valid_font_and_never_a_panic() {
    let templates = Templates::embedded().unwrap();
    let good_file = open_font(HEI);
    let good = Font::parse(&good_file).unwrap();
    let mut cases = Vec::new();
    for (k, name) in [KAI, SONG, HEI, FANDOL].iter().enumerate() {
        let data = std::fs::read(font_path(name)).unwrap();
        for (what, m) in mutants(&data, 0x5EED + k as u64) {
            cases.push((format!("{name}: {what}"), m));
        }
    }
    assert!(cases.len() >= 1000, "only {} cases", cases.len());
    // Panics are caught per case; keep their messages off the test output.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let results: Vec<(String, Result<&str, String>, Duration)> = cases
        .into_par_iter()
        .enumerate()
        .map(|(i, (name, data))| {
            let start = Instant::now();
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                run_case(data, &good, i % 4 == 0, templates)
            }))
            .unwrap_or_else(|p| {
                Err(format!(
                    "panicked: {}",
                    p.downcast_ref::<&str>()
                        .map(|s| s.to_string())
                        .or_else(|| p.downcast_ref::<String>().cloned())
                        .unwrap_or_default()
                ))
            });
            (name, r, start.elapsed())
        })
        .collect();
    std::panic::set_hook(hook);
    let failures: Vec<String> = results
        .iter()
        .filter_map(|(n, r, _)| r.as_ref().err().map(|e| format!("{n}: {e}")))
        .collect();
    let slowest = results.iter().map(|r| r.2).max().unwrap();
    let count = |what: &str| results.iter().filter(|r| r.1 == Ok(what)).count();
    eprintln!(
        "{} mutants: {} refused, {} read, {} morph refused, {} morphed; slowest {:.2} s",
        results.len(),
        count("refused"),
        count("read"),
        count("morph refused"),
        count("morphed"),
        slowest.as_secs_f64()
    );
    let mut by_time: Vec<&(String, Result<&str, String>, Duration)> = results.iter().collect();
    by_time.sort_by_key(|r| std::cmp::Reverse(r.2));
    for r in by_time.iter().take(5) {
        eprintln!("  {:.2} s  {}", r.2.as_secs_f64(), r.0);
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
    // No case runs away. A case's time includes the other cases' work its thread takes on
    // while it waits for its own parallel parts, so the bound is loose; a real hang would
    // stop the test outright.
    assert!(slowest < Duration::from_secs(60), "a case took {slowest:?}");
}
