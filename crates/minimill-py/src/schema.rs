//! `_core.schema`: the machine file's keys as the core reads them, and the
//! core's validator of a whole machine dict (`Machine.from_dict` calls it).

use crate::from_py::from_py;
use crate::read::machine_err;
use minimill_core::schema::keys as core_keys;
use minimill_core::MachineParams;
use pyo3::prelude::*;

/// `[(path, kind, choices)]` for every key of the machine file, in file order;
/// kind is `float`, `int`, `bool`, `str` or `choice` (then `choices` lists the names).
#[pyfunction]
fn keys() -> Vec<(String, &'static str, Vec<&'static str>)> {
    core_keys::<MachineParams>()
        .into_iter()
        .map(|k| (k.path, k.kind.name(), k.kind.choices().to_vec()))
        .collect()
}

/// Check a complete machine dict; a `ValueError` names the first bad key path.
#[pyfunction]
fn validate(machine: &Bound<'_, PyAny>) -> PyResult<()> {
    let m: MachineParams = from_py(machine, "")?;
    m.validate().map_err(machine_err)
}

/// Register the `schema` submodule.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let s = PyModule::new(m.py(), "schema")?;
    s.add_function(wrap_pyfunction!(keys, &s)?)?;
    s.add_function(wrap_pyfunction!(validate, &s)?)?;
    m.add_submodule(&s)?;
    Ok(())
}
