//! Which teeth cut when, and the directional factor of the cutting force.
//!
//! # Directional factor
//!
//! A tooth at angle `φ` (measured so that it removes a chip `h = f_z sin φ`,
//! eq. 13 of the seed) feels the tangential and radial forces of eq. (12),
//! `F_t = K_t b h`, `F_r = K_r b h`. Projected on the feed direction `x`, with
//! the tangential force opposing the rotation and the radial force pushing the
//! tool away from the work,
//!
//! ```text
//! F_x = −F_t cos φ − F_r sin φ = −b h (K_t cos φ + K_r sin φ).
//! ```
//!
//! With the regenerative chip `h = (f_z + x(t) − x(t − τ)) sin φ` the force of
//! all teeth is `F_x = −b w(t) (f_z + x(t) − x(t − τ))`, where the
//! *directional factor*
//!
//! ```text
//! w(t) = Σ_j g(φ_j) sin φ_j (K_t cos φ_j + K_r sin φ_j),   φ_j = Ω t + 2π j / N,
//! ```
//!
//! and `g(φ) = 1` while `φ mod 2π ∈ [φ_en, φ_ex]` (the tooth is in the cut),
//! else 0. `w` has the tooth period `τ = 2π/(N Ω)`; in the tooth-period angle
//! `ψ = Ω t ∈ [0, 2π/N)` it is piecewise smooth, with jumps only where a tooth
//! enters or leaves the cut.
//!
//! # Exact averages
//!
//! Both the semi-discretization and the time-domain simulation use the
//! average of `w` over a small interval. One tooth's factor has the
//! antiderivative
//!
//! ```text
//! W(φ) = K_t sin²φ / 2 + K_r (φ/2 − sin 2φ / 4),
//! ```
//!
//! valid on the whole real line (`sin φ cos φ` and `sin²φ` are `2π`-periodic),
//! so `∫ g w dφ` over any angle range is a sum of differences of `W` over the
//! pieces of the range that overlap the windows `[φ_en + 2πk, φ_ex + 2πk]`.

use std::f64::consts::PI;

use super::params::CutParams;
use crate::cutting::force::{process_damping_force, tooth_force};
use crate::cutting::regeneration::chip_thickness;

/// One tooth's directional factor `sin φ (K_t cos φ + K_r sin φ)` at the
/// immersion angle `φ`, N/m², built from the job's own model: the tooth at
/// `θ = π/2 − φ` (M3, feed +x) with a unit advance along x cuts the chip
/// `h = sin φ` (eq. 13, [`chip_thickness`]) and feels `F_x` per unit `b h`
/// from eq. (12) ([`tooth_force`]); `w = −F_x · h`. [`antiderivative`] is its
/// closed-form integral (a test checks one against the other).
pub fn directional_factor(cut: &CutParams, phi: f64) -> f64 {
    let theta = 0.5 * PI - phi;
    let (s, c) = theta.sin_cos();
    let h = chip_thickness([1.0, 0.0], c, s);
    let f = tooth_force(&cut.material(), 1.0, 1.0, c, s, -1.0, false);
    -f[0] * h
}

/// Antiderivative `W(φ)` of one tooth's directional factor.
fn antiderivative(cut: &CutParams, phi: f64) -> f64 {
    let s = phi.sin();
    cut.kt_n_per_m2 * 0.5 * s * s + cut.kr_n_per_m2 * (0.5 * phi - 0.25 * (2.0 * phi).sin())
}

/// One tooth's process-damping matrix `n nᵀ` per unit `C b / V_c` at the
/// immersion angle `φ` (row-major `[xx, xy, yx, yy]`), from the job's model:
/// the tooth at `θ = π/2 − φ` (M3, feed +x) with a unit velocity along x (or y)
/// feels `−D e_x` (or `−D e_y`) from
/// [`process_damping_force`](crate::cutting::force::process_damping_force).
/// With `n = (sin φ, cos φ)`, `D = [s², sc; sc, c²]`; [`damping_antiderivative`]
/// is its closed-form integral (a test checks one against the other).
pub fn damping_matrix(phi: f64) -> [f64; 4] {
    let theta = 0.5 * PI - phi;
    let (s, c) = theta.sin_cos();
    let fx = process_damping_force(1.0, 1.0, c, s, [1.0, 0.0]);
    let fy = process_damping_force(1.0, 1.0, c, s, [0.0, 1.0]);
    [-fx[0], -fy[0], -fx[1], -fy[1]]
}

/// Antiderivatives in `φ` of the entries of [`damping_matrix`]:
/// `∫s² = φ/2 − sin 2φ/4`, `∫sc = s²/2`, `∫c² = φ/2 + sin 2φ/4` (`s = sin φ`).
pub fn damping_antiderivative(phi: f64) -> [f64; 4] {
    let s = phi.sin();
    let sc = 0.5 * s * s;
    let q = 0.25 * (2.0 * phi).sin();
    [0.5 * phi - q, sc, sc, 0.5 * phi + q]
}

/// `∫_α^β g(φ) F(φ) dφ` for one tooth (`α ≤ β`) of an `N`-entry function whose
/// antiderivative is `anti`, over the pieces of the range inside the windows
/// `[φ_en + 2πk, φ_ex + 2πk]` (valid for `2π`-periodic integrands, whose
/// antiderivatives are then exact on the whole line piece by piece).
pub fn tooth_integral<const N: usize>(
    cut: &CutParams,
    alpha: f64,
    beta: f64,
    anti: impl Fn(f64) -> [f64; N],
) -> [f64; N] {
    let (en, ex) = cut.engagement_angles();
    let two_pi = 2.0 * PI;
    let k_lo = ((alpha - ex) / two_pi).floor() as i64;
    let k_hi = ((beta - en) / two_pi).ceil() as i64;
    let mut sum = [0.0; N];
    for k in k_lo..=k_hi {
        let lo = alpha.max(en + two_pi * k as f64);
        let hi = beta.min(ex + two_pi * k as f64);
        if hi > lo {
            let (a, b) = (anti(lo), anti(hi));
            for i in 0..N {
                sum[i] += b[i] - a[i];
            }
        }
    }
    sum
}

/// [`tooth_integral`] of `anti` summed over all teeth, over the tooth-period
/// angles `[ψ_a, ψ_b]`.
fn teeth_integral<const N: usize>(
    cut: &CutParams,
    psi_a: f64,
    psi_b: f64,
    anti: impl Fn(f64) -> [f64; N],
) -> [f64; N] {
    let delta = pitch(cut);
    let mut sum = [0.0; N];
    for j in 0..cut.teeth {
        let shift = j as f64 * delta;
        let t = tooth_integral(cut, psi_a + shift, psi_b + shift, &anti);
        for i in 0..N {
            sum[i] += t[i];
        }
    }
    sum
}

/// Mean over the tooth-period angles `[ψ_a, ψ_b]` (`ψ_a < ψ_b`) of a 4-entry
/// per-tooth function summed over all teeth ([`tooth_integral`] of `anti`).
pub fn mean_over_teeth4(
    cut: &CutParams,
    psi_a: f64,
    psi_b: f64,
    anti: impl Fn(f64) -> [f64; 4],
) -> [f64; 4] {
    let inv = 1.0 / (psi_b - psi_a);
    teeth_integral(cut, psi_a, psi_b, anti).map(|v| v * inv)
}

/// Mean of the process-damping matrix `Σ_j g(φ_j) n_j n_jᵀ` (all teeth,
/// dimensionless, row-major) over the tooth-period angles `[ψ_a, ψ_b]`.
pub fn mean_damping_matrix(cut: &CutParams, psi_a: f64, psi_b: f64) -> [f64; 4] {
    mean_over_teeth4(cut, psi_a, psi_b, damping_antiderivative)
}

/// Tooth-pitch angle `Δ = 2π / N`, rad.
pub fn pitch(cut: &CutParams) -> f64 {
    2.0 * PI / cut.teeth as f64
}

/// Mean of the directional factor `w` over the tooth-period angles
/// `[ψ_a, ψ_b]` (all teeth summed), N/m². `ψ_a < ψ_b`.
pub fn mean_factor(cut: &CutParams, psi_a: f64, psi_b: f64) -> f64 {
    teeth_integral(cut, psi_a, psi_b, |phi| [antiderivative(cut, phi)])[0] / (psi_b - psi_a)
}

/// Average directional factor over a whole tooth period,
/// `h₀ = (N / 2π) ∫_{φ_en}^{φ_ex} sin φ (K_t cos φ + K_r sin φ) dφ` — the
/// coefficient of the zeroth-order (Altintas–Budak) approximation.
pub fn average_factor(cut: &CutParams) -> f64 {
    mean_factor(cut, 0.0, pitch(cut))
}

/// Mean of `|w|`-like magnitude `sin φ (K_t |cos φ| + K_r sin φ)` over a tooth
/// period: a positive scale of the cutting stiffness per unit depth, used only
/// to size the depth scan (midpoint rule, 256 points).
pub fn magnitude_scale(cut: &CutParams) -> f64 {
    let (en, ex) = cut.engagement_angles();
    let n = 256;
    let h = (ex - en) / n as f64;
    let mut sum = 0.0;
    for i in 0..n {
        let phi = en + (i as f64 + 0.5) * h;
        sum += phi.sin() * (cut.kt_n_per_m2 * phi.cos().abs() + cut.kr_n_per_m2 * phi.sin());
    }
    sum * h * cut.teeth as f64 / (2.0 * PI)
}

/// One end of a tooth's cut where the chip is zero, and its edge-force jump.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArcEndJump {
    /// Where in the tooth period a tooth passes that end, rad (`0 <= ψ < Δ`).
    pub psi: f64,
    /// `½ e(φ₀) n(φ₀)ᵀ / (f_z |cos φ₀|)`, N/m² per unit depth (row-major
    /// `[xx, xy, yx, yy]`): over the pass the teeth's force changes by the
    /// impulse `(b/Ω) J Δ` (N·s) for an advance `Δ = u(t) − u(t − τ)` of the tool.
    pub matrix: [f64; 4],
}

/// The describing-function gain of the edge force's end-of-cut pulse (see
/// [`arc_end_jumps`]): the end of the cut can only move inwards, so half of a
/// vibration's advance moves it.
pub const ARC_END_GAIN: f64 = 0.5;

/// The edge force's jumps at the ends of the cut where the chip is zero.
///
/// # Derivation
/// A tooth cuts while its chip is positive and, while it cuts, feels the edge
/// force `b e(φ)` of eq. (12) (`F_T = K_Te b`, `F_R = K_Re b`, read off
/// [`tooth_force`] of [`CutParams::edge_material`] at a unit chip). With the
/// tool advanced by `Δ_k = u(t) − u(t − kτ)` since the tooth `k` periods
/// earlier, that tooth left the surface `h_k(φ) = k f_z sin φ + n(φ)·Δ_k`
/// away (eq. 13, `n = (sin φ, cos φ)`), and the chip is the least of them
/// (the model's, with all of them; the job keeps four tooth periods, `REGEN_PERIODS`,
/// and its height map). At an end `φ₀`
/// of the cut where `sin φ₀ = 0` — up milling's entry at 0, down milling's
/// exit at π, both in a slot — `h_k ≈ k f_z |cos φ₀| s + n·Δ_k` for the angle
/// `s` into the cut, so the cut starts at `s = max_k(−n·Δ_k / (k f_z |cos φ₀|))`,
/// and the edge force acts `s / Ω` seconds less. The teeth long ago
/// (`k → ∞`, `Δ_k` bounded) make that `max(0, ·)`: the nominal path has swept
/// everything outside the cut, so the vibration can delay the end but never
/// advance it. To first order the last tooth's surface decides
/// (`−n·Δ₁/f_z` is the largest of the terms for a vibration near a tooth
/// period's half wave, the chatter lobes' phase: there `Δ₂ ≈ 0`, exactly so
/// for a flip), and the force of the pass changes by the impulse
///
/// ```text
/// ΔI = (b / Ω) · e(φ₀) · min(0, n(φ₀)·Δ₁) / (f_z |cos φ₀|),
/// ```
///
/// a half-wave rectifier of the advance. A sinusoid `X cos θ` through it has
/// the fundamental `X/2 · cos θ` (and a mean that only shifts the static
/// force), so the linear model carries the pulse with the describing-function
/// gain [`ARC_END_GAIN`] `= 1/2`: `ΔI = (b/Ω) J Δ₁`,
/// `J = ½ e nᵀ / (f_z |cos φ₀|)`, a Dirac pulse of `A(t)` (the shearing force
/// is zero there with the chip and adds nothing first-order). A flip's
/// alternating advance (`±X` at the teeth) through the rectifier is
/// `0, −X, 0, −X`: its alternating part is again `X/2`.
///
/// The other end of a partial cut lies on the stock's wall, not on an earlier
/// tooth's surface: it moves with the tool's deflection, not with `Δ`, by
/// `u/(R sin φ)`, and carries `b (K h + K_e)`. Against the pulse above that is
/// `≈ (f_z/R)(K f_z/K_E + 1/sin φ_wall)` (about 0.04 at a/D 0.25 and 0.05 mm a
/// tooth on a Ø6 mm tool, unbounded as a/D → 1, where the lobes therefore jump
/// from one zero-chip end to a slot's two), left out, as the classical lobes
/// leave out the shear's jump there. Empty without an edge
/// force ([`CutParams::has_edge_force`]).
pub fn arc_end_jumps(cut: &CutParams) -> Vec<ArcEndJump> {
    if !cut.has_edge_force() {
        return Vec::new();
    }
    let (en, ex) = cut.engagement_angles();
    let delta = pitch(cut);
    let edge = cut.edge_material();
    let mut out: Vec<ArcEndJump> = Vec::new();
    for phi0 in [en, ex] {
        let slope = phi0.cos().abs();
        if phi0.sin().abs() > 1e-9 || slope < 0.5 {
            continue; // the wall's end: the chip is not zero there
        }
        let theta = 0.5 * PI - phi0;
        let (s, c) = theta.sin_cos();
        let n = [
            chip_thickness([1.0, 0.0], c, s),
            chip_thickness([0.0, 1.0], c, s),
        ];
        let e = tooth_force(&edge, 1.0, 1.0, c, s, -1.0, false);
        let k = ARC_END_GAIN / (cut.feed_per_tooth_m * slope);
        let matrix = [
            e[0] * n[0] * k,
            e[0] * n[1] * k,
            e[1] * n[0] * k,
            e[1] * n[1] * k,
        ];
        // (as `segments` rounds its breakpoints: within 1e-12 Δ of either end is ψ = 0)
        let mut psi = phi0.rem_euclid(delta);
        if psi <= 1e-12 * delta || psi >= delta * (1.0 - 1e-12) {
            psi = 0.0;
        }
        match out
            .iter_mut()
            .find(|j| (j.psi - psi).abs() <= 1e-12 * delta)
        {
            Some(j) => {
                for (a, b) in j.matrix.iter_mut().zip(matrix) {
                    *a += b;
                }
            }
            None => out.push(ArcEndJump { psi, matrix }),
        }
    }
    out
}

/// The jumps' mean over a tooth period, `Σ J / Δ` (N/m², row-major): what the
/// zero-order solution adds to `A₀` (a pulse `(b/Ω) J Δ` once a tooth period
/// `τ = Δ/Ω` is the mean force `b (J/Δ) Δ`).
pub fn arc_end_mean(cut: &CutParams) -> [f64; 4] {
    let delta = pitch(cut);
    let mut sum = [0.0; 4];
    for j in arc_end_jumps(cut) {
        for (a, b) in sum.iter_mut().zip(j.matrix) {
            *a += b / delta;
        }
    }
    sum
}

/// A piece of the tooth period between two consecutive entry/exit events.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Start angle in the tooth period, rad (`0 <= start < end <= Δ`).
    pub start: f64,
    /// End angle, rad.
    pub end: f64,
    /// Whether at least one tooth cuts during the segment.
    pub engaged: bool,
}

/// Splits the tooth period `[0, Δ)` at the angles where some tooth enters or
/// leaves the cut. Every tooth's window boundary `φ_en + 2πk − jΔ` reduces to
/// `φ_en mod Δ` (2π is a multiple of Δ), so two breakpoints suffice.
pub fn segments(cut: &CutParams) -> Vec<Segment> {
    let delta = pitch(cut);
    let (en, ex) = cut.engagement_angles();
    let tol = 1e-12 * delta;
    let mut cuts = vec![0.0, delta];
    for b in [en, ex] {
        let r = b.rem_euclid(delta);
        if r > tol && r < delta - tol {
            cuts.push(r);
        }
    }
    cuts.sort_by(|a, b| a.partial_cmp(b).unwrap());
    cuts.dedup_by(|a, b| (*a - *b).abs() <= tol);
    cuts.windows(2)
        .map(|w| {
            let mid = 0.5 * (w[0] + w[1]);
            let engaged = (0..cut.teeth).any(|j| {
                let phi = (mid + j as f64 * delta).rem_euclid(2.0 * PI);
                phi > en && phi < ex
            });
            Segment {
                start: w[0],
                end: w[1],
                engaged,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chatter::params::Milling;

    #[test]
    fn antiderivative_integrates_the_tooth_force_model() {
        // W' = w: central differences of the closed form against eq. (12)–(13).
        let cut = CutParams::benchmark(1.0, Milling::Up);
        for k in 0..60 {
            let phi = -1.0 + k as f64 * 0.13;
            let d = 1e-5;
            let num = (antiderivative(&cut, phi + d) - antiderivative(&cut, phi - d)) / (2.0 * d);
            let w = directional_factor(&cut, phi);
            assert!(
                (num - w).abs() < 1e-6 * cut.kt_n_per_m2,
                "{phi}: {num} vs {w}"
            );
        }
    }

    #[test]
    fn damping_antiderivative_integrates_the_flank_force_model() {
        // D' of the closed form against n nᵀ read off process_damping_force; in a
        // four-tooth slot two teeth at φ and φ + π/2 cut at any time, so the mean
        // of Σ g n nᵀ is the identity.
        for k in 0..60 {
            let phi = -1.0 + k as f64 * 0.13;
            let d = 1e-5;
            let (a, b) = (
                damping_antiderivative(phi - d),
                damping_antiderivative(phi + d),
            );
            let m = damping_matrix(phi);
            let (s, c) = phi.sin_cos();
            let want = [s * s, s * c, s * c, c * c];
            for i in 0..4 {
                assert!(
                    ((b[i] - a[i]) / (2.0 * d) - m[i]).abs() < 1e-8,
                    "{phi} [{i}]"
                );
                assert!((m[i] - want[i]).abs() < 1e-15, "{phi} [{i}]");
            }
        }
        let mut cut = CutParams::benchmark(1.0, Milling::Down);
        cut.teeth = 4;
        for i in 0..20 {
            let a = i as f64 * 0.07;
            let m = mean_damping_matrix(&cut, a, a + 0.01);
            for (v, want) in m.iter().zip([1.0, 0.0, 0.0, 1.0]) {
                assert!((v - want).abs() < 1e-9, "{a}: {m:?}");
            }
        }
    }

    #[test]
    fn slotting_with_four_teeth_has_a_constant_factor() {
        // Two of four teeth cut at any time in a slot: sin²ψ + cos²ψ = 1 and
        // the K_t terms cancel, so w = N K_r / 4 exactly.
        let mut cut = CutParams::benchmark(1.0, Milling::Down);
        cut.teeth = 4;
        let expected = 4.0 * cut.kr_n_per_m2 / 4.0;
        for i in 0..20 {
            let a = i as f64 * 0.07;
            let w = mean_factor(&cut, a, a + 0.01);
            assert!((w - expected).abs() < 1e-6 * expected, "{w} vs {expected}");
        }
    }

    #[test]
    fn average_factor_matches_closed_form_for_a_slot() {
        // N K_r / 4 for any N in a full-immersion cut (eq. of Altintas–Budak).
        let cut = CutParams::benchmark(1.0, Milling::Up);
        assert!((average_factor(&cut) - 1e8).abs() < 1e-3);
    }

    /// The jump against the job's own force law integrated over a tooth pass:
    /// one tooth of a cut with only the edge terms, its chip the least of the
    /// surfaces every tooth before it left, `k f_z sin φ + n·Δ` with the tool
    /// advanced by `Δ` since all of them (eq. 13, [`chip_thickness`]; the wall's
    /// end of a partial cut held where the stock is), the force of
    /// [`tooth_force`] wherever the chip is positive, summed by the midpoint rule
    /// on a fine angle grid. An advance into the chip moves no end (the older
    /// surfaces hold it), one out of it delays the end by `n·Δ/f_z`; the central
    /// difference `∂I/∂Δ` is the mean of the two sides, the jump's `J / Ω` per
    /// unit depth with its gain ½, at the zero-chip ends of up milling, down
    /// milling and a slot. This checks the jump's arithmetic (the `1/(f_z |cos φ₀|)`,
    /// the sign, which ends count, a slot's two ends adding at ψ = 0) on the
    /// rectifier's model: infinite memory and a static advance. The gain itself
    /// rests on the job (`cutting::tests`, the edge-force agreement), whose chip
    /// keeps four periods.
    #[test]
    fn arc_end_jump_is_the_edge_force_impulse_of_the_moved_end() {
        let (kte, kre, fz, omega) = (27.7e3, 26.6e3, 4e-5, 2000.0);
        for (a, milling) in [
            (0.25, Milling::Up),
            (0.25, Milling::Down),
            (1.0, Milling::Down),
            (0.5, Milling::Up),
        ] {
            let cut = CutParams::new(2, 767e6, 168.8e6, a, milling)
                .and_then(|c| c.with_edge_force(kte, kre, fz))
                .unwrap();
            let jumps = arc_end_jumps(&cut);
            // Two teeth: both ends of a slot fall at ψ = 0 and add up there.
            assert_eq!(jumps.len(), 1, "{a} {milling:?}");
            assert_eq!(jumps[0].psi, 0.0);
            let (en, ex) = cut.engagement_angles();
            let edge = cut.edge_material();
            // One tooth's impulse per unit depth over its pass, the tool advanced by d.
            let impulse = |d: [f64; 2]| {
                let (lo, hi, m) = (en - 0.1, ex + 0.1, 200_000);
                let step = (hi - lo) / m as f64;
                let mut sum = [0.0; 2];
                for i in 0..m {
                    let phi = lo + (i as f64 + 0.5) * step;
                    let wall = a < 1.0
                        && ((milling == Milling::Up && phi > ex)
                            || (milling == Milling::Down && phi < en));
                    if wall {
                        continue;
                    }
                    let theta = 0.5 * PI - phi;
                    let (s, c) = theta.sin_cos();
                    // k f_z sin φ is least for the last tooth where sin φ > 0 and
                    // for the oldest where sin φ < 0: k = 1 and k → ∞ (10⁹) bound it.
                    let h = [1.0, 2.0, 1e9]
                        .map(|k| chip_thickness([k * fz + d[0], d[1]], c, s))
                        .into_iter()
                        .fold(f64::INFINITY, f64::min);
                    let f = tooth_force(&edge, 1.0, h, c, s, -1.0, false);
                    sum[0] += f[0] * step / omega;
                    sum[1] += f[1] * step / omega;
                }
                sum
            };
            let eps = 1e-7; // 0.25 % of the feed: 400 grid cells of the end's move
            let scale = jumps[0].matrix.iter().fold(0.0f64, |m, v| m.max(v.abs())) / omega;
            for col in 0..2 {
                let (mut dp, mut dm) = ([0.0; 2], [0.0; 2]);
                dp[col] = eps;
                dm[col] = -eps;
                let (ip, im) = (impulse(dp), impulse(dm));
                for row in 0..2 {
                    let num = (ip[row] - im[row]) / (2.0 * eps);
                    let want = jumps[0].matrix[2 * row + col] / omega;
                    assert!(
                        (num - want).abs() < 2e-2 * scale,
                        "{a} {milling:?} [{row}{col}]: {num} vs {want} (scale {scale})"
                    );
                }
            }
        }
        // Six or twelve teeth in down milling: π mod 2π/N rounds to either side of 0,
        // and either is the period's start.
        for teeth in [3, 6, 12] {
            let cut = CutParams::new(teeth, 767e6, 168.8e6, 0.25, Milling::Down)
                .and_then(|c| c.with_edge_force(kte, kre, fz))
                .unwrap();
            let j = arc_end_jumps(&cut);
            let want = if teeth == 3 { PI / 3.0 } else { 0.0 };
            assert_eq!(j.len(), 1);
            assert!((j[0].psi - want).abs() < 1e-12, "{teeth}: {}", j[0].psi);
        }
        // No edge force, no jump; the mean is the jumps' sum over the pitch.
        let plain = CutParams::new(2, 767e6, 168.8e6, 0.25, Milling::Up).unwrap();
        assert!(arc_end_jumps(&plain).is_empty());
        let cut = plain.with_edge_force(kte, kre, fz).unwrap();
        let (j, m) = (arc_end_jumps(&cut)[0].matrix, arc_end_mean(&cut));
        for i in 0..4 {
            assert!((m[i] - j[i] / PI).abs() <= 1e-12 * j[i].abs());
        }
    }

    #[test]
    fn low_immersion_down_milling_has_one_engaged_segment() {
        let cut = CutParams::benchmark(0.05, Milling::Down);
        let segs = segments(&cut);
        let engaged: Vec<_> = segs.iter().filter(|s| s.engaged).collect();
        assert_eq!(engaged.len(), 1);
        let (en, ex) = cut.engagement_angles();
        assert!(((engaged[0].end - engaged[0].start) - (ex - en)).abs() < 1e-12);
    }
}
