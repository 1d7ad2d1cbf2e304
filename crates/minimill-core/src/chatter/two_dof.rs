//! Two degrees of freedom: the tool bends in X and in Y (the machine's
//! `axes.x|y.compliance`), and the cutting force couples the two.
//!
//! # The equation
//!
//! A tooth at the immersion angle `φ` (clockwise from +Y for M3, feed +X) cuts the
//! chip `h = Δ·n`, `n = (sin φ, cos φ)`, `Δ = u(t) − u(t − τ)` the vibration's
//! advance over a tooth period (eq. 13), and feels `F = b h f(φ)`, `f` the eq. (12)
//! force per unit `b h` ([`tooth_force`]). Summed over the cutting teeth,
//!
//! ```text
//! M ü + C u̇ + K u = b A(t) (u(t) − u(t − τ)),   A(t) = Σ_j g(φ_j) f(φ_j) n(φ_j)ᵀ,
//! ```
//!
//! with Altintas' directional matrix per tooth
//!
//! ```text
//! f nᵀ = [ −K_T sc − K_R s²   −K_T c² − K_R sc ]
//!        [  K_T s² − K_R sc    K_T sc − K_R c² ]      (s = sin φ, c = cos φ)
//! ```
//!
//! ([`directional_matrix`], built from the job's own [`tooth_force`] and
//! [`chip_thickness`]; its `xx` entry is the 1-DOF model's `−w`). `M`, `C`, `K`
//! are diagonal: one mode per axis (an axis without a mode is rigid, its `u ≡ 0`,
//! and drops out). With one flexible axis this is the 1-DOF model of that axis.
//!
//! # Semi-discretization
//!
//! As for one mode ([`super::semi_discretization`]): on each interval of the
//! tooth-period grid `A(t)` is replaced by its exact mean `A_i`
//! ([`mean_matrix`], closed-form antiderivatives) and the delayed motion by the
//! straight line through the grid values. With `y = (u, u̇)` the interval's ODE
//! `ẏ = L_i y + B_i u(t − τ)`,
//!
//! ```text
//! L_i = [ 0              I              ]      B_i = [ 0          ]
//!       [ −M⁻¹(K − bA_i) −M⁻¹(C + bD_i) ],          [ −M⁻¹ b A_i ],
//! ```
//!
//! where `b D_i` is the process damping of the cutting teeth
//! ([`process_damping_force`](crate::cutting::force::process_damping_force):
//! `F_d = −(C b / V_c) Σ_j g_j n_j n_jᵀ u̇`, `n = (sin φ, cos φ)` the chip
//! normal): `D_i = (C/V_c)` times the exact interval mean of `Σ g n nᵀ`
//! ([`mean_damping_matrix`]); `V_c = π D n/60` makes it depend on the speed.
//!
//! is solved exactly with the delayed input on a first-order hold
//! ([`foh_blocks`]: `y_{i+1} = Φ y_i + (Γ0 − Γ1) u_{i−n} + Γ1 u_{i−n+1}`), and the
//! product of the interval maps over a period approximates the monodromy
//! operator. The cut is stable iff its multipliers lie inside the unit circle.

use nalgebra::DMatrix;
use std::f64::consts::PI;

use super::engagement::{arc_end_jumps, mean_damping_matrix, mean_over_teeth4};
use super::params::{invalid, ChatterError, CutParams, ModalParams};
use super::semi_discretization::{PeriodGrid, PeriodMap, SdModel};
use crate::cutting::force::tooth_force;
use crate::cutting::regeneration::chip_thickness;
use crate::discretize::foh_blocks;

/// The tool's modes in X and Y; `None`: that axis is rigid. At least one is set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolModes {
    pub x: Option<ModalParams>,
    pub y: Option<ModalParams>,
}

impl ToolModes {
    /// Both modes validated, at least one present (else an error naming `modal`).
    pub fn new(x: Option<ModalParams>, y: Option<ModalParams>) -> Result<Self, ChatterError> {
        if x.is_none() && y.is_none() {
            return Err(invalid(
                "modal",
                "at least one of the X and Y modes must be given".into(),
            ));
        }
        Ok(Self {
            x: x.map(ModalParams::validated).transpose()?,
            y: y.map(ModalParams::validated).transpose()?,
        })
    }

    /// `(axis, mode)` of the flexible axes (0 = X, 1 = Y), in order.
    fn flexible(&self) -> Vec<(usize, ModalParams)> {
        [self.x, self.y]
            .iter()
            .enumerate()
            .filter_map(|(i, m)| m.map(|m| (i, m)))
            .collect()
    }

    /// The mode with the highest natural frequency (it sizes the grid).
    fn fastest(&self) -> ModalParams {
        let f = self.flexible();
        let mut best = f[0].1;
        for (_, m) in &f[1..] {
            if m.natural_freq_hz > best.natural_freq_hz {
                best = *m;
            }
        }
        best
    }
}

/// One tooth's directional matrix `f(φ) n(φ)ᵀ` (N/m² per unit depth, row-major
/// `[xx, xy, yx, yy]`) at the immersion angle `φ`, from the job's model: the tooth
/// at `θ = π/2 − φ` (M3, feed +X), force per unit `b h` from eq. (12)
/// ([`tooth_force`]) and the chip's gradient `n` from eq. (13) ([`chip_thickness`]).
pub fn directional_matrix(cut: &CutParams, phi: f64) -> [f64; 4] {
    let theta = 0.5 * PI - phi;
    let (s, c) = theta.sin_cos();
    let n = [
        chip_thickness([1.0, 0.0], c, s),
        chip_thickness([0.0, 1.0], c, s),
    ];
    let f = tooth_force(&cut.material(), 1.0, 1.0, c, s, -1.0, false);
    [f[0] * n[0], f[0] * n[1], f[1] * n[0], f[1] * n[1]]
}

/// Antiderivatives of the four entries of [`directional_matrix`] in `φ`
/// (`∫sc = s²/2`, `∫s² = φ/2 − sin 2φ/4`, `∫c² = φ/2 + sin 2φ/4`).
fn matrix_antiderivative(cut: &CutParams, phi: f64) -> [f64; 4] {
    let (kt, kr) = (cut.kt_n_per_m2, cut.kr_n_per_m2);
    let s = phi.sin();
    let sc = 0.5 * s * s;
    let s2 = 0.5 * phi - 0.25 * (2.0 * phi).sin();
    let c2 = 0.5 * phi + 0.25 * (2.0 * phi).sin();
    [
        -kt * sc - kr * s2,
        -kt * c2 - kr * sc,
        kt * s2 - kr * sc,
        kt * sc - kr * c2,
    ]
}

/// Mean of `A(t)` (all teeth) over the tooth-period angles `[ψ_a, ψ_b]`, N/m²,
/// row-major `[xx, xy, yx, yy]`. `ψ_a < ψ_b`.
pub fn mean_matrix(cut: &CutParams, psi_a: f64, psi_b: f64) -> [f64; 4] {
    mean_over_teeth4(cut, psi_a, psi_b, |phi| matrix_antiderivative(cut, phi))
}

/// One interval's map `y_{i+1} = Φ y_i + W0 u_{i−n} + W1 u_{i−n+1}` for `d`
/// flexible axes (`y` has `2d` entries; only the leading blocks are used).
#[derive(Debug, Clone, Copy)]
struct IntervalMap2 {
    phi: [[f64; 4]; 4],
    w0: [[f64; 2]; 4],
    w1: [[f64; 2]; 4],
}

/// The semi-discretized monodromy operator of the 2-DOF cut at one depth, kept
/// as its interval maps (applied in `O(n)`). State
/// `z = (u_i, u̇_i, u_{i−1}, …, u_{i−n})`, `d` entries per vector.
#[derive(Debug, Clone)]
pub struct Monodromy2 {
    d: usize,
    maps: Vec<IntervalMap2>,
    /// The edge force's jumps ([`arc_end_jumps`]): after interval `i`, the
    /// velocities change by `K (u_{i+1} − u_{i+1−n})`, `K = b M⁻¹ J / Ω`.
    jumps: Vec<(usize, [[f64; 2]; 2])>,
}

impl Monodromy2 {
    /// Interval maps for `modes` on the grid of `cut` at axial depth `depth_m`.
    pub fn new(modes: &ToolModes, cut: &CutParams, grid: &PeriodGrid, depth_m: f64) -> Self {
        let flex = modes.flexible();
        let d = flex.len();
        let maps = grid
            .dt
            .iter()
            .zip(&grid.start)
            .map(|(&h, &psi)| {
                let omega = grid.omega;
                let a = mean_matrix(cut, psi, psi + h * omega);
                // Process damping C_pd = b (C/V_c) mean Σ g n nᵀ (0 without it).
                let dm = if grid.pd_gain > 0.0 {
                    mean_damping_matrix(cut, psi, psi + h * omega).map(|v| v * grid.pd_gain)
                } else {
                    [0.0; 4]
                };
                let mut l = DMatrix::<f64>::zeros(2 * d, 2 * d);
                let mut bm = DMatrix::<f64>::zeros(2 * d, d);
                for (r, (ar, mr)) in flex.iter().enumerate() {
                    let (m, wn) = (mr.mass_kg, mr.omega_n());
                    l[(r, d + r)] = 1.0;
                    l[(d + r, r)] -= wn * wn;
                    l[(d + r, d + r)] = -2.0 * mr.damping_ratio * wn;
                    for (col, (ac, _)) in flex.iter().enumerate() {
                        let bij = depth_m * a[2 * ar + ac] / m;
                        l[(d + r, col)] += bij;
                        bm[(d + r, col)] = -bij;
                        l[(d + r, d + col)] -= depth_m * dm[2 * ar + ac] / m;
                    }
                }
                let (phi, g0, g1) = foh_blocks(&l, &bm, h);
                let mut map = IntervalMap2 {
                    phi: [[0.0; 4]; 4],
                    w0: [[0.0; 2]; 4],
                    w1: [[0.0; 2]; 4],
                };
                for i in 0..2 * d {
                    for j in 0..2 * d {
                        map.phi[i][j] = phi[(i, j)];
                    }
                    for j in 0..d {
                        map.w0[i][j] = g0[(i, j)] - g1[(i, j)];
                        map.w1[i][j] = g1[(i, j)];
                    }
                }
                map
            })
            .collect();
        let n = grid.len();
        let jumps = arc_end_jumps(cut)
            .iter()
            .map(|j| {
                // The grid point at ψ: the end of the interval that ends there
                // (ψ = 0 is the period's end, by periodicity).
                let at = if j.psi == 0.0 {
                    n - 1
                } else {
                    // (ψ ∈ (0, Δ): a breakpoint of the grid, the end of the interval
                    // before it; ψ = 0 needs no wrap-around, handled above)
                    (0..n)
                        .min_by(|&a, &b| {
                            let ea = (grid.start[a] + grid.dt[a] * grid.omega - j.psi).abs();
                            let eb = (grid.start[b] + grid.dt[b] * grid.omega - j.psi).abs();
                            ea.total_cmp(&eb)
                        })
                        .unwrap_or(n - 1)
                };
                let mut k = [[0.0; 2]; 2];
                for (r, (ar, mr)) in flex.iter().enumerate() {
                    for (c, (ac, _)) in flex.iter().enumerate() {
                        k[r][c] = depth_m * j.matrix[2 * ar + ac] / (grid.omega * mr.mass_kg);
                    }
                }
                (at, k)
            })
            .collect();
        Self { d, maps, jumps }
    }
}

impl PeriodMap for Monodromy2 {
    fn dim(&self) -> usize {
        self.d * (self.maps.len() + 2)
    }

    fn apply(&self, z: &[f64], out: &mut [f64], hist: &mut [f64]) {
        let (d, n) = (self.d, self.maps.len());
        // Vector u_{j−n} for j = 0..=n: u_0 = z[0..d], u_{−k} = z[d(1 + k)..].
        let prev = |j: usize, k: usize| {
            if j == n {
                z[k]
            } else {
                z[d * (1 + n - j) + k]
            }
        };
        let mut y = [0.0; 4];
        y[..2 * d].copy_from_slice(&z[..2 * d]);
        for (i, m) in self.maps.iter().enumerate() {
            hist[d * i..d * i + d].copy_from_slice(&y[..d]);
            let mut y1 = [0.0; 4];
            for (r, y1r) in y1.iter_mut().enumerate().take(2 * d) {
                let mut acc = 0.0;
                for (c, yc) in y.iter().enumerate().take(2 * d) {
                    acc += m.phi[r][c] * yc;
                }
                for k in 0..d {
                    acc += m.w0[r][k] * prev(i, k) + m.w1[r][k] * prev(i + 1, k);
                }
                *y1r = acc;
            }
            for (at, k) in &self.jumps {
                if *at == i {
                    for r in 0..d {
                        for c in 0..d {
                            y1[d + r] += k[r][c] * (y1[c] - prev(i + 1, c));
                        }
                    }
                }
            }
            y = y1;
        }
        out[..2 * d].copy_from_slice(&y[..2 * d]);
        // out block 1 + k = u_{n−k}, k = 1..=n, i.e. hist block n − k.
        for k in 1..=n {
            let src = d * (n - k);
            out[d * (1 + k)..d * (2 + k)].copy_from_slice(&hist[src..src + d]);
        }
    }
}

/// Natural depth scale of the 2-DOF cut (sizes the depth scan only):
/// `2 k ζ` of the softest-damped flexible mode over `(K_T + K_R)` times the engaged
/// fraction of the tooth period, an upper bound of every entry of `A`'s mean.
fn depth_scale2(modes: &ToolModes, cut: &CutParams) -> f64 {
    let (en, ex) = cut.engagement_angles();
    let engaged = (cut.teeth as f64 * (ex - en) / (2.0 * PI)).min(cut.teeth as f64);
    let scale = (cut.kt_n_per_m2 + cut.kr_n_per_m2) * engaged.max(1e-6);
    modes
        .flexible()
        .iter()
        .map(|(_, m)| 2.0 * m.stiffness() * m.damping_ratio.max(1e-3) / scale)
        .fold(f64::INFINITY, f64::min)
}

impl SdModel for ToolModes {
    type Map = Monodromy2;

    fn grid_mode(&self) -> ModalParams {
        self.fastest()
    }

    fn depth_scale(&self, cut: &CutParams) -> f64 {
        depth_scale2(self, cut)
    }

    fn natural_freqs(&self) -> Vec<f64> {
        self.flexible()
            .iter()
            .map(|(_, m)| m.natural_freq_hz)
            .collect()
    }

    fn monodromy(&self, cut: &CutParams, grid: &PeriodGrid, depth_m: f64) -> Monodromy2 {
        Monodromy2::new(self, cut, grid, depth_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chatter::params::Milling;
    use crate::chatter::semi_discretization::MODULUS_SETTLED;
    use crate::chatter::{critical_depth, engagement::mean_factor, SdOptions};
    use nalgebra::Complex;

    #[test]
    fn closed_form_matrix_integrates_the_tooth_model() {
        // d/dφ of the antiderivatives against f nᵀ from eq. (12)–(13); A_xx = −w.
        let cut = CutParams::benchmark(1.0, Milling::Up);
        for k in 0..60 {
            let phi = -1.0 + k as f64 * 0.13;
            let e = 1e-5;
            let (a, b) = (
                matrix_antiderivative(&cut, phi - e),
                matrix_antiderivative(&cut, phi + e),
            );
            let m = directional_matrix(&cut, phi);
            for i in 0..4 {
                let num = (b[i] - a[i]) / (2.0 * e);
                assert!((num - m[i]).abs() < 1e-6 * cut.kt_n_per_m2, "{phi} [{i}]");
            }
            let w = crate::chatter::engagement::directional_factor(&cut, phi);
            assert!((m[0] + w).abs() < 1e-6 * cut.kt_n_per_m2);
        }
        let (a, b) = (0.3, 0.9);
        let cut = CutParams::benchmark(0.5, Milling::Down);
        assert!((mean_matrix(&cut, a, b)[0] + mean_factor(&cut, a, b)).abs() < 1e-3);
    }

    /// With the mode in X only, the 2-DOF solver is the 1-DOF one.
    #[test]
    fn x_alone_is_the_one_dof_model() {
        let modal = ModalParams::benchmark();
        let modes = ToolModes::new(Some(modal), None).unwrap();
        let opts = SdOptions::default();
        for (a, mode, rpm) in [
            (1.0, Milling::Down, 10_000.0),
            (0.1, Milling::Up, 19_000.0),
            (0.25, Milling::Up, 16_000.0),
        ] {
            let cut = CutParams::benchmark(a, mode);
            let one = critical_depth(&modal, &cut, rpm, &opts).unwrap();
            let two = critical_depth(&modes, &cut, rpm, &opts).unwrap();
            assert!(
                (one.depth_m - two.depth_m).abs() < 1e-5 * one.depth_m,
                "{a} {mode:?} {rpm}: {} vs {}",
                one.depth_m,
                two.depth_m
            );
            assert_eq!(one.crossing, two.crossing);
        }
    }

    /// Four teeth in a slot: `A = [−K_R, −K_T; K_T, −K_R]` constant, so with equal
    /// modes in X and Y the delay equation is autonomous, and on its stability
    /// boundary `D(ω) = k − mω² + icω` satisfies `D = b λ (1 − e^{−iωτ})` for an
    /// eigenvalue `λ = −K_R ± iK_T` of `A`: with `Z = D/λ`, `Re Z > 0`,
    /// `ωτ = π − 2 arg Z + 2πk` and `b = |Z| / (2 sin(ωτ/2))` (D-subdivision).
    #[test]
    fn four_tooth_slot_matches_the_exact_two_dof_boundary() {
        let modal = ModalParams::benchmark();
        let modes = ToolModes::new(Some(modal), Some(modal)).unwrap();
        let mut cut = CutParams::benchmark(1.0, Milling::Down);
        cut.teeth = 4;
        let (k, m) = (modal.stiffness(), modal.mass_kg);
        let c = 2.0 * modal.damping_ratio * modal.omega_n() * m;
        // On the boundary at ω (Re Z > 0): ωτ = π − 2 arg Z + 2πk, b = |Z|/(2|sin(ωτ/2)|).
        let boundary = |w: f64, lam: Complex<f64>| {
            let zc = Complex::new(k - m * w * w, c * w) / lam;
            let th = PI - 2.0 * zc.im.atan2(zc.re);
            (zc.re > 0.0, th, zc.norm() / (2.0 * (0.5 * th).sin().abs()))
        };
        let exact = |rpm: f64| {
            let tau = 60.0 / (4.0 * rpm);
            let mut best = f64::INFINITY;
            for lam in [
                Complex::new(-cut.kr_n_per_m2, cut.kt_n_per_m2),
                Complex::new(-cut.kr_n_per_m2, -cut.kt_n_per_m2),
            ] {
                for lobe in 0..40 {
                    // τ(ω) on lobe k crosses the target: scan, then bisect.
                    let f = |w: f64| {
                        let (ok, th, _) = boundary(w, lam);
                        (ok, (th + 2.0 * PI * lobe as f64) / w - tau)
                    };
                    let n = 20_000;
                    let at = |i: usize| modal.omega_n() * (0.5 + 2.5 * i as f64 / n as f64);
                    for i in 0..n {
                        let (w0, w1) = (at(i), at(i + 1));
                        let ((ok0, f0), (ok1, f1)) = (f(w0), f(w1));
                        if !(ok0 && ok1) || f0.signum() == f1.signum() {
                            continue;
                        }
                        let (mut lo, mut hi, mut flo) = (w0, w1, f0);
                        for _ in 0..60 {
                            let mid = 0.5 * (lo + hi);
                            let fm = f(mid).1;
                            if fm.signum() == flo.signum() {
                                lo = mid;
                                flo = fm;
                            } else {
                                hi = mid;
                            }
                        }
                        best = best.min(boundary(0.5 * (lo + hi), lam).2);
                    }
                }
            }
            best
        };
        let opts = SdOptions {
            steps: 80,
            ..Default::default()
        };
        for rpm in [5000.0, 8000.0, 12_000.0] {
            let want = exact(rpm);
            let got = critical_depth(&modes, &cut, rpm, &opts).unwrap().depth_m;
            assert!(
                (got - want).abs() < 3e-3 * want,
                "{rpm}: {got} vs exact {want}"
            );
        }
    }

    /// Where a flip lobe's real multipliers meet (the default tool, 10.96 kHz, ζ 0.02,
    /// in a slot of Al7075 at S9939 with the edge force's pulse at 0.0073 mm a tooth:
    /// FreeCAD's feed, docs/cutting.md) the dominant multiplier is ill-conditioned: a
    /// perturbation of `Ψ` at the level of rounding moves it by orders of magnitude more
    /// (`√ε` for a pair about to meet). Its modulus is then known to no better than that
    /// spread by any floating-point method, and the Arnoldi iteration, which asked it to
    /// settle to 1e-9 before session 35, ran to hundreds of vectors (5 s a critical depth
    /// at steps 20) chasing rounding. Checked here: the spread (the dense eigensolve of `Ψ`
    /// against that of `Ψ` with each entry perturbed by up to 1e-13 of itself: 4–10e-7,
    /// a condition of about ten million), the Arnoldi modulus
    /// within that spread of the dense one (measured 0.5–1.1e-6 apart: about one spread),
    /// and found in a small space (18 vectors), where the 1e-9 rule's spaces (hundreds of
    /// vectors at one depth at least) give the same modulus to 1e-7.
    #[test]
    fn a_nearly_defective_multiplier_is_found_to_its_conditioning_in_a_small_space() {
        use crate::chatter::semi_discretization::{arnoldi_sized, dominant_eigenvalue};

        let m = ModalParams::new(0.001237, 10957.1, 0.02).unwrap();
        let modes = ToolModes::new(Some(m), Some(m)).unwrap();
        let mut cut = CutParams::benchmark(1.0, Milling::Down);
        cut.kt_n_per_m2 = 767e6;
        cut.kr_n_per_m2 = 168.8e6;
        cut.diameter_m = 0.006;
        let cut = cut.with_edge_force(27.7e3, 26.6e3, 0.0073e-3).unwrap();
        let rpm = 9939.0;
        let steps = 6;
        let grid = PeriodGrid::new(&m, &cut, rpm, steps).unwrap();
        let crit = critical_depth(
            &modes,
            &cut,
            rpm,
            &SdOptions {
                steps,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(crit.crossing, crate::chatter::Crossing::Flip);
        let mut old_sizes = Vec::new();
        for f in [0.995, 1.0, 1.02] {
            let op = Monodromy2::new(&modes, &cut, &grid, f * crit.depth_m);
            let psi = op.dense();
            let dense = dominant_eigenvalue(psi.clone()).unwrap().norm();
            // A deterministic pseudo-random perturbation of every entry by up to 1e-13 of
            // itself (a few hundred times its rounding).
            let mut seed = 0x2545_f491_4f6c_dd1d_u64;
            let bumped = psi.map(|v| {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                v * (1.0 + 2e-13 * ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5))
            });
            let spread = (dominant_eigenvalue(bumped).unwrap().norm() - dense).abs();
            let (mu, size) = arnoldi_sized(&op, MODULUS_SETTLED).unwrap();
            assert!(
                spread > 1e-8,
                "{f}: the multiplier is well conditioned here ({spread:e})"
            );
            assert!(
                (mu.norm() - dense).abs() < 10.0 * spread,
                "{f}: Arnoldi {} against dense {dense} (spread {spread:e})",
                mu.norm()
            );
            assert!(size <= 30, "{f}: {size} vectors");
            // the 1e-9 rule's longer spaces buy nothing: the same modulus to the new rule's
            let (old, old_size) = arnoldi_sized(&op, 1e-9).unwrap();
            assert!(
                (old.norm() - mu.norm()).abs() < MODULUS_SETTLED,
                "{f}: 1e-9 rule {} in {old_size} vectors against {}",
                old.norm(),
                mu.norm()
            );
            old_sizes.push(old_size);
        }
        // (and at one depth of the three at least it chased the rounding for hundreds)
        assert!(old_sizes.iter().any(|&k| k > 300), "{old_sizes:?}");
    }
}
