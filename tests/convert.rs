//! `zimorph convert`: every test font converts to a TrueType font that fontTools and OTS accept,
//! whose glyphs match the input's, and bad input gives a one-line error and no file.

mod common;
use common::*;
use zimorph::charset::Charset;
use zimorph::geometry::path_iou;
use zimorph::input::{Font, FontFile};

#[test]
fn every_test_font_converts_to_a_valid_faithful_font() {
    let dir = scratch("convert-valid");
    for name in ALL_FONTS {
        let input = font_path(name);
        let out = dir.join(format!("{name}.ttf"));
        let run = zimorph(&[
            "convert",
            input.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--charset",
            "gb2312",
            "-q",
        ]);
        assert!(
            run.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        let verdict = assert_font_valid(&out);

        let in_file = FontFile::open(input.to_str().unwrap()).unwrap();
        let in_font = Font::parse(&in_file).unwrap();
        let out_file = FontFile::open(out.to_str().unwrap()).unwrap();
        let out_font = Font::parse(&out_file).unwrap();
        let cmap: Vec<u64> = verdict["cmap"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap())
            .collect();
        let empty: Vec<u64> = verdict["empty_mapped"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap())
            .collect();
        let mut checked = 0;
        let mut worst = (1.0f64, ' ');
        for entry in Charset::gb2312().entries {
            let Some(ch) = entry.resolve(|c| in_font.has_char(c)) else {
                continue;
            };
            assert!(
                cmap.contains(&(ch as u64)),
                "{name}: U+{:04X} {ch} missing from the output cmap",
                ch as u32
            );
            let a = in_font.glyph_for_char(ch).unwrap().unwrap();
            // Blank exactly where the input is blank (U+3000, and the odd glyph a font leaves empty).
            assert_eq!(
                empty.contains(&(ch as u64)),
                a.path.elements().is_empty(),
                "{name}: {ch} blank in one font only"
            );
            let b = out_font.glyph_for_char(ch).unwrap().unwrap();
            assert_eq!(a.advance, b.advance, "{name}: advance of {ch}");
            let iou = path_iou(&a.path, &b.path, 0.05);
            if iou < worst.0 {
                worst = (iou, ch);
            }
            checked += 1;
        }
        assert!(checked > 300, "{name}: only {checked} characters checked");
        // TrueType input is copied exactly. Cubic input (FandolHei, 1000 units per em) is limited
        // by the integer grid of quadratic control points, not by the conversion (next test):
        // measured worst 0.9978 for a hanzi and 0.9942 for the thin 〜; see `--upem`.
        let floor = if name == FANDOL { 0.994 } else { 0.999 };
        assert!(
            worst.0 >= floor,
            "{name}: glyph {} has IoU {:.5} against its input",
            worst.1,
            worst.0
        );
    }
}

#[test]
fn cubic_to_quadratic_conversion_stays_within_tolerance() {
    // Before rounding, every point of the quadratic outline of every FandolHei glyph lies within
    // the conversion tolerance (0.1 unit; the requirement is 0.5) of the cubic outline.
    let file = open_font(FANDOL);
    let font = Font::parse(&file).unwrap();
    let mut checked = 0;
    for entry in Charset::gb2312().entries {
        let Some(Ok(g)) = entry
            .resolve(|c| font.has_char(c))
            .and_then(|c| font.glyph_for_char(c))
        else {
            continue;
        };
        let quad = zimorph::output::to_quadratic(&g.path);
        assert!(quad
            .elements()
            .iter()
            .all(|e| !matches!(e, kurbo::PathEl::CurveTo(..))));
        let segs: Vec<kurbo::PathSeg> = g.path.segments().collect();
        for seg in quad.segments() {
            for k in 0..=4 {
                let p = kurbo::ParamCurve::eval(&seg, k as f64 / 4.0);
                let d = segs
                    .iter()
                    .map(|s| kurbo::ParamCurveNearest::nearest(s, p, 1e-6).distance_sq)
                    .fold(f64::INFINITY, f64::min)
                    .sqrt();
                assert!(
                    d <= (zimorph::output::CUBIC_TOLERANCE * 1.01 + 1e-6).min(0.5),
                    "{}: a quadratic point is {d:.3} units off the cubic outline",
                    entry.ch
                );
            }
        }
        checked += 1;
    }
    assert!(checked > 400);
}

#[test]
fn a_finer_grid_brings_cff_glyphs_closer() {
    let dir = scratch("convert-upem");
    let out = dir.join("fandol-4000.ttf");
    let run = zimorph(&[
        "convert",
        font_path(FANDOL).to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--upem",
        "4000",
        "-q",
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert_font_valid(&out);
    let a = open_font(FANDOL);
    let a = Font::parse(&a).unwrap();
    let b = FontFile::open(out.to_str().unwrap()).unwrap();
    let b = Font::parse(&b).unwrap();
    assert_eq!(b.info.upem, 4000);
    let k = 1000.0 / 4000.0;
    let mut ious = Vec::new();
    for ch in test_chars().chars() {
        let (Some(Ok(ga)), Some(Ok(mut gb))) = (a.glyph_for_char(ch), b.glyph_for_char(ch)) else {
            continue;
        };
        gb.path.apply_affine(kurbo::Affine::scale(k));
        assert!((gb.advance as f64 * k - ga.advance as f64).abs() <= 0.5);
        ious.push(path_iou(&ga.path, &gb.path, 0.01));
    }
    let worst = ious.iter().copied().fold(1.0, f64::min);
    let share = ious.iter().filter(|&&v| v >= 0.999).count() as f64 / ious.len() as f64;
    assert!(
        worst >= 0.998 && share >= 0.98,
        "worst {worst:.5}, share ≥ 0.999: {share:.3}"
    );
}

#[test]
fn cff_input_becomes_quadratic_truetype_with_vertical_metrics_kept() {
    let dir = scratch("convert-cff");
    let out = dir.join("fandol.ttf");
    let run = zimorph(&[
        "convert",
        font_path(FANDOL).to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--charset",
        "chars:永国",
        "--family-name",
        "Test Family",
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let v = assert_font_valid(&out);
    assert_eq!(v["family"], "Test Family");
    let tables: Vec<&str> = v["tables"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_str().unwrap())
        .collect();
    for t in [
        "glyf", "loca", "head", "hhea", "hmtx", "maxp", "OS/2", "cmap", "name", "post",
    ] {
        assert!(tables.contains(&t), "missing table {t}");
    }
    assert!(!tables.contains(&"CFF "));
    assert_eq!(v["cmap"].as_array().unwrap().len(), 2);
}

fn assert_clean_failure(args: &[&str], out: &std::path::Path, expect: &str) {
    let run = zimorph(args);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success(), "{args:?} succeeded");
    assert_ne!(run.status.code(), Some(101), "{args:?} panicked: {stderr}");
    assert_eq!(
        stderr.trim().lines().count(),
        1,
        "{args:?}: not a one-line error: {stderr}"
    );
    assert!(
        stderr.contains(expect),
        "{args:?}: error {stderr:?} does not mention {expect:?}"
    );
    assert!(!out.exists(), "{args:?} left {} behind", out.display());
    let dir = out.parent().unwrap();
    if dir.exists() {
        let stray: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
            .collect();
        assert!(stray.is_empty(), "temporary files left: {stray:?}");
    }
}

#[test]
fn bad_input_gives_one_line_errors_and_no_file() {
    let dir = scratch("convert-bad");
    let out = dir.join("out.ttf");
    let o = out.to_str().unwrap();
    let kai = std::fs::read(font_path(KAI)).unwrap();

    assert_clean_failure(
        &[
            "convert",
            dir.join("missing.ttf").to_str().unwrap(),
            "-o",
            o,
        ],
        &out,
        "cannot read",
    );

    let text = dir.join("text.ttf");
    std::fs::write(&text, "this is not a font\n".repeat(20)).unwrap();
    assert_clean_failure(
        &["convert", text.to_str().unwrap(), "-o", o],
        &out,
        "not a font",
    );

    let truncated = dir.join("truncated.ttf");
    std::fs::write(&truncated, &kai[..kai.len() / 3]).unwrap();
    assert_clean_failure(
        &["convert", truncated.to_str().unwrap(), "-o", o],
        &out,
        "truncated.ttf",
    );

    // Keep the table directory, overwrite every table's contents with garbage.
    let mut garbage = kai.clone();
    for (i, b) in garbage.iter_mut().enumerate().skip(12 + 16 * 20) {
        *b = (i * 7919 % 251) as u8;
    }
    let garbled = dir.join("garbled.ttf");
    std::fs::write(&garbled, &garbage).unwrap();
    assert_clean_failure(
        &["convert", garbled.to_str().unwrap(), "-o", o],
        &out,
        "garbled.ttf",
    );

    let face = format!("{}#3", font_path(KAI).display());
    assert_clean_failure(&["convert", &face, "-o", o], &out, "has no face #3");

    let nowhere = dir.join("no-such-folder/out.ttf");
    assert_clean_failure(
        &[
            "convert",
            font_path(KAI).to_str().unwrap(),
            "-o",
            nowhere.to_str().unwrap(),
        ],
        &nowhere,
        "does not exist",
    );

    assert_clean_failure(
        &[
            "convert",
            font_path(KAI).to_str().unwrap(),
            "-o",
            o,
            "--charset",
            "chars:abc",
        ],
        &out,
        "none of the requested characters",
    );
}

#[test]
fn failed_run_keeps_an_existing_output_and_never_overwrites_an_input() {
    let dir = scratch("convert-keep");
    let out = dir.join("out.ttf");
    std::fs::write(&out, b"previous").unwrap();
    let text = dir.join("text.ttf");
    std::fs::write(&text, "not a font").unwrap();
    let run = zimorph(&[
        "convert",
        text.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(!run.status.success());
    assert_eq!(std::fs::read(&out).unwrap(), b"previous");

    let copy = dir.join("kai.ttf");
    std::fs::copy(font_path(KAI), &copy).unwrap();
    let before = std::fs::read(&copy).unwrap();
    let run = zimorph(&[
        "convert",
        copy.to_str().unwrap(),
        "-o",
        copy.to_str().unwrap(),
    ]);
    assert!(!run.status.success());
    assert!(String::from_utf8_lossy(&run.stderr).contains("refusing to write over the input"));
    assert_eq!(std::fs::read(&copy).unwrap(), before);
}

#[test]
fn collections_pick_faces_and_list_them_when_out_of_range() {
    // Build a two-face collection from two test fonts with fontTools, then read face #1.
    let dir = scratch("convert-ttc");
    let ttc = dir.join("pair.ttc");
    let script = format!(
        "from fontTools.ttLib import TTFont, TTCollection\nc=TTCollection()\nc.fonts=[TTFont(r'{}'),TTFont(r'{}')]\nc.save(r'{}')",
        font_path(KAI).display(),
        font_path(HEI).display(),
        ttc.display()
    );
    let made = std::process::Command::new(python())
        .arg("-c")
        .arg(&script)
        .output()
        .unwrap();
    assert!(
        made.status.success(),
        "{}",
        String::from_utf8_lossy(&made.stderr)
    );
    let file = FontFile::open(&format!("{}#1", ttc.display())).unwrap();
    let font = Font::parse(&file).unwrap();
    assert_eq!(font.info.upem, 2048);
    let file = FontFile::open(&format!("{}#5", ttc.display())).unwrap();
    let err = Font::parse(&file).err().unwrap().to_string();
    assert!(
        err.contains("holds 2 face(s)")
            && err.contains("#0 AR PL KaitiM GB")
            && err.contains("#1 WenQuanYi"),
        "{err}"
    );
}
