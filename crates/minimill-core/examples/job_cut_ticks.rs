//! A job with cutting, timed without Python: [`JobSim::run_chunk`] with the cutting
//! process on the default machine's axes (the drives, the Ø6 mm tool's mode as the
//! machine file sets it), the wall time and the CPU time of the ticking thread and
//! of the whole process per servo tick.
//!
//! Usage: `job_cut_ticks PARAMS.txt [TICKS] [REPEATS]`. `PARAMS.txt` as for
//! `job_ticks` (`benchmarks/bench_axis.py`'s `params_text(Machine.default())` writes
//! the default machine's). The setpoints are `cut_ticks`' raster (rows along X at 10 mm/s,
//! 0.5 mm step-over, 0.3 mm deep, S10000 M3, the default tool and material of
//! that example, cutter length 0) from the middle of the travel, fed in chunks of
//! 500 ticks as the binding's `feed` runs them (0.1 s with cutting), recorded at
//! 1 kHz. Prints the median and every run in ns a tick: wall, the ticking (calling)
//! thread's CPU, and all the process's threads' CPU while the job lives (the
//! chatter monitor's worker too, unless `MINIMILL_THREADS=1`), with a hash of the
//! recording and the metrics for bit-identity checks. Against `cut_ticks` it holds
//! what the job adds around the cutting tick: the drives under the cutting force,
//! the sleds' real motion (following error) under the tool, the bookkeeping.
//!
//! Build: `cargo build --release -p minimill-core --example job_cut_ticks`.

use minimill_core::cutting::stock::StockParams;
use minimill_core::cutting::tool::Cutter;
use minimill_core::cutting::{CuttingParams, RpmRange};
use minimill_core::job::{JobChunk, JobSim};
use std::time::Instant;

mod shared;

const RPM: f64 = 10_000.0;
const FEED: f64 = 0.01;
const DEPTH: f64 = 3e-4;
const STEP_OVER: f64 = 5e-4;
const ROW: f64 = 0.06;
const CHUNK: usize = 500;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let text = std::fs::read_to_string(&args[1]).expect("read the parameter file");
    let n: usize = args.get(2).map_or(300_000, |s| s.parse().expect("ticks"));
    let repeats: usize = args.get(3).map_or(3, |s| s.parse().expect("repeats"));
    let (params, rate) = shared::axes(&text);
    let mid: Vec<f64> = params
        .iter()
        .map(|p| 0.5 * (p.sled.min_limit_m + p.sled.max_limit_m))
        .collect();
    let origin = [mid[0] - 0.03, mid[1] - 0.02, mid[2]];
    let ts = 1.0 / rate;
    // The raster's setpoints and its polyline (a vertex at every turn).
    let (mut pos, mut vel) = (vec![0.0; 3 * n], vec![0.0; 3 * n]);
    let acc = vec![0.0; 3 * n];
    let mut path = origin.to_vec();
    let mut idx = vec![0i32; n];
    let [mut x, mut y, z] = origin;
    let (mut dir, mut row_left, mut step_left) = (1.0, ROW, 0.0);
    for k in 0..n {
        let v = if step_left > 0.0 {
            [0.0, FEED, 0.0]
        } else {
            [dir * FEED, 0.0, 0.0]
        };
        pos[3 * k..3 * k + 3].copy_from_slice(&[x, y, z]);
        vel[3 * k..3 * k + 3].copy_from_slice(&v);
        idx[k] = (path.len() / 3 - 1) as i32;
        x += v[0] * ts;
        y += v[1] * ts;
        let turn = if step_left > 0.0 {
            step_left -= FEED * ts;
            let t = step_left <= 0.0;
            if t {
                dir = -dir;
                row_left = ROW;
            }
            t
        } else {
            row_left -= FEED * ts;
            let t = row_left <= 0.0;
            if t {
                step_left = STEP_OVER;
            }
            t
        };
        if turn {
            path.extend_from_slice(&[x, y, z]);
        }
    }
    path.extend_from_slice(&[x, y, z]);
    let line = vec![1i32; n];
    let rpm = vec![RPM; n];
    let cp = cutting(origin);
    let cutter = Cutter {
        tool: cp.tool,
        strength: cp.strength,
        length_m: 0.0,
    };
    let (mut wall, mut main, mut all) = (Vec::new(), Vec::new(), Vec::new());
    let mut hash = 0u64;
    for _ in 0..repeats {
        let mut sim = JobSim::new(&params, rate, &path, n, 5, 0, origin)
            .unwrap_or_else(|(a, e)| panic!("axis {a}: {e}"));
        sim.set_cutting(&cp, &[cutter], &params, RpmRange::of(&rpm).expect("rpm"))
            .expect("cutting");
        let (t0, m0, c0) = (Instant::now(), shared::thread_cpu_ns(), shared::cpu_ns());
        let mut k = 0;
        while k < n {
            let b = (k + CHUNK).min(n);
            let c = JobChunk {
                ref_pos: &pos[3 * k..3 * b],
                ref_vel: &vel[3 * k..3 * b],
                ref_acc: &acc[3 * k..3 * b],
                line: &line[k..b],
                path_index: &idx[k..b],
                spindle_rpm: Some(&rpm[k..b]),
                cutter: None,
            };
            sim.run_chunk(&c).expect("chunk");
            k = b;
        }
        let dt = t0.elapsed().as_secs_f64() * 1e9;
        let (dm, dc) = (
            (shared::thread_cpu_ns() - m0) as f64,
            (shared::cpu_ns() - c0) as f64,
        );
        assert!(sim.completed(), "{:?}", sim.faults());
        wall.push(dt / n as f64);
        main.push(dm / n as f64);
        all.push(dc / n as f64);
        let r = sim.recording();
        hash = [&r.actual, &r.contour_error, &r.cutting_force, &r.current]
            .iter()
            .flat_map(|v| v.iter())
            .fold(0u64, |h, v| h.rotate_left(7) ^ v.to_bits());
        let m = format!("{:?}{:?}", sim.metrics(), sim.max_drives_contour_error());
        hash ^= m
            .bytes()
            .fold(0u64, |h, b| h.wrapping_mul(31).wrapping_add(b.into()));
    }
    eprintln!("hash of the recording and metrics {hash:016x}");
    shared::print_medians(
        "job_cut_ticks",
        "ns a tick",
        0,
        vec![
            ("wall", wall),
            ("ticking thread CPU", main),
            ("all threads CPU", all),
        ],
    );
}

/// `cut_ticks`' cutting parameters, the stock under the raster from `origin`
/// (the tool tip 0.3 mm below its top).
fn cutting(origin: [f64; 3]) -> CuttingParams {
    shared::cutting_params(StockParams {
        min_m: [origin[0], origin[1] - 0.005, origin[2] - 0.02],
        max_m: [origin[0] + 0.06, origin[1] + 0.045, origin[2] + DEPTH],
        cell_m: 5e-5,
    })
}
