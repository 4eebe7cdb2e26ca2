//! `zimorph variable`: the variable font loads in fontTools and passes OTS, has the MRPH axis
//! with named instances and STAT, and fontTools' instancer gives, at axis 0, 50 and 100, the
//! shapes `zimorph morph` makes at t = 0, 0.5 and 1 — so the axis follows the morph — and at
//! the ends the source and target glyphs. The report's deviation figures are consistent.

mod common;
use common::*;
use std::path::Path;
use std::process::Command;
use zimorph::charset::Charset;
use zimorph::compare::{compare_fonts, percentile};
use zimorph::input::{Font, FontFile};

fn open(path: &Path) -> FontFile {
    FontFile::open(path.to_str().unwrap()).unwrap()
}

/// IoU mean and 5th percentile of two fonts over a charset.
fn similarity(a: &Path, b: &Path, charset: &Charset) -> (f64, f64, usize) {
    let (fa, fb) = (open(a), open(b));
    let (fa, fb) = (Font::parse(&fa).unwrap(), Font::parse(&fb).unwrap());
    let c = compare_fonts(&fa, &fb, charset);
    let ious: Vec<f64> = c.glyphs.iter().map(|g| g.iou).collect();
    (
        ious.iter().sum::<f64>() / ious.len() as f64,
        percentile(&ious, 5.0),
        ious.len(),
    )
}

#[test]
fn the_variable_font_is_valid_and_its_axis_follows_the_morph() {
    let dir = scratch("variable");
    // Hanzi of the test subsets plus a few symbols; 鬯 and ⒈ are not stroke morphs.
    let chars: String = test_chars()
        .chars()
        .step_by(6)
        .chain("，。⒈Ａ".chars())
        .collect();
    let charset_arg = format!("chars:{chars}");
    let charset = Charset::parse(&charset_arg).unwrap();
    let (a, b) = (font_path(KAI), font_path(HEI));
    let vf = dir.join("vf.ttf");
    let report = dir.join("vf.json");
    let run = zimorph(&[
        "variable",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "-o",
        vf.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
        "--charset",
        &charset_arg,
    ]);
    assert!(
        matches!(run.status.code(), Some(0) | Some(3)),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let verdict = assert_font_valid(&vf);
    let tables: Vec<&str> = verdict["tables"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_str().unwrap())
        .collect();
    for t in ["fvar", "gvar", "STAT", "glyf", "name"] {
        assert!(tables.contains(&t), "no {t} table: {tables:?}");
    }

    // The static morphs the axis must reproduce.
    for t in ["0", "0.5", "1"] {
        let out = dir.join(format!("morph-{t}.ttf"));
        let run = morph_cli(&a, &b, t, &out, &charset_arg, &["-q"]);
        assert!(matches!(run.status.code(), Some(0) | Some(3)));
    }
    let out = Command::new(python())
        .arg(root().join("tests/varcheck.py"))
        .arg(&vf)
        .arg(&dir)
        .args(["MRPH=0", "MRPH=50", "MRPH=100"])
        .output()
        .expect("run python (use scripts/test.sh)");
    assert!(
        out.status.success(),
        "instancer failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(String::from_utf8_lossy(&out.stdout).lines().last().unwrap()).unwrap();
    assert_eq!(v["axes"][0]["tag"], "MRPH");
    assert_eq!(v["axes"][0]["min"], 0.0);
    assert_eq!(v["axes"][0]["default"], 0.0);
    assert_eq!(v["axes"][0]["max"], 100.0);
    assert_eq!(v["instances"].as_array().unwrap().len(), 5);
    assert_eq!(v["stat_axes"][0], "MRPH");
    for (axis, t) in [("0", "0"), ("50", "0.5"), ("100", "1")] {
        let inst = dir.join(format!("MRPH-{axis}.ttf"));
        assert_font_valid(&inst);
        let (mean, p5, n) = similarity(&dir.join(format!("morph-{t}.ttf")), &inst, &charset);
        assert!(n >= chars.chars().count() - 1, "{n} glyphs compared");
        assert!(
            mean >= 0.97 && p5 >= 0.9,
            "axis {axis} against morph -t {t}: IoU mean {mean:.4} p5 {p5:.4}"
        );
    }
    // The ends against the input fonts: the source and target shapes (IoU mean ≥ 0.97).
    let (mean, _, _) = similarity(&a, &dir.join("MRPH-0.ttf"), &charset);
    assert!(mean >= 0.97, "axis 0 against the source: {mean:.4}");
    let (mean, _, _) = similarity(&b, &dir.join("MRPH-100.ttf"), &charset);
    assert!(mean >= 0.97, "axis 100 against the target: {mean:.4}");

    // The report: one deviation per axis value, the maximum among them, glyphs over the
    // limit counted, and every glyph accounted for.
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let dev: Vec<f64> = r["deviation_at"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d.as_f64().unwrap())
        .collect();
    assert_eq!(dev.len(), 101);
    let max = dev.iter().copied().fold(0.0, f64::max);
    assert!((max - r["max_deviation"].as_f64().unwrap()).abs() < 1e-9);
    // At the masters at 0 and 100 only rounding (≤ 0.71), simplification (≤ 0.5) and, away
    // from the default, inferred deltas (≤ 0.5) remain.
    assert!(
        dev[0] <= 1.25 && dev[100] <= 1.75,
        "{} {}",
        dev[0],
        dev[100]
    );
    if r["over_limit"].as_u64().unwrap() == 0 {
        assert!(max <= 2.0, "max deviation {max}");
    }
    let moving = r["moving_glyphs"].as_u64().unwrap();
    let masters: u64 = r["masters"]
        .as_object()
        .unwrap()
        .values()
        .map(|n| n.as_u64().unwrap())
        .sum();
    assert_eq!(masters, moving);
    assert!(
        moving + r["switching_glyphs"].as_u64().unwrap() <= r["morph"]["glyphs"].as_u64().unwrap()
    );
}

#[test]
fn bad_variable_options_are_refused_before_any_work() {
    let dir = scratch("variable-refuse");
    let out = dir.join("vf.ttf");
    let (a, b) = (font_path(KAI), font_path(HEI));
    for args in [
        ["--masters", "1"],
        ["--tolerance", "3"],
        ["--tolerance", "0"],
    ] {
        let mut all = vec![
            "variable",
            a.to_str().unwrap(),
            b.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ];
        all.extend(args);
        let run = zimorph(&all);
        assert_eq!(run.status.code(), Some(2), "{args:?}");
        assert!(!out.exists(), "{args:?} wrote a font");
    }
}
