//! The correspondence on known answers: synthetic styles of a few hundred characters at three
//! strengths, whose true strokes are known, decomposed by the normal pipeline, each held to its
//! target share of characters with every stroke found. A regression in stroke cutting fails
//! here even where reconstruction IoU would not notice.

use rayon::prelude::*;
use zimorph::strokes::DecomposeParams;
use zimorph::synthetic::{summarise, trial, Strength};
use zimorph::template::Templates;

#[test]
fn synthetic_styles_are_cut_into_their_true_strokes() {
    let templates = Templates::embedded().unwrap();
    let chars: Vec<char> = zimorph::charset::gb2312_hanzi()
        .filter(|&c| templates.get(c).is_some())
        .step_by(25)
        .collect();
    assert!(chars.len() >= 250, "{}", chars.len());
    let params = DecomposeParams::default();
    let mut figures = Vec::new();
    for strength in Strength::ALL {
        let trials: Vec<_> = chars
            .par_iter()
            .map(|&c| trial(c, &templates.get(c).unwrap(), strength, &params))
            .collect();
        // Deterministic: the same style and result on a second run.
        let again = trial(
            chars[7],
            &templates.get(chars[7]).unwrap(),
            strength,
            &params,
        );
        assert_eq!(again.stroke_iou, trials[7].stroke_iou);
        let s = summarise(strength, &trials);
        eprintln!(
            "{}: {} characters, correct {:.2} %, mean stroke IoU {:.4}, {} not decomposed",
            strength.name(),
            s.characters,
            100.0 * s.correct,
            s.mean_stroke_iou,
            s.failed
        );
        figures.push(s);
    }
    // (correct share, mean stroke IoU): the targets for the share, and for the mean a floor
    // under what this sample measures (mild 1.000 / 0.982, medium 0.978 / 0.979, strong
    // 0.915 / 0.961).
    for (s, (correct, mean)) in figures
        .iter()
        .zip([(0.98, 0.975), (0.95, 0.97), (0.85, 0.95)])
    {
        assert!(
            s.correct >= correct && s.mean_stroke_iou >= mean,
            "{}: correct {:.4} (floor {correct}), mean stroke IoU {:.4} (floor {mean})",
            s.strength.name(),
            s.correct,
            s.mean_stroke_iou
        );
    }
    assert!(
        figures[0].correct >= figures[2].correct,
        "mild must be easier than strong"
    );
}
