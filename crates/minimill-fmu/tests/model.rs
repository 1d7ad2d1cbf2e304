//! The FMU's model against the core it wraps, and its resources file.

use minimill_core::axial::{AxialModel, AxialParams};
use minimill_core::closed_loop::simulate_closed_loop;
use minimill_core::design::{CascadeDesign, Derived};
use minimill_core::friction::FrictionParams;
use minimill_core::params::{
    fixtures, AxisParams, ComplianceModel, ComplianceParams, ControllerParams, ControllerType,
};
use minimill_core::schema::{keys, Kind as SchemaKind};
use minimill_fmu::config::{unit_of, FmuConfig, Loop, META};
use minimill_fmu::model::{variables, Kind, Out};
use minimill_fmu::Model;

/// The core's test axis (Table 1 motor on a 10 mm screw) with a load to
/// hold, encoder noise to reproduce, a tool-side mode, dry friction (and its
/// feed-forward) and an elastic nut with backlash, so that the FMU's stepping
/// meets the switching drive; for `cascade`, the cascade the core designs for
/// it (the default machine's design point: 5 kHz, current pole 500 Hz,
/// velocity crossover 50 Hz).
fn axis(cascade: bool) -> AxisParams {
    let mut p = fixtures::axis();
    p.sled.load_force_n = 12.5;
    p.encoder.noise_std_counts = 0.3;
    p.compliance = ComplianceParams {
        model: ComplianceModel::Modal,
        stiffness_n_per_m: 1.34e6,
        damping_n_s_per_m: 5.1,
        mass_kg: 0.04,
    };
    p.friction = FrictionParams {
        sled_coulomb_n: 8.0,
        sled_breakaway_n: 10.0,
        sled_stribeck_velocity_m_per_s: 2e-3,
        motor_coulomb_nm: 0.01,
        motor_breakaway_nm: 0.012,
        motor_stribeck_velocity_rad_per_s: 1.0,
    };
    p.controller.friction_compensation = 1.0;
    p.controller.friction_band_m_per_s = 5e-4;
    p.axial = AxialParams {
        model: AxialModel::Elastic,
        stiffness_n_per_m: 4.0e7,
        damping_n_s_per_m: 800.0,
        backlash_m: 2e-6,
        lead_error: Vec::new(),
    };
    if cascade {
        let w = |f: f64| 2.0 * std::f64::consts::PI * f;
        let d = CascadeDesign::of(&p, 1.0 / 5000.0, w(500.0), w(50.0));
        p.controller = ControllerParams {
            kind: ControllerType::Cascade,
            kp_pos: d.kp_pos,
            vff: 1.0,
            aff: Derived::of(&p).cascade_aff,
            kv: d.kv,
            kiv: d.kiv,
            speed_filter_hz: 250.0,
            current_limit_a: 10.0,
            kpi: d.kpi,
            kii: d.kii,
            ..p.controller
        };
    }
    p
}

fn vr(m: &Model, name: &str) -> u32 {
    m.variables()
        .iter()
        .position(|v| v.name == name)
        .unwrap_or_else(|| panic!("{name}")) as u32
}

#[test]
fn resources_round_trip_exactly() {
    for cascade in [false, true] {
        let cfg = FmuConfig::new(
            Loop::Closed,
            5000.0,
            7,
            vec![
                ("x".into(), axis(cascade), 0.005),
                ("z".into(), axis(false), 0.105),
            ],
        )
        .unwrap();
        let back = FmuConfig::from_text(&cfg.to_text()).unwrap();
        assert_eq!(back, cfg);
        assert_eq!(back.token(), cfg.token());
        // The machine's axes get the job simulation's seeds; x and z differ.
        assert_ne!(cfg.axes[0].seed, cfg.axes[1].seed);
    }
}

#[test]
fn resources_errors_name_the_line() {
    let text = FmuConfig::new(Loop::Open, 5000.0, 0, vec![("x".into(), axis(false), 0.0)])
        .unwrap()
        .to_text();
    let e = FmuConfig::from_text(
        &text.replace("x.motor.inductance_h 0.0029", "x.motor.inductance_h abc"),
    )
    .unwrap_err();
    let line = text
        .lines()
        .position(|l| l.starts_with("x.motor.inductance_h"))
        .unwrap()
        + 1;
    assert_eq!(e.line, line);
    assert!(e.message.contains("must be a number"), "{e}");
    let e = FmuConfig::from_text(&format!("{text}x.motor.colour 3\n")).unwrap_err();
    assert!(e.message.contains("unknown key `x.motor.colour`"), "{e}");
    let e = FmuConfig::from_text(&text.replace("x.sled.mass_kg 5.0\n", "")).unwrap_err();
    assert!(e.message.contains("`x.sled.mass_kg` is missing"), "{e}");
}

/// With the controller inside, one communication step of n·Ts is n ticks of
/// the core's closed loop: the outputs are `simulate_closed_loop`'s samples,
/// bit for bit (same code, same noise stream, same load).
#[test]
fn closed_loop_steps_are_the_cores_ticks() {
    for cascade in [false, true] {
        let p = axis(cascade);
        let (x0, target, n, every) = (0.02, 0.021, 600, 3);
        let cfg =
            FmuConfig::new(Loop::Closed, 5000.0, 11, vec![("x".into(), p.clone(), x0)]).unwrap();
        let mut m = Model::new(cfg);
        m.initialize(0.0).unwrap();
        m.exit_initialization().unwrap();
        m.set_f64(vr(&m, "x.position_ref"), target).unwrap();
        m.set_f64(vr(&m, "x.force"), -20.0).unwrap();
        let core = simulate_closed_loop(
            &p,
            5000.0,
            &vec![target; n],
            &vec![0.0; n],
            &vec![0.0; n],
            Some(&vec![-20.0; n]),
            11,
            Some(x0),
        )
        .unwrap();
        let (pos, cur) = (vr(&m, "x.position"), vr(&m, "x.current"));
        for k in (0..n).step_by(every) {
            assert_eq!(m.get_f64(pos).unwrap(), core.position[k], "tick {k}");
            assert_eq!(m.get_f64(cur).unwrap(), core.current[k], "tick {k}");
            m.do_step(every as f64 / 5000.0).unwrap();
        }
        assert!(m
            .do_step(1.5 / 5000.0)
            .unwrap_err()
            .0
            .contains("not a multiple of the servo period"));
    }
}

/// Open loop, a locked rotor (coupling off, inertia huge): the current is the
/// closed form V/R (1 − e^{−Rt/L}) at any step size.
#[test]
fn open_loop_locked_rotor_current() {
    let mut p = axis(false);
    p.motor.rotor_inertia_kg_m2 = 1e30;
    p.coupling.stiffness_nm_per_rad = 0.0;
    p.coupling.damping_nm_s_per_rad = 0.0;
    let mut m = Model::new(
        FmuConfig::new(Loop::Open, 5000.0, 0, vec![("y".into(), p.clone(), 0.0)]).unwrap(),
    );
    m.initialize(0.0).unwrap();
    m.exit_initialization().unwrap();
    m.set_f64(vr(&m, "y.voltage"), 24.0).unwrap();
    let tau = p.motor.inductance_h / p.motor.resistance_ohm;
    let mut t = 0.0;
    for h in [1e-5, 3.7e-4, 1e-3, 2e-4] {
        m.do_step(h).unwrap();
        t += h;
        let i = m.get_f64(vr(&m, "y.current")).unwrap();
        let expect = 24.0 / p.motor.resistance_ohm * (1.0 - (-t / tau).exp());
        assert!((i - expect).abs() < 1e-12 * expect, "{i} vs {expect}");
    }
}

#[test]
fn parameters_are_fixed_after_initialization_and_checked() {
    let mut m = Model::new(
        FmuConfig::new(
            Loop::Closed,
            5000.0,
            0,
            vec![("x".into(), axis(false), 0.0)],
        )
        .unwrap(),
    );
    let mass = vr(&m, "x.sled.mass_kg");
    m.set_f64(mass, -3.0).unwrap();
    assert_eq!(
        m.initialize(0.0).unwrap_err().0,
        "x.sled.mass_kg: must be > 0, got -3"
    );
    m.set_f64(mass, 9.0).unwrap();
    m.initialize(0.0).unwrap();
    m.exit_initialization().unwrap();
    assert!(m.set_f64(mass, 10.0).is_err());
    m.reset();
    assert_eq!(m.get_f64(mass).unwrap(), fixtures::axis().sled.mass_kg);
}

#[test]
fn every_axis_has_the_documented_outputs() {
    let cfg = FmuConfig::new(Loop::Closed, 5000.0, 0, vec![("x".into(), axis(true), 0.0)]).unwrap();
    let outs: Vec<Out> = variables(&cfg)
        .iter()
        .filter_map(|v| match v.kind {
            Kind::Output(0, o) => Some(o),
            _ => None,
        })
        .collect();
    assert_eq!(
        outs,
        [
            Out::Position,
            Out::Velocity,
            Out::Current,
            Out::EncoderCounts,
            Out::Voltage
        ]
    );
}

#[test]
fn axes_are_distinct_among_x_y_z() {
    let a = |n: &str| (n.to_string(), axis(false), 0.0);
    assert!(FmuConfig::new(Loop::Closed, 5000.0, 0, vec![]).is_err());
    assert!(FmuConfig::new(Loop::Closed, 5000.0, 0, vec![a("x"), a("x")]).is_err());
    assert!(FmuConfig::new(Loop::Closed, 5000.0, 0, vec![a("w")]).is_err());
    assert!(FmuConfig::new(Loop::Closed, 5000.0, 0, vec![a("z"), a("x")]).is_ok());
}

/// The FMU's parameters are the core's schema: every number of an axis is
/// one, and the unit/description table names only keys that exist, with the
/// unit each key's suffix spells wherever it spells one.
#[test]
fn every_number_of_the_schema_is_a_parameter() {
    let numbers: Vec<String> = keys::<AxisParams>()
        .into_iter()
        .filter(|k| matches!(k.kind, SchemaKind::Float | SchemaKind::Int))
        .map(|k| k.path)
        .collect();
    let cfg = FmuConfig::new(Loop::Closed, 5000.0, 0, vec![("y".into(), axis(true), 0.0)]).unwrap();
    let names: Vec<String> = variables(&cfg)
        .into_iter()
        .filter(|v| matches!(v.kind, Kind::Param(..)))
        .map(|v| v.name)
        .collect();
    let expect: Vec<String> = numbers.iter().map(|k| format!("y.{k}")).collect();
    assert_eq!(names, expect);
    for (key, unit, _) in META {
        assert!(numbers.iter().any(|k| k == key), "{key} is not a key");
        let by_name = unit_of(key);
        assert!(
            by_name == "1" || by_name == *unit,
            "{key}: {unit} vs {by_name}"
        );
    }
}
