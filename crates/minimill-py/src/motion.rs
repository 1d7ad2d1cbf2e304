//! Binding of `minimill_core::motion_sampling` (see `_core.pyi`): the
//! `MotionSampler` class, built once from a motion plan's arrays, sampling any
//! run of consecutive servo ticks. Converts arrays and maps errors; no physics.

use crate::guard::AnyInt;
use crate::read::machine_err;
use minimill_core::motion_sampling::{
    ArcsIn, MotionSampler as CoreSampler, PlanIn, ProfileIn, SamplesOut, SegmentsIn, MAX_TICKS,
};
use numpy::{Element, PyArray1, PyArrayMethods, PyReadonlyArrayDyn};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// `d[key]` as a read-only contiguous array of `T` (named `section.key` in errors).
fn array<'py, T: Element>(
    d: &Bound<'py, PyDict>,
    section: &str,
    key: &str,
) -> PyResult<PyReadonlyArrayDyn<'py, T>> {
    let item = d
        .get_item(key)?
        .ok_or_else(|| PyValueError::new_err(format!("{section}.{key}: missing")))?;
    let a: PyReadonlyArrayDyn<'py, T> = item.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "{section}.{key}: must be a numpy array of {}",
            std::any::type_name::<T>()
        ))
    })?;
    if a.as_slice().is_err() {
        return Err(PyValueError::new_err(format!(
            "{section}.{key}: must be C-contiguous (use np.ascontiguousarray)"
        )));
    }
    Ok(a)
}

/// The slice of an array checked contiguous by [`array`].
fn s<'a, T: Element>(a: &'a PyReadonlyArrayDyn<'_, T>) -> &'a [T] {
    a.as_slice().unwrap_or(&[])
}

/// A motion plan ready to be sampled at the servo ticks.
#[pyclass(module = "minimill._core", frozen)]
pub struct MotionSampler {
    pub(crate) inner: CoreSampler,
}

#[pymethods]
impl MotionSampler {
    #[new]
    #[pyo3(signature = (servo_rate_hz, t_end, segments, arcs, phases = None, trapezoids = None))]
    fn new(
        servo_rate_hz: f64,
        t_end: PyReadonlyArrayDyn<'_, f64>,
        segments: &Bound<'_, PyDict>,
        arcs: &Bound<'_, PyDict>,
        phases: Option<&Bound<'_, PyDict>>,
        trapezoids: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let t_end = t_end
            .as_slice()
            .map_err(|_| PyValueError::new_err("t_end: must be contiguous"))?;
        let sg = "segments";
        let (kind, length, p0, p1, u) = (
            array::<i8>(segments, sg, "kind")?,
            array::<f64>(segments, sg, "length")?,
            array::<f64>(segments, sg, "p0")?,
            array::<f64>(segments, sg, "p1")?,
            array::<f64>(segments, sg, "u")?,
        );
        let (line, move_index, path_fixed) = (
            array::<i32>(segments, sg, "line")?,
            array::<i32>(segments, sg, "move_index")?,
            array::<i32>(segments, sg, "path_fixed")?,
        );
        let (path_base, path_chords) = (
            array::<i64>(segments, sg, "path_base")?,
            array::<i64>(segments, sg, "path_chords")?,
        );
        let path_points: usize = segments
            .get_item("path_points")?
            .ok_or_else(|| PyValueError::new_err("segments.path_points: missing"))?
            .extract()
            .map_err(|_| PyValueError::new_err("segments.path_points: must be an int >= 0"))?;
        let ar = "arcs";
        let (aseg, perm, center) = (
            array::<i64>(arcs, ar, "seg")?,
            array::<i64>(arcs, ar, "perm")?,
            array::<f64>(arcs, ar, "center")?,
        );
        let (r0, dr, phi0, dphi, h0, dh) = (
            array::<f64>(arcs, ar, "r0")?,
            array::<f64>(arcs, ar, "dr")?,
            array::<f64>(arcs, ar, "phi0")?,
            array::<f64>(arcs, ar, "dphi")?,
            array::<f64>(arcs, ar, "h0")?,
            array::<f64>(arcs, ar, "dh")?,
        );
        let mut held: Vec<PyReadonlyArrayDyn<'_, f64>> = Vec::new();
        let profile_keys: (&str, &[&str]) = match (phases, trapezoids) {
            (Some(_), None) => ("phases", &["start", "table"]),
            (None, Some(_)) => (
                "trapezoids",
                &[
                    "t_start", "duration", "accel", "v_entry", "v_cruise", "v_exit", "t_acc",
                    "t_dec", "d_acc",
                ],
            ),
            _ => {
                return Err(PyValueError::new_err(
                    "phases, trapezoids: give exactly one of them",
                ))
            }
        };
        let dict = phases
            .or(trapezoids)
            .ok_or_else(|| PyRuntimeError::new_err("profile"))?;
        for key in profile_keys.1 {
            held.push(array::<f64>(dict, profile_keys.0, key)?);
        }
        let h: Vec<&[f64]> = held.iter().map(s).collect();
        let profile = if phases.is_some() {
            ProfileIn::SCurve {
                start: h[0],
                table: h[1],
            }
        } else {
            ProfileIn::Trapezoid {
                t_start: h[0],
                duration: h[1],
                accel: h[2],
                v_entry: h[3],
                v_cruise: h[4],
                v_exit: h[5],
                t_acc: h[6],
                t_dec: h[7],
                d_acc: h[8],
            }
        };
        let plan = PlanIn {
            servo_rate_hz,
            t_end,
            segments: SegmentsIn {
                kind: s(&kind),
                length: s(&length),
                p0: s(&p0),
                p1: s(&p1),
                u: s(&u),
                line: s(&line),
                move_index: s(&move_index),
                path_fixed: s(&path_fixed),
                path_base: s(&path_base),
                path_chords: s(&path_chords),
                path_points,
            },
            arcs: ArcsIn {
                seg: s(&aseg),
                perm: s(&perm),
                center: s(&center),
                r0: s(&r0),
                dr: s(&dr),
                phi0: s(&phi0),
                dphi: s(&dphi),
                h0: s(&h0),
                dh: s(&dh),
            },
            profile,
        };
        let inner = CoreSampler::new(&plan).map_err(machine_err)?;
        Ok(MotionSampler { inner })
    }

    /// Ticks `start ≤ k < stop` (stop clamped to the plan's end): t, position,
    /// velocity, acceleration, line, move_index, path_index.
    #[allow(clippy::type_complexity)]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        start: AnyInt,
        stop: AnyInt,
    ) -> PyResult<(
        Bound<'py, PyAny>,
        Bound<'py, PyAny>,
        Bound<'py, PyAny>,
        Bound<'py, PyAny>,
        Bound<'py, PyAny>,
        Bound<'py, PyAny>,
        Bound<'py, PyAny>,
    )> {
        let b = self.ticks(py, start, stop)?;
        let m = b.t.len();
        let rows = |v: Vec<f64>| {
            PyArray1::from_vec(py, v)
                .reshape([m, 3])
                .map(|a| a.into_any())
        };
        Ok((
            PyArray1::from_vec(py, b.t).into_any(),
            rows(b.pos)?,
            rows(b.vel)?,
            rows(b.acc)?,
            PyArray1::from_vec(py, b.line).into_any(),
            PyArray1::from_vec(py, b.move_index).into_any(),
            PyArray1::from_vec(py, b.path_index).into_any(),
        ))
    }
}

/// Sampled ticks ((m, 3) arrays flat, row-major).
pub(crate) struct Ticks {
    pub t: Vec<f64>,
    pub pos: Vec<f64>,
    pub vel: Vec<f64>,
    pub acc: Vec<f64>,
    pub line: Vec<i32>,
    pub move_index: Vec<i32>,
    pub path_index: Vec<i32>,
}

impl MotionSampler {
    /// `start..stop` as ticks of the plan (stop clamped to its end, at most
    /// `MAX_TICKS` of them); a bad range is a `ValueError` naming the argument.
    pub(crate) fn range(&self, start: AnyInt, stop: AnyInt) -> PyResult<(usize, usize)> {
        let n = self.inner.n_samples();
        let start = start.to_usize().filter(|&a| a <= n).ok_or_else(|| {
            PyValueError::new_err(format!("start: must be in [0, {n}], got {start}"))
        })?;
        let stop = stop
            .to_usize()
            .map(|b| b.min(n))
            .filter(|&b| b >= start)
            .ok_or_else(|| PyValueError::new_err(format!("stop: must be >= start, got {stop}")))?;
        let m = stop - start;
        if m > MAX_TICKS {
            return Err(PyValueError::new_err(format!(
                "stop: at most {MAX_TICKS} ticks a call, got {m} (sample in pieces)"
            )));
        }
        Ok((start, stop))
    }

    /// Ticks `start ≤ k < stop` (stop clamped to the plan's end), sampled with
    /// the GIL released; a bad range is a `ValueError` naming the argument.
    pub(crate) fn ticks(&self, py: Python<'_>, start: AnyInt, stop: AnyInt) -> PyResult<Ticks> {
        let (start, stop) = self.range(start, stop)?;
        let m = stop - start;
        let mut b = Ticks {
            t: vec![0.0; m],
            pos: vec![0.0; 3 * m],
            vel: vec![0.0; 3 * m],
            acc: vec![0.0; 3 * m],
            line: vec![0; m],
            move_index: vec![0; m],
            path_index: vec![0; m],
        };
        let res = py.allow_threads(|| {
            catch_unwind(AssertUnwindSafe(|| {
                self.inner.sample(
                    start,
                    SamplesOut {
                        t: &mut b.t,
                        pos: &mut b.pos,
                        vel: &mut b.vel,
                        acc: &mut b.acc,
                        line: &mut b.line,
                        move_index: &mut b.move_index,
                        path_index: &mut b.path_index,
                    },
                )
            }))
        });
        match res {
            Ok(Ok(())) => Ok(b),
            Ok(Err(e)) => Err(machine_err(e)),
            Err(_) => Err(PyRuntimeError::new_err(
                "minimill internal error (panic in the core); please report it",
            )),
        }
    }
}

/// Register the class on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<MotionSampler>()?;
    Ok(())
}
