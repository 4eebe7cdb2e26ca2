//! `zimorph preview`: a sheet of morph frames as SVG and PNG, and an HTML page whose variable
//! font loads in a real headless Chromium and changes shape when the slider moves.

mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::Command;

fn chromium() -> PathBuf {
    let path = std::env::var("ZIMORPH_CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".into());
    let path = PathBuf::from(path);
    assert!(
        path.exists(),
        "no Chromium at {}: install Debian's chromium (.ci/run does) or set ZIMORPH_CHROMIUM",
        path.display()
    );
    path
}

/// Runs headless Chromium on `url` with the flags a closed machine needs, and `extra`.
fn headless(profile: &Path, url: &str, extra: &[&str]) -> std::process::Output {
    Command::new(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--virtual-time-budget=5000",
            "--window-size=900,500",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(url)
        .output()
        .expect("run chromium")
}

#[test]
fn a_sheet_has_one_row_per_character_and_one_frame_per_t() {
    let dir = scratch("preview-sheet");
    let (a, b) = (font_path(KAI), font_path(SONG));
    let svg = dir.join("sheet.svg");
    let run = zimorph(&[
        "preview",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--chars",
        "永国",
        "--frames",
        "5",
        "-o",
        svg.to_str().unwrap(),
        "-q",
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg"));
    assert_eq!(
        text.matches("<path d=\"M").count(),
        2 * 5,
        "one filled path per frame"
    );
    assert_eq!(text.matches("t = ").count(), 5);
    // The frames differ from one another: the glyph changes along the row.
    let paths: Vec<&str> = text.lines().filter(|l| l.starts_with("<path")).collect();
    assert_ne!(paths[0], paths[4]);

    let png = dir.join("sheet.png");
    let run = zimorph(&[
        "preview",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--chars",
        "永国",
        "--frames",
        "5",
        "-o",
        png.to_str().unwrap(),
        "-q",
    ]);
    assert!(run.status.success());
    let pixmap = tiny_skia::Pixmap::load_png(&png).unwrap();
    let ink = pixmap.pixels().iter().filter(|p| p.red() < 128).count();
    let share = ink as f64 / pixmap.pixels().len() as f64;
    assert!(share > 0.02 && share < 0.5, "ink share {share}");

    // A sheet must be .svg or .png, and needs two frames.
    for (out, frames) in [("sheet.pdf", "5"), ("other.svg", "1")] {
        let run = zimorph(&[
            "preview",
            a.to_str().unwrap(),
            b.to_str().unwrap(),
            "--chars",
            "永",
            "--frames",
            frames,
            "-o",
            dir.join(out).to_str().unwrap(),
        ]);
        assert_eq!(run.status.code(), Some(2), "{out} {frames}");
        assert!(!dir.join(out).exists());
    }
}

#[test]
fn the_html_page_loads_the_variable_font_in_chromium_and_the_slider_changes_the_glyphs() {
    let dir = scratch("preview-html");
    let (a, b) = (font_path(KAI), font_path(HEI));
    let page = dir.join("page");
    let run = zimorph(&[
        "preview",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--chars",
        "永国字",
        "--html",
        page.to_str().unwrap(),
        "-q",
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert_font_valid(&page.join("morph-VF.ttf"));
    let url = |v: u32| format!("file://{}?v={v}", page.join("index.html").display());

    let dom = headless(&dir.join("profile-dom"), &url(30), &["--dump-dom"]);
    let dom = String::from_utf8_lossy(&dom.stdout);
    assert!(
        dom.contains("<title>zimorph: font loaded</title>") && dom.contains("data-loaded=\"yes\""),
        "document.fonts did not load the font: {}",
        dom.lines().take(8).collect::<Vec<_>>().join("\n")
    );

    // Screenshots with the slider at 0 and at 100: the sample text (below the slider) differs.
    let mut shots = Vec::new();
    for v in [0, 100] {
        let shot = dir.join(format!("shot-{v}.png"));
        let arg = format!("--screenshot={}", shot.display());
        let run = headless(&dir.join(format!("profile-{v}")), &url(v), &[&arg]);
        assert!(
            shot.exists(),
            "no screenshot: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        shots.push(tiny_skia::Pixmap::load_png(&shot).unwrap());
    }
    let width = shots[0].width() as usize;
    let below_slider = 130 * width;
    let ink = |p: &tiny_skia::Pixmap| {
        p.pixels()[below_slider..]
            .iter()
            .filter(|q| q.red() < 128)
            .count()
    };
    assert!(ink(&shots[0]) > 1000, "no text rendered at 0");
    assert!(ink(&shots[1]) > 1000, "no text rendered at 100");
    let changed = shots[0].pixels()[below_slider..]
        .iter()
        .zip(&shots[1].pixels()[below_slider..])
        .filter(|(x, y)| (x.red() as i32 - y.red() as i32).abs() > 64)
        .count();
    assert!(
        changed > 1000,
        "moving the slider changed only {changed} pixels of the text"
    );
}
