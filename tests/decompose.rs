//! Correspondence on the test fonts: every hanzi is cut into its template's strokes with the
//! template's vertex counts (so any two fonts are compatible), nothing panics, and on the
//! template's own font the strokes found are the template's.

mod common;
use common::*;
use zimorph::compare::percentile;
use zimorph::decompose::{decompose_chars, font_hanzi};
use zimorph::input::Font;
use zimorph::outline::Outline;
use zimorph::placement::Placement;
use zimorph::template::Templates;

fn run(name: &str) -> (Vec<zimorph::decompose::GlyphResult>, Placement) {
    let file = open_font(name);
    let font = Font::parse(&file).unwrap();
    let placement = Placement::estimate(&font);
    let chars = font_hanzi(&font);
    assert!(chars.len() > 300, "{name}: {} hanzi", chars.len());
    (
        decompose_chars(
            &font,
            &placement,
            Templates::embedded().unwrap(),
            &chars,
            &Default::default(),
        ),
        placement,
    )
}

#[test]
fn every_font_decomposes_into_compatible_strokes() {
    for name in ALL_FONTS {
        let (results, _) = run(name);
        let mut ok = 0;
        for r in &results {
            let t = r
                .template
                .as_ref()
                .expect("every GB2312 hanzi has a template");
            match &r.result {
                Ok(d) => {
                    assert_eq!(d.strokes.len(), t.strokes.len(), "{name} {}", r.ch);
                    for (s, poly) in d.strokes.iter().enumerate() {
                        assert_eq!(
                            poly.len(),
                            t.strokes[s].outline.len(),
                            "{name} {} stroke {s}",
                            r.ch
                        );
                        assert!(poly.iter().all(|p| p.x.is_finite() && p.y.is_finite()));
                    }
                    assert!((0.0..=1.0).contains(&d.iou));
                    ok += 1;
                }
                Err(e) => panic!("{name} {}: {e}", r.ch),
            }
        }
        assert_eq!(ok, results.len());
    }
}

/// Each decomposed glyph's reconstruction IoU.
fn reconstruction_ious(results: &[zimorph::decompose::GlyphResult]) -> Vec<f64> {
    results
        .iter()
        .filter_map(|r| r.result.as_ref().ok())
        .map(|d| d.iou)
        .collect()
}

#[test]
fn the_template_font_is_cut_into_the_template_strokes() {
    let (results, placement) = run(KAI);
    let ious = reconstruction_ious(&results);
    let mean = ious.iter().sum::<f64>() / ious.len() as f64;
    assert!(mean >= 0.97, "reconstruction IoU mean {mean:.4}");
    assert!(
        percentile(&ious, 5.0) >= 0.90,
        "reconstruction IoU p5 {:.4}",
        percentile(&ious, 5.0)
    );
    // Each recovered stroke lies on its template stroke. The font's units are the template's, so
    // the truth in the placed frame is the template stroke under the same placement. The issue
    // asks for a mean of at least 0.95 (measured: 0.980 on this subset, 0.982 on the full font).
    let mut stroke_ious = Vec::new();
    for r in &results {
        let (Some(t), Ok(d)) = (&r.template, &r.result) else {
            continue;
        };
        for (s, poly) in d.strokes.iter().enumerate() {
            let truth: Vec<kurbo::Point> = t.strokes[s]
                .outline
                .iter()
                .map(|p| placement.to_box * *p)
                .collect();
            stroke_ious.push(zimorph::geometry::iou(std::slice::from_ref(poly), &[truth]));
        }
    }
    let share = stroke_ious.iter().filter(|&&v| v >= 0.8).count() as f64 / stroke_ious.len() as f64;
    let mean = stroke_ious.iter().sum::<f64>() / stroke_ious.len() as f64;
    assert!(
        mean >= 0.95 && share >= 0.98,
        "stroke IoU mean {mean:.4}, share >= 0.8: {share:.4}"
    );
}

/// Fonts unlike the templates' Kaiti, held to the 0.97 / 0.90 and above, to floors
/// a little under their measured figures (the 5th percentile with some room, as a few glyphs'
/// registration can turn on the last bits of a matrix kernel that differs between CPUs).
/// Measured on these subsets: WenQuanYi 0.9880 / 0.9542, FandolHei 0.9873 / 0.9520, SungtiL
/// 0.9742 / 0.9329 (held to the mean, which it passes by less than the others).
/// The benchmark's replay of a glyph's registrations (what fewer retries would have kept and
/// cost) gives, at the threshold they were made with, the decomposition's own choice; with
/// no retry, the first try's.
fn replays_reproduce_the_kept_try(name: &str, results: &[zimorph::decompose::GlyphResult]) {
    let below = zimorph::strokes::DecomposeParams::default().retry_below;
    let mut retried = 0;
    for d in results.iter().filter_map(|r| r.result.as_ref().ok()) {
        let tries = &d.tries;
        let (iou, seconds) = tries.replay(below);
        assert_eq!(iou, d.iou, "{name}: replay at {below}");
        let first = tries.each[0];
        assert_eq!(tries.replay(0.0), (first.iou, first.seconds), "{name}");
        if tries.made > 1 {
            retried += 1;
            assert!(seconds > first.seconds && d.iou >= first.iou, "{name}");
        }
    }
    assert!(
        retried > 0,
        "{name}: no glyph was retried, the replay is untested"
    );
}

#[test]
fn other_styles_are_reconstructed_by_their_strokes() {
    for (name, mean_floor, p5_floor) in [
        (HEI, 0.982, 0.94),
        (FANDOL, 0.982, 0.94),
        (SONG, 0.97, 0.915),
    ] {
        let results = run(name).0;
        replays_reproduce_the_kept_try(name, &results);
        let ious = reconstruction_ious(&results);
        let mean = ious.iter().sum::<f64>() / ious.len() as f64;
        let p5 = percentile(&ious, 5.0);
        assert!(
            mean >= mean_floor && p5 >= p5_floor,
            "{name}: reconstruction IoU mean {mean:.4} p5 {p5:.4}"
        );
    }
}

#[test]
fn decompose_draws_a_sheet() {
    let dir = scratch("decompose-svg");
    let out = dir.join("strokes.svg");
    let run = zimorph(&[
        "decompose",
        font_path(HEI).to_str().unwrap(),
        "--chars",
        "永国",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let svg = std::fs::read_to_string(&out).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.matches("<polygon").count() > 20);
}

#[test]
fn decomposition_is_the_same_on_any_number_of_threads() {
    let file = open_font(SONG);
    let font = Font::parse(&file).unwrap();
    let placement = Placement::estimate(&font);
    let chars: Vec<char> = font_hanzi(&font).into_iter().step_by(7).collect();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            decompose_chars(
                &font,
                &placement,
                Templates::embedded().unwrap(),
                &chars,
                &Default::default(),
            )
        })
        .into_iter()
        .map(|r| r.result.map(|d| (d.strokes, d.iou, d.warnings)))
        .collect::<Vec<_>>()
    };
    let (one, two) = (run(1), run(2));
    assert!(one == two, "results differ between 1 and 2 threads");
    assert!(one == run(2), "results differ between runs");
}

#[test]
fn figures_taken_per_glyph_are_those_of_the_whole_results_in_order() {
    // What `bench decompose` relies on: each glyph's result reaches the closure, and the
    // figures come back in the order of the characters asked for, as decompose_chars gives them.
    let file = open_font(ALL_FONTS[0]);
    let font = Font::parse(&file).unwrap();
    let placement = Placement::estimate(&font);
    let templates = Templates::embedded().unwrap();
    let mut chars: Vec<char> = font_hanzi(&font).into_iter().take(24).collect();
    // One the templates lack and one the font lacks, each with its reason.
    chars.extend(['A', '\u{4DFF}']);
    let whole = decompose_chars(&font, &placement, templates, &chars, &Default::default());
    let figures = zimorph::decompose::decompose_chars_with(
        &font,
        &placement,
        templates,
        &chars,
        &Default::default(),
        |r| (r.ch, r.result.map(|d| (d.iou, d.strokes.len()))),
    );
    assert_eq!(figures.len(), chars.len());
    for ((r, f), &ch) in whole.iter().zip(&figures).zip(&chars) {
        assert_eq!((r.ch, f.0), (ch, ch));
        match (&r.result, &f.1) {
            (Ok(d), Ok((iou, strokes))) => {
                assert_eq!((d.iou, d.strokes.len()), (*iou, *strokes), "{ch}");
            }
            (Err(a), Err(b)) => assert_eq!(a, b, "{ch}"),
            _ => panic!("{ch}: one decomposed, the other not"),
        }
    }
    assert!(figures[..24].iter().all(|f| f.1.is_ok()));
    assert!(figures[24..].iter().all(|f| f.1.is_err()));
}

/// Debris a font's overlapping contours can leave in the union (a speck of three points a tenth
/// of a unit apart beside the outline, as FandolKai has in 508 hanzi) changes nothing: 字 with
/// such a speck beside any of twelve places of its outline is cut as it is without. Taken as a
/// contour, the speck beside one of them left the glyph without a skeleton.
#[test]
fn a_speck_beside_the_outline_changes_nothing() {
    use kurbo::{Affine, Point, Vec2};
    let file = open_font("gkai00mp-subset.ttf");
    let font = Font::parse(&file).unwrap();
    let placement = Placement::estimate(&font);
    let template = Templates::embedded().unwrap().get('字').unwrap();
    let mut path = font.glyph_for_char('字').unwrap().unwrap().path;
    path.apply_affine(placement.to_box);
    let clean = Outline::from_path(&path, Affine::IDENTITY);
    let want = zimorph::strokes::decompose(&template, &clean, &Default::default())
        .unwrap()
        .iou;
    let ring = &clean.contours()[0];
    let n = ring.len();
    for k in (0..n).step_by(n / 12) {
        let (a, b) = (ring[k], ring[(k + 1) % n]);
        let along = (b - a).normalize();
        let out = Vec2::new(along.y, -along.x);
        let q: Point = a + out * 0.05;
        let mut specked = path.clone();
        specked.move_to(q);
        specked.line_to(q + along * 0.13 + out * 0.007);
        specked.line_to(q + along * 0.004 + out * 0.06);
        specked.close_path();
        let outline = Outline::from_path(&specked, Affine::IDENTITY);
        let got = zimorph::strokes::decompose(&template, &outline, &Default::default())
            .unwrap_or_else(|e| panic!("speck at {k}: {e}"))
            .iou;
        assert_eq!(got, want, "speck at {k}");
        assert!(outline.contours() == clean.contours(), "speck at {k}");
    }
}
