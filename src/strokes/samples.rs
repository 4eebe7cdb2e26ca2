//! The glyph's outline as the stroke fit reads it: samples every [`SAMPLE_STEP`] units with
//! their normals and the way along the outline between two of them ([`Samples`]), the
//! grids that find the samples near a point ([`SampleGrid`]) and the carried strokes' edges
//! near a sample ([`EdgeGrid`]), and how much of a stroke's own outline a fit runs along.

use super::*;

/// Outline samples with their contour, arc position and outward normal.
pub(super) struct Samples {
    pub(super) pts: Vec<Point>,
    pub(super) normal: Vec<Vec2>,
    pub(super) contour: Vec<usize>,
    pub(super) arc: Vec<f64>,
    /// Per contour: first sample index, sample count, length.
    pub(super) rings: Vec<(usize, usize, f64)>,
}

impl Samples {
    pub(super) fn new(outline: &Outline) -> Samples {
        let mut s = Samples {
            pts: Vec::new(),
            normal: Vec::new(),
            contour: Vec::new(),
            arc: Vec::new(),
            rings: Vec::new(),
        };
        for (ci, c) in outline.contours().iter().enumerate() {
            let ring = resample_closed(c, SAMPLE_STEP);
            let n = ring.len();
            let start = s.pts.len();
            let mut len = 0.0;
            for i in 0..n {
                let (prev, next) = (ring[(i + n - 1) % n], ring[(i + 1) % n]);
                let d = next - prev;
                let l = d.hypot().max(1e-12);
                s.pts.push(ring[i]);
                s.normal.push(Vec2::new(d.y / l, -d.x / l));
                s.contour.push(ci);
                s.arc.push(len);
                len += (next - ring[i]).hypot();
            }
            s.rings.push((start, n, len));
        }
        s
    }

    /// The samples of contour `c` strictly between arc lengths `a0` and `a1` (`a0 <= a1`,
    /// unwrapped: `a1` may pass the contour's length), with their unwrapped arc lengths.
    fn between(&self, c: usize, a0: f64, a1: f64) -> impl Iterator<Item = (usize, f64)> + '_ {
        let (start, n, len) = self.rings[c];
        let arcs = &self.arc[start..start + n];
        let lap = (a0 / len).floor();
        let first = arcs.partition_point(|&v| v <= a0 - lap * len);
        (first..)
            .map(move |k| {
                let (turns, i) = (k / n, k % n);
                (start + i, arcs[i] + (lap + turns as f64) * len)
            })
            .take_while(move |&(_, a)| a < a1)
            .take(n)
    }

    /// The way from arc length `a0` to `a1` along contour `c` (unwrapped, `a0 <= a1`), with
    /// every detour through samples that `claim` says are not this stroke's cut off by its
    /// chord.
    ///
    /// Where another stroke joins this one, the glyph's outline leaves this stroke's edge,
    /// runs round the other stroke and comes back: walking it would wrap this stroke round the
    /// other one. A stretch not this stroke's counts as a detour only when it is much longer
    /// than its chord (so an edge merely labelled to a neighbour, running about straight, is
    /// kept) and mostly claimed by other strokes ([`DETOUR_CLAIMED`]; samples no carried
    /// stroke fits are as often this stroke's own, where the field carried it poorly).
    ///
    /// Measured on the first 1500 hanzi (bench synthetic; bench decompose): with no cut,
    /// synthetic none / mild / medium / strong correct 98.47 / 97.27 / 94.87 / 81.53 %; cutting
    /// every detour not this stroke's 99.67 / 99.33 / 97.73 / 83.80 % but WenQuanYi's
    /// reconstruction IoU 0.9760 → 0.9696 (strokes no longer wrapped round a neighbour the
    /// registration lost); with the 0.7 claimed share 99.67 / 99.40 / 97.80 / 84.07 %,
    /// WenQuanYi 0.9761, SungtiL 0.9523 → 0.9541.
    pub(super) fn way(&self, c: usize, a0: f64, a1: f64, claim: &dyn Fn(usize) -> Claim) -> Way {
        let mut pieces = Vec::new();
        // The start of the stretch of outline not yet emitted; where the current run of
        // samples not this stroke's began (the arc of the last own sample before it), with its
        // sample count and how many of those another stroke claims.
        let mut from = a0;
        let mut run: Option<(f64, usize, usize)> = None;
        let close = |pieces: &mut Vec<Piece>,
                     (start, n, other): (f64, usize, usize),
                     end: f64,
                     from: &mut f64| {
            let (p, q) = (self.at(c, start), self.at(c, end));
            let chord = (q - p).hypot();
            if end - start > 2.0 * chord + DETOUR_SLACK && other as f64 >= DETOUR_CLAIMED * n as f64
            {
                if start > *from {
                    pieces.push(Piece::Along(*from, start));
                }
                pieces.push(Piece::Chord(p, q));
                *from = end;
            }
        };
        for (i, a) in self.between(c, a0, a1) {
            let k = claim(i);
            match (&mut run, k) {
                (None, Claim::Own) => {}
                (None, _) => {
                    run = Some(((a - SAMPLE_STEP).max(a0), 1, (k == Claim::Other) as usize))
                }
                (Some(r), Claim::Own) => {
                    close(&mut pieces, *r, a, &mut from);
                    run = None;
                }
                (Some(r), _) => {
                    r.1 += 1;
                    r.2 += (k == Claim::Other) as usize;
                }
            }
        }
        if let Some(r) = run {
            close(&mut pieces, r, a1, &mut from);
        }
        if a1 > from || pieces.is_empty() {
            pieces.push(Piece::Along(from, a1));
        }
        Way {
            contour: c,
            length: pieces.iter().map(|p| p.length()).sum(),
            pieces,
        }
    }

    /// The sample at or just before arc length `a` (wrapped) along contour `c`.
    pub(super) fn sample_at(&self, c: usize, a: f64) -> usize {
        let (start, n, len) = self.rings[c];
        let a = a.rem_euclid(len);
        let arcs = &self.arc[start..start + n];
        start + arcs.partition_point(|&v| v <= a).clamp(1, n) - 1
    }

    /// The point at arc length `a` (wrapped) along contour `c`.
    pub(super) fn at(&self, c: usize, a: f64) -> Point {
        let (start, n, len) = self.rings[c];
        let a = a.rem_euclid(len);
        let arcs = &self.arc[start..start + n];
        let i = self.sample_at(c, a) - start;
        let next_arc = if i + 1 < n { arcs[i + 1] } else { len };
        let f = if next_arc > arcs[i] {
            (a - arcs[i]) / (next_arc - arcs[i])
        } else {
            0.0
        };
        self.pts[start + i].lerp(self.pts[start + (i + 1) % n], f)
    }
}

/// How many of stroke `own`'s outline samples lie on `poly`'s boundary (within
/// [`ON_OUTLINE`]): how much of its own part of the glyph's outline a fit of the stroke runs
/// along.
pub(super) fn along_own(
    poly: &[Point],
    own: u16,
    labels: &[Option<u16>],
    grid: &SampleGrid,
    samples: &Samples,
) -> usize {
    let n = poly.len();
    let mut on = vec![false; samples.pts.len()];
    for k in 0..n {
        let (a, b) = (poly[k], poly[(k + 1) % n]);
        let edge = kurbo::Line::new(a, b);
        // Every sample within ON_OUTLINE of the edge lies in its box widened by that much
        // (for an edge along an axis, a far narrower box than the square round its middle).
        let lo = Point::new(a.x.min(b.x) - ON_OUTLINE, a.y.min(b.y) - ON_OUTLINE);
        let hi = Point::new(a.x.max(b.x) + ON_OUTLINE, a.y.max(b.y) + ON_OUTLINE);
        grid.in_box(lo, hi, |i| {
            if !on[i]
                && labels[i] == Some(own)
                && kurbo::ParamCurveNearest::nearest(&edge, samples.pts[i], 1e-9).distance_sq
                    <= ON_OUTLINE * ON_OUTLINE
            {
                on[i] = true;
            }
        });
    }
    on.iter().filter(|&&v| v).count()
}

/// A sample this near a stroke's boundary lies on it (template units).
const ON_OUTLINE: f64 = 1.5;

/// Key points this near a carried median's end (template units) shape the stroke's end cap:
/// see [`register_and_fit`], where a stroke is fitted with and without them.
const CAP_RADIUS: f64 = 20.0;

/// Whether `p` lies in an end cap: within [`CAP_RADIUS`] of one of the median's `ends`.
pub(super) fn in_cap(p: Point, ends: &[Point]) -> bool {
    ends.iter().any(|e| (p - *e).hypot() < CAP_RADIUS)
}

/// A foreign stretch of outline this much longer than twice its chord is a detour round
/// another stroke (template units).
const DETOUR_SLACK: f64 = 10.0;

/// At least this share of a detour's samples must be claimed by another stroke (the rest by
/// none), so that a stretch of this stroke's own outline that no carried stroke fits is kept.
const DETOUR_CLAIMED: f64 = 0.7;

/// Whose an outline sample is, seen from one stroke.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Claim {
    Own,
    Other,
    Nobody,
}

/// A part of a [`Way`]: a stretch of one contour (unwrapped arc lengths), or a straight chord.
enum Piece {
    Along(f64, f64),
    Chord(Point, Point),
}

impl Piece {
    fn length(&self) -> f64 {
        match self {
            Piece::Along(a, b) => b - a,
            Piece::Chord(p, q) => (*q - *p).hypot(),
        }
    }
}

/// A way along a contour with detours round other strokes cut short ([`Samples::way`]).
pub(super) struct Way {
    contour: usize,
    pieces: Vec<Piece>,
    pub(super) length: f64,
}

impl Way {
    /// The point at fraction `f` of the way's length.
    pub(super) fn at(&self, samples: &Samples, f: f64) -> Point {
        let mut rest = f * self.length;
        for (k, piece) in self.pieces.iter().enumerate() {
            let l = piece.length();
            if rest <= l || k + 1 == self.pieces.len() {
                let u = if l > 0.0 {
                    (rest / l).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                return match piece {
                    Piece::Along(a, b) => samples.at(self.contour, a + (b - a) * u),
                    Piece::Chord(p, q) => p.lerp(*q, u),
                };
            }
            rest -= l;
        }
        samples.at(self.contour, 0.0)
    }
}

/// Outward normals of a counter-clockwise polygon at its vertices.
pub(super) fn vertex_normals(poly: &[Point]) -> Vec<Vec2> {
    let n = poly.len();
    (0..n)
        .map(|i| {
            let d = poly[(i + 1) % n] - poly[(i + n - 1) % n];
            let l = d.hypot().max(1e-12);
            Vec2::new(d.y / l, -d.x / l)
        })
        .collect()
}

/// One polygon edge as the cutting step measures it: its start, its vector and squared length,
/// and its outward normal (for a counter-clockwise polygon), worked out once per edge rather
/// than at every query that meets it.
#[derive(Clone, Copy)]
struct Edge {
    a: Point,
    ab: Vec2,
    l2: f64,
    normal: Vec2,
    poly: u16,
    index: u32,
}

impl Edge {
    fn new(a: Point, b: Point, poly: u16, index: u32) -> Edge {
        let ab = b - a;
        let l2 = ab.hypot2();
        let l = l2.sqrt().max(1e-12);
        Edge {
            a,
            ab,
            l2,
            normal: Vec2::new(ab.y / l, -ab.x / l),
            poly,
            index,
        }
    }

    /// Squared distance from `p`: to the nearest point a + t·ab, t = (p − a)·ab / |ab|²
    /// clamped to [0, 1]. Without branches: which of the three cases holds (beyond either
    /// end, or between) varies from one edge of a query to the next, so a branch on it is
    /// mispredicted often. The clamped t gives the ends exactly (a + ab·0 = a, a + ab·1 =
    /// a + ab), and a point edge (ab = 0) its one point.
    fn distance2(&self, p: Point) -> f64 {
        let ap = p - self.a;
        let dot = ap.dot(self.ab);
        let t = if self.l2 > 0.0 {
            (dot / self.l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (p - (self.a + self.ab * t)).hypot2()
    }
}

/// A uniform grid over a box, each cell holding the items filed in it: the outline samples
/// ([`SampleGrid`]) or the carried strokes' edges ([`EdgeGrid`]). Every cell's items lie in
/// one array, cell after cell, in the order they were filed, so that a query reads
/// neighbouring cells from neighbouring memory (a vector per cell scattered them over the
/// heap).
struct Grid<T> {
    origin: Point,
    cell: f64,
    cols: usize,
    rows: usize,
    /// Cell k's items are `items[start[k]..start[k + 1]]`.
    start: Vec<u32>,
    items: Vec<T>,
}

impl<T: Clone> Grid<T> {
    /// Cells `cell` units wide over the box (x0, y0, x1, y1), at most `max` a side, each item
    /// of `items` (with its box, from `lo` to `hi`) filed in every cell its box meets; no cells
    /// at all if the box is not finite (nothing to file). The items are put in their cells by a
    /// counting sort ([`crate::buckets::buckets`]), which keeps the filing order within each.
    fn new(
        (x0, y0, x1, y1): (f64, f64, f64, f64),
        cell: f64,
        max: usize,
        items: impl IntoIterator<Item = (Point, Point, T)>,
    ) -> Grid<T> {
        let (origin, cols, rows) = if x0.is_finite() && x1.is_finite() {
            (
                Point::new(x0, y0),
                (((x1 - x0) / cell).floor() as usize + 1).min(max),
                (((y1 - y0) / cell).floor() as usize + 1).min(max),
            )
        } else {
            (Point::ZERO, 0, 0)
        };
        let mut grid = Grid {
            origin,
            cell,
            cols,
            rows,
            start: vec![0; cols * rows + 1],
            items: Vec::new(),
        };
        if grid.is_empty() {
            return grid;
        }
        let mut filed: Vec<(u32, T)> = Vec::new();
        for (lo, hi, item) in items {
            let ((cx0, cy0), (cx1, cy1)) = (grid.cell_of(lo), grid.cell_of(hi));
            for cy in cy0..=cy1 {
                for cx in cx0..=cx1 {
                    filed.push(((cy * cols + cx) as u32, item.clone()));
                }
            }
        }
        (grid.start, grid.items) = crate::buckets::buckets(cols * rows, filed);
        grid
    }

    fn is_empty(&self) -> bool {
        self.cols == 0
    }

    /// The cell holding `p`, clamped to the grid.
    fn cell_of(&self, p: Point) -> (usize, usize) {
        (
            cell_index(p.x, self.origin.x, self.cell, self.cols),
            cell_index(p.y, self.origin.y, self.cell, self.rows),
        )
    }

    /// The items of cell k (column + row · cols).
    fn cell_items(&self, k: usize) -> &[T] {
        &self.items[self.start[k] as usize..self.start[k + 1] as usize]
    }

    /// Calls `f` with the items of every cell the box from `lo` to `hi` meets (an item filed
    /// in several of them, once for each).
    fn in_box(&self, lo: Point, hi: Point, mut f: impl FnMut(&T)) {
        let ((cx0, cy0), (cx1, cy1)) = (self.cell_of(lo), self.cell_of(hi));
        for cy in cy0..=cy1 {
            for item in &self.items[self.start[cy * self.cols + cx0] as usize
                ..self.start[cy * self.cols + cx1 + 1] as usize]
            {
                f(item);
            }
        }
    }
}

/// A uniform grid over the edges of several polygons, for "nearest edge of each polygon
/// within a radius" queries (the cutting step asks this for every outline sample). A cell
/// holds the edges whose bounding box meets it.
pub(super) struct EdgeGrid(Grid<Edge>);

impl EdgeGrid {
    pub(super) fn new(polys: &[Polygon], cell: f64) -> EdgeGrid {
        let edges = polys.iter().enumerate().flat_map(|(s, poly)| {
            let n = poly.len();
            (0..n).map(move |i| {
                let (a, b) = (poly[i], poly[(i + 1) % n]);
                let (lo, hi) = (
                    Point::new(a.x.min(b.x), a.y.min(b.y)),
                    Point::new(a.x.max(b.x), a.y.max(b.y)),
                );
                (lo, hi, Edge::new(a, b, s as u16, i as u32))
            })
        });
        let grid = Grid::new(
            crate::geometry::bbox(polys.iter().flatten()),
            cell,
            1024,
            edges,
        );
        EdgeGrid(grid)
    }

    /// For every polygon, its nearest edge to `p` among those within `radius`, into `out`
    /// (which lists the polygons that have one). Ties go to the lower edge index, so the answer
    /// is the one a full scan of each polygon would give.
    pub(super) fn nearest_per_stroke(&self, p: Point, radius: f64, out: &mut NearestEdges) {
        out.clear();
        let g = &self.0;
        if g.is_empty() {
            return;
        }
        let lo = Point::new(p.x - radius, p.y - radius);
        let hi = Point::new(p.x + radius, p.y + radius);
        // A box beside the grid would read the cells on its border, whose edges are farther.
        if hi.x < g.origin.x
            || hi.y < g.origin.y
            || lo.x > g.origin.x + g.cols as f64 * g.cell
            || lo.y > g.origin.y + g.rows as f64 * g.cell
        {
            return;
        }
        let NearestEdges { best, found } = out;
        g.in_box(lo, hi, |e| {
            let d = e.distance2(p);
            let best = &mut best[e.poly as usize];
            if d < best.0 || (d == best.0 && e.index < best.1) {
                if best.0 == f64::INFINITY {
                    found.push(e.poly);
                }
                *best = (d, e.index, e.normal);
            }
        });
        found.sort_unstable();
    }
}

/// What [`EdgeGrid::nearest_per_stroke`] found, kept from one query to the next: each
/// polygon's nearest edge (squared distance, edge index, outward normal; infinitely far for a
/// polygon with none), and the polygons that have one, lowest first. A query meets the edges of
/// one or two polygons, so the cutting step reads and resets only those.
pub(super) struct NearestEdges {
    best: Vec<(f64, u32, Vec2)>,
    found: Vec<u16>,
}

impl NearestEdges {
    /// A polygon's entry before any of its edges is found.
    const NONE: (f64, u32, Vec2) = (f64::INFINITY, 0, Vec2::ZERO);

    pub(super) fn new(polygons: usize) -> NearestEdges {
        NearestEdges {
            best: vec![Self::NONE; polygons],
            found: Vec::new(),
        }
    }

    fn clear(&mut self) {
        for &s in &self.found {
            self.best[s as usize] = Self::NONE;
        }
        self.found.clear();
    }

    /// The polygons with an edge found, lowest first: (polygon, squared distance, outward
    /// normal of that edge).
    pub(super) fn found(&self) -> impl Iterator<Item = (usize, f64, Vec2)> + '_ {
        self.found.iter().map(|&s| {
            let (d2, _, n) = self.best[s as usize];
            (s as usize, d2, n)
        })
    }
}

/// What moves a point onto the glyph's outline: the glyph, and its outline samples in a grid.
/// Made once per glyph: they depend on the outline alone, not on a registration.
pub(super) struct Snapper {
    pub(super) glyph: Banded,
    pub(super) grid: SampleGrid,
    pub(super) samples: Samples,
}

impl Snapper {
    pub(super) fn new(outline: &Outline) -> Snapper {
        let samples = Samples::new(outline);
        let grid = SampleGrid::new(&samples, 16.0);
        let rings: Vec<&[Point]> = outline.contours().iter().map(|c| c.as_slice()).collect();
        // Whether a point is inside the glyph is asked for every stroke vertex, several times.
        let glyph = Banded::new(&rings, 8.0);
        Snapper {
            glyph,
            grid,
            samples,
        }
    }
}

/// The column (or row) of a grid of `n` cells of size `cell` from `origin` that holds `v`,
/// clamped to the grid: ⌊(v − origin) / cell⌋ limited to 0..n. The cast truncates and takes
/// negatives to 0, which is the floor clamped at 0, without a call to libm (the baseline x86-64
/// target has no rounding instruction, so `floor` is a call).
pub(super) fn cell_index(v: f64, origin: f64, cell: f64, n: usize) -> usize {
    (((v - origin) / cell) as usize).min(n - 1)
}

/// ⌊v⌋ as an integer (saturating), as `v.floor() as i64` gives it, without a call to libm.
pub(super) fn floor_i64(v: f64) -> i64 {
    let t = v as i64;
    t.saturating_sub((v < t as f64) as i64)
}

/// A uniform grid over the outline samples for nearest-sample queries.
pub(super) struct SampleGrid(Grid<u32>);

impl SampleGrid {
    pub(super) fn new(samples: &Samples, cell: f64) -> SampleGrid {
        let pts = samples.pts.iter().enumerate();
        let filed = pts.map(|(i, &p)| (p, p, i as u32));
        SampleGrid(Grid::new(
            crate::geometry::bbox(&samples.pts),
            cell,
            4096,
            filed,
        ))
    }

    /// Calls `f` with every sample in the cells within `r` of `p` (a superset of the samples
    /// within `r`).
    pub(super) fn within(&self, p: Point, r: f64, f: impl FnMut(usize)) {
        self.in_box(
            Point::new(p.x - r, p.y - r),
            Point::new(p.x + r, p.y + r),
            f,
        );
    }

    /// Calls `f` with every sample in the cells that the box from `lo` to `hi` meets (a
    /// superset of the samples in the box).
    pub(super) fn in_box(&self, lo: Point, hi: Point, mut f: impl FnMut(usize)) {
        if self.0.is_empty() {
            return;
        }
        self.0.in_box(lo, hi, |&i| f(i as usize));
    }

    /// The nearest sample to `p`: rings of cells outwards until one more ring cannot improve it.
    pub(super) fn nearest(&self, samples: &Samples, p: Point) -> Option<Point> {
        let g = &self.0;
        if g.is_empty() {
            return None;
        }
        let cx = floor_i64((p.x - g.origin.x) / g.cell);
        let cy = floor_i64((p.y - g.origin.y) / g.cell);
        // How far `p` is from the nearest side of its own cell: every sample outside the
        // rings read so far, up to ring r, is at least r·cell + this far.
        let inset = {
            let (x0, y0) = (
                g.origin.x + cx as f64 * g.cell,
                g.origin.y + cy as f64 * g.cell,
            );
            let (dx, dy) = (p.x - x0, p.y - y0);
            dx.min(g.cell - dx).min(dy).min(g.cell - dy).max(0.0)
        };
        let mut best: Option<(f64, Point)> = None;
        for r in 0..(g.cols.max(g.rows) as i64 + 2) {
            for gy in cy - r..=cy + r {
                for gx in cx - r..=cx + r {
                    if (gx - cx).abs() != r && (gy - cy).abs() != r {
                        continue;
                    }
                    if gx < 0 || gy < 0 || gx >= g.cols as i64 || gy >= g.rows as i64 {
                        continue;
                    }
                    for &i in g.cell_items(gy as usize * g.cols + gx as usize) {
                        let q = samples.pts[i as usize];
                        let d = (q - p).hypot2();
                        if best.is_none_or(|(b, _)| d < b) {
                            best = Some((d, q));
                        }
                    }
                }
            }
            if let Some((d, _)) = best {
                if d.sqrt() <= r as f64 * g.cell + inset {
                    break;
                }
            }
        }
        best.map(|b| b.1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::rect;

    /// The edge grid finds, for every polygon with an edge within the radius, lowest first,
    /// the edge a full scan of that polygon finds nearest (the first of equal distances), with
    /// its distance and normal: for points among overlapping strokes, beside them and far
    /// off, with nothing left over from the query before (every fiftieth finds nothing).
    #[test]
    fn the_edge_grids_nearest_edges_are_a_full_scans() {
        let polys: Vec<Polygon> = vec![
            rect(100.0, 100.0, 400.0, 160.0),
            crate::geometry::resample_closed(&rect(220.0, 40.0, 280.0, 520.0), 7.0),
            rect(250.0, 120.0, 300.0, 150.0),
            crate::geometry::resample_closed(&rect(500.0, 300.0, 530.0, 330.0), 3.0),
        ];
        let edges = EdgeGrid::new(&polys, 32.0);
        let mut nearest = NearestEdges::new(polys.len());
        let mut next = crate::geometry::numbers(9);
        let mut met = [0; 3];
        for k in 0..4000 {
            let mut coord = |span: u64, from: f64| (next() % (10 * span)) as f64 / 10.0 + from;
            // Every third point near where the strokes cross.
            let p = if k % 50 == 0 {
                Point::new(-400.0, 900.0)
            } else if k % 3 == 0 {
                Point::new(coord(140, 180.0), coord(140, 60.0))
            } else {
                Point::new(coord(500, 60.0), coord(500, 60.0))
            };
            let radius = [12.0, 40.0][k % 2];
            edges.nearest_per_stroke(p, radius, &mut nearest);
            let mut scan = Vec::new();
            for (s, poly) in polys.iter().enumerate() {
                let n = poly.len();
                let best = (0..n)
                    .map(|i| {
                        let e = Edge::new(poly[i], poly[(i + 1) % n], s as u16, i as u32);
                        (e.distance2(p), e.normal)
                    })
                    .fold(None, |b: Option<(f64, Vec2)>, e| match b {
                        Some(b) if b.0 <= e.0 => Some(b),
                        _ => Some(e),
                    })
                    .expect("edges");
                if best.0 <= radius * radius {
                    scan.push((s, best.0, best.1));
                }
            }
            let found: Vec<(usize, f64, Vec2)> = nearest
                .found()
                .filter(|&(_, d2, _)| d2 <= radius * radius)
                .collect();
            assert_eq!(found, scan, "{p:?} within {radius}");
            met[scan.len().min(2)] += 1;
        }
        // Points that meet no polygon, one, and more than one, all often.
        assert!(met.iter().all(|&m| m > 300), "{met:?}");
    }

    /// An edge's distance is the one the clamped projection gives, to the bit, for points
    /// beside it, beyond either end and on it, and for an edge of no length.
    #[test]
    fn an_edges_distance_is_the_clamped_projections() {
        let clamped = |e: &Edge, p: Point| {
            let t = if e.l2 > 0.0 {
                ((p - e.a).dot(e.ab) / e.l2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (p - (e.a + e.ab * t)).hypot2()
        };
        let mut next = crate::geometry::numbers(11);
        let mut coord = || (next() % 4001) as f64 / 8.0 - 250.0;
        for _ in 0..4000 {
            let a = Point::new(coord(), coord());
            let b = if coord() < -200.0 {
                a
            } else {
                Point::new(coord(), coord())
            };
            let e = Edge::new(a, b, 0, 0);
            for p in [Point::new(coord(), coord()), a, b, a.midpoint(b)] {
                assert_eq!(
                    e.distance2(p).to_bits(),
                    clamped(&e, p).to_bits(),
                    "{a:?} {b:?} {p:?}"
                );
            }
        }
    }
}
