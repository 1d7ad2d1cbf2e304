//! Telling an unstable servo loop from a busy one, during the run.
//!
//! With the voltage clamped at the supply, an unstable loop does not blow up:
//! it settles into a limit cycle, the drive banging between +V and −V
//! saturation. The state stays finite, so the divergence test of
//! [`crate::job`] never fires, and the job would report a bounded (large)
//! error as if the machine were merely slow. A stable loop can saturate
//! too — hard accelerations do — but only while its setpoint moves and, once
//! the setpoint stands still, only during the settling transient. So the
//! sign of the saturation reversing [`FLIPS`] times within [`WINDOW_S`] after
//! the setpoint has stood still for [`HOLD_S`] is called a limit cycle.
//!
//! The thresholds were checked on the samples (default, paper and 20 m/s²
//! machines: no false call) and on unstable gains (kp 1e6 V/m, kd 1e4 V·s/m,
//! an undamped drive: called within 0.1–0.3 s of the first standstill).
//!
//! The loop's other input is the load. A stable loop hit by a load step — a
//! tool crashing into the stock side with kilonewtons, or breaking — bangs
//! between the saturations for a few milliseconds while it recovers, with its
//! setpoint standing still: that is a settling transient too, not a limit
//! cycle. So a change of the external force by more than [`LOAD_STEP_N`] in a
//! tick ([`LimitCycle::load`], called by the job while it cuts) restarts the
//! standstill hold as a setpoint move does. While the tool cuts, the
//! tick-mean force changes at every tick (the tooth passing), so the
//! detector judges standstills of setpoint and load: the jobs without cutting
//! and the ticks after the tool left the material.

/// Standstill of the setpoint before saturation counts, s (settling time allowed).
pub const HOLD_S: f64 = 0.2;
/// Window of the saturation reversals, s.
pub const WINDOW_S: f64 = 0.1;
/// Sign reversals of the saturated voltage within the window that make a limit cycle.
pub const FLIPS: usize = 3;
/// Change of the external force in one tick that counts as a load step, N. A crash or a
/// broken tool changes it by 10²–10⁴ N; a load that stands still (no cut, a constant
/// weight) by nothing at all; 1 N is far below the one and far above rounding.
pub const LOAD_STEP_N: f64 = 1.0;

/// Limit-cycle detector of one axis (no allocation; one call per tick).
#[derive(Debug, Clone)]
pub struct LimitCycle {
    hold_ticks: usize,
    window_ticks: usize,
    /// Ticks the setpoint has stood still.
    still: usize,
    prev_ref: f64,
    /// Sign of the last saturation seen during this standstill (0: none yet).
    sign: i8,
    /// Ticks of the last `FLIPS` reversals (ring).
    flips: [usize; FLIPS],
    count: usize,
    /// The external force of the last [`LimitCycle::load`], N.
    prev_load: f64,
}

impl LimitCycle {
    /// A detector for servo period `ts` (s).
    pub fn new(ts: f64) -> Self {
        LimitCycle {
            hold_ticks: (HOLD_S / ts).ceil() as usize,
            window_ticks: (WINDOW_S / ts).ceil() as usize,
            still: 0,
            prev_ref: f64::NAN,
            sign: 0,
            flips: [0; FLIPS],
            count: 0,
            prev_load: 0.0,
        }
    }

    /// The external force `f` (N) on the axis this tick: a step of more than
    /// [`LOAD_STEP_N`] restarts the standstill hold, like a setpoint move.
    #[inline]
    pub fn load(&mut self, f: f64) {
        if (f - self.prev_load).abs() > LOAD_STEP_N {
            self.still = 0;
            self.sign = 0;
            self.count = 0;
        }
        self.prev_load = f;
    }

    /// Feed tick `k`: setpoint `r`, the voltage and whether it was clamped.
    /// True when the axis is in a limit cycle.
    pub fn update(&mut self, k: usize, r: f64, voltage: f64, saturated: bool) -> bool {
        if r != self.prev_ref {
            self.prev_ref = r;
            self.still = 0;
            self.sign = 0;
            self.count = 0;
            return false;
        }
        self.still = self.still.saturating_add(1);
        if self.still < self.hold_ticks || !saturated {
            return false;
        }
        let s = if voltage >= 0.0 { 1 } else { -1 };
        if s == self.sign {
            return false;
        }
        if self.sign != 0 {
            self.flips[self.count % FLIPS] = k;
            self.count += 1;
        }
        self.sign = s;
        // The oldest of the last FLIPS reversals is within the window.
        self.count >= FLIPS && k - self.flips[self.count % FLIPS] <= self.window_ticks
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TS: f64 = 2e-4;

    #[test]
    fn bang_bang_at_standstill_is_a_limit_cycle() {
        let mut d = LimitCycle::new(TS);
        // 0.2 s still, then saturation alternating every 50 ticks (10 ms).
        let hit = (0..5000).find(|&k| {
            let sat = k >= 1000;
            let v = if (k / 50) % 2 == 0 { 24.0 } else { -24.0 };
            d.update(k, 0.01, v, sat)
        });
        // Third reversal after the hold: ticks 1050, 1100, 1150.
        assert_eq!(hit, Some(1150));
    }

    #[test]
    fn a_load_step_restarts_the_hold_and_a_standing_load_does_not() {
        // Bang-bang for 5 ms after a 10 kN step at tick 2000 (a crash), the setpoint still
        // since tick 0: a settling transient, not called. Without the step the same bang-bang
        // is called at its third reversal.
        let bang = |k: usize| (2000..2025).contains(&k);
        let v = |k: usize| {
            if (k / 5).is_multiple_of(2) {
                24.0
            } else {
                -24.0
            }
        };
        let mut d = LimitCycle::new(TS);
        for k in 0..5000 {
            d.load(if k >= 2000 { 1.0e4 } else { 0.0 });
            assert!(
                !d.update(k, 0.01, v(k), bang(k)),
                "after the step, tick {k}"
            );
        }
        let mut d = LimitCycle::new(TS);
        let hit = (0..5000).find(|&k| {
            d.load(35.0); // a constant weight
            d.update(k, 0.01, v(k), bang(k))
        });
        assert_eq!(hit, Some(2015));
        // A sustained limit cycle after the load settled is still called, a hold later.
        let mut d = LimitCycle::new(TS);
        let hit = (0..5000).find(|&k| {
            d.load(if k >= 2000 { 1.0e4 } else { 0.0 });
            d.update(k, 0.01, v(k), k >= 2000)
        });
        let hold = (HOLD_S / TS).ceil() as usize;
        assert!(
            hit.is_some_and(|k| k > 2000 + hold && k <= 2000 + hold + 20),
            "{hit:?}"
        );
    }

    #[test]
    fn saturation_while_moving_or_one_sided_is_not() {
        let mut d = LimitCycle::new(TS);
        for k in 0..5000 {
            let v = if (k / 50) % 2 == 0 { 24.0 } else { -24.0 };
            assert!(
                !d.update(k, k as f64 * 1e-6, v, true),
                "moving setpoint, tick {k}"
            );
        }
        let mut d = LimitCycle::new(TS);
        for k in 0..5000 {
            assert!(
                !d.update(k, 0.02, 24.0, true),
                "one-sided saturation, tick {k}"
            );
        }
    }

    #[test]
    fn slow_reversals_are_not() {
        let mut d = LimitCycle::new(TS);
        // A reversal every 0.06 s: three take 0.12 s > WINDOW_S.
        for k in 0..20000 {
            let v = if (k / 300) % 2 == 0 { 24.0 } else { -24.0 };
            assert!(!d.update(k, 0.0, v, true), "tick {k}");
        }
    }
}
