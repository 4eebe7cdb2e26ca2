//! `zimorph morph`: the written font is valid and covers both inputs, its ends reproduce the two
//! fonts, the report accounts for every glyph, the output does not depend on the thread count,
//! and bad arguments or fonts give a clear error and no file.

mod common;
use common::*;
use kurbo::Affine;
use std::collections::BTreeSet;
use std::path::PathBuf;
use zimorph::charset::{Charset, Class};
use zimorph::compare::compare_fonts;
use zimorph::input::{Font, FontFile, FontSpec};
use zimorph::morph::{morph_fonts, Accuracy, Method, MorphOptions, FIT_ACCURACY, MIN_STROKE_IOU};
use zimorph::outline::Outline;
use zimorph::output::point_count;

fn options(charset: Charset) -> MorphOptions {
    MorphOptions::new(charset)
}

/// The run wrote its output: exit 0 (every glyph morphed) or 3 (written, with fallbacks).
fn wrote(run: &std::process::Output) -> bool {
    matches!(run.status.code(), Some(0) | Some(3))
}

fn parse_bytes(bytes: Vec<u8>) -> FontFile {
    FontFile {
        spec: FontSpec {
            path: PathBuf::from("morphed.ttf"),
            index: 0,
        },
        data: bytes,
    }
}

fn code_points(v: &serde_json::Value, key: &str) -> BTreeSet<u64> {
    v[key]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_u64().unwrap())
        .collect()
}

#[test]
fn morphed_fonts_are_valid_cover_both_inputs_and_are_reported_glyph_by_glyph() {
    let dir = scratch("morph-valid");
    for (a, b) in [(KAI, HEI), (SONG, FANDOL)] {
        let out = dir.join(format!("{a}-{b}.ttf"));
        let report = dir.join(format!("{a}-{b}.json"));
        let run = zimorph(&[
            "morph",
            font_path(a).to_str().unwrap(),
            font_path(b).to_str().unwrap(),
            "-t",
            "0.5",
            "-o",
            out.to_str().unwrap(),
            "--report",
            report.to_str().unwrap(),
        ]);
        assert!(
            wrote(&run),
            "{a} -> {b}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        let summary = String::from_utf8_lossy(&run.stderr);
        assert!(
            summary.contains("stroke") && summary.contains("fold-overs"),
            "{summary}"
        );
        let verdict = assert_font_valid(&out);

        // Every GB2312 code point of either input maps to a glyph, non-empty unless both inputs
        // leave it blank.
        let cmap = code_points(&verdict, "cmap");
        let empty = code_points(&verdict, "empty_mapped");
        let (fa, fb) = (open_font(a), open_font(b));
        let (fa, fb) = (Font::parse(&fa).unwrap(), Font::parse(&fb).unwrap());
        let blank = |f: &Font, c: char| {
            f.glyph_for_char(c)
                .is_none_or(|g| g.map(|g| g.path.elements().is_empty()).unwrap_or(true))
        };
        let mut covered = 0;
        for entry in Charset::gb2312().entries {
            for c in entry.candidates() {
                if fa.has_char(c) || fb.has_char(c) {
                    assert!(
                        cmap.contains(&(c as u64)),
                        "{a} -> {b}: U+{:04X} unmapped",
                        c as u32
                    );
                    if !(blank(&fa, c) && blank(&fb, c)) {
                        assert!(!empty.contains(&(c as u64)), "{a} -> {b}: {c} is empty");
                    }
                    covered += 1;
                }
            }
        }
        assert!(covered > 400, "{covered}");

        // The report accounts for every glyph, names every fallback and says why.
        let r: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
        let glyphs = r["per_glyph"].as_array().unwrap();
        assert_eq!(glyphs.len() as u64, r["glyphs"].as_u64().unwrap());
        let total: u64 = r["methods"]
            .as_object()
            .unwrap()
            .values()
            .map(|v| v.as_u64().unwrap())
            .sum();
        assert_eq!(total, glyphs.len() as u64);
        let mut hanzi = 0;
        let mut by_strokes = 0;
        for g in glyphs {
            let ch = g["ch"].as_str().unwrap().chars().next().unwrap();
            // A morphed glyph is fitted within the default accuracy or finer, down to half of
            // it (a blank one is not fitted at all); a fallback's endpoint outline is written
            // as it is.
            let fitted = || match g["accuracy"].as_f64() {
                Some(a) => assert!((FIT_ACCURACY / 2.0..=FIT_ACCURACY).contains(&a), "{g}"),
                None => assert_eq!(g["points"], 0, "{g}"),
            };
            match g["method"].as_str().unwrap() {
                "stroke" => {
                    for side in ["source_iou", "target_iou"] {
                        assert!(g[side].as_f64().unwrap() >= MIN_STROKE_IOU, "{g}");
                    }
                    fitted();
                    by_strokes += 1;
                }
                "generic" => fitted(),
                "fallback" => {
                    assert!(g["reason"].is_string(), "fallback without a reason: {g}");
                    assert!(g["accuracy"].is_null(), "{g}");
                }
                other => panic!("unknown method {other}"),
            }
            if zimorph::charset::is_gb2312_hanzi(ch) {
                hanzi += 1;
            }
            assert!(g["points"].as_u64().unwrap() > 0 || ch == '\u{3000}', "{g}");
        }
        // The fold-over figure: at most 1 % of the glyphs invert a triangle anywhere
        // between the ends.
        let folds = glyphs.iter().filter(|g| g["fold_over"] == true).count();
        eprintln!("{a} -> {b}: {folds} fold-overs in {} glyphs", glyphs.len());
        assert_eq!(folds as u64, r["fold_overs"].as_u64().unwrap());
        assert!(
            folds as f64 <= 0.01 * glyphs.len() as f64,
            "{a} -> {b}: {folds} of {} glyphs fold over",
            glyphs.len()
        );
        // Measured on these subsets: 97 % (Kaiti → Hei) and 90 % (Song → Fandol) of the hanzi.
        assert!(
            by_strokes as f64 >= 0.85 * hanzi as f64,
            "{a} -> {b}: only {by_strokes} of {hanzi} hanzi morphed by strokes"
        );
    }
}

#[test]
fn t0_and_t1_reproduce_source_and_target() {
    let (fa, fb) = (open_font(KAI), open_font(HEI));
    let (source, target) = (Font::parse(&fa).unwrap(), Font::parse(&fb).unwrap());
    let charset = Charset::gb2312();
    let out = morph_fonts(&source, &target, &[0.0, 1.0], &options(charset.clone())).unwrap();
    let stroke: BTreeSet<char> = out
        .report
        .per_glyph
        .iter()
        .filter(|g| g.method == Method::Stroke)
        .map(|g| g.ch)
        .collect();
    for (k, input, mean_floor, p5_floor) in [
        // Measured: Kaiti (the templates' own style) 0.9833 / 0.9785, WenQuanYi 0.9846 / 0.9508.
        (0, &source, 0.981, 0.975),
        (1, &target, 0.981, 0.94),
    ] {
        let file = parse_bytes(out.fonts[k].clone());
        let written = Font::parse(&file).unwrap();
        let c = compare_fonts(input, &written, &charset);
        // Over the glyphs morphed by strokes only: a fallback reproduces its endpoint exactly.
        let ious: Vec<f64> = c
            .glyphs
            .iter()
            .filter(|g| stroke.contains(&g.ch))
            .map(|g| g.iou)
            .collect();
        let mean = ious.iter().sum::<f64>() / ious.len() as f64;
        let p5 = zimorph::compare::percentile(&ious, 5.0);
        eprintln!("t={k}: stroke glyphs IoU mean {mean:.4} p5 {p5:.4}");
        assert!(
            mean >= mean_floor && p5 >= p5_floor,
            "t={k}: stroke glyphs IoU mean {mean:.4} p5 {p5:.4}"
        );
        assert!(
            c.mean(Some(Class::Symbol)) >= 0.985,
            "t={k}: symbols {}",
            c.mean(Some(Class::Symbol))
        );
        // Advances are the endpoint's.
        for g in &c.glyphs {
            let Some(Ok(a)) = input.glyph_for_char(g.ch) else {
                continue;
            };
            let a = a.advance;
            let b = written.glyph_for_char(g.ch).unwrap().unwrap().advance;
            let scale = written.info.upem as f64 / input.info.upem as f64;
            assert!(
                (a as f64 * scale - b as f64).abs() <= 0.5,
                "t={k}: advance of {}",
                g.ch
            );
        }
    }
}

#[test]
fn the_output_does_not_depend_on_the_thread_count() {
    let dir = scratch("morph-jobs");
    let chars: String = test_chars().chars().step_by(7).collect();
    let charset = format!("chars:{chars}");
    let mut outputs = Vec::new();
    for jobs in ["1", "2", "3"] {
        let out = dir.join(format!("j{jobs}.ttf"));
        let run = zimorph(&[
            "morph",
            font_path(SONG).to_str().unwrap(),
            font_path(HEI).to_str().unwrap(),
            "-t",
            "0.3",
            "-o",
            out.to_str().unwrap(),
            "--charset",
            &charset,
            "--jobs",
            jobs,
            "-q",
        ]);
        assert!(wrote(&run), "{}", String::from_utf8_lossy(&run.stderr));
        outputs.push(std::fs::read(&out).unwrap());
    }
    assert!(outputs[0].len() > 1000);
    assert!(
        outputs.iter().all(|o| *o == outputs[0]),
        "outputs differ between --jobs values"
    );
}

#[test]
fn t_outside_0_to_1_and_bad_fonts_are_refused_and_nothing_is_written() {
    let dir = scratch("morph-refuse");
    let out = dir.join("out.ttf");
    let report = dir.join("out.json");
    let (a, b) = (font_path(KAI), font_path(HEI));
    for t in ["1.5", "-0.1", "nan"] {
        let run = morph_cli(
            &a,
            &b,
            t,
            &out,
            "gb2312",
            &["--report", report.to_str().unwrap()],
        );
        assert!(!run.status.success(), "t={t} accepted");
        let err = String::from_utf8_lossy(&run.stderr);
        assert!(err.contains("from 0 to 1"), "t={t}: {err}");
        assert!(
            !out.exists() && !report.exists(),
            "t={t}: something was written"
        );
    }
    // So is a fit accuracy that is not a usable number of font units.
    for acc in ["0", "-1", "nan", "50"] {
        let run = morph_cli(&a, &b, "0.5", &out, "gb2312", &["--accuracy", acc]);
        assert!(!run.status.success(), "--accuracy {acc} accepted");
        let err = String::from_utf8_lossy(&run.stderr);
        assert!(err.contains("--accuracy"), "--accuracy {acc}: {err}");
        assert!(!out.exists(), "--accuracy {acc}: something was written");
    }
    // A truncated font: one line naming the file, no output.
    let bad = dir.join("truncated.ttf");
    let data = std::fs::read(&a).unwrap();
    std::fs::write(&bad, &data[..data.len() / 3]).unwrap();
    let run = zimorph(&[
        "morph",
        bad.to_str().unwrap(),
        b.to_str().unwrap(),
        "-t",
        "0.5",
        "-o",
        out.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ]);
    assert!(!run.status.success());
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("truncated.ttf"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!out.exists() && !report.exists());
    // Intact table directory, garbage tables: refused too, not morphed from the other font.
    let mut garbage = data.clone();
    for (i, b) in garbage.iter_mut().enumerate().skip(12 + 16 * 20) {
        *b = (i * 7919 % 251) as u8;
    }
    std::fs::write(&bad, &garbage).unwrap();
    let run = zimorph(&[
        "morph",
        b.to_str().unwrap(),
        bad.to_str().unwrap(),
        "-t",
        "0.5",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(!run.status.success());
    assert!(String::from_utf8_lossy(&run.stderr).contains("truncated.ttf"));
    assert!(!out.exists());
    // Writing over an input is refused.
    let run = zimorph(&[
        "morph",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "-t",
        "0.5",
        "-o",
        b.to_str().unwrap(),
    ]);
    assert!(!run.status.success());
    assert!(String::from_utf8_lossy(&run.stderr).contains("input font"));
}

#[test]
fn a_family_is_one_font_per_t_each_the_same_bytes_as_morph_and_exit_codes_tell_fallbacks() {
    let dir = scratch("family");
    let fam = dir.join("fam");
    let _ = std::fs::remove_dir_all(&fam);
    // 永 and 国 are stroke morphs; ⒈ has 2 contours in one font and 1 in the other: a fallback.
    let charset = "chars:永国⒈";
    let (a, b) = (font_path(KAI), font_path(HEI));
    let run = zimorph(&[
        "family",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--steps",
        "3",
        "-o",
        fam.to_str().unwrap(),
        "--charset",
        charset,
        "-q",
    ]);
    assert_eq!(
        run.status.code(),
        Some(3),
        "a fallback must give exit 3: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    for t in ["0", "0.5", "1"] {
        let member = fam.join(format!("morph-{t}.ttf"));
        assert_font_valid(&member);
        let single = dir.join(format!("single-{t}.ttf"));
        let run = morph_cli(&a, &b, t, &single, charset, &["-q"]);
        assert!(wrote(&run));
        assert!(
            std::fs::read(&member).unwrap() == std::fs::read(&single).unwrap(),
            "family member t={t} differs from morph -t {t}"
        );
    }
    // --strict: the fallback makes it a failure, and nothing is written.
    let strict = dir.join("strict.ttf");
    let _ = std::fs::remove_file(&strict);
    let run = morph_cli(&a, &b, "0.5", &strict, charset, &["--strict"]);
    assert_eq!(run.status.code(), Some(2));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("--strict") && err.contains("⒈"), "{err}");
    assert!(!strict.exists());
    // Without the fallback glyph, exit 0.
    let run = morph_cli(&a, &b, "0.5", &strict, "chars:永国", &["--strict", "-q"]);
    assert_eq!(
        run.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    // A family needs at least two steps; a t outside 0..1 is refused before any folder is made.
    let none = dir.join("none");
    let _ = std::fs::remove_dir_all(&none);
    for args in [vec!["--steps", "1"], vec!["-t", "0.5,1.5"]] {
        let mut all = vec![
            "family",
            a.to_str().unwrap(),
            b.to_str().unwrap(),
            "-o",
            none.to_str().unwrap(),
        ];
        all.extend(args.iter());
        let run = zimorph(&all);
        assert_eq!(run.status.code(), Some(2), "{args:?}");
        assert!(!none.exists(), "{args:?} made the folder");
    }
}

#[test]
fn a_panic_inside_one_glyph_becomes_a_named_fallback_and_the_font_is_still_made() {
    use zimorph::morph::run_glyphs;
    let (fa, fb) = (open_font(KAI), open_font(HEI));
    let (source, target) = (Font::parse(&fa).unwrap(), Font::parse(&fb).unwrap());
    let ts = [0.5];
    let opts = options(Charset::parse("chars:永国字").unwrap());
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let run = run_glyphs(
        &source,
        &target,
        &ts,
        &opts,
        |m, s| {
            if s.out == '国' {
                panic!("injected failure");
            }
            m.glyph(s.out, s.source, s.target, &ts)
        },
        |m, s, why| m.fallback_glyph(s, &ts, why),
    );
    std::panic::set_hook(hook);
    let run = run.unwrap();
    let by_char = |c: char| run.report.per_glyph.iter().find(|g| g.ch == c).unwrap();
    let g = by_char('国');
    assert_eq!(g.method, Method::Fallback);
    let reason = g.reason.as_deref().unwrap();
    assert!(
        reason.contains("internal error") && reason.contains("injected failure"),
        "{reason}"
    );
    // The fallback glyph is the source's at t = 0.5, and the others are morphed as usual.
    let k = run.slots.iter().position(|s| s.out == '国').unwrap();
    assert!(!run.items[k][0].path.elements().is_empty());
    assert_eq!(by_char('永').method, Method::Stroke);
    assert_eq!(by_char('字').method, Method::Stroke);
}

/// The `t = 0` font of the fonts-test Kaiti → Heiti pair, five hanzi, fitted at `accuracy`:
/// its size in bytes, its mean IoU against the source, and per glyph its point count and its
/// source glyph's.
fn kai_hei_at_0(accuracy: Accuracy) -> (usize, f64, Vec<(char, usize, usize)>) {
    let (fa, fb) = (open_font(KAI), open_font(HEI));
    let (source, target) = (Font::parse(&fa).unwrap(), Font::parse(&fb).unwrap());
    let charset = Charset::parse("chars:永国的我字").unwrap();
    let opts = MorphOptions {
        accuracy,
        ..options(charset.clone())
    };
    let out = morph_fonts(&source, &target, &[0.0], &opts).unwrap();
    let file = parse_bytes(out.fonts[0].clone());
    let written = Font::parse(&file).unwrap();
    let iou = compare_fonts(&source, &written, &charset).mean(None);
    let own = |ch: char| point_count(&source.glyph_for_char(ch).unwrap().unwrap().path);
    let points = out
        .report
        .per_glyph
        .iter()
        .map(|g| (g.ch, g.points, own(g.ch)))
        .collect();
    (out.fonts[0].len(), iou, points)
}

/// A coarser fit accuracy writes fewer points and strays farther from the morphed shape; a finer
/// one the reverse (the user's trade between size and closeness).
#[test]
fn a_finer_fit_accuracy_is_closer_and_larger() {
    let (fine, coarse) = (
        kai_hei_at_0(Accuracy::Fixed(0.3)),
        kai_hei_at_0(Accuracy::Fixed(3.0)),
    );
    assert!(fine.0 > coarse.0, "sizes {} and {}", fine.0, coarse.0);
    assert!(fine.1 > coarse.1, "IoU {} and {}", fine.1, coarse.1);
}

/// By default a glyph whose inputs are drawn with more points than the default fit makes is
/// fitted more closely, with about its inputs' point count: the `t = 0` font is closer to the
/// source than a fixed 0.9 fit, and no glyph has much more than the larger of that fit's
/// points and its source glyph's.
#[test]
fn the_default_fit_spends_the_inputs_points() {
    let fixed = kai_hei_at_0(Accuracy::Fixed(FIT_ACCURACY));
    let default = kai_hei_at_0(Accuracy::Inputs);
    assert!(default.1 > fixed.1, "IoU {} against {}", default.1, fixed.1);
    let mut finer = 0;
    for (&(ch, n, own), &(_, n_fixed, _)) in default.2.iter().zip(&fixed.2) {
        assert!(
            n as f64 <= (n_fixed as f64).max(1.15 * own as f64),
            "{ch}: {n} points; {n_fixed} at {FIT_ACCURACY}, {own} in the source"
        );
        finer += (n > n_fixed) as usize;
    }
    assert!(finer > 0, "no glyph was fitted more closely");
}

/// Symbols whose contours differ between the fonts are morphed, not copied from an end, by the
/// generic method, and the report says how they were matched; their t = 0 and t = 1 are the
/// two fonts' glyphs:
/// - drawn joined in one font and apart in the other (the fonts-test fonts' ア and ァ: one
///   contour in AR PL KaitiM GB and AR PL SungtiL GB, two in WenQuanYi Micro Hei and
///   FandolHei, and ± the other way round in SungtiL → FandolHei): the joined shape is cut
///   among the parts;
/// - a counter one font closes and the other leaves open (δ and σ, a stroke's end left short
///   of the bowl in KaitiM and SungtiL, a closed bowl in WenQuanYi and FandolHei): the hole is
///   opened into the outline.
#[test]
fn glyphs_whose_contours_differ_between_the_fonts_are_morphed() {
    let cut = "different contours";
    let opened = "closes a counter";
    for (a, b, chars, how) in [
        (KAI, HEI, "アァ", cut),
        (SONG, FANDOL, "アァ±", cut),
        (KAI, HEI, "δσ", opened),
        (SONG, FANDOL, "σ", opened),
    ] {
        let (fa, fb) = (open_font(a), open_font(b));
        let (source, target) = (Font::parse(&fa).unwrap(), Font::parse(&fb).unwrap());
        let charset = Charset::from_chars(chars.chars());
        let out = morph_fonts(&source, &target, &[0.0, 1.0], &options(charset.clone())).unwrap();
        for g in &out.report.per_glyph {
            assert_eq!(g.method, Method::Generic, "{a} {}: {:?}", g.ch, g.reason);
            assert!(
                g.warnings.iter().any(|w| w.contains(how)),
                "{a} {}: {:?}",
                g.ch,
                g.warnings
            );
        }
        for (k, input) in [(0, &source), (1, &target)] {
            let file = parse_bytes(out.fonts[k].clone());
            let written = Font::parse(&file).unwrap();
            let c = compare_fonts(input, &written, &charset);
            assert_eq!(c.glyphs.len(), chars.chars().count());
            for g in &c.glyphs {
                assert!(g.iou >= 0.98, "{a} t={k} {}: IoU {}", g.ch, g.iou);
            }
            // The same contours as the font's own: cut pieces rejoined, opened holes closed.
            for ch in chars.chars() {
                let contours = |f: &Font| {
                    let path = f.glyph_for_char(ch).unwrap().unwrap().path;
                    Outline::from_path(&path, Affine::IDENTITY).contours().len()
                };
                assert_eq!(contours(&written), contours(input), "{a} t={k} {ch}");
            }
        }
    }
}
