//! Binding of one axis: `open_loop` and `closed_loop` (see `_core.pyi`).
//! Converts arguments, releases the GIL, returns dicts of numpy arrays.

use crate::guard::{seed, slice, without_gil, AnyInt};
use crate::read::axis_params;
use minimill_core::closed_loop::simulate_closed_loop;
use minimill_core::open_loop::simulate_open_loop;
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Open-loop response to piecewise-linear `voltage` (V) and `force` (N) on `t` (s).
#[pyfunction]
#[pyo3(signature = (axis, t, voltage, force, axis_name = "x"))]
fn open_loop<'py>(
    py: Python<'py>,
    axis: &Bound<'py, PyDict>,
    t: PyReadonlyArray1<'py, f64>,
    voltage: PyReadonlyArray1<'py, f64>,
    force: PyReadonlyArray1<'py, f64>,
    axis_name: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let p = axis_params(axis, axis_name)?;
    let (t, v, f) = (slice(&t), slice(&voltage), slice(&force));
    let r = without_gil(py, axis_name, || simulate_open_loop(&p, &t, &v, &f))?;
    let d = PyDict::new(py);
    d.set_item("t", r.t.into_pyarray(py))?;
    d.set_item("current", r.current.into_pyarray(py))?;
    d.set_item("theta_m", r.theta_m.into_pyarray(py))?;
    d.set_item("omega_m", r.omega_m.into_pyarray(py))?;
    d.set_item("theta_s", r.theta_s.into_pyarray(py))?;
    d.set_item("omega_s", r.omega_s.into_pyarray(py))?;
    d.set_item("position", r.position.into_pyarray(py))?;
    d.set_item("velocity", r.velocity.into_pyarray(py))?;
    d.set_item("mode_deflection", r.mode_deflection.into_pyarray(py))?;
    Ok(d)
}

/// Closed loop following reference arrays at the servo rate; one sample per tick.
#[pyfunction]
#[pyo3(signature = (axis, servo_rate_hz, ref_pos, ref_vel, ref_acc, force = None, seed = AnyInt(0), axis_name = "x", initial_position = None))]
#[allow(clippy::too_many_arguments)]
fn closed_loop<'py>(
    py: Python<'py>,
    axis: &Bound<'py, PyDict>,
    servo_rate_hz: f64,
    ref_pos: PyReadonlyArray1<'py, f64>,
    ref_vel: PyReadonlyArray1<'py, f64>,
    ref_acc: PyReadonlyArray1<'py, f64>,
    force: Option<PyReadonlyArray1<'py, f64>>,
    seed: AnyInt,
    axis_name: &str,
    initial_position: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let p = axis_params(axis, axis_name)?;
    let seed = self::seed(seed)?;
    let (rp, rv, ra) = (slice(&ref_pos), slice(&ref_vel), slice(&ref_acc));
    let f = force.as_ref().map(slice);
    let r = without_gil(py, axis_name, || {
        simulate_closed_loop(
            &p,
            servo_rate_hz,
            &rp,
            &rv,
            &ra,
            f.as_deref(),
            seed,
            initial_position,
        )
    })?;
    let d = PyDict::new(py);
    d.set_item("t", r.t.into_pyarray(py))?;
    d.set_item("position", r.position.into_pyarray(py))?;
    d.set_item("position_encoder", r.position_encoder.into_pyarray(py))?;
    d.set_item("velocity", r.velocity.into_pyarray(py))?;
    d.set_item("current", r.current.into_pyarray(py))?;
    d.set_item("voltage", r.voltage.into_pyarray(py))?;
    d.set_item("saturated", r.saturated.into_pyarray(py))?;
    d.set_item("theta_m", r.theta_m.into_pyarray(py))?;
    d.set_item("omega_m", r.omega_m.into_pyarray(py))?;
    d.set_item("theta_s", r.theta_s.into_pyarray(py))?;
    d.set_item("omega_s", r.omega_s.into_pyarray(py))?;
    d.set_item("mode_deflection", r.mode_deflection.into_pyarray(py))?;
    Ok(d)
}

/// Register the axis functions on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(open_loop, m)?)?;
    m.add_function(wrap_pyfunction!(closed_loop, m)?)?;
    Ok(())
}
