//! Generic morph for glyphs without a stroke template (the GB2312 symbols, or a hanzi that could
//! not be cut into strokes in one of the fonts).
//!
//! The two glyphs' contours (simple, outer counter-clockwise, holes clockwise) are matched one
//! to one: same orientation, nearest by centroid and size. Each matched pair is sampled at the
//! same number of corresponding points along an alignment of the two ([`crate::correspond`]:
//! every corner of either kept, the rest spread so that like parts meet), then triangulated
//! compatibly ([`crate::mesh`]) and interpolated like a stroke.
//!
//! Where the contours do not pair one to one (one font joins what the other draws apart: a
//! kana's strokes, a circled number's parts), the glyphs are matched shape by shape instead (an
//! outer contour with the holes inside it, [`shapes`]), by overlap ([`match_shapes`]): a shape
//! that stands for several of the other glyph's is cut among them ([`cut_among`]), and each
//! part morphs into its piece. The pieces tile the shape, so at each end the morphed contours'
//! union is that end's glyph. A hole that one glyph has and the other lacks, where the other's
//! counter is open (a stroke stopping short of a bowl), is opened into its outer contour by a
//! cut of no width across that opening ([`open_holes`]), so the one contour morphs into the
//! other and the cut widens into the opening. Only where holes still do not pair up (a counter
//! in one font filled in the other) is there no matching, and the caller falls back to the
//! nearer endpoint glyph.

use crate::disjoint::DisjointSets;
use crate::geometry::{
    bbox, box_onto, corners, distance_to_rings, intersection_area, net_area, perimeter,
    resample_open_n, signed_area, split_edges, Polygon,
};
use crate::mesh::Mesh;
use crate::simple::segment_meets_ring;
use crate::triangulate::winding;
use kurbo::{Point, Vec2};

/// Sample spacing along contours (template units).
const STEP: f64 = 4.0;
/// Bounds on the samples of one contour.
const MIN_POINTS: usize = 8;
const MAX_POINTS: usize = 800;
/// A vertex turning by more than this is a corner and is kept as a sample.
const CORNER_DEG: f64 = 30.0;

/// A shape cut among several parts ([`cut_among`]) is not used where a piece's area is more
/// than this many times its part's, or less than its inverse (the two glyphs' ink ratio
/// allowed for): the part was matched to the wrong shape, and it swells or shrinks to a speck
/// as it morphs. Of the 50 GB2312 symbols of the two benchmark pairs so cut, the five beyond
/// (KaitiM → WenQuanYi's ㈢, a piece 100 × too small; SungtiL → FandolHei's ⒔ and ⒗, whose
/// period becomes a speck, 8.6 ×; ズ and ブ, whose dakuten dot takes a sixth of the body,
/// 1 / 6.3) blot or fray half-way; the others lie within 0.36–3.02.
const MAX_PIECE_IMBALANCE: f64 = 4.0;

/// Why two glyphs have no generic morph.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum GenericError {
    #[error("the glyphs have {0} and {1} contours")]
    ContourCount(usize, usize),
    #[error("outer contours and holes do not pair up")]
    Orientation,
    #[error("one of the glyphs is empty")]
    Empty,
    #[error("the glyphs have {0} and {1} contours, and a shape cut to match them gives a piece over {MAX_PIECE_IMBALANCE} times larger or smaller than the part it stands for")]
    Unbalanced(usize, usize),
}

/// What the matching of two glyphs' contours had to change where they do not pair one to one
/// (both 0 where they do).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Matching {
    /// Shapes of either glyph cut to stand for several of the other's ([`cut_among`]).
    pub cut: usize,
    /// Holes of either glyph opened into their outer contour where the other glyph has the
    /// counter open ([`open_holes`]).
    pub opened: usize,
}

impl Matching {
    /// Whether the glyphs were matched by anything but contour to contour.
    pub fn reshaped(&self) -> bool {
        self.cut + self.opened > 0
    }
}

/// The compatible mesh of two glyphs' contours, and what the matching had to change
/// ([`match_shapes`]; nothing where the contours pair one to one).
pub fn generic_mesh(
    source: &[Polygon],
    target: &[Polygon],
) -> Result<(Mesh, Matching), GenericError> {
    if source.is_empty() || target.is_empty() {
        return Err(GenericError::Empty);
    }
    let one_to_one = (source.len() == target.len())
        .then(|| match_contours(source, target).ok())
        .flatten();
    let (pairs, matching) = match one_to_one {
        Some(pairs) => (
            pairs
                .into_iter()
                .map(|(i, j)| (source[i].clone(), target[j].clone()))
                .collect(),
            Matching::default(),
        ),
        None => match_shapes(source, target)?,
    };
    // A ring that meets another of its glyph's (cut pieces, meeting along their cut) is sampled
    // by arc length between its corners, as its neighbour is, so that the pieces rejoin at the
    // ends; the others along their alignment with their partner ([`crate::correspond`]).
    let meets_a = meets_another(pairs.iter().map(|p| &p.0));
    let meets_b = meets_another(pairs.iter().map(|p| &p.1));
    let mut mesh = Mesh::default();
    for (k, (a, b)) in pairs.iter().enumerate() {
        let len = perimeter(a).max(perimeter(b));
        let corners = corners(a, CORNER_DEG)
            .len()
            .max(corners(b, CORNER_DEG).len());
        let n = ((len / STEP).round() as usize)
            .max(corners * 2)
            .clamp(MIN_POINTS, MAX_POINTS);
        let (ra, rb) = if meets_a[k] || meets_b[k] {
            let ra = resample_keeping_corners(a, n);
            let rb = best_cyclic_start(&ra, resample_keeping_corners(b, n));
            (ra, rb)
        } else {
            crate::correspond::correspond(a, b, n, CORNER_DEG)
        };
        mesh.push_ring(&ra, &rb, None);
    }
    Ok((mesh, matching))
}

/// Vertices of two rings this close are taken for one (template units): a shape's cut pieces
/// meet at points that their making has moved by up to about 1e-6.
const SHARED_WITHIN: f64 = 1e-3;

/// For each ring, whether one of its vertices is also a vertex (to within [`SHARED_WITHIN`]) of
/// another of `rings`.
fn meets_another<'a>(rings: impl Iterator<Item = &'a Polygon> + Clone) -> Vec<bool> {
    let cell = |p: &Point| {
        (
            (p.x / SHARED_WITHIN).floor() as i64,
            (p.y / SHARED_WITHIN).floor() as i64,
        )
    };
    let mut grid: std::collections::HashMap<(i64, i64), Vec<(usize, Point)>> = Default::default();
    for (r, ring) in rings.clone().enumerate() {
        for p in ring {
            grid.entry(cell(p)).or_default().push((r, *p));
        }
    }
    let shared = |r: usize, p: &Point| {
        let (cx, cy) = cell(p);
        (cx - 1..=cx + 1).any(|x| {
            (cy - 1..=cy + 1).any(|y| {
                grid.get(&(x, y)).is_some_and(|v| {
                    v.iter()
                        .any(|(o, q)| *o != r && (*q - *p).hypot() <= SHARED_WITHIN)
                })
            })
        })
    };
    rings
        .enumerate()
        .map(|(r, ring)| ring.iter().any(|p| shared(r, p)))
        .collect()
}

/// An outer contour (counter-clockwise) and the holes (clockwise) that lie inside it, as
/// indices into a glyph's contours.
struct Shape {
    outer: usize,
    holes: Vec<usize>,
}

/// A glyph's contours grouped into shapes: each hole goes with the smallest outer contour
/// around it. None where a hole lies in no outer contour.
fn shapes(rings: &[Polygon]) -> Option<Vec<Shape>> {
    let mut shapes: Vec<Shape> = (0..rings.len())
        .filter(|&i| signed_area(&rings[i]) > 0.0)
        .map(|outer| Shape {
            outer,
            holes: Vec::new(),
        })
        .collect();
    for (h, hole) in rings.iter().enumerate() {
        if signed_area(hole) >= 0.0 {
            continue;
        }
        let around = shapes
            .iter_mut()
            .filter(|s| winding(&[&rings[s.outer]], hole[0]) != 0)
            .min_by(|x, y| signed_area(&rings[x.outer]).total_cmp(&signed_area(&rings[y.outer])))?;
        around.holes.push(h);
    }
    Some(shapes)
}

/// Pairs the glyphs shape by shape ([`shapes`]) where their contours do not pair one to one.
///
/// Each shape of either glyph is linked to the shape of the other that its outer contour
/// overlaps most (or, overlapping none, the nearest by centroid and size), the target glyph
/// laid over the source box on box: the fonts place and size their glyphs differently, and a
/// dakuten's dots, small and off to one side, overlapped the other font's body more than its
/// own dakuten (KaitiM → WenQuanYi's ぢ, ぶ, ぼ, ダ, ヂ, SungtiL → FandolHei's ぼ matched so). Linked shapes form
/// groups; a group of several shapes on both sides is split into stars by the links of the
/// side with more. Each star is one shape on one side and one or more on the other:
/// - one and one: outer contour with outer contour, holes with holes ([`match_contours`]);
/// - one (the whole) and several (its parts): the whole is cut into one piece per part
///   ([`cut_among`]), and each part is paired with its piece, holes with holes, so that the
///   pieces' union is the whole at its end of the morph and the parts' at the other.
///
/// There is no matching where a pair's holes do not pair one to one.
///
/// Where a piece and its part still differ in holes (a counter one font closes and the other
/// leaves open), each hole the other lacks is opened into its outer contour ([`open_holes`]).
///
/// Returns the ring pairs, source ring first, and what was cut and opened.
fn match_shapes(
    source: &[Polygon],
    target: &[Polygon],
) -> Result<(Vec<(Polygon, Polygon)>, Matching), GenericError> {
    let no_matching = || {
        if source.len() == target.len() {
            GenericError::Orientation
        } else {
            GenericError::ContourCount(source.len(), target.len())
        }
    };
    let (sa, sb) = (
        shapes(source).ok_or_else(no_matching)?,
        shapes(target).ok_or_else(no_matching)?,
    );
    if sa.is_empty() || sb.is_empty() {
        return Err(no_matching());
    }
    // Overlap (larger first), then cost (smaller first), of every pair of shapes, the target
    // laid over the source box on box.
    let placed = laid_over(
        target,
        bbox(source.iter().flatten()),
        bbox(target.iter().flatten()),
    );
    let scores: Vec<Vec<(f64, f64)>> = sa
        .iter()
        .map(|x| {
            sb.iter()
                .map(|y| {
                    let (a, b) = (&source[x.outer], &placed[y.outer]);
                    let overlap =
                        intersection_area(std::slice::from_ref(a), std::slice::from_ref(b));
                    (overlap, contour_cost(a, b))
                })
                .collect()
        })
        .collect();
    // The best of `n` shapes by their `score`s: overlap larger first, then cost smaller.
    let best = |n: usize, score: &dyn Fn(usize) -> (f64, f64)| {
        (0..n)
            .min_by(|&x, &y| {
                let (a, b) = (score(x), score(y));
                b.0.total_cmp(&a.0).then(a.1.total_cmp(&b.1))
            })
            .expect("shapes on both sides")
    };
    let (na, nb) = (sa.len(), sb.len());
    // Each shape's best partner on the other side.
    let best_of_source: Vec<usize> = (0..na).map(|i| best(nb, &|j| scores[i][j])).collect();
    let best_of_target: Vec<usize> = (0..nb).map(|j| best(na, &|i| scores[i][j])).collect();
    // Linked shapes in groups (the source's shapes as nodes 0..na, the target's after them).
    let mut sets = DisjointSets::new(na + nb);
    for i in 0..na {
        sets.union(i, na + best_of_source[i]);
    }
    for j in 0..nb {
        sets.union(best_of_target[j], na + j);
    }
    let groups = sets.groups(|_| true).into_iter().map(|g| {
        let (ga, gb): (Vec<usize>, Vec<usize>) = g.into_iter().partition(|&v| v < na);
        (ga, gb.into_iter().map(|v| v - na).collect::<Vec<usize>>())
    });
    // Each group as stars: one shape (the centre, on the side `centre_is_source` says) and its
    // parts on the other side. A group with one shape on a side is one star; otherwise each
    // shape of the side with more goes to its own best partner, which must leave no shape of
    // the other side without parts.
    let mut stars: Vec<(bool, usize, Vec<usize>)> = Vec::new();
    for (ga, gb) in groups {
        if ga.len() == 1 {
            stars.push((true, ga[0], gb));
        } else if gb.len() == 1 {
            stars.push((false, gb[0], ga));
        } else {
            let centre_is_source = ga.len() < gb.len();
            let (centres, parts, best) = if centre_is_source {
                (&ga, &gb, &best_of_target)
            } else {
                (&gb, &ga, &best_of_source)
            };
            for &c in centres {
                let mine: Vec<usize> = parts.iter().copied().filter(|&p| best[p] == c).collect();
                if mine.is_empty() {
                    return Err(no_matching());
                }
                stars.push((centre_is_source, c, mine));
            }
        }
    }
    let mut rings = Vec::new();
    let mut matching = Matching::default();
    // A shape's rings, its outer contour first.
    let rings_of = |s: &Shape, all: &[Polygon]| -> Vec<Polygon> {
        std::iter::once(s.outer)
            .chain(s.holes.iter().copied())
            .map(|k| all[k].clone())
            .collect()
    };
    for (centre_is_source, c, parts) in stars {
        // The centre's shapes and rings, and the parts'.
        let (centre, centre_rings, of_parts, part_rings) = if centre_is_source {
            (&sa[c], source, &sb, target)
        } else {
            (&sb[c], target, &sa, source)
        };
        let centre = rings_of(centre, centre_rings);
        let parts: Vec<Vec<Polygon>> = parts
            .iter()
            .map(|&p| rings_of(&of_parts[p], part_rings))
            .collect();
        let pieces = if parts.len() == 1 {
            vec![centre]
        } else {
            matching.cut += 1;
            cut_among(&centre, &parts).ok_or_else(no_matching)?
        };
        if parts.len() > 1 {
            // A piece much larger or smaller than its part (the weight of the two fonts
            // allowed for) is a part matched to the wrong shape.
            let scale = if centre_is_source {
                net_area(target) / net_area(source)
            } else {
                net_area(source) / net_area(target)
            };
            for (piece, part) in pieces.iter().zip(&parts) {
                let ratio = net_area(part) / net_area(piece) / scale;
                if !(1.0 / MAX_PIECE_IMBALANCE..=MAX_PIECE_IMBALANCE).contains(&ratio) {
                    return Err(GenericError::Unbalanced(source.len(), target.len()));
                }
            }
        }
        // Each part with its piece: outer contour with outer contour, holes with holes, a
        // hole one has and the other lacks opened into its outer contour first.
        for (mut piece, mut part) in pieces.into_iter().zip(parts) {
            matching.opened += open_holes(&mut piece, &part).ok_or_else(no_matching)?;
            matching.opened += open_holes(&mut part, &piece).ok_or_else(no_matching)?;
            let holes = match_contours(&piece[1..], &part[1..]).map_err(|_| no_matching())?;
            let pairs =
                std::iter::once((0, 0)).chain(holes.into_iter().map(|(u, v)| (u + 1, v + 1)));
            for (u, v) in pairs {
                let (x, y) = (piece[u].clone(), part[v].clone());
                rings.push(if centre_is_source { (x, y) } else { (y, x) });
            }
        }
    }
    Ok((rings, matching))
}

/// The shape `whole` (its outer contour counter-clockwise, then its holes clockwise) cut into
/// one piece per shape of `parts` (each its outer contour first): its outline resampled (its
/// corners kept) and triangulated, each triangle given to the part whose outer contour is
/// nearest its centre, and of each part's triangles only the largest connected run kept (the
/// rest go to the pieces they border), each piece's triangles joined into a shape (outer
/// contour first). Across a stroke the triangulation of a resampled outline runs from side to
/// side, so the cuts fall across strokes, where one font's joined stroke parts in the other's.
/// None where a part gets no triangle or a piece is not one outer contour (with any holes).
fn cut_among(whole: &[Polygon], parts: &[Vec<Polygon>]) -> Option<Vec<Vec<Polygon>>> {
    let resampled: Vec<Polygon> = whole
        .iter()
        .map(|r| {
            let n = ((perimeter(r) / STEP).round() as usize).clamp(MIN_POINTS, MAX_POINTS);
            resample_keeping_corners(r, n.max(corners(r, CORNER_DEG).len()))
        })
        .collect();
    let ring: Vec<Point> = resampled.concat();
    let as_slices: Vec<&[Point]> = resampled.iter().map(|r| r.as_slice()).collect();
    let tris = crate::triangulate::triangulate_rings(&as_slices).ok()?;
    let parts: Vec<&Polygon> = parts.iter().map(|p| &p[0]).collect();
    let corners = |t: &[u32; 3]| t.map(|v| ring[v as usize]);
    let distance = |part: &Polygon, p: Point| -> f64 {
        if winding(&[part], p) != 0 {
            return 0.0;
        }
        distance_to_rings(std::slice::from_ref(part), p)
    };
    let mut label: Vec<usize> = tris
        .iter()
        .map(|t| {
            let [a, b, c] = corners(t);
            let centre = Point::new((a.x + b.x + c.x) / 3.0, (a.y + b.y + c.y) / 3.0);
            (0..parts.len())
                .map(|x| (distance(parts[x], centre), x))
                .min_by(|x, y| x.0.total_cmp(&y.0))
                .expect("parts")
                .1
        })
        .collect();
    let neighbours = crate::triangulate::neighbours(&tris);
    // Each part's connected runs of triangles; all but the largest (by area) let go.
    const FREE: usize = usize::MAX;
    let area = |k: usize| signed_area(&corners(&tris[k])).abs();
    let mut seen = vec![false; tris.len()];
    let mut runs: Vec<Vec<(f64, Vec<usize>)>> = vec![Vec::new(); parts.len()];
    for start in 0..tris.len() {
        if seen[start] {
            continue;
        }
        seen[start] = true;
        let (part, mut run, mut at) = (label[start], vec![start], 0);
        while at < run.len() {
            for &n in &neighbours[run[at]] {
                let n = n as usize;
                if !seen[n] && label[n] == part {
                    seen[n] = true;
                    run.push(n);
                }
            }
            at += 1;
        }
        runs[part].push((run.iter().map(|&k| area(k)).sum(), run));
    }
    for part_runs in &runs {
        // The first of the largest.
        let largest =
            (0..part_runs.len()).min_by(|&x, &y| part_runs[y].0.total_cmp(&part_runs[x].0));
        for (r, (_, run)) in part_runs.iter().enumerate() {
            if Some(r) != largest {
                for &k in run {
                    label[k] = FREE;
                }
            }
        }
    }
    // Let-go triangles join a piece they border, in rounds from the kept runs outwards.
    loop {
        let taken: Vec<(usize, usize)> = (0..tris.len())
            .filter(|&k| label[k] == FREE)
            .filter_map(|k| {
                neighbours[k]
                    .iter()
                    .map(|&n| label[n as usize])
                    .filter(|&l| l != FREE)
                    .min()
                    .map(|l| (k, l))
            })
            .collect();
        if taken.is_empty() {
            break;
        }
        for (k, l) in taken {
            label[k] = l;
        }
    }
    let mut pieces: Vec<Vec<Polygon>> = vec![Vec::new(); parts.len()];
    for (t, &l) in tris.iter().zip(&label) {
        if l == FREE {
            return None;
        }
        pieces[l].push(corners(t).to_vec());
    }
    pieces
        .into_iter()
        .map(|triangles| {
            let mut shape = crate::geometry::union(&triangles);
            // The outer contour first.
            shape.sort_by(|a, b| signed_area(b).total_cmp(&signed_area(a)));
            let outers = shape.iter().filter(|r| signed_area(r) > 0.0).count();
            (outers == 1).then_some(shape)
        })
        .collect()
}

/// Points along a ring no farther apart than this (template units) where an opening may end.
const OPENING_SPACING: f64 = 3.0;
/// The openings tried start this far apart along the hole (template units).
const OPENING_START_STEP: f64 = 6.0;
/// An opening's path is read for the other glyph's ink at points this far apart.
const OPENING_STEP: f64 = 2.0;
/// A point of an opening this near the other glyph's outline counts as on its ink.
const INK_MARGIN: f64 = 1.0;
/// An opening runs where the other glyph has no ink: at most this share of it may cross ink.
const MAX_OPENING_INK: f64 = 0.25;

/// Opens holes of `shape` (its outer contour first, then its holes) into its outer contour
/// ([`opening`]) until it has no more holes than `other`, the shape it is matched with in the
/// other glyph: first the holes that overlap `other`'s holes least, of those the smallest.
/// Returns how many were opened; None where a hole cannot be opened.
fn open_holes(shape: &mut Vec<Polygon>, other: &[Polygon]) -> Option<usize> {
    let mut opened = 0;
    // `other` laid over the shape, box on box: the two fonts place and size a glyph
    // differently, and the opening is sought where `other`'s counter opens.
    let placed = laid_over(other, bbox(&shape[0]), bbox(&other[0]));
    while shape.len() > other.len() {
        let overlap = |h: &Polygon| {
            other[1..]
                .iter()
                .map(|o| intersection_area(std::slice::from_ref(h), std::slice::from_ref(o)))
                .fold(0.0, f64::max)
        };
        let key = |h: &Polygon| (overlap(h), signed_area(h).abs());
        let h = (1..shape.len())
            .min_by(|&x, &y| {
                let (a, b) = (key(&shape[x]), key(&shape[y]));
                a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1))
            })
            .expect("a hole");
        let hole = shape.remove(h);
        shape[0] = opening(&shape[0], &hole, &shape[1..], &placed)?;
        opened += 1;
    }
    Some(opened)
}

/// The outer contour `outer` joined to its hole `hole` by a cut of no width: the keyhole
/// polygon that runs round the outer contour from the cut's end back to it, along the cut,
/// round the hole and back along the cut. It holds the same ink with one hole fewer, so it can
/// be matched with a contour of the other glyph, `other`, whose counter there is open; as the
/// morph runs, the cut widens into `other`'s opening (or closes from it), and at the end where
/// it has no width the union of the rings is the glyph with its hole again.
///
/// The cut runs from a point of the hole to a point of the outer contour across the ink, where
/// `other` (the matched shape's rings) has least ink — across the mouth of its open counter —
/// crossing none of the shape's rings (`rest`: its other holes); of such cuts the shortest.
/// None where every cut runs mostly through `other`'s ink (its counter is filled, not open)
/// or none can be drawn.
fn opening(
    outer: &[Point],
    hole: &[Point],
    rest: &[Polygon],
    other: &[Polygon],
) -> Option<Polygon> {
    let outer = split_edges(outer, OPENING_SPACING);
    let hole = split_edges(hole, OPENING_SPACING);
    // (ink along the cut, its length, outer vertex, hole vertex), least ink then shortest.
    let mut best: Option<(f64, f64, usize, usize)> = None;
    let mut along = f64::INFINITY;
    for j in 0..hole.len() {
        along += (hole[j] - hole[(j + hole.len() - 1) % hole.len()]).hypot();
        if along < OPENING_START_STEP {
            continue;
        }
        along = 0.0;
        let h = hole[j];
        let d: Vec<f64> = outer.iter().map(|o| (*o - h).hypot()).collect();
        let reach = 2.0 * d.iter().copied().fold(f64::INFINITY, f64::min) + OPENING_SPACING;
        for (i, &len) in d.iter().enumerate() {
            if len > reach || best.is_some_and(|b| b.0 == 0.0 && len >= b.1) {
                continue;
            }
            let o = outer[i];
            let steps = (len / OPENING_STEP).ceil().max(1.0) as usize;
            let mut inked = 0;
            for k in 0..steps {
                let p = h.lerp(o, (k as f64 + 0.5) / steps as f64);
                if winding(other, p) != 0 || distance_to_rings(other, p) < INK_MARGIN {
                    inked += 1;
                    if best.is_some_and(|b| b.0 == 0.0) {
                        break;
                    }
                }
            }
            let ink = inked as f64 / steps as f64 * len;
            if best.is_some_and(|b| (ink, len) >= (b.0, b.1)) {
                continue;
            }
            let crosses = segment_meets_ring(h, o, &outer, |e, f| e == i || f == i)
                || segment_meets_ring(h, o, &hole, |e, f| e == j || f == j)
                || rest
                    .iter()
                    .any(|r| segment_meets_ring(h, o, r, |_, _| false));
            if !crosses {
                best = Some((ink, len, i, j));
            }
        }
    }
    let (ink, len, i, j) = best?;
    if ink > MAX_OPENING_INK * len {
        return None;
    }
    let (n, m) = (outer.len(), hole.len());
    let mut ring = Vec::with_capacity(n + m + 2);
    ring.extend((0..=n).map(|k| outer[(i + k) % n]));
    ring.extend((0..=m).map(|k| hole[(j + k) % m]));
    Some(ring)
}

/// `rings` mapped so that the box `from` falls on the box `onto` ([`box_onto`]).
fn laid_over(
    rings: &[Polygon],
    onto: (f64, f64, f64, f64),
    from: (f64, f64, f64, f64),
) -> Vec<Polygon> {
    let lay = box_onto(from, onto);
    rings
        .iter()
        .map(|r| r.iter().map(|&p| lay(p)).collect())
        .collect()
}

/// How unlike two contours are: the distance of their centroids plus the difference of the
/// square roots of their areas.
fn contour_cost(a: &[Point], b: &[Point]) -> f64 {
    (centroid(a) - centroid(b)).hypot()
        + (signed_area(a).abs().sqrt() - signed_area(b).abs().sqrt()).abs()
}

fn centroid(p: &[Point]) -> Vec2 {
    p.iter().fold(Vec2::ZERO, |a, q| a + q.to_vec2()) / p.len() as f64
}

/// Pairs each source contour with a target contour of the same orientation, cheapest first
/// (centroid distance plus the difference of the square roots of the areas).
fn match_contours(
    source: &[Polygon],
    target: &[Polygon],
) -> Result<Vec<(usize, usize)>, GenericError> {
    let mut costs = Vec::new();
    for (i, a) in source.iter().enumerate() {
        for (j, b) in target.iter().enumerate() {
            let (sa, sb) = (signed_area(a), signed_area(b));
            if sa.signum() != sb.signum() {
                continue;
            }
            costs.push((contour_cost(a, b), i, j));
        }
    }
    costs.sort_by(|x, y| x.0.total_cmp(&y.0).then((x.1, x.2).cmp(&(y.1, y.2))));
    let (mut used_a, mut used_b) = (vec![false; source.len()], vec![false; target.len()]);
    let mut pairs = Vec::new();
    for (_, i, j) in costs {
        if !used_a[i] && !used_b[j] {
            used_a[i] = true;
            used_b[j] = true;
            pairs.push((i, j));
        }
    }
    if pairs.len() != source.len() {
        return Err(GenericError::Orientation);
    }
    pairs.sort();
    Ok(pairs)
}

/// `n` points along a closed ring: its corners (up to `n`), and the others spread over the
/// runs between corners in proportion to their length.
fn resample_keeping_corners(ring: &[Point], n: usize) -> Vec<Point> {
    let m = ring.len();
    let mut corners = corners(ring, CORNER_DEG);
    if corners.is_empty() {
        corners.push(0);
    }
    corners.truncate(n);
    let k = corners.len();
    // Runs from each corner to the next.
    let runs: Vec<Vec<Point>> = (0..k)
        .map(|c| {
            let (from, to) = (corners[c], corners[(c + 1) % k]);
            let len = if k == 1 { m } else { (to + m - from) % m };
            (0..=len).map(|j| ring[(from + j) % m]).collect()
        })
        .collect();
    let lengths: Vec<f64> = runs
        .iter()
        .map(|r| r.windows(2).map(|w| (w[1] - w[0]).hypot()).sum())
        .collect();
    // Interior samples per run (largest remainder, so they add up to n − k exactly).
    let counts = crate::correspond::largest_remainder(&lengths, n - k);
    let mut out = Vec::with_capacity(n);
    for (run, &c) in runs.iter().zip(&counts) {
        // The run's first point (a corner) and c more spread evenly, its end left to the next.
        out.extend_from_slice(&resample_open_n(run, c + 1)[..=c]);
    }
    out
}

/// `b` rotated cyclically to the start that puts its points nearest to `a`'s (after moving
/// both centroids to the origin).
fn best_cyclic_start(a: &[Point], b: Vec<Point>) -> Vec<Point> {
    let n = a.len();
    let centred = |p: &[Point]| -> Vec<Point> {
        let c = centroid(p);
        p.iter().map(|q| (q.to_vec2() - c).to_point()).collect()
    };
    let k = crate::correspond::cyclic_shift(&centred(a), &centred(&b));
    (0..n).map(|i| b[(i + k) % n]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{net_area, rect};

    #[test]
    fn corners_are_kept_and_counts_are_exact() {
        let r = rect(0.0, 0.0, 100.0, 40.0);
        let s = resample_keeping_corners(&r, 37);
        assert_eq!(s.len(), 37);
        for c in &r {
            assert!(s.contains(c));
        }
        assert!((signed_area(&s) - signed_area(&r)).abs() < 1e-9);
    }

    #[test]
    fn a_square_with_a_hole_morphs_contour_to_contour() {
        let mut hole = rect(30.0, 30.0, 70.0, 70.0);
        hole.reverse();
        let a = vec![rect(0.0, 0.0, 100.0, 100.0), hole.clone()];
        // Target: listed the other way round, the hole smaller, the square shifted.
        let mut hole2 = rect(40.0, 40.0, 60.0, 60.0);
        hole2.reverse();
        let b = vec![hole2, rect(10.0, 0.0, 110.0, 100.0)];
        let (mesh, _) = generic_mesh(&a, &b).unwrap();
        assert_eq!(mesh.rings.len(), 3);
        assert_eq!(mesh.report.unmended, 0);
        let rings = mesh.polygons(&mesh.target);
        assert!(signed_area(&rings[0]) > 0.0 && signed_area(&rings[1]) < 0.0);
        // The rotation was chosen so that corresponding points are near each other.
        let far = mesh
            .source
            .iter()
            .zip(&mesh.target)
            .map(|(p, q)| (*p - *q).hypot())
            .fold(0.0, f64::max);
        assert!(far < 25.0, "{far}");
    }

    /// A bar drawn as one contour in the source and as two touching halves in the target
    /// (a stroke one font joins and the other draws apart): the bar is cut into two pieces,
    /// one for each half, which tile it; the morph's ends are the two glyphs.
    #[test]
    fn a_joined_stroke_is_cut_to_match_its_parts() {
        let bar = vec![rect(0.0, 0.0, 200.0, 40.0)];
        let halves = vec![rect(0.0, 0.0, 95.0, 45.0), rect(105.0, -5.0, 210.0, 40.0)];
        for (a, b) in [(&bar, &halves), (&halves, &bar)] {
            let (mesh, matching) = generic_mesh(a, b).expect("a matching");
            assert_eq!(
                (matching.cut, matching.opened, mesh.rings.len()),
                (1, 0, 3),
                "two ring pairs"
            );
            for (end, glyph) in [(&mesh.source, a), (&mesh.target, b)] {
                let rings = mesh.polygons(end);
                assert!(
                    (net_area(&rings) - net_area(glyph)).abs() < 1e-6,
                    "pieces tile"
                );
                let iou = crate::geometry::iou(&rings, glyph);
                assert!(iou > 1.0 - 1e-9, "the end is the glyph: IoU {iou}");
            }
        }
        // Each piece lies by its own half.
        let parts = [vec![halves[0].clone()], vec![halves[1].clone()]];
        let pieces = cut_among(&bar, &parts).unwrap();
        let x = |p: &[Polygon]| centroid(&p[0]).x;
        assert!(x(&pieces[0]) < 100.0 && x(&pieces[1]) > 100.0, "{pieces:?}");
    }

    /// A bar against a part three quarters its length and a speck by its far end: the
    /// speck's piece of the bar (the end nearest it) is many times the speck, so the speck
    /// stands for the wrong shape and there is no matching; two halves are matched.
    #[test]
    fn a_part_far_smaller_than_its_piece_is_refused() {
        let bar = vec![rect(0.0, 0.0, 200.0, 40.0)];
        let speck = vec![rect(0.0, 0.0, 150.0, 40.0), rect(194.0, 17.0, 200.0, 23.0)];
        assert_eq!(
            generic_mesh(&bar, &speck),
            Err(GenericError::Unbalanced(1, 2))
        );
        let halves = vec![rect(0.0, 0.0, 95.0, 40.0), rect(105.0, 0.0, 200.0, 40.0)];
        assert!(generic_mesh(&bar, &halves).is_ok());
    }

    /// A ring (a square with a hole) against a C (the same square, its counter open through a
    /// gap in the right side): the hole is opened into the outer contour by a cut across the
    /// C's gap, either way round, and the ends are the two glyphs (the cut has no width, so
    /// the union of the ring's end has its hole again). A C whose gap is moved to the bottom
    /// moves the cut with it.
    #[test]
    fn a_counter_closed_in_one_glyph_and_open_in_the_other_is_opened_where_it_opens() {
        let mut hole = rect(30.0, 30.0, 70.0, 70.0);
        hole.reverse();
        let ring = vec![rect(0.0, 0.0, 100.0, 100.0), hole];
        // The C, counter-clockwise: round the outside, in through the gap (y 45..55), round
        // the counter clockwise, out again.
        let c = |gap_at_bottom: bool| -> Vec<Polygon> {
            let right: Vec<(f64, f64)> = vec![
                (0.0, 0.0),
                (100.0, 0.0),
                (100.0, 45.0),
                (70.0, 45.0),
                (70.0, 30.0),
                (30.0, 30.0),
                (30.0, 70.0),
                (70.0, 70.0),
                (70.0, 55.0),
                (100.0, 55.0),
                (100.0, 100.0),
                (0.0, 100.0),
            ];
            // Turned a quarter clockwise about the centre, the gap goes to the bottom.
            let turn = |(x, y): (f64, f64)| {
                if gap_at_bottom {
                    Point::new(y, 100.0 - x)
                } else {
                    Point::new(x, y)
                }
            };
            vec![right.into_iter().map(turn).collect()]
        };
        for gap_at_bottom in [false, true] {
            let c = c(gap_at_bottom);
            assert!(signed_area(&c[0]) > 0.0);
            for (a, b, ring_is_source) in [(&ring, &c, true), (&c, &ring, false)] {
                let (mesh, matching) = generic_mesh(a, b).expect("a matching");
                assert_eq!(matching, Matching { cut: 0, opened: 1 });
                assert_eq!(mesh.rings.len(), 2, "one ring pair");
                for (end, glyph) in [(&mesh.source, a), (&mesh.target, b)] {
                    let iou = crate::geometry::iou(&mesh.polygons(end), glyph);
                    assert!(iou > 0.9999, "the end is the glyph: IoU {iou}");
                    let union = crate::geometry::union(&mesh.polygons(end));
                    assert_eq!(union.len(), glyph.len(), "{union:?}");
                }
                // The cut: the points the opened ring passes twice (its ends and its samples),
                // across the gap, from the hole to the outside.
                let opened = if ring_is_source {
                    &mesh.source
                } else {
                    &mesh.target
                };
                let twice: Vec<Point> = opened
                    .iter()
                    .filter(|p| opened.iter().filter(|q| q == p).count() == 2)
                    .copied()
                    .collect();
                let along = |p: &Point| if gap_at_bottom { 100.0 - p.y } else { p.x };
                let reach = twice
                    .iter()
                    .map(along)
                    .fold((f64::INFINITY, 0.0_f64), |r, x| (r.0.min(x), r.1.max(x)));
                assert_eq!(reach, (70.0, 100.0), "{twice:?}");
                for p in twice {
                    let across = if gap_at_bottom { p.x } else { p.y };
                    assert!((45.0..=55.0).contains(&across), "{p:?}");
                }
            }
        }
    }

    /// A ring (a square with a hole) against three bars round where it was: the ring is cut
    /// into three pieces, one per bar, with no hole left, and the ends are the two glyphs.
    /// Against a solid square the hole has no partner, and cannot be opened, for the square's
    /// counter is filled, not open: there is no matching.
    #[test]
    fn a_ring_is_cut_among_bars_but_a_hole_needs_a_hole() {
        let mut hole = rect(30.0, 30.0, 70.0, 70.0);
        hole.reverse();
        let ring = vec![rect(0.0, 0.0, 100.0, 100.0), hole];
        let bars = vec![
            rect(0.0, 0.0, 100.0, 20.0),
            rect(0.0, 80.0, 100.0, 100.0),
            rect(0.0, 30.0, 10.0, 70.0),
        ];
        let (mesh, matching) = generic_mesh(&ring, &bars).expect("a matching");
        assert_eq!(
            (matching.cut, matching.opened, mesh.rings.len()),
            (1, 0, 4),
            "three ring pairs"
        );
        // The pieces' resampling passes by the points where a cut meets the outline at a blunt
        // angle, so the ring's end is the ring to within a ten-thousandth.
        for (end, glyph, floor) in [
            (&mesh.source, &ring, 0.9998),
            (&mesh.target, &bars, 1.0 - 1e-9),
        ] {
            let rings = mesh.polygons(end);
            assert!(rings.iter().all(|r| signed_area(r) > 0.0), "no hole left");
            let iou = crate::geometry::iou(&rings, glyph);
            assert!(iou > floor, "the end is the glyph: IoU {iou}");
        }
        let square = vec![rect(0.0, 0.0, 100.0, 100.0)];
        assert_eq!(
            generic_mesh(&ring, &square),
            Err(GenericError::ContourCount(2, 1))
        );
    }
}
