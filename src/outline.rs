//! A glyph's outline in the template box, as the later stages need it: flattened (never
//! rasterised), made simple with a non-zero union (so contour direction and overlaps of the
//! font no longer matter: outer contours counter-clockwise, holes clockwise, the filled region
//! always on the left), and resampled evenly.

use crate::geometry::{
    flatten_keeping_area, perimeter, resample_closed, signed_area, union, Polygon, RingBoxes,
};
use kurbo::{Affine, BezPath, ParamCurveNearest, Point};

/// Flattening tolerance in template units (the chords are placed to keep the curves' area:
/// [`crate::geometry::flatten_keeping_area`]).
pub const FLATTEN_TOLERANCE: f64 = 0.25;

/// A ring of a glyph's union with less area than this (square template units) and thinner than
/// [`DEBRIS_WIDTH`] is debris of the union, not ink, and is left out: see [`is_debris`].
const DEBRIS_AREA: f64 = 50.0;
/// The mean width (twice the area over the perimeter, template units) below which a ring
/// smaller than [`DEBRIS_AREA`] is debris.
const DEBRIS_WIDTH: f64 = 2.0;

/// Whether a ring of a glyph's union is debris: a speck or sliver a few units long and under two
/// wide, left where the font's overlapping contours meet at a sharp tip or run along each other
/// (FandolKai has such rings in 508 of its 6763 hanzi, AR PL SungtiL GB in 16; the smallest have
/// three points a tenth of a unit apart). Such a ring holds no ink worth the name (under 0.005 %
/// of the template box), but taken as a contour it spoiled every stage after: resampled for the
/// skeleton, its edges cross the contour it lies against, so the grid triangulation refuses the
/// rings, and spade's, which takes them, fills by parity through the crossing and puts
/// counters and the space around the glyph inside (FandolKai's 厨: 335 000 square units
/// triangulated of 144 000); the skeleton then runs where there is no ink, and the registration
/// pulls the template into a corner (厨 reconstructed with IoU 0.650, 藏 0.349; 0.989 and 0.991
/// without the debris). The smallest real part of a glyph, a GB2312 symbol's dot, is several
/// units wide.
pub fn is_debris(ring: &[Point]) -> bool {
    let area = signed_area(ring).abs();
    area < DEBRIS_AREA && 2.0 * area < DEBRIS_WIDTH * perimeter(ring)
}

/// A glyph outline in the template box.
#[derive(Debug, Clone, PartialEq)]
pub struct Outline {
    /// Simple contours: outer counter-clockwise, holes clockwise.
    contours: Vec<Polygon>,
    /// Their bounding boxes, for the many area measures of strokes against the glyph (made
    /// with them, which is why neither can be changed alone).
    boxes: RingBoxes,
}

impl Outline {
    /// The outline of `path` (font units) mapped by `to_box` into the template box.
    pub fn from_path(path: &BezPath, to_box: Affine) -> Outline {
        let mut p = path.clone();
        p.apply_affine(to_box);
        let contours = union(&flatten_keeping_area(&p, FLATTEN_TOLERANCE))
            .into_iter()
            .filter(|c| c.len() >= 3 && !is_debris(c))
            .collect();
        Outline::new(contours)
    }

    /// The outline made of `contours` (simple, outer counter-clockwise, holes clockwise).
    pub fn new(contours: Vec<Polygon>) -> Outline {
        let boxes = RingBoxes::of(&contours);
        Outline { contours, boxes }
    }

    /// The simple contours: outer counter-clockwise, holes clockwise.
    pub fn contours(&self) -> &[Polygon] {
        &self.contours
    }

    /// The area of the polygon `p` inside the glyph ([`crate::geometry::overlap_area`], over
    /// the contours' run boxes).
    /// `simple`: `p` is known to be simple.
    pub fn overlap_area(&self, p: &[Point], simple: bool) -> f64 {
        crate::geometry::overlap_area(p, &self.contours, &self.boxes, simple)
    }

    /// The contours clipped to the box `window`, every winding number inside it kept
    /// ([`crate::geometry::rings_within`], over the contours' run boxes).
    pub fn within(&self, window: (f64, f64, f64, f64)) -> Vec<Polygon> {
        crate::geometry::rings_within(&self.contours, &self.boxes, window)
    }

    pub fn is_empty(&self) -> bool {
        self.contours.is_empty()
    }

    /// Every contour resampled to points about `step` apart (each contour keeps at least 3).
    pub fn resampled(&self, step: f64) -> Vec<Polygon> {
        self.contours
            .iter()
            .map(|c| resample_closed(c, step))
            .collect()
    }

    /// The nearest point on the outline to `p`, with the contour index, the edge index and the
    /// outward normal there (the filled region is on the left of every contour).
    pub fn nearest(&self, p: Point) -> Option<OutlinePoint> {
        let mut best: Option<(f64, OutlinePoint)> = None;
        for (ci, c) in self.contours.iter().enumerate() {
            let n = c.len();
            for i in 0..n {
                let (a, b) = (c[i], c[(i + 1) % n]);
                let line = kurbo::Line::new(a, b);
                let near = line.nearest(p, 1e-9);
                if best.as_ref().is_none_or(|(d, _)| near.distance_sq < *d) {
                    let d = b - a;
                    let len = d.hypot().max(1e-12);
                    let normal = kurbo::Vec2::new(d.y / len, -d.x / len);
                    let q = a.lerp(b, near.t);
                    best = Some((
                        near.distance_sq,
                        OutlinePoint {
                            point: q,
                            contour: ci,
                            edge: i,
                            t: near.t,
                            normal,
                        },
                    ));
                }
            }
        }
        best.map(|b| b.1)
    }
}

/// A point on an outline contour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutlinePoint {
    pub point: Point,
    pub contour: usize,
    /// The point lies on edge `edge` (from vertex `edge` to `edge + 1`) at parameter `t`.
    pub edge: usize,
    pub t: f64,
    /// Outward unit normal of that edge.
    pub normal: kurbo::Vec2,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::rect;

    fn path_of(rings: &[Polygon]) -> BezPath {
        let mut path = BezPath::new();
        for r in rings {
            path.move_to(r[0]);
            for &p in &r[1..] {
                path.line_to(p);
            }
            path.close_path();
        }
        path
    }

    #[test]
    fn debris_of_the_union_is_left_out() {
        // Two squares, and between them a speck of three points a tenth of a unit apart just
        // off the first one's side and a sliver half a unit wide; a speck of a hole inside the
        // first. (The debris lies within the squares' box, which sets the union's rounding.)
        let squares = [rect(0.0, 0.0, 100.0, 100.0), rect(150.0, 0.0, 250.0, 100.0)];
        let speck = vec![
            Point::new(100.05, 50.0),
            Point::new(100.057, 50.13),
            Point::new(100.11, 50.004),
        ];
        let sliver = rect(110.0, 10.0, 110.5, 50.0);
        let hole_speck = vec![
            Point::new(50.0, 50.0),
            Point::new(50.0, 50.1),
            Point::new(50.1, 50.0),
        ];
        let clean = Outline::from_path(&path_of(&squares), Affine::IDENTITY);
        assert_eq!(clean.contours().len(), 2);
        let mut rings = squares.to_vec();
        rings.extend([speck, sliver, hole_speck]);
        let specked = Outline::from_path(&path_of(&rings), Affine::IDENTITY);
        assert_eq!(specked.contours(), clean.contours());
        // A symbol's dot six units across is ink, however small.
        let mut dotted = squares.to_vec();
        dotted.push(rect(120.0, 0.0, 126.0, 6.0));
        let dotted = Outline::from_path(&path_of(&dotted), Affine::IDENTITY);
        assert_eq!(dotted.contours().len(), 3);
    }
}
