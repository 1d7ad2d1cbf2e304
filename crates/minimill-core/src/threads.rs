//! Whether a job may start threads beside the ticking one: one rule for all of
//! them.
//!
//! A job may run work on other threads: its axes' passes and the next chunk's
//! sampling ([`crate::job`]'s helper), the chatter monitor's analysis
//! ([`crate::cutting::monitor_feed`]), the height map's removal
//! ([`crate::cutting::stock`]'s `behind`) and the recording's prefault
//! ([`crate::prefault`]). Each gives the same results to the bit as the one
//! thread does, and each asks [`allowed`] before it starts.

/// Whether a job may start threads beside the ticking one: not when
/// `MINIMILL_THREADS=1` is set (read at every call, so at every job's start),
/// nor with one CPU for this process.
pub fn allowed() -> bool {
    static CPUS: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    let cpus = *CPUS.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    cpus >= 2 && std::env::var("MINIMILL_THREADS").map_or(true, |v| v.trim() != "1")
}
