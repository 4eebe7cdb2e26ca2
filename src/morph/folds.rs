//! Fold-overs and swings in a glyph's interpolation, found and mended: every t of
//! [`FOLD_CHECK`] is checked for inverted triangles and for vertices straying from their
//! straight paths ([`check_path`]); a folding ring gets another triangulation valid in both
//! shapes ([`unfold`]) or its folding triangles more weight ([`stiffen`]), and a ring whose path
//! swings moves straight ([`straighten`]).

use super::*;

/// What the interpolation does between the ends, seen at [`FOLD_CHECK`].
pub(super) struct PathCheck {
    /// The first t at which a triangle is inverted.
    pub(super) folds_at: Option<f64>,
    /// Inverted triangles counted at every t (one triangle inverted at two t counts twice).
    inversions: usize,
    /// The triangles inverted at some t (indices into the mesh's list, ascending).
    folded: Vec<usize>,
    /// Per vertex, the farthest it strays from the straight line between its two ends
    /// (template-box units, 1024 per em).
    detours: Vec<f64>,
    /// The largest of `detours`.
    pub(super) detour: f64,
}

impl PathCheck {
    pub(super) fn clean(&self) -> bool {
        self.folds_at.is_none() && self.detour <= MAX_DETOUR
    }

    pub(super) fn swing(&self, what: &str) -> String {
        format!(
            "its {what} interpolation swings a point {:.0} units off its path (more than {MAX_DETOUR:.0}): the two glyphs' {what}s do not correspond",
            self.detour
        )
    }
}

/// Checks the mesh's interpolation at every t of [`FOLD_CHECK`] for inverted triangles and
/// for the farthest detour of a vertex from its straight path.
pub(super) fn check_path(mesh: &Mesh, arap: &Interpolator) -> PathCheck {
    let mut check = PathCheck {
        folds_at: None,
        inversions: 0,
        folded: Vec::new(),
        detour: 0.0,
        detours: vec![0.0; mesh.source.len()],
    };
    for (&t, pts) in FOLD_CHECK.iter().zip(arap.at_each(&FOLD_CHECK)) {
        let bad = inverted(&mesh.source, &pts, &mesh.tris);
        if check.folds_at.is_none() && !bad.is_empty() {
            check.folds_at = Some(t);
        }
        check.inversions += bad.len();
        check.folded.extend(bad);
        for (((p, a), b), d) in pts
            .iter()
            .zip(&mesh.source)
            .zip(&mesh.target)
            .zip(&mut check.detours)
        {
            *d = d.max((*p - a.lerp(*b, t)).hypot());
        }
    }
    check.folded.sort_unstable();
    check.folded.dedup();
    check.detour = check.detours.iter().copied().fold(0.0, f64::max);
    check
}

/// Rings (`what`: strokes or contours) that fold over get another triangulation where one
/// helps ([`unfold`]); the glyph's warnings say so. A mesh that swings is left to the caller.
pub(super) fn mend_folds(
    mesh: &mut Mesh,
    arap: &mut Interpolator,
    check: &mut PathCheck,
    what: &str,
    warnings: &mut Vec<String>,
) {
    if check.folds_at.is_none() || check.detour > MAX_DETOUR {
        return;
    }
    if let Some((m, a, c)) = unfold(mesh, check) {
        warnings.push(if c.folds_at.is_some() {
            format!("{what} retriangulated to fold over less")
        } else {
            format!("{what} retriangulated to avoid a fold-over")
        });
        (*mesh, *arap, *check) = (m, a, c);
    }
    if check.folds_at.is_some() {
        if let Some((a, c)) = stiffen(mesh, check) {
            warnings.push(if c.folds_at.is_some() {
                format!("{what}: folding triangles weighted to fold over less")
            } else {
                format!("{what}: folding triangles weighted to avoid a fold-over")
            });
            (*arap, *check) = (a, c);
        }
    }
}

/// How much heavier a triangle that inverts mid-way is made in each round of [`stiffen`], and
/// how many rounds are tried. Measured on the 89 glyphs of SungtiL → FandolHei that fold
/// without it: ×10 in 4 rounds leaves 61 folding, ×3 in 6 rounds 55, ×2 in 12 rounds 54,
/// ×1.5 in 20 rounds 52. A gentle rise is better: two neighbours made rigid at once fight over
/// their shared edge, and one of them gives way by inverting.
const STIFFEN_FACTOR: f64 = 2.0;
const STIFFEN_ROUNDS: usize = 12;

/// The interpolation solved again with the triangles that invert weighted more heavily
/// ([`Interpolator::weighted`]), round after round, each round weighting those that still
/// invert; the round with the fewest inversions over [`FOLD_CHECK`] is kept if it has fewer
/// than `check` and no path swings. A triangle's ideal path never inverts, so a heavy enough
/// triangle stays upright, and the distortion goes to its neighbours, which are larger.
fn stiffen(mesh: &Mesh, check: &PathCheck) -> Option<(Interpolator, PathCheck)> {
    let mut weights = vec![1.0; mesh.tris.len()];
    let mut folded = check.folded.clone();
    let mut fewest = check.inversions;
    let mut best = None;
    for _ in 0..STIFFEN_ROUNDS {
        for &i in &folded {
            weights[i] *= STIFFEN_FACTOR;
        }
        let Ok(a) = Interpolator::weighted(&mesh.source, &mesh.target, &mesh.tris, &weights) else {
            break;
        };
        let c = check_path(mesh, &a);
        if c.detour > MAX_DETOUR {
            break;
        }
        let done = c.folds_at.is_none();
        folded.clone_from(&c.folded);
        if c.inversions < fewest {
            fewest = c.inversions;
            best = Some((a, c));
        }
        if done {
            break;
        }
    }
    best
}

/// Gives the rings (strokes or contours) that fold over between the ends another triangulation
/// valid in both shapes, one ring at a time, keeping a change only when it lowers the number of
/// inverted triangles over [`FOLD_CHECK`] without making any path swing. The triangulation
/// decides the as-rigid-as-possible path (eqs. 1–6 fit each triangle's own rotation), so the
/// same two shapes can fold over with one and not with another. Returns the mended mesh with
/// its interpolator and check, or `None` if no change helped.
fn unfold(mesh: &Mesh, check: &PathCheck) -> Option<(Mesh, Interpolator, PathCheck)> {
    let ring_of = |v: u32| mesh.rings.partition_point(|&s| s <= v as usize) - 1;
    let mut folding: Vec<usize> = check
        .folded
        .iter()
        .filter_map(|&i| {
            let r = ring_of(mesh.tris[i][0]);
            mesh.tris[i].iter().all(|&v| ring_of(v) == r).then_some(r)
        })
        .collect();
    folding.sort_unstable();
    folding.dedup();
    let mut best: Option<(Mesh, Interpolator, PathCheck)> = None;
    let mut worst = check.inversions;
    for r in folding {
        let base = best.as_ref().map_or(mesh, |b| &b.0);
        let (lo, hi) = (base.rings[r], base.rings[r + 1]);
        let inside = |t: &[u32; 3]| t.iter().all(|&v| (lo..hi).contains(&(v as usize)));
        let current: Vec<[u32; 3]> = base.tris.iter().copied().filter(|t| inside(t)).collect();
        let mut chosen = None;
        for local in compatible_triangulations(&base.source[lo..hi], &base.target[lo..hi]) {
            let tris: Vec<[u32; 3]> = local.iter().map(|t| t.map(|v| v + lo as u32)).collect();
            if tris == current {
                continue;
            }
            let mut trial = base.clone();
            trial.tris.retain(|t| !inside(t));
            trial.tris.extend(tris);
            let Ok(a) = Interpolator::new(&trial.source, &trial.target, &trial.tris) else {
                continue;
            };
            let c = check_path(&trial, &a);
            if c.inversions < worst && c.detour <= MAX_DETOUR {
                worst = c.inversions;
                chosen = Some((trial, a, c));
            }
        }
        if let Some(c) = chosen {
            best = Some(c);
        }
    }
    best
}

/// Takes the rings (strokes or contours) whose as-rigid-as-possible path swings more than
/// [`MAX_DETOUR`] out of the interpolation: their triangles are left out, so their vertices
/// move on straight lines (as [`Interpolator`] moves vertices in no triangle), and the rest
/// is solved again, up to three rounds. Returns the mesh, its interpolator and check, and how
/// many rings move straight; `None` if a ring still swings or nothing could be solved.
/// `solved`, when given, is `mesh` already solved and checked (the first round's).
pub(super) fn straighten(
    mut mesh: Mesh,
    mut solved: Option<(Interpolator, PathCheck)>,
) -> Option<(Mesh, Interpolator, PathCheck, usize)> {
    let rings = mesh.rings.len().saturating_sub(1);
    let ring_of = |v: u32, rings: &[usize]| rings.partition_point(|&s| s <= v as usize) - 1;
    let mut straight = vec![false; rings];
    for _ in 0..3 {
        let (arap, check) = match solved.take() {
            Some(s) => s,
            None => {
                let arap = Interpolator::new(&mesh.source, &mesh.target, &mesh.tris).ok()?;
                let check = check_path(&mesh, &arap);
                (arap, check)
            }
        };
        if check.detour <= MAX_DETOUR {
            let k = straight.iter().filter(|&&s| s).count();
            return Some((mesh, arap, check, k));
        }
        let mut more = false;
        for r in 0..rings {
            let worst = check.detours[mesh.rings[r]..mesh.rings[r + 1]]
                .iter()
                .copied()
                .fold(0.0, f64::max);
            if worst > MAX_DETOUR && !straight[r] {
                straight[r] = true;
                more = true;
            }
        }
        if !more {
            return None;
        }
        let rings_at = mesh.rings.clone();
        mesh.tris
            .retain(|t| t.iter().all(|&v| !straight[ring_of(v, &rings_at)]));
    }
    None
}
