use zimorph::triangulate::{on_grid, triangle_area, triangulate_on_grid, triangulate_rings};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    for f in &a[1..] {
        let file = zimorph::input::FontFile::open(f).unwrap();
        let font = zimorph::input::Font::parse(&file).unwrap();
        let pl = zimorph::placement::Placement::estimate(&font);
        let (mut refused, mut leaked, mut spade_err) = (0, 0, 0);
        let mut ex = String::new();
        for ch in zimorph::decompose::font_hanzi(&font) {
            let Some(Ok(g)) = font.glyph_for_char(ch) else {
                continue;
            };
            let o = zimorph::outline::Outline::from_path(&g.path, pl.to_box);
            let rs: Vec<Vec<kurbo::Point>> = o
                .resampled(8.0)
                .into_iter()
                .map(|r| {
                    let mut r: Vec<kurbo::Point> =
                        r.into_iter().map(|p| on_grid(p, 64.0)).collect();
                    r.dedup();
                    while r.len() > 1 && r.first() == r.last() {
                        r.pop();
                    }
                    r
                })
                .filter(|r| r.len() >= 3)
                .collect();
            let refs: Vec<&[kurbo::Point]> = rs.iter().map(|r| r.as_slice()).collect();
            if triangulate_on_grid(&refs, 64.0).is_ok() {
                continue;
            }
            refused += 1;
            let pts: Vec<kurbo::Point> = rs.iter().flatten().copied().collect();
            let net: f64 = rs.iter().map(|r| zimorph::geometry::signed_area(r)).sum();
            match triangulate_rings(&refs) {
                Ok(t) => {
                    let area: f64 = t
                        .iter()
                        .map(|t| {
                            triangle_area(
                                pts[t[0] as usize],
                                pts[t[1] as usize],
                                pts[t[2] as usize],
                            )
                        })
                        .sum();
                    if (area - net).abs() > 0.005 * net.abs() {
                        leaked += 1;
                        ex.push(ch);
                        println!("  {ch} net {net:.0} tri {area:.0}");
                    }
                }
                Err(_) => spade_err += 1,
            }
        }
        println!(
            "{f}: grid refused {refused}, spade failed {spade_err}, spade area off {leaked} {ex}"
        );
    }
}
