//! The height map's removal behind the cutting tick, on a worker thread, with
//! every read of the map the same to the bit as inline.
//!
//! # What a removal does to the map
//! A removal `k` at `q_k` with radius `r_k` lowers the cells of its disk `D_k` (the
//! cells whose centre is inside it, as [`Grid::covers`] and the removal both compute
//! them) to its tip `z_k = f32(max(q_k.z, z_min))`: `top ← min(top, z_k)`. The
//! crescent-only removal ([`Stock::remove_disk_after`](super::Stock::remove_disk_after), `z_k ≥ z_{k−1}`) skips the
//! cells of `D_{k−1}`, which the removal before left at or below `z_{k−1} ≤ z_k`, so
//! `min(top, z_k)` would not move them either. By induction, after removals
//! `1..=n` done in order, every cell holds
//!
//! ```text
//! top(c) = min(top₀(c), min{ z_k : k ≤ n, c ∈ D_k }),
//! ```
//!
//! a minimum, the same whichever of the removals are done first, and done twice
//! the same as once.
//!
//! # Which cells a pending removal may lower
//! Only cells of its disk `D_k`, and only those above its tip `z_k`. The tick hands
//! removals over in order ([`BATCH`] at a time); the worker does them in order,
//! with relaxed atomic loads and stores of the cells (the tick reads the map
//! meanwhile), and sends back each batch's volumes. A removal is *pending* for the
//! tick from the moment it is queued until the tick has received its batch's answer
//! (the channel orders the worker's stores before the tick's loads after it).
//!
//! # What the tick's probes read
//! Every read of the map in the tick — the teeth's engagement ([`super::super::engagement`]),
//! the end edges' ([`super::super::drilling`]), and a stopped spindle's leading cell —
//! goes through [`Stock::top_at`](super::Stock::top_at). The worker has done some prefix of the pending
//! removals, so a cell reads `t = min(top₀, z_k over the done ones and a prefix of
//! the pending ones covering it)`, between the inline value and the value before
//! the pending ones. `top_at` returns `min(t, min{ z_k : k pending, c ∈ D_k })`,
//! which by the formula above is exactly what the map holds when every removal
//! queued so far is done, i.e. what the inline removal, done at the end of each
//! tick, leaves for the next tick's probes: the same bits, whatever the worker's
//! progress. The test costs one comparison when the cell is at or below every pending
//! tip (`Stock::pend_min`: most cells behind the tool), then the distance of the
//! probe's point from the box of the pending centres widened by half a cell, against
//! the largest radius (cells ahead of the tool, its uncut material), and only then the
//! pending disks, a run of them at a time ([`RUN`]: a run's box far from the cell
//! passes it over whole), one by one within a run near the cell.
//!
//! # What the tick waits for
//! The volumes: a removal's, `Δ = total after − total before` (as the inline tick
//! computes it), goes to the line table when its batch comes back
//! ([`Stock::take_removed`](super::Stock::take_removed)), added on its line's row where the inline tick would
//! have added it, with only zeros added there in between. The tick waits for the
//! worker only where it needs a volume at once: a stopped spindle's removal that may
//! touch the block (the `spindle_off_in_cut` check), a tool change's flush, a summary,
//! a view of the map; and when [`QUEUE`] batches are queued already (the worker gets
//! no CPU), which bounds the pending removals.

use super::{Grid, Remover, Shared};
use std::sync::atomic::AtomicU32;
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::Duration;

/// Removals handed to the worker at a time (≈ 1500 ticks of the default tool at F600,
/// 64 cells of travel). Waking the worker costs the tick a system call and the VM an
/// inter-processor interrupt, and each batch the worker does takes the cache lines of
/// the cells it lowered from the tick's core (the tick's probes read beside them), so
/// fewer, larger batches: `run_job` on the six-minute raster, ticking thread's share of
/// `perf` samples against main's inline removal, 16: −3 %, 64: −3 to −12 %, 256: −7 %;
/// 1024: the probes' test over the pending disks costs 6 % of the samples.
pub const BATCH: usize = 256;

/// Batches handed over and not yet answered before the tick waits for the worker
/// (bounds the pending removals to `(QUEUE + 1) BATCH` when the worker gets no CPU).
pub const QUEUE: usize = 2;

/// Margin of the box test on the pending centres, m: far above the rounding of the
/// disks' spans (≈ 1e-17 m), far below a cell.
const BOX_MARGIN_M: f64 = 1e-7;

/// Pending removals per run of consecutive ones whose centres' box a probe tests before
/// their disks ([`Remote::top`]): ≈ 4 cells of the tool's travel at a quarter cell a
/// removal, so that the runs far from the probe (the older part of a row, the leg of the
/// path before a turn) cost one test each.
const RUN: usize = 16;

/// The box `[x_lo, x_hi, y_lo, y_hi]` of some removals' centres and their largest radius.
#[derive(Debug, Clone, Copy)]
struct Centres {
    bbox: [f64; 4],
    r_max: f64,
}

/// Consecutive pending removals: `pending[start..]` up to the next run's start.
#[derive(Debug, Clone, Copy)]
struct Run {
    start: usize,
    centres: Centres,
}

impl Centres {
    /// Of no removal (every point is far from it).
    const NONE: Centres = Centres {
        bbox: [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ],
        r_max: 0.0,
    };

    fn add(&mut self, q: [f64; 3], r: f64) {
        let b = self.bbox;
        self.bbox = [
            b[0].min(q[0]),
            b[1].max(q[0]),
            b[2].min(q[1]),
            b[3].max(q[1]),
        ];
        self.r_max = self.r_max.max(r);
    }

    /// Whether a point at `(x, y)` is within the largest radius plus [`BOX_MARGIN_M`] of
    /// the box: if not, no disk of these removals holds it (its distance from each centre
    /// is at least its distance from the box).
    #[inline(always)]
    fn near(&self, x: f64, y: f64) -> bool {
        let (b, reach) = (&self.bbox, self.r_max + BOX_MARGIN_M);
        let dx = (b[0] - x).max(x - b[1]).max(0.0);
        let dy = (b[2] - y).max(y - b[3]).max(0.0);
        dx * dx + dy * dy <= reach * reach
    }
}

/// One removal handed over.
#[derive(Debug, Clone, Copy)]
pub(super) struct Req {
    prev: Option<[f64; 3]>,
    q: [f64; 3],
    r: f64,
    tag: i32,
    /// The tip it lowers to, as the cells hold it.
    zf: f32,
}

/// One removal's answer: its tag and `total after − total before`, m³.
type Done = (i32, f64);

/// The channels, behind a lock so that `&self` can wait for the worker.
struct Io {
    tx: Option<SyncSender<Vec<Req>>>,
    rx: Receiver<Vec<Done>>,
    /// Queued, not yet handed over.
    unsent: Vec<Req>,
    /// Batches handed over and not answered.
    in_flight: usize,
    /// Answers received, not yet taken ([`Remote::take`]).
    results: Vec<Done>,
    /// Removals answered so far.
    answered: u64,
}

impl Io {
    /// Hand the unsent removals over (`false`: the worker is gone).
    fn send(&mut self) -> bool {
        if self.unsent.is_empty() {
            return true;
        }
        while self.in_flight >= QUEUE {
            if !self.recv_one() {
                return false;
            }
        }
        let batch = std::mem::replace(&mut self.unsent, Vec::with_capacity(BATCH));
        let ok = self.tx.as_ref().is_some_and(|tx| tx.send(batch).is_ok());
        if ok {
            self.in_flight += 1;
        }
        ok
    }

    /// Wait for one batch's answer.
    fn recv_one(&mut self) -> bool {
        match self.rx.recv() {
            Ok(done) => {
                self.answered += done.len() as u64;
                self.results.extend_from_slice(&done);
                self.in_flight -= 1;
                true
            }
            Err(_) => false,
        }
    }

    /// The answers already there, without waiting.
    #[inline]
    fn poll(&mut self) {
        while self.in_flight > 0 {
            match self.rx.try_recv() {
                Ok(done) => {
                    self.answered += done.len() as u64;
                    self.results.extend_from_slice(&done);
                    self.in_flight -= 1;
                }
                Err(_) => break,
            }
        }
    }

    /// Every removal queued so far done and answered.
    fn settle(&mut self) {
        let sent = self.send();
        while sent && self.in_flight > 0 {
            if !self.recv_one() {
                break;
            }
        }
    }
}

/// The worker and what the tick keeps of the removals it handed over.
pub(super) struct Remote {
    remover: Arc<Mutex<Remover>>,
    io: Mutex<Io>,
    /// Removals queued whose answer the tick has not received, oldest first; the
    /// first is removal number `pruned`.
    pending: Vec<Req>,
    /// `lowest[k]`: the lowest tip of `pending[..=k]` (so a scan from the newest can
    /// stop where the older ones cannot lower a cell further, [`Remote::top`]).
    lowest: Vec<f32>,
    /// The pending removals in runs of [`RUN`], oldest first.
    runs: Vec<Run>,
    pruned: u64,
    /// The pending centres' box and their largest radius.
    centres: Centres,
    handle: Option<JoinHandle<()>>,
}

/// Pending removal `k` (the newest so far), centre `q` and radius `r`, into the runs (a
/// new one every [`RUN`]) and the box of every pending centre.
fn add_centre(runs: &mut Vec<Run>, all: &mut Centres, k: usize, q: [f64; 3], r: f64) {
    if runs.last().is_none_or(|run| k - run.start >= RUN) {
        runs.push(Run {
            start: k,
            centres: Centres::NONE,
        });
    }
    if let Some(run) = runs.last_mut() {
        run.centres.add(q, r);
    }
    all.add(q, r);
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

fn worker_loop(
    rx: &Receiver<Vec<Req>>,
    tx: &SyncSender<Vec<Done>>,
    g: &Grid,
    cells: &[AtomicU32],
    remover: &Mutex<Remover>,
    delay: Duration,
) {
    while let Ok(batch) = rx.recv() {
        if !delay.is_zero() {
            // A worker that falls behind (tests: removals pending over many probes).
            std::thread::sleep(delay);
        }
        let mut done = Vec::with_capacity(batch.len());
        let mut rem = lock(remover);
        let mut shared = Shared(cells);
        for q in &batch {
            let before = rem.removed_m3;
            rem.remove(g, &mut shared, q.prev, q.q, q.r);
            done.push((q.tag, rem.removed_m3 - before));
        }
        drop(rem);
        if tx.send(done).is_err() {
            return;
        }
    }
}

impl Remote {
    /// A worker for the map `cells` of grid `g`, removing with `remover` from now on,
    /// each batch `delay` late.
    pub(super) fn start(
        g: Grid,
        remover: Remover,
        cells: &Arc<[AtomicU32]>,
        delay: Duration,
    ) -> Option<Self> {
        let (tx, rx_w) = sync_channel::<Vec<Req>>(QUEUE);
        let (tx_w, rx) = sync_channel::<Vec<Done>>(QUEUE + 1);
        let remover = Arc::new(Mutex::new(remover));
        let (shared, map) = (Arc::clone(&remover), Arc::clone(cells));
        let handle = std::thread::Builder::new()
            .name("minimill-removal".into())
            .spawn(move || worker_loop(&rx_w, &tx_w, &g, &map, &shared, delay))
            .ok()?;
        Some(Remote {
            remover,
            io: Mutex::new(Io {
                tx: Some(tx),
                rx,
                unsent: Vec::with_capacity(BATCH),
                in_flight: 0,
                results: Vec::new(),
                answered: 0,
            }),
            pending: Vec::new(),
            lowest: Vec::new(),
            runs: Vec::new(),
            pruned: 0,
            centres: Centres::NONE,
            handle: Some(handle),
        })
    }

    /// The worker stopped after every removal handed to it; its remover and the
    /// answers not yet taken.
    pub(super) fn stop(&mut self) -> (Remover, Vec<Done>) {
        let io = self.io.get_mut().unwrap_or_else(PoisonError::into_inner);
        io.settle();
        io.tx = None;
        let results = std::mem::take(&mut io.results);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
        self.pending.clear();
        self.lowest.clear();
        self.runs.clear();
        self.centres = Centres::NONE;
        (lock(&self.remover).clone(), results)
    }

    /// Queue a removal (handed over with its batch).
    #[inline]
    pub(super) fn queue(&mut self, prev: Option<[f64; 3]>, q: [f64; 3], r: f64, tag: i32, zf: f32) {
        let req = Req {
            prev,
            q,
            r,
            tag,
            zf,
        };
        let io = self.io.get_mut().unwrap_or_else(PoisonError::into_inner);
        io.unsent.push(req);
        let full = io.unsent.len() >= BATCH;
        if full && !io.send() {
            // The worker is gone (it cannot fail on finite numbers; never seen).
            io.unsent.clear();
        }
        io.poll();
        let answered = io.answered;
        add_centre(&mut self.runs, &mut self.centres, self.pending.len(), q, r);
        self.pending.push(req);
        self.lowest
            .push(self.lowest.last().map_or(zf, |&z| z.min(zf)));
        if answered > self.pruned {
            self.prune(answered);
        }
    }

    /// Forget the pending removals before number `answered` (their answers are in).
    fn prune(&mut self, answered: u64) {
        let n = ((answered - self.pruned) as usize).min(self.pending.len());
        self.pending.drain(..n);
        self.lowest.clear();
        self.runs.clear();
        self.pruned += n as u64;
        self.centres = Centres::NONE;
        for (k, p) in self.pending.iter().enumerate() {
            self.lowest
                .push(self.lowest.last().map_or(p.zf, |&z| z.min(p.zf)));
            add_centre(&mut self.runs, &mut self.centres, k, p.q, p.r);
        }
    }

    /// The lowest pending tip (`+∞`: none), and the box of the pending centres widened
    /// by half a cell of grid `g` plus [`BOX_MARGIN_M`] on each side, with the square of
    /// the largest radius plus [`BOX_MARGIN_M`] (`Stock::near_pending`).
    #[inline]
    pub(super) fn pending_bounds(&self, g: &Grid) -> (f32, [f64; 5]) {
        let reach = self.centres.r_max + BOX_MARGIN_M;
        let (hx, hy) = (0.5 * g.cx + BOX_MARGIN_M, 0.5 * g.cy + BOX_MARGIN_M);
        let b = self.centres.bbox;
        let widened = [b[0] - hx, b[1] + hx, b[2] - hy, b[3] + hy, reach * reach];
        let lowest = self.lowest.last().copied().unwrap_or(f32::INFINITY);
        (lowest, widened)
    }

    /// Cell `(i, j)` read as `t` (above the lowest pending tip), as it stands once
    /// every pending removal is done (see the module documentation).
    /// (The caller checked the box of the pending centres: `Stock::near_pending`.) Each
    /// pending disk is tested by its centre's distance first, with [`BOX_MARGIN_M`], then
    /// as the removal computes its cells ([`Grid::covers`]).
    ///
    /// Newest first, and no further than a disk could lower the cell: once the lowest
    /// tip of the next disk and every older one is not below the value so far, none of
    /// them can change the minimum. A plunge or a drill queues disks over the same cells, each
    /// lower than the one before: the newest that covers the cell decides, and the scan
    /// ends there (a drilling tick reads 64 cells of the hole's face; scanning all the
    /// disks pending, up to 768, for each made `drilling.nc` 6.4× slower with the worker
    /// than without, session 12). The minimum is the same whatever the order.
    ///
    /// A run of disks ([`Run`]) whose centres' box is farther from the cell's centre than
    /// its largest radius (plus the margin) is passed over whole: none of its disks passes
    /// the distance test above, so none would lower the cell (a cell a disk covers has its
    /// centre within the disk's radius of the disk's centre, up to the rounding of the
    /// spans, ≈ 10⁻¹⁷ m). The disks tested are the same ones less those, in the same
    /// order: the same minimum.
    pub(super) fn top(&self, g: &Grid, i: usize, j: usize, t: f32) -> f32 {
        let xc = g.x0 + (i as f64 + 0.5) * g.cx;
        let yc = g.y0 + (j as f64 + 0.5) * g.cy;
        let mut t = t;
        let mut end = self.pending.len();
        for run in self.runs.iter().rev() {
            if run.centres.near(xc, yc) {
                for (p, &lowest) in self.pending[run.start..end]
                    .iter()
                    .zip(&self.lowest[run.start..end])
                    .rev()
                {
                    // `lowest`: the lowest tip of this disk and every older one.
                    if lowest >= t {
                        return t;
                    }
                    let (dx, dy, reach) = (xc - p.q[0], yc - p.q[1], p.r + BOX_MARGIN_M);
                    if p.zf < t && dx * dx + dy * dy <= reach * reach && g.covers(&p.q, p.r, i, j) {
                        t = p.zf;
                    }
                }
            } else if self.lowest[run.start] >= t {
                // Its oldest disk's `lowest` is that of every older one too.
                return t;
            }
            end = run.start;
        }
        t
    }

    /// The answers received so far, in order (waiting for none).
    pub(super) fn take(&mut self, mut f: impl FnMut(i32, f64)) {
        let io = self.io.get_mut().unwrap_or_else(PoisonError::into_inner);
        io.poll();
        for &(tag, d) in &io.results {
            f(tag, d);
        }
        io.results.clear();
        let answered = io.answered;
        if answered > self.pruned {
            self.prune(answered);
        }
    }

    /// Every removal queued done; the answers not yet taken, left for [`Remote::take`].
    pub(super) fn peek(&self, mut f: impl FnMut(i32, f64)) {
        let mut io = lock(&self.io);
        io.settle();
        for &(tag, d) in &io.results {
            f(tag, d);
        }
    }

    /// Wait until every removal queued is done.
    pub(super) fn settle_shared(&self) {
        lock(&self.io).settle();
    }

    /// The total volume removed, every removal queued done, m³.
    pub(super) fn removed_m3(&self) -> f64 {
        self.settle_shared();
        lock(&self.remover).removed_m3
    }

    /// A removal now, after every one queued (whose answers wait for [`Remote::take`]).
    pub(super) fn remove_now(
        &mut self,
        g: &Grid,
        cells: &[AtomicU32],
        prev: Option<[f64; 3]>,
        q: [f64; 3],
        r: f64,
    ) -> f64 {
        let io = self.io.get_mut().unwrap_or_else(PoisonError::into_inner);
        io.settle();
        let answered = io.answered;
        self.prune(answered);
        let mut rem = lock(&self.remover);
        rem.remove(g, &mut Shared(cells), prev, q, r)
    }

    /// The remover and the answers not yet taken, every removal queued done.
    pub(super) fn snapshot(&self) -> (Remover, Vec<Done>) {
        let mut io = lock(&self.io);
        io.settle();
        let results = io.results.clone();
        drop(io);
        (lock(&self.remover).clone(), results)
    }
}

impl Drop for Remote {
    fn drop(&mut self) {
        // Even from a poisoned lock: the worker ends only when its sender is gone.
        self.io.get_mut().unwrap_or_else(PoisonError::into_inner).tx = None;
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Engine, Stock, StockParams};
    use super::*;
    use std::sync::atomic::Ordering::Relaxed;

    /// The probe's filter of the pending disks (`Stock::near_pending`, on the probe's point
    /// against the centres' box widened by half a cell) against brute force over the
    /// pending disks and against the filter it replaced (the cell's centre against the
    /// box itself): over points scattered around a row of pending disks (across the
    /// block's edge, then a second tool's radius from a fresh start), points placed on the
    /// disks' rims and then moved to the corners of their cells, and points about the
    /// filter's own edge: every point whose cell a pending disk covers ([`Grid::covers`])
    /// passes, every point that passed the old filter passes, and `top_at` reads
    /// `min(cell, min{ z_k : k pending, covering })` to the bit (the scan of the disks by
    /// runs, [`Remote::top`], included: it fails when a run's reach is a tenth of a cell
    /// short). Counts the covered points and the points the old filter took only thanks to
    /// their cell's centre (where the widening is what keeps them), so neither check is
    /// vacuous.
    #[test]
    fn the_probe_filter_keeps_every_cell_a_pending_disk_covers() {
        let mut s = Stock::new(&StockParams {
            min_m: [0.0, 0.0, 0.0],
            max_m: [0.04, 0.02, 0.01],
            cell_m: 1e-4,
        })
        .unwrap();
        assert!(s.set_behind(true));
        let mut rng = crate::rng::Rng::new(5);
        let mut rand = || rng.uniform_open();
        // Fewer than a batch: none is handed to the worker, so all stay pending.
        let mut disks = Vec::new();
        for k in 0..200 {
            let t = k as f64;
            let (y, r) = if k < 150 {
                (1.8e-2 + 2e-5 * (0.3 * t).sin(), 3e-3)
            } else {
                (1.8e-2 - 2e-5 * (t - 150.0), 1.5e-3 + 1e-6 * t)
            };
            disks.push(([5e-3 + 5e-5 * t, y, 8e-3 - 1e-6 * (0.7 * t).cos()], r));
        }
        let mut prev = None;
        for (k, &(q, r)) in disks.iter().enumerate() {
            prev = (k != 150).then_some(prev).flatten();
            assert_eq!(s.queue_removal(prev, q, r, k as i32), None);
            prev = Some(q);
        }
        let g = s.g;
        let Engine::Behind(w) = &s.engine else {
            unreachable!("behind")
        };
        assert_eq!(w.pending.len(), disks.len());
        let (b, reach) = (w.centres.bbox, w.centres.r_max + BOX_MARGIN_M);
        let old_near = |i: usize, j: usize| {
            let xc = g.x0 + (i as f64 + 0.5) * g.cx;
            let yc = g.y0 + (j as f64 + 0.5) * g.cy;
            let dx = (b[0] - xc).max(xc - b[1]).max(0.0);
            let dy = (b[2] - yc).max(yc - b[3]).max(0.0);
            dx * dx + dy * dy <= reach * reach
        };
        let mut points = Vec::new();
        for _ in 0..20_000 {
            points.push([1e-3 + 0.02 * rand(), 0.011 + 0.01 * rand()]);
        }
        for _ in 0..20_000 {
            // On a disk's rim (a little in or out), then to a corner of its cell.
            let (q, r) = disks[(rand() * disks.len() as f64) as usize];
            let (a, d) = (
                std::f64::consts::TAU * rand(),
                r * (1.0 + 4e-3 * (rand() - 0.5)),
            );
            let p = [q[0] + d * a.cos(), q[1] + d * a.sin()];
            points.push(p);
            if let Some((i, j)) = g.cell_of(p[0], p[1]) {
                let ex = if rand() < 0.5 { 0.0 } else { 1.0 - 1e-9 };
                let ey = if rand() < 0.5 { 0.0 } else { 1.0 - 1e-9 };
                points.push([g.x0 + (i as f64 + ex) * g.cx, g.y0 + (j as f64 + ey) * g.cy]);
            }
        }
        for _ in 0..20_000 {
            // About the reach from the centres' box, within a cell: the filter's edge.
            let (a, d) = (
                std::f64::consts::TAU * rand(),
                reach + 2.0 * g.cx * (rand() - 0.5),
            );
            // Beside a side of the box, and beyond its corner in that direction.
            let (along_x, along_y) = (b[0] + (b[1] - b[0]) * rand(), b[2] + (b[3] - b[2]) * rand());
            let (side_x, side_y) = (
                if a.cos() > 0.0 { b[1] } else { b[0] },
                if a.sin() > 0.0 { b[3] } else { b[2] },
            );
            points.push([side_x + d * a.cos().signum(), along_y]);
            points.push([along_x, side_y + d * a.sin().signum()]);
            points.push([side_x + d * a.cos(), side_y + d * a.sin()]);
        }
        let (mut covered, mut widened) = (0, 0);
        for p in points {
            let Some((i, j)) = g.cell_of(p[0], p[1]) else {
                continue;
            };
            let raw = f32::from_bits(s.cells[j * g.nx + i].load(Relaxed));
            let mut want = raw;
            let mut any = false;
            for &(q, r) in &disks {
                if g.covers(&q, r, i, j) {
                    any = true;
                    want = want.min(q[2].max(g.z_min) as f32);
                }
            }
            let near = s.near_pending(p[0], p[1]);
            assert!(
                !any || near,
                "({}, {}) in a pending disk, filtered out",
                p[0],
                p[1]
            );
            assert!(!old_near(i, j) || near, "({}, {}) kept before", p[0], p[1]);
            assert_eq!(s.top_at(p[0], p[1]).to_bits(), (want as f64).to_bits());
            covered += usize::from(any);
            // The point itself outside the reach of the unwidened box, its centre inside.
            let dx = (b[0] - p[0]).max(p[0] - b[1]).max(0.0);
            let dy = (b[2] - p[1]).max(p[1] - b[3]).max(0.0);
            widened += usize::from(old_near(i, j) && dx * dx + dy * dy > reach * reach);
        }
        assert!(covered > 10_000, "{covered} points covered");
        assert!(widened > 1000, "{widened} points kept by the widening");
    }
}
