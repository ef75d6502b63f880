//! numpy ⇄ core conversions. The Python layer has already checked dtype and shape; here the
//! values are read (any memory layout) and results are returned as owned numpy arrays.

use cobotraj_core::path::Point;
use cobotraj_core::PlanError;
use numpy::ndarray::{Array2, ArrayViewD};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;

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
