//! Inverse kinematics along a path: every point seeded with the previous point's solution, by
//! the paper arm's closed form ([`super::paper_arm`]), the UR family's ([`super::ur`]) or
//! damped least squares ([`super::dls`]), and every step checked to stay on one branch (a
//! large joint step is followed by halving the way); the cheap reach test of the request scan;
//! and the errors, each naming the point's index: out of reach, reachable only outside the
//! joint ranges, near a singularity, or reached only by a branch jump.

use nalgebra::{Isometry3, Matrix3, Rotation3, Vector3};

use super::chain::Frame;
use super::dls::{rotation_vector, Dls, Outcome, Target};
use super::forward::{check_finite_rows, pose_condition, position_condition};
use super::paper_arm::{PaperArm, Solution};
use super::ur::UrArm;
use super::{Robot, MAX_DOF};
use crate::checks::check_positive;
use crate::error::{PlanError, Result};
use crate::path::Point;
use crate::tolerances::{DEFAULT_ORIENTATION_TOLERANCE_RAD, IK_TOL_MM, IK_TOL_RAD, REACH_SLACK, SINGULAR_COND};

/// Default iteration cap of the numerical IK. From a neighbouring point's solution it
/// converges in 3-6 iterations; the cap only ends hopeless solves.
pub const IK_MAX_ITERATIONS: usize = 100;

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

impl Robot {

    /// Joint angles (flat row-major `N × p`, rad) reaching `points` (mm) in order, each seeded
    /// with the previous point's solution; the first with `seed` (default: all zeros, the paper's
    /// initial pose, clamped into the ranges). Every step is on one branch: a point whose
    /// solution the previous one's branch does not reach (followed by halving the way between
    /// them) is [`PlanError::BranchJump`] at its index. On a chain of 6 or more joints solved numerically
    /// the tool also keeps one orientation: that of point 0's solution, solved for its position
    /// from `seed` (see [`Robot::holds_orientation`]). Errors name the point's index.
    pub fn ik_path(
        &self,
        points: &[Point],
        seed: Option<&[f64]>,
        opts: &IkOptions,
    ) -> Result<Vec<f64>> {
        self.ik_along(points, None, seed, opts)
    }

    /// [`Robot::ik_path`] of a pose path: the tool at `points[i]` (mm) with the orientation
    /// `rotations[i]` (base frame), by the UR family's closed form on a chain built like a UR
    /// (the solution nearest the previous point's, polished), else damped least squares on the
    /// full 6-D error. The paper arm's closed form solves the position alone: its orientation
    /// follows from it, and a point asking for another one (beyond
    /// [`DEFAULT_ORIENTATION_TOLERANCE_RAD`]) is `InvalidInput` at its index. A point reached
    /// only off the previous point's branch is [`PlanError::BranchJump`].
    pub fn ik_poses(
        &self,
        points: &[Point],
        rotations: &[Matrix3<f64>],
        seed: Option<&[f64]>,
        opts: &IkOptions,
    ) -> Result<Vec<f64>> {
        check_rotations(points, rotations)?;
        self.ik_along(points, Some(rotations), seed, opts)
    }

    fn ik_along(
        &self,
        points: &[Point],
        rotations: Option<&[Matrix3<f64>]>,
        seed: Option<&[f64]>,
        opts: &IkOptions,
    ) -> Result<Vec<f64>> {
        opts.validate()?;
        check_points(points)?;
        let mut walk = Walk::new(self, rotations, seed, opts)?;
        let mut out = Vec::with_capacity(points.len() * self.dof());
        for (i, p) in points.iter().enumerate() {
            out.extend_from_slice(walk.step(i, p)?);
        }
        Ok(out)
    }

    /// Whether [`Robot::ik_path`] holds the tool's orientation along a position path: on a
    /// chain of 6 or more joints solved numerically, where a position alone would leave the
    /// orientation free to drift (a UR5e once turned its tool axis by 17° over a circle).
    pub fn holds_orientation(&self, opts: &IkOptions) -> bool {
        self.dof() >= 6 && !(self.closed_form.is_some() && opts.method == IkMethod::Auto)
    }

    /// The tool's orientation at `q`, if this robot holds it ([`Robot::holds_orientation`]).
    fn held_orientation(&self, opts: &IkOptions, q: &[f64]) -> Option<Matrix3<f64>> {
        self.holds_orientation(opts).then(|| self.chain.forward(q).tool.r)
    }

    /// [`Robot::ik_path`] that goes on after a failure: the error of every point that fails,
    /// each point seeded with the last solved one. Points for which `skip(i)` holds are left
    /// out (their index is kept in the errors of the others).
    pub fn ik_failures(
        &self,
        points: &[Point],
        seed: Option<&[f64]>,
        opts: &IkOptions,
        skip: impl Fn(usize) -> bool,
    ) -> Result<Vec<PlanError>> {
        self.ik_failures_along(points, None, seed, opts, skip)
    }

    /// [`Robot::ik_failures`] of a pose path: point `i` with the orientation `rotations[i]`
    /// (as [`Robot::ik_poses`] solves it).
    pub fn ik_pose_failures(
        &self,
        points: &[Point],
        rotations: &[Matrix3<f64>],
        seed: Option<&[f64]>,
        opts: &IkOptions,
        skip: impl Fn(usize) -> bool,
    ) -> Result<Vec<PlanError>> {
        check_rotations(points, rotations)?;
        self.ik_failures_along(points, Some(rotations), seed, opts, skip)
    }

    fn ik_failures_along(
        &self,
        points: &[Point],
        rotations: Option<&[Matrix3<f64>]>,
        seed: Option<&[f64]>,
        opts: &IkOptions,
        skip: impl Fn(usize) -> bool,
    ) -> Result<Vec<PlanError>> {
        opts.validate()?;
        let mut walk = Walk::new(self, rotations, seed, opts)?;
        let mut failures = Vec::new();
        for (i, p) in points.iter().enumerate() {
            if skip(i) {
                continue;
            }
            check_points(std::slice::from_ref(p)).map_err(|e| PlanError::invalid_at(i, e.message()))?;
            if let Err(e) = walk.step(i, p) {
                failures.push(e);
            }
        }
        Ok(failures)
    }

    /// The cheap test of reach, no IK: `Some(error)` if `p` (point `i`, mm) is certainly out of
    /// reach. For the paper's arm solved in closed form (`IkMethod::Auto`) it is exact (the
    /// wrist outside the 2R annulus for both arm postures); for any other chain a bound: farther
    /// from the chain's first frame than the sum of the link translations and the tool offset.
    pub fn reach_error(&self, i: usize, p: &Point, opts: &IkOptions) -> Option<PlanError> {
        if let (Some(arm), IkMethod::Auto) = (&self.closed_form, opts.method) {
            return arm.out_of_reach(p).map(|wrist_mm| out_of_reach_error(i, p, wrist_mm));
        }
        let reach = self.chain.max_reach();
        let dist = (Vector3::from(*p) - self.chain.base.p).norm();
        (dist > reach * (1.0 + REACH_SLACK)).then(|| PlanError::UnreachablePoint {
            message: format!(
                "point {i} {} is out of reach: it is {dist:.3} mm from the base, the chain reaches \
                 at most {reach:.3} mm",
                fmt_point(p)
            ),
            index: i,
        })
    }

    /// The paper arm's closed form solves a pose's position alone: point `i`'s orientation
    /// must then be the one the arm takes at `q` (within the default orientation tolerance).
    fn check_taken(&self, i: usize, q: &[f64], aim: &Matrix3<f64>) -> Result<()> {
        let off = rotation_vector(&(self.chain.forward(q).tool.r * aim.transpose())).norm();
        if off > DEFAULT_ORIENTATION_TOLERANCE_RAD {
            return Err(PlanError::invalid_at(
                i,
                format!("point {i}'s orientation is {off:.6} rad from the one the paper's arm takes there (more than {DEFAULT_ORIENTATION_TOLERANCE_RAD} rad): it holds its pitch and its position fixes its yaw"),
            ));
        }
        Ok(())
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
    ) -> Result<Outcome> {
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

}

/// Where an orientation target comes from, for the errors' notes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Aim {
    /// Point 0's, held along a position path.
    Held,
    /// The pose path's.
    Given,
}

/// Point `i`'s orientation target: the pose path's if there is one, else the held one (if any).
fn aim_at(rotations: Option<&[Matrix3<f64>]>, held: Option<&Matrix3<f64>>, i: usize) -> Option<(Matrix3<f64>, Aim)> {
    match rotations {
        Some(r) => Some((r[i], Aim::Given)),
        None => held.map(|r| (*r, Aim::Held)),
    }
}

fn check_rotations(points: &[Point], rotations: &[Matrix3<f64>]) -> Result<()> {
    if rotations.len() != points.len() {
        return Err(PlanError::invalid(format!("{} orientations for {} points", rotations.len(), points.len())));
    }
    Ok(())
}

/// A joint step between two neighbouring solutions up to this (rad) is taken as continuous;
/// a larger one is checked by halving the way between them.
const BRANCH_STEP_RAD: f64 = 0.1;
/// Halvings before a step that does not shrink is a jump: the piece left is 2^-24 of the way.
const BRANCH_DEPTH: usize = 24;
/// A joint this close to a range bound (rad) where a branch ends is the joint that ends it.
const BRANCH_AT_BOUND_RAD: f64 = 1e-4;

/// A point of the path with its orientation target, as the IK takes it.
#[derive(Debug, Clone, Copy)]
struct Waypoint {
    p: Point,
    aim: Option<(Matrix3<f64>, Aim)>,
}

impl Waypoint {
    /// Halfway to `b`: the position's midpoint, the orientations' slerp.
    fn halfway(&self, b: &Waypoint) -> Waypoint {
        let p = std::array::from_fn(|k| 0.5 * (self.p[k] + b.p[k]));
        let aim = match (self.aim, b.aim) {
            (Some((ra, _)), Some((rb, kind))) => {
                let (ra, rb) = (Rotation3::from_matrix_unchecked(ra), Rotation3::from_matrix_unchecked(rb));
                Some((*ra.slerp(&rb, 0.5).matrix(), kind))
            }
            (None, aim) => aim,
            (Some(_), None) => None,
        };
        Waypoint { p, aim }
    }
}

/// The IK along a path, point by point: the last solution (the next point's seed), the
/// orientation held on a position path once point 0 is solved, and the last waypoint, from
/// which the branch check starts.
struct Walk<'a> {
    robot: &'a Robot,
    solver: PointSolver<'a>,
    rotations: Option<&'a [Matrix3<f64>]>,
    opts: &'a IkOptions,
    prev: [f64; MAX_DOF],
    held: Option<Matrix3<f64>>,
    last: Option<Waypoint>,
}

impl<'a> Walk<'a> {
    fn new(robot: &'a Robot, rotations: Option<&'a [Matrix3<f64>]>, seed: Option<&[f64]>, opts: &'a IkOptions) -> Result<Self> {
        Ok(Walk { robot, solver: PointSolver::new(robot, opts), rotations, opts, prev: robot.first_seed(seed)?, held: None, last: None })
    }

    /// Point `i` at `p`: solved from the last solution and checked (the paper arm's
    /// orientation, the branch). A solution off the last one's branch still becomes the last
    /// (later points are judged from it) and its [`PlanError::BranchJump`] is returned; any
    /// other error leaves the walk where it was.
    fn step(&mut self, i: usize, p: &Point) -> Result<&[f64]> {
        let n = self.robot.dof();
        let here = Waypoint { p: *p, aim: aim_at(self.rotations, self.held.as_ref(), i) };
        let q = self.solver.solve(i, p, &self.prev, here.aim)?;
        if let (PointSolver::ClosedForm { .. }, Some((r, _))) = (&self.solver, here.aim) {
            self.robot.check_taken(i, &q[..n], &r)?;
        }
        let branch = match &self.last {
            Some(before) => self.solver.continuous(i, before, &self.prev, &here, &q, 0),
            None => Ok(()),
        };
        self.prev = q;
        if self.held.is_none() && self.rotations.is_none() {
            self.held = self.robot.held_orientation(self.opts, &q[..n]);
        }
        self.last = Some(here);
        branch.map(|()| &self.prev[..n])
    }
}

/// The IK of one path point from the previous point's solution: the paper arm's closed form
/// when it applies; else the UR family's closed form (the solution nearest the previous one,
/// polished) for a pose on a chain built like a UR, and damped least squares otherwise (retried
/// without the ranges to tell an unreachable point from one outside them).
enum PointSolver<'a> {
    ClosedForm { robot: &'a Robot, arm: PaperArm, max_condition: f64 },
    Numerical { robot: &'a Robot, dls: Dls<'a>, opts: &'a IkOptions, ur: Option<&'a UrArm> },
}

impl<'a> PointSolver<'a> {
    fn new(robot: &'a Robot, opts: &'a IkOptions) -> Self {
        match (robot.closed_form, opts.method) {
            (Some(arm), IkMethod::Auto) => {
                let max_condition = if opts.allow_singular { f64::INFINITY } else { SINGULAR_COND };
                PointSolver::ClosedForm { robot, arm, max_condition }
            }
            _ => {
                let ur = robot.ur.as_ref().filter(|_| opts.method == IkMethod::Auto);
                PointSolver::Numerical { robot, dls: Dls::new(robot, opts, true), opts, ur }
            }
        }
    }

    fn robot(&self) -> &Robot {
        match self {
            PointSolver::ClosedForm { robot, .. } | PointSolver::Numerical { robot, .. } => robot,
        }
    }

    /// Joint angles (the first `dof` entries) reaching point `i` at `p`, with the tool's
    /// orientation `aim` if given (numerical only); errors name `i`.
    fn solve(&self, i: usize, p: &Point, prev: &[f64; MAX_DOF], aim: Option<(Matrix3<f64>, Aim)>) -> Result<[f64; MAX_DOF]> {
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
                    Solution::Singular { condition, .. } => Err(singularity_error(i, p, "position", condition)),
                    Solution::OutOfRange { joint, angle } => Err(robot.range_error(i, p, joint, angle)),
                    Solution::OutOfReach { wrist_mm } => Err(out_of_reach_error(i, p, wrist_mm)),
                }
            }
            PointSolver::Numerical { robot, dls, opts, ur } => {
                let n = robot.dof();
                let target = match aim {
                    Some((r, _)) => Target::Pose(Frame { r, p: Vector3::from(*p) }),
                    None => Target::Position(Vector3::from(*p)),
                };
                let note = match aim.map(|a| a.1) {
                    Some(Aim::Held) => " (with the tool's orientation at point 0 held: q_start, the robot's joints at the start, chooses it)",
                    Some(Aim::Given) => " (with the orientation the pose asks for)",
                    None => "",
                };
                let held_note = |e: PlanError| match e {
                    PlanError::UnreachablePoint { message, index } => PlanError::UnreachablePoint { message: format!("{message}{note}"), index },
                    PlanError::JointRange { message, index, joint } => PlanError::JointRange { message: format!("{message}{note}"), index, joint },
                    e => e,
                };
                // The closed form picks the branch nearest the previous point; the polish
                // takes it from the closed form's rounding to the IK tolerance.
                let lim = &robot.limits;
                let closed = match (ur, &target) {
                    (Some(ur), Target::Pose(f)) => ur
                        .nearest(f, &prev[..n], &lim.range_lo, &lim.range_hi)
                        .map(|q| dls.solve(&target, &q))
                        .filter(|s| s.converged),
                    _ => None,
                };
                let sol = match closed {
                    Some(s) => s,
                    None => {
                        let s = dls.solve(&target, &prev[..n]);
                        if s.converged {
                            s
                        } else {
                            robot.retry_without_ranges(i, p, &target, &prev[..n], opts).map_err(held_note)?
                        }
                    }
                };
                let st = robot.chain.forward(&sol.q[..n]);
                // Point 0 too: its orientation is the one held from there on.
                let (condition, what) = match robot.holds_orientation(opts) {
                    true => (pose_condition(&st, robot.characteristic_length_mm()), "full (position and orientation)"),
                    false => (position_condition(&st), "position"),
                };
                if condition > SINGULAR_COND && !opts.allow_singular {
                    return Err(singularity_error(i, p, what, condition));
                }
                Ok(sol.q)
            }
        }
    }

    /// Whether the solution `qb` of point `i` at `b` is on the branch of `qa`, the previous
    /// point's at `a`: a joint step above [`BRANCH_STEP_RAD`] is halved (the waypoint halfway
    /// solved from `qa`, both halves checked) until every piece's step is small. A branch that
    /// ends on the way (out of the ranges, out of reach, at a singularity) leaves a piece
    /// whose step does not shrink, or a halfway point that fails: [`PlanError::BranchJump`],
    /// naming `i` and the joint that jumps.
    fn continuous(&self, i: usize, a: &Waypoint, qa: &[f64; MAX_DOF], b: &Waypoint, qb: &[f64; MAX_DOF], depth: usize) -> Result<()> {
        let n = self.robot().dof();
        let (joint, step) = (0..n).map(|j| (j, (qb[j] - qa[j]).abs())).fold((0, 0.0), |m, s| if s.1 > m.1 { s } else { m });
        if step <= BRANCH_STEP_RAD {
            return Ok(());
        }
        let jump = |why: &str| PlanError::BranchJump {
            message: format!(
                "point {i} {} cannot be reached on the IK branch of the point before it: joint {joint} jumps by {step:.6} rad {why}",
                fmt_point(&b.p)
            ),
            index: i,
            joint,
        };
        if depth == BRANCH_DEPTH {
            let lim = &self.robot().limits;
            let at_bound = (0..n)
                .flat_map(|j| [(j, lim.range_lo[j]), (j, lim.range_hi[j])])
                .map(|(j, bound)| (j, bound, (qa[j] - bound).abs()))
                .min_by(|x, y| x.2.total_cmp(&y.2))
                .filter(|x| x.2 < BRANCH_AT_BOUND_RAD);
            return Err(jump(&match at_bound {
                Some((j, bound, _)) => format!("however close to it the way is followed: the branch ends where joint {j} reaches its range bound, {bound:.6} rad"),
                None => "however close to it the way is followed (a singularity ends the branch)".into(),
            }));
        }
        let m = a.halfway(b);
        let qm = self.solve(i, &m.p, qa, m.aim).map_err(|e| {
            let what = e.message().split_once(" mm ").map_or(e.message(), |s| s.1);
            jump(&format!("(the branch ends on the way: the point {} {what})", fmt_point(&m.p)))
        })?;
        self.continuous(i, a, qa, &m, &qm, depth + 1)?;
        self.continuous(i, &m, &qm, b, qb, depth + 1)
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


fn check_points(points: &[Point]) -> Result<()> {
    check_finite_rows("point", points)
}

fn singularity_error(i: usize, p: &Point, what: &str, condition: f64) -> PlanError {
    PlanError::Singularity {
        message: format!(
            "point {i} {} is at or near a singularity: the {what} Jacobian's condition number \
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
