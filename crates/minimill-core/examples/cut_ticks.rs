//! The cutting process alone, timed without Python and without the drives: CPU time of
//! the ticking thread per servo tick of [`CuttingProcess::tick`] on a raster finish, and
//! the height map's removal on its own.
//!
//! Usage: `cut_ticks [modal|rigid|stock] [TICKS] [REPEATS]`. The tool and material are
//! the default machine's (`python/minimill/config.py`, session 10: Ø6 mm two-flute
//! carbide, its bending mode 5.863 N/µm, 1.237 g, 3.406 N·s/m on X and Y for `modal`,
//! none for `rigid`; the aluminium's coefficients; 0.05 mm cells; 1 µm minimum chip;
//! axial force on; no drilling model, spindle held), S10000 M3 at the 5 kHz servo. The
//! sleds are prescribed (no servo): rows along X at 0.3 mm depth, 10 mm/s (F600), 0.5 mm
//! step-over, as `bench_cutting.py --side-by-side`'s pocket. Each repeat starts a fresh
//! process (uncut stock) and prints nothing until the end: the median and every repeat
//! in ns a tick of the ticking thread's CPU time (`/proc/thread-self/schedstat`, so the
//! chatter monitor's worker thread and the time spent waiting for a CPU on a loaded
//! machine are not in it; take the minimum there). `stock` times
//! `Stock::remove_disk_after` along four such rows at a quarter cell a call (the tick's
//! removal), with ±1 µm of jitter in Y (the rows after the first over the floor the one
//! before cut), and prints the removed volume, its bits and a hash of the map (to check
//! a change to the removal for bit identity).
//!
//! Build: `cargo build --release -p minimill-core --example cut_ticks` (≈ 30 s after a
//! change to the core, against ≈ 6 min for the Python extension).

use minimill_core::cutting::stock::{Stock, StockParams};
use minimill_core::cutting::{CuttingParams, CuttingProcess};
use minimill_core::params::{ComplianceModel, ComplianceParams};

mod shared;

const SERVO_HZ: f64 = 5000.0;
const RPM: f64 = 10_000.0;
/// Feed, m/s; depth of the rows, m; step-over, m; row length, m.
const FEED: f64 = 0.01;
const DEPTH: f64 = 3e-4;
const STEP_OVER: f64 = 5e-4;
const ROW: f64 = 0.06;

fn stock() -> StockParams {
    StockParams {
        min_m: [0.0, 0.0, -0.02],
        max_m: [0.06, 0.05, 0.0],
        cell_m: 5e-5,
    }
}

fn params() -> CuttingParams {
    shared::cutting_params(stock())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let what = args.get(1).map_or("modal", String::as_str);
    let ticks: usize = args.get(2).map_or(300_000, |s| s.parse().expect("TICKS"));
    let repeats: usize = args.get(3).map_or(5, |s| s.parse().expect("REPEATS"));
    let mut ns: Vec<f64> = match what {
        "stock" => (0..repeats).map(|_| removal_run()).collect(),
        "modal" | "rigid" => (0..repeats)
            .map(|_| tick_run(what == "modal", ticks))
            .collect(),
        _ => panic!("usage: cut_ticks [modal|rigid|stock] [TICKS] [REPEATS]"),
    };
    let all = ns.clone();
    ns.sort_by(f64::total_cmp);
    let unit = if what == "stock" { "removal" } else { "tick" };
    println!(
        "{what}: ns a {unit} (ticking thread's CPU) median {:.0} min {:.0} all {:?}",
        ns[ns.len() / 2],
        ns[0],
        all.iter().map(|v| v.round()).collect::<Vec<_>>()
    );
}

/// One run of `ticks` ticks from an uncut stock; ns a tick.
fn tick_run(modal: bool, ticks: usize) -> f64 {
    let mode = ComplianceParams {
        model: ComplianceModel::Modal,
        stiffness_n_per_m: 5.863e6,
        damping_n_s_per_m: 3.406,
        mass_kg: 1.237e-3,
    };
    let rigid = ComplianceParams {
        model: ComplianceModel::None,
        stiffness_n_per_m: 0.0,
        damping_n_s_per_m: 0.0,
        mass_kg: 0.0,
    };
    let xy = if modal { &mode } else { &rigid };
    let mut c = CuttingProcess::new(&params(), [xy, xy, &rigid], SERVO_HZ, &[RPM], start())
        .expect("cutting process");
    let c0 = shared::thread_cpu_ns() as f64;
    let forces = run(&mut c, ticks);
    let ns = (shared::thread_cpu_ns() as f64 - c0) / ticks as f64;
    let s = c.summary();
    eprintln!(
        "{} sub-steps a tick, removed {:.3} mm³, chatter {}, vibration {:.2} µm; \
         hash of the tick forces {forces:016x}",
        s.substeps_per_tick,
        s.removed_volume_m3 * 1e9,
        s.chatter.detected,
        s.chatter.amplitude_m * 1e6
    );
    ns
}

fn start() -> [f64; 3] {
    [0.0, 0.005, -DEPTH]
}

/// The ticks, compiled for AVX2 where the CPU has it, as the job's tick loop is
/// (`JobSim::ticks_avx2`: the cutting tick is inlined into it). Returns a hash of
/// the tick forces' bits (a change that claims bit identity keeps it).
fn run(c: &mut CuttingProcess, ticks: usize) -> u64 {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { run_avx2(c, ticks) };
    }
    run_in(c, ticks)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn run_avx2(c: &mut CuttingProcess, ticks: usize) -> u64 {
    run_in(c, ticks)
}

#[inline(always)]
fn run_in(c: &mut CuttingProcess, ticks: usize) -> u64 {
    let mut hash = 0u64;
    let ts = 1.0 / SERVO_HZ;
    let [mut x, mut y, z] = start();
    let (mut dir, mut row_left, mut step_left) = (1.0, ROW, 0.0);
    for k in 0..ticks {
        // Through memory: the register move that builds `[dir·FEED, 0]` here otherwise
        // (VEX `vmovq xmm, xmm`, 66 0F D6) is one valgrind 3.19 cannot decode, and the
        // instruction counts of `valgrind --tool=callgrind` are how a change to the tick
        // is measured on a noisy machine.
        let vel = std::hint::black_box(if step_left > 0.0 {
            [0.0, FEED, 0.0]
        } else {
            [dir * FEED, 0.0, 0.0]
        });
        let pos = [x, y, z];
        let f = c.tick(k as f64 * ts, 1, RPM, &pos, &vel, &pos, &vel);
        for v in f {
            hash = hash.rotate_left(7) ^ v.to_bits();
        }
        x += vel[0] * ts;
        y += vel[1] * ts;
        if step_left > 0.0 {
            step_left -= FEED * ts;
            if step_left <= 0.0 {
                dir = -dir;
                row_left = ROW;
            }
        } else {
            row_left -= FEED * ts;
            if row_left <= 0.0 {
                step_left = STEP_OVER;
            }
        }
    }
    hash
}

/// The removal along four rows at a quarter cell a call; ns a removal.
fn removal_run() -> f64 {
    let mut st = Stock::new(&stock()).expect("stock");
    let (r, z) = (3e-3, -DEPTH);
    let mut prev = [0.0, 0.005, z];
    st.remove_disk(prev[0], prev[1], r, z);
    let (mut seed, mut calls) = (0u64, 0usize);
    let c0 = shared::thread_cpu_ns() as f64;
    for row in 0..4 {
        let y0 = 0.005 + row as f64 * STEP_OVER;
        let mut x = 0.0;
        while x < 0.05 {
            x += 12.5e-6;
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let jitter = ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2e-6;
            let q = [x, y0 + jitter, z];
            st.remove_disk_after(prev, q[0], q[1], r, q[2]);
            prev = q;
            calls += 1;
        }
    }
    let ns = (shared::thread_cpu_ns() as f64 - c0) / calls as f64;
    let hash = st.view().top_m.iter().fold(0u64, |h, t| {
        h.wrapping_mul(31).wrapping_add(u64::from(t.to_bits()))
    });
    eprintln!(
        "removed {:.6} mm³ (bits {:016x}), map hash {hash:016x}",
        st.removed_volume_m3() * 1e9,
        st.removed_volume_m3().to_bits()
    );
    ns
}
