//! `modelDescription.xml` for FMI 3.0 and FMI 2.0 co-simulation, written from
//! the same variable list ([`crate::model::variables`]) the binary serves.

use crate::config::{FmuConfig, Loop};
use crate::model::{variables, Causality, Var};
use std::fmt::Write as _;

/// Name of the binary inside the FMU (`binaries/<platform>/minimill.so`).
pub const MODEL_IDENTIFIER: &str = "minimill";

/// FMI major version of a description.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiVersion {
    V2,
    V3,
}

/// `&`, `<`, `>`, `"` escaped for an XML attribute.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn model_name(cfg: &FmuConfig) -> String {
    let names: Vec<&str> = cfg.axes.iter().map(|a| a.name.as_str()).collect();
    match (cfg.axes.len(), cfg.loop_kind) {
        (1, Loop::Open) => format!("minimill axis {} (drive, loop open)", names[0]),
        (1, Loop::Closed) => format!("minimill axis {} (drive with its controller)", names[0]),
        _ => format!(
            "minimill machine, axes {} with their controllers",
            names.join(", ")
        ),
    }
}

fn description(cfg: &FmuConfig) -> String {
    let what = match cfg.loop_kind {
        Loop::Open => "inputs voltage and force are held over each step and the linear drive is advanced by its exact matrix-exponential map",
        Loop::Closed => "each step runs whole servo ticks of minimill-core's closed loop (the controller's voltage held over each tick, exact matrix-exponential map)",
    };
    let mut s =
        format!("minimill-core axis drive (DC motor, coupling, screw, sled, encoder): {what}.");
    for a in &cfg.axes {
        let p = &a.params;
        let law = match p.controller.kind {
            minimill_core::params::ControllerType::Pid => "pid",
            minimill_core::params::ControllerType::Cascade => "cascade",
        };
        let _ = write!(
            s,
            " Axis {}: encoder on the {:?}, compliance {:?}, controller {law}.",
            a.name, p.encoder.mount, p.compliance.model
        );
    }
    s.to_lowercase()
}

fn units(vars: &[Var]) -> Vec<&'static str> {
    let mut u: Vec<&'static str> = vars.iter().map(|v| v.unit).filter(|u| *u != "1").collect();
    u.sort_unstable();
    u.dedup();
    u
}

fn unit_attr(v: &Var) -> String {
    if v.unit == "1" {
        String::new()
    } else {
        format!(" unit=\"{}\"", esc(v.unit))
    }
}

fn causality(c: Causality) -> &'static str {
    match c {
        Causality::Independent => "independent",
        Causality::Parameter => "parameter",
        Causality::Input => "input",
        Causality::Output => "output",
    }
}

fn variability(v: &Var) -> &'static str {
    match v.causality {
        Causality::Parameter => "fixed",
        _ if v.integer => "discrete",
        _ => "continuous",
    }
}

/// The default experiment's step: one servo period, and 1 s of it.
fn default_experiment(cfg: &FmuConfig) -> String {
    format!(
        "  <DefaultExperiment startTime=\"0.0\" stopTime=\"1.0\" stepSize=\"{:?}\"/>\n",
        1.0 / cfg.servo_rate_hz
    )
}

/// The modelDescription of `cfg` for FMI `version`.
pub fn model_description(cfg: &FmuConfig, version: FmiVersion, generation_tool: &str) -> String {
    match version {
        FmiVersion::V3 => fmi3(cfg, generation_tool),
        FmiVersion::V2 => fmi2(cfg, generation_tool),
    }
}

fn fmi3(cfg: &FmuConfig, tool: &str) -> String {
    let vars = variables(cfg);
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        s,
        "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"{}\" description=\"{}\" \
         instantiationToken=\"{}\" generationTool=\"{}\" variableNamingConvention=\"structured\">",
        esc(&model_name(cfg)),
        esc(&description(cfg)),
        cfg.token(),
        esc(tool)
    );
    let fixed = match cfg.loop_kind {
        Loop::Closed => format!(" fixedInternalStepSize=\"{:?}\"", 1.0 / cfg.servo_rate_hz),
        Loop::Open => String::new(),
    };
    let _ = writeln!(
        s,
        "  <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\" canHandleVariableCommunicationStepSize=\"true\"{fixed}/>"
    );
    let _ = writeln!(s, "  <UnitDefinitions>");
    for u in units(&vars) {
        let _ = writeln!(s, "    <Unit name=\"{}\"/>", esc(u));
    }
    let _ = writeln!(s, "  </UnitDefinitions>");
    s.push_str(&default_experiment(cfg));
    let _ = writeln!(s, "  <ModelVariables>");
    for (vr, v) in vars.iter().enumerate() {
        let ty = if v.integer { "Int32" } else { "Float64" };
        let start = v
            .start
            .map(|x| format!(" start=\"{x:?}\""))
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "    <{ty} name=\"{}\" valueReference=\"{vr}\" description=\"{}\" causality=\"{}\" variability=\"{}\"{start}{}/>",
            esc(&v.name),
            esc(&v.description),
            causality(v.causality),
            variability(v),
            if v.integer { String::new() } else { unit_attr(v) },
        );
    }
    let _ = writeln!(s, "  </ModelVariables>");
    let _ = writeln!(s, "  <ModelStructure>");
    for (vr, v) in vars.iter().enumerate() {
        if v.causality == Causality::Output {
            let _ = writeln!(s, "    <Output valueReference=\"{vr}\"/>");
        }
    }
    for (vr, v) in vars.iter().enumerate() {
        if v.causality == Causality::Output {
            let _ = writeln!(s, "    <InitialUnknown valueReference=\"{vr}\"/>");
        }
    }
    let _ = writeln!(s, "  </ModelStructure>");
    let _ = writeln!(s, "</fmiModelDescription>");
    s
}

fn fmi2(cfg: &FmuConfig, tool: &str) -> String {
    // FMI 2 has no independent-variable entry to declare: time is implicit.
    let vars: Vec<(usize, Var)> = variables(cfg)
        .into_iter()
        .enumerate()
        .filter(|(_, v)| v.causality != Causality::Independent)
        .collect();
    let plain: Vec<Var> = vars.iter().map(|(_, v)| v.clone()).collect();
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        s,
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{}\" description=\"{}\" guid=\"{}\" \
         generationTool=\"{}\" variableNamingConvention=\"structured\" numberOfEventIndicators=\"0\">",
        esc(&model_name(cfg)),
        esc(&description(cfg)),
        cfg.token(),
        esc(tool)
    );
    let _ = writeln!(
        s,
        "  <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\" canHandleVariableCommunicationStepSize=\"true\"/>"
    );
    let _ = writeln!(s, "  <UnitDefinitions>");
    for u in units(&plain) {
        let _ = writeln!(s, "    <Unit name=\"{}\"/>", esc(u));
    }
    let _ = writeln!(s, "  </UnitDefinitions>");
    s.push_str(&default_experiment(cfg));
    let _ = writeln!(s, "  <ModelVariables>");
    for (vr, v) in &vars {
        let initial = if v.causality == Causality::Output {
            " initial=\"calculated\""
        } else {
            ""
        };
        let start = v
            .start
            .map(|x| format!(" start=\"{x:?}\""))
            .unwrap_or_default();
        let ty = if v.integer {
            "<Integer/>".to_string()
        } else {
            format!("<Real{start}{}/>", unit_attr(v))
        };
        let _ = writeln!(
            s,
            "    <ScalarVariable name=\"{}\" valueReference=\"{vr}\" description=\"{}\" causality=\"{}\" variability=\"{}\"{initial}>{ty}</ScalarVariable>",
            esc(&v.name),
            esc(&v.description),
            causality(v.causality),
            variability(v),
        );
    }
    let _ = writeln!(s, "  </ModelVariables>");
    let _ = writeln!(s, "  <ModelStructure>");
    let outputs: Vec<usize> = vars
        .iter()
        .enumerate()
        .filter(|(_, (_, v))| v.causality == Causality::Output)
        .map(|(i, _)| i + 1)
        .collect();
    let _ = writeln!(s, "    <Outputs>");
    for i in &outputs {
        let _ = writeln!(s, "      <Unknown index=\"{i}\"/>");
    }
    let _ = writeln!(s, "    </Outputs>");
    let _ = writeln!(s, "    <InitialUnknowns>");
    for i in &outputs {
        let _ = writeln!(s, "      <Unknown index=\"{i}\"/>");
    }
    let _ = writeln!(s, "    </InitialUnknowns>");
    let _ = writeln!(s, "  </ModelStructure>");
    let _ = writeln!(s, "</fmiModelDescription>");
    s
}
