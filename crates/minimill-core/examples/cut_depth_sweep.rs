//! The job's cutting process alone (sleds prescribed on a straight +X pass, no drive) on the
//! default machine's tool, material and tool mode (`minimill config --default`: Ø6 mm carbide,
//! 20 mm stick-out, 5.863 N/µm, 1.237 g, ζ = 0.02, in Al7075), swept over the axial depth: does
//! the chatter monitor call it chatter, at which frequency, how far does the tool swing. The
//! experiments of docs/cutting.md ("The job's Y direction and the edge force") are runs of this.
//!
//! Usage: `cut_depth_sweep AXES RPM A_OVER_D up|down FZ_MM DEPTHS_MM [edge] [MIN_CHIP_UM] [PD_N_PER_M]`,
//! e.g. `cargo run --release -p minimill-core --example cut_depth_sweep -- y 21200 0.25 up
//! 0.021 0.8,1.6,2.4,3.2,4.0,4.8 edge 1`. `AXES`: `x`, `y` or `x,y` carry the mode; `edge`
//! keeps the material's edge coefficients (without it: the shearing ones alone, as the lobes);
//! `MIN_CHIP_UM` is `cutting.min_chip_thickness_m` in µm (0); `PD_N_PER_M` is
//! `material.process_damping_n_per_m` (`-` or absent: the machine's).
//!
//! The parameters are the machine file's, read where they live (Python's `minimill.config`
//! holds the defaults with their units and sources): the machine file named by
//! `MINIMILL_MACHINE`, or else the default machine, either as Python resolves it (run it with
//! the venv active; a file as `minimill config --default` writes it leaves the keys that follow
//! others, such as `tool.chip_load_max_m`, commented out, and the core needs their values).
//! Only what makes
//! the experiment differ from a job is set here: the straight pass through its own block, no
//! axial force (the lobes are planar), the cutter alone (no end cutting, no speed droop), the
//! mode on `AXES`, the chip and edge options above.

use minimill_core::cutting::stock::StockParams;
use minimill_core::cutting::CuttingProcess;
use minimill_core::machine::{CuttingSections, MachineParams};
use minimill_core::params::ComplianceModel;
use minimill_core::tree::{from_node, Node, Value};

const SERVO: f64 = 5000.0;

/// The machine as Python resolves it (`to_dict()` as block YAML: every value, the derived
/// ones included): the file `MINIMILL_MACHINE` names (`extends:` and all), or the default.
fn machine_text() -> String {
    let path = std::env::var("MINIMILL_MACHINE").unwrap_or_default();
    let script = "import sys, yaml; from minimill import Machine; \
                  m = Machine.from_yaml(sys.argv[1]) if sys.argv[1] else Machine.default(); \
                  print(yaml.safe_dump(m.to_dict(), sort_keys=False))";
    let out = std::process::Command::new("python")
        .args(["-c", script, &path])
        .output()
        .expect("python with minimill installed (activate the venv)");
    assert!(
        out.status.success(),
        "the default machine from Python: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8")
}

/// The block-style YAML of a machine file (nested maps of scalars, two-space indents, `#`
/// comments, `{}` and `[]` for an empty map and table) as the core's value tree; anything
/// else (a table with rows) is refused.
fn read_tree(text: &str) -> Node {
    let mut root = Node::map();
    let mut path: Vec<String> = Vec::new();
    for (n, raw) in text.lines().enumerate() {
        let line = raw.split(" #").next().unwrap_or("").trim_end();
        if line.trim().is_empty() || line.trim_start().starts_with('#') {
            continue;
        }
        let depth = (line.len() - line.trim_start().len()) / 2;
        let (key, value) = line
            .trim()
            .split_once(':')
            .unwrap_or_else(|| panic!("line {}: not `key: value`: {raw}", n + 1));
        path.truncate(depth);
        path.push(key.trim().trim_matches(['\'', '"']).to_string());
        let value = value.trim().trim_matches(['\'', '"']);
        match value {
            "" => root.insert(&path.join("."), Node::map()),
            "{}" => root.insert(&path.join("."), Node::map()),
            "[]" => root.insert(&path.join("."), Node::new(Value::List(Vec::new()), "[]")),
            v if v.starts_with(['[', '{', '&', '*', '|', '>'])
                || v == "-"
                || v.starts_with("- ") =>
            {
                panic!("line {}: unsupported YAML: {raw}", n + 1)
            }
            v => root.insert(&path.join("."), Node::parse(v)),
        }
    }
    root
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 7 {
        eprintln!(
            "usage: cut_depth_sweep AXES RPM A_OVER_D up|down FZ_MM DEPTHS_MM [edge] [MIN_CHIP_UM] \
             [PD_N_PER_M]"
        );
        std::process::exit(2);
    }
    let axes = &args[1];
    let rpm: f64 = args[2].parse().expect("RPM");
    let a_d: f64 = args[3].parse().expect("A_OVER_D");
    let up = args[4] == "up";
    let fz = args[5].parse::<f64>().expect("FZ_MM") * 1e-3;
    let depths: Vec<f64> = args[6]
        .split(',')
        .map(|s| s.parse::<f64>().expect("DEPTHS_MM") * 1e-3)
        .collect();
    let edge = args.get(7).is_some_and(|s| s == "edge");
    let min_chip = args
        .get(8)
        .map_or(0.0, |s| s.parse::<f64>().expect("MIN_CHIP_UM") * 1e-6);
    let pd = args
        .get(9)
        .filter(|s| s.as_str() != "-")
        .map(|s| s.parse::<f64>().expect("PD_N_PER_M"));
    let machine: MachineParams =
        from_node(&read_tree(&machine_text())).unwrap_or_else(|e| panic!("{}", e.describe("")));
    machine
        .validate()
        .unwrap_or_else(|e| panic!("machine file: {e}"));
    let mut p = CuttingSections {
        tool: machine.tool.clone(),
        material: machine.material,
        stock: machine.stock.clone(),
        cutting: machine.cutting.clone(),
        drilling: machine.drilling.clone(),
        spindle: machine.spindle.clone(),
        cutters: Default::default(),
    }
    .params()
    .expect("the machine's cutting parameters")
    .expect("cutting.enabled");
    p.stock = StockParams {
        min_m: [0.0, -0.01, -0.01],
        max_m: [0.1, 0.01, 0.01],
        cell_m: 5e-5,
    };
    if !edge {
        p.material.edge_kte_n_per_m = 0.0;
        p.material.edge_kre_n_per_m = 0.0;
    }
    if let Some(pd) = pd {
        p.material.process_damping_n_per_m = pd;
    }
    p.axial_force = false;
    p.min_chip_m = min_chip;
    p.drilling = None;
    p.spindle = None;
    let with_mode = |axis: usize, on: bool| {
        let mut c = machine.axes()[axis].compliance.clone();
        c.model = if on {
            ComplianceModel::Modal
        } else {
            ComplianceModel::None
        };
        c
    };
    let comp = [
        with_mode(0, axes.contains('x')),
        with_mode(1, axes.contains('y')),
        with_mode(2, false),
    ];
    let comp = [&comp[0], &comp[1], &comp[2]];
    let r = p.tool.radius();
    let a_e = a_d * 2.0 * r;
    let yc = if a_d >= 1.0 {
        0.0
    } else if up {
        p.stock.min_m[1] - r + a_e
    } else {
        p.stock.max_m[1] + r - a_e
    };
    let v = fz * 2.0 * rpm / 60.0;
    for b in depths {
        let secs = (0.09 / v).min(1.2);
        let n = (secs * SERVO) as usize;
        let (x0, z) = (-0.004, 0.01 - b);
        let mut cp = CuttingProcess::new(&p, comp, SERVO, &vec![rpm; n], [x0, yc, z]).unwrap();
        let mut q_max = [0.0f64; 2];
        for i in 0..n {
            let t = i as f64 / SERVO;
            let s = [x0 + v * t, yc, z];
            cp.tick(t, 1, rpm, &s, &[v, 0.0, 0.0], &s, &[v, 0.0, 0.0]);
            let q = cp.deflection();
            q_max[0] = q_max[0].max(q[0].abs());
            q_max[1] = q_max[1].max(q[1].abs());
            if std::env::var("TRACE").is_ok() && i % 250 == 0 {
                eprintln!("t {t:.3} q {:.2} {:.2} um", q[0] * 1e6, q[1] * 1e6);
            }
        }
        let ch = cp.summary().chatter;
        println!(
            "{axes} {rpm} rpm a/D {a_d} {} f_z {:.3} mm b {:.2} mm: chatter {} at {:.0} Hz, \
             non-harmonic RMS {:.2} µm, |q| up to {:.1} / {:.1} µm (X / Y)",
            if up { "up" } else { "down" },
            fz * 1e3,
            b * 1e3,
            ch.detected,
            ch.chatter_frequency_hz.unwrap_or(0.0),
            ch.nonharmonic_rms_m * 1e6,
            q_max[0] * 1e6,
            q_max[1] * 1e6
        );
    }
}
