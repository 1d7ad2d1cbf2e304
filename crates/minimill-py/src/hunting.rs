//! `_core.hunting_holds`: the holds of the axes whose current hunts
//! (`minimill_core::hunting`), from a job's recorded signals. Converts the arrays
//! (no copy of C-contiguous ones) and the thresholds; no analysis here.

use crate::guard::AnyInt;
use crate::out::Array;
use minimill_core::hunting::{hunts, Criteria, Hunt, Rows, Signals};
use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A C-contiguous `(n, width)` array as rows, with `n` checked and every axis a column.
fn rows<'a>(
    name: &str,
    a: &'a PyReadonlyArray2<'_, f64>,
    n: usize,
    axes: &[(usize, f64)],
) -> PyResult<Rows<'a>> {
    let shape = a.shape();
    if let Some(&(c, _)) = axes.iter().find(|&&(c, _)| c >= shape[1]) {
        return Err(PyValueError::new_err(format!(
            "{name}: has {} column(s), no axis {c}",
            shape[1]
        )));
    }
    if shape[0] != n {
        return Err(PyValueError::new_err(format!(
            "{name}: must have {n} rows (one per sample of t), got shape {shape:?}"
        )));
    }
    let data = a.as_slice().map_err(|_| {
        PyValueError::new_err(format!(
            "{name}: must be C-contiguous (use np.ascontiguousarray)"
        ))
    })?;
    Ok(Rows {
        data,
        width: shape[1],
    })
}

/// `hunting_holds`' result: one entry per hunt in each column, the axes in the order asked
/// and each axis's hunts in time order. `start`/`end` are the sample indices of the first
/// and last counted rising crossing; SI units.
#[derive(IntoPyObject)]
pub struct HuntsDict {
    axis: Array<i64>,
    start: Array<i64>,
    end: Array<i64>,
    start_s: Array<f64>,
    end_s: Array<f64>,
    i_min_a: Array<f64>,
    i_max_a: Array<f64>,
    period_s: Array<f64>,
    cycles: Array<i64>,
    counts: Array<i64>,
    excursion_m: Array<f64>,
}

impl From<Vec<Hunt>> for HuntsDict {
    fn from(h: Vec<Hunt>) -> Self {
        let f = |g: fn(&Hunt) -> f64| Array(h.iter().map(g).collect());
        let i = |g: fn(&Hunt) -> i64| Array(h.iter().map(g).collect());
        HuntsDict {
            axis: i(|h| h.axis as i64),
            start: i(|h| h.start as i64),
            end: i(|h| h.end as i64),
            start_s: f(|h| h.start_s),
            end_s: f(|h| h.end_s),
            i_min_a: f(|h| h.i_min_a),
            i_max_a: f(|h| h.i_max_a),
            period_s: f(|h| h.period_s),
            cycles: i(|h| h.cycles as i64),
            counts: i(|h| h.counts),
            excursion_m: f(|h| h.excursion_m),
        }
    }
}

#[pyfunction]
#[pyo3(signature = (t, commanded, current, encoder, actual, axes,
    min_cycles, max_counts, min_period_samples, min_swing_a, min_swing_over_noise,
    period_spread, still_m, min_hold_s))]
#[allow(clippy::too_many_arguments)]
fn hunting_holds(
    py: Python<'_>,
    t: PyReadonlyArray1<'_, f64>,
    commanded: PyReadonlyArray2<'_, f64>,
    current: PyReadonlyArray2<'_, f64>,
    encoder: PyReadonlyArray2<'_, f64>,
    actual: PyReadonlyArray2<'_, f64>,
    axes: Vec<(AnyInt, f64)>,
    min_cycles: AnyInt,
    max_counts: AnyInt,
    min_period_samples: f64,
    min_swing_a: f64,
    min_swing_over_noise: f64,
    period_spread: f64,
    still_m: f64,
    min_hold_s: f64,
) -> PyResult<HuntsDict> {
    // Counts as Python ints of any size: outside their range a ValueError naming them (not
    // pyo3's OverflowError); a million cycles or counts is past any hold a job records.
    let count = |name: &str, v: AnyInt| {
        i64::try_from(v.0)
            .ok()
            .filter(|v| (1..=1_000_000).contains(v))
            .ok_or_else(|| {
                PyValueError::new_err(format!("{name}: must be in [1, 1000000], got {v}"))
            })
    };
    let min_cycles = count("min_cycles", min_cycles)? as usize;
    let max_counts = count("max_counts", max_counts)?;
    let mut columns = Vec::with_capacity(axes.len());
    for &(axis, q) in &axes {
        let Ok(col) = usize::try_from(axis.0) else {
            return Err(PyValueError::new_err(format!(
                "axes: an axis is a column index >= 0, got {axis}"
            )));
        };
        if !(q.is_finite() && q > 0.0) {
            return Err(PyValueError::new_err(format!(
                "axes: axis {axis}'s count must be finite and > 0 m, got {q}"
            )));
        }
        columns.push((col, q));
    }
    let axes = columns;
    let t = t
        .as_slice()
        .map_err(|_| PyValueError::new_err("t: must be contiguous"))?;
    let n = t.len();
    let sig = Signals {
        t,
        commanded: rows("commanded", &commanded, n, &axes)?,
        current: rows("current", &current, n, &axes)?,
        encoder: rows("encoder", &encoder, n, &axes)?,
        actual: rows("actual", &actual, n, &axes)?,
    };
    let c = Criteria {
        min_cycles,
        max_counts,
        min_period_samples,
        min_swing_a,
        min_swing_over_noise,
        period_spread,
        still_m,
        min_hold_s,
    };
    Ok(py.allow_threads(|| hunts(&sig, &axes, &c)).into())
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(hunting_holds, m)?)?;
    Ok(())
}
