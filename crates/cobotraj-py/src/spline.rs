//! Binding of stage 5: the quintic B-spline fit (`fit_quintic`) and the fitted `Spline`.
//!
//! The Python wrapper `cobotraj.fit_quintic` has already checked dtypes and shapes (float64 `t`
//! of shape (n,), `q` of shape (n,) or (n, p), one end derivative per column); the values
//! (finite, strictly increasing times, n >= 2, derivatives within float64) are checked in the
//! core. A spline remembers whether `q` was 1-D, so that its control points and values come back
//! without the column axis.

use crate::convert::{self, c_order, shaped};
use crate::errors::{run, Result};
use cobotraj_core::bspline::{fit_quintic as core_fit, QuinticSpline, DEGREE};
use cobotraj_core::PlanError;
use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyImportError;
use pyo3::prelude::*;
use pyo3::types::{PyTuple, PyType};
use pyo3::IntoPyObjectExt;

/// `(columns, q was 1-D)` from the shape of `q` or of the control points.
fn columns_of(shape: &[usize], name: &str) -> cobotraj_core::Result<(usize, bool)> {
    let (p, vector) = match shape {
        [_] => (1, true),
        [_, p] => (*p, false),
        _ => {
            return Err(PlanError::invalid(format!(
                "{name} must have shape (n,) or (n, p), got {} dimensions (shape {shape:?})",
                shape.len()
            )))
        }
    };
    if p == 0 {
        return Err(PlanError::invalid(format!("{name} must have at least one column, got shape {shape:?}")));
    }
    Ok((p, vector))
}

/// fit_quintic(t, q, v0, a0, v1, a1) -> Spline. See `cobotraj.fit_quintic`.
#[pyfunction]
#[pyo3(signature = (t, q, v0, a0, v1, a1))]
pub fn fit_quintic<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    q: PyReadonlyArrayDyn<'py, f64>,
    v0: Vec<f64>,
    a0: Vec<f64>,
    v1: Vec<f64>,
    a1: Vec<f64>,
) -> Result<Spline> {
    let (_, vector) = columns_of(q.shape(), "q")?;
    let ts = c_order(&t);
    let qs = c_order(&q);
    let (ts, qs) = (&*ts, &*qs);
    let inner = run(py, move || core_fit(ts, qs, &v0, &a0, &v1, &a1))?;
    Ok(Spline { inner, vector })
}

/// A quintic (degree-5) B-spline through the fitted points, one column per joint.
#[pyclass(frozen, module = "cobotraj")]
pub struct Spline {
    inner: QuinticSpline,
    /// `q` was 1-D: control points and values come back without the column axis.
    vector: bool,
}

impl Spline {
    /// The shape of `t` and the derivative `nu` (with `through`: derivatives `0..=nu`, in blocks)
    /// of every column at its times, evaluated with the GIL released.
    fn evaluate(&self, py: Python<'_>, t: &Bound<'_, PyAny>, nu: usize, through: bool) -> Result<(Vec<usize>, Vec<f64>)> {
        let t = convert::real(t, "t")?;
        let ts = c_order(&t);
        let (ts, spline) = (&*ts, &self.inner);
        let out = run(py, move || {
            let blocks = if through { nu + 1 } else { 1 };
            let mut out = vec![0.0; blocks * ts.len() * spline.columns()];
            if through {
                spline.eval_many_derivs(ts, nu, &mut out)?;
            } else {
                spline.eval_many(ts, nu, &mut out)?;
            }
            Ok(out)
        })?;
        Ok((t.shape().to_vec(), out))
    }

    /// The shape of one evaluation at times of shape `tshape`: `tshape + (p,)`, or `tshape` for
    /// a 1-D spline.
    fn value_shape(&self, tshape: &[usize]) -> Vec<usize> {
        let mut shape = tshape.to_vec();
        if !self.vector {
            shape.push(self.inner.columns());
        }
        shape
    }

}

#[pymethods]
impl Spline {
    /// Spline(knots, control_points): rebuild a spline from its parts (as pickling does).
    #[new]
    #[pyo3(signature = (knots, control_points))]
    fn new<'py>(py: Python<'py>, knots: &Bound<'py, PyAny>, control_points: &Bound<'py, PyAny>) -> Result<Self> {
        let knots = convert::real(knots, "knots")?;
        let control_points = convert::real(control_points, "control_points")?;
        if knots.ndim() != 1 {
            return Err(PlanError::invalid(format!("knots must be 1-D, got shape {:?}", knots.shape())).into());
        }
        let (p, vector) = columns_of(control_points.shape(), "control_points")?;
        let k = knots.as_array().iter().copied().collect();
        let c = c_order(&control_points).into_owned();
        let inner = run(py, move || QuinticSpline::from_parts(k, c, p))?;
        Ok(Spline { inner, vector })
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyType>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let s = slf.get();
        let args = PyTuple::new(py, [s.knots(py).into_any(), s.control_points(py)?])?;
        Ok((slf.get_type(), args))
    }

    fn __repr__(&self) -> String {
        let b = self.inner.breakpoints();
        let shape = if self.vector { String::new() } else { format!(", {} columns", self.inner.columns()) };
        format!(
            "Spline(degree 5, {} points{shape}, t in [{}, {}] s, clamped outside)",
            b.len(),
            self.inner.t_start(),
            self.inner.t_end()
        )
    }

    /// The knot vector, (n + 10,): t_0 and t_(n-1) six-fold around t_1 .. t_(n-2) (scipy's `t`).
    #[getter]
    fn knots<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec1(py, self.inner.knots().to_vec())
    }
    /// Alias of `knots` (scipy's naming).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.knots(py)
    }
    /// The control points, (n + 4, p), or (n + 4,) if q was 1-D (scipy's `c`).
    #[getter]
    fn control_points<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        let c = self.inner.control_points().to_vec();
        if self.vector {
            return Ok(convert::vec1(py, c).into_any());
        }
        Ok(convert::to2(py, c, self.inner.columns())?.into_any())
    }
    /// Alias of `control_points` (scipy's naming).
    #[getter]
    fn c<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        self.control_points(py)
    }
    #[getter]
    fn degree(&self) -> usize {
        DEGREE
    }
    /// The number of polynomial pieces, n - 1.
    #[getter]
    fn n_spans(&self) -> usize {
        self.inner.n_spans()
    }
    /// The n fitted times t_0 .. t_(n-1), s.
    #[getter]
    fn breakpoints<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec1(py, self.inner.breakpoints().to_vec())
    }

    /// The `nu`-th derivative (0..5) at `t`: shape `t.shape + (p,)` (`t.shape` for a 1-D
    /// spline, a float for a scalar `t`). Times outside `[t_0, t_(n-1)]` are clamped.
    #[pyo3(signature = (t, nu = None))]
    fn __call__<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>, nu: Option<&Bound<'py, PyAny>>) -> Result<Py<PyAny>> {
        let nu = nu.map_or(Ok(0), |nu| convert::index(nu, "nu", "a derivative order", DEGREE))?;
        let (tshape, out) = self.evaluate(py, t, nu, false)?;
        if tshape.is_empty() && self.vector {
            return Ok(out[0].into_py_any(py)?);
        }
        Ok(shaped(py, self.value_shape(&tshape), out)?.unbind())
    }

    /// The derivatives 0..=max_nu at `t`, as a tuple of `max_nu + 1` arrays shaped as `__call__`'s.
    #[pyo3(signature = (t, max_nu = None))]
    fn derivatives<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        max_nu: Option<&Bound<'py, PyAny>>,
    ) -> Result<Bound<'py, PyTuple>> {
        let max_nu = max_nu.map_or(Ok(3), |m| convert::index(m, "max_nu", "a derivative order", DEGREE))?;
        let (tshape, out) = self.evaluate(py, t, max_nu, true)?;
        if tshape.is_empty() && self.vector {
            return Ok(PyTuple::new(py, out)?);
        }
        let mut shape = vec![max_nu + 1];
        shape.extend(self.value_shape(&tshape));
        let all = shaped(py, shape, out)?;
        // Views into one array, one per derivative order.
        let items = (0..=max_nu).map(|r| all.get_item(r)).collect::<PyResult<Vec<_>>>()?;
        Ok(PyTuple::new(py, items)?)
    }

    /// The same spline as a `scipy.interpolate.BSpline(t, c, 5)` (which extrapolates outside
    /// `[t_0, t_(n-1)]` where this one clamps).
    fn to_scipy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let interp = py.import("scipy.interpolate").map_err(|e| {
            if e.is_instance_of::<PyImportError>(py) {
                PyImportError::new_err(format!(
                    "Spline.to_scipy() needs scipy, which is not installed: pip install scipy ({e})"
                ))
            } else {
                e
            }
        })?;
        interp.getattr("BSpline")?.call1((self.knots(py), self.control_points(py)?, DEGREE))
    }
}
