//! Benchmarks (`zimorph bench …`): the figures the issues are judged by, measured on full fonts.
//! Not timed tests: they print figures for a person to read and compare.

use crate::error::Result;
use crate::geometry::{flatten, iou, Polygon};
use crate::input::{Font, FontFile};
use crate::template::Templates;
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// Template figures: size, load time, union IoU against the Kaiti font they were drawn from, and
/// (with the data folder) the same for the source stroke curves and the build time.
pub fn templates(kaiti: &str, data_dir: Option<&Path>) -> Result<String> {
    let mut out = String::new();
    let bytes = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/templates/gb2312.zmt"))
        .unwrap_or_default();
    let mut loads = Vec::new();
    for _ in 0..5 {
        let t0 = Instant::now();
        let t = Templates::decode(&bytes)?;
        loads.push(t0.elapsed().as_secs_f64() * 1e3);
        std::hint::black_box(t);
    }
    loads.sort_by(|a, b| a.total_cmp(b));
    let t = Templates::embedded()?;
    let t0 = Instant::now();
    let decoded = t.iter().count();
    let all = t0.elapsed().as_secs_f64() * 1e3;
    out += &format!(
        "template file: {} bytes; load (decompress, index): median {:.1} ms of 5; decode all {decoded} templates: {all:.1} ms more\n",
        bytes.len(),
        loads[2]
    );
    let file = FontFile::open(kaiti)?;
    let font = Font::parse(&file)?;
    let ious: Vec<(f64, char)> = t
        .chars()
        .collect::<Vec<_>>()
        .par_iter()
        .filter_map(|&ch| {
            let tpl = t.get(ch)?;
            let g = font.glyph_for_char(tpl.ch)?.ok()?;
            let strokes: Vec<Polygon> = tpl.strokes.iter().map(|s| s.outline.clone()).collect();
            Some((iou(&strokes, &flatten(&g.path, 0.05)), tpl.ch))
        })
        .collect();
    out += &summary("union of template polygons vs font", &ious);
    if let Some(dir) = data_dir {
        let dir = crate::template_build::locate_data(dir)?;
        let t0 = Instant::now();
        let (_, report) = crate::template_build::build_all(&dir)?;
        out += &format!("build: {:.1} s; {report:?}\n", t0.elapsed().as_secs_f64());
        let src: Vec<(f64, char)> = crate::charset::gb2312_hanzi()
            .collect::<Vec<_>>()
            .par_iter()
            .filter_map(|&ch| {
                let text = std::fs::read_to_string(dir.join(format!("{ch}.json"))).ok()?;
                let v: serde_json::Value = serde_json::from_str(&text).ok()?;
                let strokes: Vec<Polygon> = v["strokes"]
                    .as_array()?
                    .iter()
                    .filter_map(|s| kurbo::BezPath::from_svg(s.as_str()?).ok())
                    .flat_map(|p| flatten(&p, 0.05))
                    .collect();
                let g = font.glyph_for_char(ch)?.ok()?;
                Some((iou(&strokes, &flatten(&g.path, 0.05)), ch))
            })
            .collect();
        out += &summary("union of source stroke curves vs font", &src);
    }
    Ok(out)
}

fn summary(label: &str, v: &[(f64, char)]) -> String {
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mean = s.iter().map(|x| x.0).sum::<f64>() / s.len().max(1) as f64;
    let below = s.iter().filter(|x| x.0 < 0.99).count();
    let below995 = s.iter().filter(|x| x.0 < 0.995).count();
    let worst: Vec<String> = s
        .iter()
        .take(10)
        .map(|(v, c)| format!("{c} {v:.4}"))
        .collect();
    format!(
        "{label}: n={} mean {mean:.5} min {:.4} below 0.99: {below}, below 0.995: {below995}; worst {}\n",
        s.len(),
        s.first().map(|x| x.0).unwrap_or(f64::NAN),
        worst.join(", ")
    )
}

/// How finely [`curve_ious`] flattens a glyph: far below the decomposition's
/// [`crate::outline::FLATTEN_TOLERANCE`], so that the IoU is the strokes' against the glyph's
/// curves themselves.
const CURVE_TOLERANCE: f64 = 0.01;

/// The reconstruction IoU of each glyph's strokes against its outline flattened to
/// [`CURVE_TOLERANCE`] (template units). The decomposition measures its strokes against the
/// outline flattened to [`crate::outline::FLATTEN_TOLERANCE`], which agrees with the curves
/// only so far (flattened plainly, AR PL SungtiL GB's hanzi to IoU 0.9964 on average, AR PL
/// KaitiM GB's brush curves 0.9944; keeping the curves' area, as it is,
/// [`crate::geometry::flatten_keeping_area`], 0.9981 and 0.9969), so the figure it reports
/// runs a little above the strokes' fidelity to the glyph itself.
fn curve_ious(
    font: &Font,
    placement: &crate::placement::Placement,
    strokes: &[(char, Vec<Polygon>)],
) -> Vec<f64> {
    use rayon::prelude::*;
    strokes
        .par_iter()
        .filter_map(|(ch, strokes)| {
            let mut path = font.glyph_for_char(*ch)?.ok()?.path;
            path.apply_affine(placement.to_box);
            Some(iou(strokes, &flatten(&path, CURVE_TOLERANCE)))
        })
        .collect()
}

/// Decomposition figures for one font over its GB2312 hanzi.
pub fn decompose(font_arg: &str, truth: bool, limit: Option<usize>) -> Result<String> {
    use crate::compare::percentile;
    let file = FontFile::open(font_arg)?;
    let font = Font::parse(&file)?;
    let templates = Templates::embedded()?;
    let t0 = Instant::now();
    let placement = crate::placement::Placement::estimate(&font);
    let place_time = t0.elapsed().as_secs_f64();
    let mut chars = crate::decompose::font_hanzi(&font);
    if let Some(n) = limit {
        chars.truncate(n);
    }
    let t1 = Instant::now();
    let mut ious = Vec::new();
    let mut failed = Vec::new();
    let mut warned = 0;
    let mut kinds: std::collections::BTreeMap<&str, usize> = Default::default();
    let mut stage = [0.0f64; 5];
    let mut stroke_ious = Vec::new();
    let mut worst: Vec<(f64, char)> = Vec::new();
    let mut iterations = [0usize; 2];
    // Glyphs by registrations made (1 to 1 + the retries), and by the try kept.
    use crate::strokes::RETRIES;
    let (mut made, mut kept, mut retry_seconds) =
        ([0usize; RETRIES + 1], [0usize; RETRIES + 1], 0.0);
    let mut all_tries = Vec::new();
    /// What the report needs of one glyph's decomposition.
    struct Figures {
        iou: f64,
        timings: [f64; 4],
        iterations: [usize; 2],
        tries: crate::strokes::Tries,
        kinds: std::collections::BTreeSet<&'static str>,
        stroke_ious: Vec<f64>,
        strokes: Vec<Polygon>,
    }
    // Each glyph's figures are taken on the thread that decomposed it, and its skeleton and
    // labels dropped there: one pass over the whole font, holding the figures and the strokes
    // (for the IoU against the glyph's curves, measured after the timed pass).
    let figures = crate::decompose::decompose_chars_with(
        &font,
        &placement,
        templates,
        &chars,
        &Default::default(),
        |r| {
            let figures = r.result.map(|d| Figures {
                // The truth in the placed frame: each template stroke under the placement.
                stroke_ious: match (truth, &r.template) {
                    (true, Some(t)) => d
                        .strokes
                        .iter()
                        .zip(&t.strokes)
                        .map(|(poly, st)| {
                            let truth: Polygon =
                                st.outline.iter().map(|p| placement.to_box * *p).collect();
                            iou(std::slice::from_ref(poly), &[truth])
                        })
                        .collect(),
                    _ => Vec::new(),
                },
                iou: d.iou,
                timings: d.timings,
                iterations: d.iterations,
                tries: d.tries,
                kinds: d.warnings.iter().map(|w| w.kind()).collect(),
                strokes: d.strokes,
            });
            (r.ch, r.read_time, figures)
        },
    );
    let mut kept_strokes = Vec::new();
    for (ch, read_time, f) in figures {
        stage[0] += read_time;
        match f {
            Ok(f) => {
                kept_strokes.push((ch, f.strokes));
                ious.push(f.iou);
                worst.push((f.iou, ch));
                for (k, t) in f.timings.iter().enumerate() {
                    stage[k + 1] += t;
                }
                for (sum, n) in iterations.iter_mut().zip(f.iterations) {
                    *sum += n;
                }
                made[f.tries.made as usize - 1] += 1;
                kept[f.tries.kept as usize] += 1;
                retry_seconds += f.tries.retry_seconds();
                all_tries.push(f.tries);
                if !f.kinds.is_empty() {
                    warned += 1;
                }
                for k in f.kinds {
                    *kinds.entry(k).or_default() += 1;
                }
                stroke_ious.extend(f.stroke_ious);
            }
            Err(e) => failed.push((ch, e)),
        }
    }
    let wall = t1.elapsed().as_secs_f64();
    let curve_ious = curve_ious(&font, &placement, &kept_strokes);
    worst.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mean = ious.iter().sum::<f64>() / ious.len().max(1) as f64;
    let mut out = format!(
        "{}: {} hanzi, {} decomposed, {} failed; placement {:?} ({:.3} s)\n",
        font_arg,
        chars.len(),
        ious.len(),
        failed.len(),
        placement.basis,
        place_time
    );
    out += &format!(
        "reconstruction IoU: mean {mean:.4}, p5 {:.4}, min {:.4}\n",
        percentile(&ious, 5.0),
        percentile(&ious, 0.0)
    );
    out += &format!(
        "against the glyph's curves (flattened to {CURVE_TOLERANCE} units, not {}; measured after the timed pass): mean {:.4}, p5 {:.4}, min {:.4}\n",
        crate::outline::FLATTEN_TOLERANCE,
        curve_ious.iter().sum::<f64>() / curve_ious.len().max(1) as f64,
        percentile(&curve_ious, 5.0),
        percentile(&curve_ious, 0.0)
    );
    if truth {
        let m = stroke_ious.iter().sum::<f64>() / stroke_ious.len().max(1) as f64;
        out += &format!(
            "strokes against their template strokes: n={} IoU mean {m:.4}, p5 {:.4}; share >= 0.8: {:.4}\n",
            stroke_ious.len(),
            percentile(&stroke_ious, 5.0),
            stroke_ious.iter().filter(|&&v| v >= 0.8).count() as f64 / stroke_ious.len().max(1) as f64
        );
    }
    let mut kv: Vec<(&str, usize)> = kinds.into_iter().collect();
    kv.sort_by_key(|a| std::cmp::Reverse(a.1));
    out += &format!(
        "glyphs with a warning: {warned} ({:.1} %); by kind: {}\n",
        100.0 * warned as f64 / ious.len().max(1) as f64,
        kv.iter()
            .take(5)
            .map(|(k, n)| format!("{k} {n}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    out += &format!(
        "wall {wall:.2} s on {} threads; summed per-stage CPU s: read+flatten {:.2}, skeleton {:.2}, affine CPD {:.2}, non-rigid CPD {:.2}, stroke fit + IoU {:.2}\n",
        rayon::current_num_threads(),
        stage[0],
        stage[1],
        stage[2],
        stage[3],
        stage[4]
    );
    out += &format!(
        "CPD iterations per glyph, mean: affine {:.1}, non-rigid {:.1}\n",
        iterations[0] as f64 / ious.len().max(1) as f64,
        iterations[1] as f64 / ious.len().max(1) as f64
    );
    let ordinals: [&str; RETRIES + 1] = ["first", "second", "third"];
    out += &format!(
        "registrations per glyph: {}; kept the {}; retries' CPU {retry_seconds:.2} s\n",
        made.iter()
            .enumerate()
            .map(|(k, n)| format!("{} for {n}", k + 1))
            .collect::<Vec<_>>()
            .join(", "),
        ordinals
            .iter()
            .zip(kept)
            .map(|(o, n)| format!("{o} {n}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    // What fewer retries would have kept and cost, replayed from the tries made.
    let below = crate::strokes::DecomposeParams::default().retry_below;
    let replays: Vec<String> = [below, 0.94, 0.93, 0.92, 0.90, 0.0]
        .into_iter()
        .filter(|&b| b <= below)
        .map(|b| {
            let (ious, seconds): (Vec<f64>, Vec<f64>) =
                all_tries.iter().map(|t| t.replay(b)).unzip();
            let mean = ious.iter().sum::<f64>() / ious.len().max(1) as f64;
            let name = match b {
                0.0 => "none".to_string(),
                _ if b == below => format!("below {b} (as made)"),
                _ => format!("below {b}"),
            };
            format!(
                "{name} {mean:.4} / {:.4}, {:.2} s",
                percentile(&ious, 5.0),
                seconds.iter().sum::<f64>()
            )
        })
        .collect();
    out += &format!(
        "retries replayed (IoU mean / p5, CPU of the registrations and fits): {}\n",
        replays.join("; ")
    );
    out += &format!(
        "worst: {}\n",
        worst
            .iter()
            .take(10)
            .map(|(v, c)| format!("{c} {v:.3}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    if !failed.is_empty() {
        out += &format!(
            "failed: {}\n",
            failed
                .iter()
                .take(10)
                .map(|(c, e)| format!("{c} ({e})"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(out)
}

/// CPD timing on a real registration problem: the skeleton of `ch` in `font_arg` against its
/// template's medians, normalised (zero mean, unit variance). Writes both sets to `dump` (one
/// "x y" per line) so that another implementation can run on identical points, and times
/// `iterations` affine and non-rigid iterations (no early stop) over `repeats` runs.
pub fn cpd(
    font_arg: &str,
    ch: char,
    dump: &Path,
    iterations: usize,
    repeats: usize,
) -> Result<String> {
    use crate::cpd::{affine, nonrigid, CpdParams};
    let file = FontFile::open(font_arg)?;
    let font = Font::parse(&file)?;
    let placement = crate::placement::Placement::estimate(&font);
    let glyph = font
        .glyph_for_char(ch)
        .ok_or_else(|| crate::Error::Argument(format!("{ch} is not in {font_arg}")))?
        .map_err(|e| crate::Error::Argument(e.to_string()))?;
    let outline = crate::outline::Outline::from_path(&glyph.path, placement.to_box);
    let x: Vec<kurbo::Point> = crate::skeleton::skeleton(&outline)
        .points
        .iter()
        .map(|p| p.0)
        .collect();
    let t = Templates::embedded()?
        .get(ch)
        .ok_or_else(|| crate::Error::Argument(format!("no template for {ch}")))?;
    let y: Vec<kurbo::Point> = t
        .strokes
        .iter()
        .flat_map(|s| s.median.iter().copied())
        .collect();
    let n = x.len() as f64;
    let c = x.iter().fold(kurbo::Vec2::ZERO, |a, p| a + p.to_vec2()) / n;
    let s = (x.iter().map(|p| (p.to_vec2() - c).hypot2()).sum::<f64>() / n).sqrt();
    let norm = |v: &[kurbo::Point]| -> Vec<kurbo::Point> {
        v.iter()
            .map(|p| ((p.to_vec2() - c) / s).to_point())
            .collect()
    };
    let (xn, yn) = (norm(&x), norm(&y));
    std::fs::create_dir_all(dump).map_err(|e| crate::Error::Output {
        path: dump.to_path_buf(),
        reason: e.to_string(),
    })?;
    for (name, pts) in [("X.txt", &xn), ("Y.txt", &yn)] {
        let text: String = pts
            .iter()
            .map(|p| format!("{:.12} {:.12}\n", p.x, p.y))
            .collect();
        std::fs::write(dump.join(name), text).map_err(|e| crate::Error::Output {
            path: dump.join(name),
            reason: e.to_string(),
        })?;
    }
    let params = CpdParams {
        w: 0.1,
        beta: 2.0,
        lambda: 2.0,
        max_iterations: iterations,
        tolerance: 0.0,
        rank: 40,
        sigma2: None,
        ridge: 0.0,
    };
    let time = |f: &dyn Fn()| -> f64 {
        let mut v: Vec<f64> = (0..repeats)
            .map(|_| {
                let t0 = Instant::now();
                f();
                t0.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        v.sort_by(|a, b| a.total_cmp(b));
        v[v.len() / 2]
    };
    let ta = time(&|| {
        std::hint::black_box(affine(&xn, &yn, &params));
    });
    let tn = time(&|| {
        std::hint::black_box(nonrigid(&xn, &yn, &params));
    });
    Ok(format!(
        "zimorph cpd: X {} points, Y {} points, {iterations} iterations; affine {ta:.3} ms, non-rigid {tn:.3} ms (median of {repeats})\n",
        xn.len(),
        yn.len()
    ))
}

/// Peak resident memory of this process so far, in MB (Linux; `None` elsewhere).
pub fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// A whole-charset morph of a font pair, from one correspondence pass written at t = 0, ½
/// and 1: per-stage times, peak memory, methods, fold-overs, warnings, endpoint fidelity (the
/// t = 0 font against the source and the t = 1 font against the target, exact IoU) and the size
/// of the t = ½ font against the inputs' own subsets of the charset.
pub fn morph(
    source_arg: &str,
    target_arg: &str,
    charset: &crate::charset::Charset,
    jobs: Option<usize>,
) -> Result<String> {
    use crate::charset::Class;
    use crate::compare::compare_fonts;
    use crate::convert::{convert_font, ConvertOptions};
    use crate::morph::{morph_fonts, Method, MorphOptions, STAGES};
    let (sf, tf) = (FontFile::open(source_arg)?, FontFile::open(target_arg)?);
    let (source, target) = (Font::parse(&sf)?, Font::parse(&tf)?);
    let opts = MorphOptions {
        jobs,
        ..MorphOptions::new(charset.clone())
    };
    let t0 = Instant::now();
    let result = morph_fonts(&source, &target, &[0.0, 0.5, 1.0], &opts)?;
    let wall = t0.elapsed().as_secs_f64();
    let r = &result.report;
    let mut out = format!(
        "morph {} -> {}: {} glyphs in {:.1} s wall (three t from one pass), peak RSS {:.0} MB\n",
        source_arg,
        target_arg,
        r.glyphs,
        wall,
        peak_rss_mb().unwrap_or(f64::NAN)
    );
    out += "CPU seconds per stage:";
    for name in STAGES {
        out += &format!(
            "  {name} {:.1}",
            r.stage_seconds.get(name).copied().unwrap_or(0.0)
        );
    }
    out += "\n";
    let hanzi: Vec<_> = r
        .per_glyph
        .iter()
        .filter(|g| crate::charset::is_gb2312_hanzi(g.ch))
        .collect();
    for m in Method::ALL {
        let n = r.count(m);
        let h = hanzi.iter().filter(|g| g.method == m).count();
        out += &format!(
            "method {:8} {n:5} glyphs ({:.2} %), of them hanzi {h} ({:.2} % of {} hanzi)\n",
            m.name(),
            100.0 * n as f64 / r.glyphs.max(1) as f64,
            100.0 * h as f64 / hanzi.len().max(1) as f64,
            hanzi.len()
        );
    }
    let folding: String = r
        .per_glyph
        .iter()
        .filter(|g| g.fold_over)
        .map(|g| g.ch)
        .collect();
    out += &format!(
        "fold-overs (a triangle inverted at t = 0.1 … 0.9): {} glyphs ({:.2} %): {folding}\n",
        r.fold_overs,
        100.0 * r.fold_overs as f64 / r.glyphs.max(1) as f64
    );
    let mesh = r
        .per_glyph
        .iter()
        .fold(crate::mesh::MeshReport::default(), |mut a, g| {
            a.add(&g.mesh);
            a
        });
    out += &format!(
        "mesh: {} inverted template triangles found; {} rings retriangulated, {} unmended ({} triangles left out), {} connection triangles dropped, {} flat triangles left out\n",
        mesh.inverted, mesh.retriangulated, mesh.unmended, mesh.left_out, mesh.dropped_links, mesh.flat
    );
    let mut kinds: std::collections::BTreeMap<&str, usize> = Default::default();
    for g in &r.per_glyph {
        for w in &g.warnings {
            *kinds.entry(w.as_str()).or_default() += 1;
        }
    }
    let mut kinds: Vec<_> = kinds.into_iter().collect();
    kinds.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(b.0)));
    out += &format!(
        "glyphs with warnings: {} ({:.1} %); most common: {}\n",
        r.with_warnings,
        100.0 * r.with_warnings as f64 / r.glyphs.max(1) as f64,
        kinds
            .iter()
            .take(5)
            .map(|(k, n)| format!("{k} ({n})"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let mut reasons: std::collections::BTreeMap<String, usize> = Default::default();
    for g in r.per_glyph.iter().filter(|g| g.method != Method::Stroke) {
        if let Some(why) = &g.reason {
            let key = why.split(" (").next().unwrap_or(why).to_string();
            *reasons.entry(key).or_default() += 1;
        }
    }
    let mut reasons: Vec<_> = reasons.into_iter().collect();
    reasons.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    out += &format!(
        "why not the stroke method: {}\n",
        reasons
            .iter()
            .take(6)
            .map(|(k, n)| format!("{k} ({n})"))
            .collect::<Vec<_>>()
            .join("; ")
    );
    // Endpoint fidelity.
    for (label, input, bytes, at_source) in [
        ("t=0 vs source", &source, &result.fonts[0], true),
        ("t=1 vs target", &target, &result.fonts[2], false),
    ] {
        let file = FontFile {
            spec: crate::input::FontSpec::parse("morphed.ttf")?,
            data: bytes.clone(),
        };
        let written = Font::parse(&file)?;
        let c = compare_fonts(input, &written, charset);
        for (name, class) in [
            ("hanzi", Some(Class::Hanzi)),
            ("symbols", Some(Class::Symbol)),
            ("all", None),
        ] {
            out += &format!(
                "fidelity {label} {name:8} IoU mean {:.4}  p5 {:.4}  min {:.4}\n",
                c.mean(class),
                c.percentile(class, 5.0),
                c.percentile(class, 0.0)
            );
        }
        // The same over the hanzi morphed by strokes only (a fallback reproduces its endpoint).
        let stroke: std::collections::BTreeSet<char> = r
            .per_glyph
            .iter()
            .filter(|g| g.method == Method::Stroke)
            .map(|g| g.ch)
            .collect();
        let v: Vec<f64> = c
            .glyphs
            .iter()
            .filter(|g| stroke.contains(&g.ch))
            .map(|g| g.iou)
            .collect();
        out += &format!(
            "fidelity {label} stroke-method glyphs only: IoU mean {:.4}  p5 {:.4}  (n={})\n",
            v.iter().sum::<f64>() / v.len().max(1) as f64,
            crate::compare::percentile(&v, 5.0),
            v.len()
        );
        // What the writing loses: the same glyphs' decomposition IoU (the stroke polygons
        // against the flattened glyph) beside the written font's.
        let written_iou: std::collections::HashMap<char, f64> =
            c.glyphs.iter().map(|g| (g.ch, g.iou)).collect();
        let pairs: Vec<(f64, f64)> = r
            .per_glyph
            .iter()
            .filter(|g| g.method == Method::Stroke)
            .filter_map(|g| {
                let d = if at_source {
                    g.source_iou
                } else {
                    g.target_iou
                }?;
                Some((d, *written_iou.get(&g.ch)?))
            })
            .collect();
        let n = pairs.len().max(1) as f64;
        out += &format!(
            "  the same glyphs' decomposition IoU mean {:.4}, written {:.4} (the rest is lost to the outline fit and rounding)\n",
            pairs.iter().map(|p| p.0).sum::<f64>() / n,
            pairs.iter().map(|p| p.1).sum::<f64>() / n
        );
        let worst: Vec<String> = c
            .worst(8)
            .iter()
            .map(|g| format!("{} {:.3}", g.ch, g.iou))
            .collect();
        out += &format!("  worst: {}\n", worst.join(", "));
    }
    // Size against the inputs' own subsets of the charset.
    let conv = ConvertOptions {
        charset: charset.clone(),
        family_name: None,
        upem: None,
    };
    let (a, _) = convert_font(&source, &conv)?;
    let (b, _) = convert_font(&target, &conv)?;
    let mean = (a.len() + b.len()) as f64 / 2.0;
    let mid = result.fonts[1].len() as f64;
    let points: Vec<f64> = r.per_glyph.iter().map(|g| g.points as f64).collect();
    out += &format!(
        "size: t=0.5 font {:.2} MB; inputs' subsets {:.2} and {:.2} MB; ratio to their mean {:.2}; points per glyph at t=0 mean {:.1}\n",
        mid / 1048576.0,
        a.len() as f64 / 1048576.0,
        b.len() as f64 / 1048576.0,
        mid / mean,
        points.iter().sum::<f64>() / points.len().max(1) as f64
    );
    // How the default fit spent the inputs' points (crate::morph::Accuracy::Inputs), at t = 0.
    let fitted: Vec<f64> = r.per_glyph.iter().filter_map(|g| g.accuracy).collect();
    let finer: Vec<f64> = fitted
        .iter()
        .copied()
        .filter(|&a| a < crate::morph::FIT_ACCURACY)
        .collect();
    out += &format!(
        "fit at t=0: {} glyphs within {}, {} finer (mean accuracy {:.2})\n",
        fitted.len() - finer.len(),
        crate::morph::FIT_ACCURACY,
        finer.len(),
        finer.iter().sum::<f64>() / finer.len().max(1) as f64
    );
    Ok(out)
}

/// `zimorph bench synthetic`: every GB2312 hanzi with a template (or the first `limit`) made
/// into a synthetic style at each strength and decomposed; the share of characters whose every
/// stroke is found (IoU ≥ 0.8 against the true stroke), mean per-stroke IoU, time per character,
/// and the characters most often wrong.
/// Draws the synthetic style `strength` of `chars` decomposed (to `output`, SVG) and lists
/// the strokes found wrong (IoU against the true stroke below the correct threshold).
pub fn synthetic_drawing(chars: &str, strength: &str, output: &Path) -> Result<String> {
    use crate::synthetic::{Strength, CORRECT_IOU};
    let strength = Strength::WITH_BASELINE
        .into_iter()
        .find(|s| s.name() == strength)
        .ok_or_else(|| {
            crate::Error::Argument(format!(
                "--strength {strength}: use none, mild, medium or strong"
            ))
        })?;
    let templates = Templates::embedded()?;
    crate::atomic::check_output(output, &[])?;
    let (results, scores): (Vec<_>, Vec<_>) =
        crate::synthetic::drawings(templates, chars, strength)
            .into_iter()
            .map(|d| (d.result, (d.stroke_iou, d.truth)))
            .unzip();
    // Over each glyph, the true outline of every stroke found wrong.
    let truths: Vec<Vec<Polygon>> = scores
        .iter()
        .map(|(ious, truth)| {
            ious.iter()
                .zip(truth)
                .filter(|(&v, _)| v < CORRECT_IOU)
                .flat_map(|(_, t)| t.iter().cloned())
                .collect()
        })
        .collect();
    crate::atomic::write_atomic(
        output,
        crate::draw::decomposition_sheet(&results, &truths).as_bytes(),
    )?;
    let mut out = String::new();
    for (r, (ious, _)) in results.iter().zip(&scores) {
        let wrong: Vec<String> = ious
            .iter()
            .enumerate()
            .filter(|(_, &v)| v < CORRECT_IOU)
            .map(|(k, v)| format!("stroke {} IoU {v:.2}", k + 1))
            .collect();
        let verdict = match (&r.result, wrong.is_empty()) {
            (Err(e), _) => format!("not decomposed: {e}"),
            (Ok(_), true) => "all strokes correct".to_string(),
            (Ok(_), false) => wrong.join(", "),
        };
        let _ = writeln!(out, "{}: {verdict}", r.ch);
    }
    Ok(out)
}

pub fn synthetic(limit: Option<usize>) -> Result<String> {
    use crate::synthetic::{summarise, trial, Strength, Trial};
    let templates = Templates::embedded()?;
    let mut chars: Vec<char> = crate::charset::gb2312_hanzi()
        .filter(|&c| templates.get(c).is_some())
        .collect();
    if let Some(n) = limit {
        chars.truncate(n);
    }
    let params = crate::strokes::DecomposeParams::default();
    let mut out = String::new();
    let mut wrong: std::collections::BTreeMap<char, (usize, f64)> = Default::default();
    for strength in Strength::WITH_BASELINE {
        let start = Instant::now();
        let trials: Vec<Trial> = chars
            .par_iter()
            .map(|&c| {
                let t = templates.get(c).expect("filtered above");
                trial(c, &t, strength, &params)
            })
            .collect();
        let s = summarise(strength, &trials);
        let _ = writeln!(
            out,
            "{:6}  {} characters: correct {:.2} %, mean stroke IoU {:.4}, {} not decomposed, {:.1} ms per character (CPU), {:.1} s wall",
            strength.name(),
            s.characters,
            100.0 * s.correct,
            s.mean_stroke_iou,
            s.failed,
            1000.0 * s.seconds_per_char,
            start.elapsed().as_secs_f64()
        );
        // How far off the wrong characters are: just under the bar, or a stroke lost.
        let mut bands = [0usize; 3];
        for t in trials.iter().filter(|t| !t.correct()) {
            let w = t.worst().map_or(0.0, |w| w.1);
            bands[if w >= 0.7 {
                0
            } else if w >= 0.5 {
                1
            } else {
                2
            }] += 1;
        }
        let _ = writeln!(
            out,
            "        wrong by worst stroke IoU: 0.7-0.8 {}, 0.5-0.7 {}, below 0.5 {}",
            bands[0], bands[1], bands[2]
        );
        if strength == Strength::None {
            // What fails with no change at all is a limit of the method, not of registration.
            let list: Vec<String> = trials
                .iter()
                .filter(|t| !t.correct())
                .take(30)
                .map(|t| {
                    let (k, w) = t.worst().unwrap_or((0, 0.0));
                    format!("{} (stroke {k} {w:.2})", t.ch)
                })
                .collect();
            let _ = writeln!(out, "        wrong with no change: {}", list.join(", "));
        }
        for t in trials
            .iter()
            .filter(|t| !t.correct() && t.strength != Strength::None)
        {
            let e = wrong.entry(t.ch).or_insert((0, 1.0));
            e.0 += 1;
            e.1 = e.1.min(t.worst().map_or(0.0, |w| w.1.max(0.0)));
        }
    }
    let mut worst: Vec<(char, (usize, f64))> = wrong.into_iter().collect();
    worst.sort_by(|a, b| b.1 .0.cmp(&a.1 .0).then(a.1 .1.total_cmp(&b.1 .1)));
    let list: Vec<String> = worst
        .iter()
        .take(20)
        .map(|(c, (n, w))| format!("{c} ({n}×, worst stroke {w:.2})"))
        .collect();
    let _ = writeln!(out, "most often wrong: {}", list.join(", "));
    Ok(out)
}
