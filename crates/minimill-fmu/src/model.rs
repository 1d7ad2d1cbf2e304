//! The FMU's variables and its stepping, independent of the C ABI.
//!
//! # Variables
//! Value reference 0 is `time`. Then per axis (prefix `x.`, `y.`, `z.`):
//! the parameters ([`crate::config::params`], the numbers of the core's
//! schema, and `initial_position_m`), the
//! inputs, the outputs; `servo_rate_hz` is a global parameter. The value
//! references are the variables' indices in [`variables`], so the binary and
//! the modelDescription agree by construction.
//!
//! # What is exact
//! Between communication points the inputs are held (zero-order hold, the
//! co-simulation convention). The bare drive (`loop: open`) is piecewise
//! linear: one step of length `h` is the core's switching drive
//! ([`minimill_core::switching::Drive`]: exact maps `Φ`, `Γ` of
//! [`minimill_core::discretize`] between the friction's and the nut's
//! switching points, which it locates inside the step) for any `h`; the
//! tool-side mode takes the exact linear map. With the controller inside (`loop: closed`) a step of `h = n·Ts`
//! runs `n` servo ticks of [`minimill_core::closed_loop::AxisSim`], the very
//! code `step_response` and the job simulation run; a step that is not a
//! whole number of servo periods is refused.

use crate::config::{params, FmuConfig, Loop};
use minimill_core::closed_loop::AxisSim;
use minimill_core::discretize::Discrete;
use minimill_core::params::{AxisParams, EncoderMount};
use minimill_core::plant::{idx, Input, Plant, State};
use minimill_core::switching::{Drive, DriveState, ND};
use std::f64::consts::PI;

/// An FMI causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Independent,
    Parameter,
    Input,
    Output,
}

/// Signals an axis takes in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum In {
    /// Motor terminal voltage, V (open loop).
    Voltage,
    /// External sled force `Ft`, N (eq. 11 sign: opposes positive motion).
    Force,
    /// Position reference, m (closed loop).
    PositionRef,
    /// Its feed-forward velocity, m/s.
    VelocityRef,
    /// Its feed-forward acceleration, m/s².
    AccelerationRef,
}

/// Signals an axis gives out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Out {
    /// Sled position `xs` (`r θs` with a rigid nut), m.
    Position,
    /// Sled velocity `vs`, m/s.
    Velocity,
    /// Motor current, A.
    Current,
    /// Encoder reading, whole counts (Int32).
    EncoderCounts,
    /// Voltage the controller applied over the last servo tick, V (closed loop).
    Voltage,
}

/// What a variable is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Time,
    ServoRate,
    /// Axis index, index into [`params`].
    Param(usize, usize),
    InitialPosition(usize),
    Input(usize, In),
    Output(usize, Out),
}

/// One model variable, as the modelDescription lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct Var {
    pub name: String,
    pub kind: Kind,
    pub causality: Causality,
    /// `true` for the Int32 encoder count; every other variable is Float64.
    pub integer: bool,
    /// Start value (parameters and inputs).
    pub start: Option<f64>,
    pub unit: &'static str,
    pub description: String,
}

fn inputs_of(l: Loop) -> &'static [(In, &'static str, &'static str, &'static str)] {
    match l {
        Loop::Open => &[
            (
                In::Voltage,
                "voltage",
                "V",
                "motor terminal voltage, held over the step",
            ),
            (
                In::Force,
                "force",
                "N",
                "external sled force Ft (eq. 11: opposes +motion), held over the step",
            ),
        ],
        Loop::Closed => &[
            (
                In::PositionRef,
                "position_ref",
                "m",
                "position reference (machine coordinates)",
            ),
            (
                In::VelocityRef,
                "velocity_ref",
                "m/s",
                "feed-forward velocity of the reference",
            ),
            (
                In::AccelerationRef,
                "acceleration_ref",
                "m/s2",
                "feed-forward acceleration of the reference",
            ),
            (
                In::Force,
                "force",
                "N",
                "external sled force Ft (eq. 11: opposes +motion), held over the step",
            ),
        ],
    }
}

fn outputs_of(l: Loop) -> &'static [(Out, &'static str, &'static str, &'static str)] {
    const ALL: &[(Out, &str, &str, &str)] = &[
        (Out::Position, "position", "m", "sled position"),
        (Out::Velocity, "velocity", "m/s", "sled velocity"),
        (Out::Current, "current", "A", "motor current"),
        (
            Out::EncoderCounts,
            "encoder_counts",
            "1",
            "encoder reading, whole counts (floor, noiseless)",
        ),
        (
            Out::Voltage,
            "voltage",
            "V",
            "voltage the controller applied over the last servo tick (0 before the first)",
        ),
    ];
    match l {
        // The voltage is an input of the bare drive.
        Loop::Open => &ALL[..4],
        Loop::Closed => ALL,
    }
}

/// The model's variables; a variable's value reference is its index.
pub fn variables(cfg: &FmuConfig) -> Vec<Var> {
    let mut v = vec![
        Var {
            name: "time".into(),
            kind: Kind::Time,
            causality: Causality::Independent,
            integer: false,
            start: None,
            unit: "s",
            description: "simulation time".into(),
        },
        Var {
            name: "servo_rate_hz".into(),
            kind: Kind::ServoRate,
            causality: Causality::Parameter,
            integer: false,
            start: Some(cfg.servo_rate_hz),
            unit: "Hz",
            description: "servo (position-loop) rate; with the controller inside, steps are multiples of its period"
                .into(),
        },
    ];
    for (j, a) in cfg.axes.iter().enumerate() {
        let n = &a.name;
        v.push(Var {
            name: format!("{n}.initial_position_m"),
            kind: Kind::InitialPosition(j),
            causality: Causality::Parameter,
            integer: false,
            start: Some(a.initial_position_m),
            unit: "m",
            description:
                "sled position at t = 0 (at rest; holding its load with the controller inside)"
                    .into(),
        });
        for (k, spec) in params().iter().enumerate() {
            v.push(Var {
                name: format!("{n}.{}", spec.key),
                kind: Kind::Param(j, k),
                causality: Causality::Parameter,
                integer: false,
                start: Some(a.get(k)),
                unit: spec.unit,
                description: spec.description.clone(),
            });
        }
        for (sig, name, unit, doc) in inputs_of(cfg.loop_kind) {
            v.push(Var {
                name: format!("{n}.{name}"),
                kind: Kind::Input(j, *sig),
                causality: Causality::Input,
                integer: false,
                start: Some(if *sig == In::PositionRef {
                    a.initial_position_m
                } else {
                    0.0
                }),
                unit,
                description: (*doc).into(),
            });
        }
        for (sig, name, unit, doc) in outputs_of(cfg.loop_kind) {
            v.push(Var {
                name: format!("{n}.{name}"),
                kind: Kind::Output(j, *sig),
                causality: Causality::Output,
                integer: *sig == Out::EncoderCounts,
                start: None,
                unit,
                description: (*doc).into(),
            });
        }
    }
    v
}

/// Errors the FMI layer reports to the importer.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError(pub String);

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

type Res<T> = Result<T, ModelError>;

fn fail<T>(msg: impl Into<String>) -> Res<T> {
    Err(ModelError(msg.into()))
}

/// The running state of one axis.
// One per axis (at most three), built once: the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum Run {
    /// Bare drive: plant, state, the last step's maps (reused while `h`
    /// repeats): the linear map (for the tool-side mode) and the drive with its
    /// friction and nut switching ([`Drive`]).
    Open {
        plant: Plant,
        x: State,
        map: Option<(Discrete, Drive)>,
        load: f64,
    },
    /// Drive with its controller; `voltage` is the last tick's.
    Closed { sim: AxisSim, voltage: f64 },
}

/// Inputs of one axis, indexed by [`In`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Inputs {
    voltage: f64,
    force: f64,
    r: f64,
    r_dot: f64,
    r_ddot: f64,
}

impl Inputs {
    fn slot(&mut self, s: In) -> &mut f64 {
        match s {
            In::Voltage => &mut self.voltage,
            In::Force => &mut self.force,
            In::PositionRef => &mut self.r,
            In::VelocityRef => &mut self.r_dot,
            In::AccelerationRef => &mut self.r_ddot,
        }
    }
}

/// One FMU instance's model: configuration (parameters may be changed until
/// initialization ends), inputs, and the running axes.
#[derive(Debug, Clone)]
pub struct Model {
    start: FmuConfig,
    cfg: FmuConfig,
    vars: Vec<Var>,
    inputs: Vec<Inputs>,
    runs: Vec<Run>,
    time: f64,
    initialized: bool,
    /// A parameter changed in initialization mode: rebuild before the next output.
    dirty: bool,
}

impl Model {
    /// A model in the instantiated state, parameters at their start values.
    pub fn new(cfg: FmuConfig) -> Self {
        let vars = variables(&cfg);
        let mut m = Model {
            start: cfg.clone(),
            cfg,
            vars,
            inputs: Vec::new(),
            runs: Vec::new(),
            time: 0.0,
            initialized: false,
            dirty: false,
        };
        m.reset();
        m
    }

    /// Back to the instantiated state (FMI `Reset`).
    pub fn reset(&mut self) {
        self.cfg = self.start.clone();
        self.inputs = self
            .cfg
            .axes
            .iter()
            .map(|a| Inputs {
                r: a.initial_position_m,
                ..Inputs::default()
            })
            .collect();
        self.runs.clear();
        self.time = 0.0;
        self.initialized = false;
        self.dirty = false;
    }

    pub fn variables(&self) -> &[Var] {
        &self.vars
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    /// The start time of the run (FMI 2 `SetupExperiment`).
    pub fn set_start_time(&mut self, t0: f64) {
        self.time = t0;
    }

    fn var(&self, vr: u32) -> Res<&Var> {
        self.vars
            .get(vr as usize)
            .map_or_else(|| fail(format!("unknown value reference {vr}")), Ok)
    }

    /// Build the axes from the present parameters at time `t0` (FMI
    /// `EnterInitializationMode` and again at `ExitInitializationMode`, after
    /// the importer set its parameters). Errors name the parameter.
    pub fn initialize(&mut self, t0: f64) -> Res<()> {
        if !(self.cfg.servo_rate_hz.is_finite() && self.cfg.servo_rate_hz > 0.0) {
            return fail(format!(
                "servo_rate_hz: must be finite and > 0, got {}",
                self.cfg.servo_rate_hz
            ));
        }
        let mut runs = Vec::with_capacity(self.cfg.axes.len());
        for a in &self.cfg.axes {
            let named = |e: minimill_core::Error| ModelError(e.describe(&format!("{}.", a.name)));
            let x0 = a.initial_position_m;
            if !x0.is_finite() {
                return fail(format!(
                    "{}.initial_position_m: must be finite, got {x0}",
                    a.name
                ));
            }
            runs.push(match self.cfg.loop_kind {
                Loop::Open => {
                    a.params.validate().map_err(named)?;
                    let plant = Plant::new(&a.params);
                    Run::Open {
                        x: plant.rest_at(x0),
                        plant,
                        map: None,
                        load: a.params.sled.load_force_n,
                    }
                }
                Loop::Closed => Run::Closed {
                    sim: AxisSim::new(&a.params, self.cfg.servo_rate_hz, x0, a.seed)
                        .map_err(named)?,
                    voltage: 0.0,
                },
            });
        }
        self.runs = runs;
        self.time = t0;
        self.dirty = false;
        Ok(())
    }

    /// Initialization is over: parameters are fixed from now on.
    pub fn exit_initialization(&mut self) -> Res<()> {
        let t0 = self.time;
        self.initialize(t0)?;
        self.initialized = true;
        Ok(())
    }

    /// Set a Float64 variable (parameters only before initialization ends).
    pub fn set_f64(&mut self, vr: u32, value: f64) -> Res<()> {
        let kind = self.var(vr)?.kind;
        // Only an error needs the name (`self.vars[vr]`): no allocation on the way through.
        if !value.is_finite() {
            return fail(format!(
                "{}: must be finite, got {value}",
                self.vars[vr as usize].name
            ));
        }
        let param = matches!(
            kind,
            Kind::ServoRate | Kind::Param(..) | Kind::InitialPosition(_)
        );
        if param && self.initialized {
            return fail(format!(
                "{}: a fixed parameter cannot change after initialization",
                self.vars[vr as usize].name
            ));
        }
        match kind {
            Kind::ServoRate => self.cfg.servo_rate_hz = value,
            Kind::Param(j, k) => {
                if let Err(e) = self.cfg.axes[j].set(k, value) {
                    return fail(e);
                }
            }
            Kind::InitialPosition(j) => self.cfg.axes[j].initial_position_m = value,
            Kind::Input(j, s) => *self.inputs[j].slot(s) = value,
            Kind::Time | Kind::Output(..) => {
                return fail(format!("{}: cannot be set", self.vars[vr as usize].name))
            }
        }
        if param {
            // In initialization mode the outputs follow the new parameters
            // (rebuilt at the next output: the importer may set several first).
            self.dirty = true;
        }
        Ok(())
    }

    /// Get a Float64 variable.
    pub fn get_f64(&mut self, vr: u32) -> Res<f64> {
        let kind = self.var(vr)?.kind;
        // Only an error needs the name (`self.vars[vr]`): no allocation on the way through.
        Ok(match kind {
            Kind::Time => self.time,
            Kind::ServoRate => self.cfg.servo_rate_hz,
            Kind::Param(j, k) => self.cfg.axes[j].get(k),
            Kind::InitialPosition(j) => self.cfg.axes[j].initial_position_m,
            Kind::Input(j, s) => *self.inputs[j].slot(s),
            Kind::Output(j, s) => {
                if s == Out::EncoderCounts {
                    return fail(format!("{}: is an Int32", self.vars[vr as usize].name));
                }
                self.output(j, s)?
            }
        })
    }

    /// Get the Int32 encoder count.
    pub fn get_i32(&mut self, vr: u32) -> Res<i32> {
        let kind = self.var(vr)?.kind;
        // Only an error needs the name (`self.vars[vr]`): no allocation on the way through.
        match kind {
            Kind::Output(j, Out::EncoderCounts) => {
                let c = self.output(j, Out::EncoderCounts)?;
                if c.abs() < 2_147_483_647.0 {
                    Ok(c as i32)
                } else {
                    fail(format!(
                        "{}: {c} counts overflow an Int32",
                        self.vars[vr as usize].name
                    ))
                }
            }
            _ => fail(format!("{}: is not an Int32", self.vars[vr as usize].name)),
        }
    }

    fn output(&mut self, j: usize, s: Out) -> Res<f64> {
        if self.dirty && !self.runs.is_empty() {
            let t = self.time;
            self.initialize(t)?;
        }
        let Some(run) = self.runs.get(j) else {
            return fail("outputs are available from initialization mode on");
        };
        let p: &AxisParams = &self.cfg.axes[j].params;
        let r = p.screw_ratio();
        let x = match run {
            Run::Open { x, .. } => *x,
            Run::Closed { sim, .. } => sim.state(),
        };
        Ok(match s {
            Out::Position => x[idx::X_SLED],
            Out::Velocity => x[idx::V_SLED],
            Out::Current => x[idx::CURRENT],
            // The encoder's count without its noise, eq. (8) as in
            // `minimill_core::encoder`: ⌊θ N / 2π⌋ of the shaft it sits on.
            Out::EncoderCounts => {
                let theta = match p.encoder.mount {
                    EncoderMount::Motor => x[idx::THETA_M],
                    EncoderMount::Sled => x[idx::X_SLED] / r,
                };
                (theta * p.encoder.counts_per_rev / (2.0 * PI)).floor()
            }
            Out::Voltage => match run {
                Run::Closed { voltage, .. } => *voltage,
                Run::Open { .. } => 0.0,
            },
        })
    }

    /// Advance from the present time by `h` (s). With the controller inside,
    /// `h` must be a whole number of servo periods (to 1e-9 of a period).
    pub fn do_step(&mut self, h: f64) -> Res<()> {
        if !self.initialized {
            return fail("doStep before initialization ended");
        }
        if !(h.is_finite() && h > 0.0) {
            return fail(format!(
                "communication step must be finite and > 0, got {h}"
            ));
        }
        let ts = 1.0 / self.cfg.servo_rate_hz;
        let ticks = (h / ts).round();
        if self.cfg.loop_kind == Loop::Closed && (ticks < 1.0 || (ticks * ts - h).abs() > 1e-9 * ts)
        {
            return fail(format!(
                "communication step {h} s is not a multiple of the servo period {ts} s"
            ));
        }
        for ((run, u), a) in self.runs.iter_mut().zip(&self.inputs).zip(&self.cfg.axes) {
            match run {
                Run::Open {
                    plant,
                    x,
                    map,
                    load,
                } => {
                    let mut xd: DriveState = x.fixed_rows::<ND>(0).into_owned();
                    if map.as_ref().is_none_or(|(d, _)| d.h != h) {
                        let me = |e: minimill_core::Error| ModelError(e.to_string());
                        let mut drive = Drive::new(&a.params, h).map_err(me)?;
                        match map.as_ref() {
                            Some((_, old)) => drive.set_switch_state(old.switch_state()),
                            None => drive.settle_mode(&xd, u.voltage, u.force, *load),
                        }
                        *map = Some((Discrete::new(plant, h).map_err(me)?, drive));
                    }
                    let (d, drive) = map.as_mut().expect("set just above");
                    // The tool-side mode's rows of the linear map; the drive's
                    // own rows from the switching drive (exact between events).
                    let mut next =
                        d.step_zoh(x, &Input::new(u.voltage, u.force, *load, 0.0, 0.0, 0.0));
                    drive.advance(&mut xd, u.voltage, u.voltage, u.force, u.force, *load);
                    next.fixed_rows_mut::<ND>(0).copy_from(&xd);
                    *x = next;
                }
                Run::Closed { sim, voltage } => {
                    for _ in 0..ticks as u64 {
                        *voltage = sim.tick(u.r, u.r_dot, u.r_ddot, u.force, u.force).voltage;
                    }
                }
            }
        }
        for (run, a) in self.runs.iter().zip(&self.cfg.axes) {
            let finite = match run {
                Run::Open { x, .. } => x.iter().all(|v| v.is_finite()),
                Run::Closed { sim, .. } => sim.is_finite(),
            };
            if !finite {
                return fail(format!("axis {}: the state is no longer finite", a.name));
            }
        }
        self.time += h;
        Ok(())
    }
}
