//! Coherent Point Drift (Myronenko & Song, "Point Set Registration: Coherent Point Drift",
//! IEEE TPAMI 2010), affine and non-rigid, for small 2-D point sets.
//!
//! The moving set Y (M points, the template) is fitted to the fixed set X (N points, the glyph)
//! as the centroids of a Gaussian mixture with a uniform outlier component of weight `w`.
//! E-step (paper eq. 7): `P[m,n] = exp(−‖x_n − T(y_m)‖²/2σ²) / (Σ_k exp(−‖x_n − T(y_k)‖²/2σ²) + c)`,
//! c = 2πσ² · w/(1−w) · M/N. M-steps: affine (Fig. 3: B = (X̂ᵀPᵀŶ)(Ŷᵀd(P1)Ŷ)⁻¹, t = μx − Bμy),
//! non-rigid (Fig. 4: (G + λσ²d(P1)⁻¹)W = d(P1)⁻¹PX − Y, T = Y + GW, with the Gaussian kernel
//! `G[i,j] = exp(−‖y_i − y_j‖²/2β²)`).
//!
//! Both sets are normalised together (zero mean, unit variance of X), so β and λ mean the same
//! for any font size; results are mapped back. Three speed-ups keep a glyph to milliseconds:
//! the E-step works in single precision (its Gaussians are weights, and its loops run twice
//! as wide); responsibilities below exp(−15) are not computed (most pairs, once σ shrinks);
//! and the non-rigid solve uses a low-rank kernel (the paper's §5 low-rank approximation, here
//! a pivoted Cholesky factor G ≈ LLᵀ rather than the leading eigenvectors, which cost O(M³) to
//! find) with the Woodbury identity, so each iteration costs O(M·k²) rather than O(M³). The
//! field returned is that low-rank kernel's own (the Nyström extension: a sum of the k pivots'
//! Gaussians), so no M×M system is solved at all, and carrying a point costs k Gaussians, not M.

use kurbo::{Point, Vec2};
use nalgebra::{DMatrix, Matrix2};

/// Registration parameters (the Matlab defaults are β = 2, λ = 3, w = 0.1, tol = 1e-5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CpdParams {
    /// Outlier weight in [0, 1).
    pub w: f64,
    /// Kernel width (non-rigid), in normalised units.
    pub beta: f64,
    /// Regularisation weight (non-rigid): larger is smoother.
    pub lambda: f64,
    pub max_iterations: usize,
    /// Stop when the relative change of the objective falls below this.
    pub tolerance: f64,
    /// Largest rank of the low-rank kernel (non-rigid); at most M.
    pub rank: usize,
    /// Affine only: weight of a ridge that pulls B towards the identity, relative to the spread
    /// of Y (0 is the paper's plain least squares).
    pub ridge: f64,
    /// Initial σ² in normalised units; `None` is the paper's choice, the mean squared distance
    /// of all pairs. When the sets are already roughly aligned (as placement makes them), that
    /// choice makes the first responsibilities almost uniform and an affine fit can collapse;
    /// a σ² of the expected misalignment avoids it.
    pub sigma2: Option<f64>,
}

impl Default for CpdParams {
    fn default() -> Self {
        CpdParams {
            w: 0.1,
            beta: 2.0,
            lambda: 3.0,
            max_iterations: 60,
            tolerance: 1e-5,
            rank: 40,
            sigma2: None,
            ridge: 0.0,
        }
    }
}

/// What a registration ended with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CpdStats {
    pub iterations: usize,
    pub converged: bool,
    /// Final σ², in squared input units.
    pub sigma2: f64,
}

/// An affine map found by [`affine`]: x ≈ B·y + t.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Affine2 {
    pub b: Matrix2<f64>,
    pub t: Vec2,
}

impl Affine2 {
    pub fn apply(&self, p: Point) -> Point {
        let v = self.b * nalgebra::Vector2::new(p.x, p.y);
        Point::new(v.x + self.t.x, v.y + self.t.y)
    }
}

/// A smooth displacement field found by [`nonrigid`]: T(z) = z + Σ_m g(z, y_m)·W_m (normalised
/// coordinates inside). Defined everywhere, so it can carry any point near Y, not just Y.
#[derive(Debug, Clone, PartialEq)]
pub struct Deformation {
    centre: Vec2,
    scale: f64,
    beta: f64,
    /// Y in normalised coordinates.
    y: Vec<Vec2>,
    w: Vec<Vec2>,
}

impl Deformation {
    /// Moves a point by the field.
    pub fn apply(&self, p: Point) -> Point {
        self.apply_all(&[p])[0]
    }

    /// Moves many points by the field, each as [`Deformation::apply`] would.
    pub fn apply_all(&self, points: &[Point]) -> Vec<Point> {
        carry_all(self, points)
    }

    /// The identity field.
    pub fn identity() -> Self {
        Deformation {
            centre: Vec2::ZERO,
            scale: 1.0,
            beta: 1.0,
            y: Vec::new(),
            w: Vec::new(),
        }
    }
}

/// [`Deformation::apply_all`], with the loop over the points innermost so that it vectorises
/// (the kernel's exponentials are most of a glyph's carrying cost); each point's sum still runs
/// over Y in order, so a point moves the same whatever else is carried with it. Compiled a
/// second time for AVX2 and FMA (the exp's fused multiply-adds, see [`exp_by`]).
#[multiversion::multiversion(targets("x86_64+avx2+fma"))]
fn carry_all(def: &Deformation, points: &[Point]) -> Vec<Point> {
    let k = -0.5 / (def.beta * def.beta);
    let zx: Vec<f64> = points
        .iter()
        .map(|p| (p.x - def.centre.x) / def.scale)
        .collect();
    let zy: Vec<f64> = points
        .iter()
        .map(|p| (p.y - def.centre.y) / def.scale)
        .collect();
    let mut dx = vec![0.0; points.len()];
    let mut dy = vec![0.0; points.len()];
    for (y, w) in def.y.iter().zip(&def.w) {
        for (((px, py), ax), ay) in zx.iter().zip(&zy).zip(&mut dx).zip(&mut dy) {
            let (ex, ey) = (px - y.x, py - y.y);
            let g = fine_exp((k * (ex * ex + ey * ey)).max(-700.0));
            *ax += w.x * g;
            *ay += w.y * g;
        }
    }
    (0..points.len())
        .map(|i| {
            Point::new(
                (zx[i] + dx[i]) * def.scale + def.centre.x,
                (zy[i] + dy[i]) * def.scale + def.centre.y,
            )
        })
        .collect()
}

/// Both sets in X's normalised frame (zero mean, unit variance of X), with the centre and scale.
fn normalise(x: &[Point], y: &[Point]) -> (Vec2, f64, Vec<Vec2>, Vec<Vec2>) {
    let n = x.len().max(1) as f64;
    let c = x.iter().fold(Vec2::ZERO, |a, p| a + p.to_vec2()) / n;
    let var = x.iter().map(|p| (p.to_vec2() - c).hypot2()).sum::<f64>() / n;
    let s = var.sqrt().max(1e-9);
    let frame = |v: &[Point]| -> Vec<Vec2> { v.iter().map(|p| (p.to_vec2() - c) / s).collect() };
    // X's order means nothing to the registration; sorted by x, the E-step can skip far pairs.
    let mut xs = frame(x);
    xs.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    (c, s, xs, frame(y))
}

impl CpdStats {
    /// No registration was run (too few points).
    fn none() -> CpdStats {
        CpdStats {
            iterations: 0,
            converged: false,
            sigma2: 0.0,
        }
    }
}

/// e^x in single precision for −80 ≤ x ≤ 0, to about 2e-7·(1 + |x|) relative (the rounding
/// of x itself, to single precision, is most of it): 2^i·2^f, i the nearest integer, with the
/// degree-6 Taylor polynomial of 2^f on [−½, ½]. The E-step spends most of its time in exp,
/// and in single precision its loop runs eight lanes wide.
#[inline(always)]
pub fn fast_exp(x: f32) -> f32 {
    const C: [f32; 7] = [
        1.0,
        std::f32::consts::LN_2,
        0.240_226_5,
        0.055_504_11,
        0.009_618_129,
        0.001_333_355_8,
        0.000_154_035_3,
    ];
    exp_by_f32(x, &C)
}

/// e^x for −700 < x ≤ 0 to about 1e-15 relative, as libm's is: the degree-13 Taylor polynomial
/// (lnⁿ2 / n!) in [`exp_by`]'s scheme. Unlike libm's it is inlined, so a loop of it
/// vectorises; the deformation field needs the full precision (its weights come from a
/// triangular solve whose last pivots can be small, so its Gaussians' terms can cancel).
#[inline(always)]
pub fn fine_exp(x: f64) -> f64 {
    const C: [f64; 14] = {
        let mut c = [1.0; 14];
        let mut n = 1;
        while n < 14 {
            c[n] = c[n - 1] * std::f64::consts::LN_2 / n as f64;
            n += 1;
        }
        c
    };
    exp_by(x, &C)
}

/// Defines `$name(x, coefficients)`: 2^i·p(f) in the float type `$f` (integers of its width
/// `$i`, `$u`; exponent bias `$bias`, mantissa bits `$bits`), with t = x·log₂e = i + f, i the
/// nearest integer and p (coefficients lowest first) approximating 2^f on [−½, ½]. Rounding
/// adds and removes 1.5·2^`$bits`, which leaves the integer in the low mantissa bits: no
/// call to libm's round.
///
/// The polynomial is evaluated by Horner's rule in fused multiply-adds: each step waits for the
/// one before, and a fused step takes one instruction and one rounding where a multiply and an
/// add take two of each. The loops that call it are compiled for FMA where the CPU has it;
/// elsewhere `mul_add` is libm's `fma`, slower but correctly rounded too, so the result is the
/// same to the bit on every machine. Against a separate multiply and add, on the first 1500
/// SungtiL hanzi (two builds side by side, one thread each): user time −1.4 to −3.4 %.
macro_rules! exp_by {
    ($name:ident, $f:ty, $i:ty, $u:ty, $bias:expr, $bits:expr) => {
        #[inline(always)]
        fn $name(x: $f, coefficients: &[$f]) -> $f {
            const MAGIC: $f = 1.5 * (1u64 << $bits) as $f;
            let t = x * (std::f64::consts::LOG2_E as $f);
            let r = t + MAGIC;
            let i = r - MAGIC;
            let f = t - i;
            let p = coefficients
                .iter()
                .rev()
                .fold(0.0 as $f, |acc: $f, &c| acc.mul_add(f, c));
            let n = (r.to_bits() as $i).wrapping_sub(MAGIC.to_bits() as $i);
            <$f>::from_bits((n.wrapping_add($bias) as $u) << $bits) * p
        }
    };
}
exp_by!(exp_by, f64, i64, u64, 1023, 52);
exp_by!(exp_by_f32, f32, i32, u32, 127, 23);

/// What the M-steps need of the responsibilities P (M×N, row m: the posterior of centroid m
/// for every x_n): P1 (row sums), Pt1 (column sums), the rows of P·X, and the negative
/// log-likelihood. P itself is not kept.
#[derive(Default)]
struct Posterior {
    p1: Vec<f64>,
    pt1: Vec<f64>,
    /// Row m of P·X: Σ_n P[m,n]·x_n.
    px: Vec<Vec2>,
    np: f64,
    objective: f64,
}

/// The EM loop both registrations share. Each iteration runs the E-step on the moved points,
/// then `m_step`, which updates the registration's own transform from the posterior and the
/// current σ² and returns the new σ² and the newly moved points (`None` stops: a singular
/// system). Convergence is judged on the negative log-likelihood of the E-step,
/// −Σₙ ln(Σₘ exp(·) + c) + N_P·ln σ², all at the σ² the E-step used.
fn em(
    xs: &[Vec2],
    ty: Vec<Vec2>,
    params: &CpdParams,
    scale: f64,
    m_step: impl FnMut(&Posterior, f64) -> Option<(f64, Vec<Vec2>)>,
) -> CpdStats {
    let sigma2 = params.sigma2.unwrap_or_else(|| initial_sigma2(xs, &ty));
    // The thread's buffers, taken for the registration and put back after it (one that
    // panics leaves fresh ones behind).
    let mut work = E_STEP_WORK.take();
    work.reset(xs, ty.len());
    let stats = em_with(xs, ty, sigma2, params, scale, &mut work, m_step);
    E_STEP_WORK.set(work);
    stats
}

thread_local! {
    /// Each thread's [`EStepWork`]: a glyph runs several registrations of about 30
    /// iterations each, and the Gaussians' rows alone take a few hundred kilobytes.
    static E_STEP_WORK: std::cell::Cell<EStepWork> = std::cell::Cell::new(EStepWork::default());
}

/// [`em`] on the buffers `work`, filled for `xs`.
fn em_with(
    xs: &[Vec2],
    mut ty: Vec<Vec2>,
    mut sigma2: f64,
    params: &CpdParams,
    scale: f64,
    work: &mut EStepWork,
    mut m_step: impl FnMut(&Posterior, f64) -> Option<(f64, Vec<Vec2>)>,
) -> CpdStats {
    let mut prev = f64::INFINITY;
    let mut stats = CpdStats {
        iterations: 0,
        converged: false,
        sigma2: sigma2 * scale * scale,
    };
    for it in 0..params.max_iterations {
        e_step(xs, &ty, sigma2, params.w, work);
        let post = &work.post;
        stats.iterations = it + 1;
        if post.np < 1e-9 {
            break;
        }
        let objective = post.objective + post.np * sigma2.ln();
        let Some((next, moved)) = m_step(post, sigma2) else {
            break;
        };
        sigma2 = next;
        ty = moved;
        stats.sigma2 = sigma2 * scale * scale;
        if (prev - objective).abs() / objective.abs().max(1e-12) < params.tolerance {
            stats.converged = true;
            break;
        }
        prev = objective;
    }
    stats
}

/// The E-step's buffers, made once per registration and reused by every iteration: X's
/// coordinates apart and in single precision (so that the Gaussians' loop vectorises eight
/// lanes wide), and the rows of unnormalised Gaussians — row m covers columns `start[m]..` of
/// X, its values at `g[offset[m]..offset[m + 1]]`.
#[derive(Default)]
struct EStepWork {
    xx: Vec<f32>,
    xy: Vec<f32>,
    start: Vec<usize>,
    offset: Vec<usize>,
    g: Vec<f32>,
    denom: Vec<f32>,
    /// 1 / `denom`.
    inv: Vec<f32>,
    /// The column sums of P as they grow, row by row.
    pt1: Vec<f32>,
    /// The last E-step's result.
    post: Posterior,
}

impl EStepWork {
    /// Readies the buffers for a registration of `m` centroids to the points `x`.
    fn reset(&mut self, x: &[Vec2], m: usize) {
        self.xx.clear();
        self.xx.extend(x.iter().map(|v| v.x as f32));
        self.xy.clear();
        self.xy.extend(x.iter().map(|v| v.y as f32));
        self.g.clear();
        self.g.reserve(m * x.len());
    }
}

/// Lanes of the E-step's row sums: each row is summed in this many interleaved partial sums,
/// which vectorise, then the partial sums in order.
const LANES: usize = 8;

/// The E-step (paper eq. 7). `x` must be sorted by its x coordinate ([`normalise`] does it):
/// a centroid's Gaussian is then evaluated only over the run of X within the cutoff in x,
/// found by binary search, which once σ has shrunk is a small part of X.
///
/// The Gaussians and the posteriors are taken in single precision: they are weights, which
/// need no more than six digits, and their loops then run twice as wide. Row sums are made in
/// [`LANES`] partial sums and totalled in double precision, so that a long row loses no more
/// than a short one.
///
/// Compiled a second time for AVX2 and FMA, chosen at run time where the CPU has them: the
/// Gaussians' loop then runs eight lanes wide instead of four. The arithmetic is the same in
/// both (the exp's fused multiply-adds are libm's `fma` in the other, see [`exp_by`]; sums in
/// the same order), so the result is too.
#[multiversion::multiversion(targets("x86_64+avx2+fma"))]
fn e_step(x: &[Vec2], ty: &[Vec2], sigma2: f64, w: f64, work: &mut EStepWork) {
    let (n, m) = (x.len(), ty.len());
    debug_assert!(x.windows(2).all(|p| p[0].x <= p[1].x));
    let c = (2.0 * std::f64::consts::PI * sigma2 * w / (1.0 - w) * m as f64 / n as f64) as f32;
    let k = (-0.5 / sigma2) as f32;
    let cutoff = (30.0 * sigma2) as f32; // below exp(−15)
    let reach = cutoff.sqrt();
    let EStepWork {
        xx,
        xy,
        start,
        offset,
        g,
        denom,
        inv,
        pt1,
        post,
    } = work;
    start.clear();
    offset.clear();
    offset.push(0);
    g.clear();
    denom.clear();
    denom.resize(n, c);
    for ym in ty {
        let (yx, yy) = (ym.x as f32, ym.y as f32);
        let lo = xx.partition_point(|&v| v < yx - reach);
        let hi = xx.partition_point(|&v| v <= yx + reach);
        // The run widened to whole groups of LANES columns (where X has them), so that no
        // loop over it has a remainder: the columns added lie beyond the cutoff, and give 0.
        let len = (hi - lo).next_multiple_of(LANES).min(n);
        let lo = lo.min(n - len);
        let hi = lo + len;
        start.push(lo);
        let off = g.len();
        g.resize(off + hi - lo, 0.0);
        for (((v, d), &px), &py) in g[off..]
            .iter_mut()
            .zip(&mut denom[lo..hi])
            .zip(&xx[lo..hi])
            .zip(&xy[lo..hi])
        {
            let (dx, dy) = (px - yx, py - yy);
            let d2 = dx * dx + dy * dy;
            let e = fast_exp((k * d2).max(-80.0));
            *v = if d2 < cutoff { e } else { 0.0 };
            *d += *v;
        }
        offset.push(g.len());
    }
    inv.clear();
    inv.extend(denom.iter().map(|d| 1.0 / d));
    pt1.clear();
    pt1.resize(n, 0.0);
    let Posterior { p1, px, .. } = post;
    p1.clear();
    px.clear();
    #[cfg(target_arch = "x86_64")]
    let wide = std::arch::is_x86_feature_detected!("avx");
    #[cfg(not(target_arch = "x86_64"))]
    let wide = false;
    for i in 0..m {
        let lo = start[i];
        let row = &g[offset[i]..offset[i + 1]];
        let len = row.len();
        let [s, sx, sy] = row_sums(
            row,
            &inv[lo..lo + len],
            &mut pt1[lo..lo + len],
            &xx[lo..lo + len],
            &xy[lo..lo + len],
            wide,
        );
        p1.push(s);
        px.push(Vec2::new(sx, sy));
    }
    post.pt1.clear();
    post.pt1.extend(pt1.iter().map(|&v| v as f64));
    post.objective = -denom.iter().map(|&d| (d as f64).ln()).sum::<f64>();
    post.np = post.p1.iter().sum::<f64>();
}

/// One row of the E-step's posteriors: with p_j = `row[j]`·`inv[j]` (the row's Gaussians over
/// their columns' totals), adds each p_j to `pt1[j]` and returns Σ p_j, Σ p_j·x_j and Σ p_j·y_j.
/// Each sum is made in [`LANES`] partial sums (column j into lane j mod 8) and the partial
/// sums are then totalled in order, in double precision, with the columns past the last whole
/// group of eight summed apart and added first.
///
/// `wide` (for a CPU with AVX) takes the lanes as one AVX register each: the compiler does
/// not vectorise these sums by itself (they are reductions), and the lanes' arithmetic is the
/// same either way (a product, then a sum, in the same order), so the result is too.
#[inline(always)]
fn row_sums(
    row: &[f32],
    inv: &[f32],
    pt1: &mut [f32],
    x: &[f32],
    y: &[f32],
    wide: bool,
) -> [f64; 3] {
    let whole = row.len() / LANES * LANES;
    let groups = (
        &row[..whole],
        &inv[..whole],
        &mut pt1[..whole],
        &x[..whole],
        &y[..whole],
    );
    #[cfg(target_arch = "x86_64")]
    let lanes = if wide {
        // SAFETY: `wide` holds only where the CPU has AVX, which is all `row_lanes_avx` uses.
        unsafe { row_lanes_avx(groups) }
    } else {
        row_lanes(groups)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let lanes = {
        let _ = wide;
        row_lanes(groups)
    };
    let mut tail = [0.0f32; 3];
    for j in whole..row.len() {
        let p = row[j] * inv[j];
        pt1[j] += p;
        tail[0] += p;
        tail[1] += p * x[j];
        tail[2] += p * y[j];
    }
    std::array::from_fn(|k| {
        lanes[k]
            .iter()
            .fold(tail[k] as f64, |acc, &v| acc + v as f64)
    })
}

/// A row's columns as [`row_sums`] reads them: the Gaussians, 1 / their columns' totals, the
/// column sums of P, and X's coordinates.
type RowColumns<'a> = (&'a [f32], &'a [f32], &'a mut [f32], &'a [f32], &'a [f32]);

/// The columns in groups of [`LANES`], each group as the columns' own slices (a whole number
/// of groups given).
#[inline(always)]
fn lane_groups((row, inv, pt1, x, y): RowColumns) -> impl Iterator<Item = RowColumns> {
    row.chunks_exact(LANES)
        .zip(inv.chunks_exact(LANES))
        .zip(pt1.chunks_exact_mut(LANES))
        .zip(x.chunks_exact(LANES))
        .zip(y.chunks_exact(LANES))
        .map(|((((v, iv), t), x), y)| (v, iv, t, x, y))
}

/// [`row_sums`]'s partial sums over whole groups of [`LANES`] columns, one lane at a time.
#[inline(always)]
fn row_lanes(columns: RowColumns) -> [[f32; LANES]; 3] {
    let mut sums = [[0.0f32; LANES]; 3];
    for (v, iv, t, x, y) in lane_groups(columns) {
        for l in 0..LANES {
            let p = v[l] * iv[l];
            t[l] += p;
            sums[0][l] += p;
            sums[1][l] += p * x[l];
            sums[2][l] += p * y[l];
        }
    }
    sums
}

/// [`row_lanes`] with each group of eight columns in one AVX register.
///
/// # Safety
/// The CPU must have AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn row_lanes_avx(columns: RowColumns) -> [[f32; LANES]; 3] {
    use std::arch::x86_64::*;
    let (mut s, mut sx, mut sy) = (
        _mm256_setzero_ps(),
        _mm256_setzero_ps(),
        _mm256_setzero_ps(),
    );
    for (v, iv, t, x, y) in lane_groups(columns) {
        // SAFETY: every group holds exactly eight values of each column, which the loads and
        // the store read and write (unaligned).
        unsafe {
            let p = _mm256_mul_ps(_mm256_loadu_ps(v.as_ptr()), _mm256_loadu_ps(iv.as_ptr()));
            _mm256_storeu_ps(
                t.as_mut_ptr(),
                _mm256_add_ps(_mm256_loadu_ps(t.as_ptr()), p),
            );
            s = _mm256_add_ps(s, p);
            sx = _mm256_add_ps(sx, _mm256_mul_ps(p, _mm256_loadu_ps(x.as_ptr())));
            sy = _mm256_add_ps(sy, _mm256_mul_ps(p, _mm256_loadu_ps(y.as_ptr())));
        }
    }
    let mut sums = [[0.0f32; LANES]; 3];
    for (out, v) in sums.iter_mut().zip([s, sx, sy]) {
        // SAFETY: each output holds eight values.
        unsafe { _mm256_storeu_ps(out.as_mut_ptr(), v) };
    }
    sums
}

/// Aᵀ·[x y] for an m × k matrix A given as its transpose `at` (k × m, column-major, so that
/// a row of A is contiguous): k × 2, entry j the sum of A[i, j]·x[i] over i in order, as one
/// dot product of a column would give it. Taken a row of A at a time, the k sums grow side by
/// side, which vectorises (compiled a second time for AVX2, with the same arithmetic).
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn tr_mul2(at: &DMatrix<f64>, x: &[f64], y: &[f64]) -> DMatrix<f64> {
    let k = at.nrows();
    let mut out = DMatrix::zeros(k, 2);
    let (sx, sy) = out.as_mut_slice().split_at_mut(k);
    for ((row, u), v) in at.as_slice().chunks_exact(k).zip(x).zip(y) {
        for ((c, a), b) in row.iter().zip(sx.iter_mut()).zip(sy.iter_mut()) {
            *a += c * u;
            *b += c * v;
        }
    }
    out
}

/// [x y] += A·Z for a column-major m × k matrix A and k × 2 matrix Z, a column of A at a time.
/// Compiled a second time for AVX2, as the E-step is, with the same arithmetic: each entry's
/// additions come in the same order, only four lanes wide.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn mul2_add(a: &DMatrix<f64>, z: &DMatrix<f64>, x: &mut [f64], y: &mut [f64]) {
    let m = a.nrows();
    for (j, col) in a.as_slice().chunks_exact(m).enumerate() {
        let (zx, zy) = (z[(j, 0)], z[(j, 1)]);
        for ((c, u), v) in col.iter().zip(x.iter_mut()).zip(y.iter_mut()) {
            *u += c * zx;
            *v += c * zy;
        }
    }
}

/// A low-rank factor L (M×r, r ≤ `rank`) with G ≈ LLᵀ, for a symmetric positive
/// semi-definite G, and the pivots it took: Cholesky with the largest remaining diagonal as
/// pivot, stopped at `rank` columns or once the remaining diagonal sums to less than 1e-10 of
/// G's trace. The Gaussian kernel's spectrum falls off quickly, so a few dozen columns carry it;
/// this costs O(M·r²) where an eigendecomposition costs O(M³). G is read as its diagonal and,
/// through `column(p, out)`, the pivots' columns alone (r of the M).
fn pivoted_cholesky(
    diag: &[f64],
    mut column: impl FnMut(usize, &mut [f64]),
    rank: usize,
) -> (DMatrix<f64>, Vec<usize>) {
    let m = diag.len();
    let mut pivots = Vec::with_capacity(rank.min(m));
    let mut diag = diag.to_vec();
    let stop = 1e-10 * diag.iter().sum::<f64>();
    let mut l = DMatrix::<f64>::zeros(m, rank.min(m));
    let mut r = 0;
    while r < l.ncols() {
        let (p, &dp) = diag
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .expect("m ≥ 1");
        if diag.iter().sum::<f64>() <= stop || dp <= 0.0 {
            break;
        }
        let root = dp.sqrt();
        // Column r: G's column p less the columns so far, each entry's terms subtracted in
        // column order, a whole column at a time (contiguous, so the loop vectorises).
        let (done, rest) = l.as_mut_slice().split_at_mut(r * m);
        let col_r = &mut rest[..m];
        column(p, col_r);
        for col in done.chunks_exact(m) {
            let lp = col[p];
            for (vi, li) in col_r.iter_mut().zip(col) {
                *vi -= li * lp;
            }
        }
        for (vi, d) in col_r.iter_mut().zip(&mut diag) {
            *vi /= root;
            *d -= *vi * *vi;
        }
        diag[p] = 0.0;
        pivots.push(p);
        r += 1;
    }
    (l.columns(0, r.max(1)).into_owned(), pivots)
}

/// [`pivoted_cholesky`] of a matrix held whole.
#[cfg(test)]
fn pivoted_cholesky_of(g: &DMatrix<f64>, rank: usize) -> (DMatrix<f64>, Vec<usize>) {
    let diag: Vec<f64> = (0..g.nrows()).map(|i| g[(i, i)]).collect();
    pivoted_cholesky(
        &diag,
        |p, out| out.copy_from_slice(g.column(p).as_slice()),
        rank,
    )
}

fn initial_sigma2(x: &[Vec2], y: &[Vec2]) -> f64 {
    let mut s = 0.0;
    for a in x {
        for b in y {
            s += (*a - *b).hypot2();
        }
    }
    (s / (2.0 * x.len() as f64 * y.len() as f64)).max(1e-8)
}

/// The least posterior mass (points' worth of matches, N_P) an affine M-step is made from.
const MIN_AFFINE_MASS: f64 = 3.0;

/// Affine registration: the B, t that best map `y` onto `x`.
pub fn affine(x: &[Point], y: &[Point], params: &CpdParams) -> (Affine2, CpdStats) {
    let identity = Affine2 {
        b: Matrix2::identity(),
        t: Vec2::ZERO,
    };
    if x.len() < 3 || y.len() < 3 {
        return (identity, CpdStats::none());
    }
    let (c, s, xs, ys) = normalise(x, y);
    let mut b = Matrix2::identity();
    let mut t = Vec2::ZERO;
    let stats = em(&xs, ys.clone(), params, s, |post, _| {
        // An affine map is fixed by three points. Where the posteriors have collapsed onto
        // fewer (σ² shrank past the points' spacing, as it did for AR PL KaitiM GB's 宀), B is
        // not determined (it came to 3·10⁸ there, and carried the template out to 10¹¹ units):
        // the last one is kept, and the registration counts as not converged.
        if post.np < MIN_AFFINE_MASS {
            return None;
        }
        // M-step (affine, paper Fig. 3).
        let mu_x = xs
            .iter()
            .zip(&post.pt1)
            .fold(Vec2::ZERO, |a, (v, p)| a + *v * *p)
            / post.np;
        let mu_y = ys
            .iter()
            .zip(&post.p1)
            .fold(Vec2::ZERO, |a, (v, p)| a + *v * *p)
            / post.np;
        let mut a = Matrix2::zeros(); // X̂ᵀPᵀŶ = Σ_m (Σ_n P[m,n] x̂_n) ŷ_mᵀ
        let mut yy = Matrix2::zeros(); // Ŷᵀd(P1)Ŷ
        for (i, y) in ys.iter().enumerate() {
            let yh = *y - mu_y;
            let px = post.px[i] - mu_x * post.p1[i];
            a += Matrix2::new(px.x * yh.x, px.x * yh.y, px.y * yh.x, px.y * yh.y);
            yy += Matrix2::new(yh.x * yh.x, yh.x * yh.y, yh.y * yh.x, yh.y * yh.y) * post.p1[i];
        }
        // A ridge towards the identity: where Y has (almost) no spread in some direction, as
        // for one straight stroke, B is not determined across it and would squash it flat.
        let ridge = params.ridge * yy.trace() * 0.5;
        let inv = (yy + Matrix2::identity() * ridge).try_inverse()?;
        b = (a + Matrix2::identity() * ridge) * inv;
        t = mu_x - mat_vec(&b, mu_y);
        let xx: f64 = xs
            .iter()
            .zip(&post.pt1)
            .map(|(v, p)| (*v - mu_x).hypot2() * p)
            .sum();
        let tr = (a * b.transpose()).trace();
        let sigma2 = ((xx - tr) / (2.0 * post.np)).abs().max(1e-10);
        Some((sigma2, ys.iter().map(|v| mat_vec(&b, *v) + t).collect()))
    });
    // Back to input units: x = s·(B·(y − c)/s + t) + c = B·y + (s·t + c − B·c).
    let t_out = t * s + c - mat_vec(&b, c);
    (Affine2 { b, t: t_out }, stats)
}

fn mat_vec(b: &Matrix2<f64>, v: Vec2) -> Vec2 {
    Vec2::new(
        b[(0, 0)] * v.x + b[(0, 1)] * v.y,
        b[(1, 0)] * v.x + b[(1, 1)] * v.y,
    )
}

/// Non-rigid registration of `y` onto `x`. Returns the displacement field and the moved `y`.
pub fn nonrigid(
    x: &[Point],
    y: &[Point],
    params: &CpdParams,
) -> (Deformation, Vec<Point>, CpdStats) {
    let m = y.len();
    if x.len() < 3 || m < 3 {
        return (Deformation::identity(), y.to_vec(), CpdStats::none());
    }
    let (c, s, xs, ys) = normalise(x, y);
    let kb = -0.5 / (params.beta * params.beta);
    // Low-rank kernel G ≈ LLᵀ (pivoted Cholesky, rank ≤ k): of G = exp(−‖y_i − y_j‖²/2β²),
    // whose diagonal is 1, only the pivots' columns are made.
    let column = |p: usize, out: &mut [f64]| {
        for (o, y) in out.iter_mut().zip(&ys) {
            *o = (kb * (*y - ys[p]).hypot2()).exp();
        }
    };
    let (l, pivots) = pivoted_cholesky(&vec![1.0; m], column, params.rank.clamp(1, m));
    let k = l.ncols();
    let lt = l.transpose();

    let mut ty = ys.clone();
    // The last M-step's W, from which the field is made below.
    let mut w = (vec![0.0; m], vec![0.0; m]);
    let stats = em(&xs, ys.clone(), params, s, |post, sigma2| {
        // M-step (non-rigid, paper Fig. 4): (G + s·D⁻¹)W = R with D = d(P1), s = λσ²,
        // R = d(P1)⁻¹PX − Y. Multiplied through by D, (D·G + s)W = PX − D·Y; with G ≈ LLᵀ and
        // Woodbury, W = (1/s)[R' − D·L(s + LᵀD L)⁻¹LᵀR'], R' = PX − D·Y.
        let sl = params.lambda * sigma2;
        let pxs = &post.px;
        let (rx, ry): (Vec<f64>, Vec<f64>) = (0..m)
            .map(|i| {
                let d = pxs[i] - ys[i] * post.p1[i];
                (d.x, d.y)
            })
            .unzip();
        let dl = DMatrix::from_fn(m, k, |i, j| l[(i, j)] * post.p1[i]);
        let mut inner = &lt * &dl;
        for j in 0..k {
            inner[(j, j)] += sl;
        }
        // The products with two columns, by hand on the column-major factors: nalgebra's
        // general product is made for larger ones.
        let z = inner.cholesky()?.solve(&tr_mul2(&lt, &rx, &ry));
        let (mut wx, mut wy) = (rx, ry);
        mul2_add(&dl, &(-z), &mut wx, &mut wy);
        for v in wx.iter_mut().chain(wy.iter_mut()) {
            *v /= sl;
        }
        // T = Y + G·W with the low-rank G: G·W = L·(LᵀW).
        let (mut gx, mut gy) = (vec![0.0; m], vec![0.0; m]);
        mul2_add(&l, &tr_mul2(&lt, &wx, &wy), &mut gx, &mut gy);
        w = (wx, wy);
        let moved: Vec<Vec2> = (0..m).map(|i| ys[i] + Vec2::new(gx[i], gy[i])).collect();
        // σ² update (Fig. 4).
        let xx: f64 = xs.iter().zip(&post.pt1).map(|(v, p)| v.hypot2() * p).sum();
        let pxt: f64 = (0..m).map(|i| pxs[i].dot(moved[i])).sum();
        let tt: f64 = (0..m).map(|i| post.p1[i] * moved[i].hypot2()).sum();
        ty.clone_from(&moved);
        Some((
            ((xx - 2.0 * pxt + tt) / (2.0 * post.np)).abs().max(1e-10),
            moved,
        ))
    });
    // The field the iterations fitted, T = Y + L·(LᵀW), carried everywhere: L's columns are
    // G's pivot columns G(·, Y_p) times L_p⁻ᵀ (L_p: L's pivot rows, lower triangular), so
    // L·(LᵀW) = G(·, Y_p)·A with L_pᵀ·A = LᵀW, a field of the pivots' Gaussians alone (the
    // Nyström extension of the low-rank kernel). It moves Y onto T as the iterations did.
    //
    // Against the exact kernel's field (G·W' = T − Y solved with a ridge of 1e-8, M Gaussians
    // to carry a point): instructions decomposing the first 150 hanzi −3.9 % (WenQuanYi) and
    // −3.5 % (SungtiL), callgrind; reconstruction IoU of all GB2312 hanzi the same to four
    // places but p5 WenQuanYi 0.9574 → 0.9575, FandolHei 0.9589 → 0.9590 and the SungtiL mean
    // 0.9784 → 0.9783; KaitiM's strokes against the template the same (0.9819).
    let lw = tr_mul2(&lt, &w.0, &w.1);
    let mut a = vec![Vec2::ZERO; pivots.len()];
    for r in (0..pivots.len()).rev() {
        let mut v = Vec2::new(lw[(r, 0)], lw[(r, 1)]);
        for (c, ac) in a.iter().enumerate().skip(r + 1) {
            v -= *ac * l[(pivots[c], r)];
        }
        a[r] = v / l[(pivots[r], r)];
    }
    let moved: Vec<Point> = ty.iter().map(|v| (*v * s + c).to_point()).collect();
    let def = Deformation {
        centre: c,
        scale: s,
        beta: params.beta,
        y: pivots.iter().map(|&p| ys[p]).collect(),
        w: a,
    };
    (def, moved, stats)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic, non-repetitive cloud of n² points in about [0, 320]² (a regular grid
    /// would nearly match itself shifted by a cell).
    fn grid(n: usize) -> Vec<Point> {
        (0..(n * n) as u64)
            .map(|k| {
                let h = (k.wrapping_mul(2654435761).wrapping_add(12345) >> 7) % 10007;
                let g = (k.wrapping_mul(40503).wrapping_add(977) >> 3) % 10009;
                Point::new(h as f64 * 0.032, g as f64 * 0.032)
            })
            .collect()
    }

    #[test]
    fn fast_exp_is_accurate() {
        for k in 0..2000 {
            let x = -(k as f64) * 0.0173;
            let (a, b) = (fast_exp(x as f32) as f64, x.exp());
            // Single precision: x's own rounding makes e^x uncertain by about 6e-8·|x|.
            let tolerance = 2e-7 * (1.0 - x);
            assert!(((a - b) / b).abs() < tolerance, "exp({x}): {a} vs {b}");
            let a = fine_exp(x);
            assert!(((a - b) / b).abs() < 1e-13, "fine exp({x}): {a} vs {b}");
        }
    }

    /// The E-step's banded, single-precision posteriors against the dense formula of eq. 7 in
    /// double precision (with the same cutoff): row sums, column sums, P·X and the objective,
    /// at a σ² wide enough for every pair to count and at one narrow enough that most are cut
    /// off.
    #[test]
    fn e_step_matches_the_dense_posterior() {
        let (_, _, xs, ys) = normalise(&grid(9), &grid(7));
        let ys: Vec<Vec2> = ys
            .iter()
            .map(|v| *v * 0.9 + Vec2::new(0.05, -0.03))
            .collect();
        let w = 0.1;
        for sigma2 in [0.5, 0.004] {
            let mut work = EStepWork::default();
            work.reset(&xs, ys.len());
            e_step(&xs, &ys, sigma2, w, &mut work);
            let (n, m) = (xs.len(), ys.len());
            let c = 2.0 * std::f64::consts::PI * sigma2 * w / (1.0 - w) * m as f64 / n as f64;
            // With the E-step's cutoff: pairs farther than exp(−15) count as none.
            let g = |i: usize, j: usize| {
                let d2 = (xs[j] - ys[i]).hypot2();
                if d2 < 30.0 * sigma2 {
                    (-d2 / (2.0 * sigma2)).exp()
                } else {
                    0.0
                }
            };
            let denom: Vec<f64> = (0..n)
                .map(|j| c + (0..m).map(|i| g(i, j)).sum::<f64>())
                .collect();
            let post = &work.post;
            let close = |a: f64, b: f64| (a - b).abs() <= 2e-5 * b.abs().max(1e-3);
            for i in 0..m {
                let p1: f64 = (0..n).map(|j| g(i, j) / denom[j]).sum();
                let px = (0..n).fold(Vec2::ZERO, |a, j| a + xs[j] * (g(i, j) / denom[j]));
                assert!(
                    close(post.p1[i], p1),
                    "σ² {sigma2}: P1[{i}] {} vs {p1}",
                    post.p1[i]
                );
                assert!(
                    close(post.px[i].x, px.x) && close(post.px[i].y, px.y),
                    "PX[{i}]"
                );
            }
            for j in 0..n {
                let pt1: f64 = (0..m).map(|i| g(i, j) / denom[j]).sum();
                assert!(
                    close(post.pt1[j], pt1),
                    "σ² {sigma2}: Pt1[{j}] {} vs {pt1}",
                    post.pt1[j]
                );
            }
            let objective = -denom.iter().map(|d| d.ln()).sum::<f64>();
            assert!((post.objective - objective).abs() < 1e-4 * objective.abs().max(1.0));
        }
    }

    /// A row's sums come out the same to the bit whether its lanes run in AVX registers or one
    /// at a time, for rows shorter than a group of lanes, of whole groups and with a remainder.
    #[test]
    fn row_sums_do_not_depend_on_the_vector_unit() {
        for len in [0, 3, 8, 16, 21, 77] {
            let row: Vec<f32> = (0..len)
                .map(|j| ((j * 37 % 11) as f32 + 0.5) * 0.013)
                .collect();
            let inv: Vec<f32> = (0..len)
                .map(|j| 1.0 / (1.0 + (j % 5) as f32 * 0.3))
                .collect();
            let x: Vec<f32> = (0..len).map(|j| (j as f32 * 0.7).sin()).collect();
            let y: Vec<f32> = (0..len).map(|j| (j as f32 * 0.3).cos()).collect();
            let mut t1 = vec![0.25f32; len];
            let one_by_one = row_sums(&row, &inv, &mut t1, &x, &y, false);
            let plain: f64 = row.iter().zip(&inv).map(|(v, i)| (v * i) as f64).sum();
            assert!(
                (one_by_one[0] - plain).abs() <= 1e-6 * plain.max(1.0),
                "{len}"
            );
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx") {
                let mut t2 = vec![0.25f32; len];
                let wide = row_sums(&row, &inv, &mut t2, &x, &y, true);
                assert_eq!(
                    one_by_one.map(f64::to_bits),
                    wide.map(f64::to_bits),
                    "{len}"
                );
                assert_eq!(t1, t2, "{len}");
            }
        }
    }

    #[test]
    fn pivoted_cholesky_carries_the_kernel() {
        // A rank-3 matrix is reproduced exactly, with three columns.
        let a = DMatrix::from_fn(12, 3, |i, j| ((i * 7 + j * 3) % 5) as f64 - 1.5);
        let low = &a * a.transpose();
        let (l, pivots) = pivoted_cholesky_of(&low, 10);
        assert_eq!((l.ncols(), pivots.len()), (3, 3));
        assert!((&l * l.transpose() - &low).norm() < 1e-9 * low.norm());
        // A Gaussian kernel on a spread of points: rank 40 leaves a tiny remainder.
        let y: Vec<Point> = grid(10)
            .iter()
            .map(|p| (p.to_vec2() / 160.0).to_point())
            .collect();
        let g = DMatrix::from_fn(100, 100, |i, j| (-0.5 * (y[i] - y[j]).hypot2()).exp());
        let (l, pivots) = pivoted_cholesky_of(&g, 40);
        assert_eq!(l.ncols(), 40);
        let err = (&l * l.transpose() - &g).norm() / g.norm();
        assert!(err < 1e-6, "relative error {err}");
        // The pivot rows are lower triangular and the pivot columns of G are reproduced
        // exactly, G(·, Y_p) = L·L_pᵀ: the Nyström field the non-rigid registration carries.
        for (r, &p) in pivots.iter().enumerate() {
            assert!((r + 1..40).all(|c| l[(p, c)].abs() < 1e-12), "row {r}");
            let col = &l * l.row(p).transpose();
            assert!(
                (col - g.column(p)).norm() < 1e-12 * g.column(p).norm(),
                "column {r}"
            );
        }
    }

    #[test]
    fn recovers_a_known_affine_map() {
        let y = grid(8);
        let truth = Affine2 {
            b: Matrix2::new(1.15, 0.2, -0.1, 0.9),
            t: Vec2::new(30.0, -12.0),
        };
        let x: Vec<Point> = y.iter().map(|p| truth.apply(*p)).collect();
        let (a, stats) = affine(&x, &y, &CpdParams::default());
        assert!(stats.converged, "{stats:?}");
        for p in &y {
            assert!(
                (a.apply(*p) - truth.apply(*p)).hypot() < 0.05,
                "{:?} vs {:?}",
                a,
                truth
            );
        }
    }

    #[test]
    fn recovers_a_smooth_deformation() {
        let y = grid(9);
        let warp = |p: Point| {
            Point::new(
                p.x + 12.0 * (p.y / 90.0).sin(),
                p.y + 10.0 * (p.x / 110.0).cos(),
            )
        };
        let x: Vec<Point> = y.iter().map(|p| warp(*p)).collect();
        let (def, moved, _) = nonrigid(&x, &y, &CpdParams::default());
        let err = moved
            .iter()
            .zip(&x)
            .map(|(a, b)| (*a - *b).hypot())
            .fold(0.0, f64::max);
        assert!(err < 2.0, "max error {err}");
        // The field reproduces the moved points and interpolates between them.
        for (p, q) in y.iter().zip(&moved) {
            assert!((def.apply(*p) - *q).hypot() < 1e-3);
        }
        let mid = Point::new(100.0, 100.0);
        assert!((def.apply(mid) - warp(mid)).hypot() < 3.0);
    }

    /// Matches worth fewer than three points do not determine an affine map: the
    /// registration keeps the one it had (here the identity it starts from) and says it did
    /// not converge. Three points of X, each on a point of Y, at a small σ², give 2.98.
    #[test]
    fn an_affine_map_is_not_made_from_fewer_than_three_points() {
        let y = grid(5);
        let x = vec![y[0], y[7], y[18]];
        let params = CpdParams {
            sigma2: Some(0.001),
            ridge: 0.01,
            ..CpdParams::default()
        };
        let (a, stats) = affine(&x, &y, &params);
        assert!(!stats.converged && stats.iterations == 1, "{stats:?}");
        assert_eq!(a.b, Matrix2::identity());
        assert_eq!(a.t, Vec2::ZERO);
        // With a fourth point there is enough to go on.
        let x = vec![y[0], y[7], y[18], y[24]];
        let (a, _) = affine(&x, &y, &params);
        assert_ne!(a.b, Matrix2::identity());
    }

    #[test]
    fn a_straight_set_is_not_squashed_across() {
        // One straight stroke: the affine is not determined across it (plain least squares
        // squashes or blows it up); the ridge keeps scale 1
        // there, and the points land on the target line (where along it is nearly ambiguous for
        // evenly spaced points, so only the line is checked).
        let y: Vec<Point> = (0..30)
            .map(|k| Point::new(k as f64 * 10.0, 100.0 + 0.01 * k as f64))
            .collect();
        let x: Vec<Point> = y
            .iter()
            .map(|p| Point::new(p.x * 1.1 + 20.0, p.y - 15.0))
            .collect();
        let params = CpdParams {
            ridge: 0.01,
            sigma2: Some(0.09),
            ..CpdParams::default()
        };
        let (a, _) = affine(&x, &y, &params);
        let across = a.b * nalgebra::Vector2::new(0.0, 1.0);
        assert!(
            (across.norm() - 1.0).abs() < 0.05,
            "scale across the stroke {}",
            across.norm()
        );
        for p in &y {
            let q = a.apply(*p);
            assert!(
                (q.y - (p.y - 15.0)).abs() < 1.0,
                "{q:?} is off the target line"
            );
        }
        let plain = CpdParams {
            ridge: 0.0,
            ..params
        };
        let (b, _) = affine(&x, &y, &plain);
        let free = (b.b * nalgebra::Vector2::new(0.0, 1.0)).norm();
        // What it comes to is arbitrary (the rounding of the Gaussians decides it: 0.0007 with
        // the exp's multiply and add apart, 0.5 with them fused); it is far from 1 either way.
        assert!(
            (free - 1.0).abs() > 0.25,
            "without the ridge the scale across is undetermined (got {free})"
        );
    }

    #[test]
    fn tolerates_outliers() {
        let y = grid(8);
        let truth = Affine2 {
            b: Matrix2::new(0.95, -0.1, 0.12, 1.05),
            t: Vec2::new(-20.0, 15.0),
        };
        let mut x: Vec<Point> = y.iter().map(|p| truth.apply(*p)).collect();
        // 20 % clutter scattered over the shape's own area (as skeleton spurs are).
        for k in 0..13u64 {
            let h = k.wrapping_mul(2654435761) % 1000;
            let g = k.wrapping_mul(40503) % 1000;
            x.push(Point::new(-30.0 + 0.33 * h as f64, -30.0 + 0.33 * g as f64));
        }
        let params = CpdParams {
            w: 0.2,
            ..CpdParams::default()
        };
        let (a, _) = affine(&x, &y, &params);
        let err = y
            .iter()
            .map(|p| (a.apply(*p) - truth.apply(*p)).hypot())
            .fold(0.0, f64::max);
        assert!(err < 3.0, "max error {err}");
    }
}
