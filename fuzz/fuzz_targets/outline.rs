//! Arbitrary bytes as a glyph outline — contours of line and quadratic segments with i16
//! coordinates in the template box — decomposed into the strokes of 永, 口 or 一 and morphed
//! generically against itself shifted. Exercises the geometry (flattening, unions, the chordal
//! axis, CPD, cutting, meshing, ARAP) on shapes no font has. Nothing may panic or hang.
#![no_main]
use kurbo::{BezPath, Point};
use libfuzzer_sys::fuzz_target;

fn path(data: &[u8]) -> BezPath {
    let mut p = BezPath::new();
    let mut it = data.chunks_exact(5);
    let mut open = false;
    for c in &mut it {
        let x = i16::from_le_bytes([c[1], c[2]]) as f64 / 16.0;
        let y = i16::from_le_bytes([c[3], c[4]]) as f64 / 16.0;
        let q = Point::new(x.clamp(-200.0, 1300.0), y.clamp(-300.0, 1200.0));
        match c[0] % 8 {
            0 => {
                if open {
                    p.close_path();
                }
                p.move_to(q);
                open = true;
            }
            1..=5 if open => p.line_to(q),
            _ if open => {
                let mid = Point::new(q.x + (c[0] as f64 - 128.0), q.y - (c[0] as f64 - 128.0));
                p.quad_to(mid, q);
            }
            _ => {}
        }
    }
    if open {
        p.close_path();
    }
    p
}

fuzz_target!(|data: &[u8]| {
    if data.is_empty() {
        return;
    }
    let ch = ['永', '口', '一'][data[0] as usize % 3];
    let shape = path(&data[1..]);
    let templates = zimorph::template::Templates::embedded().expect("embedded templates");
    let outline = zimorph::outline::Outline::from_path(&shape, kurbo::Affine::IDENTITY);
    if let Some(t) = templates.get(ch) {
        let _ = zimorph::strokes::decompose(&t, &outline, &Default::default());
    }
    let mut moved = shape.clone();
    moved.apply_affine(kurbo::Affine::translate((7.0, -3.0)) * kurbo::Affine::scale(1.1));
    let other = zimorph::outline::Outline::from_path(&moved, kurbo::Affine::IDENTITY);
    if let Ok(mesh) = zimorph::generic::generic_mesh(&outline.contours, &other.contours) {
        if let Ok(arap) = zimorph::arap::Interpolator::new(&mesh.source, &mesh.target, &mesh.tris) {
            let _ = arap.at(0.5);
        }
    }
});
