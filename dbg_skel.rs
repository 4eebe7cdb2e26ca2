use zimorph::geometry::{flatten, union};
use zimorph::triangulate::{on_grid, triangulate_on_grid, triangulate_rings};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let file = zimorph::input::FontFile::open(&a[1]).unwrap();
    let font = zimorph::input::Font::parse(&file).unwrap();
    let pl = zimorph::placement::Placement::estimate(&font);
    for ch in a[2].chars() {
        let g = font.glyph_for_char(ch).unwrap().unwrap();
        let mut p = g.path.clone();
        p.apply_affine(pl.to_box);
        let rings = union(&flatten(&p, zimorph::outline::FLATTEN_TOLERANCE));
        for step in [8.0, 7.44] {
            let rs: Vec<Vec<kurbo::Point>> = rings
                .iter()
                .map(|r| {
                    let mut r: Vec<kurbo::Point> = zimorph::geometry::resample_closed(r, step)
                        .into_iter()
                        .map(|p| on_grid(p, 64.0))
                        .collect();
                    r.dedup();
                    while r.len() > 1 && r.first() == r.last() {
                        r.pop();
                    }
                    r
                })
                .filter(|r| r.len() >= 3)
                .collect();
            let refs: Vec<&[kurbo::Point]> = rs.iter().map(|r| r.as_slice()).collect();
            let grid = triangulate_on_grid(&refs, 64.0);
            let sp = triangulate_rings(&refs);
            let area = |t: &Vec<[u32; 3]>| {
                let pts: Vec<kurbo::Point> = rs.iter().flatten().copied().collect();
                t.iter()
                    .map(|t| {
                        zimorph::triangulate::triangle_area(
                            pts[t[0] as usize],
                            pts[t[1] as usize],
                            pts[t[2] as usize],
                        )
                    })
                    .sum::<f64>()
            };
            for (i, r) in rs.iter().enumerate() {
                println!(
                    "  ring {i}: n {} area {:.2}",
                    r.len(),
                    zimorph::geometry::signed_area(r)
                );
                if r.len() < 8 {
                    println!("    {:?}", r);
                }
            }
            println!(
                "{ch} step {step}: rings {} grid {:?} spade {:?} net area {:.0}",
                rs.len(),
                grid.as_ref().map(area),
                sp.as_ref().map(area),
                zimorph::geometry::net_area(&rings)
            );
        }
    }
}
