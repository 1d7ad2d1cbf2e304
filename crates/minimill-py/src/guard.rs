//! Running core computations from Python: GIL released, panics contained,
//! core errors mapped to `ValueError`, and numpy inputs read without copies
//! when they are contiguous.

use crate::read::{machine_err, to_py_err};
use minimill_core::Error;
use minimill_core::Result;
use numpy::PyReadonlyArray1;
use pyo3::exceptions::{PyOverflowError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::borrow::Cow;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Run `f` with the GIL released. A core error becomes a `ValueError` (parameter
/// paths prefixed with `axes.<axis>.`); a panic — a bug, never expected — becomes a
/// `RuntimeError` instead of tearing down the interpreter.
pub fn without_gil<T: Send>(
    py: Python<'_>,
    axis: &str,
    f: impl FnOnce() -> Result<T> + Send,
) -> PyResult<T> {
    guarded(py, f, |e| to_py_err(e, axis))
}

/// As [`without_gil`], for a machine-level computation (a job): the error's key
/// paths are the machine file's.
pub fn without_gil_machine<T: Send>(
    py: Python<'_>,
    f: impl FnOnce() -> Result<T> + Send,
) -> PyResult<T> {
    guarded(py, f, machine_err)
}

fn guarded<T: Send>(
    py: Python<'_>,
    f: impl FnOnce() -> Result<T> + Send,
    to_err: impl FnOnce(Error) -> PyErr,
) -> PyResult<T> {
    match py.allow_threads(|| catch_unwind(AssertUnwindSafe(f))) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(to_err(e)),
        Err(_) => Err(PyRuntimeError::new_err(
            "minimill internal error (panic in the core); please report it",
        )),
    }
}

/// The array's data as a slice, copied only if it is not contiguous.
pub fn slice<'a>(a: &'a PyReadonlyArray1<'_, f64>) -> Cow<'a, [f64]> {
    match a.as_slice() {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(a.as_array().to_vec()),
    }
}

/// An integer argument of any size. pyo3's own `i64`/`i128` conversion raises
/// `OverflowError`, without the argument's name, for an int beyond its range;
/// this one saturates instead, so that the function's range check reports the
/// argument by name as a `ValueError`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AnyInt(pub i128);

impl<'py> FromPyObject<'py> for AnyInt {
    fn extract_bound(ob: &Bound<'py, PyAny>) -> PyResult<Self> {
        match ob.extract::<i128>() {
            Ok(v) => Ok(AnyInt(v)),
            Err(e) if e.is_instance_of::<PyOverflowError>(ob.py()) => {
                Ok(AnyInt(if ob.lt(0)? { i128::MIN } else { i128::MAX }))
            }
            Err(e) => Err(e),
        }
    }
}

impl AnyInt {
    /// A count: `None` if negative, saturated at `usize::MAX` (for the range check to reject).
    pub fn to_usize(self) -> Option<usize> {
        (self.0 >= 0).then(|| usize::try_from(self.0).unwrap_or(usize::MAX))
    }
}

impl From<i128> for AnyInt {
    fn from(v: i128) -> Self {
        AnyInt(v)
    }
}

impl std::fmt::Display for AnyInt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.0 {
            i128::MAX => f.write_str("an integer >= 2**127"),
            i128::MIN => f.write_str("an integer <= -2**127"),
            v => write!(f, "{v}"),
        }
    }
}

/// A seed as u64 (Python ints of any sign and size; outside [0, 2**64) is an error naming `seed`).
pub fn seed(value: impl Into<AnyInt>) -> PyResult<u64> {
    let value = value.into();
    u64::try_from(value.0).map_err(|_| {
        PyValueError::new_err(format!(
            "seed: must be an integer in [0, 2**64), got {value}"
        ))
    })
}
