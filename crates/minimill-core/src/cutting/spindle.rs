//! The spindle's speed under load: the speed–torque line of a DC, BLDC or
//! V/f-controlled induction spindle (optional; off by default).
//!
//! # The line
//! A DC motor at the voltage `V` the speed setting gives it turns at
//! `ω = (V − R i)/k_e` with the current `i = M/k_t` its load torque `M`
//! needs, so
//!
//! ```text
//! ω(M) = ω₀ − (R/(k_e k_t)) M,
//! ```
//!
//! a straight line whose slope `R/(k_e k_t)` does not depend on `V`: at every
//! speed setting the load costs the same speed per newton-metre. A brushless
//! (BLDC) spindle with a speed setting but no speed loop follows the same
//! line; an induction spindle on an open-loop V/f drive loses its slip, which
//! in the linear part of its curve is proportional to the torque too. The line
//! is fixed by the spindle's rated point: its no-load speed `n₀` at the rated
//! voltage and its rated speed `n_r` at the rated torque `M_r = P_r/ω_r`, so
//! the drop at the rated torque is `Δn_r = n₀ − n_r` and
//!
//! ```text
//! n(M) = n_cmd − Δn_r · M/M_r           (rpm),
//! ```
//!
//! with `n_cmd` the programmed S (the no-load speed of that setting). A speed
//! loop (a closed-loop VFD, a servo spindle) holds the speed: `Δn_r = 0`, the
//! default, leaves the programmed speed.
//!
//! # In the job
//! The speed of a tick follows the tool's torque of the tick before
//! (quasi-static: the spindle's mechanical time constant, tens of ms on a mini
//! mill, is not modelled); the teeth, the tooth period and the cutting power
//! run at the loaded speed. The speed is kept at or above half the programmed
//! one ([`MIN_FRACTION`]): past that the spindle stalls, which the report's
//! stall warning names (a line's torque over its cut above 3× the rated torque,
//! `minimill.cutting_table`), and the delay line is sized for it.

use crate::error::{Error, Result};

/// Lowest loaded speed as a fraction of the programmed one.
pub const MIN_FRACTION: f64 = 0.5;

/// The speed–torque line (machine file `spindle`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpindleLine {
    /// Speed lost at the rated torque, rpm (0: the speed holds).
    pub drop_at_rated_torque_rpm: f64,
    /// Rated torque `P_r/ω_r`, N·m.
    pub rated_torque_nm: f64,
}

impl SpindleLine {
    /// The line of a spindle rated `power_w` at `speed_rpm`, losing `drop_rpm` at that torque.
    pub fn new(power_w: f64, speed_rpm: f64, drop_rpm: f64) -> Result<Self> {
        if !(drop_rpm.is_finite() && drop_rpm >= 0.0 && drop_rpm < speed_rpm) {
            return Err(Error::param(
                "spindle.speed_drop_at_rated_torque_rpm",
                format!("must be in [0, spindle.rated_speed_rpm = {speed_rpm}), got {drop_rpm}"),
            ));
        }
        Ok(SpindleLine {
            drop_at_rated_torque_rpm: drop_rpm,
            rated_torque_nm: power_w / (speed_rpm * 2.0 * std::f64::consts::PI / 60.0),
        })
    }

    /// Whether the speed depends on the load at all.
    #[inline]
    pub fn droops(&self) -> bool {
        self.drop_at_rated_torque_rpm > 0.0
    }

    /// The speed (rpm, signed as `rpm`) at the programmed `rpm` under the torque `torque_nm`.
    #[inline]
    pub fn loaded(&self, rpm: f64, torque_nm: f64) -> f64 {
        if !self.droops() || rpm == 0.0 {
            return rpm;
        }
        let drop = self.drop_at_rated_torque_rpm * torque_nm.max(0.0) / self.rated_torque_nm;
        let n = (rpm.abs() - drop).max(MIN_FRACTION * rpm.abs());
        n.copysign(rpm)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A DC motor's speed–torque line written from its constants: R = 1 Ω,
    /// k_e = k_t = 0.05 (SI) at 24 V turns at ω₀ = V/k_e = 480 rad/s unloaded
    /// and loses R/(k_e k_t) = 400 rad/s per N·m. Rated 0.1 N·m: the drop at the
    /// rated torque is 40 rad/s = 382 rpm; at every torque and at a lower
    /// setting (12 V) the line gives V/k_e − R M/(k_e k_t).
    #[test]
    fn follows_a_dc_motors_speed_torque_line() {
        let (r, k, v) = (1.0, 0.05, 24.0);
        let w0 = v / k;
        let m_r = 0.1;
        let w_r = w0 - r * m_r / (k * k);
        let rpm = |w: f64| w * 60.0 / (2.0 * std::f64::consts::PI);
        let line = SpindleLine::new(m_r * w_r, rpm(w_r), rpm(w0) - rpm(w_r)).unwrap();
        assert!((line.rated_torque_nm - m_r).abs() < 1e-12);
        for volts in [24.0, 12.0] {
            for m in [0.0, 0.03, 0.1, 0.15] {
                let expected = rpm(volts / k - r * m / (k * k));
                let got = line.loaded(rpm(volts / k), m);
                assert!(
                    (got - expected).abs() < 1e-9,
                    "{volts} V {m} N·m: {got} vs {expected}"
                );
                // M4 turns the other way, on the same line.
                assert!((line.loaded(-rpm(volts / k), m) + expected).abs() < 1e-9);
            }
        }
        // Past half the speed it stalls: held at the floor.
        assert!((line.loaded(1000.0, 10.0) - 500.0).abs() < 1e-12);
    }

    #[test]
    fn no_drop_leaves_the_speed_and_bad_values_name_the_key() {
        let line = SpindleLine::new(800.0, 24000.0, 0.0).unwrap();
        assert!(!line.droops());
        assert_eq!(line.loaded(6000.0, 0.3), 6000.0);
        for bad in [-1.0, 24000.0, f64::NAN] {
            let e = SpindleLine::new(800.0, 24000.0, bad)
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with("spindle.speed_drop_at_rated_torque_rpm: must be in [0"),
                "{e}"
            );
        }
    }
}
