//! Binding of the linear analysis (`minimill_core::linear`): state-space
//! matrices, the ZOH map at the servo rate and the PID transfer function,
//! as numpy arrays. Conversion only; the matrices come from the core.

use crate::read::{axis_params, to_py_err};
use minimill_core::linear::{self as core, DMatrix, INPUTS, OUTPUTS};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A 2-D float64 numpy array.
type Matrix<'py> = Bound<'py, PyArray2<f64>>;

/// A nalgebra matrix as a 2-D numpy array (row-major copy).
fn array<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// The continuous state space `ẋ = A x + B u`, `y = C x + D u` of one axis.
#[derive(IntoPyObject)]
struct LinearModelDict<'py> {
    a: Matrix<'py>,
    b: Matrix<'py>,
    c: Matrix<'py>,
    d: Matrix<'py>,
    /// Names of the states (the columns of `a`).
    states: Vec<&'static str>,
    /// Names of the inputs (the columns of `b`).
    inputs: Vec<&'static str>,
    /// Names of the outputs (the rows of `c`).
    outputs: Vec<&'static str>,
    /// Index into `outputs` of what the encoder measures.
    feedback_output: usize,
}

/// The linear model of one axis.
#[pyfunction]
#[pyo3(signature = (axis, axis_name = "x"))]
fn linear_model<'py>(
    py: Python<'py>,
    axis: &Bound<'py, PyDict>,
    axis_name: &str,
) -> PyResult<LinearModelDict<'py>> {
    let p = axis_params(axis, axis_name)?;
    let m = core::linear_model(&p).map_err(|e| to_py_err(e, axis_name))?;
    Ok(LinearModelDict {
        a: array(py, &m.a),
        b: array(py, &m.b),
        c: array(py, &m.c),
        d: array(py, &m.d),
        states: m.states,
        inputs: INPUTS.to_vec(),
        outputs: OUTPUTS.to_vec(),
        feedback_output: m.feedback_output,
    })
}

/// `(phi, gamma)`: exact ZOH map of the axis at `servo_rate_hz`.
#[pyfunction]
#[pyo3(signature = (axis, servo_rate_hz, axis_name = "x"))]
fn zoh_model<'py>(
    py: Python<'py>,
    axis: &Bound<'py, PyDict>,
    servo_rate_hz: f64,
    axis_name: &str,
) -> PyResult<(Matrix<'py>, Matrix<'py>)> {
    let p = axis_params(axis, axis_name)?;
    let (phi, gamma) = core::zoh_model(&p, servo_rate_hz).map_err(|e| to_py_err(e, axis_name))?;
    Ok((array(py, &phi), array(py, &gamma)))
}

/// `(num, den)`: the PID law in powers of z⁻¹ at servo period `1/servo_rate_hz`.
#[pyfunction]
#[pyo3(signature = (axis, servo_rate_hz, axis_name = "x"))]
fn pid_transfer(
    axis: &Bound<'_, PyDict>,
    servo_rate_hz: f64,
    axis_name: &str,
) -> PyResult<(Vec<f64>, Vec<f64>)> {
    let p = axis_params(axis, axis_name)?;
    let ts = minimill_core::closed_loop::check_rate(servo_rate_hz)
        .map_err(|e| to_py_err(e, axis_name))?;
    let (n, q) = core::pid_transfer(&p.controller, ts).map_err(|e| to_py_err(e, axis_name))?;
    Ok((n.to_vec(), q.to_vec()))
}

/// Register the linear-analysis functions on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(linear_model, m)?)?;
    m.add_function(wrap_pyfunction!(zoh_model, m)?)?;
    m.add_function(wrap_pyfunction!(pid_transfer, m)?)?;
    Ok(())
}
