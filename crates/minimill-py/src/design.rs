//! `_core.design`: the quantities derived from an axis's parameters
//! (`minimill_core::design`) for the defaults, the linear analysis and the tuner.

use crate::read::axis_params;
use minimill_core::design::{CascadeDesign, Derived};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::collections::BTreeMap;

/// `{screw_ratio_m_per_rad, reflected_inertia_kg_m2, count_m, stall_v_per_n, kvff, kaff, cascade_aff}`.
#[pyfunction]
#[pyo3(signature = (axis, axis_name = "x"))]
fn derived(axis: &Bound<'_, PyAny>, axis_name: &str) -> PyResult<BTreeMap<&'static str, f64>> {
    let p = axis_params(axis, axis_name)?;
    Ok(Derived::of(&p).fields().into_iter().collect())
}

/// `{kpi, kii, kv, kiv, kp_pos}` of the cascade designed at `servo_rate_hz` for a
/// current-loop pole at `current_hz` and a velocity crossover at `velocity_hz`.
#[pyfunction]
#[pyo3(signature = (axis, servo_rate_hz, current_hz, velocity_hz, axis_name = "x"))]
fn cascade(
    axis: &Bound<'_, PyAny>,
    servo_rate_hz: f64,
    current_hz: f64,
    velocity_hz: f64,
    axis_name: &str,
) -> PyResult<BTreeMap<&'static str, f64>> {
    let p = axis_params(axis, axis_name)?;
    let ts = minimill_core::closed_loop::check_rate(servo_rate_hz)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    for (name, v) in [("current_hz", current_hz), ("velocity_hz", velocity_hz)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(PyValueError::new_err(format!(
                "{name}: must be finite and > 0, got {v}"
            )));
        }
    }
    let w = |f: f64| 2.0 * std::f64::consts::PI * f;
    let d = CascadeDesign::of(&p, ts, w(current_hz), w(velocity_hz));
    Ok(d.fields().into_iter().collect())
}

/// Register the `design` submodule.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let s = PyModule::new(m.py(), "design")?;
    s.add_function(wrap_pyfunction!(derived, &s)?)?;
    s.add_function(wrap_pyfunction!(cascade, &s)?)?;
    m.add_submodule(&s)?;
    Ok(())
}
