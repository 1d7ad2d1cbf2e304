//! The pure Rust loop of a three-axis job, timed without Python: ns per
//! axis-tick of [`JobSim::run_chunk`] on the machine given as text.
//!
//! Usage: `job_ticks PARAMS.txt [TICKS] [REPEATS] [STANDING]`. `PARAMS.txt` holds one
//! `axis.key.path = value` line per parameter (`x.motor.resistance_ohm = 1.33`,
//! `servo_rate_hz = 5000`), as `benchmarks/bench_axis.py` writes it from
//! `Machine.axis_dict`. The axes follow the sinusoidal ±20 mm back-and-forth
//! moves of that script (0.5, 0.65, 0.8 Hz around mid-travel), recording every
//! 1000th tick, in chunks of 10 000 ticks as `run_job` feeds them; the axes
//! named in `STANDING` (e.g. `yz`) stand at mid-travel instead, as the axes
//! between a raster's rows do (at rest, stuck in static friction). Prints the
//! median and every run, in ns per axis-tick, of the wall time and of the CPU
//! time of all the process's threads (the job runs X and Z on a second thread
//! unless `MINIMILL_THREADS=1`).

use minimill_core::job::{JobChunk, JobSim};
use std::time::Instant;

mod shared;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let text = std::fs::read_to_string(&args[1]).expect("read the parameter file");
    let n: usize = args.get(2).map_or(2_000_000, |s| s.parse().expect("ticks"));
    let repeats: usize = args.get(3).map_or(5, |s| s.parse().expect("repeats"));
    let standing = args.get(4).cloned().unwrap_or_default();
    let (params, rate) = shared::axes(&text);
    let mid: Vec<f64> = params
        .iter()
        .map(|p| 0.5 * (p.sled.min_limit_m + p.sled.max_limit_m))
        .collect();
    let w: Vec<f64> = [0.5, 0.65, 0.8]
        .iter()
        .map(|f| 2.0 * std::f64::consts::PI * f)
        .collect();
    let (mut pos, mut vel, mut acc) = (vec![0.0; 3 * n], vec![0.0; 3 * n], vec![0.0; 3 * n]);
    for k in 0..n {
        let t = k as f64 / rate;
        for a in 0..3 {
            if standing.contains(["x", "y", "z"][a]) {
                (pos[3 * k + a], vel[3 * k + a], acc[3 * k + a]) = (mid[a], 0.0, 0.0);
                continue;
            }
            let (s, c) = (w[a] * t).sin_cos();
            pos[3 * k + a] = mid[a] + 0.02 * s;
            vel[3 * k + a] = 0.02 * w[a] * c;
            acc[3 * k + a] = -0.02 * w[a] * w[a] * s;
        }
    }
    let path: Vec<f64> = params
        .iter()
        .map(|p| p.sled.min_limit_m)
        .chain(params.iter().map(|p| p.sled.max_limit_m))
        .collect();
    let path = [path[0], path[1], path[2], path[3], path[4], path[5]];
    let line = vec![1i32; n];
    let idx = vec![0i32; n];
    let (mut runs, mut cpu) = (Vec::new(), Vec::new());
    for _ in 0..repeats {
        let mut sim = JobSim::new(&params, rate, &path, n, 1000, 0, [pos[0], pos[1], pos[2]])
            .unwrap_or_else(|(a, e)| panic!("axis {a}: {e}"));
        let (t0, c0) = (Instant::now(), shared::cpu_ns());
        let mut k = 0;
        while k < n {
            let b = (k + 10_000).min(n);
            let c = JobChunk {
                ref_pos: &pos[3 * k..3 * b],
                ref_vel: &vel[3 * k..3 * b],
                ref_acc: &acc[3 * k..3 * b],
                line: &line[k..b],
                path_index: &idx[k..b],
                spindle_rpm: None,
                cutter: None,
            };
            sim.run_chunk(&c).expect("chunk");
            k = b;
        }
        let dt = t0.elapsed().as_secs_f64();
        let dc = (shared::cpu_ns() - c0) as f64 * 1e-9;
        assert!(sim.completed(), "{:?}", sim.faults());
        runs.push(dt / (3 * n) as f64 * 1e9);
        cpu.push(dc / (3 * n) as f64 * 1e9);
    }
    shared::print_medians(
        "job_ticks",
        "ns per axis-tick",
        1,
        vec![("wall", runs), ("on-CPU", cpu)],
    );
}
