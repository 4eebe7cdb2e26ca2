//! Benchmarks (`zimorph bench …`): the figures the issues are judged by, measured on full fonts.
//! Not timed tests: they print figures for a person to read and compare.

use crate::error::Result;
use crate::geometry::{flatten, iou, Polygon};
use crate::input::{Font, FontFile};
use crate::template::Templates;
use rayon::prelude::*;
use std::path::Path;
use std::time::Instant;

/// Template figures: size, load time, union IoU against the Kaiti font they were drawn from, and
/// (with the data folder) the same for the source stroke curves and the build time.
pub fn templates(kaiti: &str, data_dir: Option<&Path>) -> Result<String> {
    let mut out = String::new();
    let bytes = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/templates/gb2312.zmt")).unwrap_or_default();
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
    let worst: Vec<String> = s.iter().take(10).map(|(v, c)| format!("{c} {v:.4}")).collect();
    format!(
        "{label}: n={} mean {mean:.5} min {:.4} below 0.99: {below}, below 0.995: {below995}; worst {}\n",
        s.len(),
        s.first().map(|x| x.0).unwrap_or(f64::NAN),
        worst.join(", ")
    )
}
