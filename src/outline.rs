//! A glyph's outline in the template box, as the later stages need it: flattened (never
//! rasterised), made simple with a non-zero union (so contour direction and overlaps of the
//! font no longer matter: outer contours counter-clockwise, holes clockwise, the filled region
//! always on the left), and resampled evenly.

use crate::geometry::{flatten, resample_closed, union, Polygon, RingBoxes};
use kurbo::{Affine, BezPath, ParamCurveNearest, Point};

/// Flattening tolerance in template units.
pub const FLATTEN_TOLERANCE: f64 = 0.25;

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
        let contours = union(&flatten(&p, FLATTEN_TOLERANCE))
            .into_iter()
            .filter(|c| c.len() >= 3)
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
