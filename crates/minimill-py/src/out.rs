//! Results crossing to Python as typed Rust structs.
//!
//! Every result of the binding is a struct deriving pyo3's `IntoPyObject`: it
//! becomes a `dict` whose keys are the struct's field names, nested structs
//! nested dicts, `Option` fields `None`, `Vec`s of structs lists of dicts. Each
//! struct is described field for field by a `TypedDict` of the same name in
//! `python/minimill/_core.pyi` (`tests/test_core_stub.py` holds the two to
//! the same keys). Arrays cross as numpy arrays that take over the `Vec`'s
//! buffer (no copy): [`Array`] for 1-D, [`Rows3`] for the (n, 3) signals,
//! [`Grid`] for a 2-D array of given shape.

use numpy::ndarray::Array2;
use numpy::{Element, IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use std::convert::Infallible;

/// A 1-D numpy array owning the vector's buffer.
pub struct Array<T>(pub Vec<T>);

impl<'py, T: Element> IntoPyObject<'py> for Array<T> {
    type Target = PyArray1<T>;
    type Output = Bound<'py, PyArray1<T>>;
    type Error = Infallible;

    fn into_pyobject(self, py: Python<'py>) -> Result<Self::Output, Infallible> {
        Ok(self.0.into_pyarray(py))
    }
}

/// A 2-D numpy array of `shape` from a row-major vector (its buffer, no copy).
pub struct Grid<T> {
    pub shape: (usize, usize),
    pub data: Vec<T>,
}

impl<'py, T: Element> IntoPyObject<'py> for Grid<T> {
    type Target = PyArray2<T>;
    type Output = Bound<'py, PyArray2<T>>;
    type Error = PyErr;

    fn into_pyobject(self, py: Python<'py>) -> PyResult<Self::Output> {
        // `from_shape_vec` keeps the vector's allocation; the shape is the
        // core's own (rows × 3, ny × nx), so a mismatch is a bug.
        Ok(Array2::from_shape_vec(self.shape, self.data)
            .map_err(|e| PyRuntimeError::new_err(format!("minimill internal error: {e}")))?
            .into_pyarray(py))
    }
}

/// An (n, 3) float array (one column per axis, x y z) from a row-major vector.
pub struct Rows3(pub Vec<f64>);

impl<'py> IntoPyObject<'py> for Rows3 {
    type Target = PyArray2<f64>;
    type Output = Bound<'py, PyArray2<f64>>;
    type Error = PyErr;

    fn into_pyobject(self, py: Python<'py>) -> PyResult<Self::Output> {
        Grid {
            shape: (self.0.len() / 3, 3),
            data: self.0,
        }
        .into_pyobject(py)
    }
}
