//! Binding of stage 3: the robot model, forward/inverse kinematics and Jacobians. Batched
//! joint data cross as (N, p) float64 arrays; the Python `Robot` class wraps this one and
//! handles single configurations and dtype/shape checks.

use crate::convert::{self, flat, to2};
use crate::errors::{run, Result};
use cobotraj_core::kinematics::{
    isometry_from_matrix, Convention, DhLink, IkMethod, IkOptions, JointLimits, Robot as CoreRobot, UrdfChain,
};
use cobotraj_core::path::Point;
use cobotraj_core::PlanError;
use cobotraj_core::orientation::{check_quaternions, quaternions_from_matrices};
use nalgebra::{Matrix3, Matrix4};
use numpy::ndarray::Array3;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray2};
use pyo3::prelude::*;

fn matrix4(a: &PyReadonlyArray2<'_, f64>, name: &str) -> cobotraj_core::Result<Matrix4<f64>> {
    let v = a.as_array();
    if v.shape() != [4, 4] {
        return Err(PlanError::invalid(format!("{name} must be a 4x4 homogeneous transform, got shape {:?}", v.shape())));
    }
    Ok(Matrix4::from_fn(|r, c| v[[r, c]]))
}


/// The native robot model. Use `cobotraj.Robot`.
#[pyclass(frozen, module = "cobotraj._core", name = "RobotCore")]
pub struct RobotCore {
    pub inner: CoreRobot,
}

impl RobotCore {
    fn states(&self, name: &str, a: &PyReadonlyArray2<'_, f64>) -> cobotraj_core::Result<Vec<f64>> {
        let (v, cols) = flat(a);
        if cols != self.inner.dof() {
            return Err(PlanError::invalid(format!(
                "{name} must have shape (N, {}) for this {}-joint robot, got (N, {cols})",
                self.inner.dof(),
                self.inner.dof()
            )));
        }
        Ok(v)
    }
}

#[pymethods]
impl RobotCore {
    #[staticmethod]
    #[pyo3(signature = (tool_length = 60.0, pitch = 0.0))]
    fn paper_arm(py: Python<'_>, tool_length: f64, pitch: f64) -> Result<Self> {
        let inner = run(py, || CoreRobot::paper_arm_with_pitch(tool_length, pitch))?;
        Ok(RobotCore { inner })
    }

    #[staticmethod]
    #[pyo3(signature = (dh, modified, range_lo, range_hi, v_max, a_max, j_max, tool, base, joint_names = None))]
    #[allow(clippy::too_many_arguments)]
    fn from_dh(
        py: Python<'_>,
        dh: PyReadonlyArray2<'_, f64>,
        modified: bool,
        range_lo: Vec<f64>,
        range_hi: Vec<f64>,
        v_max: Vec<f64>,
        a_max: Vec<f64>,
        j_max: Option<Vec<f64>>,
        tool: PyReadonlyArray2<'_, f64>,
        base: PyReadonlyArray2<'_, f64>,
        joint_names: Option<Vec<String>>,
    ) -> Result<Self> {
        let (table, cols) = flat(&dh);
        let tool = matrix4(&tool, "tool")?;
        let base = matrix4(&base, "base")?;
        let inner = run(py, move || {
            if cols != 4 {
                return Err(PlanError::invalid(format!(
                    "dh must have shape (p, 4) with columns d (mm), a (mm), alpha (rad), offset (rad); got (p, {cols})"
                )));
            }
            let links: Vec<DhLink> = table.chunks_exact(4).map(|r| DhLink::new(r[0], r[1], r[2], r[3])).collect();
            let limits = JointLimits { range_lo, range_hi, v_max, a_max, j_max };
            let convention = if modified { Convention::Modified } else { Convention::Standard };
            let robot = CoreRobot::from_dh(
                &links,
                convention,
                limits,
                isometry_from_matrix(&base).map_err(|e| PlanError::invalid(format!("base: {e}")))?,
                isometry_from_matrix(&tool).map_err(|e| PlanError::invalid(format!("tool: {e}")))?,
            )?;
            match joint_names {
                Some(names) => robot.with_joint_names(names),
                None => Ok(robot),
            }
        })?;
        Ok(RobotCore { inner })
    }

    /// The chain of a URDF between two links, parsed once, before its limits.
    #[staticmethod]
    #[pyo3(signature = (xml, base_link = None, tip_link = None))]
    fn urdf_chain(py: Python<'_>, xml: &str, base_link: Option<&str>, tip_link: Option<&str>) -> Result<UrdfChainCore> {
        Ok(UrdfChainCore { inner: run(py, || UrdfChain::parse(xml, base_link, tip_link))? })
    }

    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.joint_names().to_vec()
    }

    #[getter]
    fn dof(&self) -> usize {
        self.inner.dof()
    }
    #[getter]
    fn is_paper_arm(&self) -> bool {
        self.inner.closed_form().is_some()
    }
    /// `"paper_arm"`, `"ur"` (a chain built like a UR) or `None` (damped least squares).
    #[getter]
    fn closed_form_ik(&self) -> Option<&'static str> {
        match (self.inner.closed_form(), self.inner.ur_closed_form()) {
            (Some(_), _) => Some("paper_arm"),
            (None, Some(_)) => Some("ur"),
            (None, None) => None,
        }
    }
    #[getter]
    fn tool_length(&self) -> Option<f64> {
        self.inner.closed_form().map(|a| a.tool_length_mm())
    }
    #[getter]
    fn pitch(&self) -> Option<f64> {
        self.inner.closed_form().map(|a| a.pitch_rad())
    }
    #[getter]
    fn convention(&self) -> Option<&'static str> {
        self.inner.dh().map(|(_, c)| match c {
            Convention::Standard => "standard",
            Convention::Modified => "modified",
        })
    }
    /// (p, 4): d (mm), a (mm), alpha (rad), offset (rad) per joint.
    #[getter]
    fn dh<'py>(&self, py: Python<'py>) -> Result<Option<Bound<'py, PyArray2<f64>>>> {
        let Some((links, _)) = self.inner.dh() else { return Ok(None) };
        let v = links.iter().flat_map(|l| [l.d_mm, l.a_mm, l.alpha_rad, l.offset_rad]).collect();
        to2(py, v, 4).map(Some)
    }
    #[getter]
    fn joint_ranges<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f64>>> {
        let l = self.inner.limits();
        to2(py, l.range_lo.iter().zip(&l.range_hi).flat_map(|(a, b)| [*a, *b]).collect(), 2)
    }
    #[getter]
    fn v_max<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec1(py, self.inner.limits().v_max.clone())
    }
    #[getter]
    fn a_max<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec1(py, self.inner.limits().a_max.clone())
    }
    #[getter]
    fn j_max<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner.limits().j_max.clone().map(|j| convert::vec1(py, j))
    }
    #[getter]
    fn tool<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f64>>> {
        let m = self.inner.tool().to_homogeneous();
        to2(py, (0..16).map(|k| m[(k / 4, k % 4)]).collect(), 4)
    }
    #[getter]
    fn base<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f64>>> {
        let m = self.inner.base().to_homogeneous();
        to2(py, (0..16).map(|k| m[(k / 4, k % 4)]).collect(), 4)
    }

    /// (N, p) joint angles -> (N, 3) tool positions, mm.
    fn fk<'py>(&self, py: Python<'py>, q: PyReadonlyArray2<'py, f64>) -> Result<Bound<'py, PyArray2<f64>>> {
        let q = self.states("q", &q)?;
        let pts = run(py, || self.inner.fk_positions(&q))?;
        Ok(convert::rows3(py, pts))
    }

    /// (N, p) -> (N, 4, 4) tool poses.
    fn fk_pose<'py>(&self, py: Python<'py>, q: PyReadonlyArray2<'py, f64>) -> Result<Bound<'py, PyArray3<f64>>> {
        let q = self.states("q", &q)?;
        let poses = run(py, || self.inner.fk_poses(&q))?;
        let n = poses.len();
        let flat: Vec<f64> = poses.iter().flat_map(|m| (0..16).map(move |k| m[(k / 4, k % 4)])).collect();
        Ok(Array3::from_shape_vec((n, 4, 4), flat).expect("n x 4 x 4").into_pyarray(py))
    }

    /// (N, p) -> (N, 6, p) geometric Jacobians (rows: linear mm/rad, angular rad/rad).
    fn jacobian<'py>(&self, py: Python<'py>, q: PyReadonlyArray2<'py, f64>) -> Result<Bound<'py, PyArray3<f64>>> {
        let p = self.inner.dof();
        let q = self.states("q", &q)?;
        let flat = run(py, || {
            let mut out = Vec::with_capacity(q.len() * 6);
            for qi in q.chunks_exact(p) {
                let j = self.inner.jacobian(qi)?;
                for r in 0..6 {
                    for c in 0..p {
                        out.push(j[(r, c)]);
                    }
                }
            }
            Ok(out)
        })?;
        let n = flat.len() / (6 * p);
        Ok(Array3::from_shape_vec((n, 6, p), flat).expect("n x 6 x p").into_pyarray(py))
    }

    /// (N, p), (N, p) -> (N, 6): `Jdot qd`.
    fn jdot_qdot<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray2<'py, f64>,
        qd: PyReadonlyArray2<'py, f64>,
    ) -> Result<Bound<'py, PyArray2<f64>>> {
        let p = self.inner.dof();
        let q = self.states("q", &q)?;
        let qd = self.states("qd", &qd)?;
        let out = run(py, || {
            if q.len() != qd.len() {
                return Err(PlanError::invalid(format!("q has {} rows, qd has {}", q.len() / p, qd.len() / p)));
            }
            let mut out = Vec::with_capacity(q.len() / p * 6);
            for (qi, qdi) in q.chunks_exact(p).zip(qd.chunks_exact(p)) {
                out.extend_from_slice(&self.inner.jdot_qdot(qi, qdi)?);
            }
            Ok(out)
        })?;
        to2(py, out, 6)
    }

    /// (N, p) -> (N,): condition number of the position Jacobian.
    fn condition_number<'py>(&self, py: Python<'py>, q: PyReadonlyArray2<'py, f64>) -> Result<Bound<'py, PyArray1<f64>>> {
        let p = self.inner.dof();
        let q = self.states("q", &q)?;
        let out = run(py, || q.chunks_exact(p).map(|qi| self.inner.condition_number(qi)).collect())?;
        Ok(convert::vec1(py, out))
    }

    /// (N, 3) points (with (N, 4) quaternions or (N, 9) rotations: a pose path) -> (N, p) joint
    /// angles along the path.
    #[pyo3(signature = (points, seed = None, numerical = false, allow_singular = false, tol = 1e-9, max_iterations = 100, quaternions = None, rotations = None))]
    #[allow(clippy::too_many_arguments)]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        points: PyReadonlyArray2<'py, f64>,
        seed: Option<Vec<f64>>,
        numerical: bool,
        allow_singular: bool,
        tol: f64,
        max_iterations: usize,
        quaternions: Option<PyReadonlyArray2<'py, f64>>,
        rotations: Option<PyReadonlyArray2<'py, f64>>,
    ) -> Result<Bound<'py, PyArray2<f64>>> {
        let pts = convert::points(&points)?;
        let given = convert::orientations(quaternions.as_ref(), rotations.as_ref())?;
        let opts = IkOptions {
            method: if numerical { IkMethod::Numerical } else { IkMethod::Auto },
            tol_mm: tol,
            tol_rad: tol,
            allow_singular,
            max_iterations,
        };
        let q = run(py, || match given {
            None => self.inner.ik_path(&pts, seed.as_deref(), &opts),
            Some(o) => {
                let q = match o {
                    convert::Orientations::Quaternions(q) => q,
                    convert::Orientations::Matrices(m) => quaternions_from_matrices(&m)?,
                };
                let m: Vec<Matrix3<f64>> = check_quaternions(&q)?.iter().map(|u| *u.to_rotation_matrix().matrix()).collect();
                self.inner.ik_poses(&pts, &m, seed.as_deref(), &opts)
            }
        })?;
        to2(py, q, self.inner.dof())
    }

    /// (N, p) angles, (N, 3) tool velocities (mm/s) -> (N, p) joint velocities `J^+ v`.
    #[pyo3(signature = (q, v, allow_singular = false))]
    fn joint_velocities<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray2<'py, f64>,
        v: PyReadonlyArray2<'py, f64>,
        allow_singular: bool,
    ) -> Result<Bound<'py, PyArray2<f64>>> {
        let q = self.states("q", &q)?;
        let v: Vec<Point> = convert::points(&v)?;
        let out = run(py, || self.inner.joint_velocities(&q, &v, allow_singular))?;
        to2(py, out, self.inner.dof())
    }

    /// (N, p), (N, p) -> (N, 6) tool twists `J qd` (mm/s, rad/s).
    fn tool_velocity<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray2<'py, f64>,
        qd: PyReadonlyArray2<'py, f64>,
    ) -> Result<Bound<'py, PyArray2<f64>>> {
        let q = self.states("q", &q)?;
        let qd = self.states("qd", &qd)?;
        let out = run(py, || self.inner.tool_velocities(&q, &qd))?;
        to2(py, out.into_iter().flatten().collect(), 6)
    }

    /// (N, p) x3 -> (N, 6) tool accelerations `J qdd + Jdot qd` (mm/s², rad/s²).
    fn tool_acceleration<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray2<'py, f64>,
        qd: PyReadonlyArray2<'py, f64>,
        qdd: PyReadonlyArray2<'py, f64>,
    ) -> Result<Bound<'py, PyArray2<f64>>> {
        let q = self.states("q", &q)?;
        let qd = self.states("qd", &qd)?;
        let qdd = self.states("qdd", &qdd)?;
        let out = run(py, || self.inner.tool_accelerations(&q, &qd, &qdd))?;
        to2(py, out.into_iter().flatten().collect(), 6)
    }
}

/// A URDF's chain before its limits (see `cobotraj.Robot.from_urdf`): `info` gives
/// `robot_name`, `base_link`, `tip_link`, `joint_names`, `range_lo`, `range_hi` (rad),
/// `continuous`, `v_max` (rad/s, None where the URDF has none); `robot` builds the robot.
#[pyclass(frozen, module = "cobotraj._core", name = "UrdfChainCore")]
pub struct UrdfChainCore {
    inner: UrdfChain,
}

#[pymethods]
impl UrdfChainCore {
    fn info<'py>(&self, py: Python<'py>) -> Result<Bound<'py, pyo3::types::PyDict>> {
        let c = &self.inner;
        let d = pyo3::types::PyDict::new(py);
        d.set_item("robot_name", &c.robot_name)?;
        d.set_item("base_link", &c.base_link)?;
        d.set_item("tip_link", &c.tip_link)?;
        d.set_item("joint_names", &c.joint_names)?;
        d.set_item("range_lo", &c.range_lo)?;
        d.set_item("range_hi", &c.range_hi)?;
        d.set_item("continuous", &c.continuous)?;
        d.set_item("v_max", &c.v_max)?;
        Ok(d)
    }

    /// The robot with these limits (one value per joint, chain order) and the tool's pose in
    /// the tip link's frame.
    #[pyo3(signature = (range_lo, range_hi, v_max, a_max, j_max, tool))]
    fn robot(
        &self,
        py: Python<'_>,
        range_lo: Vec<f64>,
        range_hi: Vec<f64>,
        v_max: Vec<f64>,
        a_max: Vec<f64>,
        j_max: Option<Vec<f64>>,
        tool: PyReadonlyArray2<'_, f64>,
    ) -> Result<RobotCore> {
        let tool = matrix4(&tool, "tool")?;
        let inner = run(py, move || {
            let limits = JointLimits { range_lo, range_hi, v_max, a_max, j_max };
            self.inner.robot(limits, isometry_from_matrix(&tool).map_err(|e| PlanError::invalid(format!("tool: {e}")))?)
        })?;
        Ok(RobotCore { inner })
    }
}
