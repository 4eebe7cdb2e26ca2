//! The embedded stroke templates: complete, geometrically valid, equal to the font they were drawn
//! from (AR PL KaitiM GB), and rebuilt byte-identically from the same data.

mod common;
use common::*;
use kurbo::Point;
use zimorph::geometry::{iou, signed_area, Polygon};
use zimorph::input::Font;
use zimorph::simple::is_simple;
use zimorph::template::Templates;
use zimorph::triangulate::triangle_area;

#[test]
fn all_6763_templates_are_valid_meshes() {
    let t = Templates::embedded().unwrap();
    assert_eq!(t.len(), 6763);
    for ch in zimorph::charset::gb2312_hanzi() {
        let tpl = t.get(ch).unwrap_or_else(|| panic!("no template for {ch}"));
        assert!(!tpl.strokes.is_empty());
        for (k, s) in tpl.strokes.iter().enumerate() {
            let n = s.outline.len();
            assert!(is_simple(&s.outline), "{ch} stroke {k}: not simple");
            let area = signed_area(&s.outline);
            assert!(area > 0.0, "{ch} stroke {k}: not counter-clockwise");
            assert_eq!(s.visible.len(), n);
            assert!(s.key_points.len() >= 3 && s.key_points.windows(2).all(|w| w[0] < w[1]));
            assert!(s.median.len() >= 2);
            for w in s.median.windows(2) {
                assert!((w[1] - w[0]).hypot() <= zimorph::template::MEDIAN_STEP + 1e-9);
            }
            for i in 0..n {
                let e = (s.outline[(i + 1) % n] - s.outline[i]).hypot();
                assert!(e <= 16.5, "{ch} stroke {k}: edge of {e:.2} units");
            }
            let mut tri_area = 0.0;
            for tri in &s.triangles {
                let a = triangle_area(
                    s.outline[tri[0] as usize],
                    s.outline[tri[1] as usize],
                    s.outline[tri[2] as usize],
                );
                assert!(
                    a > 1e-3,
                    "{ch} stroke {k}: degenerate or inverted triangle ({a})"
                );
                tri_area += a;
            }
            assert!(
                ((tri_area - area) / area).abs() < 1e-6,
                "{ch} stroke {k}: triangles cover {tri_area}, polygon {area}"
            );
        }
        // One connected component over all vertices.
        let (points, tris) = tpl.mesh();
        let mut parent: Vec<usize> = (0..points.len()).collect();
        fn find(p: &mut [usize], x: usize) -> usize {
            let mut r = x;
            while p[r] != r {
                r = p[r];
            }
            p[x] = r;
            r
        }
        for t in &tris {
            for k in 1..3 {
                let (a, b) = (
                    find(&mut parent, t[0] as usize),
                    find(&mut parent, t[k] as usize),
                );
                parent[a] = b;
            }
        }
        let root = find(&mut parent, 0);
        assert!(
            (0..points.len()).all(|i| find(&mut parent, i) == root),
            "{ch}: mesh is not connected"
        );
        for c in &tpl.connections {
            assert!(
                c.iter().any(|v| v.stroke != c[0].stroke),
                "{ch}: connection triangle within one stroke"
            );
            let p: Vec<Point> = c
                .iter()
                .map(|v| tpl.strokes[v.stroke as usize].outline[v.index as usize])
                .collect();
            assert!(
                triangle_area(p[0], p[1], p[2]) > 0.0,
                "{ch}: connection triangle degenerate or clockwise"
            );
        }
    }
}

#[test]
fn template_union_equals_the_kaiti_glyph() {
    let t = Templates::embedded().unwrap();
    let file = open_font(KAI);
    let font = Font::parse(&file).unwrap();
    let mut worst = (1.0, ' ');
    let mut n = 0;
    for ch in test_chars()
        .chars()
        .filter(|&c| zimorph::charset::is_gb2312_hanzi(c))
    {
        let glyph = font.glyph_for_char(ch).unwrap().unwrap();
        let strokes: Vec<Polygon> = t
            .get(ch)
            .unwrap()
            .strokes
            .iter()
            .map(|s| s.outline.clone())
            .collect();
        let v = iou(&strokes, &zimorph::geometry::flatten(&glyph.path, 0.05));
        if v < worst.0 {
            worst = (v, ch);
        }
        n += 1;
    }
    assert!(n > 300);
    assert!(
        worst.0 >= 0.995,
        "{}: union of template strokes has IoU {:.4} with the glyph",
        worst.1,
        worst.0
    );
}

#[test]
fn encoding_round_trips_and_corruption_is_an_error() {
    let t = Templates::embedded().unwrap();
    let some: Vec<_> = "永国字體".chars().filter_map(|c| t.get(c)).collect();
    assert_eq!(some.len(), 3); // 體 is not GB2312
    let small = Templates::from_vec(some.clone());
    let bytes = small.encode();
    let back = Templates::decode(&bytes).unwrap();
    assert_eq!(back, small);
    let mut sorted = some;
    sorted.sort_by_key(|t| t.ch);
    assert!(
        back.iter().collect::<Vec<_>>() == sorted,
        "templates come back in character order, unchanged"
    );
    for cut in [0, 4, 11, 20, bytes.len() / 2, bytes.len() - 1] {
        assert!(
            Templates::decode(&bytes[..cut]).is_err(),
            "truncated at {cut} decoded"
        );
    }
    let mut flipped = bytes.clone();
    let k = flipped.len() - 10;
    flipped[k] ^= 0x55;
    assert!(Templates::decode(&flipped).is_err());
}

#[test]
fn placement_reference_box_is_the_templates_median_ink_box() {
    let t = Templates::embedded().unwrap();
    let mut boxes: Vec<kurbo::Rect> = t
        .iter()
        .map(|tpl| {
            let pts = tpl.strokes.iter().flat_map(|s| s.outline.iter());
            let mut r = kurbo::Rect::new(
                f64::INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NEG_INFINITY,
            );
            for p in pts {
                r = kurbo::Rect::new(r.x0.min(p.x), r.y0.min(p.y), r.x1.max(p.x), r.y1.max(p.y));
            }
            r
        })
        .collect();
    let m = zimorph::placement::median_box(&mut boxes);
    let r = zimorph::placement::TEMPLATE_INK_BOX;
    for (a, b) in [(m.x0, r.x0), (m.y0, r.y0), (m.x1, r.x1), (m.y1, r.y1)] {
        assert!(
            (a - b).abs() <= 2.0,
            "median ink box {m:?} vs TEMPLATE_INK_BOX {r:?}"
        );
    }
}

#[test]
fn templates_rebuild_byte_identically_from_the_data() {
    let dir = std::env::var("ZIMORPH_HANZI_DATA").expect(
        "ZIMORPH_HANZI_DATA is not set: run the tests with `bash scripts/test.sh`, which installs hanzi-writer-data",
    );
    let (built, report) = zimorph::template_build::build_all(std::path::Path::new(&dir)).unwrap();
    assert_eq!(report.characters, 6763);
    let committed = std::fs::read(root().join("templates/gb2312.zmt")).unwrap();
    assert!(
        built.encode() == committed,
        "templates/gb2312.zmt differs from a fresh build; run `zimorph templates build {dir}`"
    );
}
