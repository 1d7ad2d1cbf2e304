//! Binding of the FMU export (`minimill.fmu`): converts the axis dicts and
//! hands back the FMU's text files and its embedded binary. No physics.

use crate::guard::{seed, AnyInt};
use crate::read::axis_params;
use minimill_fmu::{model_description, FmiVersion, FmuConfig, Loop};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

/// The files of an FMU, keyed by their path inside the archive.
#[derive(IntoPyObject)]
struct FmuFilesDict<'py> {
    #[pyo3(item("modelDescription.xml"))]
    model_description: String,
    #[pyo3(item("resources/minimill.txt"))]
    resources: String,
    /// The instantiation token (FMI 3) / guid (FMI 2).
    token: String,
    /// The shared library for this platform (`None` without the `fmu-binary` feature).
    binary: Option<Bound<'py, PyBytes>>,
}

/// `modelDescription.xml`, `resources/minimill.txt` and the binary of an FMU
/// of `axes` (`[(name, axis dict, initial position m)]`).
#[pyfunction]
#[pyo3(signature = (axes, loop_kind, servo_rate_hz, seed = AnyInt(0), fmi_version = AnyInt(3), generation_tool = "minimill"))]
fn fmu_files<'py>(
    py: Python<'py>,
    axes: Vec<(String, Bound<'py, PyDict>, f64)>,
    loop_kind: &str,
    servo_rate_hz: f64,
    seed: AnyInt,
    fmi_version: AnyInt,
    generation_tool: &str,
) -> PyResult<FmuFilesDict<'py>> {
    let loop_kind = match loop_kind {
        "open" => Loop::Open,
        "closed" => Loop::Closed,
        other => {
            return Err(PyValueError::new_err(format!(
                "loop: must be 'open' or 'closed', got '{other}'"
            )))
        }
    };
    let version = match fmi_version.0 {
        2 => FmiVersion::V2,
        3 => FmiVersion::V3,
        other => {
            return Err(PyValueError::new_err(format!(
                "fmi_version: must be 2 or 3, got {other}"
            )))
        }
    };
    if !(servo_rate_hz.is_finite() && servo_rate_hz > 0.0) {
        return Err(PyValueError::new_err(format!(
            "servo.rate_hz: must be finite and > 0, got {servo_rate_hz}"
        )));
    }
    let mut list = Vec::with_capacity(axes.len());
    for (name, d, x0) in &axes {
        if !x0.is_finite() {
            return Err(PyValueError::new_err(format!(
                "home_m.{name}: must be finite, got {x0}"
            )));
        }
        list.push((name.clone(), axis_params(d, name)?, *x0));
    }
    let cfg = FmuConfig::new(loop_kind, servo_rate_hz, self::seed(seed)?, list)
        .map_err(PyValueError::new_err)?;
    Ok(FmuFilesDict {
        model_description: model_description(&cfg, version, generation_tool),
        resources: cfg.to_text(),
        token: cfg.token(),
        binary: binary(py),
    })
}

/// The FMU binary for this platform (`None` if `_core` was built without the
/// `fmu-binary` feature).
fn binary(py: Python<'_>) -> Option<Bound<'_, PyBytes>> {
    #[cfg(feature = "fmu-binary")]
    {
        static BINARY: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/minimill_fmu.so"));
        Some(PyBytes::new(py, BINARY))
    }
    #[cfg(not(feature = "fmu-binary"))]
    {
        let _ = py;
        None
    }
}

/// Register the FMU functions on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(fmu_files, m)?)?;
    Ok(())
}
