//! The cutting process: mechanistic milling force (seed eq. 12), engagement
//! from a 2.5D height map of the stock, regeneration (eq. 13) and the
//! tool-side structural mode, stepped at sub-steps of the servo tick.
//!
//! # One servo tick
//! The job calls [`CuttingProcess::tick`] once per tick with the state of the
//! three sleds at the start of the tick. The tick `[t, t + Ts]` is split into
//! `n` equal sub-steps `δ = Ts/n`, with `n` fixed for the job so that the
//! fastest spindle speed of the program gets at least `substeps_per_tooth`
//! sub-steps per tooth period. At each sub-step `t_k = t + kδ`:
//!
//! 1. tool point `p = x_sled + v_sled (t_k − t) + q` (sleds extrapolated at
//!    their velocity inside the tick; `q` the sub-stepped tool-side mode of
//!    the axes with `compliance.model: modal`, 0 otherwise);
//! 2. `p` goes into the delay line; `Δp = p(t_k) − p(t_k − T)`,
//!    `T = 60/(N·|rpm|)` ([`regeneration`]);
//! 3. for each tooth `j` at `θ_j = θ(t_k) + jΔ`:
//!    chip `h_j = Δp · n(θ_j)`; if `h_j > 0`, axial depth `b_j` from the
//!    height map ([`engagement`]) and the force of eq. (12)
//!    projected on X, Y (and Z) ([`force`]), plus its process damping
//!    against the tool mode's velocity ([`force::process_damping_force`]);
//! 4. each modal axis advances its mode one sub-step ([`mode`]): predicted
//!    with the force held, the force evaluated again at the predicted point
//!    and the step corrected with the cubic through the last four force
//!    samples (an explicit hold would add a spurious negative damping, see
//!    [`mode`]); a sub-step in which a tooth enters or leaves the cut is done
//!    again in finer mini-steps ([`substeps`], "Entries and exits"); the spindle
//!    angle advances by `∓ 2π·rpm/60 · δ`, and tooth 0's direction
//!    `(cos θ, sin θ)` with it by one complex multiplication, started from
//!    `sin_cos θ` at each tick that evaluates the teeth ([`phasor`]: within `6kε`
//!    after `k` sub-steps).
//!
//! The tick returns the mean force on the tool over the sub-steps — the
//! exact impulse of the sub-stepped force — and the job applies its reaction
//! `Ft = −F̄` (eq. 11 sign) to each axis drive over the tick. The sled's own
//! response to the force variation inside a tick shows from the next tick on
//! (the sleds are heavy; the fast dynamics are the tool mode's, which is
//! sub-stepped).
//!
//! The tool's end edges ([`drilling`]: drilling, plunges) cut when the tip
//! feeds down into material: their thrust, evaluated once per tick from the
//! tip's axial feed at the tick's start, joins the tick-mean force on Z, their
//! torque the spindle's; with a speed–torque line ([`spindle`]) the tick runs
//! at the speed the last tick's torque leaves.
//!
//! At the end of the tick the tool removes the material under its disk
//! from the height map, two cells of travel behind the tool (so that the
//! teeth read the uncut material at the periphery, see [`engagement`]); the
//! last two cells of a job's travel stay unremoved. The removal runs behind the tick on a
//! worker thread when the process may have one ([`stock`]'s `behind`: every probe of the map
//! reads what the inline removal would have left, so the same results to the bit; the
//! removed volume joins the line table when the worker gives it back). A stopped spindle whose tool goes into the
//! material deeper than [`FLOOR_SKIM_M`] (at its leading edge, or on average over what it swept
//! since it stopped; a graze of the stock's top by the servo's micrometres is not) is the fault
//! `spindle_off_in_cut`: the tool crashes into the stock.
//!
//! The vibration (tool point minus commanded point, averaged over groups of
//! sub-steps at four samples per period of the tool mode, [`substeps`]) feeds
//! the chatter detector ([`monitor`]), whose analysis runs behind the tick on
//! a worker thread when the process may have one ([`monitor_feed`]: the same
//! samples in the same order, the same results to the bit).

pub mod drilling;
pub mod engagement;
pub mod force;
mod free;
pub mod in_job;
pub mod lines;
pub mod mode;
pub mod monitor;
pub mod monitor_feed;
pub mod phasor;
pub mod quiet;
pub mod regeneration;
pub mod spectrum;
pub mod spindle;
pub mod stock;
pub mod tool;

use crate::error::{Error, Result};
use crate::params::{ComplianceModel, ComplianceParams};
use engagement::Engagement;
use force::{cutting_speed, process_damping_force, tangential_force, tooth_force, Material};
use free::FreeModes;
use lines::{EngagedArc, LineTable, TickFigures};
use mode::ToolMode;
use monitor::{ChatterReport, Monitor, MonitorParams};
use monitor_feed::{FeedCell, MonitorFeed};
use phasor::{Heading, Phasor};
use regeneration::{chip_thickness, History, Stencil};
use std::f64::consts::PI;
use stock::{Stock, StockParams};
use tool::{Cutter, Tool};

/// Axial engagement below which a cutting tooth does not count in the chip statistics
/// (thickest and mean chip of the line table), m. A flat end mill following the floor the
/// previous pass left dips into it by the Z drive's following error under the helix's
/// axial pull (≈ 1–3 µm on the default drive), and a tooth there sees the full feed per
/// tooth over that micrometre: the end of the tool skimming the floor, not a peripheral
/// chip (a sharp carbide edge is rounded by 5–10 µm, so below that it only ploughs). Its
/// force still acts; only the chip-load figures ignore it.
pub const FLOOR_SKIM_M: f64 = 5e-6;

/// Longest delay line, samples (beyond it the oldest sample is used).
pub const MAX_HISTORY: usize = 1 << 21;
/// Tooth periods of surface memory (multiple regeneration, [`regeneration`]):
/// the chip is cut from the surface the last `REGEN_PERIODS` teeth left.
pub const REGEN_PERIODS: usize = 4;
/// Most sub-steps per servo tick.
pub const MAX_SUBSTEPS: usize = 4096;
/// Sub-steps per vibration period of the stiffest tool mode (see [`substeps`]).
pub const SUBSTEPS_PER_MODE_PERIOD: f64 = 7.2;
/// Mini-steps of a sub-step in which a tooth enters or leaves the cut (see
/// [`substeps`], "Entries and exits").
pub const EVENT_SPLIT: usize = 4;
/// How far past 0 or π a cutting tooth's immersion angle still joins the line's
/// engagement arc ([`EngagedArc`]), rad: 5°. A steady cut's chip direction is tilted
/// off the commanded feed's by its following error and vibration (the default tool's
/// chattering passes: ≈ 1°); beyond, a tooth cuts behind the tool (a vibrating tool
/// leaving a plunge touches its hole's wall there: seen at −80° in
/// `tests/test_engagement_arc.py`'s passes), which is no part of the cut's arc.
pub const ARC_BEHIND_RAD: f64 = 5.0 * PI / 180.0;
/// Sub-steps after such a one that the modes step with the ramp instead of the
/// cubic (whose four samples would straddle the force's jump).
pub const RAMP_AFTER_EVENT: usize = 2;
/// Fewest sub-steps a tick at which a tick tests whether its teeth can cut ([`quiet`]).
pub const QUIET_MIN_SUBSTEPS: usize = 6;
#[cfg(test)]
thread_local! {
    /// Tests only: the quiet test without its chip bound ([`quiet`]), the height test
    /// alone (on this thread), to count the ticks the chip bound clears.
    pub(crate) static NO_CHIP_BOUND: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}
/// Chatter-monitor samples per vibration period of the stiffest tool mode.
pub const MONITOR_SAMPLES_PER_MODE_PERIOD: f64 = 3.6;

/// Sub-steps per servo tick `ts` (s) and chatter-monitor samples per tick
/// (a divisor of the sub-steps) for a spindle up to `rpm_max` and tool modes up
/// to `f_mode` Hz (0: none).
///
/// # The step and its error
/// Between two force updates the tool mode is linear and is advanced exactly
/// ([`mode`]: the maps of one Van Loan exponential); what is approximated is
/// the force the mode feels over a sub-step: the cubic through its last four
/// samples, the newest at the predicted end point (Heun's predictor, then a
/// cubic corrector; [`mode`] "The cubic force hold"). The drives' tick-mean force
/// and the torque stay the trapezoid of the samples. Two rules fix the sub-step `δ`:
/// - `δ ≤ T/substeps_per_tooth` (the tooth's entry and exit and the delay line
///   resolve the tooth period `T`);
/// - `δ ≤ 1/(7.2 f_n)`: the regenerative force oscillates at the chatter
///   frequency `≈ f_n`; the cubic hold misses `e^{iωt}` over a step by
///   `(19/720)(ωδ)⁴` in the mean (the ramp's: `(ωδ)²/12`), and the mode
///   fed the exact samples of a force within 5 % of its frequency settles within
///   1.2 % in amplitude and 11 mrad in phase of the closed form at 7.3 steps
///   per period (0.8 % and 6.4 mrad at 8.2, 0.19 % and 0.9 mrad at 12.3), a
///   relative error of the cutting stiffness, so of the critical depth (the depth
///   scales it); the cubic delay line adds at most `(9/16)(ωδ)⁴/24 = 1.3 %` there
///   (its worst fractional lag). A Ø6 mm carbide end mill's mode (11 kHz) at 5 kHz
///   servo: 16 sub-steps of 12.5 µs per tick (18 of 11.1 µs until session 30, at
///   8 a period: ≈ 5 % more of the job's time; the job's verdicts against the
///   lobes and a run four times finer, `tests/test_cutting_substeps.py`, hold at 16).
///
/// # Entries and exits
/// A tooth's force jumps where it enters or leaves the cut (the material's
/// boundary, the chip's zero crossing with the edge force, the minimum chip):
/// sampled at the sub-step ends, the jump is located to a sub-step, an impulse
/// error of up to `|ΔF| δ/2` per event, first order in `δ` and broadband — it
/// feeds the lightly damped mode at its resonance. That, not the hold, is what
/// coarser sub-steps got wrong: at 18 sub-steps a tick with the jumps sampled,
/// the samples' vibration came out 3–8 % above a converged run (81 a tick), at 27
/// 2–10 % (non-harmonic RMS of the worst window: chatter_stable +10 %, parametric
/// +17 %). So a sub-step whose set of cutting teeth differs at its two ends is done
/// again as [`EVENT_SPLIT`] mini-steps (the ramp-held Heun step on maps of
/// `δ/EVENT_SPLIT`, the teeth evaluated at each mini-step's end): the jump is then
/// located to `δ/4`, its impulse error at most `|ΔF| δ/8`, and the next
/// [`RAMP_AFTER_EVENT`] sub-steps hold the force as the ramp (the cubic through
/// samples across a jump rings). At 18 sub-steps with the split, the samples'
/// non-harmonic RMS lies within 0.5–2 % of the converged run on slot, chatter,
/// chatter_stable, arcs, pocket, within 5–7 % on inch and parametric (single windows
/// at an entry; 27 without the split: 1.6 % and 17 %); the convergence test
/// against 72 sub-steps with the split is `tests/test_cutting_substeps.py`.
///
/// The chatter monitor sees the vibration's exact mean over groups of sub-steps
/// (`SampleGroup`) at `≥ 3.6 f_n` (the mode inside its Nyquist band; the mean passes
/// it with `sinc(π f_n/f_s) ≥ 0.87`, which [`monitor`] divides out) — the servo rate
/// alone (Nyquist 2.5 kHz) would alias an 11 kHz chatter onto a wrong frequency or
/// average it away. The default tool: 8 samples a tick, 40 kHz.
pub fn substeps(
    substeps_per_tooth: u32,
    ts: f64,
    tooth_period_min: f64,
    f_mode: f64,
) -> (f64, usize) {
    if !tooth_period_min.is_finite() {
        return (1.0, 1);
    }
    let by_tooth = (substeps_per_tooth as f64 * ts / tooth_period_min).ceil();
    let by_mode = (SUBSTEPS_PER_MODE_PERIOD * ts * f_mode).ceil();
    let per_tick = (MONITOR_SAMPLES_PER_MODE_PERIOD * ts * f_mode)
        .ceil()
        .clamp(1.0, MAX_SUBSTEPS as f64);
    let n = by_tooth.max(by_mode).max(1.0);
    ((n / per_tick).ceil() * per_tick, per_tick as usize)
}

/// `x` with at least three significant digits: whole units from 100 up (814, 1701,
/// 279824), three significant digits below (5.86, 0.0302, 0.00000724). A fixed
/// `{:.0}` printed the 0.03 N a Ø0.2 mm engraver survives as "0 N" (the session-24
/// trial).
pub fn sig3(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || x.abs() >= 99.95 {
        return format!("{x:.0}");
    }
    let digits = (2 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.digits$}")
}

/// Everything the cutting process needs (the machine file's `tool`,
/// `material`, `stock` and `cutting` sections).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CuttingParams {
    pub tool: Tool,
    pub material: Material,
    pub stock: StockParams,
    /// Minimum sub-steps per tooth period at the job's fastest spindle speed.
    pub substeps_per_tooth: u32,
    /// What the tool survives (the `tool_overload` fault).
    pub strength: tool::ToolStrength,
    /// Whether the axial force component (Z) is computed.
    pub axial_force: bool,
    /// Minimum chip thickness, m: a tooth whose uncut chip is thinner does not
    /// cut (it ploughs over the edge radius; no chip forms). It also keeps the
    /// height map's sub-cell ambiguity at walls the tool has already cut — the
    /// wall of a plunged hole, read as material over the whole hole depth —
    /// from turning a µm of servo vibration into a deep cut. 0 gives eq. (12)–(13)
    /// exactly.
    pub min_chip_m: f64,
    pub monitor: MonitorParams,
    /// End cutting (thrust and torque of a tool feeding down its axis,
    /// [`drilling`]); `None`: off.
    pub drilling: Option<drilling::DrillingParams>,
    /// The spindle's speed–torque line ([`spindle`]); `None`: the speed holds.
    pub spindle: Option<spindle::SpindleLine>,
}

impl CuttingParams {
    /// Check what [`Tool::new`] and [`Stock::new`] do not; errors name the key path.
    pub fn validate(&self) -> Result<()> {
        Tool::new(
            self.tool.diameter_m,
            self.tool.teeth as i64,
            self.tool.flute_length_m,
        )?;
        self.material.validate()?;
        self.strength.validate()?;
        if !(self.min_chip_m.is_finite() && self.min_chip_m >= 0.0) {
            return Err(Error::param(
                "cutting.min_chip_thickness_m",
                format!("must be finite and >= 0, got {}", self.min_chip_m),
            ));
        }
        if self.substeps_per_tooth == 0 || self.substeps_per_tooth > 10_000 {
            return Err(Error::param(
                "cutting.substeps_per_tooth",
                format!("must be in 1..=10000, got {}", self.substeps_per_tooth),
            ));
        }
        let m = &self.monitor;
        if !(m.window_s.is_finite() && m.window_s > 0.0) {
            return Err(Error::param(
                "cutting.chatter_window_s",
                format!("must be > 0, got {}", m.window_s),
            ));
        }
        if !(m.threshold_m.is_finite() && m.threshold_m >= 0.0) {
            return Err(Error::param(
                "cutting.chatter_threshold_m",
                format!("must be >= 0, got {}", m.threshold_m),
            ));
        }
        if !(m.min_frequency_hz.is_finite() && m.min_frequency_hz >= 0.0) {
            return Err(Error::param(
                "cutting.chatter_min_frequency_hz",
                format!("must be >= 0, got {}", m.min_frequency_hz),
            ));
        }
        if !(m.feed_ratio.is_finite() && m.feed_ratio >= 0.0) {
            return Err(Error::param(
                "cutting.chatter_level_of_feed",
                format!("must be >= 0, got {}", m.feed_ratio),
            ));
        }
        Ok(())
    }
}

/// A fault of the cutting process.
#[derive(Debug, Clone, PartialEq)]
pub struct CutFault {
    /// `spindle_off_in_cut`, `tool_overload`, `tool_broken`.
    pub kind: &'static str,
    pub time_s: f64,
    pub line: i32,
    pub message: String,
}

/// Metrics accumulated at the sub-step rate.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CuttingSummary {
    /// Peak |force on the tool| per axis, N.
    pub peak_force_n: [f64; 3],
    /// Time at which each peak occurred, s.
    pub peak_force_time_s: [f64; 3],
    /// Time with at least one tooth cutting, s.
    pub cutting_time_s: f64,
    /// Material removed from the height map, m³.
    pub removed_volume_m3: f64,
    /// Of it, what the tool went through with the spindle stopped, m³: no tooth cut it
    /// (no force acts), the map only records where the crashing tool went.
    pub removed_stopped_m3: f64,
    /// Largest deviation of the tool point from the commanded point, normal
    /// to the commanded feed direction in XY, while cutting: the location
    /// error of the wall the periphery leaves, m.
    pub surface_error_m: f64,
    /// Time of that largest deviation, s, and its line.
    pub surface_error_time_s: f64,
    pub surface_error_line: i32,
    pub chatter: ChatterReport,
    pub faults: Vec<CutFault>,
    /// The per-line table ([`lines`]), rows in order of first appearance.
    pub lines: Vec<lines::LineStats>,
    /// Sub-step, s, and sub-steps per servo tick.
    pub substep_s: f64,
    pub substeps_per_tick: usize,
}

/// Range of the spindle's speed over a job, |rpm|: it sizes the sub-steps
/// (fastest speed) and the delay line (slowest turning speed) before the
/// first tick, so a job streamed in chunks declares it up front.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RpmRange {
    /// Lowest nonzero |rpm| (∞ when the spindle never turns).
    pub min_abs_nonzero: f64,
    /// Highest |rpm| (0 when the spindle never turns).
    pub max_abs: f64,
}

impl RpmRange {
    /// A spindle that never turns.
    pub const STOPPED: RpmRange = RpmRange {
        min_abs_nonzero: f64::INFINITY,
        max_abs: 0.0,
    };

    /// The range of per-tick speeds (each finite, |rpm| ≤ 1e6).
    pub fn of(spindle_rpm: &[f64]) -> Result<Self> {
        if let Some(k) = spindle_rpm
            .iter()
            .position(|v| !v.is_finite() || v.abs() > 1e6)
        {
            return Err(Error::input(
                "spindle_rpm",
                format!(
                    "sample {k} must be finite with |rpm| <= 1e6, got {}",
                    spindle_rpm[k]
                ),
            ));
        }
        let max_abs = spindle_rpm.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let min_abs_nonzero = spindle_rpm
            .iter()
            .filter(|v| **v != 0.0)
            .fold(f64::INFINITY, |a, v| a.min(v.abs()));
        Ok(RpmRange {
            min_abs_nonzero,
            max_abs,
        })
    }

    /// `0 < min ≤ max ≤ 1e6`, or the stopped spindle.
    pub fn validate(&self) -> Result<()> {
        let (lo, hi) = (self.min_abs_nonzero, self.max_abs);
        if *self == Self::STOPPED || (lo > 0.0 && lo <= hi && hi <= 1e6) {
            return Ok(());
        }
        Err(Error::input(
            "spindle_rpm_range",
            format!("must satisfy 0 < min <= max <= 1e6, got ({lo}, {hi})"),
        ))
    }

    /// Every speed of `spindle_rpm` (ticks from `first_tick` on) is finite
    /// and within the range (or 0).
    pub fn check(&self, spindle_rpm: &[f64], first_tick: usize) -> Result<()> {
        // One pass without an early exit first (this runs over every tick of every
        // chunk): a speed that is 0, or whose `|v|` is in `[min, max]` and at most 1e6,
        // passes both tests below (it is finite; a NaN passes no comparison). Eight
        // independent flags vectorise; the scans, which name the bad sample, run only
        // after a flag is set (and are the verdict then).
        let (lo, hi) = (self.min_abs_nonzero, self.max_abs);
        let mut bad = [false; 8];
        let chunks = spindle_rpm.chunks_exact(8);
        let tail = chunks.remainder();
        let pass = |v: f64| v == 0.0 || (v.abs() >= lo && v.abs() <= hi && v.abs() <= 1e6);
        for c in chunks {
            for (b, &v) in bad.iter_mut().zip(c) {
                *b |= !pass(v);
            }
        }
        for (b, &v) in bad.iter_mut().zip(tail) {
            *b |= !pass(v);
        }
        if !bad.contains(&true) {
            return Ok(());
        }
        if let Some(k) = spindle_rpm
            .iter()
            .position(|v| !v.is_finite() || v.abs() > 1e6)
        {
            return Err(Error::input(
                "spindle_rpm",
                format!(
                    "sample {} must be finite with |rpm| <= 1e6, got {}",
                    first_tick + k,
                    spindle_rpm[k]
                ),
            ));
        }
        let outside =
            |v: f64| v != 0.0 && (v.abs() < self.min_abs_nonzero || v.abs() > self.max_abs);
        if let Some(k) = spindle_rpm.iter().position(|v| outside(*v)) {
            return Err(Error::input(
                "spindle_rpm",
                format!(
                    "sample {} = {} is outside the declared range |rpm| in [{}, {}]",
                    first_tick + k,
                    spindle_rpm[k],
                    self.min_abs_nonzero,
                    self.max_abs
                ),
            ));
        }
        Ok(())
    }
}

/// The cutting process of a job (see the module documentation).
#[derive(Debug, Clone)]
pub struct CuttingProcess {
    p: CuttingParams,
    stock: Stock,
    engagement: Engagement,
    history: History,
    modes: [Option<ToolMode>; 3],
    /// The chatter monitor, its analysis on a worker thread when the process may
    /// have one ([`monitor_feed`]).
    monitor: FeedCell,
    ts: f64,
    n_sub: usize,
    /// Sub-steps per chatter-monitor sample.
    group: usize,
    delta: f64,
    /// Spindle angle θ of tooth 0, rad, in [0, 2π).
    phase: f64,
    /// The spindle's turn per sub-step `Δθ` and its `(cos Δθ, sin Δθ)` ([`phasor`]),
    /// computed again when `Δθ` changes.
    turn: (f64, (f64, f64)),
    /// `(Δθ, (cos, sin) of the tick's turn n·Δθ)` ([`quiet`]), kept as `turn`.
    tick_turn: (f64, (f64, f64)),
    /// The terms of the last spindle speed a tick ran at ([`CuttingProcess::speed_terms`]).
    speed: SpeedTerms,
    /// Tooth 0's direction at the tick's start, carried from tick to tick by
    /// `tick_turn` for the quiet test, exact where the teeth are evaluated ([`phasor`]).
    heading: Heading,
    /// The quiet test's height verdicts of earlier ticks by sector ([`quiet::ClearCache`]).
    clear_cache: quiet::ClearCache,
    /// Whether a tick may skip the teeth ([`quiet`]) and step freely (`tick`'s free
    /// tick); off only to check that they change nothing (tests).
    skip_teeth: bool,
    /// Ticks near the stock whose teeth were skipped ([`quiet`]), and free ticks.
    quiet_ticks: u64,
    free_ticks: u64,
    /// Tooth pitch rotation (cos Δ, sin Δ).
    pitch: (f64, f64),
    /// The last tick's end for the engagement arc ([`ArcEnd`]).
    arc_end: ArcEnd,
    /// Tool points queued for removal (a quarter cell apart), oldest first:
    /// the map is lowered at the oldest, `LAG_CELLS` cells behind the tool.
    pending: [[f64; 3]; LAG_SLOTS],
    pending_len: usize,
    pending_head: usize,
    /// Where the map was last lowered.
    last_removed: Option<[f64; 3]>,
    crashing: bool,
    /// Whether the queued tool points were reached with the spindle stopped (`None` before
    /// the first): the queue is flushed where that changes ([`CuttingProcess::flush_queue`]).
    queue_stopped: Option<bool>,
    /// While the spindle stands: the volume the tool removed, m³, and the area its disk
    /// swept over the map, m² (the `spindle_off_in_cut` test, [`CuttingProcess::remove_material`]).
    off_removed_m3: f64,
    off_swept_m2: f64,
    /// Whether the delay line holds the present instant already.
    started: bool,
    /// Time of the last tick in which a tooth cut, s.
    last_cut_t: f64,
    force: [f64; 3],
    /// The modes' maps over a mini-step `δ/EVENT_SPLIT` (their state is `modes`'),
    /// for the sub-steps in which a tooth enters or leaves ([`CuttingProcess::split`]).
    fine: [Option<ToolMode>; 3],
    /// Sub-steps left to step with the ramp after such a one (`RAMP_AFTER_EVENT`).
    ramp_left: usize,
    /// The delay line's XY at `lag·(j + 1)` read ahead for the tick's sub-step ends
    /// ([`History::read_ahead_rows`]): `ahead[i][j]` after `i` pushes, a sub-step's
    /// delayed points side by side (one copy for its teeth).
    ahead: Vec<[[f64; 2]; REGEN_PERIODS]>,
    /// A free tick's monitor samples of one pass ([`free::CHUNK`] sub-steps): each group
    /// mean closed there and its instant, `[..closed]` written by the pass. Kept here
    /// rather than on the stack: a stack array would be zeroed every pass (a 768-byte
    /// `memset` call a free tick, ≈ 1 % of the pocket's ticking thread, session 17).
    free_samples: [(f64, [f64; 2]); free::CHUNK],
    /// The delay line's stencils at the lags the ticks read, kept while the lag holds.
    stencils: Stencils,
    /// The force on the tool at the two sub-step ends before the present one,
    /// `[F_{k−2}, F_{k−1}]`, N: the modes' cubic force hold ([`mode`]).
    force_history: [[f64; 3]; 2],
    summary: CuttingSummary,
    lines: LineTable,
    /// Largest lateral force the tool survives, N; the line of the last overload.
    force_limit_n: f64,
    /// `(1 − 1e-9)² force_limit_n²`: below it the lateral force is surely under the limit.
    force_check_sq: f64,
    overload_line: Option<i32>,
    /// Whether the tool broke (lateral force past its rupture load): it cuts no more.
    broken: bool,
    /// The job's cutters ([`CuttingProcess::select`]); `p.tool` and `p.strength`
    /// are the active one's, and `broken_cutters` says which broke.
    cutters: Vec<Cutter>,
    /// Per cutter, its modes at rest ([`Cutter::scaled_mode`], stepped by `delta`),
    /// and stepped by `delta / EVENT_SPLIT`.
    cutter_modes: Vec<[Option<ToolMode>; 3]>,
    cutter_fine: Vec<[Option<ToolMode>; 3]>,
    active: usize,
    broken_cutters: Vec<bool>,
    /// Material removed by a tool change's flush, m³, counted in the next tick's line.
    switch_removed_m3: f64,
    /// The end-cutting model of the cutter ([`drilling`]), if on.
    drilling: Option<drilling::Drilling>,
    /// Spindle torque of the last tick, N·m (it sets the loaded speed, [`spindle`]).
    torque_nm: f64,
}

impl CuttingProcess {
    /// The process for a job at `servo_rate_hz` whose spindle runs at
    /// `spindle_rpm` (one value per tick, signed: + M3, − M4, 0 stopped),
    /// with the three axes' compliance (X, Y, Z), starting with the tool at
    /// `start` (m).
    pub fn new(
        p: &CuttingParams,
        compliance: [&ComplianceParams; 3],
        servo_rate_hz: f64,
        spindle_rpm: &[f64],
        start: [f64; 3],
    ) -> Result<Self> {
        p.validate()?;
        crate::closed_loop::check_rate(servo_rate_hz)?;
        Self::with_rpm_range(
            p,
            compliance,
            servo_rate_hz,
            RpmRange::of(spindle_rpm)?,
            start,
        )
    }

    /// As [`CuttingProcess::new`] for a spindle whose speeds (given tick by
    /// tick to [`CuttingProcess::tick`]) stay within `range`.
    pub fn with_rpm_range(
        p: &CuttingParams,
        compliance: [&ComplianceParams; 3],
        servo_rate_hz: f64,
        range: RpmRange,
        start: [f64; 3],
    ) -> Result<Self> {
        let one = Cutter {
            tool: p.tool,
            strength: p.strength,
            length_m: 0.0,
        };
        Self::with_cutters(p, &[one], compliance, servo_rate_hz, range, start)
    }

    /// As [`CuttingProcess::with_rpm_range`] for a job that changes between
    /// `cutters` ([`CuttingProcess::select`]; the first is in the spindle at
    /// the start, in place of `p.tool` and `p.strength`, its tip at `start`).
    /// `p.tool` and `p.strength` are the machine's own tool, the one whose
    /// bending mode `compliance` is: each cutter's mode is scaled from it
    /// ([`Cutter::scaled_mode`]).
    ///
    /// The sub-steps resolve the tooth period of the cutter with the most
    /// teeth at the fastest speed, and the delay line holds `REGEN_PERIODS`
    /// tooth periods of the one with the fewest at the slowest: with one
    /// cutter, exactly the sizing of that cutter alone.
    pub fn with_cutters(
        p: &CuttingParams,
        cutters: &[Cutter],
        compliance: [&ComplianceParams; 3],
        servo_rate_hz: f64,
        range: RpmRange,
        start: [f64; 3],
    ) -> Result<Self> {
        let first = cutters
            .first()
            .ok_or_else(|| Error::input("cutters", "must hold at least one cutter"))?;
        for c in cutters {
            CuttingParams {
                tool: c.tool,
                strength: c.strength,
                ..*p
            }
            .validate()?;
            if !c.length_m.is_finite() {
                return Err(Error::input(
                    "cutters",
                    format!("a length must be finite, got {}", c.length_m),
                ));
            }
        }
        // Each cutter bends by its own beam, scaled from the machine's tool
        // (`p.tool`, whose mode `compliance` is): [`Cutter::scaled_mode`].
        let reference = Cutter {
            tool: p.tool,
            strength: p.strength,
            length_m: 0.0,
        };
        let cutter_compliance: Vec<[ComplianceParams; 3]> = cutters
            .iter()
            .map(|c| compliance.map(|m| c.scaled_mode(m, &reference)))
            .collect();
        let p = &CuttingParams {
            tool: first.tool,
            strength: first.strength,
            ..*p
        };
        let most_teeth = cutters.iter().map(|c| c.tool).max_by_key(|t| t.teeth);
        let fewest_teeth = cutters.iter().map(|c| c.tool).min_by_key(|t| t.teeth);
        let (most_teeth, fewest_teeth) =
            (most_teeth.unwrap_or(p.tool), fewest_teeth.unwrap_or(p.tool));
        let ts = crate::closed_loop::check_rate(servo_rate_hz)?;
        range.validate()?;
        let (rpm_min, rpm_max) = (range.min_abs_nonzero, range.max_abs);
        // The stiffest tool mode of any cutter, Hz (its undamped natural frequency).
        let f_mode = cutter_compliance
            .iter()
            .flatten()
            .filter(|c| c.model == ComplianceModel::Modal)
            .map(|c| (c.stiffness_n_per_m / c.mass_kg).sqrt() / (2.0 * PI))
            .fold(0.0, f64::max);
        let t_min = if rpm_max > 0.0 {
            most_teeth.tooth_period(rpm_max)
        } else {
            f64::INFINITY
        };
        let (n_sub, per_sample) = substeps(p.substeps_per_tooth, ts, t_min, f_mode);
        if n_sub > MAX_SUBSTEPS as f64 {
            return Err(Error::input(
                "spindle_rpm",
                format!(
                    "{rpm_max} rpm needs {n_sub} sub-steps per servo tick (> {MAX_SUBSTEPS}): \
                     lower cutting.substeps_per_tooth or raise servo.rate_hz"
                ),
            ));
        }
        let n_sub = n_sub as usize;
        let delta = ts / n_sub as f64;
        // A drooping spindle turns down to MIN_FRACTION of its programmed speed.
        let slowest = match p.spindle {
            Some(_) => spindle::MIN_FRACTION * rpm_min,
            None => rpm_min,
        };
        let capacity = if rpm_min.is_finite() {
            ((REGEN_PERIODS as f64 * fewest_teeth.tooth_period(slowest) / delta).ceil() as usize
                + 8)
            .min(MAX_HISTORY)
        } else {
            8
        };
        let modes_at = |step: f64| -> Vec<[Option<ToolMode>; 3]> {
            cutter_compliance
                .iter()
                .map(|axes| {
                    axes.each_ref().map(|c| {
                        (c.model == ComplianceModel::Modal).then(|| {
                            ToolMode::new(c.mass_kg, c.stiffness_n_per_m, c.damping_n_s_per_m, step)
                        })
                    })
                })
                .collect()
        };
        let cutter_modes = modes_at(delta);
        let cutter_fine = modes_at(delta / EVENT_SPLIT as f64);
        let (modes, fine) = (cutter_modes[0], cutter_fine[0]);
        let mut stock = Stock::new(&p.stock)?;
        // The removal behind the tick on a worker of its own ([`stock`]'s `behind`: the
        // same map, volumes and forces to the bit), unless one CPU or MINIMILL_THREADS=1,
        // for a tool with a mode. A rigid tool's tick is short, and the worker's cost
        // (its wake-ups, the map's cache lines moving between the cores: ≈ 20 % more CPU
        // for the process) outweighed it: the six-minute raster's wall time 1.55–2.90 s
        // against 1.65–3.38 s inline, slower in 4 of 6 side-by-side runs.
        if crate::threads::allowed() && f_mode > 0.0 {
            stock.set_behind(true);
        }
        let engagement = Engagement::new(&p.tool, &stock);
        let pitch = p.tool.pitch();
        Ok(CuttingProcess {
            p: *p,
            engagement,
            stock,
            history: History::new(capacity),
            modes,
            monitor: FeedCell::new(MonitorFeed::new(
                Monitor::new(p.monitor, servo_rate_hz * per_sample as f64),
                // A rigid tool's monitor samples at the servo rate: its analysis
                // costs less than handing the samples over (≈ 7 % of the rigid
                // job's CPU time, measured), so it stays inline.
                crate::threads::allowed() && f_mode > 0.0,
            )),
            ts,
            n_sub,
            group: n_sub / per_sample,
            delta,
            phase: 0.0,
            turn: (0.0, (1.0, 0.0)),
            speed: SpeedTerms::NONE,
            tick_turn: (0.0, (1.0, 0.0)),
            heading: Heading::NONE,
            clear_cache: quiet::ClearCache::default(),
            skip_teeth: true,
            quiet_ticks: 0,
            free_ticks: 0,
            pitch: (pitch.cos(), pitch.sin()),
            arc_end: ArcEnd::default(),
            pending: [start; LAG_SLOTS],
            pending_len: 1,
            pending_head: 0,
            last_removed: None,
            crashing: false,
            queue_stopped: None,
            off_removed_m3: 0.0,
            off_swept_m2: 0.0,
            started: false,
            last_cut_t: f64::NEG_INFINITY,
            force: [0.0; 3],
            force_history: [[0.0; 3]; 2],
            ahead: vec![[[0.0; 2]; REGEN_PERIODS]; n_sub + 1],
            free_samples: [(0.0, [0.0; 2]); free::CHUNK],
            stencils: Stencils::at(f64::NAN),
            fine,
            ramp_left: 0,
            lines: LineTable::default(),
            force_limit_n: p.strength.force_limit_n(&p.tool),
            force_check_sq: force_check_sq(p.strength.force_limit_n(&p.tool)),
            overload_line: None,
            broken: false,
            cutters: cutters.to_vec(),
            cutter_modes,
            cutter_fine,
            active: 0,
            broken_cutters: vec![false; cutters.len()],
            switch_removed_m3: 0.0,
            torque_nm: 0.0,
            drilling: p
                .drilling
                .map(|d| {
                    // The longest tooth period the job turns (its fewest edges at its
                    // slowest, drooping, speed): how far back the tip's heights reach.
                    let period = if slowest > 0.0 && slowest.is_finite() {
                        fewest_teeth.tooth_period(slowest)
                    } else {
                        0.0
                    };
                    drilling::Drilling::new(
                        &d,
                        p.tool.diameter_m,
                        p.tool.teeth,
                        p.min_chip_m,
                        ts,
                        period,
                    )
                })
                .transpose()?,
            summary: CuttingSummary {
                substep_s: delta,
                substeps_per_tick: n_sub,
                ..Default::default()
            },
        })
    }

    /// Mean force on the tool over the last tick, N (the axes feel `−` this).
    #[inline]
    pub fn force(&self) -> [f64; 3] {
        self.force
    }

    /// The cutters of the job and the index of the one in the spindle.
    pub fn cutters(&self) -> (&[Cutter], usize) {
        (&self.cutters, self.active)
    }

    /// Put cutter `i` (of [`CuttingProcess::with_cutters`]) in the spindle
    /// before the next tick, its tip at `tip` (m): a tool change.
    ///
    /// The old tool's queued removal (the last `LAG_CELLS` cells of its
    /// travel) is done with its radius first (counted in the next tick's
    /// line), so that the map holds all it cut; the new tool starts its queue
    /// at its tip with a whole disk (the incremental sweep from the last
    /// removal assumes one radius). Its geometry, teeth, strength, bending
    /// mode ([`Cutter::scaled_mode`], at rest: a tool just put in the spindle
    /// does not vibrate) and whether it broke earlier in the job are its own
    /// from then on; the spindle angle and the delay line of tool points carry
    /// over. An index past the set is ignored (the job checks its chunks).
    pub fn select(&mut self, i: usize, tip: [f64; 3]) {
        if i == self.active || i >= self.cutters.len() {
            return;
        }
        self.flush_queue(None);
        self.broken_cutters[self.active] = self.broken;
        self.active = i;
        self.modes = self.cutter_modes[i];
        self.fine = self.cutter_fine[i];
        self.ramp_left = 0;
        self.force_history = [[0.0; 3]; 2];
        let c = self.cutters[i];
        self.p.tool = c.tool;
        self.p.strength = c.strength;
        self.engagement = Engagement::new(&c.tool, &self.stock);
        let pitch = c.tool.pitch();
        self.pitch = (pitch.cos(), pitch.sin());
        self.force_limit_n = c.strength.force_limit_n(&c.tool);
        self.force_check_sq = force_check_sq(self.force_limit_n);
        self.drilling = self
            .drilling
            .as_ref()
            .map(|d| d.for_cutter(c.tool.diameter_m, c.tool.teeth));
        self.overload_line = None;
        self.broken = self.broken_cutters[i];
        self.pending = [tip; LAG_SLOTS];
        self.pending_len = 1;
        self.pending_head = 0;
        self.last_removed = None;
    }

    /// Run the chatter monitor's analysis inline (`false`) or on a worker thread
    /// (`true`, [`monitor_feed`]); before the first tick (later: ignored). By
    /// default on a worker for a tool with a mode, unless `MINIMILL_THREADS=1` or
    /// one CPU; the results are the same either way.
    pub fn set_monitor_thread(&mut self, on: bool) {
        self.monitor.get_mut().set_threaded(on);
    }

    /// Lower the height map on a worker thread behind the tick (`true`, [`stock`]'s
    /// `behind`) or inline (`false`); by default behind unless `MINIMILL_THREADS=1` or
    /// one CPU. The results are the same either way. Returns whether it is behind.
    pub fn set_removal_thread(&mut self, on: bool) -> bool {
        self.stock.settle();
        self.take_removed();
        self.stock.set_behind(on)
    }

    /// Tool-side mode deflection per axis, m (0 for non-modal axes).
    #[inline]
    pub fn deflection(&self) -> [f64; 3] {
        let mut q = [0.0; 3];
        for (i, m) in self.modes.iter().enumerate() {
            if let Some(m) = m {
                q[i] = m.deflection();
            }
        }
        q
    }

    /// Tool-side mode deflection velocity in X and Y, m/s (0 for non-modal axes).
    #[inline]
    fn deflection_velocity(&self) -> [f64; 2] {
        let mut v = [0.0; 2];
        for (vi, m) in v.iter_mut().zip(&self.modes) {
            if let Some(m) = m {
                *vi = m.z[1];
            }
        }
        v
    }

    /// Let ticks skip the teeth where none can cut and step freely where no force
    /// acts (`true`, the default; the same results to the bit, [`quiet`]) or evaluate
    /// every tick in full (`false`).
    pub fn set_skip_teeth(&mut self, on: bool) {
        self.skip_teeth = on;
    }

    /// Ticks near the stock whose teeth were skipped ([`quiet`]), and ticks stepped
    /// freely (no tooth evaluated, no force in the modes' hold), so far.
    pub fn skipped_ticks(&self) -> (u64, u64) {
        (self.quiet_ticks, self.free_ticks)
    }

    /// The height map.
    pub fn stock(&self) -> &Stock {
        &self.stock
    }

    /// Metrics so far (the chatter report included).
    pub fn summary(&self) -> CuttingSummary {
        let mut s = self.summary.clone();
        s.removed_volume_m3 = self.stock.removed_volume_m3();
        // The windows the line table has not had yet ([`monitor_feed`]: with the
        // analysis on a worker, all of them).
        let mut lines = self.lines.clone();
        s.chatter = self.monitor.sync(|report, windows| {
            for w in windows {
                lines.add_window(w);
            }
            report.clone()
        });
        // The removals' volumes the tick has not had back yet ([`stock`]'s `behind`), and
        // a flush's the next tick would have counted (the spindle stopping or a tool change
        // in the job's last tick): the last line's.
        self.stock.peek_removed(|l, d| lines.add_removed(l, d));
        if let (Some(line), true) = (lines.last_line(), self.switch_removed_m3 != 0.0) {
            lines.add_removed(line, self.switch_removed_m3);
        }
        s.lines = lines.rows().to_vec();
        s
    }

    /// One servo tick from `t` (s) on source `line` with the spindle at
    /// `rpm`: sleds at `sled` (m) moving at `sled_vel` (m/s), commanded
    /// point `reference` moving at `ref_vel`. Returns the mean force on the
    /// tool over the tick, N.
    // The tick's inputs are the machine state (time, line, spindle, sled and
    // reference position/velocity); a struct for them would be built every tick.
    // Always inlined: the job compiles its tick loop for AVX2 as well (job.rs),
    // and the cutting tick inside it then gets single-instruction rounding.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn tick(
        &mut self,
        t: f64,
        line: i32,
        rpm: f64,
        sled: &[f64; 3],
        sled_vel: &[f64; 3],
        reference: &[f64; 3],
        ref_vel: &[f64; 3],
    ) -> [f64; 3] {
        let tool = self.p.tool;
        // The loaded speed on the spindle's speed–torque line ([`spindle`]).
        let rpm = self
            .p
            .spindle
            .map_or(rpm, |s| s.loaded(rpm, self.torque_nm));
        let spinning = rpm != 0.0;
        // M3 (rpm > 0) turns clockwise seen from above: θ decreases.
        let sense = if rpm > 0.0 { -1.0 } else { 1.0 };
        let SpeedTerms {
            dtheta,
            lag,
            f_tp,
            t_tooth,
            ..
        } = self.speed_terms(rpm);
        let q0 = self.deflection();
        let flexible_xy = self.modes[0].is_some() || self.modes[1].is_some();
        let flexible = flexible_xy || self.modes[2].is_some();
        let near = spinning
            && !self.broken
            && self.stock.may_touch(
                sled[0] + q0[0],
                sled[1] + q0[1],
                self.engagement.max_probe_radius() + 1e-3,
                sled[2] + q0[2],
            );
        if self.turn.0 != dtheta {
            self.turn = (dtheta, Phasor::step_of(dtheta));
        }
        let delta = self.delta;
        let point = |tau: f64, q: &[f64; 3]| -> [f64; 3] {
            [
                sled[0] + sled_vel[0] * tau + q[0],
                sled[1] + sled_vel[1] * tau + q[1],
                sled[2] + sled_vel[2] * tau + q[2],
            ]
        };
        let mut q = q0;
        let mut p = point(0.0, &q);
        // The previous tick's last sample is this instant, extrapolated: correct it.
        if self.started {
            self.history.replace_newest(p);
        } else {
            self.history.push(p);
            self.started = true;
        }
        // The delays are read at fixed lags over the tick: their stencils once, and
        // kept for the next ticks at the same lag ([`Stencils`]); before [`quiet`],
        // whose chip bound reads the line through them.
        if self.stencils.lag.to_bits() != lag.to_bits() {
            self.stencils = Stencils::at(lag);
        }
        for (j, s) in self.stencils.main.iter_mut().enumerate() {
            if s.is_none() {
                *s = self.history.stencil(lag * (j + 1) as f64);
            }
        }
        let stencils = self.stencils.main;
        // Near the stock, but no tooth can reach material in this tick ([`quiet`]): the
        // tick is stepped as one away from it (the same zeros from the teeth, the same
        // modes, delay line and monitor samples), without the teeth and the delays.
        // Only where the teeth would be evaluated at enough sub-steps to pay for the
        // test (≈ 60 ns a tick): the default tool's 18 a tick, not the rigid tool's 3
        // (two teeth at three sub-steps cost about as much; the six-minute raster ran
        // 5 % slower with it, session 13).
        let quiet = near
            && self.skip_teeth
            && self.n_sub >= QUIET_MIN_SUBSTEPS
            && self.force_history == [[0.0; 3]; 2]
            && {
                // Tooth 0's direction within the test's margin: carried ([`phasor`]).
                let rho = self.engagement.max_probe_radius();
                let start = self.heading.near(self.phase, rho);
                self.teeth_clear(sled, sled_vel, dtheta, start, self.phase, &stencils[0])
            };
        let near_teeth = near && !quiet;
        // Process damping's C/V_c ([`force::process_damping_force`]); 0: none. Only the
        // teeth read it (a division the free ticks need not wait for).
        let pd = if near_teeth
            && spinning
            && flexible_xy
            && self.p.material.process_damping_n_per_m > 0.0
        {
            self.p.material.process_damping_n_per_m / cutting_speed(tool.diameter_m, rpm)
        } else {
            0.0
        };
        // Tooth 0's direction where the teeth read it (near the stock, not quiet): from
        // the spindle angle at the tick's start, then rotated by Δθ per sub-step
        // ([`phasor`]: within 6kε after k sub-steps). Elsewhere nothing reads it.
        let start = if near_teeth {
            self.heading.exact(self.phase)
        } else {
            (1.0, 0.0)
        };
        let mut dir = Phasor::new(start, self.turn.1);
        // Unit normal to the commanded feed in XY (for the surface error where a tooth
        // cut, so only near the teeth: a square root and two divisions the free ticks
        // need not wait for).
        let vn = (ref_vel[0] * ref_vel[0] + ref_vel[1] * ref_vel[1]).sqrt();
        let normal = if near_teeth && vn > 1e-9 {
            [-ref_vel[1] / vn, ref_vel[0] / vn]
        } else {
            [0.0, 0.0]
        };
        // The immersion angle's `φ = 0` ([`EngagedArc`]): the commanded feed's left
        // normal for M3 (`sense` −1), its right for M4. Without a feed in XY (a
        // plunge, a dwell) there is no such angle, and the tick's teeth join no arc.
        // With the feed `u = (normal₁, −normal₀)` beside it: `cos φ = n·frame[..2]`,
        // `sin φ = n·frame[2..]` (the tooth ahead of the tool has `sin φ > 0` either way).
        let frame = [
            -sense * normal[0],
            -sense * normal[1],
            normal[1],
            -normal[0],
        ];
        let has_frame = normal != [0.0, 0.0];
        // When every stencil reaches past the tick's sub-steps, the samples they
        // read are all in the line already: read them for the whole tick at once,
        // in one pass along the line (off the sub-steps' path; the teeth read them
        // only near the stock). At any number of sub-steps: a rigid tool's 3 as
        // fast as the per-sub-step reads of the line before b79c22b, 18 a tick
        // 5–8 % faster than those (`examples/cut_ticks`, BENCHMARKS.md session 11).
        let ahead = near_teeth
            && stencils
                .iter()
                .all(|s| s.is_some_and(|s| s.back() >= self.n_sub));
        if ahead {
            for (j, s) in stencils.iter().enumerate() {
                if let Some(s) = s {
                    self.history
                        .read_ahead_rows(s, self.n_sub, &mut self.ahead, j);
                }
            }
        }
        let old0 = if near_teeth {
            self.delays_at(ahead, 0, lag, &stencils)
        } else {
            [[0.0; 2]; REGEN_PERIODS]
        };
        // The probe's engagement angle α ([`engagement`]) against the tool's advance
        // over the last tooth period as it stands at the tick's start, held over the
        // tick: it then does not wait for each sub-step's `|Δp|` (a square root and a
        // division on the sub-step's chain of dependent operations, `tick`). Only the
        // teeth read it (near the stock, `near_teeth`: only then are they evaluated,
        // in the tick's sub-steps and its splits).
        let advance = near_teeth.then(|| advance_direction([p[0] - old0[0][0], p[1] - old0[0][1]]));
        let mut fig = TickFigures::default();
        // End cutting over the tick from the tip's state at its start ([`drilling`]).
        // The tip's height is kept every tick: the edges' feed is its descent
        // since the edge before ([`drilling::Drilling::feed_per_rev`]).
        let end = match &mut self.drilling {
            Some(d) => {
                d.record(p[2]);
                if near {
                    let f = d.feed_per_rev(rpm);
                    d.load(&self.stock, &p, f, rpm)
                } else {
                    d.away();
                    drilling::EndCut::default()
                }
            }
            None => drilling::EndCut::default(),
        };
        // (`depth`: the arc's deepest engagement, at the tick's start and every sub-step's
        // end)
        let (mut f0, mut cut0, mut m0, mut mask0, mut deep0, mut depth) = if near_teeth {
            let v0 = self.deflection_velocity();
            let e = self.teeth(&p, dir.dir, &old0, sense, pd, v0, advance);
            (e.f, e.cut, e.torque, e.mask, e.deep, e.b_max)
        } else {
            ([0.0; 3], false, 0.0, 0, 0, 0.0)
        };
        // The engagement arc ([`EngagedArc`]): each tooth turns one way, so under one
        // frame its angle's extremes are its first and last samples in the cut, where
        // the set of deep teeth changes (both sides of the change: below, and between
        // the last tick's end and this tick's start, evaluated again at the corrected
        // point), and where the frame or the line changes: there the last tick's end
        // (this tick's start) joins the last tick's line, and this line's first sample
        // is its first sub-step's end (`arc_first`). (A straight line keeps its frame
        // from tick to tick: nothing to do there.)
        let mut arc_first = false;
        if frame != self.arc_end.frame || line != self.arc_end.line {
            let end = self.arc_end;
            if end.deep != 0 {
                let arc = self.arc_of(end.deep, end.dir, end.frame);
                self.lines.add_arc(end.line, &arc);
            }
            arc_first = has_frame;
        } else if has_frame && deep0 != self.arc_end.deep {
            // The same line and frame, but the tick's start (evaluated again at the
            // corrected point) changed the set of deep teeth: both sides of the change.
            let end = self.arc_end;
            fig.arc.merge(&self.arc_of(end.deep, end.dir, frame));
            fig.arc.merge(&self.arc_of(deep0, dir.dir, frame));
        }
        // The first sub-step's Heun predictor (the force at the tick's start held);
        // each sub-step's corrector gives the next one's ([`ToolMode::step_cubic`]).
        // Only a modal axis's is ever set: a rigid axis's stays 0.
        let mut zp = [nalgebra::Vector2::zeros(); 3];
        for i in 0..3 {
            if let Some(m) = &self.modes[i] {
                zp[i] = m.peek_foh(f0[i], f0[i]);
            }
        }
        let mut f_sum = [0.0; 3];
        let mut f_hist = self.force_history;
        let mut m_sum = 0.0;
        let mut cut = false;
        // The commanded feed per tooth (the chatter monitor's level scales with it).
        let fz = if spinning {
            (ref_vel[0] * ref_vel[0] + ref_vel[1] * ref_vel[1] + ref_vel[2] * ref_vel[2]).sqrt()
                / f_tp
        } else {
            0.0
        };
        // The chatter monitor's samples: the mean vibration over each group of sub-steps.
        let mut group = SampleGroup::new(self.group, delta, xy_states(&self.modes));
        // The rigid part of the vibration (the sled's following error, linear over the
        // tick) at `tau`.
        let rigid_vib = |tau: f64| {
            [
                sled[0] - reference[0] + (sled_vel[0] - ref_vel[0]) * tau,
                sled[1] - reference[1] + (sled_vel[1] - ref_vel[1]) * tau,
            ]
        };
        // The free tick: no tooth evaluated (away from the stock, or [`quiet`]) and no
        // force in the modes' hold. Every force sample is then 0, so each sub-step's
        // cubic corrector is `z ← Φz` and its Heun predictor the corrected state (the
        // terms of `cubic_base`, `step_cubic` and `peek_foh` in the forces add zeros),
        // and the predicted point the corrected one: the full sub-steps with those zeros
        // taken out, the same modes, delay line, monitor samples and angle ([`free`]).
        let free = self.skip_teeth && !near_teeth && f_hist == [[0.0; 3]; 2];
        self.quiet_ticks += u64::from(quiet);
        self.free_ticks += u64::from(free);
        // In passes ([`free`]): Z's mode; over chunks of sub-steps, the modes of X and
        // Y, the points, the delay line and the groups, then the monitor's samples; the
        // angle.
        if free {
            self.ramp_left = self.ramp_left.saturating_sub(self.n_sub);
            let mut modes = FreeModes::new(&self.modes);
            // Z's mode first, to the tick's end: the sub-steps' points below then carry
            // its last deflection, and only the last point's Z is kept (the delay line
            // keeps XY).
            if let Some(m) = &mut self.modes[2] {
                for _ in 0..self.n_sub {
                    m.step_free();
                }
                q[2] = m.deflection();
            }
            let last_cut_t = self.last_cut_t;
            let tool_modes = &self.modes;
            // The sub-step's index `k` as a float (`k as f64`, exact).
            let mut kf = 0.0;
            let mut start = 0;
            while start < self.n_sub {
                let n = free::CHUNK.min(self.n_sub - start);
                // The groups' means closed in the chunk and their instants.
                let samples = &mut self.free_samples;
                let mut closed = 0;
                self.history.push_with(
                    n,
                    #[inline(always)]
                    || {
                        let tau = kf * delta;
                        [q[0], q[1]] = modes.step();
                        p = point(tau + delta, &q);
                        if group.closes() {
                            let rigid = rigid_vib(tau + delta - 0.5 * group.span);
                            let v = group.sample(rigid, tool_modes, modes.states(), delta);
                            samples[closed] = (t + tau, v);
                            closed += 1;
                        }
                        kf += 1.0;
                        p
                    },
                );
                let in_cut = |tk: f64| spinning && tk - last_cut_t <= 2.0 * t_tooth;
                (self.monitor.get_mut()).push_run(&samples[..closed], line, f_tp, fz, in_cut);
                start += n;
            }
            modes.store(&mut self.modes);
            let mut phase = self.phase;
            for _ in 0..self.n_sub {
                phase = wrap_angle(phase + dtheta);
            }
            self.phase = phase;
        }
        // The full sub-steps (none in a free tick, stepped above).
        let full_steps = if free { 0 } else { self.n_sub };
        for k in 0..full_steps {
            let tau = k as f64 * delta;
            let tk = t + tau;
            if cut0 {
                let vib = [
                    p[0] - reference[0] - ref_vel[0] * tau,
                    p[1] - reference[1] - ref_vel[1] * tau,
                ];
                for (pk, f) in fig.peak_force_n.iter_mut().zip(&f0) {
                    *pk = pk.max(f.abs());
                }
                // |F| by hypot only near the limit: fx² + fy² is within 3 ulp of
                // |F|², so below (1 − 1e-9)² of the limit² |F| is below the limit.
                let sq = f0[0] * f0[0] + f0[1] * f0[1];
                if sq > self.force_check_sq {
                    let lateral = f0[0].hypot(f0[1]);
                    if lateral > self.force_limit_n {
                        self.overload(tk, line, lateral);
                    }
                    if lateral > self.p.strength.safety_factor * self.force_limit_n && !self.broken
                    {
                        self.break_tool(tk, line, lateral);
                    }
                }
                let peaks = self
                    .summary
                    .peak_force_n
                    .iter_mut()
                    .zip(&mut self.summary.peak_force_time_s);
                for (f, (peak, peak_t)) in f0.iter().zip(peaks) {
                    if f.abs() > *peak {
                        *peak = f.abs();
                        *peak_t = tk;
                    }
                }
                let e = (vib[0] * normal[0] + vib[1] * normal[1]).abs();
                if e > self.summary.surface_error_m {
                    self.summary.surface_error_m = e;
                    self.summary.surface_error_time_s = tk;
                    self.summary.surface_error_line = line;
                }
            }
            // Heun: the modes predicted with F0 held (`zp`), F1 evaluated there, the
            // step corrected with the cubic through the last four samples.
            // The predicted deflection and velocity are the modal axes' `zp`; a rigid
            // axis's `zp` stays 0, as its `q` does (the same numbers, no test per axis).
            let qp = [zp[0][0], zp[1][0], zp[2][0]];
            let vp = [zp[0][1], zp[1][1]];
            let phase1 = wrap_angle(self.phase + dtheta);
            let dir0 = dir.dir;
            dir = dir.next();
            let p1 = point(tau + delta, &qp);
            // The predicted point is the newest sample until the corrected one replaces
            // it, for the reads that may take it: the delays read afresh (a stencil that
            // reaches into the tick) and a split sub-step's. With the delays read ahead
            // and no split, nothing reads the line in between: the corrected point alone
            // is pushed, the same line after the sub-step (1.4 % of `cut_ticks`'
            // instructions).
            let mut pushed = !ahead;
            if pushed {
                self.history.push(p1);
            }
            let old1 = if near_teeth {
                self.delays_at(ahead, k + 1, lag, &stencils)
            } else {
                [[0.0; 2]; REGEN_PERIODS]
            };
            let (mut f1, cut1, mut m1, mask1, deep1) = if near_teeth {
                let e = self.teeth(&p1, dir.dir, &old1, sense, pd, vp, advance);
                if e.cut {
                    fig.max_chip_m = fig.max_chip_m.max(e.h_max);
                    fig.chip_sum_m += e.h_sum;
                    fig.chip_count += e.n_cut as u64;
                    depth = depth.max(e.b_max);
                }
                // (the deep teeth change where a tooth moves between a floor's skim and
                // the wall too, with the teeth in the cut, `mask`, unchanged)
                if has_frame && (arc_first || e.deep != deep0) {
                    // (at a line's first sub-step, its start is the last line's end)
                    if !arc_first {
                        fig.arc.merge(&self.arc_of(deep0, dir0, frame));
                    }
                    fig.arc.merge(&self.arc_of(e.deep, dir.dir, frame));
                }
                arc_first = false;
                (e.f, e.cut, e.torque, e.mask, e.deep)
            } else {
                ([0.0; 3], false, 0.0, 0, 0)
            };
            if mask1 != mask0 && flexible {
                // A tooth entered or left the cut within the sub-step: its
                // force's jump is located to a mini-step ([`substeps`]; a rigid
                // tool has no mode to feel it, the drives take the tick's mean).
                if !pushed {
                    self.history.push(p1);
                    pushed = true;
                }
                let step = Substep {
                    sled,
                    sled_vel,
                    tau,
                    dtheta,
                    lag,
                    sense,
                    pd,
                    advance,
                    old: &old1,
                };
                let (fe, me, f_mean, m_mean) = self.split(&step, f0, m0);
                (f1, m1) = (fe, me);
                m_sum += m_mean;
                for i in 0..3 {
                    if let Some(m) = &self.modes[i] {
                        zp[i] = m.peek_foh(f1[i], f1[i]);
                        q[i] = m.deflection();
                        group.add_force(i, f_mean[i]);
                    }
                    f_sum[i] += f_mean[i];
                }
                self.ramp_left = RAMP_AFTER_EVENT;
            } else if self.ramp_left > 0 {
                // The cubic's four samples would straddle the last jump: the ramp.
                self.ramp_left -= 1;
                m_sum += 0.5 * (m0 + m1);
                for i in 0..3 {
                    if let Some(m) = &mut self.modes[i] {
                        m.z = m.advance(&m.z, f0[i], f1[i]);
                        zp[i] = m.peek_foh(f1[i], f1[i]);
                        q[i] = m.deflection();
                        group.add_force(i, 0.5 * (f0[i] + f1[i]));
                    }
                    f_sum[i] += 0.5 * (f0[i] + f1[i]);
                }
            } else {
                m_sum += 0.5 * (m0 + m1);
                for i in 0..3 {
                    if let Some(m) = &mut self.modes[i] {
                        let base = m.cubic_base([f_hist[0][i], f_hist[1][i], f0[i]]);
                        zp[i] = m.step_cubic(base, f1[i]);
                        q[i] = m.deflection();
                        // The cubic's mean over the step: Adams–Moulton's four weights.
                        group.add_force(
                            i,
                            (9.0 * f1[i] + 19.0 * f0[i] - 5.0 * f_hist[1][i] + f_hist[0][i])
                                * (1.0 / 24.0),
                        );
                    }
                    f_sum[i] += 0.5 * (f0[i] + f1[i]);
                }
            }
            f_hist = [f_hist[1], f0];
            p = point(tau + delta, &q);
            if pushed {
                self.history.replace_newest(p);
            } else {
                self.history.push(p);
            }
            cut |= cut0;
            if cut0 {
                self.last_cut_t = tk;
            }
            if group.closes() {
                // One chatter-monitor sample. In the cut for the detector: a tooth cut
                // within the last two tooth periods (a chattering tool leaves the cut
                // for part of each period).
                let rigid = rigid_vib(tau + delta - 0.5 * group.span);
                let v = group.sample(rigid, &self.modes, xy_states(&self.modes), delta);
                let in_cut = spinning && tk - self.last_cut_t <= 2.0 * t_tooth;
                self.monitor.get_mut().push(tk, line, v, in_cut, f_tp, fz);
            }
            self.phase = phase1;
            f0 = f1;
            cut0 = cut1;
            m0 = m1;
            mask0 = mask1;
            deep0 = deep1;
        }
        self.force_history = f_hist;
        if has_frame {
            fig.arc.depth_m = fig.arc.depth_m.max(depth);
        }
        self.arc_end = ArcEnd {
            deep: if has_frame { deep0 } else { 0 },
            dir: dir.dir,
            frame,
            line,
        };
        // A mode rung down to nothing is set at rest ([`ToolMode::come_to_rest`]): at
        // the tick's end, in free and full ticks alike (the same state either way).
        for m in self.modes.iter_mut().flatten() {
            m.come_to_rest();
        }
        // Tooth 0's direction carried to the next tick's start ([`phasor`]): by the
        // tick's turn where the quiet test holds it for this Δθ, up to a quarter turn.
        if self.tick_turn.0 == dtheta && (self.n_sub as f64 * dtheta).abs() <= 0.5 * PI {
            self.heading.advance(self.tick_turn.1, self.n_sub);
        } else {
            self.heading.forget();
        }
        let p_last = p;
        let inv = 1.0 / self.n_sub as f64;
        self.force = [f_sum[0] * inv, f_sum[1] * inv, f_sum[2] * inv];
        if end.thrust_n > 0.0 {
            // The hole's bottom pushes the tool up its axis.
            self.force[2] += end.thrust_n;
            cut = true;
            fig.add_end_cut(&end, tool.teeth, self.n_sub, self.force[2]);
            if self.force[2].abs() > self.summary.peak_force_n[2] {
                self.summary.peak_force_n[2] = self.force[2].abs();
                self.summary.peak_force_time_s[2] = t;
            }
        }
        if cut {
            self.summary.cutting_time_s += self.ts;
        }
        let lines = &mut self.lines;
        self.monitor.get_mut().take_windows(|w| lines.add_window(w));
        fig.cut = cut;
        if self.broken {
            // Nothing removed: the inline `after − before` is 0.
            fig.removed_m3 = 0.0 + std::mem::take(&mut self.switch_removed_m3);
        } else if self.stock.is_behind()
            && self.switch_removed_m3 == 0.0
            && (rpm != 0.0 || !self.removal_may_touch(p_last))
        {
            // Behind the tick ([`stock`]'s `behind`): the volume joins the line's row
            // when the worker gives it back (the inline tick adds `Δ + 0.0` here).
            self.remove_material(t, line, rpm, &p_last, true);
            fig.removed_m3 = 0.0;
        } else {
            // At once: the stopped spindle's crash check needs the volume, a tool
            // change's flush joins it. What the worker did first goes first.
            self.stock.settle();
            self.take_removed();
            let carried = std::mem::take(&mut self.switch_removed_m3);
            let removed_before = self.stock.removed_volume_m3();
            self.remove_material(t, line, rpm, &p_last, false);
            // A flush inside (the spindle stopping or starting) is in the difference
            // already: its `switch_removed_m3` is not carried to the next tick as well
            // (it was, and the line table counted the flush twice).
            self.switch_removed_m3 = 0.0;
            fig.removed_m3 = self.stock.removed_volume_m3() - removed_before + carried;
        }
        if cut {
            let v = (ref_vel[0] * ref_vel[0] + ref_vel[1] * ref_vel[1] + ref_vel[2] * ref_vel[2])
                .sqrt();
            fig.feed_per_tooth_m = v / f_tp;
            fig.torque_nm = m_sum * inv + end.torque_nm;
            fig.power_w = fig.torque_nm * rpm.abs() * 2.0 * PI / 60.0;
            fig.rpm = rpm.abs();
        }
        // The arc's ends are sampled every sub-step ([`EngagedArc`], "Resolution").
        fig.arc.step_rad = dtheta.abs();
        self.torque_nm = fig.torque_nm;
        self.lines.add(line, self.ts, &fig);
        self.force
    }

    /// The sub-step from `step.tau` in which a tooth entered or left the cut, again
    /// in `EVENT_SPLIT` mini-steps of the modes (Heun with the ramp: predicted with
    /// the force held, the teeth at the predicted point, corrected), from the modes'
    /// state at the sub-step's start and the force `f0` and torque `m0` there; the
    /// modes are left at the sub-step's end. Returns the force and torque at the end
    /// (at the last mini-step's predicted point, as a sub-step's), and the sub-step's
    /// share of the tick's mean force and torque (the mini-steps' trapezoids, `/n`
    /// as a sub-step's `(f0 + f1)/2`). The delay line holds the sub-step's predicted
    /// end point as its newest sample: a mini-step `i` of `n` reads it `lag + (n − i)/n`
    /// back (until the line reaches that far back, in a job's first tooth periods, at
    /// the sub-step end's lag, as [`CuttingProcess::teeth`] without a stencil): the last
    /// mini-step's are the sub-step end's (`step.old`), the others' stencils are kept
    /// ([`Stencils`]). The chip statistics and the engagement arc stay the sub-step
    /// end's.
    ///
    /// Out of the tick's loop, so not compiled with it for AVX2 (the job's tick loop,
    /// `examples/cut_ticks`): it is compiled for AVX2 itself where the CPU has it (the
    /// same operations on the same numbers, no FMA: the same bits; its floors, the
    /// probes' conversions in one instruction each).
    #[inline(never)]
    fn split(&mut self, step: &Substep, f0: [f64; 3], m0: f64) -> SplitOut {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.split_avx2(step, f0, m0) };
        }
        self.split_in(step, f0, m0)
    }

    /// [`CuttingProcess::split`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn split_avx2(&mut self, step: &Substep, f0: [f64; 3], m0: f64) -> SplitOut {
        self.split_in(step, f0, m0)
    }

    /// [`CuttingProcess::split`]'s body.
    #[inline(always)]
    fn split_in(&mut self, step: &Substep, f0: [f64; 3], m0: f64) -> SplitOut {
        let n = EVENT_SPLIT;
        let h = 1.0 / n as f64;
        let mut z = [nalgebra::Vector2::zeros(); 3];
        for (zi, m) in z.iter_mut().zip(&self.modes) {
            if let Some(m) = m {
                *zi = m.z;
            }
        }
        let (mut f, mut torque) = (f0, m0);
        let (mut f_mean, mut m_mean) = ([0.0; 3], 0.0);
        for i in 1..=n {
            let tau = step.tau + i as f64 * h * self.delta;
            let (mut q, mut v) = ([0.0; 3], [0.0; 2]);
            for a in 0..3 {
                if let Some(m) = &self.fine[a] {
                    let zp = m.advance(&z[a], f[a], f[a]);
                    q[a] = zp[0];
                    if a < 2 {
                        v[a] = zp[1];
                    }
                }
            }
            let p = [
                step.sled[0] + step.sled_vel[0] * tau + q[0],
                step.sled[1] + step.sled_vel[1] * tau + q[1],
                step.sled[2] + step.sled_vel[2] * tau + q[2],
            ];
            let (s, c) = (self.phase + step.dtheta * i as f64 * h).sin_cos();
            // The last mini-step's delays are the sub-step end's (`lag·j + 0`, the same
            // stencil or the same fallback); the others' stencils are kept ([`Stencils`]).
            let old = if i == n {
                *step.old
            } else {
                debug_assert_eq!(self.stencils.lag.to_bits(), step.lag.to_bits());
                let back = (n - i) as f64 * h;
                let (history, kept) = (&self.history, &mut self.stencils.mini[i - 1]);
                let mut old = [[0.0; 2]; REGEN_PERIODS];
                for (j, (o, st)) in old.iter_mut().zip(kept).enumerate() {
                    if st.is_none() {
                        *st = history.stencil(step.lag * (j + 1) as f64 + back);
                    }
                    *o = match st {
                        Some(st) => history.read(st),
                        None => history.delayed(step.lag * (j + 1) as f64),
                    };
                }
                old
            };
            let e = self.teeth(&p, (c, s), &old, step.sense, step.pd, v, step.advance);
            for a in 0..3 {
                if let Some(m) = &self.fine[a] {
                    z[a] = m.advance(&z[a], f[a], e.f[a]);
                }
                f_mean[a] += 0.5 * h * (f[a] + e.f[a]);
            }
            m_mean += 0.5 * h * (torque + e.torque);
            (f, torque) = (e.f, e.torque);
        }
        for (m, zi) in self.modes.iter_mut().zip(z) {
            if let Some(m) = m {
                m.z = zi;
            }
        }
        (f, torque, f_mean, m_mean)
    }

    /// The fault `tool_overload`: the lateral force `f` (N) at `t` on `line`
    /// passes what the tool survives (once per line, at most 100).
    #[cold]
    fn overload(&mut self, t: f64, line: i32, f: f64) {
        if self.overload_line == Some(line) || self.summary.faults.len() >= 100 {
            return;
        }
        self.overload_line = Some(line);
        let (tool, s) = (&self.p.tool, &self.p.strength);
        self.summary.faults.push(CutFault {
            kind: "tool_overload",
            time_s: t,
            line,
            message: format!(
                "lateral cutting force {} N passes the {} N the Ø{} mm tool survives at \
                 {} mm stick-out (bending stress 32FL/(π(0.8D)³) = rupture strength {} GPa / \
                 safety factor {}; deflection {} µm at k = 3EI/L³ = {} N/µm)",
                sig3(f),
                sig3(self.force_limit_n),
                tool.diameter_m * 1e3,
                s.stick_out_m * 1e3,
                s.rupture_strength_pa * 1e-9,
                s.safety_factor,
                sig3(f / s.stiffness_n_per_m(tool) * 1e6),
                sig3(s.stiffness_n_per_m(tool) * 1e-6),
            ),
        });
    }

    /// The fault `tool_broken`: the lateral force `f` (N) reached the rupture
    /// load `π(0.8D)³σ/(32 L)` (the overload limit without its safety factor).
    /// The tool is gone: from the next tick on it cuts nothing and feels no
    /// force, so the vibration that broke it decays instead of growing without
    /// bound (a chatter the surface memory cannot hold, e.g. a tool plunged deep
    /// into a full circle of wall, where some tooth always meets material).
    #[cold]
    fn break_tool(&mut self, t: f64, line: i32, f: f64) {
        self.broken = true;
        if self.summary.faults.len() >= 100 {
            return;
        }
        let limit = self.p.strength.safety_factor * self.force_limit_n;
        self.summary.faults.push(CutFault {
            kind: "tool_broken",
            time_s: t,
            line,
            message: format!(
                "lateral cutting force {} N reached the {} N that breaks the Ø{} mm \
                 tool at {} mm stick-out (bending stress 32FL/(π(0.8D)³) = rupture strength {} \
                 GPa): the tool breaks, and cuts nothing after t = {t:.4} s (a tool put in \
                 the spindle later does)",
                sig3(f),
                sig3(limit),
                self.p.tool.diameter_m * 1e3,
                self.p.strength.stick_out_m * 1e3,
                self.p.strength.rupture_strength_pa * 1e-9,
            ),
        });
    }

    /// Whether no tooth can reach material over the tick from the sleds at `sled`
    /// moving at `sled_vel`, tooth 0 at `start` turning by `dtheta` a sub-step, with
    /// no force in the modes' hold ([`quiet`]; the modes' free reach from their state),
    /// or cut a chip (the delay line one tooth period back through `stencil`).
    #[inline(never)]
    #[allow(clippy::too_many_arguments)]
    fn teeth_clear(
        &mut self,
        sled: &[f64; 3],
        sled_vel: &[f64; 3],
        dtheta: f64,
        start: (f64, f64),
        angle: f64,
        stencil: &Option<Stencil>,
    ) -> bool {
        let ts = self.n_sub as f64 * self.delta;
        let reach: [f64; 3] =
            std::array::from_fn(|i| self.modes[i].as_ref().map_or(0.0, |m| m.free_reach()));
        // Selects, not `f64::min`/`max`: a NaN end gives a NaN box, not known to be clear.
        let ends: [(f64, f64); 3] = std::array::from_fn(|i| {
            let (a, b) = (sled[i], sled[i] + sled_vel[i] * ts);
            if a < b {
                (a, b)
            } else {
                (b, a)
            }
        });
        let sweep = self.n_sub as f64 * dtheta;
        if self.tick_turn.0 != dtheta {
            let (s, c) = sweep.sin_cos();
            self.tick_turn = (dtheta, (c, s));
        }
        let t = quiet::TickSweep {
            centre_lo: [ends[0].0 - reach[0], ends[1].0 - reach[1]],
            centre_hi: [ends[0].1 + reach[0], ends[1].1 + reach[1]],
            tip_low: ends[2].0 - reach[2],
            travel: [sled_vel[0] * ts, sled_vel[1] * ts],
            start,
            angle,
            pitch: self.pitch,
            teeth: self.p.tool.teeth,
            sweep,
            sweep_dir: self.tick_turn.1,
            rho: (
                self.engagement.probe_radius,
                self.engagement.max_probe_radius(),
            ),
        };
        // The delay line's reads one tooth period back over the tick, if they take only
        // samples it holds already (as [`History::read_ahead_rows`]).
        let (history, n_sub, min_chip) = (&self.history, self.n_sub, self.p.min_chip_m);
        let chip = || {
            let s = stencil.as_ref()?;
            let (old_lo, old_hi) = history.delayed_box(s, n_sub, quiet::DELAY_MARGIN_M)?;
            Some(quiet::ChipBound {
                old_lo,
                old_hi,
                min_chip,
            })
        };
        #[cfg(test)]
        if NO_CHIP_BOUND.with(std::cell::Cell::get) {
            return quiet::teeth_clear(&self.stock, &t, &mut self.clear_cache, || None);
        }
        quiet::teeth_clear(&self.stock, &t, &mut self.clear_cache, chip)
    }

    /// The tick's terms of the spindle speed `rpm` (loaded), kept while the speed,
    /// the sub-step and the tooth count hold: the same expressions, their divisions
    /// once a speed instead of every tick (a job holds its speed for thousands of
    /// ticks; the cutter's sub-step and teeth change at a tool change).
    #[inline(always)]
    fn speed_terms(&mut self, rpm: f64) -> SpeedTerms {
        let (delta, teeth) = (self.delta, self.p.tool.teeth);
        let k = &self.speed;
        if k.rpm.to_bits() != rpm.to_bits()
            || k.delta.to_bits() != delta.to_bits()
            || k.teeth != teeth
        {
            let tool = self.p.tool;
            let spinning = rpm != 0.0;
            let sense = if rpm > 0.0 { -1.0 } else { 1.0 };
            self.speed = SpeedTerms {
                rpm,
                delta,
                teeth,
                dtheta: sense * rpm.abs() * 2.0 * PI / 60.0 * delta,
                lag: if spinning {
                    tool.tooth_period(rpm) / delta
                } else {
                    0.0
                },
                f_tp: teeth as f64 * rpm.abs() / 60.0,
                t_tooth: if spinning {
                    tool.tooth_period(rpm)
                } else {
                    0.0
                },
            };
        }
        self.speed
    }

    /// Force on the tool (N) of all teeth with the tool point at `p`, tooth 0
    /// in the direction `(cos θ, sin θ)` = `dir`, the tooth period `lag` sub-steps;
    /// and whether a tooth cut.
    ///
    /// Multiple regeneration: the tooth at `n` cuts the surface the earlier
    /// teeth left, i.e. the outermost of their passes in the direction `n`:
    /// `h = min_{j=1..J} [p(t) − p(t − jT)] · n` ([`chip_thickness`] with the
    /// advance since each earlier pass, `J = REGEN_PERIODS`). A tooth that
    /// vibrated out of the cut removed nothing, so the next one meets the
    /// surface from before; that is what keeps a chattering tool bounded.
    /// [`CuttingProcess::teeth`] with the delays interpolated afresh (the same numbers).
    #[cfg(test)]
    fn tooth_forces(&self, p: &[f64; 3], phase: f64, lag: f64, sense: f64) -> Teeth {
        let (s, c) = phase.sin_cos();
        self.teeth(
            p,
            (c, s),
            &self.delays(lag, &[None; REGEN_PERIODS]),
            sense,
            0.0,
            [0.0; 2],
            None,
        )
    }

    /// The arc of the teeth `deep` (bit `j` for tooth `j`) with tooth 0 in the
    /// direction `dir`, their immersion angles from `frame` ([`EngagedArc`]; its depth
    /// left 0, the caller's). Only where the set of such teeth changes (a tooth's entry
    /// or exit: the arc's ends) and where the frame or the line changes: the teeth spend
    /// nothing on it at the other sub-steps.
    #[inline(never)]
    fn arc_of(&self, deep: u64, dir: (f64, f64), frame: [f64; 4]) -> EngagedArc {
        let (cp, sp) = self.pitch;
        let (mut c, mut s) = dir;
        let mut arc = EngagedArc::default();
        for j in 0..self.p.tool.teeth {
            if deep & (1u64 << j) != 0 {
                arc.add_direction(c * frame[0] + s * frame[1], c * frame[2] + s * frame[3]);
            }
            let c2 = c * cp - s * sp;
            s = s * cp + c * sp;
            c = c2;
        }
        arc
    }

    /// The tool point's XY `lag·j` sub-steps ago, `j = 1..=REGEN_PERIODS`, from the
    /// delay line's `stencils` at those lags ([`History::stencil`]; `None`: interpolate
    /// afresh).
    #[inline(always)]
    fn delays(
        &self,
        lag: f64,
        stencils: &[Option<Stencil>; REGEN_PERIODS],
    ) -> [[f64; 2]; REGEN_PERIODS] {
        std::array::from_fn(|j| match &stencils[j] {
            Some(s) => self.history.read(s),
            None => self.history.delayed(lag * (j + 1) as f64),
        })
    }

    /// The tool point's XY one to `REGEN_PERIODS` tooth periods before the tick's
    /// sub-step end `i` (0: its start): read ahead for the tick (`ahead`,
    /// [`History::read_ahead_rows`]) or from the `stencils` ([`CuttingProcess::delays`]).
    #[inline(always)]
    fn delays_at(
        &self,
        ahead: bool,
        i: usize,
        lag: f64,
        stencils: &[Option<Stencil>; REGEN_PERIODS],
    ) -> [[f64; 2]; REGEN_PERIODS] {
        if ahead {
            self.ahead[i]
        } else {
            self.delays(lag, stencils)
        }
    }

    /// The tooth sum (see [`CuttingProcess::tooth_forces`]) with the tool point's XY
    /// one to `REGEN_PERIODS` tooth periods ago at `old` ([`CuttingProcess::delays`]).
    /// `pd = C/V_c` and `vel` (the tool mode's velocity in X, Y) add each cutting
    /// tooth's process damping ([`process_damping_force`]; `pd = 0`: none).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn teeth(
        &self,
        p: &[f64; 3],
        dir: (f64, f64),
        old: &[[f64; 2]; REGEN_PERIODS],
        sense: f64,
        pd: f64,
        vel: [f64; 2],
        advance: Option<[f64; 2]>,
    ) -> Teeth {
        let dj: [[f64; 2]; REGEN_PERIODS] =
            std::array::from_fn(|j| [p[0] - old[j][0], p[1] - old[j][1]]);
        let d = dj[0];
        let u = advance.unwrap_or_else(|| advance_direction(d));
        let (cp, sp) = self.pitch;
        let (mut c, mut s) = dir;
        let mut e = Teeth::default();
        let radius = self.p.tool.radius();
        for j in 0..self.p.tool.teeth {
            let h1 = chip_thickness(d, c, s);
            // The chip is at most the last period's: below the minimum there, the
            // earlier periods cannot make it cut (a NaN falls through to the minimum).
            let mut h = h1;
            if !(h1 <= 0.0 || h1 < self.p.min_chip_m) {
                for dd in &dj[1..] {
                    h = h.min(chip_thickness(*dd, c, s));
                }
            }
            if h > 0.0 && h >= self.p.min_chip_m {
                let b =
                    self.engagement
                        .depth(&self.stock, p[0], p[1], p[2], c, s, c * u[0] + s * u[1]);
                if b > 0.0 {
                    let ft = tooth_force(&self.p.material, b, h, c, s, sense, self.p.axial_force);
                    e.f[0] += ft[0];
                    e.f[1] += ft[1];
                    e.f[2] += ft[2];
                    if pd > 0.0 {
                        let fd = process_damping_force(pd, b, c, s, vel);
                        e.f[0] += fd[0];
                        e.f[1] += fd[1];
                    }
                    e.torque += tangential_force(&self.p.material, b, h) * radius;
                    if b >= FLOOR_SKIM_M {
                        e.h_max = e.h_max.max(h);
                        e.h_sum += h;
                        e.n_cut += 1;
                        e.deep |= 1u64 << j;
                        e.b_max = e.b_max.max(b);
                    }
                    e.cut = true;
                    e.mask |= 1u64 << j;
                }
            }
            // Next tooth: rotate (c, s) by the pitch.
            let c2 = c * cp - s * sp;
            s = s * cp + c * sp;
            c = c2;
        }
        e
    }

    /// Whether the removal [`CuttingProcess::remove_material`] would do for the tool
    /// point `p` may touch the block (a stopped spindle's may then be a crash).
    #[inline]
    fn removal_may_touch(&self, p: [f64; 3]) -> bool {
        let newest = self.pending[(self.pending_head + self.pending_len - 1) % LAG_SLOTS];
        let quarter = 0.25 * self.stock.cell();
        if !(0..3).any(|i| (p[i] - newest[i]).abs() > quarter) || self.pending_len < LAG_SLOTS {
            return false;
        }
        let q = self.pending[self.pending_head];
        self.stock.may_touch(q[0], q[1], self.p.tool.radius(), q[2])
    }

    /// Remove every queued tool point now, with the tool in the spindle (a tool change, or
    /// the spindle stopping or starting, [`CuttingProcess::remove_material`]): the worker's
    /// removals first, their volumes into their lines; the flushed volume counts in the next
    /// tick's line, and as the stopped tool's where the points were reached with the spindle
    /// stopped. `upto`: the tool point the tool reached as it was (the queue's newest lies up
    /// to a quarter cell short of it), removed last.
    fn flush_queue(&mut self, mut upto: Option<[f64; 3]>) {
        self.stock.settle();
        self.take_removed();
        let before = self.stock.removed_volume_m3();
        let radius = self.p.tool.radius();
        while self.pending_len > 0 || upto.is_some() {
            let q = if self.pending_len > 0 {
                let q = self.pending[self.pending_head];
                self.pending_head = (self.pending_head + 1) % LAG_SLOTS;
                self.pending_len -= 1;
                q
            } else {
                upto.take().unwrap_or_default()
            };
            if !self.broken {
                match self.last_removed {
                    Some(prev) => self.stock.remove_disk_after(prev, q[0], q[1], radius, q[2]),
                    None => self.stock.remove_disk(q[0], q[1], radius, q[2]),
                };
            }
            self.last_removed = Some(q);
        }
        let flushed = self.stock.removed_volume_m3() - before;
        self.switch_removed_m3 += flushed;
        if self.queue_stopped == Some(true) {
            self.summary.removed_stopped_m3 += flushed;
        }
    }

    /// The volumes the removal's worker gave back, into their lines' rows.
    fn take_removed(&mut self) {
        let lines = &mut self.lines;
        self.stock.take_removed(|l, d| lines.add_removed(l, d));
    }

    /// Queue the tool point once it has moved a quarter cell; lower the map
    /// under the queued point `LAG_CELLS` cells back (see [`engagement`]).
    /// A stopped spindle that removes material is a crash.
    ///
    /// `behind`: the disk goes to the removal's worker ([`Stock::queue_removal`]), its
    /// volume to the line table when the worker gives it back
    /// ([`CuttingProcess::take_removed`]); only with the spindle turning (then the
    /// volume is not read here) or a disk that misses the block (whose volume is 0).
    fn remove_material(&mut self, t: f64, line: i32, rpm: f64, p: &[f64; 3], behind: bool) {
        // Where the spindle stops or starts, the queued points (the map is lowered two cells
        // behind the tool) are removed by the tool as it was when it reached them: the cells a
        // turning tool cut before an M5 at the bottom of a cut are not a stopped tool's crash
        // when the retract takes them.
        let stopped = rpm == 0.0;
        if self.queue_stopped != Some(stopped) {
            if self.queue_stopped.is_some() && self.pending_len > 0 {
                self.flush_queue(Some(*p));
                // The queue starts again at the tool, whose disk the map now holds.
                self.pending = [*p; LAG_SLOTS];
                self.pending_len = 1;
                self.pending_head = 0;
            }
            self.queue_stopped = Some(stopped);
        }
        let quarter = 0.25 * self.stock.cell();
        let newest = self.pending[(self.pending_head + self.pending_len - 1) % LAG_SLOTS];
        if !(0..3).any(|i| (p[i] - newest[i]).abs() > quarter) {
            return;
        }
        let (mut removed, mut swept, mut lead_depth) = (0.0, 0.0, 0.0);
        let radius = self.p.tool.radius();
        if self.pending_len == LAG_SLOTS {
            let q = self.pending[self.pending_head];
            if rpm == 0.0 {
                // The disk's sweep from where the map was last lowered: 2R·|Δxy|, or the
                // disk itself the first time; and how far below the material its leading
                // cell (half a cell inside the disk, ahead along the move; the centre for a
                // plunge) the tip goes.
                let (mut lead, mut d) = ([q[0], q[1]], 0.0);
                swept = match self.last_removed {
                    Some(prev) => {
                        d = (q[0] - prev[0]).hypot(q[1] - prev[1]);
                        2.0 * radius * d
                    }
                    None => PI * radius * radius,
                };
                if let (Some(prev), true) = (self.last_removed, d > 0.0) {
                    let reach = (radius - 0.5 * self.stock.cell()).max(0.0) / d;
                    lead = [
                        q[0] + (q[0] - prev[0]) * reach,
                        q[1] + (q[1] - prev[1]) * reach,
                    ];
                }
                lead_depth = self.stock.top_at(lead[0], lead[1]) - q[2];
            }
            removed = match (behind, self.last_removed) {
                (true, prev) => {
                    self.stock.queue_removal(prev, q, radius, line);
                    self.take_removed();
                    0.0
                }
                (false, Some(prev)) => {
                    self.stock
                        .remove_disk_after(prev, q[0], q[1], self.p.tool.radius(), q[2])
                }
                (false, None) => self
                    .stock
                    .remove_disk(q[0], q[1], self.p.tool.radius(), q[2]),
            };
            self.last_removed = Some(q);
            self.pending_head = (self.pending_head + 1) % LAG_SLOTS;
            self.pending_len -= 1;
        }
        self.pending[(self.pending_head + self.pending_len) % LAG_SLOTS] = *p;
        self.pending_len += 1;
        // A stopped tool that goes into the stock crashes. One that only grazes its top (a
        // rapid at Z0 on the stock's face dips by the Z drive's micrometres of following
        // error) scrapes it. Against FLOOR_SKIM_M, the depth below which a flat end mill
        // only skims a floor: the tip's depth under the material at the disk's leading cell
        // (a tool driven into a face or a floor, at once), or the mean depth of what it
        // removed over the area its disk swept since the spindle stopped, plus one disk (a
        // tool scraping along a wall beside its path, whose leading cell is in air).
        if rpm == 0.0 {
            self.off_removed_m3 += removed;
            self.off_swept_m2 += swept;
            self.summary.removed_stopped_m3 += removed;
        } else {
            (self.off_removed_m3, self.off_swept_m2) = (0.0, 0.0);
        }
        let crash = rpm == 0.0
            && removed > 0.0
            && (lead_depth > FLOOR_SKIM_M
                || self.off_removed_m3 > FLOOR_SKIM_M * (self.off_swept_m2 + PI * radius * radius));
        if crash && !self.crashing && self.summary.faults.len() < 100 {
            self.summary.faults.push(CutFault {
                kind: "spindle_off_in_cut",
                time_s: t,
                line,
                message: format!(
                    "the spindle is stopped while the tool moves into the stock (removing {:.3} mm³ \
                     since it stopped): the tool crashes into the workpiece",
                    self.off_removed_m3 * 1e9
                ),
            });
        }
        // One fault per stop of the spindle.
        self.crashing = rpm == 0.0 && (self.crashing || crash);
    }
}

/// The states `[q, q̇]` of X's and Y's modes (a rigid axis's: zeros).
#[inline(always)]
fn xy_states(modes: &[Option<ToolMode>; 3]) -> [[f64; 2]; 2] {
    [0, 1].map(|i| modes[i].map_or([0.0; 2], |m| [m.z[0], m.z[1]]))
}

/// The chatter monitor's sample of a group of sub-steps: the exact mean of the
/// vibration over the group's span, m.
///
/// The mean, not the vibration at some instants, so that the sample's gain does not
/// depend on the sub-step: the mean over a span `T` passes `e^{iωt}` with
/// `sin(ωT/2)/(ωT/2)` whatever the steps inside it ([`monitor`] divides that out).
/// The mean of the vibration at the sub-steps' starts, as before, passed it with
/// `sin(Nωδ/2)/(N sin(ωδ/2))`: 0.928 for the default tool's mode at 18 sub-steps a
/// tick, 0.907 at 72, so a convergence test read 2.3 % of bias before any error of the
/// integration (session 24).
///
/// Of the vibration `p − r` (tool point minus command), the sled's part is linear over
/// the tick (`sled + v τ`, as the command's), so its mean is its value at the span's
/// centre; the mode's, `∫q dt / T`, comes out of the mode's states at the span's ends
/// and the force's integral over it ([`ToolMode::mean_between`]): the sum of each
/// sub-step's mean force under the hold that stepped the mode (Adams–Moulton's
/// `(9F₊ + 19F₀ − 5F₋ + F₋₂)/24` for the cubic, the trapezoid for the ramp, the split
/// sub-step's own mean), so exact for the mode as stepped.
struct SampleGroup {
    size: usize,
    /// Sub-steps left in the group (`(k + 1) % size == 0` without a division).
    left: usize,
    /// The group's span `size · δ`, s, and its inverse.
    span: f64,
    inv_span: f64,
    /// X's and Y's mode states at the group's start.
    z0: [[f64; 2]; 2],
    /// The sum over the group's sub-steps of each one's mean force, X and Y, N
    /// (`∫F dt = δ ·` that).
    force: [f64; 2],
}

impl SampleGroup {
    #[inline(always)]
    fn new(size: usize, delta: f64, z0: [[f64; 2]; 2]) -> Self {
        let span = size as f64 * delta;
        SampleGroup {
            size,
            left: size,
            span,
            inv_span: 1.0 / span,
            z0,
            force: [0.0; 2],
        }
    }

    /// A sub-step's mean force on axis `i` (X, Y: 0, 1; Z's is not sampled).
    #[inline(always)]
    fn add_force(&mut self, i: usize, f: f64) {
        if i < 2 {
            self.force[i] += f;
        }
    }

    /// The end of a sub-step: whether it was the group's last.
    #[inline(always)]
    fn closes(&mut self) -> bool {
        self.left -= 1;
        if self.left > 0 {
            return false;
        }
        self.left = self.size;
        true
    }

    /// The group's sample, once it [`closes`](SampleGroup::closes): `rigid` the sled's
    /// part at the span's centre, `z1` X's and Y's mode states at its end, `delta` the
    /// sub-step; the next group starts there.
    #[inline(always)]
    fn sample(
        &mut self,
        rigid: [f64; 2],
        modes: &[Option<ToolMode>; 3],
        z1: [[f64; 2]; 2],
        delta: f64,
    ) -> [f64; 2] {
        let mut v = rigid;
        for (i, vi) in v.iter_mut().enumerate() {
            if let Some(m) = &modes[i] {
                *vi += m.mean_between(self.z0[i], z1[i], self.force[i] * delta, self.inv_span);
            }
        }
        self.z0 = z1;
        self.force = [0.0; 2];
        v
    }
}

/// The end of the last tick, for the engagement arc ([`EngagedArc`]): its deep teeth
/// (`0`: none, or no frame), tooth 0's direction, the frame and the line.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct ArcEnd {
    deep: u64,
    dir: (f64, f64),
    frame: [f64; 4],
    line: i32,
}

/// What [`CuttingProcess::split`] returns: the force and torque at the sub-step's
/// end, and its share of the tick's mean force and torque.
type SplitOut = ([f64; 3], f64, [f64; 3], f64);

/// What [`CuttingProcess::split`] needs of the tick and the sub-step: the sleds'
/// position (m) and velocity (m/s) at the tick's start, the sub-step's start `tau`
/// (s into the tick), the spindle's turn per sub-step, the tooth period in
/// sub-steps, the sense of rotation, process damping's `C/V_c` and the held advance.
struct Substep<'a> {
    sled: &'a [f64; 3],
    sled_vel: &'a [f64; 3],
    tau: f64,
    dtheta: f64,
    lag: f64,
    sense: f64,
    pd: f64,
    advance: Option<[f64; 2]>,
    /// The delays at the sub-step's end ([`CuttingProcess::delays_at`]).
    old: &'a [[f64; 2]; REGEN_PERIODS],
}

/// The delay line's stencils ([`History::stencil`]) at the lags the ticks read while the
/// tooth period is `lag` sub-steps: `main[j]` at `lag·(j + 1)` (the sub-step ends'),
/// `mini[i − 1][j]` at `lag·(j + 1) + (n − i)/n` (the mini-steps `i < n` of
/// [`CuttingProcess::split`]); `None`: not given (yet; asked again at the next use). A
/// stencil the line gives once it gives at every later instant (the line only grows), so
/// a kept one is the one computed afresh: the same numbers, with the floor and the
/// weights computed once for the job's stretch at one speed instead of at every tick
/// and split.
#[derive(Debug, Clone, Copy)]
struct Stencils {
    lag: f64,
    main: [Option<Stencil>; REGEN_PERIODS],
    mini: [[Option<Stencil>; REGEN_PERIODS]; EVENT_SPLIT - 1],
}

impl Stencils {
    /// None kept yet, for the lag `lag`.
    fn at(lag: f64) -> Self {
        Stencils {
            lag,
            main: [None; REGEN_PERIODS],
            mini: [[None; REGEN_PERIODS]; EVENT_SPLIT - 1],
        }
    }
}

/// A tick's terms of the spindle speed ([`CuttingProcess::speed_terms`]): for `rpm` at
/// the sub-step `delta` with `teeth`, the turn a sub-step `Δθ` (rad, signed), the tooth
/// period in sub-steps (`lag`) and in seconds (`t_tooth`; both 0 with the spindle
/// standing), the tooth-passing frequency `f_tp` (Hz).
#[derive(Debug, Clone, Copy)]
struct SpeedTerms {
    rpm: f64,
    delta: f64,
    teeth: u32,
    dtheta: f64,
    lag: f64,
    f_tp: f64,
    t_tooth: f64,
}

impl SpeedTerms {
    /// No speed yet (a NaN key matches none).
    const NONE: SpeedTerms = SpeedTerms {
        rpm: f64::NAN,
        delta: f64::NAN,
        teeth: 0,
        dtheta: 0.0,
        lag: 0.0,
        f_tp: 0.0,
        t_tooth: 0.0,
    };
}

/// What the teeth do at one instant.
#[derive(Debug, Clone, Copy, Default)]
struct Teeth {
    /// Force on the tool, N.
    f: [f64; 3],
    /// Whether a tooth cut.
    cut: bool,
    /// Spindle torque `Σ F_T R`, N·m.
    torque: f64,
    /// Largest, and sum of, the cutting teeth's chips, m; their number.
    h_max: f64,
    h_sum: f64,
    n_cut: u32,
    /// Which teeth feel a force (bit `j` for tooth `j`): a change from one
    /// sub-step end to the next is a tooth entering or leaving the cut.
    mask: u64,
    /// The teeth counted in `n_cut` (bit `j` for tooth `j`: engaged deeper than a
    /// floor's skim), and their deepest engagement `b`, m: the engagement arc's
    /// ([`CuttingProcess::arc_of`]).
    deep: u64,
    b_max: f64,
}

/// `θ` in `[0, 2π)`: `θ.rem_euclid(2π)` to the bit, without the `fmod` call for
/// `θ ∈ (−2π, 4π)` (a spindle step is far below a turn). For `θ ∈ [2π, 4π)`
/// the remainder is `θ − 2π`, exact by Sterbenz's lemma as `fmod` is; for
/// `θ ∈ (−2π, 0)` `fmod` returns `θ` and `rem_euclid` adds `2π`.
#[inline(always)]
fn wrap_angle(theta: f64) -> f64 {
    const TAU: f64 = 2.0 * PI;
    if (0.0..TAU).contains(&theta) {
        theta
    } else if (TAU..2.0 * TAU).contains(&theta) {
        theta - TAU
    } else if theta < 0.0 && theta > -TAU {
        theta + TAU
    } else {
        theta.rem_euclid(TAU)
    }
}

/// `d/|d|` (XY), or 0 for `d = 0`: the direction of the tool's advance over a
/// tooth period, whose dot product with a tooth's radial direction is the
/// engagement's `cos α` ([`engagement`]).
#[inline(always)]
fn advance_direction(d: [f64; 2]) -> [f64; 2] {
    let n = (d[0] * d[0] + d[1] * d[1]).sqrt();
    let inv = if n > 0.0 { 1.0 / n } else { 0.0 };
    [d[0] * inv, d[1] * inv]
}

/// The squared lateral force below which `hypot` is surely below `limit`
/// (`fx² + fy²` carries at most 2 roundings, far inside the 1e-9 margin).
fn force_check_sq(limit: f64) -> f64 {
    let l = limit * (1.0 - 1e-9);
    l * l
}

/// Queue length for a lag of `LAG_CELLS` cells in quarter-cell steps.
const LAG_SLOTS: usize = (4.0 * engagement::LAG_CELLS) as usize + 1;

#[cfg(test)]
mod tests;
