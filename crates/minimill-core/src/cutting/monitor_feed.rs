//! The chatter monitor fed from the cutting tick, its analysis on a thread of
//! its own.
//!
//! Nothing in the simulation reads the monitor back: the tick hands it the
//! vibration samples ([`Monitor::push`]) and only the job's summary reads what
//! it found (the report and the windows' per-line figures). So the analysis —
//! a third of what cutting costs on the default tool, mostly the windows'
//! transforms ([`super::spectrum`]) — may run behind the tick on the second
//! CPU: the tick appends each sample to a batch, a full batch of [`BATCH`]
//! samples goes to the worker through a bounded channel, and the worker pushes
//! its samples into the monitor in order. The monitor sees the same samples in
//! the same order, so its report and windows are the same to the bit.
//!
//! The windows' per-line figures (the largest non-harmonic RMS and whether one
//! was flagged, [`super::lines::LineTable::add_window`]) are then added to the
//! line table when the summary is taken instead of tick by tick: a maximum and
//! an `or`, in any order the same, and each window's line has its row already
//! (the tick that pushed the window's samples added its line's row), so the
//! table is the same too.
//!
//! A summary ([`MonitorFeed::sync`]) waits until the worker has taken every
//! sample pushed so far; the job may go on ticking after it. The worker
//! starts with the first full batch (a short run never starts one), and not at
//! all when `MINIMILL_THREADS=1` is set or the process has one CPU (as the
//! job's axis threads, `job.rs`), nor for a rigid tool (its monitor samples at
//! the servo rate, an analysis cheaper than the handing over): then the monitor
//! runs inline, draining its windows into the line table tick by tick, as it
//! always did.

use super::monitor::{ChatterReport, LineWindow, Monitor};
use std::sync::mpsc::{channel, sync_channel, Receiver, Sender, SyncSender};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;

/// Samples per batch handed to the worker (≈ 910 ticks of the default tool's 9
/// samples a tick; 393 kB, allocated once each: the worker gives them back). Each
/// batch costs the tick a system call to wake the worker, ≈ 6 µs on this VM: at 2048
/// samples that was 3 % of the ticking thread on the six-minute raster (session 13,
/// `perf --call-graph dwarf`: `MonitorFeed::send_batch` → `SyncWaker::notify`).
pub const BATCH: usize = 8192;

/// Batches queued for the worker before the tick waits for it (bounds the memory
/// when the worker gets no CPU).
const QUEUE: usize = 8;

/// One sample of [`Monitor::push`].
#[derive(Debug, Clone, Copy)]
struct Sample {
    t: f64,
    v: [f64; 2],
    f_tp: f64,
    fz: f64,
    line: i32,
    cutting: bool,
}

/// To the worker.
enum Msg {
    Batch(Vec<Sample>),
    /// Answer on the acknowledgement channel once every earlier batch is pushed.
    Sync,
}

/// The worker's side.
struct Worker {
    tx: Option<SyncSender<Msg>>,
    /// Batches the worker emptied, for reuse.
    recycled: Receiver<Vec<Sample>>,
    ack: Receiver<()>,
    monitor: Arc<Mutex<Monitor>>,
    handle: Option<JoinHandle<()>>,
}

impl Worker {
    fn start(monitor: Monitor) -> Option<Self> {
        let (tx, rx) = sync_channel::<Msg>(QUEUE);
        let (back_tx, recycled) = channel::<Vec<Sample>>();
        let (ack_tx, ack) = channel::<()>();
        let monitor = Arc::new(Mutex::new(monitor));
        let shared = Arc::clone(&monitor);
        let handle = std::thread::Builder::new()
            .name("minimill-monitor".into())
            .spawn(move || worker_loop(&rx, &back_tx, &ack_tx, &shared))
            .ok()?;
        Some(Worker {
            tx: Some(tx),
            recycled,
            ack,
            monitor,
            handle: Some(handle),
        })
    }
}

fn worker_loop(
    rx: &Receiver<Msg>,
    back: &Sender<Vec<Sample>>,
    ack: &Sender<()>,
    monitor: &Mutex<Monitor>,
) {
    while let Ok(msg) = rx.recv() {
        match msg {
            Msg::Batch(mut batch) => {
                let mut m = monitor.lock().unwrap_or_else(PoisonError::into_inner);
                for s in &batch {
                    m.push(s.t, s.line, s.v, s.cutting, s.f_tp, s.fz);
                }
                drop(m);
                batch.clear();
                // The tick may have stopped taking buffers back: nothing to do then.
                let _ = back.send(batch);
            }
            Msg::Sync => {
                let _ = ack.send(());
            }
        }
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        // The channel closes, the worker takes what is queued and ends.
        self.tx = None;
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

/// The monitor of a cutting process, inline or behind the tick on a worker
/// (see the module documentation).
pub struct MonitorFeed {
    /// The monitor while no worker has it (inline, or before the first batch).
    monitor: Option<Monitor>,
    /// Whether the samples go through batches (a worker may take them).
    threaded: bool,
    batch: Vec<Sample>,
    worker: Option<Worker>,
}

impl MonitorFeed {
    /// The feed of `monitor`; `threaded`: its analysis may run on a worker.
    pub fn new(monitor: Monitor, threaded: bool) -> Self {
        MonitorFeed {
            monitor: Some(monitor),
            threaded,
            batch: Vec::new(),
            worker: None,
        }
    }

    /// Choose inline (`false`) or batched (`true`) before the first sample.
    pub fn set_threaded(&mut self, on: bool) {
        if self.worker.is_none() && self.batch.is_empty() {
            self.threaded = on;
        }
    }

    /// Whether a worker has the monitor now.
    pub fn has_worker(&self) -> bool {
        self.worker.is_some()
    }

    /// [`Monitor::push`], now or on the worker.
    #[inline(always)]
    pub fn push(&mut self, t: f64, line: i32, v: [f64; 2], cutting: bool, f_tp: f64, fz: f64) {
        if !self.threaded {
            if let Some(m) = &mut self.monitor {
                m.push(t, line, v, cutting, f_tp, fz);
            }
            return;
        }
        self.batch.push(Sample {
            t,
            v,
            f_tp,
            fz,
            line,
            cutting,
        });
        if self.batch.len() >= BATCH {
            self.send_batch();
        }
    }

    /// [`MonitorFeed::push`] of a run of samples `(t, v)` of one line at one tooth-passing
    /// frequency and feed per tooth, `cutting(t)` of each: the same samples in the same
    /// order, with one test of the mode and of the batch's size for the run (a free
    /// tick's nine, [`super::free`]) instead of one a sample.
    #[inline(always)]
    pub fn push_run(
        &mut self,
        run: &[(f64, [f64; 2])],
        line: i32,
        f_tp: f64,
        fz: f64,
        cutting: impl Fn(f64) -> bool,
    ) {
        // The batch handed over first where the run would not fit in it (a batch stays
        // within its `BATCH` samples, allocated once).
        if self.threaded && self.batch.len() + run.len() > BATCH {
            self.send_batch();
        }
        if !self.threaded {
            if let Some(m) = &mut self.monitor {
                for &(t, v) in run {
                    m.push(t, line, v, cutting(t), f_tp, fz);
                }
            }
            return;
        }
        self.batch.extend(run.iter().map(|&(t, v)| Sample {
            t,
            v,
            f_tp,
            fz,
            line,
            cutting: cutting(t),
        }));
        if self.batch.len() >= BATCH {
            self.send_batch();
        }
    }

    /// Hand the batch to the worker (started now if not yet).
    #[cold]
    fn send_batch(&mut self) {
        if self.worker.is_none() {
            if let Some(m) = self.monitor.take() {
                match Worker::start(m.clone()) {
                    Some(w) => self.worker = Some(w),
                    None => {
                        // No thread to be had: inline from now on.
                        self.monitor = Some(m);
                        self.threaded = false;
                        self.push_batch_inline();
                        return;
                    }
                }
            }
        }
        let Some(w) = &self.worker else {
            self.push_batch_inline();
            return;
        };
        let fresh = w
            .recycled
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(BATCH));
        let batch = std::mem::replace(&mut self.batch, fresh);
        let sent = w.tx.as_ref().map(|tx| tx.send(Msg::Batch(batch)));
        if !matches!(sent, Some(Ok(()))) {
            // The worker is gone (it cannot panic on finite samples; never
            // seen): take its monitor back and go on inline.
            self.stop_worker();
        }
    }

    /// The batch pushed here (no worker).
    fn push_batch_inline(&mut self) {
        if let Some(m) = &mut self.monitor {
            for s in &self.batch {
                m.push(s.t, s.line, s.v, s.cutting, s.f_tp, s.fz);
            }
        }
        self.batch.clear();
    }

    /// Back to inline, with the worker's monitor (after what it was sent).
    fn stop_worker(&mut self) {
        if let Some(mut w) = self.worker.take() {
            w.tx = None;
            if let Some(h) = w.handle.take() {
                let _ = h.join();
            }
            let m = w.monitor.lock().unwrap_or_else(PoisonError::into_inner);
            self.monitor = Some(m.clone());
        }
        self.threaded = false;
        self.push_batch_inline();
    }

    /// Windows analysed since the last call, for the per-line table, inline; with
    /// batches they are added when the summary is taken ([`MonitorFeed::sync`]).
    #[inline]
    pub fn take_windows(&mut self, f: impl FnMut(&LineWindow)) {
        if !self.threaded {
            if let Some(m) = &mut self.monitor {
                m.take_windows(f);
            }
        }
    }

    /// Every sample pushed so far analysed; then `f` gets the report and the
    /// windows the line table has not had yet: all of them when batched (each
    /// call gets them all again, so a summary taken mid-job leaves them for the
    /// next one), none inline (the tick drained them).
    pub fn sync<R>(&mut self, f: impl FnOnce(&ChatterReport, &[LineWindow]) -> R) -> R {
        if self.worker.is_some() {
            if !self.batch.is_empty() {
                self.send_batch();
            }
        } else {
            self.push_batch_inline();
        }
        if let Some(w) = &self.worker {
            let asked = w.tx.as_ref().map(|tx| tx.send(Msg::Sync));
            let answered = matches!(asked, Some(Ok(()))) && w.ack.recv().is_ok();
            if !answered {
                self.stop_worker();
            }
        }
        // Inline, the tick drained the windows into the line table already.
        match (&self.worker, &self.monitor) {
            (Some(w), _) => {
                let m = w.monitor.lock().unwrap_or_else(PoisonError::into_inner);
                f(m.report(), m.windows())
            }
            (None, Some(m)) => f(m.report(), m.windows()),
            (None, None) => f(&ChatterReport::default(), &[]),
        }
    }

    /// A copy of the feed as it stands (every sample so far analysed), inline
    /// or batched as this one, without a worker until its first batch.
    fn snapshot(&mut self) -> Self {
        let threaded = self.threaded;
        self.sync(|_, _| ());
        let monitor = match (&self.worker, &self.monitor) {
            (Some(w), _) => Some(
                w.monitor
                    .lock()
                    .unwrap_or_else(PoisonError::into_inner)
                    .clone(),
            ),
            (None, m) => m.clone(),
        };
        MonitorFeed {
            monitor,
            threaded,
            batch: Vec::new(),
            worker: None,
        }
    }
}

/// The feed behind a lock, so that a summary taken through `&self` can wait for
/// the worker; the tick reaches it through `&mut self` without locking.
pub struct FeedCell(Mutex<MonitorFeed>);

impl FeedCell {
    pub fn new(feed: MonitorFeed) -> Self {
        FeedCell(Mutex::new(feed))
    }

    /// The feed, for the tick (no lock taken).
    #[inline(always)]
    pub fn get_mut(&mut self) -> &mut MonitorFeed {
        self.0.get_mut().unwrap_or_else(PoisonError::into_inner)
    }

    /// [`MonitorFeed::sync`] through a shared reference.
    pub fn sync<R>(&self, f: impl FnOnce(&ChatterReport, &[LineWindow]) -> R) -> R {
        self.0
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .sync(f)
    }
}

impl Clone for FeedCell {
    fn clone(&self) -> Self {
        let mut feed = self.0.lock().unwrap_or_else(PoisonError::into_inner);
        FeedCell(Mutex::new(feed.snapshot()))
    }
}

impl std::fmt::Debug for FeedCell {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.sync(|report, _| f.debug_struct("FeedCell").field("report", report).finish())
    }
}
