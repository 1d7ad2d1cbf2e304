//! Feeding a job from its motion plan: each call samples the plan's ticks
//! `start..stop` into buffers of its own (reused call after call) and runs
//! them. Without cutting, while the calling thread waits for the second
//! thread's X and Z pass ([`super::JobSim::contour_behind`]) it samples the
//! chunk that the next call will most likely ask for — the same length
//! right after this one, as `run_job` feeds a plan — so that the sampling
//! leaves the chunk's critical path. A next call for another range samples
//! it afresh; the ticks are the same either way, since a tick's setpoint
//! does not depend on the piece it is sampled in
//! ([`MotionSampler::sample`]).
//!
//! With cutting the ticks stay on the calling thread, busy throughout, and the
//! second thread is idle: the next chunk is sampled there, beside the ticks
//! ([`PlanFeed::run_beside`], [`JobSim::beside`]), and the caller spreads its
//! per-move spindle speeds and cutters over the chunk's moves. (Session 17, the
//! six-minute raster pocket with cutting, 2 s chunks: the ticking thread's CPU
//! 0.952, 0.997 and 0.986 of before, pairwise medians of three sets of 9
//! interleaved runs on a loaded host — the sampling was ≈ 1.5 % of that thread,
//! and each chunk had fresh buffers.)

use super::{JobChunk, JobSim};
use crate::error::Result;
use crate::motion_sampling::{MotionSampler, SamplesOut};

/// Ticks sampled ahead at a time, while waiting (≈ 5–10 µs of sampling:
/// about a third of the helper's publication interval).
const AHEAD_PIECE: usize = 512;

/// One chunk's sampled setpoints, (m, 3) arrays flat row-major.
#[derive(Debug, Default)]
struct Samples {
    t: Vec<f64>,
    pos: Vec<f64>,
    vel: Vec<f64>,
    acc: Vec<f64>,
    line: Vec<i32>,
    move_index: Vec<i32>,
    path_index: Vec<i32>,
    /// Whether the setpoints (`pos`, `vel`, `acc`) were found finite, in full,
    /// on the thread that sampled them ahead ([`Later::check_finite`]).
    finite: bool,
}

impl Samples {
    /// `m` ticks of room (zeroed only where the buffers grow).
    fn resize(&mut self, m: usize) {
        self.t.resize(m, 0.0);
        for v in [&mut self.pos, &mut self.vel, &mut self.acc] {
            v.resize(3 * m, 0.0);
        }
        for v in [&mut self.line, &mut self.move_index, &mut self.path_index] {
            v.resize(m, 0);
        }
    }

    /// Ticks `a..b` of the buffers as the sampler's output.
    fn out(&mut self, a: usize, b: usize) -> SamplesOut<'_> {
        SamplesOut {
            t: &mut self.t[a..b],
            pos: &mut self.pos[3 * a..3 * b],
            vel: &mut self.vel[3 * a..3 * b],
            acc: &mut self.acc[3 * a..3 * b],
            line: &mut self.line[a..b],
            move_index: &mut self.move_index[a..b],
            path_index: &mut self.path_index[a..b],
        }
    }

    fn chunk(&self) -> JobChunk<'_> {
        JobChunk {
            ref_pos: &self.pos,
            ref_vel: &self.vel,
            ref_acc: &self.acc,
            line: &self.line,
            path_index: &self.path_index,
            spindle_rpm: None,
            cutter: None,
        }
    }
}

/// The chunk sampled ahead: plan ticks `start..stop`, the first `done` of them.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Ahead {
    start: usize,
    stop: usize,
    done: usize,
}

/// The next chunk's buffers and how far it is sampled.
#[derive(Debug, Default)]
struct Later {
    buf: Samples,
    ahead: Option<Ahead>,
}

impl Later {
    /// Sample the next [`AHEAD_PIECE`] ticks of the chunk ahead; false once
    /// it is complete (or there is none).
    fn piece(&mut self, sampler: &MotionSampler) -> bool {
        let Some(a) = self.ahead.as_mut() else {
            return false;
        };
        let m = a.stop - a.start;
        let (b, e) = (a.done, (a.done + AHEAD_PIECE).min(m));
        if b >= e {
            return false;
        }
        if sampler.sample(a.start + b, self.buf.out(b, e)).is_err() {
            // Sampled afresh (and the error reported) by the next call.
            self.ahead = None;
            return false;
        }
        a.done = e;
        e < m
    }

    /// Beside the ticks, once the chunk ahead is sampled: whether its setpoints
    /// are finite ([`super::all_finite`], [`JobSim::check_chunk_finite`]), here,
    /// where they were just written, rather than in the ticking thread's check.
    fn check_finite(&mut self) {
        let b = &mut self.buf;
        b.finite = self.ahead.is_some_and(|a| a.done == a.stop - a.start)
            && [&b.pos, &b.vel, &b.acc]
                .iter()
                .all(|v| super::all_finite(v));
    }
}

/// A job's feed from its plan (see the module doc).
#[derive(Debug, Default)]
pub struct PlanFeed {
    now: Samples,
    later: Later,
}

impl PlanFeed {
    /// Sample the plan's ticks `start..stop` (`stop ≤ sampler.n_samples()`,
    /// at most [`crate::motion_sampling::MAX_TICKS`]) and run them on `sim`
    /// ([`JobSim::run_chunk`], for a job without cutting); returns the ticks
    /// run. `moves(move_index)` checks the chunk's moves first (the caller's
    /// per-move columns cover them).
    pub fn feed(
        &mut self,
        sim: &mut JobSim,
        sampler: &MotionSampler,
        start: usize,
        stop: usize,
        moves: impl Fn(&[i32]) -> Result<()>,
    ) -> Result<usize> {
        self.sample(sampler, start, stop)?;
        moves(&self.now.move_index)?;
        let Self { now, later } = self;
        sim.run_chunk_idle(&now.chunk(), &mut || later.piece(sampler))
    }

    /// The plan's ticks `start..stop` into this feed's buffers (as [`PlanFeed::feed`]
    /// takes them: sampled ahead by the call before if it guessed this range, else
    /// sampled now), and the next chunk of the same length, if the plan has one, set
    /// to be sampled ahead.
    pub fn sample(&mut self, sampler: &MotionSampler, start: usize, stop: usize) -> Result<()> {
        let m = stop.saturating_sub(start);
        match self.later.ahead.take() {
            Some(a) if a.start == start && a.stop == stop => {
                std::mem::swap(&mut self.now, &mut self.later.buf);
                if a.done < m {
                    self.now.finite = false;
                    sampler.sample(start + a.done, self.now.out(a.done, m))?;
                }
            }
            _ => {
                self.now.finite = false;
                self.now.resize(m);
                sampler.sample(start, self.now.out(0, m))?;
            }
        }
        let next_stop = stop.saturating_add(m).min(sampler.n_samples());
        if next_stop > stop {
            self.later.buf.resize(next_stop - stop);
            self.later.buf.finite = false;
            self.later.ahead = Some(Ahead {
                start: stop,
                stop: next_stop,
                done: 0,
            });
        }
        Ok(())
    }

    /// A job with cutting: `run(sim, chunk, move_index, finite)` on the ticks
    /// [`PlanFeed::sample`] took (the chunk without spindle speeds and cutters,
    /// which the caller spreads from its per-move columns over `move_index`), here,
    /// while the job's second thread samples the next chunk ahead
    /// ([`JobSim::beside`]) and checks that its setpoints are finite: the ticking
    /// thread then never samples the plan but for the first chunk (and one the call
    /// before did not guess, or that the second thread did not take), and `finite`
    /// says when it need not check the setpoints' values
    /// ([`JobSim::check_chunk_finite`]).
    pub fn run_beside<R>(
        &mut self,
        sim: &mut JobSim,
        sampler: &MotionSampler,
        run: impl FnOnce(&mut JobSim, &JobChunk<'_>, &[i32], bool) -> R,
    ) -> R {
        let Self { now, later } = self;
        sim.beside(
            || {
                while later.piece(sampler) {}
                later.check_finite();
            },
            |sim| run(sim, &now.chunk(), &now.move_index, now.finite),
        )
    }
}

/// The plan feed against the sampler's whole output run on the serial tick:
/// a line of the paper's axes, fed in chunks whose next one was sampled ahead
/// in full, in part or not at all, or is another range than the one sampled
/// ahead — on the two threads and on one — gives the same recording,
/// metrics, faults and contour error to the bit.
#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion_sampling::{ArcsIn, PlanIn, ProfileIn, SegmentsIn};
    use crate::params::fixtures;

    const RATE: f64 = 5000.0;

    /// A 30 mm line in X, Y and Z from rest to rest (2 m/s², 0.05 m/s).
    fn sampler() -> (MotionSampler, [f64; 6]) {
        let (acc, vc, len): (f64, f64, f64) = (2.0, 0.05, 0.03);
        let ta = vc / acc;
        let da = 0.5 * acc * ta * ta;
        let total = 2.0 * ta + (len - 2.0 * da) / vc;
        let u = [0.6, 0.0, 0.8];
        let p0 = [0.04, 0.05, 0.03];
        let p1 = [p0[0] + u[0] * len, p0[1], p0[2] + u[2] * len];
        let plan = PlanIn {
            servo_rate_hz: RATE,
            t_end: &[total],
            segments: SegmentsIn {
                kind: &[0],
                length: &[len],
                p0: &p0,
                p1: &p1,
                u: &u,
                line: &[7],
                move_index: &[0],
                path_fixed: &[0],
                path_base: &[0],
                path_chords: &[1],
                path_points: 2,
            },
            arcs: ArcsIn {
                seg: &[],
                perm: &[],
                center: &[],
                r0: &[],
                dr: &[],
                phi0: &[],
                dphi: &[],
                h0: &[],
                dh: &[],
            },
            profile: ProfileIn::Trapezoid {
                t_start: &[0.0],
                duration: &[total],
                accel: &[acc],
                v_entry: &[0.0],
                v_cruise: &[vc],
                v_exit: &[0.0],
                t_acc: &[ta],
                t_dec: &[ta],
                d_acc: &[da],
            },
        };
        let path = [p0[0], p0[1], p0[2], p1[0], p1[1], p1[2]];
        (MotionSampler::new(&plan).unwrap(), path)
    }

    fn sim(s: &MotionSampler, path: &[f64; 6]) -> JobSim {
        let mut x0 = Samples::default();
        x0.resize(1);
        s.sample(0, x0.out(0, 1)).unwrap();
        let p = fixtures::axis();
        let p3 = [p.clone(), p.clone(), p];
        let start = [x0.pos[0], x0.pos[1], x0.pos[2]];
        JobSim::new(&p3, RATE, path, s.n_samples(), 3, 5, start).unwrap()
    }

    /// Everything the job reports, as text (each f64 in its shortest
    /// round-trip form: equal text is equal bits).
    fn report(j: &JobSim) -> String {
        format!(
            "{:?} {:?} {:?} {:?} {:?} {}",
            j.recording(),
            j.metrics(),
            j.faults(),
            j.max_contour_error(),
            j.ticks_done(),
            j.completed()
        )
    }

    #[test]
    fn the_feed_equals_the_serial_tick_on_the_sampled_plan() {
        let (s, path) = sampler();
        let n = s.n_samples();
        assert!(n > 3000, "{n}");
        let mut all = Samples::default();
        all.resize(n);
        s.sample(0, all.out(0, n)).unwrap();
        let mut serial = sim(&s, &path);
        serial.set_axis_threads(false);
        serial.run_chunk(&all.chunk()).unwrap();
        assert!(serial.completed(), "{:?}", serial.faults());
        let expected = report(&serial);
        let ok = |_: &[i32]| Ok(());
        for threads in [true, false] {
            let mut j = sim(&s, &path);
            if threads {
                j.set_axis_threads_from(1);
            } else {
                j.set_axis_threads(false);
            }
            let mut f = PlanFeed::default();
            let mut feed = |f: &mut PlanFeed, a: usize, b: usize| {
                assert_eq!(f.feed(&mut j, &s, a, b, ok).unwrap(), b - a);
            };
            let ahead = |f: &PlanFeed| f.later.ahead.map(|a| (a.start, a.stop, a.done));
            feed(&mut f, 0, 600);
            // The next chunk sampled ahead in full, in part (one piece), not at all.
            while f.later.piece(&s) {}
            assert_eq!(ahead(&f), Some((600, 1200, 600)));
            feed(&mut f, 600, 1200);
            f.later.ahead = f.later.ahead.map(|a| Ahead { done: 0, ..a });
            assert!(f.later.piece(&s));
            assert_eq!(ahead(&f), Some((1200, 1800, AHEAD_PIECE)));
            feed(&mut f, 1200, 1800);
            f.later.ahead = f.later.ahead.map(|a| Ahead { done: 0, ..a });
            feed(&mut f, 1800, 2400);
            // Not the range sampled ahead (2400..3000): sampled afresh.
            assert_eq!(ahead(&f).map(|a| (a.0, a.1)), Some((2400, 3000)));
            feed(&mut f, 2400, 2450);
            let mut a = 2450;
            while a < n {
                let b = n.min(a + 700);
                feed(&mut f, a, b);
                a = b;
            }
            assert!(f.later.ahead.is_none(), "nothing ahead of the plan's end");
            assert_eq!(report(&j), expected, "threads {threads}");
        }
    }

    /// The line cut into a block (a Ø6 mm four-tooth cutter 5 mm into it at the
    /// start, out of it as the line climbs), at 10 000 rpm.
    fn cutting(j: &mut JobSim) {
        use crate::cutting::{stock::StockParams, tool, RpmRange};
        let cp = super::super::tests::four_tooth_cutting(StockParams {
            min_m: [0.03, 0.04, 0.01],
            max_m: [0.07, 0.06, 0.035],
            cell_m: 2e-4,
        });
        let cutter = tool::Cutter {
            tool: cp.tool,
            strength: cp.strength,
            length_m: 0.0,
        };
        let p = fixtures::axis();
        let range = RpmRange::of(&[RPM]).unwrap();
        j.set_cutting(&cp, &[cutter], &[p.clone(), p.clone(), p], range)
            .unwrap();
    }

    const RPM: f64 = 10000.0;

    /// With cutting: the feed's chunks sampled (or taken sampled ahead) and run
    /// while the job's second thread samples the next one ([`PlanFeed::run_beside`]),
    /// in chunks whose next one is or is not the range sampled ahead, on two
    /// threads, on one, and with a second thread that never starts (the sampling
    /// ahead then done here after the chunk), against the sampler's whole output
    /// run in one chunk: the same recording, metrics, faults, contour error and
    /// cutting to the bit.
    #[test]
    fn the_feed_beside_a_cutting_job_equals_the_serial_tick() {
        let (s, path) = sampler();
        let n = s.n_samples();
        let mut all = Samples::default();
        all.resize(n);
        s.sample(0, all.out(0, n)).unwrap();
        let rpm = vec![RPM; n];
        let report = |j: &JobSim| format!("{} {:?}", report(j), j.cutting_summary());
        let mut serial = sim(&s, &path);
        cutting(&mut serial);
        serial.set_axis_threads(false);
        let whole = JobChunk {
            spindle_rpm: Some(&rpm),
            ..all.chunk()
        };
        serial.run_chunk(&whole).unwrap();
        assert!(serial.cutting_summary().unwrap().removed_volume_m3 > 0.0);
        let expected = report(&serial);
        for threads in [Some(true), Some(false), None] {
            let mut j = sim(&s, &path);
            cutting(&mut j);
            match threads {
                Some(on) => j.set_axis_threads(on),
                None => j.helper = Some(super::super::helper::Helper::without_thread()),
            }
            let mut f = PlanFeed::default();
            let mut a = 0;
            for (k, size) in [600, 600, 50, 700].into_iter().cycle().enumerate() {
                if a >= n || j.finished() {
                    break;
                }
                let b = n.min(a + size);
                f.sample(&s, a, b).unwrap();
                let ran = f.run_beside(&mut j, &s, |j, c, moves, finite| {
                    assert_eq!(moves.len(), b - a);
                    // Known finite only when sampled ahead in full (not the
                    // first chunk, nor those after a chunk of another length).
                    let all = |v: &[f64]| v.iter().all(|x| x.is_finite());
                    assert!(!finite || all(c.ref_pos) && all(c.ref_vel) && all(c.ref_acc));
                    assert!(!finite || ![0, 2, 3].contains(&(k % 4)));
                    assert!(k != 1 || finite, "600..1200, sampled ahead");
                    let c = JobChunk {
                        spindle_rpm: Some(&rpm[..b - a]),
                        ..*c
                    };
                    j.check_chunk_finite(&c, finite).unwrap();
                    j.run_checked(&c)
                });
                assert_eq!(ran, b - a);
                if k == 0 {
                    // The next chunk (600..1200) sampled ahead in full beside the ticks,
                    // and its setpoints found finite there.
                    let ahead = f.later.ahead.unwrap();
                    assert_eq!((ahead.start, ahead.stop, ahead.done), (600, 1200, 600));
                    assert!(f.later.buf.finite);
                }
                a = b;
            }
            assert_eq!(report(&j), expected, "threads {threads:?}");
        }
    }

    /// A chunk whose moves the caller's columns do not cover is refused
    /// before any tick runs, with the caller's error.
    #[test]
    fn the_moves_check_comes_first() {
        let (s, path) = sampler();
        let mut j = sim(&s, &path);
        let mut f = PlanFeed::default();
        let refuse = |m: &[i32]| -> Result<()> {
            assert!(m.iter().all(|&k| k == 0));
            Err(crate::error::Error::input("cutter", "has 0 moves"))
        };
        let e = f.feed(&mut j, &s, 0, 100, refuse).unwrap_err();
        assert!(e.describe("").contains("cutter"), "{e:?}");
        assert_eq!(j.ticks_done(), 0);
    }
}
