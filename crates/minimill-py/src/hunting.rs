//! `_core.hunting_holds`: the holds of the axes whose current hunts
//! (`minimill_core::hunting`), from a job's recorded signals. Converts the arrays
//! (no copy of C-contiguous ones) and the thresholds; no analysis here.

use minimill_core::hunting::{hunts, Criteria, Rows, Signals};
use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A C-contiguous `(n, width)` array as rows, with `n` checked and `width` covering `axes`.
fn rows<'a>(
    name: &str,
    a: &'a PyReadonlyArray2<'_, f64>,
    n: usize,
    axes: &[(usize, f64)],
) -> PyResult<Rows<'a>> {
    let shape = a.shape();
    let need = axes.iter().map(|&(c, _)| c + 1).max().unwrap_or(0);
    if shape[0] != n || shape[1] < need {
        return Err(PyValueError::new_err(format!(
            "{name}: must have shape ({n}, >= {need}), got {shape:?}"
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

/// One hunt as `(axis, start, end, start_s, end_s, i_min_a, i_max_a, period_s, cycles, counts,
/// excursion_m)`: `start`/`end` the sample indices of its first and last counted crossing.
type HuntTuple = (
    usize,
    usize,
    usize,
    f64,
    f64,
    f64,
    f64,
    f64,
    usize,
    i64,
    f64,
);

#[pyfunction]
#[pyo3(signature = (t, commanded, current, encoder, actual, axes, *,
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
    axes: Vec<(usize, f64)>,
    min_cycles: usize,
    max_counts: i64,
    min_period_samples: f64,
    min_swing_a: f64,
    min_swing_over_noise: f64,
    period_spread: f64,
    still_m: f64,
    min_hold_s: f64,
) -> PyResult<Vec<HuntTuple>> {
    for &(axis, q) in &axes {
        if !(q.is_finite() && q > 0.0) {
            return Err(PyValueError::new_err(format!(
                "axes: axis {axis}'s count must be finite and > 0 m, got {q}"
            )));
        }
    }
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
    let found = py.allow_threads(|| hunts(&sig, &axes, &c));
    Ok(found
        .into_iter()
        .map(|h| {
            (
                h.axis,
                h.start,
                h.end,
                h.start_s,
                h.end_s,
                h.i_min_a,
                h.i_max_a,
                h.period_s,
                h.cycles,
                h.counts,
                h.excursion_m,
            )
        })
        .collect())
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(hunting_holds, m)?)?;
    Ok(())
}
