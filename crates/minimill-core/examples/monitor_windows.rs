//! The chatter monitor alone ([`Monitor::push`] and its windows' analysis), timed on
//! a synthetic stream shaped like the six-minute pocket job's: 45 kHz (nine samples a
//! 200 µs servo tick), the default detector (`shared::cutting_params`: 0.1 s windows,
//! so 8192 samples), S10000 on two teeth, lines of 10 ms to 0.6 s, the feed per
//! tooth ramping at each line's start, air moves between some lines, a stretch at
//! another speed, a stretch that keeps losing contact and stretches of growing
//! chatter. It prints the thread's CPU time per sample (median of the repeats) and
//! a hash of the report and every window's figures to the bit, so that a change to
//! the monitor can be checked for bit identity and timed against the old build.
//!
//! Usage: `monitor_windows [SECONDS] [REPEATS] [make|fft]` (default 60 s of stream, 5
//! repeats; `make`: only make the stream, for the counts to take off; `fft`: time
//! `Fft::forward_bit_reversed` of the window's 8192 points alone, 2000 a repeat). For
//! instruction counts: `perf stat -e instructions:u monitor_windows 60 1`, less
//! those of `monitor_windows 60 1 make`.
//!
//! Build: `cargo build --release -p minimill-core --example monitor_windows`.

use minimill_core::cutting::monitor::{LineWindow, Monitor};
use minimill_core::cutting::spectrum::Fft;
use std::f64::consts::PI;

mod shared;

const FS: f64 = 45_000.0;
const PER_TICK: usize = 9;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let secs: f64 = args.get(1).map_or(60.0, |s| s.parse().expect("SECONDS"));
    let repeats: usize = args.get(2).map_or(5, |s| s.parse().expect("REPEATS"));
    if args.get(3).is_some_and(|a| a == "fft") {
        return fft_alone(repeats);
    }
    if args.get(3).is_some_and(|a| a == "make") {
        for _ in 0..repeats {
            run(secs, false);
        }
        return;
    }
    let mut ns = Vec::new();
    let mut summary = String::new();
    for _ in 0..repeats {
        let (samples, pushing, s) = run(secs, true);
        ns.push(pushing as f64 / samples as f64);
        summary = s;
    }
    println!("{summary}");
    shared::print_medians(
        "monitor_windows",
        "ns",
        2,
        vec![("a sample pushed (thread CPU)", ns)],
    );
}

/// Time [`Fft::forward_bit_reversed`] (the stages without the permutation) on 8192 points, 2000 transforms a repeat; prints µs a transform.
fn fft_alone(repeats: usize) {
    let n = 8192;
    let fft = Fft::new(n);
    let x: Vec<f64> = (0..n).map(|k| (k as f64 * 0.37).sin()).collect();
    let (mut re, mut im) = (x.clone(), vec![0.0; n]);
    let mut us = Vec::new();
    let mut check = 0.0;
    for _ in 0..repeats {
        let t0 = thread_cpu_ns();
        for _ in 0..2000 {
            re.copy_from_slice(&x);
            im.fill(0.0);
            fft.forward_bit_reversed(&mut re, &mut im);
            check += re[5];
        }
        us.push((thread_cpu_ns() - t0) as f64 / 2000.0 / 1000.0);
    }
    println!("check {check:e}");
    shared::print_medians("monitor_windows fft", "us", 2, vec![("a transform", us)]);
}

/// One sample of the stream: (t, line, v, cutting, f_tp, fz).
type Sample = (f64, i32, [f64; 2], bool, f64, f64);

/// Samples made and pushed at a time: the worker's batches (`monitor_feed::BATCH`),
/// so that the samples are read from the cache as the worker reads them.
const BATCH: usize = 8192;

/// Push `secs` of the stream into a fresh monitor, a batch at a time (`push`
/// false: only make the batches); the samples, the thread's CPU time spent pushing
/// them, ns (each batch timed, its making not), and the summary line. Not
/// inlined: a profile tells it from the stream's making.
#[inline(never)]
fn run(secs: f64, push: bool) -> (usize, u64, String) {
    let p = shared::cutting_params(minimill_core::cutting::stock::StockParams {
        min_m: [0.0; 3],
        max_m: [1e-3; 3],
        cell_m: 1e-4,
    })
    .monitor;
    let mut m = Monitor::new(p, FS);
    let mut hash = Fnv::default();
    let mut windows = 0usize;
    let mut stream = Stream::new(secs);
    let mut batch = Vec::with_capacity(BATCH);
    let (mut samples, mut pushing) = (0, 0);
    while stream.fill(&mut batch) {
        samples += batch.len();
        if !push {
            continue;
        }
        let t0 = thread_cpu_ns();
        for &(t, line, v, cutting, f_tp, fz) in &batch {
            m.push(t, line, v, cutting, f_tp, fz);
            m.take_windows(|w: &LineWindow| {
                windows += 1;
                hash.add(w.line as u64);
                hash.add(w.rms_m.to_bits());
                hash.add(u64::from(w.flagged) << 1 | u64::from(w.centred));
            });
        }
        pushing += thread_cpu_ns() - t0;
    }
    let r = m.report();
    for x in [
        r.amplitude_m,
        r.nonharmonic_rms_m,
        r.dominant_frequency_hz.unwrap_or(-1.0),
        r.chatter_frequency_hz.unwrap_or(-1.0),
        r.tooth_passing_hz.unwrap_or(-1.0),
        r.nonharmonic_fraction,
        r.level_m,
        r.feed_per_tooth_m,
        r.start_time_s.unwrap_or(-1.0),
    ] {
        hash.add(x.to_bits());
    }
    hash.add(r.windows as u64);
    hash.add(u64::from(r.detected));
    hash.add(r.start_line.unwrap_or(-1) as u64);
    let s = format!(
        "{samples} samples, {} windows analysed ({windows} line entries), detected {} at {:?} \
         line {:?}, hash {:016x}",
        r.windows, r.detected, r.start_time_s, r.start_line, hash.0
    );
    (samples, pushing, s)
}

/// `struct timespec` of Linux on 64-bit targets.
#[repr(C)]
struct Timespec {
    sec: i64,
    nsec: i64,
}

extern "C" {
    fn clock_gettime(clock: i32, ts: *mut Timespec) -> i32;
}

/// The calling thread's CPU time, ns, to the nanosecond (`CLOCK_THREAD_CPUTIME_ID`:
/// `shared::thread_cpu_ns` reads the scheduler's figure, brought up to date only
/// at its ticks, too coarse for a batch of a quarter of a millisecond).
fn thread_cpu_ns() -> u64 {
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut ts = Timespec { sec: 0, nsec: 0 };
    // SAFETY: `clock_gettime` writes one `struct timespec` (two 64-bit fields on
    // x86_64 and aarch64 Linux, `Timespec`'s layout) through a valid pointer.
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime");
    ts.sec as u64 * 1_000_000_000 + ts.nsec as u64
}

/// FNV-1a over 64-bit words.
struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    fn add(&mut self, x: u64) {
        for b in x.to_le_bytes() {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
}

/// The job-like stream (see the module documentation), a batch at a time.
struct Stream {
    rng: minimill_core::rng::Rng,
    tick: usize,
    ticks: usize,
    line: i32,
    /// Ticks left on the line, ticks since it began, its air move's ticks.
    left: usize,
    since_line: usize,
    air: usize,
    /// What happens on the line (0–9: see [`Stream::tick`]).
    kind: u32,
}

impl Stream {
    /// `secs` of the stream.
    fn new(secs: f64) -> Self {
        Stream {
            rng: minimill_core::rng::Rng::new(0x9e37_79b9_7f4a_7c15),
            tick: 0,
            ticks: (secs * FS / PER_TICK as f64) as usize,
            line: 10,
            left: 0,
            since_line: 0,
            air: 0,
            kind: 0,
        }
    }

    /// The next ticks' samples into `out` (emptied first), about a batch of them;
    /// false at the end.
    fn fill(&mut self, out: &mut Vec<Sample>) -> bool {
        out.clear();
        while out.len() + PER_TICK <= BATCH && self.tick < self.ticks {
            self.tick(out);
        }
        !out.is_empty()
    }

    /// One tick's nine samples (not inlined: a profile tells it from the pushing).
    #[inline(never)]
    fn tick(&mut self, out: &mut Vec<Sample>) {
        let rng = &mut self.rng;
        if self.left == 0 {
            self.line += 1;
            // 10 ms to 0.6 s a line (50 to 3000 ticks), an air move before a fifth.
            self.left = 50 + (rng.uniform_open() * 2950.0) as usize;
            self.since_line = 0;
            self.air = if rng.uniform_open() < 0.2 {
                (rng.uniform_open() * 1000.0) as usize
            } else {
                0
            };
            self.kind = (rng.uniform_open() * 10.0) as u32;
        }
        self.left -= 1;
        self.since_line += 1;
        let (tick, since_line, kind) = (self.tick, self.since_line, self.kind);
        self.tick += 1;
        let tt = tick as f64 * PER_TICK as f64 / FS;
        // Another speed on kind 9, S10000 otherwise.
        let rpm = if kind == 9 { 8000.0 } else { 10_000.0 };
        let f_tp = 2.0 * rpm / 60.0;
        // The feed ramps up over the line's first 250 ticks (50 ms), then cruises.
        let ramp = (since_line as f64 / 250.0).min(1.0);
        let fz = 0.01 * ramp / f_tp;
        let in_air = since_line <= self.air;
        // Kind 8 keeps losing contact: in for 20 ms, out for 4 ms.
        let bursty = kind == 8 && (tt * 1000.0) % 24.0 >= 20.0;
        let cutting = !in_air && !bursty && ramp > 0.0;
        for s in 0..PER_TICK {
            let t = (tick * PER_TICK + s) as f64 / FS;
            let w = 2.0 * PI * f_tp * t;
            let mut v = [
                3e-6 * w.sin() + 1e-6 * (2.0 * w).cos() + 4e-6,
                2e-6 * (3.0 * w).sin() + 1e-7 * t,
            ];
            // The mode rings at 922 Hz after each entry, and noise.
            let ring = 5e-6 * (-60.0 * since_line as f64 / 5000.0).exp();
            let wm = 2.0 * PI * 922.0 * t;
            v[0] += ring * wm.cos() + 2e-7 * (rng.uniform_open() - 0.5);
            v[1] += ring * wm.sin() + 2e-7 * (rng.uniform_open() - 0.5);
            // Kinds 6 and 8 chatter: a tone growing to 8 µm at 1100 Hz.
            if kind == 6 || kind == 8 {
                let a = (1e-8 * (30.0 * since_line as f64 / 5000.0).exp()).min(8e-6);
                let wc = 2.0 * PI * 1100.0 * t;
                v[0] += a * wc.sin();
                v[1] += a * wc.cos();
            }
            if in_air {
                v = [
                    1e-8 * (rng.uniform_open() - 0.5),
                    1e-8 * (rng.uniform_open() - 0.5),
                ];
            }
            out.push((t, self.line, v, cutting, f_tp, fz));
        }
    }
}
