//! Open-loop response to piecewise-linear voltage and force samples.
//!
//! The inputs are linear between consecutive samples, so each interval is
//! integrated exactly by the first-order-hold map of [`crate::discretize`]
//! inside each linear piece of the drive, with dry friction's and the nut's
//! switching points located inside the interval ([`crate::switching`]); the
//! result is exact (to rounding) at every grid point without dry friction or
//! backlash, whatever the grid. The maps are computed once per distinct
//! interval length and cached, so a uniform grid costs one set.

use crate::discretize::Discrete;
use crate::error::{Error, Result};
use crate::params::AxisParams;
use crate::plant::{idx, input, Plant, State};
use crate::switching::{Drive, DriveState, ND};
use std::collections::HashMap;

/// States and outputs at every grid point, SI units.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OpenLoopTrace {
    pub t: Vec<f64>,
    pub current: Vec<f64>,
    pub theta_m: Vec<f64>,
    pub omega_m: Vec<f64>,
    pub theta_s: Vec<f64>,
    pub omega_s: Vec<f64>,
    /// Sled position (`r θs` with a rigid nut), m.
    pub position: Vec<f64>,
    /// Sled velocity (`r ωs` with a rigid nut), m/s.
    pub velocity: Vec<f64>,
    /// Tool-side mode deflection `q`, m (0 unless `compliance.model: modal`).
    pub mode_deflection: Vec<f64>,
}

impl OpenLoopTrace {
    fn with_capacity(n: usize) -> Self {
        let v = || Vec::with_capacity(n);
        OpenLoopTrace {
            t: v(),
            current: v(),
            theta_m: v(),
            omega_m: v(),
            theta_s: v(),
            omega_s: v(),
            position: v(),
            velocity: v(),
            mode_deflection: v(),
        }
    }

    fn push(&mut self, plant: &Plant, t: f64, x: &State) {
        self.t.push(t);
        self.current.push(x[idx::CURRENT]);
        self.theta_m.push(x[idx::THETA_M]);
        self.omega_m.push(x[idx::OMEGA_M]);
        self.theta_s.push(x[idx::THETA_S]);
        self.omega_s.push(x[idx::OMEGA_S]);
        self.position.push(plant.position(x));
        self.velocity.push(plant.velocity(x));
        self.mode_deflection.push(x[idx::MODE_Q]);
    }
}

/// Check that `t`, `voltage`, `force` have one common length ≥ 1, are finite,
/// and that `t` strictly increases.
pub fn check_grid(t: &[f64], voltage: &[f64], force: &[f64]) -> Result<()> {
    if t.is_empty() {
        return Err(Error::input("t", "must hold at least one sample"));
    }
    for (name, a) in [("voltage", voltage), ("force", force)] {
        if a.len() != t.len() {
            return Err(Error::input(
                name,
                format!("has {} samples but t has {}", a.len(), t.len()),
            ));
        }
    }
    for (name, a) in [("t", t), ("voltage", voltage), ("force", force)] {
        if let Some(k) = a.iter().position(|v| !v.is_finite()) {
            return Err(Error::input(
                name,
                format!("sample {k} is not finite ({})", a[k]),
            ));
        }
    }
    // `t` is finite (checked above), so `<=` is the exact negation of `>`.
    if let Some(k) = t.windows(2).position(|w| w[1] <= w[0]) {
        return Err(Error::input(
            "t",
            format!(
                "must be strictly increasing; t[{}] = {} is not > t[{}] = {}",
                k + 1,
                t[k + 1],
                k,
                t[k]
            ),
        ));
    }
    Ok(())
}

/// Interval lengths whose top 40 mantissa bits agree (relative difference
/// below 2⁻⁴⁰ ≈ 1e-12, e.g. the rounding jitter of a `linspace` grid) share
/// one discretization; the time error this admits is far below rounding of
/// the states.
#[inline]
fn cache_key(h: f64) -> u64 {
    h.to_bits() >> 12
}

/// Simulate the axis with the loop open, starting at rest at position 0.
/// `voltage` (V) and `force` (N, external sled force `Ft`) are sampled on `t`
/// (s) and linear in between; `sled.load_force_n` is added to the force.
pub fn simulate_open_loop(
    p: &AxisParams,
    t: &[f64],
    voltage: &[f64],
    force: &[f64],
) -> Result<OpenLoopTrace> {
    p.validate()?;
    check_grid(t, voltage, force)?;
    let plant = Plant::new(p);
    let load = p.sled.load_force_n;
    let modal = p.compliance.model == crate::params::ComplianceModel::Modal;
    // Per interval length: the drive's maps and the tool mode's FOH map.
    type ModeMap = (
        nalgebra::Matrix2<f64>,
        nalgebra::Vector2<f64>,
        nalgebra::Vector2<f64>,
    );
    let mut cache: HashMap<u64, (Drive, ModeMap)> = HashMap::new();
    let mut out = OpenLoopTrace::with_capacity(t.len());
    let mut x = State::zeros();
    let mut xd: DriveState = x.fixed_rows::<ND>(0).into_owned();
    let mut q = nalgebra::Vector2::<f64>::zeros();
    out.push(&plant, t[0], &x);
    let mut last_key: Option<u64> = None;
    let mut switch_state = None;
    for k in 0..t.len() - 1 {
        let h = t[k + 1] - t[k];
        let key = cache_key(h);
        if let std::collections::hash_map::Entry::Vacant(e) = cache.entry(key) {
            let d = Discrete::new(&plant, h)?;
            let m0 = idx::MODE_Q;
            let mm = (
                d.phi.fixed_view::<2, 2>(m0, m0).into_owned(),
                d.gamma0.fixed_view::<2, 1>(m0, input::FORCE).into_owned(),
                d.gamma1.fixed_view::<2, 1>(m0, input::FORCE).into_owned(),
            );
            e.insert((Drive::new(p, h)?, mm));
        }
        let (drive, mm) = cache.get_mut(&key).expect("inserted above");
        if last_key != Some(key) {
            match switch_state {
                Some(s) => drive.set_switch_state(s),
                None => drive.settle_mode(&xd, voltage[0], force[0], load),
            }
            last_key = Some(key);
        }
        drive.advance(
            &mut xd,
            voltage[k],
            voltage[k + 1],
            force[k],
            force[k + 1],
            load,
        );
        switch_state = Some(drive.switch_state());
        if modal {
            q = mm.0 * q + mm.1 * force[k] + mm.2 * (force[k + 1] - force[k]);
        }
        x.fixed_rows_mut::<ND>(0).copy_from(&xd);
        x.fixed_rows_mut::<2>(idx::MODE_Q).copy_from(&q);
        out.push(&plant, t[k + 1], &x);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::fixtures;

    /// Locked rotor (coupling removed, rotor inertia huge): the current obeys
    /// `L di/dt = V − R i`, so under a step to V it rises as V/R (1 − e^{−Rt/L}).
    #[test]
    fn locked_rotor_current_is_v_over_r() {
        let mut p = fixtures::axis();
        p.motor.rotor_inertia_kg_m2 = 1e30;
        let t: Vec<f64> = (0..=200).map(|k| k as f64 * 1e-4).collect();
        let v = vec![24.0; t.len()];
        let f = vec![0.0; t.len()];
        let r = simulate_open_loop(&p, &t, &v, &f).unwrap();
        let tau = p.motor.inductance_h / p.motor.resistance_ohm;
        for (tk, ik) in r.t.iter().zip(&r.current) {
            let expect = 24.0 / 1.33 * (1.0 - (-tk / tau).exp());
            assert!((ik - expect).abs() < 1e-9, "t={tk}: {ik} vs {expect}");
        }
    }

    #[test]
    fn bad_grids_are_errors() {
        let p = fixtures::axis();
        let e = simulate_open_loop(&p, &[0.0, 1.0, 1.0], &[0.0; 3], &[0.0; 3]).unwrap_err();
        assert!(e.to_string().starts_with("t: must be strictly increasing"));
        let e = simulate_open_loop(&p, &[0.0, 1.0], &[0.0; 3], &[0.0; 2]).unwrap_err();
        assert!(e.to_string().starts_with("voltage:"));
        let e = simulate_open_loop(&p, &[0.0, 1.0], &[0.0, f64::NAN], &[0.0; 2]).unwrap_err();
        assert!(e.to_string().starts_with("voltage: sample 1 is not finite"));
    }
}
