//! Stability of the regenerative milling equation by first-order
//! semi-discretization (Insperger & Stépán, *Updated semi-discretization
//! method for periodic delay-differential equations with discrete delay*,
//! IJNME 61, 2004).
//!
//! # The equation
//!
//! Linearised about the chatter-free (τ-periodic) motion, the vibration `x` of
//! the mode obeys (see [`engagement`](super::engagement) for `w`)
//!
//! ```text
//! m ẍ + 2ζω_n m ẋ + m ω_n² x = −b w(t) (x(t) − x(t − τ)),     w(t + τ) = w(t),
//! ```
//!
//! a linear delay equation with a time-periodic coefficient and a delay equal
//! to its period.
//!
//! With process damping (`cut.process_damping_n_per_m = C > 0`) each cutting
//! tooth adds `−(C b/V_c) sin²φ_j ẋ`
//! ([`process_damping_force`](crate::cutting::force::process_damping_force)
//! along the chip normal, projected on x): the damping `2ζω_n m` becomes
//! `2ζω_n m + b d(t)`, `d(t) = (C/V_c) Σ_j g(φ_j) sin²φ_j`, replaced on each
//! interval by its exact mean like `w` (`V_c = π D n / 60`: it depends on the
//! speed as well as on the depth). With `y = (x, ẋ)`:
//!
//! ```text
//! ẏ = A(t) y(t) + B(t) y(t − τ),   A = [0 1; −ω_n² − b w/m  −2ζω_n],   B = [0 0; b w/m  0].
//! ```
//!
//! # Semi-discretization
//!
//! The tooth period is cut into intervals `[t_i, t_{i+1})` — one interval for
//! every stretch where no tooth cuts (there the motion is free and solved
//! exactly), and `steps` intervals spread over the stretches where teeth cut,
//! split at every entry and exit so that `w` is smooth inside each interval.
//! The grid repeats every period, so `t − τ` in interval `i` lies in the same
//! interval one period earlier. On interval `i`:
//!
//! * `w(t)` is replaced by its exact mean `w_i` (so `A`, `B` are constant), and
//! * the delayed position by the straight line through the grid values
//!   (first order): `x(t − τ) ≈ (1 − s/h_i) x_{i−n} + (s/h_i) x_{i−n+1}`,
//!   `s = t − t_i`, `n` = number of intervals per period.
//!
//! The interval's ODE is then solved exactly (variation of constants):
//!
//! ```text
//! y_{i+1} = Φ_i y_i + (b w_i/m) [(γ0 − γ1) x_{i−n} + γ1 x_{i−n+1}],
//! Φ_i = e^{A_i h_i},  γ0 = ∫_0^h e^{A_i(h−s)} e₂ ds,  γ1 = (1/h) ∫_0^h e^{A_i(h−s)} e₂ s ds,
//! ```
//!
//! all three read off one 4×4 matrix exponential
//! ([`oscillator_maps`](crate::cutting::mode::oscillator_maps), the tool mode's).
//!
//! With the state `z_i = (x_i, ẋ_i, x_{i−1}, …, x_{i−n})` (dimension `n + 2`)
//! each interval is a linear map `z_{i+1} = G_i z_i`, and the product over a
//! period, `Ψ = G_{n−1} ⋯ G_0`, approximates the monodromy operator. By Floquet
//! theory the cut is asymptotically stable iff every eigenvalue (characteristic
//! multiplier) of `Ψ` lies inside the unit circle; the approximation converges
//! to the exact boundary as `steps → ∞` (second order in `1/steps`).
//!
//! # Critical depth
//!
//! `ρ(b)` = spectral radius of `Ψ(b)`; `ρ(0) = e^{−ζω_n τ} < 1`. The critical
//! depth is the smallest `b` with `ρ(b) = 1`: scan `b` upward (steps of an
//! eighth of the natural depth scale `b_ref`, later 5 % of `b`) until the first
//! depth with `ρ > 1`, then shrink the bracket (Illinois regula falsi, relative width `rel_tol`). The multiplier that leaves the
//! unit circle tells the kind of loss of stability: complex pair → secondary
//! Hopf (quasi-periodic chatter), real −1 → flip (period doubling), real +1 →
//! fold.

use nalgebra::{Complex, DMatrix};
use std::f64::consts::PI;

use super::engagement::{magnitude_scale, mean_damping_matrix, mean_factor, segments};
use super::params::{check_depth, check_rpm, invalid, ChatterError, CutParams, ModalParams};
use crate::cutting::mode::oscillator_maps;

/// Most intervals a period grid may have: below the speed that needs more, the
/// critical-depth search is refused (an error naming `rpm`) rather than slow.
pub const MAX_INTERVALS: usize = 4000;

/// Largest Krylov space of [`arnoldi_dominant`] (vectors).
pub const KRYLOV_MAX: usize = 480;

/// How far the dominant Ritz value's modulus may move between two sizes of the
/// Krylov space once its residual has converged ([`arnoldi_dominant`]): 1e-7.
///
/// The depth search compares `|μ|` with 1, and near the boundary `|μ|` grows with
/// the depth at a slope of order one per relative depth (from `e^{−ζω_n τ}` at zero
/// depth to 1 at the critical one), so a modulus good to 1e-7 places the critical
/// depth to about 1e-7 of itself, below every `rel_tol` the tool asks (1e-6 by
/// default). A well-conditioned multiplier with a residual of `1e-10 |θ|` is good to
/// about that and settles far below 1e-7; a nearly defective one (two real
/// multipliers meeting) jitters by ≈ 1e-8 from rounding alone and settles only here.
pub const MODULUS_SETTLED: f64 = 1e-7;

/// Default resolution: sub-intervals over the cutting part of a tooth period,
/// and at the same time per vibration period of the mode (see [`PeriodGrid::new`]).
pub const DEFAULT_STEPS: usize = 40;

/// The periodic grid of one tooth period: interval lengths and mean factors.
#[derive(Debug, Clone)]
pub struct PeriodGrid {
    /// Interval lengths `h_i`, s (sum = tooth period).
    pub dt: Vec<f64>,
    /// Mean directional factor `w_i` on each interval, N/m² (0 where no tooth cuts).
    pub w: Vec<f64>,
    /// Tooth-period angle `ψ_i` at the start of each interval, rad.
    pub start: Vec<f64>,
    /// Spindle speed, rad/s (interval `i` spans `[ψ_i, ψ_i + Ω h_i]`).
    pub omega: f64,
    /// Process damping's `C / V_c` at this speed, N·s/m² (0: none).
    pub pd_gain: f64,
    /// Process damping per unit depth on each interval (X mode):
    /// `(C/V_c)` × the mean of `Σ_j g_j sin²φ_j`, N·s/m².
    pub damp: Vec<f64>,
}

impl PeriodGrid {
    /// Grid for `cut` at `rpm`. The cutting stretches of the period get
    /// `max(steps, ⌈steps · f_n · t_cut⌉)` intervals in all (`t_cut`: time in
    /// the cut per tooth period) — at least `steps` per tooth period *and* per
    /// vibration period of the mode, so that the linear interpolation of the
    /// delayed motion stays equally accurate at low speeds, where many
    /// vibration cycles fit in one tooth period. Stretches without cutting are
    /// one interval each (solved exactly).
    ///
    /// More than [`MAX_INTERVALS`] intervals (very low speeds: many vibration
    /// periods per tooth period) is an error naming `rpm`.
    pub fn new(
        modal: &ModalParams,
        cut: &CutParams,
        rpm: f64,
        steps: usize,
    ) -> Result<Self, ChatterError> {
        let omega = 2.0 * PI * rpm / 60.0; // spindle speed, rad/s
        let segs = segments(cut);
        let engaged_len: f64 = segs
            .iter()
            .filter(|s| s.engaged)
            .map(|s| s.end - s.start)
            .sum();
        let t_cut = engaged_len / omega;
        let total = (steps as f64).max((steps as f64 * modal.natural_freq_hz * t_cut).ceil());
        if total > MAX_INTERVALS as f64 {
            // total ∝ 1/rpm: the lowest speed that fits the limit.
            let rpm_min = rpm * total / MAX_INTERVALS as f64;
            return Err(invalid(
                "rpm",
                format!(
                    "{rpm} rpm is below the lowest speed the semi-discretization resolves for this \
                     mode and cut with steps = {steps} ({rpm_min:.0} rpm: more than {MAX_INTERVALS} \
                     intervals per tooth period)"
                ),
            ));
        }
        let mut dt = Vec::with_capacity(total as usize + 4);
        let mut w = Vec::with_capacity(total as usize + 4);
        let mut start = Vec::with_capacity(total as usize + 4);
        let pd_gain = cut.process_damping_gain(rpm);
        for s in &segs {
            let len = s.end - s.start;
            if !s.engaged {
                dt.push(len / omega);
                w.push(0.0);
                start.push(s.start);
                continue;
            }
            let k = ((total * len / engaged_len).round() as usize).max(1);
            let h = len / k as f64;
            for i in 0..k {
                let a = s.start + i as f64 * h;
                let b = if i + 1 == k { s.end } else { a + h };
                dt.push((b - a) / omega);
                w.push(mean_factor(cut, a, b));
                start.push(a);
            }
        }
        if dt.len() < 2 {
            // A single interval cannot hold its own delayed end points; split it.
            let (h, wi, a) = (dt[0] / 2.0, w[0], start[0]);
            dt = vec![h, h];
            w = vec![wi, wi];
            start = vec![a, a + h * omega];
        }
        let damp = dt
            .iter()
            .zip(&start)
            .map(|(&h, &a)| {
                if pd_gain > 0.0 {
                    pd_gain * mean_damping_matrix(cut, a, a + h * omega)[0]
                } else {
                    0.0
                }
            })
            .collect();
        Ok(Self {
            dt,
            w,
            start,
            omega,
            pd_gain,
            damp,
        })
    }

    /// Number of intervals `n` (the monodromy matrix has dimension `n + 2`).
    pub fn len(&self) -> usize {
        self.dt.len()
    }

    /// `true` if the grid has no intervals (never, for a validated cut).
    pub fn is_empty(&self) -> bool {
        self.dt.is_empty()
    }
}

/// One interval's map `y_{i+1} = Φ y_i + w0 x_{i−n} + w1 x_{i−n+1}`.
#[derive(Debug, Clone, Copy)]
struct IntervalMap {
    phi: [[f64; 2]; 2],
    w0: [f64; 2],
    w1: [f64; 2],
}

/// A semi-discretized monodromy operator `Ψ` kept as its interval maps: applied
/// to a vector in `O(n)`, never formed except by [`PeriodMap::dense`]. One mode
/// ([`Monodromy`]) and the tool's modes in X and Y
/// ([`super::two_dof::Monodromy2`]) share its eigenvalue search.
pub trait PeriodMap {
    /// Dimension of the state.
    fn dim(&self) -> usize;

    /// `out = Ψ z`. `hist` is scratch of length `dim`.
    fn apply(&self, z: &[f64], out: &mut [f64], hist: &mut [f64]);

    /// `Ψ` as a dense matrix (column `j` is `Ψ e_j`).
    fn dense(&self) -> DMatrix<f64> {
        let d = self.dim();
        let mut m = DMatrix::zeros(d, d);
        let mut e = vec![0.0; d];
        let mut col = vec![0.0; d];
        let mut hist = vec![0.0; d];
        for j in 0..d {
            e.iter_mut().for_each(|v| *v = 0.0);
            e[j] = 1.0;
            self.apply(&e, &mut col, &mut hist);
            m.set_column(j, &nalgebra::DVector::from_column_slice(&col));
        }
        m
    }

    /// The characteristic multiplier of largest modulus ([`arnoldi_dominant`]).
    fn dominant_multiplier(&self) -> Result<Complex<f64>, ChatterError> {
        arnoldi_dominant(self)
    }
}

/// The semi-discretized monodromy operator `Ψ = G_{n−1} ⋯ G_0` of the cut at
/// one depth, kept as its factors: applying it to a vector costs `O(n)`.
#[derive(Debug, Clone)]
pub struct Monodromy {
    maps: Vec<IntervalMap>,
}

impl Monodromy {
    /// Factors of `Ψ` for the mode on `grid` at axial depth `depth_m`.
    pub fn new(modal: &ModalParams, grid: &PeriodGrid, depth_m: f64) -> Self {
        let wn = modal.omega_n();
        let k_over_m = wn * wn;
        let c_over_m = 2.0 * modal.damping_ratio * wn;
        let maps = grid
            .dt
            .iter()
            .zip(&grid.w)
            .zip(&grid.damp)
            .map(|((&h, &wi), &di)| {
                let coupling = depth_m * wi / modal.mass_kg; // b w_i / m
                let damping = c_over_m + depth_m * di / modal.mass_kg; // (c + b d_i) / m
                let (phi, g0, g1) = oscillator_maps(k_over_m + coupling, damping, 1.0, h);
                IntervalMap {
                    phi: [[phi[(0, 0)], phi[(0, 1)]], [phi[(1, 0)], phi[(1, 1)]]],
                    w0: [coupling * (g0[0] - g1[0]), coupling * (g0[1] - g1[1])],
                    w1: [coupling * g1[0], coupling * g1[1]],
                }
            })
            .collect();
        Self { maps }
    }
}

impl PeriodMap for Monodromy {
    /// Dimension `n + 2` of the state `z = (x_i, ẋ_i, x_{i−1}, …, x_{i−n})`.
    fn dim(&self) -> usize {
        self.maps.len() + 2
    }

    fn apply(&self, z: &[f64], out: &mut [f64], hist: &mut [f64]) {
        let n = self.maps.len();
        // prev[j] = x_{j−n} for j = 0..=n (prev[n] = x_0), read from z.
        // z[1 + k] = x_{−k} for k >= 1, z[0] = x_0.
        let prev = |j: usize| if j == n { z[0] } else { z[1 + n - j] };
        let (mut x, mut v) = (z[0], z[1]);
        for (i, m) in self.maps.iter().enumerate() {
            hist[i] = x;
            let (xo, xn) = (prev(i), prev(i + 1));
            let x1 = m.phi[0][0] * x + m.phi[0][1] * v + m.w0[0] * xo + m.w1[0] * xn;
            let v1 = m.phi[1][0] * x + m.phi[1][1] * v + m.w0[1] * xo + m.w1[1] * xn;
            x = x1;
            v = v1;
        }
        out[0] = x;
        out[1] = v;
        // out[1 + k] = x_{n−k}, k = 1..=n, i.e. hist[n − k].
        for k in 1..=n {
            out[1 + k] = hist[n - k];
        }
    }
}

/// The characteristic multiplier of largest modulus of `op`.
///
/// Arnoldi iteration on `Ψ` (which is applied in `O(n)`, never formed):
/// the multipliers of a delay equation crowd towards 0 except for a few
/// dominant ones, so the largest Ritz value of a small Krylov space
/// converges fast. The Krylov space grows by 6 (from 12) until the largest
/// Ritz value θ is converged: its Arnoldi residual `‖Ψ V y − θ V y‖ =
/// h_{k+1,k} |y_k|` (`y` the unit eigenvector of the Hessenberg matrix for θ)
/// is below `1e-10·max(|θ|, 1e-3)` — then θ is an exact multiplier of a matrix
/// within that distance of `Ψ` — and its modulus has changed by less than
/// [`MODULUS_SETTLED`] since the previous size. It is exact when the space reaches the
/// dimension `n + 2`. Gram–Schmidt is done twice (stable).
///
/// Why the residual: a stiff tool's mode at a high lobe number (the default
/// tool, 11 kHz, against 200–800 Hz tooth passing) has several multipliers of
/// nearly the same modulus and argument (roots of the delay equation a tooth
/// frequency apart), and the largest Ritz modulus then creeps by more than
/// 1e-11 per size long after it is accurate to 1e-9: the space grew to
/// hundreds of vectors (a dense Schur form at every check) and the Schur
/// iteration sometimes failed to converge. A Schur form that fails at an
/// intermediate size is skipped (the space grows on); only the last is an error.
///
/// Why the modulus settles to 1e-7 and not finer: where two real multipliers
/// meet (the edge of a flip lobe, where a complex pair has just split on the
/// negative axis; the edge force's pulse at a low feed per tooth puts such cuts in
/// the job's range) the multiplier is nearly defective, and a perturbation `ε` of
/// `Ψ` moves it by `√ε`. Rounding alone (`ε ≈ 1e-16`) then moves the Ritz modulus by
/// ≈ 1e-8 from size to size, with residuals of 1e-22 to 1e-31: the default tool's
/// slot at S9374 and 0.0073 mm a tooth (steps 20, 1408 states) never settled to
/// 1e-9 and ran to the cap at every depth of its search (5 s a critical depth,
/// against 0.1 s at its neighbours); see `MODULUS_SETTLED`. There the modulus is
/// known to no better than about 1e-6 by any method: the dense eigensolve of the
/// same `Ψ` differs from the Arnoldi one by 0.5–3e-6 (steps 6–10, S9374 and S9939),
/// while the 480 vectors of the 1e-9 rule and the 18 of this one agree to 5e-8
/// (`two_dof`'s test `a_nearly_defective_multiplier_is_found_to_its_conditioning_in_a_small_space`).
///
/// Bounded work: the space stops at [`KRYLOV_MAX`] vectors, and past 96 the
/// convergence is checked at sizes growing by a quarter (each check is a dense
/// `O(k³)` Schur form; checking every 6 vectors up to the full dimension took
/// minutes at low speeds, where thousands of intervals give thousands of
/// multipliers crowded near the dominant one: `chatter_multiplier` at 50–70 rpm
/// on a 922 Hz mode did not return in 10 minutes). At the cap, a Ritz value
/// with a residual below `1e-6·max(|θ|, 1e-3)` is returned (θ is then an exact
/// multiplier of a matrix within that relative distance of `Ψ`); anything looser
/// is an error naming `rpm`, never a hang. The residual bounds the backward
/// error, not the error in `|μ|` (`Ψ` is far from normal): against a dense
/// eigensolve of the same monodromy (the 922 Hz benchmark mode, a/D 0.5 down
/// milling, steps 10, 0.66 mm) the capped `|μ|` was 3.7e-7 off at 85 rpm
/// (1631 states) and 2.7e-4 off at 60 rpm (2309 states, session-5 review) — so
/// at such low speeds a critical depth is good to about 1e-3, not to its
/// `rel_tol`. Above a few hundred rpm the iteration converges before the cap
/// and none of this applies.
pub fn arnoldi_dominant<P: PeriodMap + ?Sized>(op: &P) -> Result<Complex<f64>, ChatterError> {
    arnoldi_sized(op, MODULUS_SETTLED).map(|(mu, _)| mu)
}

/// [`arnoldi_dominant`] with the modulus asked to settle to `settled`, and the size
/// of the Krylov space it ended at (the dimension where it solved `Ψ` densely).
pub(crate) fn arnoldi_sized<P: PeriodMap + ?Sized>(
    op: &P,
    settled: f64,
) -> Result<(Complex<f64>, usize), ChatterError> {
    let d = op.dim();
    if d <= 48 {
        return dominant_eigenvalue(op.dense()).map(|mu| (mu, d));
    }
    let kmax = d.min(KRYLOV_MAX);
    let mut next_check = 12;
    let mut basis: Vec<Vec<f64>> = Vec::with_capacity(64);
    let mut hess = DMatrix::<f64>::zeros(kmax + 1, kmax);
    // Deterministic start vector with all components non-zero.
    let mut q: Vec<f64> = (0..d)
        .map(|i| 1.0 + 0.5 * ((i as f64) * 0.618_033_988_7).sin())
        .collect();
    let nrm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    q.iter_mut().for_each(|v| *v /= nrm);
    basis.push(q);
    let mut w = vec![0.0; d];
    let mut hist = vec![0.0; d];
    let mut last = f64::NAN;
    let mut best = Complex::new(0.0, 0.0);
    for k in 0..kmax {
        op.apply(&basis[k], &mut w, &mut hist);
        for _pass in 0..2 {
            for (j, b) in basis.iter().enumerate() {
                let c: f64 = b.iter().zip(&w).map(|(x, y)| x * y).sum();
                hess[(j, k)] += c;
                w.iter_mut().zip(b).for_each(|(y, x)| *y -= c * x);
            }
        }
        let h = w.iter().map(|v| v * v).sum::<f64>().sqrt();
        hess[(k + 1, k)] = h;
        let size = k + 1;
        let breakdown = h <= 1e-13 * hess.view((0, 0), (size, size)).norm();
        if breakdown || size == d {
            // The space is invariant (or the whole space): its eigenvalues are Ψ's.
            return dominant_eigenvalue(hess.view((0, 0), (size, size)).into_owned())
                .map(|mu| (mu, size));
        }
        if size == kmax {
            let hk = hess.view((0, 0), (size, size)).into_owned();
            let theta = dominant_eigenvalue(hk.clone())?;
            if ritz_residual(&hk, theta, h) < 1e-6 * theta.norm().max(1e-3) {
                return Ok((theta, size));
            }
            return Err(invalid(
                "rpm",
                format!(
                    "the dominant multiplier did not converge in {KRYLOV_MAX} Arnoldi steps \
                     ({d} states: many multipliers of nearly equal modulus at this low speed); \
                     raise the speed or lower steps"
                ),
            ));
        }
        if size == next_check {
            next_check = if size < 96 {
                size + 6
            } else {
                (size + size / 4).min(kmax - 1)
            };
            let hk = hess.view((0, 0), (size, size)).into_owned();
            if let Ok(theta) = dominant_eigenvalue(hk.clone()) {
                best = theta;
                let tol = 1e-10 * theta.norm().max(1e-3);
                if (theta.norm() - last).abs() < settled && ritz_residual(&hk, theta, h) < tol {
                    return Ok((best, size));
                }
                last = theta.norm();
            }
        }
        basis.push(w.iter().map(|v| v / h).collect());
    }
    Ok((best, kmax))
}

/// Arnoldi residual `h_{k+1,k} |y_k|` of the Ritz value `theta` of the
/// Hessenberg matrix `hk` (`y` its unit eigenvector, by two steps of inverse
/// iteration on `hk − θ'I` in complex arithmetic, `θ'` a hair off θ so the
/// system stays solvable). `h_next` is `h_{k+1,k}`. Infinite if the solve fails.
fn ritz_residual(hk: &DMatrix<f64>, theta: Complex<f64>, h_next: f64) -> f64 {
    let k = hk.nrows();
    let shift = theta * (1.0 + 1e-10) + Complex::new(1e-14, 0.0);
    let m = DMatrix::from_fn(k, k, |i, j| {
        let v = Complex::new(hk[(i, j)], 0.0);
        if i == j {
            v - shift
        } else {
            v
        }
    });
    let lu = m.lu();
    let mut y = nalgebra::DVector::from_element(k, Complex::new(1.0, 0.0));
    for _ in 0..2 {
        match lu.solve(&y) {
            Some(z) => {
                let nrm = z.norm();
                if !(nrm.is_finite() && nrm > 0.0) {
                    return f64::INFINITY;
                }
                y = z / Complex::new(nrm, 0.0);
            }
            None => return f64::INFINITY,
        }
    }
    h_next.abs() * y[k - 1].norm()
}

/// The semi-discretized monodromy matrix `Ψ` (dimension `n + 2`) at `depth_m`.
pub fn monodromy(modal: &ModalParams, grid: &PeriodGrid, depth_m: f64) -> DMatrix<f64> {
    Monodromy::new(modal, grid, depth_m).dense()
}

/// Eigenvalue of largest modulus of a dense real matrix (Schur form).
///
/// The QR iteration is asked for 1e-14 first; a few monodromy matrices (badly scaled,
/// near-defective ones at high speed and low immersion) stall there, so it retries at
/// 1e-12 and 1e-10: the bisection on the depth needs `|μ|` against 1 only to ~1e-7
/// ([`MODULUS_SETTLED`]).
pub fn dominant_eigenvalue(psi: DMatrix<f64>) -> Result<Complex<f64>, ChatterError> {
    // nalgebra's Schur iteration does not end on a matrix holding ∞ or NaN (a
    // depth of kilometres overflows the monodromy; the binding fuzz hung on
    // rpm = 100, depth = 1e4 m): refuse it first.
    if psi.iter().any(|v| !v.is_finite()) {
        return Err(invalid(
            "depth",
            "the monodromy matrix is not finite".into(),
        ));
    }
    let schur = [1e-14, 1e-12, 1e-10]
        .iter()
        .find_map(|&eps| psi.clone().try_schur(eps, 100_000))
        .ok_or_else(|| {
            invalid(
                "depth",
                "eigenvalues of the monodromy matrix did not converge".into(),
            )
        })?;
    let eig = schur.complex_eigenvalues();
    let mut best = Complex::new(0.0, 0.0);
    for mu in eig.iter() {
        if mu.norm() > best.norm() {
            best = *mu;
        }
    }
    if !best.re.is_finite() || !best.im.is_finite() {
        return Err(invalid(
            "depth",
            "the monodromy matrix is not finite".into(),
        ));
    }
    Ok(best)
}

/// How the cut loses stability at the critical depth.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Crossing {
    /// A complex pair of multipliers crosses the unit circle (quasi-periodic chatter).
    Hopf,
    /// A real multiplier crosses at −1 (period doubling).
    Flip,
    /// A real multiplier crosses at +1.
    Fold,
    /// No loss of stability up to the search limit.
    None,
}

impl Crossing {
    /// Lower-case name (`"hopf"`, `"flip"`, `"fold"`, `"none"`).
    pub fn name(&self) -> &'static str {
        match self {
            Crossing::Hopf => "hopf",
            Crossing::Flip => "flip",
            Crossing::Fold => "fold",
            Crossing::None => "none",
        }
    }

    pub(crate) fn classify(mu: Complex<f64>) -> Self {
        if mu.im.abs() > 1e-7 * mu.norm() {
            Crossing::Hopf
        } else if mu.re < 0.0 {
            Crossing::Flip
        } else {
            Crossing::Fold
        }
    }
}

/// Options of the stability computation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SdOptions {
    /// Resolution (>= 4): sub-intervals per tooth period's cutting part and per
    /// vibration period of the mode (see [`PeriodGrid::new`]).
    pub steps: usize,
    /// Search limit for the critical depth, m (`None`: 1000 × the natural depth scale).
    pub depth_max_m: Option<f64>,
    /// Relative width at which the bisection stops.
    pub rel_tol: f64,
}

impl Default for SdOptions {
    fn default() -> Self {
        Self {
            steps: DEFAULT_STEPS,
            depth_max_m: None,
            rel_tol: 1e-6,
        }
    }
}

impl SdOptions {
    pub(crate) fn validate(&self) -> Result<(), ChatterError> {
        if self.steps < 4 || self.steps > 5000 {
            return Err(invalid(
                "steps",
                format!("must be in [4, 5000], got {}", self.steps),
            ));
        }
        if let Some(d) = self.depth_max_m {
            if !d.is_finite() || d <= 0.0 {
                return Err(invalid(
                    "depth_max",
                    format!("must be finite and > 0, got {d}"),
                ));
            }
        }
        if !(self.rel_tol > 0.0 && self.rel_tol < 0.1) {
            return Err(invalid(
                "rel_tol",
                format!("must be in (0, 0.1), got {}", self.rel_tol),
            ));
        }
        Ok(())
    }
}

/// The result of a critical-depth search at one spindle speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriticalDepth {
    /// Spindle speed, rpm.
    pub rpm: f64,
    /// Smallest unstable axial depth, m (`f64::INFINITY` if stable up to the limit).
    pub depth_m: f64,
    /// The critical multiplier (just past the boundary).
    pub multiplier: Complex<f64>,
    /// Kind of the crossing.
    pub crossing: Crossing,
    /// Chatter frequency: of the frequencies `±f_b + k f_tooth` carried by the
    /// critical multiplier (`f_b = |arg μ| / 2πτ`), the one nearest `f_n`, Hz.
    pub chatter_freq_hz: f64,
}

/// Natural depth scale `b_ref = 2 k ζ / w̄` (the zeroth-order minimum
/// `2kζ(1+ζ)/|h₀|` with `|h₀|` replaced by a mean magnitude that never
/// vanishes), m. Only sizes the scan.
pub fn depth_scale(modal: &ModalParams, cut: &CutParams) -> f64 {
    2.0 * modal.stiffness() * modal.damping_ratio.max(1e-3) / magnitude_scale(cut)
}

/// A tool model the semi-discretization solves: one mode in the feed
/// direction ([`ModalParams`], the 1-DOF model) or the tool's modes in X and Y
/// ([`super::two_dof::ToolModes`]). [`multiplier`] and
/// [`critical_depth`] hold the one search both use: the argument checks,
/// the period grid, the depth scan and the chatter frequency.
pub trait SdModel {
    /// The semi-discretized monodromy operator at one depth.
    type Map: PeriodMap;

    /// The mode that sizes the period grid ([`PeriodGrid::new`]: the fastest one).
    fn grid_mode(&self) -> ModalParams;

    /// Natural depth scale of the cut, m (sizes the depth scan only).
    fn depth_scale(&self, cut: &CutParams) -> f64;

    /// Natural frequencies of the flexible modes, Hz (the chatter frequency is
    /// the multiplier's frequency nearest one of them).
    fn natural_freqs(&self) -> Vec<f64>;

    /// `Ψ` at axial depth `depth_m` on `grid` (the grid of `cut`).
    fn monodromy(&self, cut: &CutParams, grid: &PeriodGrid, depth_m: f64) -> Self::Map;
}

impl SdModel for ModalParams {
    type Map = Monodromy;

    fn grid_mode(&self) -> ModalParams {
        *self
    }

    fn depth_scale(&self, cut: &CutParams) -> f64 {
        depth_scale(self, cut)
    }

    fn natural_freqs(&self) -> Vec<f64> {
        vec![self.natural_freq_hz]
    }

    fn monodromy(&self, _cut: &CutParams, grid: &PeriodGrid, depth_m: f64) -> Monodromy {
        Monodromy::new(self, grid, depth_m)
    }
}

/// Dominant multiplier of the cut at `rpm` and `depth_m` for any [`SdModel`]
/// (the arguments checked, each naming itself).
pub fn multiplier<M: SdModel>(
    model: &M,
    cut: &CutParams,
    rpm: f64,
    depth_m: f64,
    steps: usize,
) -> Result<Complex<f64>, ChatterError> {
    check_rpm(rpm)?;
    check_depth(depth_m)?;
    SdOptions {
        steps,
        ..Default::default()
    }
    .validate()?;
    let grid = PeriodGrid::new(&model.grid_mode(), cut, rpm, steps)?;
    model.monodromy(cut, &grid, depth_m).dominant_multiplier()
}

/// Of the frequencies `±f_b + k f_tooth` a multiplier `mu` carries at the tooth
/// period `tau` (`f_b = |arg μ| / 2πτ`), the one nearest the mode's `fn_hz`, Hz.
fn chatter_frequency(fn_hz: f64, tau: f64, mu: Complex<f64>) -> f64 {
    let fb = mu.im.atan2(mu.re).abs() / (2.0 * PI * tau);
    let ft = 1.0 / tau;
    let fn_ = fn_hz;
    let k = (fn_ / ft).floor();
    let mut best = fb;
    for cand in [
        k * ft + fb,
        k * ft - fb,
        (k + 1.0) * ft - fb,
        (k + 1.0) * ft + fb,
        fb,
    ] {
        if cand > 0.0 && (cand - fn_).abs() < (best - fn_).abs() {
            best = cand;
        }
    }
    best
}

impl CriticalDepth {
    /// No loss of stability up to the search limit at `rpm`.
    pub(crate) fn none(rpm: f64) -> Self {
        CriticalDepth {
            rpm,
            depth_m: f64::INFINITY,
            multiplier: Complex::new(0.0, 0.0),
            crossing: Crossing::None,
            chatter_freq_hz: 0.0,
        }
    }
}

/// The smallest depth with `ρ(b) = 1` (`rho(b)` = (spectral radius, dominant
/// multiplier)): scan upward in steps of `b_ref/8` (later 5 % of `b`) to the first
/// `ρ ≥ 1` below `depth_max`, then shrink the bracket (Illinois regula falsi) to the
/// relative width `rel_tol`. `None`: stable up to `depth_max`. Returns the
/// bracket's middle and the multiplier just past the boundary.
///
/// `from > 0` starts the scan there instead of at 0 where `ρ(from) < 1` (the
/// continuation of [`super::lobes::lobes_continued`]: a neighbouring speed's depth
/// below this one's boundary); where `ρ(from) ≥ 1` the scan starts at 0.
fn search_depth(
    rho: impl Fn(f64) -> Result<(f64, Complex<f64>), ChatterError>,
    b_ref: f64,
    depth_max: f64,
    rel_tol: f64,
    from: f64,
) -> Result<Option<(f64, Complex<f64>)>, ChatterError> {
    let mut lo = 0.0;
    // ρ at `lo` once the scan has passed it (the bracket's stable end): not evaluated
    // again for the regula falsi (the same number: the same bits).
    let mut r_lo = None;
    if from > 0.0 && from < depth_max {
        let (r, _) = rho(from)?;
        if r < 1.0 {
            (lo, r_lo) = (from, Some(r));
        }
    }
    let mut hi_found: Option<(f64, Complex<f64>)> = None;
    while lo < depth_max {
        let step = (b_ref / 8.0).max(0.05 * lo);
        let b = (lo + step).min(depth_max);
        let (r, mu) = rho(b)?;
        if r >= 1.0 {
            hi_found = Some((b, mu));
            break;
        }
        (lo, r_lo) = (b, Some(r));
    }
    let Some((mut hi, mut mu_hi)) = hi_found else {
        return Ok(None);
    };
    // Illinois (modified regula falsi) on ρ(b) − 1, keeping the bracket.
    let mut f_lo = match r_lo {
        Some(r) => r,
        None => rho(lo)?.0,
    } - 1.0;
    let mut f_hi = mu_hi.norm() - 1.0;
    let mut side = 0i8;
    for _ in 0..200 {
        if hi - lo <= rel_tol * hi {
            break;
        }
        let mut b = hi - f_hi * (hi - lo) / (f_hi - f_lo);
        let margin = 0.01 * (hi - lo);
        if !(b > lo + margin && b < hi - margin) {
            b = 0.5 * (lo + hi);
        }
        let (r, mu) = rho(b)?;
        let f = r - 1.0;
        if f >= 0.0 {
            hi = b;
            f_hi = f;
            mu_hi = mu;
            if side == 1 {
                f_lo *= 0.5;
            }
            side = 1;
        } else {
            lo = b;
            f_lo = f;
            if side == -1 {
                f_hi *= 0.5;
            }
            side = -1;
        }
    }
    Ok(Some((0.5 * (lo + hi), mu_hi)))
}

/// Of the frequencies a multiplier `mu` carries at the tooth period `tau`
/// ([`chatter_frequency`]), the one nearest one of the modes' `fns_hz`, Hz.
fn nearest_chatter_frequency(fns_hz: &[f64], tau: f64, mu: Complex<f64>) -> f64 {
    let mut freq = chatter_frequency(fns_hz[0], tau, mu);
    let mut dist = (freq - fns_hz[0]).abs();
    for &fn_hz in &fns_hz[1..] {
        let f = chatter_frequency(fn_hz, tau, mu);
        if (f - fn_hz).abs() < dist {
            freq = f;
            dist = (f - fn_hz).abs();
        }
    }
    freq
}

/// Smallest axial depth at which the cut at `rpm` chatters, for any
/// [`SdModel`] (see module docs): the grid of [`SdModel::grid_mode`], the scan
/// of [`search_depth`] from [`SdModel::depth_scale`] up to `opts.depth_max_m`
/// (default 1000 × that scale), the multiplier classified and its frequency
/// nearest one of the modes.
pub fn critical_depth<M: SdModel>(
    model: &M,
    cut: &CutParams,
    rpm: f64,
    opts: &SdOptions,
) -> Result<CriticalDepth, ChatterError> {
    critical_depth_from(model, cut, rpm, opts, 0.0)
}

/// [`critical_depth`] with the scan started at `from_m` where the cut is stable there
/// ([`search_depth`]; 0: the full scan).
pub fn critical_depth_from<M: SdModel>(
    model: &M,
    cut: &CutParams,
    rpm: f64,
    opts: &SdOptions,
    from_m: f64,
) -> Result<CriticalDepth, ChatterError> {
    check_rpm(rpm)?;
    opts.validate()?;
    let grid = PeriodGrid::new(&model.grid_mode(), cut, rpm, opts.steps)?;
    let tau = cut.tooth_period(rpm);
    let b_ref = model.depth_scale(cut);
    let depth_max = opts.depth_max_m.unwrap_or(1000.0 * b_ref);
    let rho = |b: f64| -> Result<(f64, Complex<f64>), ChatterError> {
        let mu = model.monodromy(cut, &grid, b).dominant_multiplier()?;
        Ok((mu.norm(), mu))
    };
    let Some((depth_m, mu)) = search_depth(rho, b_ref, depth_max, opts.rel_tol, from_m)? else {
        return Ok(CriticalDepth::none(rpm));
    };
    Ok(CriticalDepth {
        rpm,
        depth_m,
        multiplier: mu,
        crossing: Crossing::classify(mu),
        chatter_freq_hz: nearest_chatter_frequency(&model.natural_freqs(), tau, mu),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chatter::params::Milling;

    #[test]
    fn zero_depth_gives_the_free_decay_of_the_mode() {
        // Without cutting Ψ holds the free vibration over one period: the
        // multipliers of the mode are e^{(−ζ ± i√(1−ζ²)) ω_n τ}, modulus e^{−ζω_n τ}.
        let modal = ModalParams::benchmark();
        let cut = CutParams::benchmark(0.5, Milling::Up);
        let rpm = 10_000.0;
        let mu = multiplier(&modal, &cut, rpm, 0.0, 40).unwrap();
        let tau = cut.tooth_period(rpm);
        let expected = (-modal.damping_ratio * modal.omega_n() * tau).exp();
        assert!(
            (mu.norm() - expected).abs() < 1e-10,
            "{} vs {expected}",
            mu.norm()
        );
    }

    #[test]
    fn non_finite_monodromy_is_an_error_not_a_hang() {
        let mut psi = DMatrix::<f64>::identity(4, 4);
        psi[(1, 2)] = f64::INFINITY;
        assert!(dominant_eigenvalue(psi.clone()).is_err());
        psi[(1, 2)] = f64::NAN;
        assert!(dominant_eigenvalue(psi).is_err());
    }

    #[test]
    fn arnoldi_agrees_with_the_dense_eigenvalues() {
        let modal = ModalParams::benchmark();
        for (a, mode, rpm, b) in [
            (1.0, Milling::Down, 5_000.0, 4e-4),
            (0.05, Milling::Down, 12_000.0, 2e-3),
            (0.1, Milling::Up, 20_000.0, 3e-3),
            (0.5, Milling::Up, 8_000.0, 1e-3),
        ] {
            let cut = CutParams::benchmark(a, mode);
            let grid = PeriodGrid::new(&modal, &cut, rpm, 40).unwrap();
            let op = Monodromy::new(&modal, &grid, b);
            let fast = op.dominant_multiplier().unwrap();
            let dense = dominant_eigenvalue(op.dense()).unwrap();
            assert!(
                (fast.norm() - dense.norm()).abs() < 1e-9,
                "{a} {rpm}: {fast} vs {dense}"
            );
        }
    }

    #[test]
    fn slotting_minimum_matches_the_closed_form_for_four_teeth() {
        // N = 4 in a slot: w is constant (N K_r/4), the delay equation is
        // autonomous, and its exact lobes have the minimum
        // b_min = 2 k ζ (1 + ζ) / w (−Re G maximal at ω = ω_n √(1+2ζ)... ≈ 1/(4kζ(1+ζ))).
        let modal = ModalParams::benchmark();
        let mut cut = CutParams::benchmark(1.0, Milling::Down);
        cut.teeth = 4;
        let w = cut.kr_n_per_m2; // N K_r / 4 with N = 4
        let z = modal.damping_ratio;
        let b_min = 2.0 * modal.stiffness() * z * (1.0 + z) / w;
        let opts = SdOptions::default();
        let mut best = f64::INFINITY;
        let mut rpm = 3000.0;
        while rpm < 4500.0 {
            best = best.min(critical_depth(&modal, &cut, rpm, &opts).unwrap().depth_m);
            rpm += 5.0;
        }
        assert!((best - b_min).abs() < 0.01 * b_min, "{best} vs {b_min}");
    }
}
