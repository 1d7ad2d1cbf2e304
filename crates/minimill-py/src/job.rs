//! Binding of the job simulation (see `_core.pyi`): the `JobSimulator` class,
//! fed the planner's setpoints chunk by chunk, and `simulate_job`, the whole
//! trajectory as one chunk.
//!
//! `JobSimulator.feed` runs `minimill_core::job::JobSim` in sub-chunks of about
//! 0.1 s of simulated time with cutting (2 s without) with the GIL released; between them it answers
//! Ctrl-C (`KeyboardInterrupt`) (and `simulate_job` calls `progress(fraction)`).
//! No physics here.
//!
//! The result is [`crate::job_out::JobDict`] (`_core.pyi`: `JobDict`).

use crate::guard::{seed as check_seed, without_gil_machine, AnyInt};
use crate::job_out::JobDict;
use crate::motion::MotionSampler;
use crate::read::{axis_params, to_py_err};
use minimill_core::cutting::RpmRange;
use minimill_core::job::{JobChunk, JobSim, PlanFeed, AXES};
use minimill_core::params::AxisParams;
use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A C-contiguous (n, 3) float array as a flat row-major slice.
fn rows3<'a>(name: &str, a: &'a PyReadonlyArray2<'_, f64>) -> PyResult<&'a [f64]> {
    let shape = a.shape();
    if shape[1] != 3 {
        return Err(PyValueError::new_err(format!(
            "{name}: must have shape (n, 3), got {shape:?}"
        )));
    }
    a.as_slice().map_err(|_| {
        PyValueError::new_err(format!(
            "{name}: must be C-contiguous (use np.ascontiguousarray)"
        ))
    })
}

fn ints<'a>(name: &str, a: &'a PyReadonlyArray1<'_, i32>) -> PyResult<&'a [i32]> {
    a.as_slice()
        .map_err(|_| PyValueError::new_err(format!("{name}: must be contiguous")))
}

/// The numpy arrays of a chunk as slices (no copy).
fn job_chunk<'a>(
    ref_pos: &'a PyReadonlyArray2<'_, f64>,
    ref_vel: &'a PyReadonlyArray2<'_, f64>,
    ref_acc: &'a PyReadonlyArray2<'_, f64>,
    line: &'a PyReadonlyArray1<'_, i32>,
    path_index: &'a PyReadonlyArray1<'_, i32>,
    spindle_rpm: &'a Option<PyReadonlyArray1<'_, f64>>,
    cutter: &'a Option<PyReadonlyArray1<'_, i32>>,
) -> PyResult<JobChunk<'a>> {
    Ok(JobChunk {
        ref_pos: rows3("ref_pos", ref_pos)?,
        ref_vel: rows3("ref_vel", ref_vel)?,
        ref_acc: rows3("ref_acc", ref_acc)?,
        line: ints("line", line)?,
        path_index: ints("path_index", path_index)?,
        spindle_rpm: spindle_rpm
            .as_ref()
            .map(|r| {
                r.as_slice()
                    .map_err(|_| PyValueError::new_err("spindle_rpm: must be contiguous"))
            })
            .transpose()?,
        cutter: cutter.as_ref().map(|c| ints("cutter", c)).transpose()?,
    })
}

/// The three axis dicts (x, y, z) as core parameters.
fn axes_params(axes: &Bound<'_, PyAny>) -> PyResult<[AxisParams; 3]> {
    let list: Vec<Bound<'_, PyAny>> = axes
        .try_iter()
        .and_then(|it| it.collect::<PyResult<Vec<_>>>())
        .map_err(|_| PyValueError::new_err("axes: must be a list of three axis dicts (x, y, z)"))?;
    if list.len() != 3 {
        return Err(PyValueError::new_err(format!(
            "axes: must hold three axis dicts (x, y, z), got {}",
            list.len()
        )));
    }
    let mut params = Vec::with_capacity(3);
    for (a, d) in list.iter().enumerate() {
        params.push(axis_params(d, AXES[a])?);
    }
    params
        .try_into()
        .map_err(|_| PyRuntimeError::new_err("axes"))
}

/// A checked `JobSim` with its cutting process (if `cutting` is enabled);
/// `no_ticks`: the error for a job without a tick (default names `total_ticks`).
#[allow(clippy::too_many_arguments)]
fn new_sim(
    axes: &Bound<'_, PyAny>,
    servo_rate_hz: f64,
    path: &PyReadonlyArray2<'_, f64>,
    total_ticks: AnyInt,
    record_every: AnyInt,
    seed: AnyInt,
    initial_position: [f64; 3],
    cutting: Option<&Bound<'_, PyDict>>,
    rpm_range: impl FnOnce() -> PyResult<RpmRange>,
    no_ticks: Option<&str>,
) -> PyResult<JobSim> {
    let params = axes_params(axes)?;
    let record_every = match record_every.to_usize() {
        Some(r) if r >= 1 => r,
        _ => {
            return Err(PyValueError::new_err(format!(
                "record_every: must be >= 1, got {record_every}"
            )))
        }
    };
    if total_ticks.0 < 1 || total_ticks.0 > (usize::MAX / 3) as i128 {
        return Err(PyValueError::new_err(match no_ticks {
            Some(msg) if total_ticks.0 < 1 => msg.to_string(),
            _ => format!("total_ticks: must be >= 1, got {total_ticks}"),
        }));
    }
    let seed = check_seed(seed)?;
    let path = rows3("path", path)?;
    let mut sim = JobSim::new(
        &params,
        servo_rate_hz,
        path,
        total_ticks.0 as usize,
        record_every,
        seed,
        initial_position,
    )
    .map_err(|(a, e)| to_py_err(e, AXES.get(a).copied().unwrap_or("?")))?;
    // Cutting (machine sections tool/material/stock/cutting, and the spindle's speed range).
    let cut = match cutting {
        Some(d) => crate::read::cutting_params(d)?,
        None => None,
    };
    if let Some((cp, cutters)) = &cut {
        sim.set_cutting(cp, cutters, &params, rpm_range()?)
            .map_err(crate::read::machine_err)?;
    }
    Ok(sim)
}

/// Check the whole chunk (its setpoints' values only if not known `finite`,
/// `JobSim::check_chunk_finite`), then run it in sub-chunks of about 0.1 s of
/// simulated time with cutting, 2 s without, with the GIL released, answering Ctrl-C (and calling
/// `progress(fraction of the job)`) between them (on the main thread; on
/// another thread in one piece). Returns the ticks run.
fn feed_sim(
    py: Python<'_>,
    sim: &mut JobSim,
    chunk: &JobChunk<'_>,
    finite: bool,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<usize> {
    if sim.finished() && chunk.is_empty() {
        return Ok(0);
    }
    sim.check_chunk_finite(chunk, finite)
        .map_err(crate::read::machine_err)?;
    // Only the main thread answers Ctrl-C; elsewhere one GIL-free run (taking
    // the GIL back between sub-chunks would wait out the other thread's switch
    // interval, 5 ms, every 0.1 s of simulated time).
    let threading = py.import("threading")?;
    let on_main = threading
        .call_method0("current_thread")?
        .is(&threading.call_method0("main_thread")?);
    // Without cutting a job runs at ≈ 1000× real time, so 2 s of it take
    // ≈ 2 ms, and the core's axis passes on two threads want long chunks
    // (`minimill_core::job::PARALLEL_MIN_TICKS`); with cutting, 0.1 s takes
    // up to ≈ 5 ms.
    let sub_s = if sim.has_cutting() { 0.1 } else { 2.0 };
    let sub = if on_main {
        ((sub_s / sim.period()).ceil() as usize).max(1)
    } else {
        chunk.len().max(1)
    };
    let total = sim.ticks_total() as f64;
    let mut ran = 0;
    let mut a = 0;
    while a < chunk.len() && !sim.finished() {
        let b = chunk.len().min(a + sub);
        let part = chunk.slice(a, b);
        // Checked whole above: the slices run unchecked (`JobSim::run_checked`).
        ran += without_gil_machine(py, || Ok(sim.run_checked(&part)))?;
        a = b;
        py.check_signals()?;
        if let Some(cb) = progress {
            cb.call1((sim.ticks_done() as f64 / total,))?;
        }
    }
    Ok(ran)
}

/// `per_move[k]` for every tick's move `k` (a per-move column spread over the ticks).
/// The moves are checked first, then spread by plain indexing: the collect of
/// `Result`s this was (through `GenericShunt`, without the length known ahead, a
/// `Vec` grown by doubling) was 0.75 % of the ticking thread's samples on the
/// pocket, each chunk's two columns of 10 000 ticks; spread so, 0.3 %.
fn gather<T: Copy>(name: &str, per_move: &[T], moves: &[i32]) -> PyResult<Vec<T>> {
    if let Some(&k) = moves
        .iter()
        .find(|&&k| usize::try_from(k).map_or(true, |k| k >= per_move.len()))
    {
        return Err(PyValueError::new_err(format!(
            "{name}: has {} moves, the plan samples move {k}",
            per_move.len()
        )));
    }
    Ok(moves.iter().map(|&k| per_move[k as usize]).collect())
}

impl JobSimulator {
    /// `feed_plan` without cutting: the core's [`PlanFeed`] samples the ticks
    /// (and the next chunk ahead, while it waits for its second thread) and
    /// runs them in one GIL-free call (a chunk of 2 s at most, as `feed`'s
    /// sub-chunks); the per-move columns, which only cutting reads, are
    /// checked to cover the ticks' moves, as `gather` does.
    fn feed_plan_ahead(
        &mut self,
        py: Python<'_>,
        sampler: PyRef<'_, MotionSampler>,
        start: AnyInt,
        stop: AnyInt,
        spindle_rpm: &Option<PyReadonlyArray1<'_, f64>>,
        cutter: &Option<PyReadonlyArray1<'_, i32>>,
    ) -> PyResult<usize> {
        let (start, stop) = sampler.range(start, stop)?;
        if self.sim.finished() && start == stop {
            return Ok(0);
        }
        // As `feed_sim`'s check of the whole chunk before any of it runs.
        self.sim
            .check_room(stop - start)
            .map_err(crate::read::machine_err)?;
        let sampler = sampler.into_pyobject(py)?;
        self.fed_from(&sampler);
        if let Some(c) = cutter {
            ints("cutter", c)?;
        }
        let columns = [
            ("spindle_rpm", spindle_rpm.as_ref().map(|a| a.len())),
            ("cutter", cutter.as_ref().map(|a| a.len())),
        ];
        let moves = |mi: &[i32]| -> minimill_core::error::Result<()> {
            for (name, len) in columns {
                let Some(len) = len else { continue };
                if let Some(&k) = mi
                    .iter()
                    .find(|&&k| usize::try_from(k).map_or(true, |k| k >= len))
                {
                    return Err(minimill_core::error::Error::input(
                        name,
                        format!("has {len} moves, the plan samples move {k}"),
                    ));
                }
            }
            Ok(())
        };
        // As `feed_sim`: at most 2 s of simulated time per GIL-free run, with
        // Ctrl-C answered between them.
        let sub = ((2.0 / self.sim.period()).ceil() as usize).max(1);
        let inner = &sampler.get().inner;
        let mut ran = 0;
        let mut a = start;
        while a < stop && !self.sim.finished() {
            let b = stop.min(a + sub);
            let (sim, feed) = (&mut self.sim, &mut self.plan_feed);
            ran += without_gil_machine(py, || feed.feed(sim, inner, a, b, moves))?;
            a = b;
            py.check_signals()?;
        }
        Ok(ran)
    }
}

impl JobSimulator {
    /// `feed_plan`'s buffers for a call with `sampler`: kept if the last call had
    /// the same one, else afresh (another plan: nothing sampled ahead is of use).
    fn fed_from(&mut self, sampler: &Bound<'_, MotionSampler>) {
        if self.fed_by.as_ref().map(|s| s.as_ptr()) != Some(sampler.as_ptr()) {
            self.plan_feed = PlanFeed::default();
            self.fed_by = Some(sampler.clone().unbind());
        }
    }

    /// `feed_plan` with cutting: the core's [`PlanFeed`] samples the ticks (GIL-free;
    /// or takes them sampled ahead), and while `feed_sim` runs them the job's second
    /// thread samples the next chunk of the same length (`PlanFeed::run_beside`), so
    /// that the ticking thread does not; the per-move columns spread over the ticks'
    /// moves (`gather`) on this thread.
    fn feed_plan_beside(
        &mut self,
        py: Python<'_>,
        sampler: PyRef<'_, MotionSampler>,
        start: AnyInt,
        stop: AnyInt,
        spindle_rpm: &Option<PyReadonlyArray1<'_, f64>>,
        cutter: &Option<PyReadonlyArray1<'_, i32>>,
    ) -> PyResult<usize> {
        let (start, stop) = sampler.range(start, stop)?;
        let sampler = sampler.into_pyobject(py)?;
        self.fed_from(&sampler);
        let inner = &sampler.get().inner;
        let feed = &mut self.plan_feed;
        without_gil_machine(py, || feed.sample(inner, start, stop))?;
        let rpm = spindle_rpm.as_ref().map(crate::guard::slice);
        feed.run_beside(&mut self.sim, inner, |sim, chunk, moves, finite| {
            let rpm = match &rpm {
                Some(r) => Some(gather("spindle_rpm", r, moves)?),
                None => None,
            };
            let cut = match cutter {
                Some(c) => Some(gather("cutter", ints("cutter", c)?, moves)?),
                None => None,
            };
            let chunk = JobChunk {
                spindle_rpm: rpm.as_deref(),
                cutter: cut.as_deref(),
                ..*chunk
            };
            feed_sim(py, sim, &chunk, finite, None)
        })
    }
}

/// A job simulation fed the planner's setpoints chunk by chunk.
#[pyclass(module = "minimill._core")]
pub struct JobSimulator {
    sim: JobSim,
    taken: bool,
    /// `feed_plan`'s buffers (the core samples the next chunk ahead in them),
    /// and the sampler they were filled from.
    plan_feed: PlanFeed,
    fed_by: Option<Py<MotionSampler>>,
}

// The interpreter allocates a Python object's storage 16-aligned (`PyObject_Malloc`):
// a pyclass needing more would be misaligned, and aligned vector loads of its fields
// fault (a JobSim holding 128-aligned buffers inline did, session 13).
const _: () = assert!(std::mem::align_of::<JobSimulator>() <= 16);
const _: () = assert!(std::mem::align_of::<crate::motion::MotionSampler>() <= 16);

#[pymethods]
impl JobSimulator {
    #[new]
    #[pyo3(signature = (axes, servo_rate_hz, path, total_ticks, record_every, seed, initial_position,
                        cutting = None, spindle_rpm_range = None, rapid_segments = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        axes: &Bound<'_, PyAny>,
        servo_rate_hz: f64,
        path: PyReadonlyArray2<'_, f64>,
        total_ticks: AnyInt,
        record_every: AnyInt,
        seed: AnyInt,
        initial_position: [f64; 3],
        cutting: Option<Bound<'_, PyDict>>,
        spindle_rpm_range: Option<(f64, f64)>,
        rapid_segments: Option<PyReadonlyArray1<'_, bool>>,
    ) -> PyResult<Self> {
        let range = || {
            let r = spindle_rpm_range.map_or(RpmRange::STOPPED, |(lo, hi)| RpmRange {
                min_abs_nonzero: lo,
                max_abs: hi,
            });
            r.validate().map_err(crate::read::machine_err)?;
            Ok(r)
        };
        let mut sim = new_sim(
            axes,
            servo_rate_hz,
            &path,
            total_ticks,
            record_every,
            seed,
            initial_position,
            cutting.as_ref(),
            range,
            None,
        )?;
        if let Some(r) = rapid_segments {
            sim.set_rapid_segments(r.as_array().to_vec())
                .map_err(crate::read::machine_err)?;
        }
        Ok(JobSimulator {
            sim,
            taken: false,
            plan_feed: PlanFeed::default(),
            fed_by: None,
        })
    }

    /// Simulate the next `len(line)` ticks; returns how many ran (fewer once a
    /// hard stop or divergence ended the run, 0 after).
    #[pyo3(signature = (ref_pos, ref_vel, ref_acc, line, path_index, spindle_rpm = None,
                        cutter = None))]
    #[allow(clippy::too_many_arguments)]
    fn feed(
        &mut self,
        py: Python<'_>,
        ref_pos: PyReadonlyArray2<'_, f64>,
        ref_vel: PyReadonlyArray2<'_, f64>,
        ref_acc: PyReadonlyArray2<'_, f64>,
        line: PyReadonlyArray1<'_, i32>,
        path_index: PyReadonlyArray1<'_, i32>,
        spindle_rpm: Option<PyReadonlyArray1<'_, f64>>,
        cutter: Option<PyReadonlyArray1<'_, i32>>,
    ) -> PyResult<usize> {
        if self.taken {
            return Err(PyRuntimeError::new_err(
                "feed: the result was already taken",
            ));
        }
        let chunk = job_chunk(
            &ref_pos,
            &ref_vel,
            &ref_acc,
            &line,
            &path_index,
            &spindle_rpm,
            &cutter,
        )?;
        feed_sim(py, &mut self.sim, &chunk, false, None)
    }

    /// Simulate ticks `start ≤ k < stop` of a motion plan, sampled by the core
    /// (`MotionSampler`) into this call's buffers: no setpoint arrays in Python.
    /// The core's `PlanFeed` keeps the buffers and samples the next chunk of the
    /// same length: without cutting while it waits for its second thread, with
    /// cutting on that thread while this one runs the ticks.
    /// `spindle_rpm` and `cutter` are per program move (indexed by each tick's
    /// move). Returns the ticks run, as `feed`.
    #[pyo3(signature = (sampler, start, stop, spindle_rpm = None, cutter = None))]
    fn feed_plan(
        &mut self,
        py: Python<'_>,
        sampler: PyRef<'_, MotionSampler>,
        start: AnyInt,
        stop: AnyInt,
        spindle_rpm: Option<PyReadonlyArray1<'_, f64>>,
        cutter: Option<PyReadonlyArray1<'_, i32>>,
    ) -> PyResult<usize> {
        if self.taken {
            return Err(PyRuntimeError::new_err(
                "feed_plan: the result was already taken",
            ));
        }
        if !self.sim.has_cutting() {
            return self.feed_plan_ahead(py, sampler, start, stop, &spindle_rpm, &cutter);
        }
        self.feed_plan_beside(py, sampler, start, stop, &spindle_rpm, &cutter)
    }

    /// Whether the run has ended (all ticks, or a hard stop/divergence).
    #[getter]
    fn finished(&self) -> bool {
        self.sim.finished()
    }

    /// Ticks simulated so far.
    #[getter]
    fn ticks_done(&self) -> usize {
        self.sim.ticks_done()
    }

    /// Ticks of the whole job.
    #[getter]
    fn ticks_total(&self) -> usize {
        self.sim.ticks_total()
    }

    /// The result dict (the recording moves out: call it once).
    fn result(&mut self) -> PyResult<JobDict> {
        if self.taken {
            return Err(PyRuntimeError::new_err("result: already taken"));
        }
        self.taken = true;
        Ok(JobDict::take(&mut self.sim))
    }
}

/// Simulate the three axes following the whole planned trajectory (one chunk).
#[pyfunction]
#[pyo3(signature = (axes, servo_rate_hz, ref_pos, ref_vel, ref_acc, line, path, path_index,
                    record_every = AnyInt(1), seed = AnyInt(0), progress = None, initial_position = None,
                    cutting = None, spindle_rpm = None, cutter = None, rapid_segments = None))]
#[allow(clippy::too_many_arguments)]
fn simulate_job<'py>(
    py: Python<'py>,
    axes: &Bound<'py, PyAny>,
    servo_rate_hz: f64,
    ref_pos: PyReadonlyArray2<'py, f64>,
    ref_vel: PyReadonlyArray2<'py, f64>,
    ref_acc: PyReadonlyArray2<'py, f64>,
    line: PyReadonlyArray1<'py, i32>,
    path: PyReadonlyArray2<'py, f64>,
    path_index: PyReadonlyArray1<'py, i32>,
    record_every: AnyInt,
    seed: AnyInt,
    progress: Option<Bound<'py, PyAny>>,
    initial_position: Option<[f64; 3]>,
    cutting: Option<Bound<'py, PyDict>>,
    spindle_rpm: Option<PyReadonlyArray1<'py, f64>>,
    cutter: Option<PyReadonlyArray1<'py, i32>>,
    rapid_segments: Option<PyReadonlyArray1<'py, bool>>,
) -> PyResult<JobDict> {
    let chunk = job_chunk(
        &ref_pos,
        &ref_vel,
        &ref_acc,
        &line,
        &path_index,
        &spindle_rpm,
        &cutter,
    )?;
    let n = chunk.len();
    let x0 = match (initial_position, chunk.ref_pos.get(..3)) {
        (Some(x0), _) => x0,
        (None, Some(r)) => [r[0], r[1], r[2]],
        // No sample: JobSim::new names the empty reference.
        (None, None) => [0.0; 3],
    };
    let range = || {
        let rpm = chunk.spindle_rpm.ok_or_else(|| {
            PyValueError::new_err("spindle_rpm: required when cutting is enabled")
        })?;
        if rpm.len() != n {
            return Err(PyValueError::new_err(format!(
                "spindle_rpm: has {} samples but the job has {n}",
                rpm.len()
            )));
        }
        RpmRange::of(rpm).map_err(crate::read::machine_err)
    };
    let mut sim = new_sim(
        axes,
        servo_rate_hz,
        &path,
        AnyInt(n as i128),
        record_every,
        seed,
        x0,
        cutting.as_ref(),
        range,
        Some("ref_pos: must hold at least one sample"),
    )?;
    if let Some(r) = rapid_segments {
        sim.set_rapid_segments(r.as_array().to_vec())
            .map_err(crate::read::machine_err)?;
    }
    feed_sim(py, &mut sim, &chunk, false, progress.as_ref())?;
    Ok(JobDict::take(&mut sim))
}

/// Register the job function and class on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate_job, m)?)?;
    m.add_class::<JobSimulator>()?;
    Ok(())
}
