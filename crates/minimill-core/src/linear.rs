//! Linear model of one axis for frequency-domain analysis: the plant of
//! [`crate::plant`] with named outputs, its exact zero-order-hold map at the
//! servo rate, and the transfer function of the discrete PID law of
//! [`crate::controller`] (saturation and quantization left out — they are the
//! only nonlinearities of the loop).
//!
//! # States
//! `x = [i, θm, ωm, θs, ωs]` (A, rad, rad/s, rad, rad/s), then the sled
//! `[xs, vs]` (m, m/s) only with `axial.model: elastic` (with a rigid nut
//! those rows copy `r θs`, `r ωs` and are dropped), then the tool-side mode
//! `[q, q̇]` (m, m/s) only with `compliance.model: modal` (without it those
//! plant rows are identically zero and are dropped), so the model is minimal
//! in the mechanical sense.
//!
//! Dry friction (Coulomb, breakaway, Stribeck) and backlash are not in the
//! linear model: it is the drive slipping, the nut in contact, with the
//! viscous friction only.
//!
//! # Inputs
//! `u = [V, Ft]`: terminal voltage (V) and the external (cutting) sled force
//! (N, eq. 11 sign: it opposes positive motion). The constant
//! `sled.load_force_n` only shifts the operating point and is not an input.
//!
//! # Outputs
//! `y = [x_s, x_m, i, v_s, x_t]` with `r = p/2π`:
//! - `x_s`, sled position (m; `r θs` with a rigid nut);
//! - `x_m = r θm`, motor-encoder position (m): the motor angle in sled units,
//!   what a `motor`-mounted encoder reads;
//! - `i`, motor current (A);
//! - `v_s`, sled velocity (m/s; `r ωs` with a rigid nut);
//! - `x_t = x_s + q`, tool point (m): the sled plus the tool-side deflection
//!   (equal to `x_s` unless modal).
//!
//! `D = 0`. The controller's feedback is output [`LinearModel::feedback_output`]:
//! `x_m` for `encoder.mount: motor`, `x_s` for `sled`.
//!
//! # Discrete PID
//! The law of [`crate::controller`] with saturation ignored, in the delay
//! operator `z⁻¹` (`α = 1 − e^{−2π f_c Ts}`, `β = 1 − α`; `α = 1` without filter):
//!
//! ```text
//! I = Ts/(1 − z⁻¹) e,   D = α/(1 − β z⁻¹) · (1 − z⁻¹)/Ts e,
//! C(z) = kp + ki I/e + kd D/e = N(z⁻¹) / [(1 − z⁻¹)(1 − β z⁻¹)],
//! N(z⁻¹) = kp (1 − z⁻¹)(1 − β z⁻¹) + ki Ts (1 − β z⁻¹) + (kd α/Ts)(1 − z⁻¹)².
//! ```
//!
//! The command computed from the reading at tick `k` is applied over
//! `[t_k, t_k+1]` (ZOH, no extra computation delay), so the loop gain is
//! `L(z) = C(z) P_d(z)` with `P_d(z) = C_fb (zI − Φ)⁻¹ Γ_V` the ZOH map of
//! the plant from `V` to the feedback output.

use crate::discretize::Discrete;
use crate::error::{Error, Result};
use crate::params::{AxisParams, ComplianceModel, ControllerParams, EncoderMount};
use crate::plant::{idx, input, Plant, NX};
pub use nalgebra::DMatrix;
use std::f64::consts::PI;

/// State names, in order (the mode states only when modal).
pub const STATES: [&str; NX] = [
    "current",
    "theta_m",
    "omega_m",
    "theta_s",
    "omega_s",
    "x_sled",
    "v_sled",
    "mode_q",
    "mode_qdot",
];
/// Input names, in order.
pub const INPUTS: [&str; 2] = ["voltage", "force"];
/// Output names, in order.
pub const OUTPUTS: [&str; 5] = [
    "position",
    "position_motor",
    "current",
    "velocity",
    "tool_position",
];

/// `ẋ = A x + B u`, `y = C x + D u` of one axis (see the module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearModel {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
    /// Names of the states kept (5, or 7 with a modal tool mode).
    pub states: Vec<&'static str>,
    /// Index into [`OUTPUTS`] of what the encoder measures.
    pub feedback_output: usize,
}

/// Indices of the plant states kept for these parameters.
fn kept_states(p: &AxisParams) -> Vec<usize> {
    let mut k: Vec<usize> = (0..=idx::OMEGA_S).collect();
    if p.axial.elastic() {
        k.extend([idx::X_SLED, idx::V_SLED]);
    }
    if p.compliance.model == ComplianceModel::Modal {
        k.extend([idx::MODE_Q, idx::MODE_QDOT]);
    }
    k
}

/// Output matrix over the full state vector (the sled read from `r θs`,
/// `r ωs` with a rigid nut, whose sled rows are dropped).
fn output_matrix(r: f64, elastic: bool) -> DMatrix<f64> {
    let mut c = DMatrix::<f64>::zeros(OUTPUTS.len(), NX);
    let (xs, xs_scale, vs, vs_scale) = if elastic {
        (idx::X_SLED, 1.0, idx::V_SLED, 1.0)
    } else {
        (idx::THETA_S, r, idx::OMEGA_S, r)
    };
    c[(0, xs)] = xs_scale;
    c[(1, idx::THETA_M)] = r;
    c[(2, idx::CURRENT)] = 1.0;
    c[(3, vs)] = vs_scale;
    c[(4, xs)] = xs_scale;
    c[(4, idx::MODE_Q)] = 1.0;
    c
}

/// Continuous-time linear model of the axis (parameters validated first).
pub fn linear_model(p: &AxisParams) -> Result<LinearModel> {
    p.validate()?;
    let plant = Plant::new(p);
    let keep = kept_states(p);
    let n = keep.len();
    let c_full = output_matrix(plant.r, plant.elastic);
    let cols = [input::VOLTAGE, input::FORCE];
    Ok(LinearModel {
        a: DMatrix::from_fn(n, n, |i, j| plant.a[(keep[i], keep[j])]),
        b: DMatrix::from_fn(n, cols.len(), |i, j| plant.b[(keep[i], cols[j])]),
        c: DMatrix::from_fn(OUTPUTS.len(), n, |i, j| c_full[(i, keep[j])]),
        d: DMatrix::zeros(OUTPUTS.len(), cols.len()),
        states: keep.iter().map(|&k| STATES[k]).collect(),
        feedback_output: match p.encoder.mount {
            EncoderMount::Motor => 1,
            EncoderMount::Sled => 0,
        },
    })
}

/// Exact ZOH map at the servo rate, `x_k+1 = Φ x_k + Γ u_k`, on the states
/// and inputs of [`linear_model`] (Φ, Γ from [`crate::discretize`]).
pub fn zoh_model(p: &AxisParams, servo_rate_hz: f64) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    p.validate()?;
    let ts = crate::closed_loop::check_rate(servo_rate_hz)?;
    let plant = Plant::new(p);
    let d = Discrete::new(&plant, ts)?;
    let keep = kept_states(p);
    let n = keep.len();
    let cols = [input::VOLTAGE, input::FORCE];
    Ok((
        DMatrix::from_fn(n, n, |i, j| d.phi[(keep[i], keep[j])]),
        DMatrix::from_fn(n, cols.len(), |i, j| d.gamma0[(keep[i], cols[j])]),
    ))
}

/// `(N, Q)`: numerator and denominator coefficients of the PID law in powers
/// of `z⁻¹` (`C = (N0 + N1 z⁻¹ + N2 z⁻²)/(Q0 + Q1 z⁻¹ + Q2 z⁻²)`), see the
/// module doc. `ts` is the servo period (s).
pub fn pid_transfer(c: &ControllerParams, ts: f64) -> Result<([f64; 3], [f64; 3])> {
    if !(ts.is_finite() && ts > 0.0) {
        return Err(Error::input(
            "ts",
            format!("must be finite and > 0, got {ts}"),
        ));
    }
    let alpha = if c.derivative_filter_hz > 0.0 {
        1.0 - (-2.0 * PI * c.derivative_filter_hz * ts).exp()
    } else {
        1.0
    };
    let beta = 1.0 - alpha;
    let kd = c.kd * alpha / ts;
    let it = c.ki * ts;
    // kp (1 − (1+β) z⁻¹ + β z⁻²) + it (1 − β z⁻¹) + kd (1 − 2 z⁻¹ + z⁻²)
    let num = [
        c.kp + it + kd,
        -c.kp * (1.0 + beta) - it * beta - 2.0 * kd,
        c.kp * beta + kd,
    ];
    let den = [1.0, -(1.0 + beta), beta];
    Ok((num, den))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::Pid;
    use crate::params::fixtures;

    /// The transfer function, run as a difference equation, reproduces the
    /// controller's own update on an arbitrary (unsaturated) error sequence.
    #[test]
    fn pid_transfer_matches_the_law() {
        let ts = 2e-4;
        let c = ControllerParams {
            kp: 4e4,
            ki: 1e5,
            kd: 400.0,
            kvff: 0.0,
            kaff: 0.0,
            derivative_filter_hz: 300.0,
            ..crate::params::fixtures::axis().controller
        };
        let (n, q) = pid_transfer(&c, ts).unwrap();
        let mut pid = Pid::new(&c, ts, 1e12);
        let e: Vec<f64> = (0..200)
            .map(|k| 1e-5 * ((k as f64) * 0.37).sin() + 3e-6 * (k % 7) as f64)
            .collect();
        let mut u: Vec<f64> = Vec::new();
        for k in 0..e.len() {
            let at = |v: &Vec<f64>, j: usize| if k >= j { v[k - j] } else { 0.0 };
            let uk = n[0] * e[k] + n[1] * at(&e, 1) + n[2] * at(&e, 2)
                - q[1] * at(&u, 1)
                - q[2] * at(&u, 2);
            u.push(uk);
            let law = pid.update(e[k], 0.0, 0.0, 0.0).voltage;
            assert!(
                (uk - law).abs() <= 1e-9 * (1.0 + law.abs()),
                "tick {k}: {uk} vs {law}"
            );
        }
    }

    /// Without a modal tool mode the model keeps five states; the coupling's
    /// eigenvalue pair sits at ω ≈ √(kc (1/Jm + 1/(Js + m r²))) (closed form
    /// of the two-inertia system when damping and the motor's electrical
    /// coupling are small).
    #[test]
    fn coupling_mode_and_shapes() {
        let mut p = fixtures::axis();
        p.coupling.damping_nm_s_per_rad = 0.0;
        let m = linear_model(&p).unwrap();
        assert_eq!((m.a.nrows(), m.b.ncols(), m.c.nrows()), (5, 2, 5));
        let jl = p.screw_side_inertia();
        let w = (p.coupling.stiffness_nm_per_rad * (1.0 / p.motor.rotor_inertia_kg_m2 + 1.0 / jl))
            .sqrt();
        let eig = m.a.clone().complex_eigenvalues();
        let best = eig.iter().map(|e| e.im.abs()).fold(0.0, f64::max);
        assert!((best - w).abs() < 0.02 * w, "mode {best} rad/s vs {w}");
        p.compliance.model = ComplianceModel::Modal;
        p.compliance.stiffness_n_per_m = 1.34e6;
        p.compliance.mass_kg = 0.04;
        assert_eq!(linear_model(&p).unwrap().a.nrows(), 7);
        let (phi, gam) = zoh_model(&p, 5000.0).unwrap();
        assert_eq!((phi.nrows(), gam.ncols()), (7, 2));
        p.axial.model = crate::axial::AxialModel::Elastic;
        p.axial.stiffness_n_per_m = 3e7;
        let m = linear_model(&p).unwrap();
        assert_eq!(m.a.nrows(), 9);
        assert_eq!(&m.states[5..7], &["x_sled", "v_sled"]);
    }
}
