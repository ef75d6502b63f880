//! numpy ⇄ core conversions. The Python layer has already checked dtype and shape; here the
//! values are read (any memory layout) and results are returned as owned numpy arrays.

use cobotraj_core::path::Point;
use cobotraj_core::PlanError;
use numpy::ndarray::{Array2, ArrayViewD};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2, PyReadonlyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyString};

/// Rows of an (N, 3) float64 array as points.
pub fn points(a: &PyReadonlyArray2<'_, f64>) -> cobotraj_core::Result<Vec<Point>> {
    let v = a.as_array();
    if v.ncols() != 3 {
        return Err(PlanError::invalid(format!("points must have shape (N, 3), got (N, {})", v.ncols())));
    }
    Ok(v.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect())
}

/// Times as a flat vector; a non-finite time is an error naming its index.
pub fn times(t: &ArrayViewD<'_, f64>) -> cobotraj_core::Result<Vec<f64>> {
    let out: Vec<f64> = t.iter().copied().collect();
    if let Some(i) = out.iter().position(|x| !x.is_finite()) {
        return Err(PlanError::invalid_at(i, format!("t[{i}] = {} is not a finite time", out[i])));
    }
    Ok(out)
}

pub fn vec1<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    v.into_pyarray(py)
}

/// A flat row-major buffer as an (len / cols, cols) array.
pub fn to2<'py>(py: Python<'py>, v: Vec<f64>, cols: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let rows = if cols == 0 { 0 } else { v.len() / cols };
    Array2::from_shape_vec((rows, cols), v)
        .map(|a| a.into_pyarray(py))
        .map_err(|e| crate::errors::to_py(py, PlanError::internal(e.to_string())))
}

pub fn rows3<'py>(py: Python<'py>, v: Vec<Point>) -> Bound<'py, PyArray2<f64>> {
    let n = v.len();
    let flat: Vec<f64> = v.into_iter().flatten().collect();
    Array2::from_shape_vec((n, 3), flat).expect("n x 3 buffer").into_pyarray(py)
}

/// The argument conversions of the native classes (`Spline`, `Profile`, `CartesianPlan`), which
/// have no Python layer in front: every wrong type or value is an `InvalidInput` naming the
/// argument, never pyo3's TypeError / ValueError / OverflowError.
fn invalid(py: Python<'_>, message: String) -> PyErr {
    crate::errors::to_py(py, PlanError::invalid(message))
}

/// A float64 array (any shape, C order) from numbers of dtype kind float, int or uint (what
/// `numpy.asarray` makes of `obj`); bool, complex, strings, objects and `None` are refused.
pub fn real_array<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    let py = obj.py();
    let arr = py
        .import("numpy")?
        .call_method1("asarray", (obj,))
        .map_err(|e| invalid(py, format!("{name} must be real numbers: {e}")))?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "f" | "i" | "u") {
        let dtype = arr.getattr("dtype")?.str()?.to_string();
        return Err(invalid(py, format!("{name} must hold real numbers (float or int), got dtype {dtype}")));
    }
    arr.call_method1("astype", ("float64",))?.extract::<PyReadonlyArrayDyn<'py, f64>>()
}

/// A real scalar (int, float or a numpy number; not bool).
pub fn real(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    let py = obj.py();
    match obj.extract::<f64>() {
        Ok(x) if !obj.is_instance_of::<PyBool>() && !obj.is_instance_of::<PyString>() => Ok(x),
        _ => Err(invalid(py, format!("{name} must be a real number, got {}", obj.repr()?))),
    }
}

/// An integer in `0..=max` (an int or a numpy integer; not bool, not a float); `what` says
/// what it is in the message ("`name` must be `what` in 0..=max").
pub fn index(obj: &Bound<'_, PyAny>, name: &str, what: &str, max: usize) -> PyResult<usize> {
    let py = obj.py();
    let out_of = || -> PyResult<PyErr> { Ok(invalid(py, format!("{name} must be {what} in 0..={max}, got {}", obj.repr()?))) };
    if obj.is_instance_of::<PyBool>() {
        return Err(out_of()?);
    }
    match obj.extract::<i128>() {
        Ok(i) if (0..=max as i128).contains(&i) => Ok(i as usize),
        _ => Err(out_of()?),
    }
}
