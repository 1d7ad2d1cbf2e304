//! Quantities derived from an axis's parameters, computed once here for the
//! default gains (`minimill.config`), the linear analysis and the tuner
//! (`minimill.linear`, `minimill.tuning`), which read them through
//! `_core.design`.
//!
//! With `r = p/2π` (eq. 5) the sled's mass reflects to the motor as `m r²`,
//! so the motor sees `J = Jm + Js + m r²`.

use crate::params::AxisParams;
use std::f64::consts::PI;

/// The derived quantities of one axis (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Derived {
    /// `r = p/2π`, m/rad.
    pub screw_ratio_m_per_rad: f64,
    /// `J = Jm + Js + m r²`, kg·m².
    pub reflected_inertia_kg_m2: f64,
    /// Position step of one encoder count, `p / counts`, m.
    pub count_m: f64,
    /// Voltage holding a constant sled force at stall, per newton:
    /// `kt i = r F` and `V = R i` give `V/F = R r / kt`, V/N.
    pub stall_v_per_n: f64,
    /// PID velocity feed-forward, V/(m/s): at constant speed `v` the motor turns
    /// at `ω = v/r` and needs `V = ke ω + R i` with `kt i = (bm + r² bl) ω`
    /// (viscous losses), so `V/v = [ke + R (bm + r² bl)/kt]/r`.
    pub kvff: f64,
    /// PID acceleration feed-forward, V/(m/s²): accelerating `J` at `α = a/r`
    /// takes `kt i = J α`, i.e. `V = R J a/(kt r)` (the inductive term `L di/dt`
    /// is left to the loop).
    pub kaff: f64,
    /// Cascade acceleration feed-forward into the current reference, A/(m/s²):
    /// `kt i = J r̈/r`.
    pub cascade_aff: f64,
}

impl Derived {
    /// The fields by name (what the binding returns as a dict).
    pub fn fields(&self) -> [(&'static str, f64); 7] {
        [
            ("screw_ratio_m_per_rad", self.screw_ratio_m_per_rad),
            ("reflected_inertia_kg_m2", self.reflected_inertia_kg_m2),
            ("count_m", self.count_m),
            ("stall_v_per_n", self.stall_v_per_n),
            ("kvff", self.kvff),
            ("kaff", self.kaff),
            ("cascade_aff", self.cascade_aff),
        ]
    }

    /// The quantities of axis `p`.
    pub fn of(p: &AxisParams) -> Self {
        let m = &p.motor;
        let r = p.screw.lead_m / (2.0 * PI);
        let j = m.rotor_inertia_kg_m2 + p.screw.inertia_kg_m2 + p.sled.mass_kg * r * r;
        let kt = m.torque_constant_nm_per_a;
        let (res, ke, bm, bl) = (
            m.resistance_ohm,
            m.back_emf_v_s_per_rad,
            m.viscous_damping_nm_s_per_rad,
            p.sled.viscous_damping_n_s_per_m,
        );
        Derived {
            screw_ratio_m_per_rad: r,
            reflected_inertia_kg_m2: j,
            count_m: p.screw.lead_m / p.encoder.counts_per_rev,
            stall_v_per_n: res * r / kt,
            kvff: (ke + res * (bm + r * r * bl) / kt) / r,
            kaff: res * j / (kt * r),
            cascade_aff: j / (kt * r),
        }
    }
}

/// Gains of the cascade law designed for axis `p` at servo period `ts` (s),
/// current-loop pole `w_current` and velocity crossover `w_velocity` (rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CascadeDesign {
    /// Current PI: its zero on the R–L circuit's discrete pole `a = e^(−R Ts/L)`
    /// and the closed-loop pole at `q = e^(−ω_c Ts)`:
    /// `kpi = a R (1 − q)/(1 − a)`, V/A; `kii = R (1 − q)/Ts`, V/(A·s)
    /// (continuous limit `L ω_c`, `R ω_c`).
    pub kpi: f64,
    pub kii: f64,
    /// Velocity P gain, A/(m/s): crossover `ω_v = kv kt r/J`, so `kv = ω_v J/(kt r)`.
    pub kv: f64,
    /// Velocity integral gain, A/m: `kv ω_v/5` (its zero at a fifth of the
    /// crossover, 10 Hz for 50 Hz): rejects a constant force.
    pub kiv: f64,
    /// Position gain, 1/s: a quarter of the velocity crossover.
    pub kp_pos: f64,
}

impl CascadeDesign {
    /// The fields by name, as the `controller` keys they are defaults of.
    pub fn fields(&self) -> [(&'static str, f64); 5] {
        [
            ("kpi", self.kpi),
            ("kii", self.kii),
            ("kv", self.kv),
            ("kiv", self.kiv),
            ("kp_pos", self.kp_pos),
        ]
    }

    /// The design for `p`; see the field docs for each formula.
    pub fn of(p: &AxisParams, ts: f64, w_current: f64, w_velocity: f64) -> Self {
        let m = &p.motor;
        let a = (-m.resistance_ohm * ts / m.inductance_h).exp();
        let q = (-w_current * ts).exp();
        let d = Derived::of(p);
        let kv = w_velocity * d.reflected_inertia_kg_m2
            / (m.torque_constant_nm_per_a * d.screw_ratio_m_per_rad);
        CascadeDesign {
            kpi: a * m.resistance_ohm * (1.0 - q) / (1.0 - a),
            kii: m.resistance_ohm * (1.0 - q) / ts,
            kv,
            kiv: kv * w_velocity / 5.0,
            kp_pos: w_velocity / 4.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::fixtures;

    #[test]
    fn kvff_balances_back_emf_and_viscous_losses_at_constant_speed() {
        // Independent check: the steady state of eqs. (1)–(6) at speed v has
        // di/dt = 0 and dω/dt = 0, so V = ke ω + R i, kt i = (bm + r² bl) ω.
        let p = fixtures::axis();
        let d = Derived::of(&p);
        let v = 0.1;
        let w = v / d.screw_ratio_m_per_rad;
        let i = (p.motor.viscous_damping_nm_s_per_rad
            + d.screw_ratio_m_per_rad.powi(2) * p.sled.viscous_damping_n_s_per_m)
            * w
            / p.motor.torque_constant_nm_per_a;
        let volts = p.motor.back_emf_v_s_per_rad * w + p.motor.resistance_ohm * i;
        assert!((d.kvff * v - volts).abs() < 1e-12 * volts);
    }

    #[test]
    fn current_pi_continuous_limit_is_l_omega_and_r_omega() {
        let p = fixtures::axis();
        let wc = 2.0 * PI * 500.0;
        let c = CascadeDesign::of(&p, 1e-8, wc, 2.0 * PI * 50.0);
        assert!((c.kpi - p.motor.inductance_h * wc).abs() < 1e-4 * c.kpi);
        assert!((c.kii - p.motor.resistance_ohm * wc).abs() < 1e-4 * c.kii);
    }
}
