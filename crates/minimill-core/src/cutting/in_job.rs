//! The cutting process as the job simulation drives it: per-tick spindle
//! speed (within the range declared up front, so the job can be streamed),
//! sled states read from the axis drives, and the reaction forces handed back
//! to them.
//!
//! Machine coordinates place the tool relative to the workpiece, so the
//! force `F` the workpiece exerts on the tool acts along each axis on the
//! drive that moves the tool relative to the work; in the plant's sign
//! convention (eq. 11: `Ft` opposes positive motion) that is `Ft = −F`.

use super::{CuttingParams, CuttingProcess, RpmRange};
use crate::closed_loop::AxisSim;
use crate::error::Result;
use crate::params::AxisParams;

/// Cutting process plus what the job needs to drive it.
#[derive(Debug, Clone)]
pub struct JobCutting {
    pub process: CuttingProcess,
    rpm_range: RpmRange,
    /// Tool-mode deflection at the start of the present tick.
    q_start: [f64; 3],
}

impl JobCutting {
    /// For a job at `servo_rate_hz` whose spindle speeds (signed: + M3, − M4,
    /// 0 stopped) stay within `rpm_range`; the tool starts at `start`.
    pub fn new(
        params: &CuttingParams,
        axes: &[AxisParams; 3],
        servo_rate_hz: f64,
        rpm_range: RpmRange,
        start: [f64; 3],
    ) -> Result<Self> {
        let comp = [
            &axes[0].compliance,
            &axes[1].compliance,
            &axes[2].compliance,
        ];
        Ok(JobCutting {
            process: CuttingProcess::with_rpm_range(params, comp, servo_rate_hz, rpm_range, start)?,
            rpm_range,
            q_start: [0.0; 3],
        })
    }

    /// The spindle speeds the process was sized for.
    pub fn rpm_range(&self) -> RpmRange {
        self.rpm_range
    }

    /// Before the tick at time `t` (source `line`, spindle at `rpm`, within
    /// the range): run the cutting process
    /// over the tick from the sleds' present state and the setpoint
    /// (`reference`, `ref_vel`, 3 values each); returns each axis's sled
    /// force `Ft = −F̄` (N) to hold over the tick.
    #[inline]
    pub fn sled_forces(
        &mut self,
        rpm: f64,
        t: f64,
        line: i32,
        axes: &[AxisSim],
        reference: &[f64],
        ref_vel: &[f64],
    ) -> [f64; 3] {
        let mut pos = [0.0; 3];
        let mut vel = [0.0; 3];
        for a in 0..3 {
            pos[a] = axes[a].position();
            vel[a] = axes[a].velocity();
        }
        self.q_start = self.process.deflection();
        let r = [reference[0], reference[1], reference[2]];
        let rv = [ref_vel[0], ref_vel[1], ref_vel[2]];
        let f = self.process.tick(t, line, rpm, &pos, &vel, &r, &rv);
        [-f[0], -f[1], -f[2]]
    }

    /// Tool-side deflection at the start of the tick just run, m (add it to
    /// the sled positions of that tick for the tool point).
    #[inline]
    pub fn deflection_at_tick_start(&self) -> [f64; 3] {
        self.q_start
    }
}
