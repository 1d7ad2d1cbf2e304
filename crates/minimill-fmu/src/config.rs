//! What an FMU holds about the machine: its axes' parameters, the servo rate,
//! the noise seeds and whether the controller runs inside, and the text file
//! (`resources/minimill.txt`) that carries them from `minimill fmu` to the
//! binary.
//!
//! The file is one `key value` pair per line (`#` starts a comment), keys the
//! FMU's own variable names (`x.motor.resistance_ohm`), numbers written with
//! Rust's shortest round-trip formatting so that the binary reads back exactly
//! the `f64` the machine file gave. It is read by the binary at instantiation:
//! the start values of the parameters in `modelDescription.xml` are the same
//! numbers, and a parameter the importer sets overrides them.

use minimill_core::axial::{AxialModel, AxialParams};
use minimill_core::friction::FrictionParams;
use minimill_core::params::*;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// Format version of `resources/minimill.txt`.
pub const FORMAT: u32 = 1;

/// Whether the axis controller runs inside the FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Loop {
    /// The bare drive: inputs voltage and force.
    Open,
    /// The drive with its controller: inputs the position reference, its
    /// feed-forward velocity and acceleration, and force.
    Closed,
}

impl Loop {
    pub fn as_str(self) -> &'static str {
        match self {
            Loop::Open => "open",
            Loop::Closed => "closed",
        }
    }
}

/// One axis of the FMU.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisConfig {
    /// `x`, `y` or `z`: the prefix of the axis's variables.
    pub name: String,
    pub params: AxisParams,
    /// Where the sled stands at t = 0 (at rest, holding its load when the
    /// controller is inside), m.
    pub initial_position_m: f64,
    /// Seed of the encoder noise.
    pub seed: u64,
}

/// Everything the binary needs.
#[derive(Debug, Clone, PartialEq)]
pub struct FmuConfig {
    pub loop_kind: Loop,
    /// Servo (position-loop) rate, Hz; the communication step must be a
    /// multiple of its period when the controller is inside.
    pub servo_rate_hz: f64,
    pub axes: Vec<AxisConfig>,
}

/// A numeric axis parameter exposed as an FMI parameter: its key below the
/// axis (`motor.resistance_ohm`, the machine file's), unit, and access.
pub struct ParamSpec {
    pub key: &'static str,
    /// Unit as written in the modelDescription (ASCII, `.` for products).
    pub unit: &'static str,
    pub description: &'static str,
    get: fn(&AxisParams) -> Option<f64>,
    set: fn(&mut AxisParams, f64) -> bool,
}

impl ParamSpec {
    /// The value, or `None` if the axis has no such parameter (cascade gains of a PID axis).
    pub fn get(&self, p: &AxisParams) -> Option<f64> {
        (self.get)(p)
    }
    /// Set the value; `false` if the axis has no such parameter.
    pub fn set(&self, p: &mut AxisParams, v: f64) -> bool {
        (self.set)(p, v)
    }
}

macro_rules! field {
    ($key:literal, $unit:literal, $doc:literal, $($f:ident).+) => {
        ParamSpec {
            key: $key,
            unit: $unit,
            description: $doc,
            get: |a| Some(a.$($f).+),
            set: |a, v| {
                a.$($f).+ = v;
                true
            },
        }
    };
}

/// Every numeric parameter of an axis (the keys of `docs/INTERFACES.md`).
pub static PARAMS: &[ParamSpec] = &[
    field!(
        "motor.resistance_ohm",
        "Ohm",
        "terminal resistance R",
        motor.resistance_ohm
    ),
    field!(
        "motor.inductance_h",
        "H",
        "terminal inductance L",
        motor.inductance_h
    ),
    field!(
        "motor.torque_constant_nm_per_a",
        "N.m/A",
        "torque constant kt",
        motor.torque_constant_nm_per_a
    ),
    field!(
        "motor.back_emf_v_s_per_rad",
        "V.s/rad",
        "back-EMF constant ke",
        motor.back_emf_v_s_per_rad
    ),
    field!(
        "motor.rotor_inertia_kg_m2",
        "kg.m2",
        "rotor inertia Jm",
        motor.rotor_inertia_kg_m2
    ),
    field!(
        "motor.viscous_damping_nm_s_per_rad",
        "N.m.s/rad",
        "motor viscous damping bm",
        motor.viscous_damping_nm_s_per_rad
    ),
    field!(
        "motor.supply_voltage_v",
        "V",
        "supply: the amplifier clamps the command to +-this",
        motor.supply_voltage_v
    ),
    field!(
        "motor.demagnetization_current_a",
        "A",
        "demagnetization current (a warning limit)",
        motor.demagnetization_current_a
    ),
    field!(
        "coupling.stiffness_nm_per_rad",
        "N.m/rad",
        "coupling stiffness kc",
        coupling.stiffness_nm_per_rad
    ),
    field!(
        "coupling.damping_nm_s_per_rad",
        "N.m.s/rad",
        "coupling damping bc",
        coupling.damping_nm_s_per_rad
    ),
    field!("screw.lead_m", "m", "screw lead p", screw.lead_m),
    field!(
        "screw.inertia_kg_m2",
        "kg.m2",
        "screw inertia Js",
        screw.inertia_kg_m2
    ),
    field!("sled.mass_kg", "kg", "sled mass m", sled.mass_kg),
    field!(
        "sled.viscous_damping_n_s_per_m",
        "N.s/m",
        "guide viscous friction bl",
        sled.viscous_damping_n_s_per_m
    ),
    field!(
        "sled.min_limit_m",
        "m",
        "soft limit, low end (machine coordinates)",
        sled.min_limit_m
    ),
    field!(
        "sled.max_limit_m",
        "m",
        "soft limit, high end (machine coordinates)",
        sled.max_limit_m
    ),
    field!(
        "sled.home_m",
        "m",
        "home position (machine coordinates)",
        sled.home_m
    ),
    field!(
        "sled.overtravel_m",
        "m",
        "travel past a soft limit to the hard stop",
        sled.overtravel_m
    ),
    field!(
        "sled.load_force_n",
        "N",
        "constant sled load (eq. 11 sign: opposes +motion)",
        sled.load_force_n
    ),
    field!(
        "encoder.counts_per_rev",
        "1",
        "encoder counts per revolution",
        encoder.counts_per_rev
    ),
    field!(
        "encoder.noise_std_counts",
        "1",
        "encoder noise, standard deviation in counts",
        encoder.noise_std_counts
    ),
    field!(
        "controller.kp",
        "V/m",
        "PID proportional gain",
        controller.kp
    ),
    field!(
        "controller.ki",
        "V/(m.s)",
        "PID integral gain",
        controller.ki
    ),
    field!(
        "controller.kd",
        "V.s/m",
        "PID derivative gain",
        controller.kd
    ),
    field!(
        "controller.kvff",
        "V.s/m",
        "PID velocity feed-forward",
        controller.kvff
    ),
    field!(
        "controller.kaff",
        "V.s2/m",
        "PID acceleration feed-forward",
        controller.kaff
    ),
    field!(
        "controller.derivative_filter_hz",
        "Hz",
        "D-term low-pass cut-off (0 = none)",
        controller.derivative_filter_hz
    ),
    field!(
        "controller.kp_pos",
        "1/s",
        "cascade position gain",
        controller.kp_pos
    ),
    field!(
        "controller.vff",
        "1",
        "cascade velocity feed-forward fraction",
        controller.vff
    ),
    field!(
        "controller.aff",
        "A.s2/m",
        "cascade acceleration feed-forward",
        controller.aff
    ),
    field!(
        "controller.kv",
        "A.s/m",
        "cascade velocity-loop P gain",
        controller.kv
    ),
    field!(
        "controller.kiv",
        "A/m",
        "cascade velocity-loop I gain",
        controller.kiv
    ),
    field!(
        "controller.speed_filter_hz",
        "Hz",
        "cascade speed low-pass cut-off (0 = none)",
        controller.speed_filter_hz
    ),
    field!(
        "controller.current_limit_a",
        "A",
        "cascade current-reference clamp",
        controller.current_limit_a
    ),
    field!(
        "controller.kpi",
        "V/A",
        "cascade current-loop P gain",
        controller.kpi
    ),
    field!(
        "controller.kii",
        "V/(A.s)",
        "cascade current-loop I gain",
        controller.kii
    ),
    field!(
        "compliance.stiffness_n_per_m",
        "N/m",
        "compliance stiffness k_f",
        compliance.stiffness_n_per_m
    ),
    field!(
        "compliance.damping_n_s_per_m",
        "N.s/m",
        "compliance damping c_f",
        compliance.damping_n_s_per_m
    ),
    field!(
        "compliance.mass_kg",
        "kg",
        "modal mass (modal compliance only)",
        compliance.mass_kg
    ),
    field!(
        "limits.max_velocity_m_per_s",
        "m/s",
        "planner's speed limit (not used inside the FMU)",
        limits.max_velocity_m_per_s
    ),
    field!(
        "limits.max_acceleration_m_per_s2",
        "m/s2",
        "planner's acceleration limit (not used inside the FMU)",
        limits.max_acceleration_m_per_s2
    ),
    field!(
        "limits.max_jerk_m_per_s3",
        "m/s3",
        "planner's jerk limit (not used inside the FMU)",
        limits.max_jerk_m_per_s3
    ),
    field!(
        "controller.friction_compensation",
        "1",
        "friction feed-forward, fraction of the model's Coulomb friction",
        controller.friction_compensation
    ),
    field!(
        "controller.friction_band_m_per_s",
        "m/s",
        "smoothing band of the friction feed-forward",
        controller.friction_band_m_per_s
    ),
    field!(
        "friction.sled_coulomb_n",
        "N",
        "Coulomb friction of guides and nut on the sled",
        friction.sled_coulomb_n
    ),
    field!(
        "friction.sled_breakaway_n",
        "N",
        "breakaway friction of the sled",
        friction.sled_breakaway_n
    ),
    field!(
        "friction.sled_stribeck_velocity_m_per_s",
        "m/s",
        "Stribeck velocity of the sled",
        friction.sled_stribeck_velocity_m_per_s
    ),
    field!(
        "friction.motor_coulomb_nm",
        "N.m",
        "constant friction torque of the motor",
        friction.motor_coulomb_nm
    ),
    field!(
        "friction.motor_breakaway_nm",
        "N.m",
        "breakaway torque of the motor",
        friction.motor_breakaway_nm
    ),
    field!(
        "friction.motor_stribeck_velocity_rad_per_s",
        "rad/s",
        "Stribeck speed of the motor",
        friction.motor_stribeck_velocity_rad_per_s
    ),
    field!(
        "axial.stiffness_n_per_m",
        "N/m",
        "nut-sled axial stiffness k_a, eq. (14) (axial.model elastic)",
        axial.stiffness_n_per_m
    ),
    field!(
        "axial.damping_n_s_per_m",
        "N.s/m",
        "nut-sled axial damping c_a (axial.model elastic)",
        axial.damping_n_s_per_m
    ),
    field!(
        "axial.backlash_m",
        "m",
        "backlash of the nut (axial.model elastic)",
        axial.backlash_m
    ),
];

/// Seed of axis `a` (0, 1, 2) of a three-axis machine: the job simulation's
/// derivation (`minimill_core::job::JobSim::new`), so the machine FMU sees the
/// same encoder noise as `run_job`.
pub fn machine_axis_seed(seed: u64, a: usize) -> u64 {
    seed ^ 0x9E37_79B9_7F4A_7C15u64.wrapping_mul(a as u64 + 1)
}

fn mount_str(m: EncoderMount) -> &'static str {
    match m {
        EncoderMount::Motor => "motor",
        EncoderMount::Sled => "sled",
    }
}

fn axial_str(m: AxialModel) -> &'static str {
    match m {
        AxialModel::Rigid => "rigid",
        AxialModel::Elastic => "elastic",
    }
}

fn model_str(m: ComplianceModel) -> &'static str {
    match m {
        ComplianceModel::None => "none",
        ComplianceModel::Modal => "modal",
    }
}

/// An error reading the file, naming its line (1-based; 0 = the file as a whole).
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigError {
    pub line: usize,
    pub message: String,
}

impl std::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "minimill.txt:{}: {}", self.line, self.message)
    }
}

fn err(line: usize, message: impl Into<String>) -> ConfigError {
    ConfigError {
        line,
        message: message.into(),
    }
}

impl FmuConfig {
    /// The file's text (see the module doc).
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# minimill FMU configuration, written by `minimill fmu` and read by the FMU at instantiation. SI units."
        );
        let _ = writeln!(s, "format {FORMAT}");
        let _ = writeln!(s, "loop {}", self.loop_kind.as_str());
        let _ = writeln!(s, "servo_rate_hz {:?}", self.servo_rate_hz);
        for a in &self.axes {
            let n = &a.name;
            let p = &a.params;
            let _ = writeln!(s, "axis {n}");
            let _ = writeln!(s, "{n}.initial_position_m {:?}", a.initial_position_m);
            let _ = writeln!(s, "{n}.seed {}", a.seed);
            let _ = writeln!(s, "{n}.encoder.mount {}", mount_str(p.encoder.mount));
            let _ = writeln!(s, "{n}.compliance.model {}", model_str(p.compliance.model));
            let _ = writeln!(s, "{n}.axial.model {}", axial_str(p.axial.model));
            let law = match p.controller.kind {
                ControllerType::Pid => "pid",
                ControllerType::Cascade => "cascade",
            };
            let _ = writeln!(s, "{n}.controller.type {law}");
            for spec in PARAMS {
                if let Some(v) = spec.get(p) {
                    let _ = writeln!(s, "{n}.{} {v:?}", spec.key);
                }
            }
        }
        s
    }

    /// Read the file's text back; every key must be known and present once.
    pub fn from_text(text: &str) -> Result<FmuConfig, ConfigError> {
        // key -> (value, line)
        let mut kv: BTreeMap<&str, (&str, usize)> = BTreeMap::new();
        let mut axes: Vec<&str> = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let line = i + 1;
            let body = raw.split('#').next().unwrap_or("").trim();
            if body.is_empty() {
                continue;
            }
            let mut it = body.split_whitespace();
            let (Some(k), Some(v), None) = (it.next(), it.next(), it.next()) else {
                return Err(err(line, format!("expected `key value`, got `{body}`")));
            };
            if k == "axis" {
                if axes.contains(&v) {
                    return Err(err(line, format!("axis `{v}` given twice")));
                }
                axes.push(v);
            } else if kv.insert(k, (v, line)).is_some() {
                return Err(err(line, format!("`{k}` given twice")));
            }
        }
        let mut used = std::collections::BTreeSet::new();
        let mut take = |k: &str| -> Result<(&str, usize), ConfigError> {
            used.insert(k.to_string());
            kv.get(k)
                .copied()
                .ok_or_else(|| err(0, format!("`{k}` is missing")))
        };
        let num = |(v, line): (&str, usize), k: &str| -> Result<f64, ConfigError> {
            v.parse::<f64>()
                .map_err(|_| err(line, format!("`{k}` must be a number, got `{v}`")))
        };
        let (fmt, fl) = take("format")?;
        if fmt != FORMAT.to_string() {
            return Err(err(fl, format!("format {fmt} is not {FORMAT}")));
        }
        let loop_kind = match take("loop")? {
            ("open", _) => Loop::Open,
            ("closed", _) => Loop::Closed,
            (v, l) => return Err(err(l, format!("`loop` must be open or closed, got `{v}`"))),
        };
        let servo_rate_hz = num(take("servo_rate_hz")?, "servo_rate_hz")?;
        if axes.is_empty() {
            return Err(err(0, "no `axis` line"));
        }
        let mut out = Vec::with_capacity(axes.len());
        for name in axes {
            let key = |k: &str| format!("{name}.{k}");
            let word =
                |k: &str, v: (&str, usize), allowed: &[&str]| -> Result<usize, ConfigError> {
                    allowed.iter().position(|a| *a == v.0).ok_or_else(|| {
                        err(
                            v.1,
                            format!("`{}` must be one of {allowed:?}, got `{}`", key(k), v.0),
                        )
                    })
                };
            let mount = [EncoderMount::Motor, EncoderMount::Sled][word(
                "encoder.mount",
                take(&key("encoder.mount"))?,
                &["motor", "sled"],
            )?];
            let model = [ComplianceModel::None, ComplianceModel::Modal][word(
                "compliance.model",
                take(&key("compliance.model"))?,
                &["none", "modal"],
            )?];
            let axial = [AxialModel::Rigid, AxialModel::Elastic][word(
                "axial.model",
                take(&key("axial.model"))?,
                &["rigid", "elastic"],
            )?];
            let cascade = word(
                "controller.type",
                take(&key("controller.type"))?,
                &["pid", "cascade"],
            )? == 1;
            let mut p = blank(mount, model, axial, cascade);
            for spec in PARAMS {
                let k = key(spec.key);
                if spec.get(&p).is_some() {
                    let v = num(take(&k)?, &k)?;
                    spec.set(&mut p, v);
                }
            }
            let k = key("initial_position_m");
            let initial_position_m = num(take(&k)?, &k)?;
            let (sv, sl) = take(&key("seed"))?;
            let seed = sv.parse::<u64>().map_err(|_| {
                err(
                    sl,
                    format!("`{}` must be an unsigned integer, got `{sv}`", key("seed")),
                )
            })?;
            out.push(AxisConfig {
                name: name.to_string(),
                params: p,
                initial_position_m,
                seed,
            });
        }
        if let Some((k, (_, line))) = kv.iter().find(|(k, _)| !used.contains(**k)) {
            return Err(err(*line, format!("unknown key `{k}`")));
        }
        Ok(FmuConfig {
            loop_kind,
            servo_rate_hz,
            axes: out,
        })
    }

    /// A token that changes with every byte of the configuration (FNV-1a 64
    /// of its text): the modelDescription's instantiationToken / guid, which
    /// the binary checks against the resources it is given.
    pub fn token(&self) -> String {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in self.to_text().bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        format!("{{minimill-{h:016x}}}")
    }
}

/// Axis parameters with every number 0 and the given choices, to be filled from the file.
fn blank(
    mount: EncoderMount,
    model: ComplianceModel,
    axial: AxialModel,
    cascade: bool,
) -> AxisParams {
    AxisParams {
        motor: MotorParams {
            resistance_ohm: 0.0,
            inductance_h: 0.0,
            torque_constant_nm_per_a: 0.0,
            back_emf_v_s_per_rad: 0.0,
            rotor_inertia_kg_m2: 0.0,
            viscous_damping_nm_s_per_rad: 0.0,
            supply_voltage_v: 0.0,
            demagnetization_current_a: 0.0,
        },
        coupling: CouplingParams {
            stiffness_nm_per_rad: 0.0,
            damping_nm_s_per_rad: 0.0,
        },
        screw: ScrewParams {
            lead_m: 0.0,
            inertia_kg_m2: 0.0,
        },
        sled: SledParams {
            mass_kg: 0.0,
            viscous_damping_n_s_per_m: 0.0,
            min_limit_m: 0.0,
            max_limit_m: 0.0,
            home_m: 0.0,
            overtravel_m: 0.0,
            load_force_n: 0.0,
        },
        encoder: EncoderParams {
            counts_per_rev: 0.0,
            mount,
            noise_std_counts: 0.0,
        },
        controller: ControllerParams {
            kind: if cascade {
                ControllerType::Cascade
            } else {
                ControllerType::Pid
            },
            kp: 0.0,
            ki: 0.0,
            kd: 0.0,
            kvff: 0.0,
            kaff: 0.0,
            derivative_filter_hz: 0.0,
            friction_compensation: 0.0,
            friction_band_m_per_s: 0.0,
            kp_pos: 0.0,
            vff: 0.0,
            aff: 0.0,
            kv: 0.0,
            kiv: 0.0,
            speed_filter_hz: 0.0,
            current_limit_a: 0.0,
            kpi: 0.0,
            kii: 0.0,
        },
        compliance: ComplianceParams {
            model,
            stiffness_n_per_m: 0.0,
            damping_n_s_per_m: 0.0,
            mass_kg: 0.0,
        },
        limits: LimitsParams {
            max_velocity_m_per_s: 0.0,
            max_acceleration_m_per_s2: 0.0,
            max_jerk_m_per_s3: 0.0,
        },
        friction: FrictionParams::default(),
        axial: AxialParams {
            model: axial,
            ..Default::default()
        },
    }
}

impl FmuConfig {
    /// The configuration of an FMU of `axes` (`(name, parameters, initial
    /// position m)`, names distinct among `x`/`y`/`z`, at least one). One axis
    /// uses `seed` itself (as `step_response` does); a machine gives each axis
    /// the job simulation's seed ([`machine_axis_seed`]) so its noise is `run_job`'s.
    pub fn new(
        loop_kind: Loop,
        servo_rate_hz: f64,
        seed: u64,
        axes: Vec<(String, AxisParams, f64)>,
    ) -> Result<Self, String> {
        if axes.is_empty() {
            return Err("axes: must hold at least one axis".into());
        }
        for (k, (name, _, _)) in axes.iter().enumerate() {
            if !["x", "y", "z"].contains(&name.as_str()) || axes[..k].iter().any(|a| &a.0 == name) {
                return Err(format!(
                    "axes: names must be distinct among x, y, z, got '{name}'"
                ));
            }
        }
        if let Some((name, _, _)) = axes.iter().find(|a| !a.1.axial.lead_error.is_empty()) {
            return Err(format!(
                "axes.{name}.axial: the FMU does not carry a lead-error table yet"
            ));
        }
        let single = axes.len() == 1;
        let axes = axes
            .into_iter()
            .map(|(name, params, initial_position_m)| {
                let a = ["x", "y", "z"]
                    .iter()
                    .position(|n| *n == name)
                    .expect("checked above");
                AxisConfig {
                    seed: if single {
                        seed
                    } else {
                        machine_axis_seed(seed, a)
                    },
                    name,
                    params,
                    initial_position_m,
                }
            })
            .collect();
        Ok(FmuConfig {
            loop_kind,
            servo_rate_hz,
            axes,
        })
    }
}
