//! The pages of a job's recording faulted in on a second thread (Linux
//! `madvise(MADV_POPULATE_WRITE)`), ahead of the ticking thread that fills them.
//!
//! # Why
//! A job's recording is tens of megabytes (the six-minute raster pocket at the default
//! 1 kHz: ≈ 60 MB over its columns), reserved at the start and written by the ticking
//! thread as the run goes. Each 4 KB page's first write is a page fault there: the
//! kernel's time, ≈ 3.5 µs a fault on the benchmark's virtual machine (`ru_stime` over
//! `ru_minflt`), ≈ 15 000 faults and ≈ 50 ms on the pocket. Faulted in by a second
//! thread at the first chunk, in slices taken from every column in turn, the pages are
//! there before the ticks reach them. (Huge pages, `MADV_HUGEPAGE`, made the faults
//! fewer but the kernel's time longer; populating on the ticking thread itself saved
//! nothing: the time is the kernel's per page, not the fault's entry.)
//!
//! Populating changes no byte a program can see: a page not yet present is given as
//! the first write would get it (zeroed), a present page is left as it is, and the
//! ticking thread's writes, before, during or after, stay. Not with `MINIMILL_THREADS=1`
//! or one CPU, nor on another system, where the first writes fault as before.

use std::thread::JoinHandle;

/// A buffer under this is left alone (its faults cost less than a thread's start).
const MIN_BYTES: usize = 1 << 20;
/// Bytes of each buffer populated in turn: small enough that every column is ahead of
/// the ticks early (the ticks fill ≈ 60 MB a second, the populating ≈ 1 GB), and that
/// the ticking thread is not held up by it: `madvise` holds the process's `mmap_lock`
/// for reading while it populates a slice, and the ticking thread's `malloc` growing
/// the heap (`brk`, ≈ 70 times on the pocket, most of them in its first chunk) waits
/// for the lock's writing side until the slice is done. With 256 KB slices (≈ 0.11 ms
/// each) the pocket's first chunk took 31–36 ms instead of 12–13 ms without the
/// populating (214 waits of the ticking thread in `brk`, `perf record -e
/// sched:sched_switch -g`); with 16 KB (4 pages, ≈ 15 µs) 15–19 ms (44 shorter waits),
/// and the ≈ 3 800 calls cost the second thread ≈ 4 ms more.
const SLICE: usize = 16 << 10;

/// The spans `(start, bytes)` of buffers' reserved capacity to populate.
#[derive(Debug, Default)]
pub struct Spans(Vec<(usize, usize)>);

impl Spans {
    /// `v`'s reserved capacity, if at least [`MIN_BYTES`].
    pub fn add<T>(&mut self, v: &Vec<T>) {
        let bytes = v.capacity().saturating_mul(std::mem::size_of::<T>());
        if bytes >= MIN_BYTES {
            self.0.push((v.as_ptr() as usize, bytes));
        }
    }

    /// Populate the spans on a new thread (see the module documentation); `None` where
    /// there is nothing to do or no second thread to be had. The caller joins the
    /// handle before the buffers can be freed or reallocated.
    pub fn populate(self) -> Option<JoinHandle<()>> {
        if self.0.is_empty() || !cfg!(target_os = "linux") || !crate::threads::allowed() {
            return None;
        }
        std::thread::Builder::new()
            .name("minimill-prefault".into())
            .spawn(move || {
                let Some(page) = page_size() else {
                    return;
                };
                // Each buffer's whole pages `[a, b)` (`madvise` takes a page-aligned
                // start), in slices that start on page boundaries. (Slices cut from the
                // buffer's own start and each rounded inwards left out the page that
                // straddled every boundary, for the ticks to fault: every 64th page
                // with 256 KB slices, every fourth with 16 KB; 1 200 and 4 600 of the
                // ticking thread's faults on the pocket.)
                let slice = SLICE.next_multiple_of(page);
                let pages: Vec<(usize, usize)> = self
                    .0
                    .iter()
                    .map(|&(start, bytes)| {
                        (start.next_multiple_of(page), (start + bytes) & !(page - 1))
                    })
                    .collect();
                let mut off = 0;
                while pages.iter().any(|&(a, b)| a + off < b) {
                    for &(a, b) in &pages {
                        if a + off < b {
                            populate(a + off, slice.min(b - a - off));
                        }
                    }
                    off += slice;
                }
            })
            .ok()
    }
}

/// The system's page size, bytes; `None` if it is not a power of two.
#[cfg(target_os = "linux")]
fn page_size() -> Option<usize> {
    // SAFETY: `sysconf` reads a constant of the system.
    let page = usize::try_from(unsafe { libc::sysconf(libc::_SC_PAGESIZE) }).ok()?;
    page.is_power_of_two().then_some(page)
}

#[cfg(not(target_os = "linux"))]
fn page_size() -> Option<usize> {
    None
}

/// Fault in the pages `[a, a + bytes)` as writes would (`a` on a page boundary).
#[cfg(target_os = "linux")]
fn populate(a: usize, bytes: usize) {
    // SAFETY: the pages lie inside a buffer its owner keeps allocated until it has
    // joined this thread (`Spans::populate`, which takes its whole pages);
    // MADV_POPULATE_WRITE faults in what is not present as a write would, and changes
    // no byte of what is. A failure (an older kernel) changes nothing, so its result is
    // not looked at.
    unsafe {
        libc::madvise(a as *mut libc::c_void, bytes, libc::MADV_POPULATE_WRITE);
    }
}

#[cfg(not(target_os = "linux"))]
fn populate(_start: usize, _bytes: usize) {}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every whole page of a reserved buffer is resident once the populating thread
    /// is done (the kernel's `mincore`), none left out between slices.
    #[cfg(target_os = "linux")]
    #[test]
    fn every_whole_page_is_populated() {
        let v: Vec<u8> = Vec::with_capacity((5 << 20) + 12_345);
        let mut spans = Spans::default();
        spans.add(&v);
        let Some(handle) = spans.populate() else {
            return; // one CPU or MINIMILL_THREADS=1: nothing is populated
        };
        handle.join().unwrap();
        let page = page_size().unwrap();
        let start = v.as_ptr() as usize;
        let a = start.next_multiple_of(page);
        let b = (start + v.capacity()) & !(page - 1);
        let mut resident = vec![0u8; (b - a) / page];
        // SAFETY: `[a, b)` is whole pages of `v`'s allocation, `resident` one byte a page.
        let rc = unsafe { libc::mincore(a as *mut libc::c_void, b - a, resident.as_mut_ptr()) };
        assert_eq!(rc, 0);
        let missing: Vec<usize> = (0..resident.len())
            .filter(|&i| resident[i] & 1 == 0)
            .collect();
        assert!(
            missing.is_empty(),
            "{} of {} pages not resident, first {:?}",
            missing.len(),
            resident.len(),
            &missing[..missing.len().min(5)]
        );
    }

    /// Buffers populated while a thread writes them hold what it wrote: every value,
    /// written before, during and after the populating thread's run.
    #[test]
    fn populated_buffers_hold_what_is_written() {
        let n = 3 << 20;
        let mut a: Vec<f64> = Vec::with_capacity(n);
        let mut b: Vec<u32> = Vec::with_capacity(n);
        a.extend((0..1000).map(|k| k as f64));
        let mut spans = Spans::default();
        spans.add(&a);
        spans.add(&b);
        let handle = spans.populate();
        // `extend` within the reserved capacity does not reallocate.
        a.extend((1000..n).map(|k| k as f64 * 0.5 + 1.0));
        b.extend((0..n as u32).map(|k| k ^ 0x5a5a));
        if let Some(h) = handle {
            h.join().unwrap();
        }
        assert!(a[..1000].iter().enumerate().all(|(k, &x)| x == k as f64));
        assert!(a[1000..]
            .iter()
            .enumerate()
            .all(|(k, &x)| x == (k + 1000) as f64 * 0.5 + 1.0));
        assert!(b.iter().enumerate().all(|(k, &x)| x == k as u32 ^ 0x5a5a));
    }
}
