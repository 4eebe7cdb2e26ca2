//! Outline fit: closed polygons (a morphed glyph's boundary) back to TrueType curves — lines
//! and quadratic Béziers, with as few points as the accuracy allows.
//!
//! 1. Each ring is cut at its corners (vertices where the boundary turns by more than
//!    [`CORNER_DEG`]); corners become on-curve points, so they stay sharp.
//! 2. Each run between corners is resampled evenly ([`SAMPLE_STEP`]).
//! 3. Greedily from the start of the run, the longest span that one piece fits within the
//!    accuracy is taken: a line if every sample is that near the chord, else the quadratic
//!    through the span's ends whose control point fits the samples best (least squares).
//! 4. The joins beside a line move off the samples to where their two pieces fit best
//!    ([`relax`]); then every join and control point of the run is solved for at once, by
//!    least squares ([`refine`]); both stay within the accuracy and keep the point count.
//!
//! Why not kurbo's fitting: `fit_to_bezpath` returns cubics, and converting them to quadratics
//! within a font unit took 2–4 quadratics per cubic (about three times the points of the
//! glyphs being morphed); its optimising variant is too slow for thousands of glyphs. Fitting
//! quadratics directly is the small piece no crate provides.

use crate::geometry::{corners, resample_open};
use kurbo::{BezPath, Line, ParamCurveNearest, Point, Vec2};
use nalgebra::DMatrix;

/// A vertex where the boundary turns by more than this is a corner.
pub const CORNER_DEG: f64 = 40.0;
/// Sample spacing along a run, as a multiple of the accuracy.
const SAMPLE_STEP: f64 = 3.0;
/// Points closer than this (in units of the accuracy) are merged before fitting.
const MERGE: f64 = 1e-3;

/// Appends the fit of each closed ring to `out`, within about `accuracy` of the rings.
pub fn fit_rings<R: AsRef<[Point]>>(rings: &[R], accuracy: f64, out: &mut BezPath) {
    Rough::fit(rings, accuracy).settle(out);
}

/// A fit before its last two steps ([`relax`], [`refine`]), which move the joins and control
/// points but keep every piece: it has the settled fit's segments for the cost of the greedy
/// fit alone. The morph counts a glyph's points on it to choose the accuracy, and settles it
/// where it keeps that accuracy. Written, the two can differ by a few points where rounding
/// to the grid merges points: of the 437 glyphs of the `fonts-test/` SungtiL → FandolHei morph
/// at t = 0.5, two were given another accuracy than a count on the settled fit gave them.
pub struct Rough {
    accuracy: f64,
    /// Each ring's runs: where the ring starts, and each run's samples with their pieces.
    rings: Vec<(Point, Vec<FittedRun>)>,
}

/// A run's samples and the pieces fitted to them.
type FittedRun = (Vec<Point>, Vec<Piece>);

impl Rough {
    /// The greedy fit of each closed ring (last point not repeated) within `accuracy`.
    pub fn fit<R: AsRef<[Point]>>(rings: &[R], accuracy: f64) -> Rough {
        let rings = rings
            .iter()
            .filter_map(|ring| {
                let (start, runs) = sampled_runs(ring.as_ref(), accuracy)?;
                let runs = runs
                    .into_iter()
                    .map(|s| {
                        let pieces = greedy(&s, accuracy);
                        (s, pieces)
                    })
                    .collect();
                Some((start, runs))
            })
            .collect();
        Rough { accuracy, rings }
    }

    /// The greedy pieces as they are.
    pub fn path(&self) -> BezPath {
        let mut out = BezPath::new();
        for (start, runs) in &self.rings {
            out.move_to(*start);
            for (_, pieces) in runs {
                emit(pieces, &mut out);
            }
            out.close_path();
        }
        out
    }

    /// Appends the fit to `out`, its joins relaxed and each run refitted by least squares.
    pub fn settle(mut self, out: &mut BezPath) {
        let accuracy = self.accuracy;
        for (start, runs) in &mut self.rings {
            out.move_to(*start);
            for (s, pieces) in runs {
                relax(s, pieces, accuracy);
                refine(s, pieces, accuracy);
                emit(pieces, out);
            }
            out.close_path();
        }
    }
}

/// A closed ring (last point not repeated) cut at its corners into runs, each resampled
/// evenly for a fit within `accuracy`: the point the ring starts at, and the runs' samples
/// (each from that corner to the next; one run round the whole ring if it has no corner).
/// `None` for a ring of fewer than three distinct points.
fn sampled_runs(ring: &[Point], accuracy: f64) -> Option<(Point, Vec<Vec<Point>>)> {
    let merge = MERGE * accuracy;
    let mut pts: Vec<Point> = Vec::with_capacity(ring.len());
    for &p in ring {
        if pts.last().is_none_or(|q: &Point| (p - *q).hypot() > merge) {
            pts.push(p);
        }
    }
    while pts.len() > 1 && (pts[0] - pts[pts.len() - 1]).hypot() <= merge {
        pts.pop();
    }
    let n = pts.len();
    if n < 3 {
        return None;
    }
    let corners = corners(&pts, CORNER_DEG);
    let step = SAMPLE_STEP * accuracy;
    if corners.is_empty() {
        // One smooth closed run, from its first point round to it again.
        let mut closed = pts.clone();
        closed.push(pts[0]);
        let s = resample_open(&closed, step);
        Some((s[0], vec![s]))
    } else {
        let runs = corners
            .iter()
            .enumerate()
            .map(|(k, &c)| {
                let next = corners[(k + 1) % corners.len()];
                let len = (next + n - c - 1) % n + 1;
                let run: Vec<Point> = (0..=len).map(|j| pts[(c + j) % n]).collect();
                resample_open(&run, step)
            })
            .collect();
        Some((pts[corners[0]], runs))
    }
}

/// One piece over samples `i..=j`: a line or a quadratic that every sample between lies within
/// `accuracy` of, if there is one.
fn piece(s: &[Point], i: usize, j: usize, accuracy: f64) -> Option<Option<Point>> {
    let (p0, p2) = (s[i], s[j]);
    let a2 = accuracy * accuracy;
    if line_fits(&s[i + 1..j], p0, p2, a2) {
        return Some(None);
    }
    let (p1, u) = quad_through(&s[i..=j], p0, p2)?;
    quad_fits(&s[i + 1..j], &u[1..u.len() - 1], p0, p1, p2, a2).then_some(Some(p1))
}

/// The parameter of the point of the segment a–b nearest to `q` (0 at a, 1 at b).
fn segment_param(a: Point, b: Point, q: Point) -> f64 {
    let ab = b - a;
    ((q - a).dot(ab) / ab.hypot2().max(1e-12)).clamp(0.0, 1.0)
}

/// Whether every one of `samples` lies within √a2 of the segment p0–p2.
fn line_fits(samples: &[Point], p0: Point, p2: Point, a2: f64) -> bool {
    let chord = Line::new(p0, p2);
    samples
        .iter()
        .all(|&p| chord.nearest(p, 1e-9).distance_sq <= a2)
}

/// Whether every one of `samples` lies within √a2 of the quadratic (p0, p1, p2); `u` holds
/// their parameters to start the nearest-point search from.
///
/// The curve's point at a sample's own parameter is tried first: any point of the curve within
/// the accuracy is enough, and after [`quad_through`] most are, so the nearest-point search
/// runs only for the rest.
fn quad_fits(samples: &[Point], u: &[f64], p0: Point, p1: Point, p2: Point, a2: f64) -> bool {
    let q = kurbo::QuadBez::new(p0, p1, p2);
    samples.iter().zip(u).all(|(&p, &v)| {
        (kurbo::ParamCurve::eval(&q, v) - p).hypot2() <= a2 || closest(p0, p1, p2, p, v).1 <= a2
    })
}

/// The quadratic from p0 to p2 closest to the samples of `span`: its control point, and the
/// samples' parameters on it.
///
/// Control point: least squares over the samples, at their chord-length parameters, then once
/// more at parameters one Newton step nearer their nearest points on the first fit (the
/// reparameterisation of Schneider's curve fitting, Graphics Gems 1990). Unlike the meeting
/// point of the end tangents it centres the error on the data instead of leaving the curve on
/// one side (which would shrink or swell every stroke).
///
/// One step against the nearest points themselves (up to four steps), measured with `zimorph
/// bench morph` on all GB2312: outline CPU −33 % (SungtiL → FandolHei); whole `morph -t 0.5`
/// −5.2 % and −2.3 % CPU (SungtiL → FandolHei, KaitiM → WenQuanYi; the two builds side by side
/// on one thread each); points per glyph, size and fold-overs the same, endpoint fidelity the
/// same to four places but KaitiM's p5 at t = 0 (0.9829 → 0.9828; its symbols' min at t = 1
/// 0.9774 → 0.9763).
fn quad_through(span: &[Point], p0: Point, p2: Point) -> Option<(Point, Vec<f64>)> {
    let mut u = vec![0.0; span.len()];
    for k in 1..span.len() {
        u[k] = u[k - 1] + (span[k] - span[k - 1]).hypot();
    }
    let total = u[span.len() - 1];
    if total <= 0.0 {
        return None;
    }
    u.iter_mut().for_each(|v| *v /= total);
    let solve = |u: &[f64]| {
        let (mut num, mut den) = (Vec2::ZERO, 0.0);
        for (k, &p) in span.iter().enumerate() {
            let t = u[k];
            let b1 = 2.0 * t * (1.0 - t);
            let r = p.to_vec2() - p0.to_vec2() * ((1.0 - t) * (1.0 - t)) - p2.to_vec2() * (t * t);
            num += r * b1;
            den += b1 * b1;
        }
        (den > 1e-12).then(|| (num / den).to_point())
    };
    let p1 = solve(&u)?;
    let last = span.len() - 1;
    for k in 1..last {
        u[k] = newton_steps(p0, p1, p2, span[k], u[k], 1);
    }
    let p1 = solve(&u)?;
    Some((p1, u))
}

/// Parameter and squared distance of the point of quadratic (p0, p1, p2) nearest to `p`,
/// by Newton steps from `t` (samples come in order along the curve, so their chord-length
/// parameters start each search close): at most four, fewer once a step moves t by less than
/// 1e-10. Any point of the curve bounds the true distance from above, so an accuracy check
/// made with it errs on the safe side.
fn closest(p0: Point, p1: Point, p2: Point, p: Point, t: f64) -> (f64, f64) {
    let t = newton_steps(p0, p1, p2, p, t, 4);
    (t, (quad_at(p0, p1, p2, t) - p.to_vec2()).hypot2())
}

/// The quadratic (p0, p1, p2) at `t`, in Bernstein form.
fn quad_at(p0: Point, p1: Point, p2: Point, t: f64) -> Vec2 {
    p0.to_vec2() * ((1.0 - t) * (1.0 - t))
        + p1.to_vec2() * (2.0 * t * (1.0 - t))
        + p2.to_vec2() * (t * t)
}

/// The parameter [`closest`]'s Newton steps reach from `t`, with at most `steps` of them (the
/// greedy fit's reparameterisation takes one, and needs no distance).
fn newton_steps(p0: Point, p1: Point, p2: Point, p: Point, mut t: f64, steps: usize) -> f64 {
    let (a, b, c) = (p0.to_vec2(), p1.to_vec2(), p2.to_vec2());
    let dd = (c - b * 2.0 + a) * 2.0; // second derivative
    for _ in 0..steps {
        let r = quad_at(p0, p1, p2, t) - p.to_vec2();
        let d1 = (b - a) * (2.0 * (1.0 - t)) + (c - b) * (2.0 * t);
        let den = d1.hypot2() + r.dot(dd);
        if den.abs() < 1e-12 {
            break;
        }
        let next = (t - r.dot(d1) / den).clamp(0.0, 1.0);
        let settled = (next - t).abs() < 1e-10;
        t = next;
        if settled {
            break;
        }
    }
    t
}

/// The points [`refine`] solves for, numbered along the run: each quadratic's control point,
/// and each join between two pieces.
struct Unknowns {
    /// Index into the unknowns of piece j's control point, if it has one.
    control: Vec<Option<usize>>,
    /// Index of the join at piece j's end; `None` for the run's last piece.
    join: Vec<Option<usize>>,
    count: usize,
}

/// Least-squares refit of a run's joins and control points, its pieces (and so its point
/// count) kept: two Gauss–Newton steps, each a linear least-squares solve at fixed sample
/// parameters (the first at even parameters along each piece, the second at the samples'
/// nearest points on the first). The run's ends (corners) stay.
///
/// [`greedy`] leaves every join on a sample and spends the whole accuracy between joins;
/// [`relax`] moves only the joins beside a line. Solving for all of them together centres the
/// whole run on its samples, and the area between fit and samples, which the glyph's IoU
/// loses, shrinks. Kept only where every sample is still within the accuracy (the full step,
/// else half of it).
///
/// Measured on the `fonts-test/` pairs (`zimorph bench morph`), hanzi IoU against relax
/// alone, same points and size: KaitiM t = 0 0.9809 → 0.9829, SungtiL t = 0 0.9636 → 0.9652,
/// WenQuanYi and FandolHei t = 1 +0.0003 and +0.0005; without the half step 0.9820 and 0.9648;
/// a second refine adds 0.0002 for 15 % more outline time. Outline CPU +10–17 %. Full fonts:
/// KaitiM t = 0 0.9803 → 0.9824, SungtiL t = 0 0.9605 → 0.9621.
///
/// The normal equations are banded (a sample moves at most a join, a control point and the
/// next join) but small: a run between corners has 2.5 pieces on average (SungtiL), so they are
/// solved dense.
fn refine(s: &[Point], pieces: &mut [Piece], accuracy: f64) {
    let p = pieces.len();
    if p < 2 {
        return;
    }
    let mut u = Unknowns {
        control: vec![None; p],
        join: vec![None; p],
        count: 0,
    };
    for (j, piece) in pieces.iter().enumerate() {
        if piece.control.is_some() {
            u.control[j] = Some(u.count);
            u.count += 1;
        }
        if j + 1 < p {
            u.join[j] = Some(u.count);
            u.count += 1;
        }
    }
    let start = |j: usize| if j == 0 { 0 } else { pieces[j - 1].end };
    let first = s[0];
    let last = pieces[p - 1].at;
    // The pieces' ends and control points with unknowns x.
    let ends = |x: &[Point], j: usize| -> (Point, Option<Point>, Point) {
        let a = if j == 0 {
            first
        } else {
            x[u.join[j - 1].unwrap()]
        };
        let b = u.join[j].map_or(last, |i| x[i]);
        (a, u.control[j].map(|i| x[i]), b)
    };
    let mut x = vec![Point::ZERO; u.count];
    for (j, piece) in pieces.iter().enumerate() {
        if let (Some(i), Some(c)) = (u.control[j], piece.control) {
            x[i] = c;
        }
        if let Some(i) = u.join[j] {
            x[i] = piece.at;
        }
    }
    let mut t = vec![0.0; s.len()];
    for (j, piece) in pieces.iter().enumerate() {
        let (b0, b1) = (start(j), piece.end);
        for (k, tk) in t.iter_mut().enumerate().take(b1 + 1).skip(b0 + 1) {
            *tk = (k - b0) as f64 / (b1 - b0) as f64;
        }
    }
    let solve = |t: &[f64], x: &[Point]| -> Option<Vec<Point>> {
        // A small pull towards the current points keeps the system definite where a
        // control point has few samples.
        const RIDGE: f64 = 1e-6;
        let n = u.count;
        let mut a = DMatrix::<f64>::identity(n, n) * RIDGE;
        let mut b = DMatrix::<f64>::zeros(n, 2);
        for (i, q) in x.iter().enumerate() {
            b[(i, 0)] = RIDGE * q.x;
            b[(i, 1)] = RIDGE * q.y;
        }
        for (j, piece) in pieces.iter().enumerate() {
            for k in start(j) + 1..=piece.end {
                let v = t[k];
                let (wa, wc, wb) = match piece.control {
                    Some(_) => ((1.0 - v) * (1.0 - v), 2.0 * v * (1.0 - v), v * v),
                    None => (1.0 - v, 0.0, v),
                };
                // Each term: the unknown's index (None: a fixed end) and its weight.
                let from = if j == 0 { None } else { u.join[j - 1] };
                let terms = [(from, wa), (u.control[j], wc), (u.join[j], wb)];
                let mut r = s[k].to_vec2();
                if from.is_none() {
                    r -= first.to_vec2() * wa;
                }
                if u.join[j].is_none() {
                    r -= last.to_vec2() * wb;
                }
                for &(i, wi) in &terms {
                    let Some(i) = i else { continue };
                    b[(i, 0)] += wi * r.x;
                    b[(i, 1)] += wi * r.y;
                    for &(l, wl) in &terms {
                        if let Some(l) = l {
                            a[(i, l)] += wi * wl;
                        }
                    }
                }
            }
        }
        let sol = a.cholesky()?.solve(&b);
        Some(
            (0..n)
                .map(|i| Point::new(sol[(i, 0)], sol[(i, 1)]))
                .collect(),
        )
    };
    let Some(x1) = solve(&t, &x) else { return };
    for (j, piece) in pieces.iter().enumerate() {
        let (a, c, b) = ends(&x1, j);
        for k in start(j) + 1..piece.end {
            t[k] = match c {
                Some(c) => closest(a, c, b, s[k], t[k]).0,
                None => segment_param(a, b, s[k]),
            };
        }
    }
    let Some(x2) = solve(&t, &x1) else { return };
    let a2 = accuracy * accuracy;
    // Every sample after a piece's start within the accuracy of the piece (a join's sample is
    // held to the piece it ends, though the next may be nearer).
    let fits = |x: &[Point]| {
        (0..p).all(|j| {
            let (a, c, b) = ends(x, j);
            let ks = start(j) + 1..=pieces[j].end;
            match c {
                Some(c) => quad_fits(&s[ks.clone()], &t[ks], a, c, b, a2),
                None => line_fits(&s[ks], a, b, a2),
            }
        })
    };
    // Where the full step leaves a sample too far, half of it often does not.
    let x2 = if fits(&x2) {
        x2
    } else {
        let half: Vec<Point> = x.iter().zip(&x2).map(|(a, b)| a.midpoint(*b)).collect();
        if !fits(&half) {
            return;
        }
        half
    };
    for (j, piece) in pieces.iter_mut().enumerate() {
        let (_, c, b) = ends(&x2, j);
        piece.control = c;
        piece.at = b;
    }
}

fn emit(pieces: &[Piece], out: &mut BezPath) {
    for p in pieces {
        match p.control {
            Some(c) => out.quad_to(c, p.at),
            None => out.line_to(p.at),
        }
    }
}

/// From the first sample on, the longest span that one piece fits within the accuracy, again
/// and again to the last sample.
fn greedy(s: &[Point], accuracy: f64) -> Vec<Piece> {
    let last = s.len() - 1;
    let mut i = 0;
    let mut pieces: Vec<Piece> = Vec::new();
    while i < last {
        // Exponential then binary search for the longest span that fits.
        let mut good = i + 1;
        let mut good_piece = None;
        let mut step = 1;
        let mut bad = None;
        while good < last {
            let j = (i + step * 2).min(last);
            match piece(s, i, j, accuracy) {
                Some(p) => {
                    good = j;
                    good_piece = p;
                    step *= 2;
                }
                None => {
                    bad = Some(j);
                    break;
                }
            }
        }
        if let Some(mut hi) = bad {
            while hi - good > 1 {
                let mid = (good + hi) / 2;
                match piece(s, i, mid, accuracy) {
                    Some(p) => {
                        good = mid;
                        good_piece = p;
                    }
                    None => hi = mid,
                }
            }
        }
        if good == i + 1 {
            good_piece = None; // two neighbouring samples: a line
        }
        pieces.push(Piece {
            end: good,
            at: s[good],
            control: good_piece,
        });
        i = good;
    }
    pieces
}

/// One piece of a fitted run: it ends at sample `end`, placed at `at`; a quadratic with its
/// control point, or a line.
struct Piece {
    end: usize,
    at: Point,
    control: Option<Point>,
}

/// Moves each join beside a line off the sample it was cut at, along the normal of its
/// neighbours' chord, to where the two pieces fit their samples best in the least-squares
/// sense, keeping both within the accuracy (a quadratic's control point is solved again).
///
/// The greedy fit leaves every join on the data and spends the whole accuracy between joins:
/// a line across a gentle curve lies all on one side of it, and the area between is lost from
/// the glyph's IoU however unbiased the fit is overall. The run's own ends (corners) stay.
///
/// One pass. Measured on 752 hanzi of AR PL KaitiM GB written at t = 0 (IoU mean 0.9751
/// unrelaxed, outline stage 1.03 CPU-s): every join, two passes, 0.9787 for 2.06 s; joins beside
/// a line, one pass, 0.9763 for 1.15 s; WenQuanYi at t = 1 gains 0.0007 of the 0.0010 every
/// join gives. The cheaper is kept: the fit runs once per glyph and t, and a family of several
/// t must stay within 1.3× one morph.
fn relax(s: &[Point], pieces: &mut [Piece], accuracy: f64) {
    let a2 = accuracy * accuracy;
    for j in 0..pieces.len().saturating_sub(1) {
        let (b0, p0) = if j == 0 {
            (0, s[0])
        } else {
            (pieces[j - 1].end, pieces[j - 1].at)
        };
        // A join between two quadratics gains little (their control points already centre
        // the error) and costs two refits.
        if pieces[j].control.is_some() && pieces[j + 1].control.is_some() {
            continue;
        }
        let (bj, pj) = (pieces[j].end, pieces[j].at);
        let (b2, p2) = (pieces[j + 1].end, pieces[j + 1].at);
        let d = p2 - p0;
        if d.hypot2() < 1e-12 {
            continue;
        }
        let n = Vec2::new(-d.y, d.x).normalize();
        // Residuals along n of the samples on either side, each weighted by how much a
        // move of the join moves the piece there (the parameter for a line, its square for
        // a quadratic), and the shift that best cancels them.
        let (mut num, mut den) = (0.0, 0.0);
        let mut add = |span: &[Point], a: Point, c: Option<Point>, b: Point, towards_end: bool| {
            let m = span.len() - 1;
            for (k, &q) in span.iter().enumerate() {
                let (u, on) = match c {
                    None => {
                        let u = segment_param(a, b, q);
                        (u, a + (b - a) * u)
                    }
                    Some(c) => {
                        // Samples are evenly spaced: their index is near enough their
                        // parameter for a residual.
                        let u = k as f64 / m as f64;
                        let (av, cv, bv) = (a.to_vec2(), c.to_vec2(), b.to_vec2());
                        let pt = av * ((1.0 - u) * (1.0 - u))
                            + cv * (2.0 * u * (1.0 - u))
                            + bv * (u * u);
                        (u, pt.to_point())
                    }
                };
                let w = if towards_end { u } else { 1.0 - u };
                let w = if c.is_some() { w * w } else { w };
                num += w * (q - on).dot(n);
                den += w * w;
            }
        };
        add(&s[b0..=bj], p0, pieces[j].control, pj, true);
        add(&s[bj..=b2], pj, pieces[j + 1].control, p2, false);
        if den < 1e-12 {
            continue;
        }
        let shift = (num / den).clamp(-accuracy, accuracy);
        if shift.abs() < 1e-3 * accuracy {
            continue;
        }
        let q = pj + n * shift;
        // Both pieces again with the join at q, kept only if both still fit.
        let refit =
            |span: &[Point], a: Point, c: Option<Point>, b: Point| -> Option<Option<Point>> {
                match c {
                    None => line_fits(&span[1..span.len() - 1], a, b, a2).then_some(None),
                    Some(_) => {
                        let (c, u) = quad_through(span, a, b)?;
                        let inner = 1..span.len() - 1;
                        quad_fits(&span[inner.clone()], &u[inner], a, c, b, a2).then_some(Some(c))
                    }
                }
            };
        let (Some(left), Some(right)) = (
            refit(&s[b0..=bj], p0, pieces[j].control, q),
            refit(&s[bj..=b2], q, pieces[j + 1].control, p2),
        ) else {
            continue;
        };
        pieces[j].at = q;
        pieces[j].control = left;
        pieces[j + 1].control = right;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{flatten, iou};
    use kurbo::ParamCurve;

    fn circle(r: f64, n: usize) -> Vec<Point> {
        (0..n)
            .map(|k| {
                let a = k as f64 / n as f64 * std::f64::consts::TAU;
                Point::new(r * a.cos(), r * a.sin())
            })
            .collect()
    }

    /// The largest distance from any of `pts` to the path, and from the path to the polygon.
    fn max_distance_to(path: &BezPath, pts: &[Point]) -> f64 {
        let segs: Vec<_> = path.segments().collect();
        pts.iter()
            .map(|&p| {
                segs.iter()
                    .map(|s| kurbo::ParamCurveNearest::nearest(s, p, 1e-6).distance_sq)
                    .fold(f64::INFINITY, f64::min)
                    .sqrt()
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn a_sampled_circle_becomes_a_few_quadratics_through_its_points() {
        let ring = circle(200.0, 150);
        let mut path = BezPath::new();
        fit_rings(&[&ring], 0.5, &mut path);
        let segs = path.segments().count();
        assert!(segs <= 16, "{segs} segments for a circle");
        let d = max_distance_to(&path, &ring);
        assert!(d <= 0.5 + 0.1, "max distance {d}");
        let v = iou(&flatten(&path, 0.01), std::slice::from_ref(&ring));
        assert!(v > 0.997, "iou {v}");
    }

    /// IoU of the region between a side `s` (from x = 0 to x = 600) and a base line at `base`,
    /// with the side fitted by `pieces`, against the same region with the side as sampled;
    /// first checks that the fit stays within the accuracy.
    fn iou_under(s: &[Point], pieces: &[Piece], base: f64, accuracy: f64) -> f64 {
        let mut fitted = BezPath::new();
        fitted.move_to(s[0]);
        emit(pieces, &mut fitted);
        assert!(max_distance_to(&fitted, s) <= accuracy + 0.05);
        fitted.line_to(Point::new(600.0, base));
        fitted.line_to(Point::new(0.0, base));
        fitted.close_path();
        let mut truth = s.to_vec();
        truth.push(Point::new(600.0, base));
        truth.push(Point::new(0.0, base));
        iou(&flatten(&fitted, 0.01), &[truth])
    }

    /// Relaxed joins leave the samples and bring a gently waving side closer, within the
    /// accuracy and with the same pieces.
    #[test]
    fn relaxed_joins_bring_a_wavy_side_closer_with_the_same_pieces() {
        // One run between two corners: a side that waves 2 units either way.
        let s: Vec<Point> = (0..=400)
            .map(|k| {
                let x = k as f64 * 1.5;
                Point::new(x, 2.0 * (x / 150.0 * std::f64::consts::TAU).sin())
            })
            .collect();
        let accuracy = 1.0;
        let greedy_pieces = greedy(&s, accuracy);
        let mut relaxed = greedy(&s, accuracy);
        relax(&s, &mut relaxed, accuracy);
        assert_eq!(relaxed.len(), greedy_pieces.len());
        assert!(
            greedy_pieces.iter().any(|p| p.control.is_none()),
            "lines to relax"
        );
        let (b, a) = (
            iou_under(&s, &greedy_pieces, -50.0, accuracy),
            iou_under(&s, &relaxed, -50.0, accuracy),
        );
        assert!(a > b + 2e-4, "IoU {b} -> {a}");
    }

    /// The least-squares refit keeps the pieces, stays within the accuracy, and brings a run
    /// of curves closer than the greedy fit with relaxed joins.
    #[test]
    fn a_refined_run_keeps_its_pieces_and_comes_closer() {
        // A side that waves with a changing period, and a base line 80 units below it.
        let s: Vec<Point> = (0..=600)
            .map(|k| {
                let x = k as f64;
                Point::new(x, 6.0 * (x / 90.0 + (x / 260.0).powi(2)).sin())
            })
            .collect();
        let accuracy = 0.9;
        let mut before = greedy(&s, accuracy);
        relax(&s, &mut before, accuracy);
        let mut after = greedy(&s, accuracy);
        relax(&s, &mut after, accuracy);
        refine(&s, &mut after, accuracy);
        assert_eq!(after.len(), before.len());
        let kinds = |p: &[Piece]| p.iter().map(|q| q.control.is_some()).collect::<Vec<_>>();
        assert_eq!(kinds(&after), kinds(&before));
        let (ib, ia) = (
            iou_under(&s, &before, -80.0, accuracy),
            iou_under(&s, &after, -80.0, accuracy),
        );
        assert!(1.0 - ia < 0.8 * (1.0 - ib), "IoU {ib} -> {ia}");
    }

    /// The rough fit has the settled fit's segments, line for line and quadratic for
    /// quadratic, on rings with corners and without; settling moves its points.
    #[test]
    fn a_rough_fit_has_the_settled_fits_segments() {
        let wavy: Vec<Point> = (0..300)
            .map(|k| {
                let a = k as f64 / 300.0 * std::f64::consts::TAU;
                let r = 200.0 + 6.0 * (5.0 * a).sin();
                Point::new(r * a.cos(), r * a.sin())
            })
            .collect();
        let mut capped = vec![Point::new(-100.0, -100.0), Point::new(100.0, -100.0)];
        capped.extend((0..=40).map(|k| {
            let a = k as f64 / 40.0 * std::f64::consts::PI;
            Point::new(100.0 * a.cos(), 100.0 + 100.0 * a.sin())
        }));
        let rings = vec![wavy, capped];
        let kinds = |p: &BezPath| {
            p.elements()
                .iter()
                .map(std::mem::discriminant)
                .collect::<Vec<_>>()
        };
        let rough = Rough::fit(&rings, 0.5);
        let rough_path = rough.path();
        let mut settled = BezPath::new();
        rough.settle(&mut settled);
        let mut direct = BezPath::new();
        fit_rings(&rings, 0.5, &mut direct);
        assert_eq!(settled, direct);
        assert_eq!(kinds(&rough_path), kinds(&settled));
        assert!(rough_path.segments().count() > 10);
        assert_ne!(rough_path, settled, "settling moves the joins");
    }

    #[test]
    fn corners_stay_sharp_and_straight_sides_are_lines() {
        // A square with a round cap on top: corners at the bottom, smooth joins at the top.
        let mut ring = vec![Point::new(-100.0, -100.0), Point::new(100.0, -100.0)];
        for k in 0..=40 {
            let a = k as f64 / 40.0 * std::f64::consts::PI;
            ring.push(Point::new(100.0 * a.cos(), 100.0 + 100.0 * a.sin()));
        }
        ring.push(Point::new(-100.0, -100.0 + 1e-4)); // a near-duplicate is merged
        let mut path = BezPath::new();
        fit_rings(&[&ring], 0.5, &mut path);
        let ends: Vec<Point> = path.segments().map(|s| s.end()).collect();
        for c in [(-100.0, -100.0), (100.0, -100.0)] {
            let c = Point::new(c.0, c.1);
            assert!(
                ends.iter().any(|e| (*e - c).hypot() < 1e-6),
                "corner {c:?} kept"
            );
        }
        let lines = path
            .segments()
            .filter(|s| matches!(s, kurbo::PathSeg::Line(_)))
            .count();
        assert!(lines >= 3, "the three straight sides are lines");
        assert!(path.segments().count() <= 12);
        let d = max_distance_to(&path, &ring);
        assert!(d <= 0.5 + 0.1, "max distance {d}");
        let v = iou(&flatten(&path, 0.01), std::slice::from_ref(&ring));
        assert!(v > 0.997, "iou {v}");
    }
}
