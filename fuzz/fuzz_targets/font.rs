//! Arbitrary bytes as a font file: read it, read every glyph, place it, and decompose 永 and
//! the first hanzi the font has. Nothing may panic or hang.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;
use zimorph::input::{Font, FontFile, FontSpec};

fuzz_target!(|data: &[u8]| {
    let file = FontFile {
        spec: FontSpec {
            path: PathBuf::from("fuzz.ttf"),
            index: 0,
        },
        data: data.to_vec(),
    };
    let Ok(font) = Font::parse(&file) else {
        return;
    };
    for gid in 0..font.num_glyphs().min(64) {
        let _ = font.glyph(gid);
    }
    let placement = zimorph::placement::Placement::estimate(&font);
    let templates = zimorph::template::Templates::embedded().expect("embedded templates");
    for ch in ['永', '一', '国'] {
        if let (Some(Ok(g)), Some(t)) = (font.glyph_for_char(ch), templates.get(ch)) {
            let o = zimorph::outline::Outline::from_path(&g.path, placement.to_box);
            let _ = zimorph::strokes::decompose(&t, &o, &Default::default());
        }
    }
});
