//! The tool's structural mode — the seed's eq. (14) read as the tool-side
//! oscillator (DESIGN.md) — integrated exactly over a step. One model for the
//! job's cutting process (`compliance.model: modal`, sub-stepped) and for the
//! chatter analysis ([`crate::chatter`]: its time-domain simulation steps a
//! [`ToolMode`], its semi-discretization uses [`oscillator_maps`] with the
//! cutting stiffness added).
//!
//! `m_f q̈ + c_f q̇ + k_f q = F` along one axis, with `F` the cutting force on
//! the tool (the plant's `−Ft`, see `plant.rs`: the same oscillator, but the
//! servo tick is too coarse for the tooth-passing force, so the cutting
//! process owns the sub-stepped copy that sets the tool–workpiece
//! displacement `p = x_sled + q`).
//!
//! # Exact step
//! With `z = [q, q̇]`, `ż = A z + B F`, `A = [[0, 1], [−k/m, −c/m]]`,
//! `B = [0, g]` (`g = 1/m` for a force input), and `F` linear over the step `δ`
//! from `F0` to `F1` (first-order hold), `z⁺ = Φ z + Γ0 F0 + Γ1 (F1 − F0)`
//! with `Φ = e^{Aδ}`, `Γ0 = ∫₀^δ e^{As} ds B`, `Γ1 = (1/δ)∫₀^δ e^{As}(δ − s) ds B`:
//! the blocks of one Van Loan exponential, [`crate::discretize::foh_blocks`]
//! (the helper the axis plant uses too). `k/m` may be negative (a cutting
//! force that softens the mode); the exponential does not care.
//!
//! The cutting force depends on the present deflection, so holding the
//! force computed at the start of the sub-step would delay that feedback by
//! `δ/2` on average — a spurious negative damping `≈ k_c δ/2` (`k_c = b K`
//! the cutting stiffness), larger than the structural damping of a lightly
//! damped tool. The cutting process therefore predicts with `F0`, evaluates
//! `F1` at the predicted point and corrects with the ramp (Heun), which is
//! second order in `δ` and adds no such damping.

use crate::discretize::foh_blocks;
use nalgebra::{DMatrix, Matrix2, Vector2};

/// `(Φ, Γ0, Γ1)` of `q̈ + (c/m) q̇ + (k/m) q = g u` over a step `h` with a
/// first-order hold on `u` (see the module documentation).
pub fn oscillator_maps(
    stiffness_per_mass: f64,
    damping_per_mass: f64,
    input_gain: f64,
    h: f64,
) -> (Matrix2<f64>, Vector2<f64>, Vector2<f64>) {
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -stiffness_per_mass, -damping_per_mass]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, input_gain]);
    let (phi, g0, g1) = foh_blocks(&a, &b, h);
    (
        Matrix2::new(phi[(0, 0)], phi[(0, 1)], phi[(1, 0)], phi[(1, 1)]),
        Vector2::new(g0[0], g0[1]),
        Vector2::new(g1[0], g1[1]),
    )
}

/// One mode, stepped by a fixed `δ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolMode {
    phi: Matrix2<f64>,
    gamma: Vector2<f64>,
    gamma1: Vector2<f64>,
    /// `[q, q̇]`, m and m/s.
    pub z: Vector2<f64>,
}

impl ToolMode {
    /// Mode with mass `m` (kg), stiffness `k` (N/m), damping `c` (N·s/m),
    /// sub-step `delta` (s); at rest. Parameters already validated.
    pub fn new(m: f64, k: f64, c: f64, delta: f64) -> Self {
        let (phi, gamma, gamma1) = oscillator_maps(k / m, c / m, 1.0 / m, delta);
        ToolMode {
            phi,
            gamma,
            gamma1,
            z: Vector2::zeros(),
        }
    }

    /// The mode of the chatter analysis (`m`, `f_n`, `ζ`) stepped by `delta`.
    pub fn from_modal(modal: &crate::chatter::ModalParams, delta: f64) -> Self {
        let k = modal.stiffness();
        let c = 2.0 * modal.damping_ratio * modal.omega_n() * modal.mass_kg;
        Self::new(modal.mass_kg, k, c, delta)
    }

    /// The free-motion map `Φ = e^{Aδ}`.
    pub fn phi(&self) -> Matrix2<f64> {
        self.phi
    }

    /// Deflection `q`, m.
    #[inline]
    pub fn deflection(&self) -> f64 {
        self.z[0]
    }

    /// Advance one sub-step with the force `f` (N) held.
    #[inline]
    pub fn step(&mut self, f: f64) {
        self.z = self.phi * self.z + self.gamma * f;
    }

    /// State after one sub-step with the force ramping `f0 → f1` (not applied).
    #[inline]
    pub fn peek_foh(&self, f0: f64, f1: f64) -> Vector2<f64> {
        self.phi * self.z + self.gamma * f0 + self.gamma1 * (f1 - f0)
    }

    /// State after one sub-step from `z` with the force ramping `f0 → f1`.
    #[inline]
    pub fn advance(&self, z: &Vector2<f64>, f0: f64, f1: f64) -> Vector2<f64> {
        self.phi * z + self.gamma * f0 + self.gamma1 * (f1 - f0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Free vibration from q(0) = q0: q(t) = q0 e^{−ζωt}(cos ω_d t + ζ/√(1−ζ²) sin ω_d t);
    /// a held force F settles at F/k.
    #[test]
    fn free_vibration_and_static_deflection_match_closed_form() {
        let (m, fn_hz, zeta) = (0.03993, 922.0, 0.011);
        let w = 2.0 * std::f64::consts::PI * fn_hz;
        let (k, c) = (m * w * w, 2.0 * zeta * m * w);
        let dt = 2.5e-5;
        let mut md = ToolMode::new(m, k, c, dt);
        md.z = Vector2::new(1e-5, 0.0);
        let wd = w * (1.0 - zeta * zeta).sqrt();
        for n in 1..=4000 {
            md.step(0.0);
            let t = n as f64 * dt;
            let q = 1e-5
                * (-zeta * w * t).exp()
                * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin());
            assert!(
                (md.deflection() - q).abs() < 1e-15 + 1e-11 * q.abs().max(1e-5),
                "t={t}"
            );
        }
        let mut md = ToolMode::new(m, k, c, dt);
        for _ in 0..200_000 {
            md.step(50.0);
        }
        assert!((md.deflection() - 50.0 / k).abs() < 1e-9 * 50.0 / k);
        // A ramp F = s t from rest: q̈ + 2ζω q̇ + ω² q = s t/m has the particular
        // solution q = (s/k)(t − 2ζ/ω); after the transient decays, q tracks it.
        let mut md = ToolMode::new(m, k, c, dt);
        let s = 1e4; // N/s
        let n = 200_000;
        for i in 0..n {
            md.z = md.peek_foh(s * i as f64 * dt, s * (i + 1) as f64 * dt);
        }
        let t = n as f64 * dt;
        let q = s / k * (t - 2.0 * zeta / w);
        assert!(
            (md.deflection() - q).abs() < 1e-9 * q,
            "{} vs {q}",
            md.deflection()
        );
    }

    #[test]
    fn constant_input_reaches_the_static_deflection() {
        // A long step with u = 1: x → 1/κ, ẋ → 0.
        let (phi, g0, _) = oscillator_maps(4.0, 1.0, 1.0, 50.0);
        let y = phi * Vector2::new(0.0, 0.0) + g0;
        assert!((y[0] - 0.25).abs() < 1e-9 && y[1].abs() < 1e-9, "{y}");
    }

    #[test]
    fn undamped_free_motion_is_a_rotation() {
        let (phi, _, _) = oscillator_maps(1.0, 0.0, 1.0, 0.3);
        assert!((phi[(0, 0)] - 0.3f64.cos()).abs() < 1e-14);
        assert!((phi[(0, 1)] - 0.3f64.sin()).abs() < 1e-14);
    }
}
