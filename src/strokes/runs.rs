//! One stroke fitted onto its part of the outline: each visible run of the template stroke
//! snapped between its anchors ([`fit_run`]), the hidden parts following the visible ones
//! ([`follow_hidden`]), vertices outside the glyph moved onto it ([`clamp_inside`]) or out
//! to a longer or wider stroke's outline ([`push_out`]), and the stand-in swept along the
//! median where no fit holds ([`sweep`]).

use super::*;

/// The polygon with every vertex that lies outside the glyph moved to the nearest outline sample.
pub(super) fn clamp_inside(
    poly: &[Point],
    glyph: &Banded,
    grid: &SampleGrid,
    samples: &Samples,
) -> Vec<Point> {
    poly.iter()
        .map(|&p| {
            // Inside, or on the outline already (within a unit): stays. The winding number is
            // the cheaper question and settles most vertices.
            if glyph.winding(p) != 0 {
                return p;
            }
            match grid.nearest(samples, p) {
                Some(q) if (q - p).hypot2() >= 1.0 => q,
                _ => p,
            }
        })
        .collect()
}

/// How far a visible vertex left inside the glyph is pushed out to the outline (template
/// units), and how far from its outward normal (degrees). Measured on the first 1000 hanzi of
/// WenQuanYi Micro Hei: 25 units raise the reconstruction IoU mean from 0.949 to 0.955, 40 to
/// 0.956, 60 to 0.957; the synthetic styles' stroke accuracy is best at 25–40.
const PUSH_DISTANCE: f64 = 40.0;
const PUSH_ANGLE: f64 = 25.0;

/// The polygon with every vertex that the template shows on the boundary, but that lies inside
/// the glyph here, moved outwards onto the outline: to the nearest sample ahead of it (within
/// [`PUSH_ANGLE`] of its outward normal and [`PUSH_DISTANCE`]) that faces the same way. Such vertices are
/// left where a stroke of this font is longer or wider than the template's (an end cap, a
/// corner), and the part of the glyph beyond them would belong to no stroke.
pub(super) fn push_out(
    poly: &[Point],
    visible: &[bool],
    glyph: &Banded,
    grid: &SampleGrid,
    samples: &Samples,
) -> Vec<Point> {
    let normals = vertex_normals(poly);
    let cos_max = PUSH_ANGLE.to_radians().cos();
    poly.iter()
        .zip(visible)
        .zip(&normals)
        .map(|((&p, &vis), &n)| {
            if !vis {
                return p;
            }
            // Outside, or on the outline already (within two units): stays.
            if glyph.winding(p) == 0 {
                return p;
            }
            if let Some(q) = grid.nearest(samples, p) {
                if (q - p).hypot() <= 2.0 {
                    return p;
                }
            }
            let mut best: Option<(f64, Point)> = None;
            grid.within(p, PUSH_DISTANCE, |i| {
                let q = samples.pts[i];
                let d = q - p;
                let l = d.hypot();
                if !(1e-9..=PUSH_DISTANCE).contains(&l) {
                    return;
                }
                if d.dot(n) / l >= cos_max
                    && samples.normal[i].dot(n) >= 0.5
                    && best.is_none_or(|b| l < b.0)
                {
                    best = Some((l, q));
                }
            });
            best.map_or(p, |b| b.1)
        })
        .collect()
}

/// Maximal runs of consecutive visible vertices of a polygon, in order (cyclic). A polygon that
/// is visible all round is one run that starts at vertex 0 and is marked closed.
pub(super) fn visible_runs(visible: &[bool]) -> Vec<(Vec<usize>, bool)> {
    let n = visible.len();
    if visible.iter().all(|&v| v) {
        return vec![((0..n).collect(), true)];
    }
    let Some(start) = (0..n).find(|&i| !visible[i]) else {
        return Vec::new();
    };
    let mut runs = Vec::new();
    let mut cur = Vec::new();
    for k in 1..=n {
        let i = (start + k) % n;
        if visible[i] {
            cur.push(i);
        } else if !cur.is_empty() {
            runs.push((std::mem::take(&mut cur), false));
        }
    }
    if !cur.is_empty() {
        runs.push((cur, false));
    }
    runs
}

/// Moves each hidden run of a fitted polygon by the displacements (fitted − carried) of the
/// visible points at its two ends, blended linearly along the run, so that the hidden part of a
/// stroke stays attached to its visible parts.
///
/// Where the stroke is wider than the carried template at the run's ends, each end's move is
/// split into its part across the stroke (the growth, up to [`WIDTH_CHANGE`]) and the rest; a
/// hidden point takes the blended growth along its own normal, so that a hidden end grows with
/// the stroke round its cap instead of keeping the template's width there. Where that would
/// put a point outside the glyph (by more than [`INSIDE_SLACK`]: a thick stroke's end under a
/// thin one), the point takes half the growth, failing that the plain blend of the two moves.
/// A thinner stroke's hidden end keeps the plain blend: shrinking it too folded meshes.
///
/// Measured on the first 1500 hanzi, against the plain blend (WenQuanYi 0.9761, SungtiL
/// 0.9541; synthetic none / mild / medium / strong 99.67 / 99.40 / 97.80 / 84.07 %): growing
/// and shrinking by up to 20 units 0.9763, 0.9532, 99.60 / 99.20 / 98.20 / 86.40 %; growing
/// only, up to 30 (with the retried anchor groups of [`fit_run`]) 0.9775, 0.9556,
/// 99.60 / 99.27 / 98.07 / 87.27 %. On the 76 SungtiL → FandolHei glyphs that folded with
/// shrinking allowed, 53 still fold with growth alone, 42 with the plain blend.
pub(super) fn follow_hidden(
    carried: &[Point],
    normals: &[Vec2],
    fitted: &[Point],
    visible: &[bool],
    inside: &dyn Fn(Point) -> bool,
) -> Vec<Point> {
    let n = carried.len();
    let mut out = fitted.to_vec();
    if visible.iter().all(|&v| v) || !visible.iter().any(|&v| v) {
        return out;
    }
    let mut i = 0;
    while i < n {
        if visible[i] || !visible[(i + n - 1) % n] {
            i += 1;
            continue;
        }
        // A hidden run starts at i, after the visible vertex a.
        let a = (i + n - 1) % n;
        let mut len = 0;
        while !visible[(i + len) % n] {
            len += 1;
        }
        let b = (i + len) % n;
        let (da, db) = (fitted[a] - carried[a], fitted[b] - carried[b]);
        let across = |d: Vec2, nrm: Vec2| d.dot(nrm).clamp(0.0, WIDTH_CHANGE);
        let (wa, wb) = (across(da, normals[a]), across(db, normals[b]));
        let (ta, tb) = (da - normals[a] * wa, db - normals[b] * wb);
        for k in 0..len {
            let u = (k + 1) as f64 / (len + 1) as f64;
            let v = (i + k) % n;
            let along = carried[v] + ta * (1.0 - u) + tb * u;
            if wa == 0.0 && wb == 0.0 {
                // No growth at either end: the plain blend, with no point to test.
                out[v] = along;
                continue;
            }
            let grown = normals[v] * (wa * (1.0 - u) + wb * u);
            let plain = normals[a] * (wa * (1.0 - u)) + normals[b] * (wb * u);
            out[v] = [1.0, 0.5]
                .iter()
                .map(|&f| along + grown * f + plain * (1.0 - f))
                .find(|&p| inside(p - normals[v] * INSIDE_SLACK))
                .unwrap_or(along + plain);
        }
        i += len.max(1);
    }
    out
}

/// The most a hidden point moves across its stroke with the stroke's change of width
/// (template units; see [`follow_hidden`]).
const WIDTH_CHANGE: f64 = 30.0;

/// A grown hidden point may lie this far outside the glyph (template units): the glyph's
/// outline passes through the visible ends it grows from, so the first points of a hidden run
/// sit on it.
const INSIDE_SLACK: f64 = 5.0;

/// Indices (into `v`) of a longest strictly increasing subsequence.
fn longest_increasing(v: &[f64]) -> Vec<usize> {
    let n = v.len();
    let mut len = vec![1usize; n];
    let mut prev = vec![usize::MAX; n];
    for i in 0..n {
        for j in 0..i {
            if v[j] < v[i] && len[j] + 1 > len[i] {
                len[i] = len[j] + 1;
                prev[i] = j;
            }
        }
    }
    let Some(mut i) = (0..n).max_by_key(|&i| (len[i], usize::MAX - i)) else {
        return Vec::new();
    };
    let mut out = vec![i];
    while prev[i] != usize::MAX {
        i = prev[i];
        out.push(i);
    }
    out.reverse();
    out
}

/// Anchors of a visible run kept on one contour: the contour, the arc length the positions are
/// measured from, and the kept anchors (position in the run, arc from `base`), in order.
struct Group {
    contour: usize,
    base: f64,
    /// Never empty.
    keep: Vec<(usize, f64)>,
}

impl Group {
    fn first(&self) -> (usize, f64) {
        self.keep[0]
    }

    fn last(&self) -> (usize, f64) {
        self.keep[self.keep.len() - 1]
    }
}

/// Fits one visible run of a carried stroke polygon onto the real outline. Its anchors (run
/// ends and key points) are snapped; consecutive anchors on one contour form a group, and in
/// each group the anchors in order along the contour are kept and the points between them are
/// spaced evenly along the outline (cutting across where the outline runs round a stroke that
/// joins this one, [`Samples::way`]). A run can pass from one contour to another where the
/// glyph's strokes join differently from the template's (an edge running past a counter, then
/// along the outside): the points between two groups go straight from one to the other. Points
/// before the first and after the last group (the run's tails) continue along their contour;
/// with `stop_tails`, only until the outline becomes another stroke's, and from there keep the
/// carried shape. Returns whether a tail was stopped.
///
/// Key points within [`CAP_RADIUS`] of a point of `free_caps` (the carried median's ends, or
/// none) are not anchors: the end cap there is spaced along the outline between the anchors
/// beside it, wherever this font's stroke ends.
///
/// A run visible all round in the template is read from its join, where the glyph joins the
/// stroke to another; two groups that a stray snap broke apart join again. Measured on the
/// first 1500 hanzi, against neither: synthetic none / mild / medium / strong 99.60 / 99.27 /
/// 98.07 / 87.27 % correct → 99.67 / 99.33 / 98.07 / 87.73 %, reconstruction IoU WenQuanYi
/// 0.9775 → 0.9780, SungtiL 0.9556 → 0.9569. Breaking groups wherever the outline between two
/// anchors runs much longer than the carried run lowered all of them (strong 85.07 %,
/// WenQuanYi 0.9733): mostly the stroke is longer there than the field carried it.
#[allow(clippy::too_many_arguments)] // the stroke's carried data and the glyph's outline, apart
pub(super) fn fit_run(
    run: &(Vec<usize>, bool),
    carried: &[Point],
    normals: &[Vec2],
    key_points: &[u16],
    free_caps: &[Point],
    samples: &Samples,
    snap: &dyn Fn(Point, Vec2) -> Option<usize>,
    claim: &dyn Fn(usize) -> Claim,
    glyph: &Banded,
    stop_tails: bool,
    out: &mut [Point],
) -> bool {
    let (idx, closed) = run;
    let m = idx.len();
    let is_key = |v: usize| key_points.binary_search(&(v as u16)).is_ok();
    let mut anchors: Vec<(usize, usize)> = Vec::new(); // (position in run, sample)
    for (k, &v) in idx.iter().enumerate() {
        let end = !closed && (k == 0 || k + 1 == m);
        if (is_key(v) && !in_cap(carried[v], free_caps)) || end {
            if let Some(sm) = snap(carried[v], normals[v]) {
                anchors.push((k, sm));
            }
        }
    }
    let step = |v: usize, w: usize| (carried[w] - carried[v]).hypot();
    // The carried length of `steps` edges of the run read in order `idx`, from position `from`
    // (cyclic).
    let along_run = |idx: &[usize], from: usize, steps: usize| -> f64 {
        (from..from + steps)
            .map(|k| step(idx[k % m], idx[(k + 1) % m]))
            .sum()
    };
    // A stroke visible all round in the template may, in this glyph, join another stroke: its
    // outline is then a stretch of a larger contour, and its anchors run along that stretch
    // from wherever it starts. The closed run is read from the anchor after the one gap the
    // outline cannot close at about the carried length (the join).
    let rotated: Vec<usize>;
    let idx: &[usize] = if *closed && anchors.len() >= 2 {
        let n = anchors.len();
        let gap = |i: usize| {
            let (a, b) = (anchors[i], anchors[(i + 1) % n]);
            let c = samples.contour[a.1];
            if c != samples.contour[b.1] {
                return f64::INFINITY;
            }
            let len = samples.rings[c].2;
            let along = (samples.arc[b.1] - samples.arc[a.1]).rem_euclid(len);
            if len - along <= GAP_SLACK {
                return 0.0;
            }
            along / along_run(idx, a.0, (b.0 + m - a.0) % m).max(1e-9)
        };
        let (i, worst) = (0..n)
            .map(|i| (i, gap(i)))
            .max_by(|x, y| x.1.total_cmp(&y.1))
            .expect("two anchors");
        let start = anchors[(i + 1) % n].0;
        if worst > MAX_STRETCH && start > 0 {
            rotated = (0..m).map(|k| idx[(start + k) % m]).collect();
            for a in &mut anchors {
                a.0 = (a.0 + m - start) % m;
            }
            anchors.sort_by_key(|a| a.0);
            &rotated
        } else {
            idx
        }
    } else {
        idx
    };
    let carried_len = |a: usize, b: usize| along_run(idx, a, b - a);
    // Groups: runs of consecutive anchors on one contour.
    let mut groups: Vec<&[(usize, usize)]> = Vec::new();
    let mut from = 0;
    for i in 1..=anchors.len() {
        if i == anchors.len() || samples.contour[anchors[i].1] != samples.contour[anchors[from].1] {
            groups.push(&anchors[from..i]);
            from = i;
        }
    }
    let mut fitted: Vec<Group> = Vec::new();
    for group in groups {
        let contour = samples.contour[group[0].1];
        let len = samples.rings[contour].2;
        // The anchors kept are the longest run in order along the contour, measured from the
        // first. If that is implausible, the run's first end snapped past a junction (onto the
        // joining stroke's outline) may be what spoils it: the group is tried again without it.
        //
        // Measured on the first 1500 hanzi: never retried, WenQuanYi 0.9763, SungtiL 0.9530,
        // synthetic mild / medium / strong 99.20 / 98.20 / 86.73 %; retried without the first
        // end 0.9772, 0.9544, 99.00 / 97.93 / 86.53 %; also without the last end 0.9775,
        // 0.9550, 98.67 / 97.67 / 85.87 %; from any anchor, keeping at least 70 % of the
        // group, 0.9776, 0.9548, 98.73 / 97.60 / 85.53 %.
        let tries = if !*closed && group[0].0 == 0 && group.len() > 1 {
            2
        } else {
            1
        };
        let best = (0..tries).find_map(|from| {
            let part = &group[from..];
            let base = samples.arc[part[0].1];
            let unwrapped: Vec<f64> = part
                .iter()
                .map(|a| (samples.arc[a.1] - base).rem_euclid(len))
                .collect();
            let keep: Vec<(usize, f64)> = longest_increasing(&unwrapped)
                .into_iter()
                .map(|i| (part[i].0, unwrapped[i]))
                .collect();
            // Plausibility: the outline between the first and last kept anchors should be
            // about as long as the carried run between them.
            let (f, l) = (keep[0], keep[keep.len() - 1]);
            let ratio = (l.1 - f.1) / carried_len(f.0, l.0).max(1e-9);
            (l.0 == f.0 || (1.0 / MAX_STRETCH..=MAX_STRETCH).contains(&ratio)).then_some(Group {
                contour,
                base,
                keep,
            })
        });
        fitted.extend(best);
    }
    // A lone anchor on a contour between others is more likely a stray snap than a passage.
    if fitted.len() > 1 {
        fitted.retain(|g| g.keep.len() >= 2);
    }
    // Two groups on one contour that a stray snap between them broke apart join again where
    // the outline from the one on to the other is about as long as the carried run between.
    let mut i = 0;
    while i + 1 < fitted.len() {
        let (a, b) = (&fitted[i], &fitted[i + 1]);
        let ((ka, ua), (kb, ub)) = (a.last(), b.first());
        let on = (b.base + ub - a.base - ua).rem_euclid(samples.rings[a.contour].2);
        if a.contour == b.contour && on <= MAX_STRETCH * carried_len(ka, kb) + GAP_SLACK {
            let b = fitted.remove(i + 1);
            let shift = ua + on - ub;
            fitted[i]
                .keep
                .extend(b.keep.iter().map(|&(k, u)| (k, u + shift)));
        } else {
            i += 1;
        }
    }
    // A passage between contours runs inside the glyph (under a joining stroke); one that
    // would cut across a counter or outside means a group snapped where it should not: the
    // smaller of the two goes.
    let end_point = |g: &Group, last: bool| {
        let a = if last { g.last().1 } else { g.first().1 };
        samples.at(g.contour, g.base + a)
    };
    let inside = |a: Point, b: Point| {
        [0.25, 0.5, 0.75]
            .iter()
            .filter(|&&f| glyph.winding(a.lerp(b, f)) == 0)
            .count()
            < 2
    };
    loop {
        let n = fitted.len();
        let pairs = if *closed && n >= 2 {
            n
        } else {
            n.saturating_sub(1)
        };
        let Some(i) = (0..pairs).find(|&i| {
            !inside(
                end_point(&fitted[i], true),
                end_point(&fitted[(i + 1) % n], false),
            )
        }) else {
            break;
        };
        let j = (i + 1) % n;
        let drop = if fitted[i].keep.len() < fitted[j].keep.len() {
            i
        } else {
            j
        };
        fitted.remove(drop);
    }
    if fitted.is_empty() {
        return false;
    }
    for Group {
        contour,
        base,
        keep,
    } in &fitted
    {
        for w in keep.windows(2) {
            let ((ka, aa), (kb, ab)) = (w[0], w[1]);
            let steps = kb - ka;
            let way = samples.way(*contour, base + aa, base + ab, claim);
            for j in 0..=steps {
                out[idx[ka + j]] = way.at(samples, j as f64 / steps as f64);
            }
        }
        if let [(k, a)] = keep[..] {
            out[idx[k]] = samples.at(*contour, base + a);
        }
    }
    // Between groups: straight from one to the next, spaced as carried.
    let bridge = |ka: usize, kb: usize, out: &mut [Point]| {
        let steps = (kb + m - ka) % m;
        let (pa, pb) = (out[idx[ka]], out[idx[kb]]);
        let lens: Vec<f64> = (0..steps)
            .map(|j| (carried[idx[(ka + j + 1) % m]] - carried[idx[(ka + j) % m]]).hypot())
            .collect();
        let total = lens.iter().sum::<f64>().max(1e-9);
        let mut acc = 0.0;
        for j in 1..steps {
            acc += lens[j - 1];
            out[idx[(ka + j) % m]] = pa.lerp(pb, acc / total);
        }
    };
    for w in fitted.windows(2) {
        bridge(w[0].last().0, w[1].first().0, out);
    }
    let (first, last) = (&fitted[0], &fitted[fitted.len() - 1]);
    let ((kf, af), (kl, al)) = (first.first(), last.last());
    if *closed && (fitted.len() >= 2 || first.keep.len() >= 2) {
        // A closed run on one contour spans from its last kept anchor round to its first,
        // unless the outline there runs far longer than the carried stroke: then the way
        // round is another stroke's outline (the glyph joins them there), and, as between
        // groups, the points go straight across.
        let steps = m - kl + kf;
        if fitted.len() == 1 {
            let len = samples.rings[first.contour].2;
            let way = samples.way(first.contour, first.base + al, first.base + af + len, claim);
            if way.length <= MAX_STRETCH * along_run(idx, kl, steps).max(1e-9) {
                for j in 1..steps {
                    out[idx[(kl + j) % m]] = way.at(samples, j as f64 / steps as f64);
                }
                return false;
            }
        }
        bridge(kl, kf, out);
        return false;
    }
    // Points before the first and after the last kept anchor continue along the contour with
    // the carried spacing (monotone, so never onto one another). With `stop_tails`, a tail
    // stops following the outline where the outline becomes another stroke's (there it turns
    // off along the stroke this one joins): from there on its points keep the carried shape,
    // moved as the last point placed on the outline.
    let mut tail =
        |ks: &mut dyn Iterator<Item = (usize, usize)>, g: &Group, mut a: f64, dir: f64| {
            let mut shift = None;
            for (k, prev) in ks {
                a += dir * step(idx[prev], idx[k]);
                let at = g.base + a;
                if stop_tails
                    && shift.is_none()
                    && claim(samples.sample_at(g.contour, at)) == Claim::Other
                {
                    shift = Some(out[idx[prev]] - carried[idx[prev]]);
                }
                out[idx[k]] = match shift {
                    Some(d) => carried[idx[k]] + d,
                    None => samples.at(g.contour, at),
                };
            }
            shift.is_some()
        };
    let after = tail(&mut (kl + 1..m).map(|k| (k, k - 1)), last, al, 1.0);
    let before = tail(&mut (0..kf).rev().map(|k| (k, k + 1)), first, af, -1.0);
    after || before
}

/// The most the outline between two anchors may be longer (or, inverted, shorter) than the
/// carried stroke between them before the anchors are taken for a bad snap.
const MAX_STRETCH: f64 = 2.5;

/// Outline allowed between two anchors beyond [`MAX_STRETCH`] times the carried run, and the
/// most one anchor may step back from the one before it without the step counting as a gap
/// (template units): anchors snapped a few units apart are about one place.
const GAP_SLACK: f64 = 30.0;

/// The nearest point to `p` on the polyline `line` (at least one point).
fn nearest_on_polyline(line: &[Point], p: Point) -> Point {
    if line.len() < 2 {
        return line[0];
    }
    let mut best = (f64::INFINITY, line[0]);
    for w in line.windows(2) {
        let ab = w[1] - w[0];
        let l2 = ab.hypot2();
        let t = if l2 > 0.0 {
            ((p - w[0]).dot(ab) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let q = w[0].lerp(w[1], t);
        let d = (p - q).hypot2();
        if d < best.0 {
            best = (d, q);
        }
    }
    best.1
}

/// Distance from `o` along the unit direction `u` to the first crossing of `rings`.
pub(super) fn ray_to_boundary(rings: &[Polygon], o: Point, u: Vec2) -> Option<f64> {
    let mut best: Option<f64> = None;
    for ring in rings {
        let n = ring.len();
        for i in 0..n {
            let (a, b) = (ring[i], ring[(i + 1) % n]);
            let e = b - a;
            let den = u.cross(e);
            if den.abs() < 1e-12 {
                continue;
            }
            let ao = a - o;
            let t = ao.cross(e) / den;
            let s = ao.cross(u) / den;
            if t > 1e-9 && (0.0..=1.0).contains(&s) && best.is_none_or(|b| t < b) {
                best = Some(t);
            }
        }
    }
    best
}

/// A stroke rebuilt as its registered median swept with the glyph's own width (for strokes
/// whose outline could not be fitted). Each vertex of the carried stroke keeps its direction
/// from the nearest point of the carried median; its distance becomes the distance along that
/// ray to the glyph's boundary where the template shows the vertex on the boundary and the ray
/// meets it plausibly near (the glyph's strokes may merge where the template's do not), and
/// otherwise the carried distance scaled by the stroke's typical ratio of the two.
pub(super) fn sweep(
    carried: &[Point],
    median: &[Point],
    visible: &[bool],
    outline: &Outline,
    glyph: &Banded,
) -> Option<Vec<Point>> {
    if median.is_empty() {
        return None;
    }
    let rays: Vec<(Point, Vec2, f64, Option<f64>)> = carried
        .iter()
        .zip(visible)
        .map(|(&p, &vis)| {
            let m = nearest_on_polyline(median, p);
            let d = (p - m).hypot();
            if d < 1e-6 {
                return (m, Vec2::ZERO, 0.0, None);
            }
            let u = (p - m) / d;
            let hit = if vis && glyph.winding(m) != 0 {
                ray_to_boundary(outline.contours(), m, u)
            } else {
                None
            };
            (m, u, d, hit)
        })
        .collect();
    let mut ratios: Vec<f64> = rays
        .iter()
        .filter(|r| r.2 > 3.0)
        .filter_map(|r| r.3.map(|h| h / r.2))
        .collect();
    if ratios.is_empty() {
        return None;
    }
    ratios.sort_by(|a, b| a.total_cmp(b));
    let q = ratios[ratios.len() / 2].clamp(0.4, 3.0);
    Some(
        rays.iter()
            .map(|&(m, u, d, hit)| {
                let r = match hit {
                    Some(h) if h <= 1.6 * q * d + 4.0 => h,
                    _ => q * d,
                };
                m + u * r
            })
            .collect(),
    )
}
