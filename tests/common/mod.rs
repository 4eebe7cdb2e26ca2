//! Helpers shared by the integration tests: test fonts, the binary, a scratch folder, and the
//! fontTools/OTS checker (tests/fontcheck.py, run with the Python that `scripts/test.sh` sets up).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub const KAI: &str = "gkai00mp-subset.ttf";
pub const SONG: &str = "gbsn00lp-subset.ttf";
pub const HEI: &str = "wqy-microhei-subset.ttf";
pub const FANDOL: &str = "FandolHei-subset.otf";
pub const ALL_FONTS: [&str; 4] = [KAI, SONG, HEI, FANDOL];

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn font_path(name: &str) -> PathBuf {
    root().join("fonts-test").join(name)
}

/// A test font, opened.
pub fn open_font(name: &str) -> zimorph::input::FontFile {
    zimorph::input::FontFile::open(font_path(name).to_str().unwrap()).unwrap()
}

/// The characters the test fonts were subset to.
pub fn test_chars() -> String {
    std::fs::read_to_string(root().join("fonts-test/chars.txt"))
        .unwrap()
        .trim()
        .to_string()
}

/// A fresh scratch folder under target/, unique per test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = root().join("target").join("test-scratch").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

pub fn zimorph(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_zimorph"))
        .args(args)
        .output()
        .expect("run zimorph")
}

pub fn python() -> PathBuf {
    if let Ok(p) = std::env::var("ZIMORPH_PYTHON") {
        return PathBuf::from(p);
    }
    let venv = root().join(".venv/bin/python");
    if venv.exists() {
        venv
    } else {
        PathBuf::from("python3")
    }
}

/// Runs tests/fontcheck.py on a font and returns its JSON verdict. Panics (fails the test) when
/// Python or its packages are missing: run `bash scripts/test.sh`, which installs them.
pub fn fontcheck(path: &Path) -> serde_json::Value {
    let out = Command::new(python())
        .arg(root().join("tests/fontcheck.py"))
        .arg(path)
        .output()
        .expect(
            "run python: use `bash scripts/test.sh`, which sets up .venv with fontTools and OTS",
        );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout.lines().last().unwrap_or_else(|| {
        panic!(
            "fontcheck printed nothing; stderr: {}",
            String::from_utf8_lossy(&out.stderr)
        )
    });
    serde_json::from_str(line).unwrap_or_else(|e| panic!("fontcheck output {line:?}: {e}"))
}

/// Asserts that fontTools and OTS both accept the font.
pub fn assert_font_valid(path: &Path) -> serde_json::Value {
    let v = fontcheck(path);
    assert_eq!(
        v["fonttools"],
        "ok",
        "fontTools rejects {}: {}",
        path.display(),
        v["fonttools"]
    );
    assert_eq!(
        v["ots"],
        "ok",
        "OTS rejects {}: {}",
        path.display(),
        v["ots"]
    );
    v
}

/// `zimorph morph A B -t T -o OUT --charset CHARSET`, then `extra`.
pub fn morph_cli(a: &Path, b: &Path, t: &str, out: &Path, charset: &str, extra: &[&str]) -> Output {
    let mut args = vec![
        "morph",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "-t",
        t,
        "-o",
        out.to_str().unwrap(),
        "--charset",
        charset,
    ];
    args.extend(extra);
    zimorph(&args)
}
