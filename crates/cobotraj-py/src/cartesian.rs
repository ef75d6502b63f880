//! Binding of stages 1 and 2: `lookahead`, `Profile`, `cartesian_plan` / `CartesianPlan`, and
//! the generated paths.

use crate::convert;
use crate::errors::{run, Result};
use cobotraj_core::cartesian::CartesianPlan as CorePlan;
use cobotraj_core::lookahead::{lookahead as core_lookahead, CartesianLimits, Method, Options};
use cobotraj_core::path::{self, Polyline};
use cobotraj_core::profile::Profile as CoreProfile;
use cobotraj_core::PlanError;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::IntoPyObjectExt;

fn method(name: &str) -> cobotraj_core::Result<Method> {
    match name {
        "two_pass" => Ok(Method::TwoPass),
        "iterative" => Ok(Method::Iterative),
        other => Err(PlanError::invalid(format!(
            "method must be \"two_pass\" or \"iterative\", got {other:?}"
        ))),
    }
}

/// Evaluate `f` (returning `width` values per time) at every time of `t`: a float for a scalar
/// `t` (width 1), else an array of `t.shape` (+ `(width,)` when width > 1).
fn eval_times<'py>(
    py: Python<'py>,
    t: &Bound<'py, PyAny>,
    width: usize,
    f: impl Fn(f64, &mut [f64]) + Send + Sync,
) -> Result<Py<PyAny>> {
    let t = convert::real(t, "t")?;
    let view = t.as_array();
    let mut shape = view.shape().to_vec();
    let ts = convert::times(&view)?;
    let out = run(py, || {
        let mut out = vec![0.0; ts.len() * width];
        for (k, &x) in ts.iter().enumerate() {
            f(x, &mut out[k * width..(k + 1) * width]);
        }
        Ok(out)
    })?;
    if shape.is_empty() && width == 1 {
        return Ok(out[0].into_py_any(py)?);
    }
    if width > 1 {
        shape.push(width);
    }
    Ok(convert::shaped(py, shape, out)?.unbind())
}

/// lookahead(points, v_max, a_max, method, l_step, v_start, v_end) -> speeds per input point
#[pyfunction]
#[pyo3(signature = (points, v_max, a_max, method = "two_pass", l_step = None, v_start = 0.0, v_end = 0.0))]
#[allow(clippy::too_many_arguments)]
pub fn lookahead<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    v_max: f64,
    a_max: f64,
    method: &str,
    l_step: Option<f64>,
    v_start: f64,
    v_end: f64,
) -> Result<Bound<'py, PyArray1<f64>>> {
    let pts = convert::points(&points)?;
    let method = method.to_owned();
    let speeds = run(py, move || {
        let limits = CartesianLimits::new(v_max, a_max)?;
        let opts = Options { method: self::method(&method)?, l_step, v_start, v_end };
        opts.validate(&limits)?;
        let poly = Polyline::new(&pts)?;
        let v = core_lookahead(&poly, &limits, &opts)?;
        Ok(poly.to_input(&v))
    })?;
    Ok(convert::vec1(py, speeds))
}

/// The ACC/DEC profile of one straight segment (paper Eq. 11, Tabs. 1-2).
#[pyclass(frozen, module = "cobotraj")]
pub struct Profile {
    inner: CoreProfile,
}

#[pymethods]
impl Profile {
    #[new]
    #[pyo3(signature = (length, v_start, v_end, v_max, a_max))]
    fn new(
        py: Python<'_>,
        length: &Bound<'_, PyAny>,
        v_start: &Bound<'_, PyAny>,
        v_end: &Bound<'_, PyAny>,
        v_max: &Bound<'_, PyAny>,
        a_max: &Bound<'_, PyAny>,
    ) -> Result<Self> {
        let (length, v_start, v_end) =
            (convert::scalar(length, "length")?, convert::scalar(v_start, "v_start")?, convert::scalar(v_end, "v_end")?);
        let (v_max, a_max) = (convert::scalar(v_max, "v_max")?, convert::scalar(a_max, "a_max")?);
        let inner = run(py, || CoreProfile::new(length, v_start, v_end, v_max, a_max))?;
        Ok(Profile { inner })
    }

    fn __getnewargs__(&self) -> (f64, f64, f64, f64, f64) {
        let p = &self.inner;
        (p.length, p.v_start, p.v_end, p.v_max, p.a_max)
    }

    fn __repr__(&self) -> String {
        let p = &self.inner;
        format!(
            "Profile(length={}, v_start={}, v_end={}, v_max={}, a_max={}) # case {}, {:.6} s",
            p.length, p.v_start, p.v_end, p.v_max, p.a_max, p.case, p.duration()
        )
    }

    #[getter]
    fn case(&self) -> u8 {
        self.inner.case
    }
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }
    #[getter]
    fn length(&self) -> f64 {
        self.inner.length
    }
    #[getter]
    fn v_start(&self) -> f64 {
        self.inner.v_start
    }
    #[getter]
    fn v_end(&self) -> f64 {
        self.inner.v_end
    }
    #[getter]
    fn v_max(&self) -> f64 {
        self.inner.v_max
    }
    #[getter]
    fn a_max(&self) -> f64 {
        self.inner.a_max
    }
    #[getter]
    fn v_peak(&self) -> f64 {
        self.inner.v_peak
    }
    /// (t_acc, t_uniform, t_dec): the durations of the three phases, s.
    #[getter]
    fn phases(&self) -> (f64, f64, f64) {
        (self.inner.t_acc, self.inner.t_uniform, self.inner.t_dec)
    }

    fn position<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> Result<Py<PyAny>> {
        let p = self.inner;
        eval_times(py, t, 1, move |x, o| o[0] = p.state(x)[0])
    }
    fn velocity<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> Result<Py<PyAny>> {
        let p = self.inner;
        eval_times(py, t, 1, move |x, o| o[0] = p.state(x)[1])
    }
    fn acceleration<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> Result<Py<PyAny>> {
        let p = self.inner;
        eval_times(py, t, 1, move |x, o| o[0] = p.state(x)[2])
    }
    fn jerk<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> Result<Py<PyAny>> {
        let p = self.inner;
        eval_times(py, t, 1, move |x, o| o[0] = p.state(x)[3])
    }
}

/// The tool's planned motion along a polyline (stages 1 + 2).
#[pyclass(frozen, module = "cobotraj")]
pub struct CartesianPlan {
    inner: CorePlan,
    l_step: Option<f64>,
}

#[pymethods]
impl CartesianPlan {
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }
    /// Look-ahead speed at every input point, mm/s.
    #[getter]
    fn speeds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec1(py, self.inner.path.to_input(&self.inner.speeds))
    }
    /// Time at every input point, s.
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec1(py, self.inner.path.to_input(&self.inner.times))
    }
    /// Distance along the path at every input point, mm.
    #[getter]
    fn distances<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec1(py, self.inner.path.to_input(&self.inner.distances))
    }
    /// Tab. 1 case (1-7) of every segment between distinct points.
    #[getter]
    fn cases<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u8>> {
        self.inner.profiles.iter().map(|p| p.case).collect::<Vec<u8>>().into_pyarray(py)
    }
    #[getter]
    fn v_max(&self) -> f64 {
        self.inner.limits.v_max
    }
    #[getter]
    fn a_max(&self) -> f64 {
        self.inner.limits.a_max
    }
    #[getter]
    fn l_step(&self) -> Option<f64> {
        self.l_step
    }

    /// The profile of segment `i` (between the i-th and (i+1)-th distinct points).
    fn profile(&self, i: &Bound<'_, PyAny>) -> Result<Profile> {
        let n = self.inner.profiles.len();
        let i = convert::index(i, "the segment index", &format!("an integer (the path has {n} segments)"), n - 1)?;
        Ok(Profile { inner: self.inner.profiles[i] })
    }

    /// (points (M,3), times (M,), speeds (M,)): break points plus linear points every `l_step` mm.
    fn linear_points<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let lp = self.inner.linear_points(self.l_step.unwrap_or(f64::INFINITY));
        (convert::rows3(py, lp.points), convert::vec1(py, lp.times), convert::vec1(py, lp.speeds))
    }

    fn position<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> Result<Py<PyAny>> {
        let plan = &self.inner;
        eval_times(py, t, 3, |x, o| o.copy_from_slice(&plan.state(x).position))
    }
    fn speed<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> Result<Py<PyAny>> {
        let plan = &self.inner;
        eval_times(py, t, 1, |x, o| o[0] = plan.state(x).speed)
    }
    fn acceleration<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> Result<Py<PyAny>> {
        let plan = &self.inner;
        eval_times(py, t, 1, |x, o| o[0] = plan.state(x).acceleration)
    }
    fn jerk<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> Result<Py<PyAny>> {
        let plan = &self.inner;
        eval_times(py, t, 1, |x, o| o[0] = plan.state(x).jerk)
    }
    fn distance<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> Result<Py<PyAny>> {
        let plan = &self.inner;
        eval_times(py, t, 1, |x, o| o[0] = plan.state(x).distance)
    }

    fn __repr__(&self) -> String {
        format!(
            "CartesianPlan({} points, {:.6} s, v_max={}, a_max={})",
            self.inner.path.input_to_merged.len(),
            self.inner.duration(),
            self.inner.limits.v_max,
            self.inner.limits.a_max
        )
    }
}

#[pyfunction]
#[pyo3(signature = (points, v_max, a_max, method = "two_pass", l_step = None, v_start = 0.0, v_end = 0.0))]
#[allow(clippy::too_many_arguments)]
pub fn cartesian_plan(
    py: Python<'_>,
    points: PyReadonlyArray2<'_, f64>,
    v_max: f64,
    a_max: f64,
    method: &str,
    l_step: Option<f64>,
    v_start: f64,
    v_end: f64,
) -> Result<CartesianPlan> {
    let pts = convert::points(&points)?;
    let method = method.to_owned();
    let inner = run(py, move || {
        let limits = CartesianLimits::new(v_max, a_max)?;
        let opts = Options { method: self::method(&method)?, l_step, v_start, v_end };
        opts.validate(&limits)?;
        CorePlan::new(Polyline::new(&pts)?, limits, &opts)
    })?;
    Ok(CartesianPlan { inner, l_step })
}

#[pyfunction]
pub fn reference_path(py: Python<'_>) -> Bound<'_, PyArray2<f64>> {
    convert::rows3(py, path::reference_path())
}

#[pyfunction]
pub fn spiral_path(py: Python<'_>, n: usize) -> Result<Bound<'_, PyArray2<f64>>> {
    Ok(convert::rows3(py, path::spiral(n)?))
}
