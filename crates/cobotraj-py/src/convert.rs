//! numpy ⇄ core conversions, one per argument kind, shared by every entry point: real arrays
//! (also Python's `_convert.as_array`), points, times, scalars and indices in; owned numpy
//! arrays out. A wrong type or value is an `InvalidInput` naming the argument, never pyo3's
//! TypeError / ValueError / OverflowError.

use crate::errors::{invalid, Result};
use cobotraj_core::path::Point;
use numpy::ndarray::{Array2, ArrayD, ArrayViewD, IxDyn};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyReadonlyArray2, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyString};
use std::borrow::Cow;

/// real_array(x, name) -> ndarray: a C-contiguous float64 array (any shape) from numbers of
/// dtype kind float, int or uint, as `numpy.asarray` reads `x`; bool, complex, strings,
/// objects, datetimes, `None` and ragged lists are `InvalidInput` naming `name` (and the dtype).
#[pyfunction]
pub fn real_array<'py>(x: &Bound<'py, PyAny>, name: &str) -> Result<Bound<'py, PyArrayDyn<f64>>> {
    // Already what the core takes (the common case): no numpy call at all.
    if let Ok(a) = x.cast::<PyArrayDyn<f64>>() {
        if a.is_c_contiguous() {
            return Ok(a.clone());
        }
    }
    let py = x.py();
    let np = py.import("numpy")?;
    let arr = match np.call_method1("asarray", (x,)) {
        Ok(a) => a,
        Err(e) if e.is_instance_of::<PyValueError>(py) || e.is_instance_of::<PyTypeError>(py) => {
            return Err(invalid(format!("{name} must be an array of real numbers: {e}")));
        }
        Err(e) => return Err(e.into()),
    };
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "f" | "i" | "u") {
        let dtype = arr.getattr("dtype")?.str()?.to_string();
        return Err(invalid(format!("{name} must hold real numbers (float or int), got dtype {dtype}")));
    }
    let kw = PyDict::new(py);
    kw.set_item("dtype", "float64")?;
    kw.set_item("order", "C")?;
    Ok(np.call_method("asarray", (arr,), Some(&kw))?.cast_into::<PyArrayDyn<f64>>().map_err(PyErr::from)?)
}

/// [`real_array`], read.
pub fn real<'py>(x: &Bound<'py, PyAny>, name: &str) -> Result<PyReadonlyArrayDyn<'py, f64>> {
    Ok(real_array(x, name)?.readonly())
}

/// The values of an array in row-major (C) order: borrowed when contiguous, else copied.
pub fn c_order<'a, D: numpy::ndarray::Dimension>(a: &'a numpy::PyReadonlyArray<'_, f64, D>) -> Cow<'a, [f64]> {
    match a.as_slice() {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(a.as_array().iter().copied().collect()),
    }
}

/// Rows of an (N, 3) float64 array as points.
pub fn points(a: &PyReadonlyArray2<'_, f64>) -> Result<Vec<Point>> {
    let v = a.as_array();
    if v.ncols() != 3 {
        return Err(invalid(format!("points must have shape (N, 3), got (N, {})", v.ncols())));
    }
    Ok(v.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect())
}

/// An (N, p) float64 array as a flat row-major vector and its column count.
/// A pose path's orientations as the caller gave them.
pub enum Orientations {
    /// `[x, y, z, w]` per point.
    Quaternions(Vec<[f64; 4]>),
    /// Row-major 3 × 3 rotation matrices per point.
    Matrices(Vec<[f64; 9]>),
}

/// The orientations of a pose path from `(N, 4)` quaternions or `(N, 9)` matrices (one of
/// them; checked for shape here, for values in the core).
pub fn orientations(quaternions: Option<&PyReadonlyArray2<'_, f64>>, rotations: Option<&PyReadonlyArray2<'_, f64>>) -> Result<Option<Orientations>> {
    match (quaternions, rotations) {
        (Some(_), Some(_)) => Err(invalid("give quaternions or rotations, not both")),
        (Some(q), None) => {
            let (v, cols) = flat(q);
            if cols != 4 {
                return Err(invalid(format!("quaternions must have shape (N, 4) (x, y, z, w), got {cols} columns")));
            }
            Ok(Some(Orientations::Quaternions(v.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect())))
        }
        (None, Some(r)) => {
            let (v, cols) = flat(r);
            if cols != 9 {
                return Err(invalid(format!("rotations must have shape (N, 9) (row-major 3 x 3), got {cols} columns")));
            }
            Ok(Some(Orientations::Matrices(v.chunks_exact(9).map(|c| std::array::from_fn(|k| c[k])).collect())))
        }
        (None, None) => Ok(None),
    }
}

pub fn flat(a: &PyReadonlyArray2<'_, f64>) -> (Vec<f64>, usize) {
    (c_order(a).into_owned(), a.as_array().ncols())
}

/// Times as a flat vector; a non-finite time is an error naming its index.
pub fn times(t: &ArrayViewD<'_, f64>) -> Result<Vec<f64>> {
    let out: Vec<f64> = t.iter().copied().collect();
    if let Some(i) = out.iter().position(|x| !x.is_finite()) {
        return Err(cobotraj_core::PlanError::invalid_at(i, format!("t[{i}] = {} is not a finite time", out[i])).into());
    }
    Ok(out)
}

pub fn vec1<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    v.into_pyarray(py)
}

/// A flat row-major buffer as an (len / cols, cols) array.
pub fn to2<'py>(py: Python<'py>, v: Vec<f64>, cols: usize) -> Result<Bound<'py, PyArray2<f64>>> {
    let rows = if cols == 0 { 0 } else { v.len() / cols };
    Ok(Array2::from_shape_vec((rows, cols), v)
        .map_err(|e| cobotraj_core::PlanError::internal(e.to_string()))?
        .into_pyarray(py))
}

/// A flat row-major buffer as an array of `shape`.
pub fn shaped<'py>(py: Python<'py>, shape: Vec<usize>, v: Vec<f64>) -> Result<Bound<'py, PyAny>> {
    let arr = ArrayD::from_shape_vec(IxDyn(&shape), v).map_err(|e| cobotraj_core::PlanError::internal(e.to_string()))?;
    Ok(arr.into_pyarray(py).into_any())
}

pub fn rows3<'py>(py: Python<'py>, v: Vec<Point>) -> Bound<'py, PyArray2<f64>> {
    let n = v.len();
    let flat: Vec<f64> = v.into_iter().flatten().collect();
    Array2::from_shape_vec((n, 3), flat).expect("n x 3 buffer").into_pyarray(py)
}

/// A real scalar (int, float or a numpy number; not bool, not a string).
pub fn scalar(obj: &Bound<'_, PyAny>, name: &str) -> Result<f64> {
    match obj.extract::<f64>() {
        Ok(x) if !obj.is_instance_of::<PyBool>() && !obj.is_instance_of::<PyString>() => Ok(x),
        _ => Err(invalid(format!("{name} must be a real number, got {}", obj.repr()?))),
    }
}

/// An integer in `0..=max` (an int or a numpy integer; not bool, not a float); `what` says
/// what it is in the message ("`name` must be `what` in 0..=max").
pub fn index(obj: &Bound<'_, PyAny>, name: &str, what: &str, max: usize) -> Result<usize> {
    let out_of = || -> Result<usize> { Err(invalid(format!("{name} must be {what} in 0..={max}, got {}", obj.repr()?))) };
    if obj.is_instance_of::<PyBool>() {
        return out_of();
    }
    match obj.extract::<i128>() {
        Ok(i) if (0..=max as i128).contains(&i) => Ok(i as usize),
        _ => out_of(),
    }
}
