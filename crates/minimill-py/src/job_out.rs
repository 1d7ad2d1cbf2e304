//! The job simulation's result (`JobSimulator.result()`, `simulate_job`) as
//! typed structs ([`crate::out`]); `_core.pyi` describes each as the
//! `TypedDict` of the same name. SI units; `None` where nothing was found.
//!
//! The recorded signals move into numpy arrays without a copy; the per-line
//! cutting table is turned from rows into columns (one pass per column).

use crate::out::{Array, Grid, Rows3};
use minimill_core::cutting::lines::LineStats;
use minimill_core::cutting::monitor::ChatterReport;
use minimill_core::cutting::{CutFault, CuttingSummary};
use minimill_core::job::{Fault, JobSim, AXES};
use minimill_core::metrics::AxisMetrics;
use pyo3::prelude::*;

/// The whole result.
#[derive(IntoPyObject)]
pub struct JobDict {
    /// Ran to the end (no hard stop or divergence).
    completed: bool,
    ticks: usize,
    simulated_time_s: f64,
    /// x, y, z.
    axes: Vec<AxisMetricsDict>,
    max_contour_error_m: f64,
    max_contour_error_time_s: Option<f64>,
    max_contour_error_line: Option<i32>,
    /// The sleds' own largest contour error with its time and line, where a cutting
    /// tool mode bends the tool point away from them (`None`: the tool point is the
    /// sleds', so the figures above are theirs).
    max_drives_contour_error_m: Option<f64>,
    max_drives_contour_error_time_s: Option<f64>,
    max_drives_contour_error_line: Option<i32>,
    /// The largest contour error on a rapid with its time and line, where it exceeds
    /// the feed moves' largest (the figures above, which leave the rapids out).
    max_rapid_contour_error_m: Option<f64>,
    max_rapid_contour_error_time_s: Option<f64>,
    max_rapid_contour_error_line: Option<i32>,
    faults: Vec<FaultDict>,
    /// `None` without cutting.
    cutting: Option<CuttingDict>,
    /// The stock's final height map (`None` without cutting).
    stock: Option<StockDict>,
    signals: SignalsDict,
}

/// Metrics of one axis, accumulated at the full servo rate.
#[derive(IntoPyObject)]
pub struct AxisMetricsDict {
    max_following_error_m: f64,
    rms_following_error_m: f64,
    max_encoder_error_m: f64,
    peak_current_a: f64,
    rms_current_a: f64,
    peak_voltage_v: f64,
    saturation_fraction: f64,
    /// Fraction of ticks the drive's current limit held the law back.
    current_limited_fraction: f64,
    energy_j: f64,
    /// `None` if the demagnetization current was never passed.
    demagnetization_time_s: Option<f64>,
    /// The first tick past the following-error limit (`None`: never passed).
    ferror_pass: Option<FerrorPassDict>,
}

/// The first tick whose following error passed `max(min_ferror_m, ferror_m·|v|/v_max)`.
#[derive(IntoPyObject)]
pub struct FerrorPassDict {
    time_s: f64,
    line: i32,
    error_m: f64,
    limit_m: f64,
    speed_m_per_s: f64,
}

/// A fault of the drives (`divergence`, `hard_stop`, `current_limit`) or of
/// the cutting process (`spindle_off_in_cut`, …; `axis` `None`).
#[derive(IntoPyObject)]
pub struct FaultDict {
    kind: &'static str,
    axis: Option<&'static str>,
    time_s: f64,
    line: i32,
    message: String,
}

/// The cutting summary.
#[derive(IntoPyObject)]
pub struct CuttingDict {
    peak_force_n: [f64; 3],
    peak_force_time_s: [f64; 3],
    cutting_time_s: f64,
    removed_volume_m3: f64,
    removed_stopped_m3: f64,
    surface_error_m: f64,
    surface_error_time_s: Option<f64>,
    surface_error_line: Option<i32>,
    substep_s: f64,
    substeps_per_tick: usize,
    chatter: ChatterDict,
    faults: Vec<FaultDict>,
    lines: LinesDict,
}

/// The chatter detector's report.
#[derive(IntoPyObject)]
pub struct ChatterDict {
    detected: bool,
    start_time_s: Option<f64>,
    start_line: Option<i32>,
    amplitude_m: f64,
    nonharmonic_rms_m: f64,
    dominant_frequency_hz: Option<f64>,
    tooth_passing_hz: Option<f64>,
    nonharmonic_fraction: f64,
    windows: usize,
    chatter_frequency_hz: Option<f64>,
    level_m: f64,
    feed_per_tooth_m: f64,
    window_s: f64,
}

/// The per-line cutting table as columns (docs/INTERFACES.md, "Per-line cutting table").
#[derive(IntoPyObject)]
pub struct LinesDict {
    line: Vec<i32>,
    time_s: Vec<f64>,
    cutting_time_s: Vec<f64>,
    feed_per_tooth_m: Vec<f64>,
    max_chip_m: Vec<f64>,
    mean_chip_m: Vec<f64>,
    peak_force_x_n: Vec<f64>,
    peak_force_y_n: Vec<f64>,
    peak_force_z_n: Vec<f64>,
    peak_torque_nm: Vec<f64>,
    peak_power_w: Vec<f64>,
    energy_j: Vec<f64>,
    removed_volume_m3: Vec<f64>,
    chatter_rms_m: Vec<f64>,
    chatter: Vec<bool>,
    /// Whether a chatter window looked at the line (else `chatter` says nothing).
    chatter_judged: Vec<bool>,
    drilling_time_s: Vec<f64>,
    thrust_impulse_ns: Vec<f64>,
    min_rpm: Vec<f64>,
    /// The widest arc a tooth cut on the line (`cutting::lines::EngagedArc`): its
    /// entry and exit immersion angles, rad, and its deepest axial engagement, m
    /// (all 0 where no tooth cut with the feed in XY).
    entry_angle_rad: Vec<f64>,
    exit_angle_rad: Vec<f64>,
    axial_depth_m: Vec<f64>,
}

/// The stock's height map: `top_m` (ny, nx) float32, m.
#[derive(IntoPyObject)]
pub struct StockDict {
    /// Lower-left corner `[x, y]`, m.
    origin_m: [f64; 2],
    /// Cell size `[dx, dy]`, m.
    cell_m: [f64; 2],
    top_m: Grid<f32>,
}

/// The signals recorded every `record_every` ticks: (r,) or (r, 3).
#[derive(IntoPyObject)]
pub struct SignalsDict {
    t: Array<f64>,
    commanded: Rows3,
    actual: Rows3,
    encoder: Rows3,
    current: Rows3,
    voltage: Rows3,
    contour_error: Array<f64>,
    line: Array<i32>,
    /// N, with cutting; `None` without.
    cutting_force: Option<Rows3>,
}

impl From<&AxisMetrics> for AxisMetricsDict {
    fn from(m: &AxisMetrics) -> Self {
        AxisMetricsDict {
            max_following_error_m: m.max_following_error_m,
            rms_following_error_m: m.rms_following_error_m(),
            max_encoder_error_m: m.max_encoder_error_m,
            peak_current_a: m.peak_current_a,
            rms_current_a: m.rms_current_a(),
            peak_voltage_v: m.peak_voltage_v,
            saturation_fraction: m.saturation_fraction(),
            current_limited_fraction: m.current_limited_fraction(),
            energy_j: m.energy_j,
            demagnetization_time_s: m.demagnetization_time_s,
            ferror_pass: m.ferror_pass.map(|p| FerrorPassDict {
                time_s: p.time_s,
                line: p.line,
                error_m: p.error_m,
                limit_m: p.limit_m,
                speed_m_per_s: p.speed_m_per_s,
            }),
        }
    }
}

impl From<&Fault> for FaultDict {
    fn from(f: &Fault) -> Self {
        FaultDict {
            kind: f.kind.as_str(),
            axis: Some(AXES[f.axis]),
            time_s: f.time_s,
            line: f.line,
            message: f.message.clone(),
        }
    }
}

impl From<&CutFault> for FaultDict {
    fn from(f: &CutFault) -> Self {
        FaultDict {
            kind: f.kind,
            axis: None,
            time_s: f.time_s,
            line: f.line,
            message: f.message.clone(),
        }
    }
}

impl From<&ChatterReport> for ChatterDict {
    fn from(c: &ChatterReport) -> Self {
        ChatterDict {
            detected: c.detected,
            start_time_s: c.start_time_s,
            start_line: c.start_line,
            amplitude_m: c.amplitude_m,
            nonharmonic_rms_m: c.nonharmonic_rms_m,
            dominant_frequency_hz: c.dominant_frequency_hz,
            tooth_passing_hz: c.tooth_passing_hz,
            nonharmonic_fraction: c.nonharmonic_fraction,
            windows: c.windows,
            chatter_frequency_hz: c.chatter_frequency_hz,
            level_m: c.level_m,
            feed_per_tooth_m: c.feed_per_tooth_m,
            window_s: c.window_s,
        }
    }
}

impl From<&[LineStats]> for LinesDict {
    fn from(rows: &[LineStats]) -> Self {
        let col = |f: fn(&LineStats) -> f64| rows.iter().map(f).collect();
        LinesDict {
            line: rows.iter().map(|r| r.line).collect(),
            time_s: col(|r| r.time_s),
            cutting_time_s: col(|r| r.cutting_time_s),
            feed_per_tooth_m: col(|r| r.feed_per_tooth_m()),
            max_chip_m: col(|r| r.max_chip_m),
            mean_chip_m: col(|r| r.mean_chip_m()),
            peak_force_x_n: col(|r| r.peak_force_n[0]),
            peak_force_y_n: col(|r| r.peak_force_n[1]),
            peak_force_z_n: col(|r| r.peak_force_n[2]),
            peak_torque_nm: col(|r| r.peak_torque_nm),
            peak_power_w: col(|r| r.peak_power_w),
            energy_j: col(|r| r.energy_j),
            removed_volume_m3: col(|r| r.removed_volume_m3),
            chatter_rms_m: col(|r| r.chatter_rms_m),
            chatter: rows.iter().map(|r| r.chatter).collect(),
            chatter_judged: rows.iter().map(|r| r.chatter_judged()).collect(),
            drilling_time_s: col(|r| r.drilling_time_s),
            thrust_impulse_ns: col(|r| r.thrust_impulse_ns),
            min_rpm: col(|r| r.min_rpm),
            entry_angle_rad: col(|r| r.arc.entry_angle_rad()),
            exit_angle_rad: col(|r| r.arc.exit_angle_rad()),
            axial_depth_m: col(|r| r.arc.axial_depth_m()),
        }
    }
}

impl From<&CuttingSummary> for CuttingDict {
    fn from(s: &CuttingSummary) -> Self {
        // The surface error's time and line only mean something once a tooth cut.
        let cut = s.cutting_time_s > 0.0;
        CuttingDict {
            peak_force_n: s.peak_force_n,
            peak_force_time_s: s.peak_force_time_s,
            cutting_time_s: s.cutting_time_s,
            removed_volume_m3: s.removed_volume_m3,
            removed_stopped_m3: s.removed_stopped_m3,
            surface_error_m: s.surface_error_m,
            surface_error_time_s: cut.then_some(s.surface_error_time_s),
            surface_error_line: cut.then_some(s.surface_error_line),
            substep_s: s.substep_s,
            substeps_per_tick: s.substeps_per_tick,
            chatter: (&s.chatter).into(),
            faults: s.faults.iter().map(FaultDict::from).collect(),
            lines: s.lines.as_slice().into(),
        }
    }
}

impl JobDict {
    /// The result of `sim` so far; its recording moves out (so, once).
    pub fn take(sim: &mut JobSim) -> Self {
        let (max_contour_error_m, at) = sim.max_contour_error();
        let drives = sim.max_drives_contour_error();
        let rapid = sim.max_rapid_contour_error();
        let stock = sim.stock().map(|v| StockDict {
            origin_m: v.origin_m,
            cell_m: v.cell_m,
            top_m: Grid {
                shape: (v.ny, v.nx),
                data: v.top_m.to_vec(),
            },
        });
        let rec = sim.take_recording();
        let with_force = rec.cutting_force.len() == 3 * rec.t.len();
        JobDict {
            completed: sim.completed(),
            ticks: sim.ticks_done(),
            simulated_time_s: sim.simulated_time_s(),
            axes: sim.metrics().iter().map(AxisMetricsDict::from).collect(),
            max_contour_error_m,
            max_contour_error_time_s: at.map(|(t, _)| t),
            max_contour_error_line: at.map(|(_, l)| l),
            max_drives_contour_error_m: drives.map(|(e, _, _)| e),
            max_drives_contour_error_time_s: drives.map(|(_, t, _)| t),
            max_drives_contour_error_line: drives.map(|(_, _, l)| l),
            max_rapid_contour_error_m: rapid.map(|(e, _, _)| e),
            max_rapid_contour_error_time_s: rapid.map(|(_, t, _)| t),
            max_rapid_contour_error_line: rapid.map(|(_, _, l)| l),
            faults: sim.faults().iter().map(FaultDict::from).collect(),
            cutting: sim.cutting_summary().as_ref().map(CuttingDict::from),
            stock,
            signals: SignalsDict {
                t: Array(rec.t),
                commanded: Rows3(rec.commanded),
                actual: Rows3(rec.actual),
                encoder: Rows3(rec.encoder),
                current: Rows3(rec.current),
                voltage: Rows3(rec.voltage),
                contour_error: Array(rec.contour_error),
                line: Array(rec.line),
                cutting_force: with_force.then_some(Rows3(rec.cutting_force)),
            },
        }
    }
}
