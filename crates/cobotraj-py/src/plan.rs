//! Binding of the whole pipeline: `plan` and the trajectory it returns. The Python
//! `cobotraj.Trajectory` wraps `TrajectoryCore` (shapes, scalars, pickling, scipy export).

use crate::convert::{self, to2};
use crate::errors::{invalid, run, Result};
use crate::options::PlanOptions;
use crate::robot::RobotCore;
use cobotraj_core::bspline::QuinticSpline;
use cobotraj_core::certify::{Certificate, LimitKind, Limits, Peak, N_LIMIT_KINDS};
use cobotraj_core::error::PlanError;
use cobotraj_core::path::Polyline;
use cobotraj_core::orientation::{check_quaternions, quaternions_from_matrices};
use cobotraj_core::planner::{plan as core_plan, plan_poses};
use cobotraj_core::tolerances::ENCLOSURE_ROUNDING;
use cobotraj_core::trajectory::{RepairRound, Report, Trajectory, TrajectoryParts};
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn peak_dict<'py>(py: Python<'py>, pk: &Peak) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("limit", pk.kind.name())?;
    d.set_item("joint", pk.joint)?;
    d.set_item("span", pk.span)?;
    d.set_item("time", pk.time)?;
    d.set_item("ratio", pk.ratio)?;
    // Joint limits from the roots of the span polynomials; tool limits as upper bounds over the
    // span plus the rounding allowance (`enclosure_rounding` of the report).
    d.set_item("method", if pk.kind.is_tool() { "enclosed" } else { "exact" })?;
    Ok(d)
}

fn ratios_dict<'py>(py: Python<'py>, max_ratio: &[f64; N_LIMIT_KINDS], worst: &[Option<Peak>; N_LIMIT_KINDS]) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let ratios = PyDict::new(py);
    let binding = PyDict::new(py);
    for k in LimitKind::ALL {
        let i = k as usize;
        if let Some(pk) = &worst[i] {
            ratios.set_item(k.name(), max_ratio[i])?;
            binding.set_item(k.name(), peak_dict(py, pk)?)?;
        }
    }
    Ok((ratios, binding))
}

fn report_dict<'py>(py: Python<'py>, r: &Report) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("duration_s", r.duration)?;
    d.set_item("mean_tool_acceleration_mm_s2", r.mean_tool_acceleration)?;
    d.set_item("time_above_0.5_a_max_s", r.time_above_half)?;
    d.set_item("time_above_0.8_a_max_s", r.time_above_08)?;
    d.set_item("share_above_0.5_a_max", r.share_above_half)?;
    d.set_item("share_above_0.8_a_max", r.share_above_08)?;
    d.set_item("peak_tool_speed_mm_s", r.peak_tool_speed)?;
    d.set_item("peak_tool_acceleration_mm_s2", r.peak_tool_acceleration)?;
    let (ratios, binding) = ratios_dict(py, &r.max_ratio, &r.worst)?;
    d.set_item("limit_ratios", ratios)?;
    d.set_item("binding", binding)?;
    d.set_item("enclosure_rounding", ENCLOSURE_ROUNDING)?;
    d.set_item("max_deviation_mm", r.max_deviation_mm)?;
    d.set_item("repair_rounds", r.repair_rounds)?;
    d.set_item("time_scale", r.time_scale)?;
    d.set_item("joint_bound_segments", r.joint_bound_segments)?;
    d.set_item("rate_hz", r.rate_hz)?;
    Ok(d)
}

/// The native trajectory. Use `cobotraj.Trajectory`.
#[pyclass(frozen, module = "cobotraj._core", name = "TrajectoryCore")]
pub struct TrajectoryCore {
    pub(crate) inner: Trajectory,
}

#[pymethods]
impl TrajectoryCore {
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }
    #[getter]
    fn dof(&self) -> usize {
        self.inner.spline().columns()
    }
    /// Time of every input point, s.
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec1(py, self.inner.input_times())
    }
    /// Time of every planned point (the spline's breakpoints), s.
    #[getter]
    fn planned_times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec1(py, self.inner.times().to_vec())
    }
    #[getter]
    fn planned_points<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::rows3(py, self.inner.path().points.clone())
    }
    /// The planned points on the input polyline, before smoothing: the corridor the path
    /// tolerance is certified against (mm).
    #[getter]
    fn corridor_points<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let pts = self.inner.limits().corridor.as_ref().map_or(&self.inner.path().points, |c| &c.points);
        convert::rows3(py, pts.clone())
    }
    #[getter]
    fn lookahead_speeds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec1(py, self.inner.lookahead_speeds().to_vec())
    }
    #[getter]
    fn input_to_planned(&self) -> Vec<usize> {
        self.inner.input_to_planned().to_vec()
    }
    #[getter]
    fn knots<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec1(py, self.inner.spline().knots().to_vec())
    }
    #[getter]
    fn control_points<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f64>>> {
        to2(py, self.inner.spline().control_points().to_vec(), self.dof())
    }
    #[getter]
    fn time_scale(&self) -> f64 {
        self.inner.time_scale()
    }
    /// (duration, worst ratio, violations) of every fit of the repair loop.
    #[getter]
    fn rounds(&self) -> Vec<(f64, f64, usize)> {
        self.inner.rounds().iter().map(|r| (r.duration, r.worst_ratio, r.violations)).collect()
    }
    /// Tool speed, acceleration, jerk limits and the path tolerance it was certified against
    /// (mm/s, mm/s², mm/s³, mm).
    #[getter]
    fn tool_limits(&self) -> (f64, f64, Option<f64>, Option<f64>) {
        let l = self.inner.limits();
        (l.tool_v_max, l.tool_a_max, l.tool_j_max, l.corridor.as_ref().map(|c| c.tolerance))
    }
    /// How far (mm) the corridor's polyline may be from the input polyline (points absorbed
    /// into a neighbour); the certificate adds it to every deviation. 0 if none was.
    #[getter]
    fn corridor_slack(&self) -> f64 {
        self.inner.limits().corridor.as_ref().map_or(0.0, |c| c.slack)
    }
    /// Tool angular speed and acceleration limits and the orientation tolerance it was
    /// certified against (rad/s, rad/s², rad).
    #[getter]
    fn orientation_limits(&self) -> (Option<f64>, Option<f64>, Option<f64>) {
        let l = self.inner.limits();
        (l.tool_w_max, l.tool_alpha_max, l.orientation.as_ref().map(|o| o.tolerance))
    }
    /// The orientations the tool is held to at the corridor's points, quaternions
    /// `[x, y, z, w]`; `None` if it is not held to any.
    #[getter]
    fn corridor_orientations<'py>(&self, py: Python<'py>) -> Result<Option<Bound<'py, PyArray2<f64>>>> {
        let Some(o) = self.inner.limits().orientation.as_ref() else { return Ok(None) };
        let flat: Vec<f64> = o.rotations.iter().flat_map(|q| [q.i, q.j, q.k, q.w]).collect();
        Ok(Some(to2(py, flat, 4)?))
    }
    #[getter]
    fn joint_bound_segments(&self) -> usize {
        self.inner.joint_bound_segments()
    }
    #[getter]
    fn joint_j_max(&self) -> Option<Vec<f64>> {
        self.inner.limits().joint.j_max.clone()
    }

    /// Joint derivatives 0..=max_deriv at 1-D times: a list of (len(t), p) arrays.
    fn joint_states<'py>(&self, py: Python<'py>, t: PyReadonlyArray1<'py, f64>, max_deriv: usize) -> Result<Vec<Bound<'py, PyArray2<f64>>>> {
        let ts = t.as_array().to_vec();
        if max_deriv > 5 {
            return Err(invalid(format!("derivative order must be 0..5, got {max_deriv}")));
        }
        let out = run(py, || self.inner.joint_states(&ts, max_deriv))?;
        let p = self.dof();
        let block = ts.len() * p;
        (0..=max_deriv).map(|r| to2(py, out[r * block..(r + 1) * block].to_vec(), p)).collect()
    }

    /// Tool position (mm), velocity (mm/s), acceleration (mm/s²) at 1-D times: three (len(t), 3).
    fn tool_states<'py>(
        &self,
        py: Python<'py>,
        t: PyReadonlyArray1<'py, f64>,
    ) -> Result<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)> {
        let ts = t.as_array().to_vec();
        let (p, v, a) = run(py, || self.inner.tool_states(&ts))?;
        Ok((convert::rows3(py, p), convert::rows3(py, v), convert::rows3(py, a)))
    }

    #[pyo3(signature = (rate_hz = 1000.0))]
    fn report<'py>(&self, py: Python<'py>, rate_hz: f64) -> Result<Bound<'py, PyDict>> {
        let r = run(py, || self.inner.report(rate_hz))?;
        Ok(report_dict(py, &r)?)
    }

    /// Re-run the certification of the final trajectory: (ok, ratios, binding, violations).
    fn verify<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyDict>> {
        let cert: Certificate = run(py, || self.inner.verify())?;
        let d = PyDict::new(py);
        d.set_item("ok", cert.ok)?;
        let (ratios, binding) = ratios_dict(py, &cert.max_ratio, &cert.worst)?;
        d.set_item("limit_ratios", ratios)?;
        d.set_item("binding", binding)?;
        d.set_item("enclosure_rounding", ENCLOSURE_ROUNDING)?;
        d.set_item("violations", cert.violations.len())?;
        Ok(d)
    }
}

/// plan(points, robot, options, quaternions=None, rotations=None) -> TrajectoryCore
///
/// A pose path gives the tool's orientation per point: `quaternions` (N, 4) `[x, y, z, w]`,
/// or `rotations` (N, 9) row-major rotation matrices.
#[pyfunction]
#[pyo3(signature = (points, robot, options, quaternions = None, rotations = None))]
pub fn plan(
    py: Python<'_>,
    points: PyReadonlyArray2<'_, f64>,
    robot: &RobotCore,
    options: &PlanOptions,
    quaternions: Option<PyReadonlyArray2<'_, f64>>,
    rotations: Option<PyReadonlyArray2<'_, f64>>,
) -> Result<TrajectoryCore> {
    let pts = convert::points(&points)?;
    let quats = convert::orientations(quaternions.as_ref(), rotations.as_ref())?;
    let inner = run(py, || match quats {
        Some(q) => {
            let q = match q {
                convert::Orientations::Quaternions(q) => q,
                convert::Orientations::Matrices(m) => quaternions_from_matrices(&m)?,
            };
            plan_poses(&pts, &q, &robot.inner, &options.inner)
        }
        None => core_plan(&pts, &robot.inner, &options.inner),
    })?;
    Ok(TrajectoryCore { inner })
}

/// quaternions_from_matrices(rotations (N, 9)) -> (N, 4): row-major rotation matrices as
/// quaternions `[x, y, z, w]`; `InvalidInput` naming the first that is not a rotation.
#[pyfunction]
#[pyo3(name = "quaternions_from_matrices")]
pub fn quaternions_from_matrices_py<'py>(py: Python<'py>, rotations: PyReadonlyArray2<'py, f64>) -> Result<Bound<'py, PyArray2<f64>>> {
    let m = match convert::orientations(None, Some(&rotations))? {
        Some(convert::Orientations::Matrices(m)) => m,
        _ => return Err(invalid("rotations must have shape (N, 9)")),
    };
    let q = quaternions_from_matrices(&m)?;
    to2(py, q.into_iter().flatten().collect(), 4)
}

/// Rebuild a trajectory from its pickled parts. The parts are checked now; the certificate is
/// not in the pickle (a tampered one cannot carry a false one) but computed again on first use.
#[pyfunction]
#[pyo3(signature = (robot, knots, control_points, tool_limits, joint_j_max, planned_points, input_to_planned, lookahead_speeds, time_scale, rounds, joint_bound_segments, corridor_points, orientation_limits = None, corridor_orientations = None, corridor_slack = 0.0))]
#[allow(clippy::too_many_arguments)]
pub fn trajectory_from_parts(
    py: Python<'_>,
    robot: &RobotCore,
    knots: Vec<f64>,
    control_points: PyReadonlyArray2<'_, f64>,
    tool_limits: (f64, f64, Option<f64>, Option<f64>),
    joint_j_max: Option<Vec<f64>>,
    planned_points: PyReadonlyArray2<'_, f64>,
    input_to_planned: Vec<usize>,
    lookahead_speeds: Vec<f64>,
    time_scale: f64,
    rounds: Vec<(f64, f64, usize)>,
    joint_bound_segments: usize,
    corridor_points: PyReadonlyArray2<'_, f64>,
    orientation_limits: Option<(Option<f64>, Option<f64>, Option<f64>)>,
    corridor_orientations: Option<PyReadonlyArray2<'_, f64>>,
    corridor_slack: f64,
) -> Result<TrajectoryCore> {
    let (cps, cols) = convert::flat(&control_points);
    let pts = convert::points(&planned_points)?;
    let corridor = convert::points(&corridor_points)?;
    let kept = match convert::orientations(corridor_orientations.as_ref(), None)? {
        Some(convert::Orientations::Quaternions(q)) => Some(check_quaternions(&q)?),
        _ => None,
    };
    let robot = robot.inner.clone();
    let inner = run(py, move || {
        let spline = QuinticSpline::from_parts(knots, cps, cols)?;
        let path = Polyline::new(&pts)?;
        let mut limits = Limits::new(&robot, joint_j_max.as_deref(), tool_limits.0, tool_limits.1, tool_limits.2);
        if let Some(tol) = tool_limits.3 {
            if corridor.len() != path.n_points() {
                return Err(PlanError::invalid("inconsistent trajectory parts: corridor and planned points differ in count"));
            }
            limits = limits.with_corridor(corridor.clone(), tol, corridor_slack);
        }
        let orientation_limits = orientation_limits.unwrap_or((None, None, None));
        limits = limits.with_angular(orientation_limits.0, orientation_limits.1);
        match (orientation_limits.2, kept) {
            (Some(tol), Some(r)) if r.len() == corridor.len() => limits = limits.with_orientation(corridor, r, tol),
            (None, None) => {}
            _ => return Err(PlanError::invalid("inconsistent trajectory parts: the orientation tolerance and the corridor's orientations")),
        }
        let rounds = rounds.into_iter().map(|(duration, worst_ratio, violations)| RepairRound { duration, worst_ratio, violations }).collect();
        Trajectory::from_parts(TrajectoryParts { robot, limits, spline, time_scale, path, input_to_planned, lookahead_speeds, rounds, joint_bound_segments })
    })?;
    Ok(TrajectoryCore { inner })
}
