//! What the timing examples share: the machine's axes from a parameter file, the
//! default tool and material of `cut_ticks`, and the CPU clocks.
// Each example uses a part of it.
#![allow(dead_code)]

use minimill_core::cutting::force::Material;
use minimill_core::cutting::monitor::MonitorParams;
use minimill_core::cutting::stock::StockParams;
use minimill_core::cutting::tool::{Tool, ToolStrength};
use minimill_core::cutting::CuttingParams;
use minimill_core::params::AxisParams;
use minimill_core::tree::{from_node, Node};

/// The three axes and the servo rate (Hz) from `text`: one `axis.key.path = value`
/// line per parameter (`x.motor.resistance_ohm = 1.33`, `servo_rate_hz = 5000`), as
/// `benchmarks/bench_axis.py`'s `params_text` writes them from `Machine.axis_dict`.
pub fn axes(text: &str) -> ([AxisParams; 3], f64) {
    let mut tree = Node::map();
    let mut rate = 5000.0;
    for line in text.lines().filter(|l| !l.trim().is_empty()) {
        let (k, v) = line.split_once('=').expect("key = value");
        let (k, v) = (k.trim(), v.trim());
        if k == "servo_rate_hz" {
            rate = v.parse().expect("servo_rate_hz");
        } else {
            tree.insert(k, Node::parse(v));
        }
    }
    let axis = |a: &str| -> AxisParams {
        let mut sub = Node::map();
        for (path, node) in tree.leaves() {
            if let Some(rest) = path.strip_prefix(&format!("{a}.")) {
                sub.insert(rest, node.clone());
            }
        }
        from_node(&sub).unwrap_or_else(|e| panic!("axis {a}: {}", e.describe("")))
    };
    ([axis("x"), axis("y"), axis("z")], rate)
}

/// The default machine's cutting (`python/minimill/config.py`, session 10: Ø6 mm
/// two-flute carbide at 20 mm stick-out, the aluminium's coefficients, 1 µm minimum
/// chip, axial force on, no drilling model, spindle held) on `stock`.
pub fn cutting_params(stock: StockParams) -> CuttingParams {
    CuttingParams {
        tool: Tool::new(6e-3, 2, 0.015).expect("tool"),
        material: Material {
            kt_n_per_m2: 767e6,
            kr_n_per_m2: 168.8e6,
            ka_n_per_m2: 222e6,
            edge_kte_n_per_m: 27.7e3,
            edge_kre_n_per_m: 26.6e3,
            edge_kae_n_per_m: 700.0,
            process_damping_n_per_m: 0.0,
        },
        stock,
        substeps_per_tooth: 40,
        strength: ToolStrength {
            stick_out_m: 0.02,
            youngs_modulus_pa: 600e9,
            rupture_strength_pa: 3e9,
            safety_factor: 2.0,
        },
        axial_force: true,
        min_chip_m: 1e-6,
        monitor: MonitorParams {
            window_s: 0.1,
            threshold_m: 5e-7,
            min_frequency_hz: 300.0,
            feed_ratio: 0.125,
        },
        drilling: None,
        spindle: None,
    }
}

/// CPU time of the calling thread, ns.
pub fn thread_cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or(0)
}

/// Time the process's threads now alive have spent on a CPU, ns (the first
/// field of each `/proc/self/task/*/schedstat`; 0 where there are none): the
/// figure that the other processes of a loaded machine do not inflate by
/// taking the CPU away. Taken while a job lives, it holds its other threads too.
pub fn cpu_ns() -> u64 {
    let Ok(tasks) = std::fs::read_dir("/proc/self/task") else {
        return 0;
    };
    tasks
        .filter_map(|t| std::fs::read_to_string(t.ok()?.path().join("schedstat")).ok())
        .filter_map(|s| s.split_whitespace().next()?.parse::<u64>().ok())
        .sum()
}

/// Print each row's median and every run: `NAME: MEDIAN UNIT WHAT (median of N; runs …)`,
/// with `prec` decimals.
pub fn print_medians(name: &str, unit: &str, prec: usize, rows: Vec<(&str, Vec<f64>)>) {
    for (what, v) in rows {
        let mut sorted = v.clone();
        sorted.sort_by(f64::total_cmp);
        let runs: Vec<String> = v.iter().map(|r| format!("{r:.prec$}")).collect();
        println!(
            "{name}: {:.prec$} {unit} {what} (median of {}; runs {})",
            sorted[v.len() / 2],
            v.len(),
            runs.join(", ")
        );
    }
}
