//! Stage 3: kinematics (paper §4, Tab. 3). Any serial chain of revolute joints from a D-H
//! table, and the paper's 4-DOF arm in closed form.
//!
//! ```text
//!  base ─► link 0 ─► link 1 ─► ... ─► link p-1 ─► tool        (p ≤ MAX_DOF = 8 joints)
//!          (d, a, alpha, offset) per row, standard or modified (Craig) D-H
//! ```
//! - Forward kinematics ([`Robot::fk_position`], [`Robot::fk_pose`], batched
//!   [`Robot::fk_positions`], [`Robot::fk_poses`]), the geometric Jacobian (rows: linear
//!   velocity mm/rad, then angular velocity rad/rad, both in the base's world frame) and
//!   `Jdot·qdot`, so that the tool's acceleration is `a = J qdd + Jdot qd`.
//! - Inverse kinematics of a path ([`Robot::ik_path`]): the closed form of the paper's arm
//!   ([`PaperArm`], pen pitch fixed) when the robot is that arm, else damped least squares
//!   (module `ik`), each point seeded with the previous point's solution so that the path stays
//!   on one branch. A point out of reach is [`PlanError::UnreachablePoint`], one reachable only
//!   outside the joint ranges [`PlanError::JointRange`], one near a singularity (condition number
//!   of the position Jacobian above [`SINGULAR_COND`]) [`PlanError::Singularity`]; all name the
//!   point's index.
//! - Joint velocities from tool velocities, `qd = J^+ v` on the position rows (for the paper
//!   arm on the pitch-constrained Jacobian, so that the pen stays down), and tool velocities and
//!   accelerations from joint states.
//!
//! Batched joint data are flat row-major slices of `N * p` values (numpy's `(N, p)` layout);
//! joints and points are numbered from 0 in every message.

mod chain;
mod ik;
mod paper_arm;
#[cfg(test)]
mod tests;

pub use paper_arm::{PaperArm, PAPER_A2_MM, PAPER_A3_MM, PAPER_A4_MM, PAPER_D1_MM, PAPER_PEN_MM};

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{
    Isometry3, Matrix4, Matrix6xX, Rotation3, SMatrix, SVector, Translation3, UnitQuaternion,
    Vector3,
};

use crate::error::{PlanError, Result};
use crate::path::Point;
use crate::tolerances::{IK_TOL_MM, IK_TOL_RAD, PINV_RCOND, REACH_SLACK, ROTATION_TOL, SINGULAR_COND};
use crate::validate::{check_dh_table, check_joint_envelope, check_joint_limits, check_non_negative, check_positive, check_transform};
use chain::{Chain, ChainState, Frame, LinkConst};
use ik::{Dls, Target};
use paper_arm::Solution;

/// Most joints a chain may have: the hot loops keep their Jacobians in `6 × MAX_DOF` stack
/// matrices.
pub const MAX_DOF: usize = 8;

/// Default iteration cap of the numerical IK. From a neighbouring point's solution it
/// converges in 3-6 iterations; the cap only ends hopeless solves.
pub const IK_MAX_ITERATIONS: usize = 100;

/// Which D-H convention a table is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Convention {
    /// Standard (distal) D-H: `A_i = RotZ(theta_i) TransZ(d_i) TransX(a_i) RotX(alpha_i)`.
    #[default]
    Standard,
    /// Modified (proximal, Craig) D-H: `A_i = RotX(alpha_(i-1)) TransX(a_(i-1)) RotZ(theta_i)
    /// TransZ(d_i)`; row i holds `a_(i-1)`, `alpha_(i-1)`, `d_i` and joint i's offset.
    Modified,
}

/// One row of a D-H table (revolute joint): `theta = q + offset_rad`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhLink {
    pub d_mm: f64,
    pub a_mm: f64,
    pub alpha_rad: f64,
    pub offset_rad: f64,
}

impl DhLink {
    pub fn new(d_mm: f64, a_mm: f64, alpha_rad: f64, offset_rad: f64) -> Self {
        DhLink {
            d_mm,
            a_mm,
            alpha_rad,
            offset_rad,
        }
    }
}

/// Per-joint limits: range (rad), velocity (rad/s), acceleration (rad/s²) and optional jerk
/// (rad/s³; `None` = no jerk limit). Plain fields; [`JointLimits::validate`] checks them.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimits {
    pub range_lo: Vec<f64>,
    pub range_hi: Vec<f64>,
    pub v_max: Vec<f64>,
    pub a_max: Vec<f64>,
    pub j_max: Option<Vec<f64>>,
}

impl JointLimits {
    /// Check the limits of a `dof`-joint chain ([`check_joint_limits`]).
    pub fn validate(&self, dof: usize) -> Result<()> {
        check_joint_limits(self, dof)
    }
}

/// How [`Robot::ik_path`] solves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum IkMethod {
    /// Closed form when the robot has one (the paper's arm), damped least squares otherwise.
    #[default]
    Auto,
    /// Damped least squares always (position only: on the paper arm the pitch is then free).
    Numerical,
}

/// Options of the inverse kinematics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    pub method: IkMethod,
    /// Position tolerance (mm).
    pub tol_mm: f64,
    /// Orientation tolerance (rad), full-pose tasks only.
    pub tol_rad: f64,
    /// Iteration cap of the numerical IK.
    pub max_iterations: usize,
    /// Accept points whose position Jacobian's condition number exceeds [`SINGULAR_COND`].
    pub allow_singular: bool,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            method: IkMethod::Auto,
            tol_mm: IK_TOL_MM,
            tol_rad: IK_TOL_RAD,
            max_iterations: IK_MAX_ITERATIONS,
            allow_singular: false,
        }
    }
}

impl IkOptions {
    pub fn validate(&self) -> Result<()> {
        check_positive("tol_mm", self.tol_mm)?;
        check_positive("tol_rad", self.tol_rad)?;
        if self.max_iterations == 0 {
            return Err(PlanError::invalid("max_iterations must be at least 1"));
        }
        Ok(())
    }
}

/// One numerical IK solve, whether or not it converged.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// Joint angles (rad), inside the ranges.
    pub q: Vec<f64>,
    /// Both residuals within tolerance.
    pub converged: bool,
    pub iterations: usize,
    /// Distance of the tool from the target (mm).
    pub residual_mm: f64,
    /// Angle between the tool's and the target's orientation (rad); 0 for a position task.
    pub residual_rad: f64,
    /// Condition number of the position Jacobian at `q`.
    pub condition: f64,
}

/// A serial chain of revolute joints with its limits; the paper's arm also carries its closed
/// form. Build with [`Robot::from_dh`] or [`Robot::paper_arm`]; immutable afterwards.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    links: Vec<DhLink>,
    base: Isometry3<f64>,
    tool: Isometry3<f64>,
    limits: JointLimits,
    closed_form: Option<PaperArm>,
    chain: Chain,
    l_char: f64,
}

impl Robot {
    /// A chain from its D-H table (one [`DhLink`] per joint, 1 to [`MAX_DOF`] joints), the pose
    /// of its base in the world and of its tool in the last link's frame, and its joint limits.
    pub fn from_dh(
        links: &[DhLink],
        convention: Convention,
        limits: JointLimits,
        base: Isometry3<f64>,
        tool: Isometry3<f64>,
    ) -> Result<Robot> {
        check_dh_table(links, MAX_DOF)?;
        check_transform("base", &base)?;
        check_transform("tool", &tool)?;
        limits.validate(links.len())?;
        check_joint_envelope(&limits)?;
        let l_char = links
            .iter()
            .map(|l| l.a_mm.abs() + l.d_mm.abs())
            .sum::<f64>()
            + tool.translation.vector.norm();
        Ok(Robot {
            links: links.to_vec(),
            base,
            tool,
            limits,
            closed_form: None,
            chain: Chain {
                convention,
                links: links.iter().map(LinkConst::new).collect(),
                base: Frame::from_isometry(&base),
                tool: Frame::from_isometry(&tool),
            },
            l_char: l_char.max(1.0),
        })
    }

    /// The paper's arm (Tab. 3) with a pen of `tool_length_mm` along frame 4's x axis, pen
    /// straight down (`q2 + q3 + q4 = 0`), and the joint limits of Tab. 5.
    pub fn paper_arm(tool_length_mm: f64) -> Result<Robot> {
        Robot::paper_arm_with_pitch(tool_length_mm, 0.0)
    }

    /// [`Robot::paper_arm`] with the tool pitch `q2 + q3 + q4 = pitch_rad` held instead of 0.
    pub fn paper_arm_with_pitch(tool_length_mm: f64, pitch_rad: f64) -> Result<Robot> {
        check_non_negative("tool_length_mm", tool_length_mm)?;
        if !pitch_rad.is_finite() {
            return Err(PlanError::invalid(format!(
                "pitch_rad must be finite, got {pitch_rad}"
            )));
        }
        // Tab. 3 (standard D-H): the theta column's offsets are 0, +pi/2, -pi/2, -pi/2.
        let links = [
            DhLink::new(PAPER_D1_MM, 0.0, FRAC_PI_2, 0.0),
            DhLink::new(0.0, PAPER_A2_MM, 0.0, FRAC_PI_2),
            DhLink::new(0.0, PAPER_A3_MM, 0.0, -FRAC_PI_2),
            DhLink::new(0.0, PAPER_A4_MM, 0.0, -FRAC_PI_2),
        ];
        // Tab. 5.
        let limits = JointLimits {
            range_lo: vec![-0.75 * PI, -0.75 * PI, -0.25 * PI, -0.25 * PI],
            range_hi: vec![0.75 * PI, 0.75 * PI, 1.25 * PI, 1.25 * PI],
            v_max: vec![2.0, 2.5, 3.0, 3.0],
            a_max: vec![1.0, 1.2, 1.5, 1.8],
            j_max: None,
        };
        let tool = Isometry3::translation(tool_length_mm, 0.0, 0.0);
        let mut robot = Robot::from_dh(
            &links,
            Convention::Standard,
            limits,
            Isometry3::identity(),
            tool,
        )?;
        robot.closed_form = Some(PaperArm::new(tool_length_mm, pitch_rad));
        Ok(robot)
    }

    /// Number of joints `p`.
    pub fn dof(&self) -> usize {
        self.links.len()
    }

    pub fn links(&self) -> &[DhLink] {
        &self.links
    }

    pub fn convention(&self) -> Convention {
        self.chain.convention
    }

    /// Pose of the chain's base in the world.
    pub fn base(&self) -> &Isometry3<f64> {
        &self.base
    }

    /// Pose of the tool in the last link's frame.
    pub fn tool(&self) -> &Isometry3<f64> {
        &self.tool
    }

    pub fn limits(&self) -> &JointLimits {
        &self.limits
    }

    /// The closed-form solver, for the paper's arm.
    pub fn closed_form(&self) -> Option<&PaperArm> {
        self.closed_form.as_ref()
    }

    /// Scale of the chain (mm): the sum of its `|a|`, `|d|` and the tool offset, at least 1.
    /// Converts orientation errors to mm in full-pose IK and scales the DLS damping.
    pub fn characteristic_length_mm(&self) -> f64 {
        self.l_char
    }

    /// Tool position (mm) at joint angles `q` (rad).
    pub fn fk_position(&self, q: &[f64]) -> Result<Point> {
        self.check_config("q", q)?;
        Ok(self.chain.forward(q).tool.p.into())
    }

    /// Tool pose (homogeneous 4×4) at `q`.
    pub fn fk_pose(&self, q: &[f64]) -> Result<Matrix4<f64>> {
        self.check_config("q", q)?;
        Ok(self.chain.forward(q).tool.to_matrix4())
    }

    /// Tool positions of `N` configurations, `q` flat row-major `N × p`.
    pub fn fk_positions(&self, q: &[f64]) -> Result<Vec<Point>> {
        self.check_states("q", q)?;
        Ok(q.chunks_exact(self.dof())
            .map(|qi| self.chain.forward(qi).tool.p.into())
            .collect())
    }

    /// Tool poses of `N` configurations, `q` flat row-major `N × p`.
    pub fn fk_poses(&self, q: &[f64]) -> Result<Vec<Matrix4<f64>>> {
        self.check_states("q", q)?;
        Ok(q.chunks_exact(self.dof())
            .map(|qi| self.chain.forward(qi).tool.to_matrix4())
            .collect())
    }

    /// Geometric Jacobian at `q` (6 × p): rows 0-2 the tool point's linear velocity (mm/rad),
    /// rows 3-5 the angular velocity (rad/rad), in the world frame.
    pub fn jacobian(&self, q: &[f64]) -> Result<Matrix6xX<f64>> {
        self.check_config("q", q)?;
        let j = self.chain.forward(q).jacobian();
        Ok(j.columns(0, self.dof()).into_owned())
    }

    /// `Jdot · qd` at `(q, qd)` (mm/s², rad/s²), so that the tool's acceleration is
    /// `J qdd + Jdot qd`.
    pub fn jdot_qdot(&self, q: &[f64], qd: &[f64]) -> Result<[f64; 6]> {
        self.check_config("q", q)?;
        self.check_config("qd", qd)?;
        Ok(self.chain.forward(q).jdot_qdot(qd).into())
    }

    /// Condition number of the position Jacobian at `q` (for the paper arm: with the pitch held,
    /// the Jacobian [`Robot::joint_velocities`] inverts); `inf` at a singularity.
    pub fn condition_number(&self, q: &[f64]) -> Result<f64> {
        self.check_config("q", q)?;
        Ok(self.task_pinv(&self.chain.forward(q), &Vector3::zeros()).1)
    }

    /// Joint angles (flat row-major `N × p`, rad) reaching `points` (mm) in order, each seeded
    /// with the previous point's solution; the first with `seed` (default: all zeros, the paper's
    /// initial pose, clamped into the ranges). Errors name the point's index.
    pub fn ik_path(
        &self,
        points: &[Point],
        seed: Option<&[f64]>,
        opts: &IkOptions,
    ) -> Result<Vec<f64>> {
        opts.validate()?;
        check_points(points)?;
        let n = self.dof();
        let solver = PointSolver::new(self, opts);
        let mut prev = self.first_seed(seed)?;
        let mut out = Vec::with_capacity(points.len() * n);
        for (i, p) in points.iter().enumerate() {
            prev = solver.solve(i, p, &prev)?;
            out.extend_from_slice(&prev[..n]);
        }
        Ok(out)
    }

    /// [`Robot::ik_path`] that goes on after a failure: the error of every point that fails,
    /// each point seeded with the last solved one. Points for which `skip(i)` holds are left
    /// out (their index is kept in the errors of the others).
    pub fn ik_failures(
        &self,
        points: &[Point],
        opts: &IkOptions,
        skip: impl Fn(usize) -> bool,
    ) -> Result<Vec<PlanError>> {
        opts.validate()?;
        let solver = PointSolver::new(self, opts);
        let mut prev = self.first_seed(None)?;
        let mut failures = Vec::new();
        for (i, p) in points.iter().enumerate() {
            if skip(i) {
                continue;
            }
            check_points(std::slice::from_ref(p)).map_err(|e| PlanError::invalid_at(i, e.message()))?;
            match solver.solve(i, p, &prev) {
                Ok(q) => prev = q,
                Err(e) => failures.push(e),
            }
        }
        Ok(failures)
    }

    /// The cheap test of reach, no IK: `Some(error)` if `p` (point `i`, mm) is certainly out of
    /// reach. For the paper's arm solved in closed form (`IkMethod::Auto`) it is exact (the
    /// wrist outside the 2R annulus for both arm postures); for any other chain a bound: farther
    /// from the base than the sum of the link translations `sqrt(a² + d²)` and the tool offset.
    pub fn reach_error(&self, i: usize, p: &Point, opts: &IkOptions) -> Option<PlanError> {
        if let (Some(arm), IkMethod::Auto) = (&self.closed_form, opts.method) {
            return arm.out_of_reach(p).map(|wrist_mm| out_of_reach_error(i, p, wrist_mm));
        }
        let reach = self.links.iter().map(|l| l.a_mm.hypot(l.d_mm)).sum::<f64>() + self.tool.translation.vector.norm();
        let dist = (Vector3::from(*p) - self.base.translation.vector).norm();
        (dist > reach * (1.0 + REACH_SLACK)).then(|| PlanError::UnreachablePoint {
            message: format!(
                "point {i} {} is out of reach: it is {dist:.3} mm from the base, the chain reaches \
                 at most {reach:.3} mm",
                fmt_point(p)
            ),
            index: i,
        })
    }

    /// The seed of a path's first point: `seed` (default zeros) clamped into the ranges.
    fn first_seed(&self, seed: Option<&[f64]>) -> Result<[f64; MAX_DOF]> {
        let mut prev = [0.0; MAX_DOF];
        if let Some(s) = seed {
            self.check_config("seed", s)?;
            prev[..self.dof()].copy_from_slice(s);
        }
        let (lo, hi) = (&self.limits.range_lo, &self.limits.range_hi);
        for ((v, &l), &h) in prev.iter_mut().zip(lo).zip(hi) {
            *v = v.clamp(l, h);
        }
        Ok(prev)
    }

    /// Numerical IK (damped least squares, ranges respected) of one tool position from `seed`.
    /// Not converging is not an error: see [`IkSolution::converged`].
    pub fn ik_position(
        &self,
        target: &Point,
        seed: &[f64],
        opts: &IkOptions,
    ) -> Result<IkSolution> {
        opts.validate()?;
        check_points(std::slice::from_ref(target))?;
        self.ik_numerical(&Target::Position(Vector3::from(*target)), seed, opts)
    }

    /// Numerical IK of one full tool pose (position and orientation) from `seed`. On a chain
    /// with fewer than 6 joints only poses the chain can take are reachable.
    pub fn ik_pose(
        &self,
        target: &Isometry3<f64>,
        seed: &[f64],
        opts: &IkOptions,
    ) -> Result<IkSolution> {
        opts.validate()?;
        let finite = target
            .translation
            .vector
            .iter()
            .chain(target.rotation.coords.iter())
            .all(|v| v.is_finite());
        if !finite {
            return Err(PlanError::invalid("the target pose has a non-finite entry"));
        }
        self.ik_numerical(&Target::Pose(Frame::from_isometry(target)), seed, opts)
    }

    /// Joint velocities (flat `N × p`, rad/s) giving the tool velocities `v_tool` (mm/s) at the
    /// configurations `q` (flat `N × p`): `qd = J^+ v`, the minimal-norm solution on the position
    /// rows; for the paper arm on the Jacobian with the pitch held (`qd2 + qd3 + qd4 = 0`).
    /// A configuration with condition number above [`SINGULAR_COND`] is a
    /// [`PlanError::Singularity`] unless `allow_singular`.
    pub fn joint_velocities(
        &self,
        q: &[f64],
        v_tool: &[Point],
        allow_singular: bool,
    ) -> Result<Vec<f64>> {
        let n_states = self.check_states("q", q)?;
        if v_tool.len() != n_states {
            return Err(PlanError::invalid(format!(
                "v_tool has {} rows, q has {n_states}",
                v_tool.len()
            )));
        }
        check_finite_rows("v_tool", v_tool)?;
        let n = self.dof();
        let mut out = Vec::with_capacity(q.len());
        for (i, (qi, v)) in q.chunks_exact(n).zip(v_tool).enumerate() {
            let (qd, cond) = self.task_pinv(&self.chain.forward(qi), &Vector3::from(*v));
            if cond > SINGULAR_COND && !allow_singular {
                return Err(PlanError::Singularity {
                    message: format!(
                        "state {i}: the position Jacobian's condition number {cond:.3e} exceeds \
                         {SINGULAR_COND:.0e}; joint velocities would be huge"
                    ),
                    index: i,
                    condition: cond,
                });
            }
            out.extend_from_slice(&qd[..n]);
        }
        Ok(out)
    }

    /// Tool twists `J qd` (`[vx, vy, vz]` mm/s, `[wx, wy, wz]` rad/s) of `N` joint states
    /// (`q`, `qd` flat `N × p`).
    pub fn tool_velocities(&self, q: &[f64], qd: &[f64]) -> Result<Vec<[f64; 6]>> {
        let n_states = self.check_states("q", q)?;
        self.check_same_states("qd", qd, n_states)?;
        let n = self.dof();
        Ok(q.chunks_exact(n)
            .zip(qd.chunks_exact(n))
            .map(|(qi, qdi)| self.chain.forward(qi).twist(qdi).into())
            .collect())
    }

    /// Tool accelerations `J qdd + Jdot qd` (mm/s², rad/s²) of `N` joint states (flat `N × p`).
    pub fn tool_accelerations(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<Vec<[f64; 6]>> {
        let n_states = self.check_states("q", q)?;
        self.check_same_states("qd", qd, n_states)?;
        self.check_same_states("qdd", qdd, n_states)?;
        let n = self.dof();
        Ok(q.chunks_exact(n)
            .zip(qd.chunks_exact(n))
            .zip(qdd.chunks_exact(n))
            .map(|((qi, qdi), qddi)| {
                let st = self.chain.forward(qi);
                (st.twist(qddi) + st.jdot_qdot(qdi)).into()
            })
            .collect())
    }

    /// The tool point's linear velocity `J qd` (mm/s) and acceleration `J qdd + Jdot qd`
    /// (mm/s²) of `N` joint states (`q`, `qd`, `qdd` flat `N × p`) into `vel[..N]`, `acc[..N]`:
    /// the linear rows of [`Self::tool_velocities`] and [`Self::tool_accelerations`] in one
    /// forward pass per state, for the certification's hot loop. For the paper's arm it is the
    /// closed form in cylindrical coordinates (no chain product; equal to the chain's to
    /// rounding).
    ///
    /// Not validating: the values are not checked finite (a non-finite input gives non-finite
    /// output). Panics if the slice lengths disagree (`q`, `qd`, `qdd` must have `N p` values
    /// with `N = vel.len() = acc.len()`).
    pub fn tool_motion_into(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        vel: &mut [[f64; 3]],
        acc: &mut [[f64; 3]],
    ) {
        let n = self.dof();
        let m = vel.len();
        assert!(
            acc.len() == m && q.len() == m * n && qd.len() == m * n && qdd.len() == m * n,
            "tool_motion_into: {m} states need q, qd, qdd of {} values and acc of {m} rows, got {}, {}, {}, {}",
            m * n,
            q.len(),
            qd.len(),
            qdd.len(),
            acc.len()
        );
        let states = q.chunks_exact(n).zip(qd.chunks_exact(n)).zip(qdd.chunks_exact(n));
        match &self.closed_form {
            Some(arm) => {
                for ((((qi, qdi), qddi), v), a) in states.zip(vel.iter_mut()).zip(acc.iter_mut()) {
                    (*v, *a) = arm.tool_motion(qi, qdi, qddi);
                }
            }
            None => {
                for ((((qi, qdi), qddi), v), a) in states.zip(vel.iter_mut()).zip(acc.iter_mut()) {
                    let (lv, la) = self.chain.forward(qi).linear_motion(qdi, qddi);
                    *v = lv.into();
                    *a = la.into();
                }
            }
        }
    }

    /// [`Self::tool_motion_into`] by the generic chain even for the paper's arm (the oracle
    /// of the closed form in the tests).
    #[cfg(test)]
    pub(crate) fn tool_motion_chain(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> ([f64; 3], [f64; 3]) {
        let (v, a) = self.chain.forward(q).linear_motion(qd, qdd);
        (v.into(), a.into())
    }

    fn ik_numerical(&self, target: &Target, seed: &[f64], opts: &IkOptions) -> Result<IkSolution> {
        self.check_config("seed", seed)?;
        let n = self.dof();
        let sol = Dls::new(self, opts, true).solve(target, seed);
        Ok(IkSolution {
            q: sol.q[..n].to_vec(),
            converged: sol.converged,
            iterations: sol.iterations,
            residual_mm: sol.residual_mm,
            residual_rad: sol.residual_rad,
            condition: position_condition(&self.chain.forward(&sol.q[..n])),
        })
    }

    /// The constrained solve of point `i` failed: solve again ignoring the ranges. A solution
    /// inside the ranges after all is returned; one outside them is a `JointRange` error, no
    /// solution an `UnreachablePoint`.
    fn retry_without_ranges(
        &self,
        i: usize,
        p: &Point,
        target: &Target,
        seed: &[f64],
        opts: &IkOptions,
    ) -> Result<ik::Outcome> {
        let free = Dls::new(self, opts, false).solve(target, seed);
        if !free.converged {
            return Err(PlanError::UnreachablePoint {
                message: format!(
                    "point {i} {} is out of reach: the numerical IK (seeded from the previous point) \
                     stopped {:.3e} mm away after {} iterations",
                    fmt_point(p),
                    free.residual_mm,
                    free.iterations
                ),
                index: i,
            });
        }
        let lim = &self.limits;
        let worst = (0..self.dof())
            .map(|j| {
                (
                    j,
                    (lim.range_lo[j] - free.q[j]).max(free.q[j] - lim.range_hi[j]),
                )
            })
            .max_by(|a, b| a.1.total_cmp(&b.1));
        match worst {
            Some((j, excess)) if excess > 0.0 => Err(self.range_error(i, p, j, free.q[j])),
            _ => Ok(free),
        }
    }

    fn range_error(&self, i: usize, p: &Point, joint: usize, angle: f64) -> PlanError {
        PlanError::JointRange {
            message: format!(
                "point {i} {} is reachable only outside the joint ranges: joint {joint} would need \
                 {angle:.6} rad, its range is [{:.6}, {:.6}] rad",
                fmt_point(p),
                self.limits.range_lo[joint],
                self.limits.range_hi[joint]
            ),
            index: i,
            joint,
        }
    }

    /// `J_t^+ v` expanded to joint rates, and the condition number of `J_t`, the position task
    /// Jacobian: the 3 × p position rows, or for the paper arm the 3 × 3 matrix
    /// `[J_1, J_2 - J_4, J_3 - J_4]` of joint rates with `qd_4 = -qd_2 - qd_3` (pitch held).
    fn task_pinv(&self, st: &ChainState, v: &Vector3<f64>) -> ([f64; MAX_DOF], f64) {
        let mut jt = SMatrix::<f64, 3, MAX_DOF>::zeros();
        let cols = if self.closed_form.is_some() {
            let c = |i: usize| st.column(i).fixed_rows::<3>(0).into_owned();
            jt.set_column(0, &c(0));
            jt.set_column(1, &(c(1) - c(3)));
            jt.set_column(2, &(c(2) - c(3)));
            3
        } else {
            for i in 0..st.n {
                jt.set_column(i, &st.column(i).fixed_rows::<3>(0));
            }
            st.n
        };
        let (u, cond) = pinv_apply(&jt, cols, v);
        let mut qd = [0.0; MAX_DOF];
        if self.closed_form.is_some() {
            qd[..4].copy_from_slice(&[u[0], u[1], u[2], -u[1] - u[2]]);
        } else {
            qd.copy_from_slice(u.as_slice());
        }
        (qd, cond)
    }

    fn check_config(&self, name: &str, q: &[f64]) -> Result<()> {
        if q.len() != self.dof() {
            return Err(PlanError::invalid(format!(
                "{name} has {} values, the robot has {} joints",
                q.len(),
                self.dof()
            )));
        }
        match q.iter().position(|v| !v.is_finite()) {
            Some(j) => Err(PlanError::invalid(format!(
                "{name}[{j}] = {} is not finite",
                q[j]
            ))),
            None => Ok(()),
        }
    }

    /// Check a flat `N × p` array; returns `N`.
    fn check_states(&self, name: &str, q: &[f64]) -> Result<usize> {
        let n = self.dof();
        if q.len() % n != 0 {
            return Err(PlanError::invalid(format!(
                "{name} has {} values, not a multiple of the {n} joints",
                q.len()
            )));
        }
        match q.iter().position(|v| !v.is_finite()) {
            Some(k) => Err(PlanError::invalid_at(
                k / n,
                format!("{name}[{}][{}] = {} is not finite", k / n, k % n, q[k]),
            )),
            None => Ok(q.len() / n),
        }
    }

    fn check_same_states(&self, name: &str, x: &[f64], n_states: usize) -> Result<()> {
        if self.check_states(name, x)? != n_states {
            return Err(PlanError::invalid(format!(
                "{name} has {} rows, q has {n_states}",
                x.len() / self.dof()
            )));
        }
        Ok(())
    }
}

/// The IK of one path point from the previous point's solution: the paper arm's closed form
/// when it applies, else damped least squares (retried without the ranges to tell an
/// unreachable point from one outside them).
enum PointSolver<'a> {
    ClosedForm { robot: &'a Robot, arm: PaperArm, max_condition: f64 },
    Numerical { robot: &'a Robot, dls: Dls<'a>, opts: &'a IkOptions },
}

impl<'a> PointSolver<'a> {
    fn new(robot: &'a Robot, opts: &'a IkOptions) -> Self {
        match (robot.closed_form, opts.method) {
            (Some(arm), IkMethod::Auto) => {
                let max_condition = if opts.allow_singular { f64::INFINITY } else { SINGULAR_COND };
                PointSolver::ClosedForm { robot, arm, max_condition }
            }
            _ => PointSolver::Numerical { robot, dls: Dls::new(robot, opts, true), opts },
        }
    }

    /// Joint angles (the first `dof` entries) reaching point `i` at `p`; errors name `i`.
    fn solve(&self, i: usize, p: &Point, prev: &[f64; MAX_DOF]) -> Result<[f64; MAX_DOF]> {
        match self {
            PointSolver::ClosedForm { robot, arm, max_condition } => {
                let (lo, hi) = (&robot.limits.range_lo[..], &robot.limits.range_hi[..]);
                let prev4 = [prev[0], prev[1], prev[2], prev[3]];
                match arm.select(&arm.geometry(p), &prev4, lo, hi, *max_condition) {
                    Solution::Found { q } => {
                        let mut out = [0.0; MAX_DOF];
                        out[..4].copy_from_slice(&q);
                        Ok(out)
                    }
                    Solution::Singular { condition, .. } => Err(singularity_error(i, p, condition)),
                    Solution::OutOfRange { joint, angle } => Err(robot.range_error(i, p, joint, angle)),
                    Solution::OutOfReach { wrist_mm } => Err(out_of_reach_error(i, p, wrist_mm)),
                }
            }
            PointSolver::Numerical { robot, dls, opts } => {
                let n = robot.dof();
                let target = Target::Position(Vector3::from(*p));
                let mut sol = dls.solve(&target, &prev[..n]);
                if !sol.converged {
                    sol = robot.retry_without_ranges(i, p, &target, &prev[..n], opts)?;
                }
                let condition = position_condition(&robot.chain.forward(&sol.q[..n]));
                if condition > SINGULAR_COND && !opts.allow_singular {
                    return Err(singularity_error(i, p, condition));
                }
                Ok(sol.q)
            }
        }
    }
}

/// Point `i` out of the paper arm's reach with the pitch held: its wrist is `wrist_mm` from the
/// shoulder.
fn out_of_reach_error(i: usize, p: &Point, wrist_mm: f64) -> PlanError {
    let (rmin, rmax) = PaperArm::reach_mm();
    PlanError::UnreachablePoint {
        message: format!(
            "point {i} {} is out of reach: with the pitch held the wrist would be \
             {wrist_mm:.3} mm from the shoulder, outside [{rmin}, {rmax}] mm",
            fmt_point(p)
        ),
        index: i,
    }
}

/// Read a homogeneous 4×4 matrix as a rigid transform (for the binding's `tool=` / `base=`):
/// finite, last row `[0, 0, 0, 1]`, rotation orthonormal with determinant +1 within
/// [`ROTATION_TOL`].
pub fn isometry_from_matrix(m: &Matrix4<f64>) -> Result<Isometry3<f64>> {
    if m.iter().any(|v| !v.is_finite()) {
        return Err(PlanError::invalid("the transform has a non-finite entry"));
    }
    let last = [m[(3, 0)], m[(3, 1)], m[(3, 2)], m[(3, 3)]];
    if last != [0.0, 0.0, 0.0, 1.0] {
        return Err(PlanError::invalid(format!(
            "the transform's last row must be [0, 0, 0, 1], got {last:?}"
        )));
    }
    let r = m.fixed_view::<3, 3>(0, 0).into_owned();
    let ortho = (r.transpose() * r - nalgebra::Matrix3::identity())
        .abs()
        .max();
    let det = r.determinant();
    if ortho > ROTATION_TOL || (det - 1.0).abs() > ROTATION_TOL {
        return Err(PlanError::invalid(format!(
            "the transform's rotation is not a rotation: |R^T R - I| = {ortho:.3e}, det R = {det}"
        )));
    }
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    Ok(Isometry3::from_parts(
        Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
        rot,
    ))
}

/// Condition number of the 3 × p position rows of the Jacobian (top `min(3, p)` singular values).
fn position_condition(st: &ChainState) -> f64 {
    let mut jt = SMatrix::<f64, 3, MAX_DOF>::zeros();
    for i in 0..st.n {
        jt.set_column(i, &st.column(i).fixed_rows::<3>(0));
    }
    pinv_apply(&jt, st.n, &Vector3::zeros()).1
}

/// `J^+ v` for a 3 × `cols` matrix (columns beyond `cols` zero) via `J^T (J J^T)^+ v`, and the
/// condition number over its `min(3, cols)` singular values (`inf` when rank-deficient).
fn pinv_apply(
    j: &SMatrix<f64, 3, MAX_DOF>,
    cols: usize,
    v: &Vector3<f64>,
) -> (SVector<f64, MAX_DOF>, f64) {
    let eig = (j * j.transpose()).symmetric_eigen();
    let mut order = [0usize, 1, 2];
    order.sort_unstable_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let lam_max = eig.eigenvalues[order[0]].max(0.0);
    let lam_k = eig.eigenvalues[order[cols.min(3) - 1]].max(0.0);
    let cond = if lam_k > 0.0 {
        (lam_max / lam_k).sqrt()
    } else {
        f64::INFINITY
    };
    let cut = (PINV_RCOND * PINV_RCOND) * lam_max;
    let mut y = Vector3::zeros();
    for &k in &order {
        let lam = eig.eigenvalues[k];
        if lam > cut && lam > 0.0 {
            let u = eig.eigenvectors.column(k);
            y += u * (u.dot(v) / lam);
        }
    }
    (j.transpose() * y, cond)
}

fn check_points(points: &[Point]) -> Result<()> {
    check_finite_rows("point", points)
}

fn check_finite_rows(name: &str, rows: &[Point]) -> Result<()> {
    for (i, p) in rows.iter().enumerate() {
        if let Some(k) = p.iter().position(|v| !v.is_finite()) {
            return Err(PlanError::invalid_at(
                i,
                format!(
                    "{name} {i} has a non-finite coordinate {} = {}",
                    ["x", "y", "z"][k],
                    p[k]
                ),
            ));
        }
    }
    Ok(())
}

fn singularity_error(i: usize, p: &Point, condition: f64) -> PlanError {
    PlanError::Singularity {
        message: format!(
            "point {i} {} is at or near a singularity: the position Jacobian's condition number \
             {condition:.3e} exceeds {SINGULAR_COND:.0e}",
            fmt_point(p)
        ),
        index: i,
        condition,
    }
}

fn fmt_point(p: &Point) -> String {
    format!("({:.6}, {:.6}, {:.6}) mm", p[0], p[1], p[2])
}
