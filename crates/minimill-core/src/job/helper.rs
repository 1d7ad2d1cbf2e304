//! A job's second thread: it runs one closure beside the calling thread's
//! work and goes back to sleep; the calling thread takes the closure back
//! and runs it itself when the helper has not started it by the time its own
//! work is done (on a loaded machine the helper may wait for a CPU longer
//! than the work takes). Started on first use, one per job, ended when the
//! job is dropped.
//!
//! [`Helper::join`] lends the helper a closure that borrows the caller's
//! stack: the borrow's lifetime is erased to hand it over, and `join` does
//! not return — nor unwind — before the closure has run to its end on one of
//! the two threads, so the borrow never outlives its data (the argument of
//! `std::thread::scope`, without a thread start per call).
//!
//! The calling thread's work gets a [`Lent`]: with it, that work can take
//! the closure back as soon as it needs the closure's results (when the
//! helper has not started it), and say how long it waited for them, so that
//! [`Joined`] counts only the time it worked.

use std::cell::Cell;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The closure lent to the helper, its lifetime erased (see the module doc).
struct Task(*mut (dyn FnMut() + Send + 'static));

// SAFETY: the pointee is `Send` and is called by one thread at a time (the
// slot's state says which); `Helper::join` keeps it alive until it has run.
unsafe impl Send for Task {}

/// What the helper's slot holds.
enum Slot {
    Idle,
    /// A closure waits for the helper (or for the caller to take it back).
    Posted(Task),
    /// The helper runs it.
    Running,
    /// The helper ran it, in this long (`Some`: it panicked, with this payload).
    Done(Duration, Option<Box<dyn std::any::Any + Send>>),
    Quit,
}

struct Shared {
    slot: Mutex<Slot>,
    /// The helper waits here for a closure.
    posted: Condvar,
    /// The caller waits here for the helper to finish one.
    done: Condvar,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, Slot> {
        // The lock is never held while user code runs, so it cannot be poisoned
        // by a panic in it; take it whatever.
        self.slot.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// How a [`Helper::join`] went.
#[derive(Debug, Clone, Copy)]
pub(super) struct Joined {
    /// The helper had not started the closure when this thread's work was
    /// done: this thread ran it after its own.
    pub taken_back: bool,
    /// How long this thread's own work took (without the waits it
    /// declared, [`Lent::waited`], nor the closure if taken back).
    pub ran: Duration,
    /// How long the helper's took (zero when taken back).
    pub helper_ran: Duration,
    /// From the post to both done.
    pub wall: Duration,
}

impl Joined {
    /// Whether the second thread did not pay: the helper had not started,
    /// or the two works did not overlap by a tenth of their sum — the two
    /// threads took turns on one CPU (on a loaded machine the woken helper
    /// may even take this thread's CPU until it is done).
    pub fn late(&self) -> bool {
        self.taken_back || 10 * self.wall.as_nanos() > 9 * (self.ran + self.helper_ran).as_nanos()
    }
}

/// A second thread for [`Helper::join`].
pub(super) struct Helper {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
}

impl std::fmt::Debug for Helper {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Helper")
    }
}

impl Helper {
    /// Start the thread; `None` if the system refuses one.
    pub fn start() -> Option<Helper> {
        let shared = Arc::new(Shared {
            slot: Mutex::new(Slot::Idle),
            posted: Condvar::new(),
            done: Condvar::new(),
        });
        let s = Arc::clone(&shared);
        let thread = std::thread::Builder::new()
            .name("minimill-axis".into())
            .stack_size(256 * 1024)
            .spawn(move || work(&s))
            .ok()?;
        Some(Helper {
            shared,
            thread: Some(thread),
        })
    }

    /// Run `a` on the helper thread and `b` on this one; `a` runs here after
    /// `b` if the helper has not started it by then (or earlier, when `b`
    /// calls [`Lent::take_back`]). Returns when both have run, saying whether
    /// the helper was late (see [`Joined`]); a panic in either is resumed
    /// here after both have ended.
    pub fn join<A: FnOnce() + Send, B: FnOnce(&Lent<'_>)>(&self, a: A, b: B) -> Joined {
        let mut a = Some(a);
        let mut call = move || {
            if let Some(a) = a.take() {
                a()
            }
        };
        let ptr: *mut (dyn FnMut() + Send + '_) = &mut call;
        // SAFETY: a fat pointer to the same closure with its lifetime erased;
        // this function does not return or unwind before the closure has run
        // to its end (below), so it is never used after `call` is gone.
        let ptr: *mut (dyn FnMut() + Send + 'static) = unsafe { std::mem::transmute(ptr) };
        {
            let mut slot = self.shared.lock();
            *slot = Slot::Posted(Task(ptr));
        }
        let posted = Instant::now();
        self.shared.posted.notify_one();
        let lent = Lent {
            shared: &self.shared,
            call: ptr,
            taken_back: Cell::new(None),
            waited: Cell::new(Duration::ZERO),
        };
        let start = Instant::now();
        let here = catch_unwind(AssertUnwindSafe(|| b(&lent)));
        let mut ran = start.elapsed().saturating_sub(lent.waited.get());
        if let Some(t) = lent.taken_back.take() {
            // Taken back inside `b`: the closure's time is not `b`'s own work.
            ran = ran.saturating_sub(t.0);
            lent.taken_back.set(Some(t));
        } else {
            // Take it back now if the helper has not started it.
            lent.take_back();
        }
        let mut joined = Joined {
            taken_back: false,
            ran,
            helper_ran: Duration::ZERO,
            wall: Duration::ZERO,
        };
        let there = match lent.taken_back.take() {
            Some((_, p)) => {
                joined.taken_back = true;
                p
            }
            None => {
                let mut slot = self.shared.lock();
                loop {
                    match std::mem::replace(&mut *slot, Slot::Idle) {
                        Slot::Running => {
                            *slot = Slot::Running;
                            slot = self
                                .shared
                                .done
                                .wait(slot)
                                .unwrap_or_else(|e| e.into_inner());
                        }
                        Slot::Done(took, p) => {
                            joined.helper_ran = took;
                            break p;
                        }
                        Slot::Posted(_) | Slot::Idle | Slot::Quit => {
                            unreachable!("taken back above, or started")
                        }
                    }
                }
            }
        };
        joined.wall = posted.elapsed();
        if let Err(p) = here {
            resume_unwind(p);
        }
        if let Some(p) = there {
            resume_unwind(p);
        }
        joined
    }
}

/// What [`Helper::join`]'s work on the calling thread may do with the
/// closure lent to the helper.
pub(super) struct Lent<'h> {
    shared: &'h Shared,
    call: *mut (dyn FnMut() + Send + 'static),
    /// Set when the closure ran here: how long, and its panic if it panicked.
    taken_back: Cell<Option<TakenBack>>,
    waited: Cell<Duration>,
}

/// How long a taken-back closure ran here, and its panic if it panicked.
type TakenBack = (Duration, Option<Box<dyn std::any::Any + Send>>);

impl Lent<'_> {
    /// Run the closure here now if the helper has not started it (then it
    /// has run to its end on return); nothing if the helper has started it
    /// or it was taken back before. A panic in it is resumed by `join`.
    pub fn take_back(&self) {
        {
            let mut slot = self.shared.lock();
            if !matches!(*slot, Slot::Posted(_)) {
                return;
            }
            *slot = Slot::Idle;
        }
        let t0 = Instant::now();
        // SAFETY: taken out of the slot, so the helper will never call it;
        // `join` keeps it alive until it returns.
        let p = catch_unwind(AssertUnwindSafe(|| unsafe { (*self.call)() })).err();
        self.taken_back.set(Some((t0.elapsed(), p)));
    }

    /// Count `d` as time this thread waited for the helper's results, not
    /// as its work ([`Joined::ran`]).
    pub fn waited(&self, d: Duration) {
        self.waited.set(self.waited.get() + d);
    }

    /// Block until the closure has run to its end: taken back if the helper
    /// has not started it, else waiting (asleep) for the helper to finish.
    /// The time asleep counts as waited.
    pub fn wait_for_helper(&self) {
        self.take_back();
        let t0 = Instant::now();
        let mut slot = self.shared.lock();
        while matches!(*slot, Slot::Running) {
            slot = self
                .shared
                .done
                .wait(slot)
                .unwrap_or_else(|e| e.into_inner());
        }
        drop(slot);
        self.waited(t0.elapsed());
    }
}

#[cfg(test)]
impl Helper {
    /// A helper whose thread never starts a closure (tests of the take-back).
    pub(in crate::job) fn without_thread() -> Helper {
        Helper {
            shared: Arc::new(Shared {
                slot: Mutex::new(Slot::Idle),
                posted: Condvar::new(),
                done: Condvar::new(),
            }),
            thread: None,
        }
    }
}

/// The helper thread's loop.
fn work(s: &Shared) {
    let mut slot = s.lock();
    loop {
        match std::mem::replace(&mut *slot, Slot::Idle) {
            Slot::Posted(Task(f)) => {
                *slot = Slot::Running;
                drop(slot);
                // SAFETY: posted by `Helper::join`, which keeps the closure
                // alive and does not touch it until the slot says `Done`.
                let t0 = Instant::now();
                let r = catch_unwind(AssertUnwindSafe(|| unsafe { (*f)() })).err();
                let took = t0.elapsed();
                slot = s.lock();
                *slot = Slot::Done(took, r);
                s.done.notify_one();
            }
            Slot::Quit => return,
            other => {
                *slot = other;
                slot = s.posted.wait(slot).unwrap_or_else(|e| e.into_inner());
            }
        }
    }
}

impl Drop for Helper {
    fn drop(&mut self) {
        *self.shared.lock() = Slot::Quit;
        self.shared.posted.notify_one();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Helper;

    /// Both closures run, each once, whichever thread runs the first; their
    /// borrows of this stack frame see every write; a panic in either comes
    /// back here and leaves the helper usable.
    #[test]
    fn join_runs_both_and_returns_panics() {
        let h = Helper::start().unwrap();
        for n in [0usize, 1, 1000, 100_000] {
            let (mut a, mut b) = (vec![0u64; 4], vec![0u64; 4]);
            h.join(
                || (0..n).for_each(|i| a[i % 4] += i as u64),
                |_| (0..n).for_each(|i| b[i % 4] += 2 * i as u64),
            );
            let sum = |v: &[u64]| v.iter().sum::<u64>();
            let gauss = (n as u64) * (n as u64).saturating_sub(1) / 2;
            assert_eq!((sum(&a), sum(&b)), (gauss, 2 * gauss));
        }
        let p = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            h.join(|| panic!("there"), |_| ())
        }));
        assert!(p.is_err());
        let p = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            h.join(|| (), |_| panic!("here"))
        }));
        assert!(p.is_err());
        let mut x = 0;
        h.join(|| x = 7, |_| ());
        assert_eq!(x, 7);
    }

    /// The calling thread's work takes the closure back when the helper has
    /// not started it (here a helper without a thread: it never does): the
    /// closure has then run to its end, once, before `take_back` returns, and
    /// its time is not the calling work's; a panic in it comes back from
    /// `join`. With a real helper it runs once whichever thread runs it.
    #[test]
    fn take_back_runs_it_here_when_the_helper_has_not_started() {
        let h = Helper::without_thread();
        let mut x = 0;
        let mut seen = None;
        let j = h.join(
            || {
                std::thread::sleep(std::time::Duration::from_millis(30));
                x += 1
            },
            |lent| {
                lent.take_back();
                lent.take_back();
                seen = Some(std::time::Instant::now());
            },
        );
        assert!(seen.is_some() && j.taken_back && j.late());
        assert!(j.ran < std::time::Duration::from_millis(30), "{:?}", j.ran);
        assert_eq!(x, 1);
        let p = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            h.join(|| panic!("taken back"), |lent| lent.take_back())
        }));
        assert!(p.is_err());
        let real = Helper::start().unwrap();
        for _ in 0..50 {
            let mut y = 0;
            real.join(|| y += 1, |lent| lent.take_back());
            assert_eq!(y, 1);
        }
    }

    /// Late: taken back, or the two works overlapped by less than a tenth
    /// of their sum.
    #[test]
    fn late_is_taken_back_or_no_overlap() {
        let ms = std::time::Duration::from_millis;
        let j = |taken_back, ran, helper_ran, wall| super::Joined {
            taken_back,
            ran: ms(ran),
            helper_ran: ms(helper_ran),
            wall: ms(wall),
        };
        assert!(j(true, 10, 0, 20).late());
        assert!(!j(false, 4, 10, 11).late());
        assert!(!j(false, 10, 10, 17).late());
        assert!(j(false, 10, 10, 19).late());
        assert!(j(false, 3, 9, 12).late());
    }
}
