//! `plan()`: the orchestrator of the whole pipeline. Every stage lives in its own module; this
//! one only runs them in order and maps what they report back to the caller's points.
//!
//! ```text
//! points ─► validate ─► subdivide ─► smooth ─► kinematics ─► timing ─► bspline ─► certify ─┐
//!          (request    (planned     (within    (IK of every   (stage 4: Cartesian and        │
//!           scan)       polyline)    half the   planned point) joint look-ahead, Eq. 15)     │
//!                                    tolerance)                  ▲     repair: stretch time  │
//!                                                                └──── where a limit broke ◄──┘
//!        ─► global time scale s: stretch what is left, or compress to bind ─► Trajectory
//! ```
//! Outside it, a loop for the path tolerance: where the certified tool leaves it, the whole
//! route runs again with shorter pieces next to the input points there, which the smoothing
//! then also holds where they are (at most `MAX_TOLERANCE_ROUNDS` times; then `InvalidInput`
//! naming the points). The tolerance is certified against the unsmoothed planned polyline; if
//! a smoothed point is out of reach, the route takes the unsmoothed points.
//! The paper's stand-alone Cartesian stage ([`crate::lookahead`], [`crate::profile`],
//! [`crate::cartesian`]) is not on this route: the timing redoes its look-ahead with the caps
//! the quintic fit needs, on the same passes and the same Tab. 2 durations.

use crate::certify::{Certificate, LimitKind, Peak};
use crate::error::{PlanError, Result};
use crate::kinematics::{JointLimits, Robot};
use crate::orientation::{planned_orientations, Quat};
use nalgebra::{Matrix3, UnitQuaternion};
use crate::lookahead::CartesianLimits;
use crate::options::PlanOptions;
use crate::path::{Point, Polyline};
use crate::repair::{fit_with_local_repair, global_time_scale, Check};
use crate::smooth::smooth;
use crate::subdivide::PlannedPath;
use crate::timing::{Geometry, PathCurvature};
use crate::tolerances::{MAX_TOLERANCE_ROUNDS, PARALLEL_MIN_SPANS, SMOOTH_PIN_K, SMOOTH_SHARE, TIGHTEN_NEIGHBOURS, TIGHTEN_SHARE};
use crate::trajectory::{Trajectory, TrajectoryParts};
use crate::validate::{check_orientations_taken, validate, validate_orientations};

/// Plan a certified, jerk-continuous joint trajectory through `points` (mm) for `robot`.
///
/// Errors: invalid input or limits (`InvalidInput`), points out of reach (`UnreachablePoint`),
/// out of the joint ranges — also when the fitted spline leaves a range between two points —
/// (`JointRange`), near a singularity (`Singularity`); every index is an input point's.
pub fn plan(points: &[Point], robot: &Robot, opts: &PlanOptions) -> Result<Trajectory> {
    on_pool(|| {
        validate(points, robot, opts)?;
        plan_route(points, None, robot, opts)
    })
}

/// `f` on a thread of the current rayon pool (in place on one already, as in `plan_batch`).
/// The plan's parallel steps then fork from a worker, whose partner is still awake between
/// them; forked from another thread, each step was handed to the pool and waited for, and one
/// reference plan in four took the one-thread time (1.36 → 1.28 ms median, 2.1 → 1.33 ms at the
/// 90th percentile, two cores).
fn on_pool<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    rayon::scope(|_| f())
}

/// [`plan`] of a pose path: the tool at `points[i]` (mm) with the orientation `quaternions[i]`
/// (`[x, y, z, w]`, base frame), turning between them on the geodesic in proportion to the
/// distance ([`crate::orientation`]), certified within `opts.orientation_tolerance` (rad).
///
/// Errors as [`plan`]'s, and `InvalidInput` naming the point for a quaternion that is not
/// finite or not of unit norm, a repeated position with another orientation, point 0's
/// orientation away from `q_start`'s, and on the paper's arm any orientation other than the
/// one it takes there (its pitch held).
pub fn plan_poses(points: &[Point], quaternions: &[Quat], robot: &Robot, opts: &PlanOptions) -> Result<Trajectory> {
    on_pool(|| plan_poses_here(points, quaternions, robot, opts))
}

fn plan_poses_here(points: &[Point], quaternions: &[Quat], robot: &Robot, opts: &PlanOptions) -> Result<Trajectory> {
    validate(points, robot, opts)?;
    let rotations = validate_orientations(points, quaternions, robot, opts)?;
    if !robot.holds_orientation(&opts.ik) {
        // The paper's arm (or a chain of fewer than 6 joints): the position fixes the
        // orientation, so the poses must ask for that one, and the path is its positions.
        check_orientations_taken(points, &rotations, robot, opts)?;
        return plan_route(points, None, robot, opts);
    }
    plan_route(points, Some(&rotations), robot, opts)
}

fn plan_route(points: &[Point], rotations: Option<&[UnitQuaternion<f64>]>, robot: &Robot, opts: &PlanOptions) -> Result<Trajectory> {
    let cart = CartesianLimits::new(opts.v_max, opts.a_max)?;
    // The path tolerance is met by the pieces' sizes, not by slowing down (`subdivide`): where
    // the certificate finds the tool outside it, plan again with shorter pieces there.
    let mut tighten = vec![1.0f64; points.len()];
    for round in 0..=MAX_TOLERANCE_ROUNDS {
        let on_path = PlannedPath::new(points, opts, &tighten, rotations.is_none())?;
        let planned_rot = rotations.map(|r| planned_orientations(r, &on_path.input_to_planned, &on_path.path.lengths));
        // The fit follows the smoothed points if their IK succeeds; the corridor is the path.
        let smoothed = smoothed(&on_path, points, &tighten, opts)?;
        // The IK's targets, once for both tries below.
        let aims = planned_rot.as_deref().map(matrices);
        let aims = aims.as_deref();
        // The IK and the path spline's curvature (the timing's rule 1) need only the points:
        // on a long path, side by side.
        let solve = |pl: &PlannedPath| {
            let ik = || joint_path(points, rotations, pl, aims, robot, opts);
            let curvature = || PathCurvature::new(&pl.path);
            match pl.path.n_segments() >= PARALLEL_MIN_SPANS {
                true => rayon::join(ik, curvature),
                false => (ik(), curvature()),
            }
        };
        let (planned, q, curvature) = match smoothed.map(|sm| (solve(&sm), sm)) {
            Some(((Ok(q), c), sm)) => (sm, q, c?),
            _ => {
                let (q, c) = solve(&on_path);
                (on_path.clone(), q?, c?)
            }
        };
        // The orientations the tool keeps: the pose path's, or on a 6- or 7-joint arm the one
        // held from point 0. The paper arm's follows from its position: nothing to hold.
        let kept = match planned_rot {
            Some(r) => Some(r),
            None if robot.holds_orientation(&opts.ik) => {
                let r0 = robot.fk_orientation(&q[..robot.dof()])?;
                Some(vec![r0; on_path.path.n_points()])
            }
            None => None,
        };
        // The corridor is the planned path before smoothing, moved rather than copied (a
        // 10⁶-point path's copy is 24 MB at the fit's peak), and the rest of it dropped now
        // (its lengths, directions and maps: 48 MB more there).
        let slack = on_path.slack;
        let corridor = on_path.into_points();
        let mut limits = opts.limits(robot);
        if let Some(r) = kept {
            limits = limits.with_orientation(corridor.clone(), r, opts.orientation_tolerance);
        }
        let limits = limits.with_corridor(corridor, opts.tolerance, slack);
        let turning = with_turning(&q, robot, &limits.joint, opts)?;
        let (q_timed, joint_timed) = turning.as_ref().map_or((&q[..], &limits.joint), |(q, j)| (&q[..], j));
        let geom = Geometry::with_curvature(&planned.path, curvature, q_timed, &cart, joint_timed, opts.profile, opts.j_max)?;
        drop(turning);
        // A fit outside the tolerance will be planned again with shorter pieces: no repair.
        let last = round == MAX_TOLERANCE_ROUNDS;
        let fitted = fit_with_local_repair(&geom, &q, robot, &cart, &limits, opts.max_repair_rounds, last, |cert| {
            range_between_points(cert, &planned, &limits.joint)?;
            let outside = LimitKind::ALL.iter().any(|k| k.is_tolerance() && cert.max_ratio[*k as usize] > 1.0);
            Ok(if outside && !last { Check::Stop } else { Check::Repair })
        })?;
        let (spline, cert, scale) = global_time_scale(&fitted, robot)?;
        let outside: Vec<&Peak> = cert.violations.iter().filter(|pk| pk.kind.is_tolerance()).collect();
        if outside.is_empty() {
            let parts = TrajectoryParts {
                robot: robot.clone(),
                limits,
                spline,
                time_scale: scale,
                path: planned.path,
                input_to_planned: planned.input_to_planned,
                lookahead_speeds: fitted.timing.speeds,
                rounds: fitted.rounds,
                joint_bound_segments: fitted.timing.joint_bound_segments,
            };
            return Ok(Trajectory::certified(parts, cert));
        }
        if round == MAX_TOLERANCE_ROUNDS {
            let worst = outside.iter().max_by(|a, b| a.ratio.total_cmp(&b.ratio)).expect("not empty");
            let i = planned.input_at(worst.span);
            let (what, tol, off) = match worst.kind {
                LimitKind::PathDeviation => ("path tolerance", format!("{} mm", opts.tolerance), format!("passes {:.3e} mm from the path", worst.ratio * opts.tolerance)),
                _ => ("orientation tolerance", format!("{} rad", opts.orientation_tolerance), format!("turns {:.3e} rad from the path's orientation", worst.ratio * opts.orientation_tolerance)),
            };
            return Err(PlanError::invalid_at(
                i,
                format!(
                    "the {what} {tol} cannot be met between points {i} and {}: the tool {off} after {round} re-plans with shorter pieces",
                    planned.input_after_span(worst.span),
                ),
            ));
        }
        // Deviation ~ piece size: shrink the pieces at the input points around each span, and
        // at TIGHTEN_NEIGHBOURS more on each side: shorter pieces at two points alone make the
        // fit ring into the next segments, and on a dense arc the violation only moves on.
        let mut f = vec![1.0f64; points.len()];
        for pk in outside {
            let (a, b) = (planned.input_at(pk.span), planned.input_after_span(pk.span));
            for i in a.saturating_sub(TIGHTEN_NEIGHBOURS)..=(b + TIGHTEN_NEIGHBOURS).min(points.len() - 1) {
                f[i] = f[i].min(TIGHTEN_SHARE / pk.ratio);
            }
        }
        for (t, f) in tighten.iter_mut().zip(f) {
            *t *= f;
        }
    }
    unreachable!("the last tolerance round returns")
}

/// The planned points smoothed within `SMOOTH_SHARE` of the tolerance ([`crate::smooth`]),
/// the ends, the sharp corners (`K >= SMOOTH_PIN_K`) and the input points the tolerance loop
/// has tightened held where they are; `None` if nothing moved, or if two points came closer than
/// the merge distance (the maps to the input points would no longer hold).
fn smoothed(on_path: &PlannedPath, points: &[Point], tighten: &[f64], opts: &PlanOptions) -> Result<Option<PlannedPath>> {
    let path = &on_path.path;
    let n = path.n_points();
    let mut pinned: Vec<bool> = (0..n).map(|k| k == 0 || k == n - 1 || path.turn_at(k) >= SMOOTH_PIN_K).collect();
    for (i, &t) in tighten.iter().enumerate().take(points.len()) {
        if t < 1.0 {
            pinned[on_path.input_to_planned[i]] = true;
        }
    }
    // Less the slack, so that an absorbed point too is passed within SMOOTH_SHARE of the
    // tolerance (it is within the slack of the point it became).
    let z = smooth(&path.points, &pinned, SMOOTH_SHARE * opts.tolerance - on_path.slack);
    if z == path.points {
        return Ok(None);
    }
    let moved = Polyline::new(&z)?;
    if moved.n_points() != n {
        return Ok(None);
    }
    // The maps only: a clone of the whole would copy the planned polyline too (56 MB at 10⁶ points).
    Ok(Some(PlannedPath {
        path: moved,
        input_to_planned: on_path.input_to_planned.clone(),
        planned_to_input: on_path.planned_to_input.clone(),
        slack: on_path.slack,
    }))
}

/// Stage 3 on the planned points (row-major `n × p`), with the tool's orientation `aims[k]` at
/// planned point `k` on a pose path (`rotations` the input points'). A linear point that fails
/// is reported at the input point before it: the input points alone say which input point is
/// at fault, and if none is, the straight segment between two of them leaves the workspace.
fn joint_path(
    points: &[Point],
    rotations: Option<&[UnitQuaternion<f64>]>,
    planned: &PlannedPath,
    aims: Option<&[Matrix3<f64>]>,
    robot: &Robot,
    opts: &PlanOptions,
) -> Result<Vec<f64>> {
    let seed = opts.q_start.as_deref();
    let solve = |pts: &[Point], rot: Option<&[Matrix3<f64>]>| match rot {
        Some(m) => robot.ik_poses(pts, m, seed, &opts.ik),
        None => robot.ik_path(pts, seed, &opts.ik),
    };
    let e = match solve(&planned.path.points, aims) {
        Ok(q) => return Ok(q),
        Err(e) => e,
    };
    let k = e.index().unwrap_or(0);
    if planned.is_input_point(k) {
        return Err(planned.at_input(e));
    }
    solve(points, rotations.map(matrices).as_deref())?;
    if let PlanError::BranchJump { message, joint, .. } = e {
        let i = planned.input_at(k);
        return Err(PlanError::BranchJump {
            message: format!("on the way from point {i} to the next input point the IK branch ends: its linear point {}", message.trim_start_matches("point ")),
            index: i,
            joint,
        });
    }
    Err(PlanError::UnreachablePoint {
        message: format!(
            "the straight segment from point {} to the next input point leaves the reachable workspace: its linear point {}",
            planned.input_at(k),
            e.message().trim_start_matches("point ")
        ),
        index: planned.input_at(k),
    })
}

/// Rotation matrices of `r`, the IK's targets.
fn matrices(r: &[UnitQuaternion<f64>]) -> Vec<Matrix3<f64>> {
    r.iter().map(|q| *q.to_rotation_matrix().matrix()).collect()
}

/// The joint path and limits the timing works on: with a tool angular speed or acceleration
/// limit, one more coordinate, the angle the tool has turned so far (rad, from the planned
/// points' orientations), limited by `w_max` and `alpha_max` as a joint is. The timing then
/// caps the path speed by `w_max / |dtheta/ds|` and shares the acceleration with it. `None`
/// without such a limit: the timing works on the joints' own path and limits.
fn with_turning(q: &[f64], robot: &Robot, joint: &JointLimits, opts: &PlanOptions) -> Result<Option<(Vec<f64>, JointLimits)>> {
    if opts.w_max.is_none() && opts.alpha_max.is_none() {
        return Ok(None);
    }
    let p = robot.dof();
    let n = q.len() / p;
    let mut out = Vec::with_capacity(n * (p + 1));
    let mut theta = 0.0;
    let mut prev: Option<UnitQuaternion<f64>> = None;
    for qk in q.chunks_exact(p) {
        let r = robot.fk_orientation(qk)?;
        if let Some(pr) = prev {
            theta += pr.angle_to(&r);
        }
        prev = Some(r);
        out.extend_from_slice(qk);
        out.push(theta);
    }
    let mut j = joint.clone();
    j.range_lo.push(-f64::MAX);
    j.range_hi.push(f64::MAX);
    j.v_max.push(opts.w_max.unwrap_or(f64::INFINITY));
    j.a_max.push(opts.alpha_max.unwrap_or(f64::INFINITY));
    if let Some(jj) = &mut j.j_max {
        jj.push(f64::INFINITY);
    }
    Ok(Some((out, j)))
}

/// A fit that leaves a joint range between two points is a `JointRange` error naming them:
/// slowing down does not bring the spline back inside.
fn range_between_points(cert: &Certificate, planned: &PlannedPath, joint: &crate::kinematics::JointLimits) -> Result<()> {
    let range = cert.max_ratio[LimitKind::JointRange as usize];
    if range <= 1.0 {
        return Ok(());
    }
    let peak = cert.worst[LimitKind::JointRange as usize];
    let (span, j) = peak.map_or((0, 0), |pk| (pk.span, pk.joint.unwrap_or(0)));
    // Span k runs from the last input point at or before planned point k to the next.
    let i = planned.input_at(span);
    Err(PlanError::JointRange {
        message: format!(
            "between points {i} and {} the fitted trajectory leaves joint {j}'s range [{:.6}, {:.6}] rad (by {:.3e} of its half-width); the points are too close to the range bound",
            planned.input_after_span(span),
            joint.range_lo[j],
            joint.range_hi[j],
            range - 1.0
        ),
        index: i,
        joint: j,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::path::reference_path;

    #[test]
    fn reference_path_is_certified_within_the_target() {
        let robot = Robot::paper_arm(60.0).unwrap();
        let traj = plan(&reference_path(), &robot, &PlanOptions::new(200.0, 100.0)).unwrap();
        let d = traj.duration();
        eprintln!(
            "reference: {d:.4} s, scale {:.6}, rounds {:?}, ratios {:?}",
            traj.time_scale(),
            traj.rounds(),
            traj.certificate().unwrap().max_ratio
        );
        assert!(traj.certificate().unwrap().ok);
        assert!(d <= 17.8, "duration {d}");
        assert_eq!(traj.input_times().len(), 686);
    }

    #[test]
    fn jerk_limited_is_certified_with_the_jerk_limit_and_needs_it() {
        let robot = Robot::paper_arm(60.0).unwrap();
        let mut opts = PlanOptions::new(200.0, 100.0);
        opts.profile = crate::profile::ProfileKind::JerkLimited;
        let e = plan(&reference_path(), &robot, &opts).unwrap_err();
        assert!(e.message().contains("j_max"), "{e}");
        opts.j_max = Some(2000.0);
        let traj = plan(&reference_path(), &robot, &opts).unwrap();
        let cert = traj.certificate().unwrap();
        assert!(cert.ok && cert.max_ratio[LimitKind::ToolJerk as usize] > 0.9, "{:?}", cert.max_ratio);
        // A straight line: the acceleration limit binds (the paper's cubic ramps reach 0.92).
        let line = [[260.0, -120.0, 0.0], [260.0, 113.0, 0.0]];
        let traj = plan(&line, &robot, &opts).unwrap();
        let r = traj.certificate().unwrap().max_ratio;
        assert!(r[LimitKind::ToolAcceleration as usize] >= 0.99, "{r:?}");
    }

    #[test]
    fn errors_name_the_input_point() {
        let robot = Robot::paper_arm(60.0).unwrap();
        let mut pts = reference_path()[..20].to_vec();
        pts[3] = pts[2];
        pts[10] = [2000.0, 0.0, 0.0];
        let e = plan(&pts, &robot, &PlanOptions::new(200.0, 100.0)).unwrap_err();
        assert_eq!(e.index(), Some(10), "{e}");
        assert!(e.message().contains("point 10 "), "{e}");
    }

    #[test]
    fn l_step_adds_linear_points_and_keeps_the_input_times() {
        let robot = Robot::paper_arm(60.0).unwrap();
        let pts = [[300.0, 0.0, 0.0], [400.0, 0.0, 0.0], [400.0, 50.0, 0.0]];
        let mut opts = PlanOptions::new(200.0, 100.0);
        opts.l_step = Some(5.0);
        opts.tolerance = 1.0; // 5 mm pieces at the corner are within it
        let traj = plan(&pts, &robot, &opts).unwrap();
        assert_eq!(traj.path().n_points(), 20 + 10 + 1);
        assert_eq!(traj.input_to_planned(), &[0, 20, 30]);
        assert!(traj.path().lengths.iter().all(|&l| (l - 5.0).abs() < 1e-9));
        assert!(traj.certificate().unwrap().ok);
    }

    #[test]
    fn uneven_segments_are_graded_regression_60mm_next_to_half_mm() {
        // Hypothesis found this: the spline rang 12 % of joint 3's range past its bound.
        let robot = Robot::paper_arm(60.0).unwrap();
        let pts = [[260.0, 0.0, 0.0], [320.0, 0.0, 0.0], [320.5, 0.0, 0.0], [321.0, 0.0, 0.0], [321.5, 0.0, 0.0], [322.0, 0.0, 0.0]];
        let traj = plan(&pts, &robot, &PlanOptions::new(20.0, 63.0)).unwrap();
        assert!(traj.certificate().unwrap().ok);
        let l = &traj.path().lengths;
        for w in l.windows(2) {
            assert!(w[0] <= 2.0 * w[1] * (1.0 + 1e-6) && w[1] <= 2.0 * w[0] * (1.0 + 1e-6), "{w:?}");
        }
    }

    #[test]
    fn reversal_between_micron_segments_regression() {
        // Hypothesis found this: a reversal after a 2.5e-6 mm segment made 6e-7 mm pieces, which
        // the planned polyline merged, and the input map pointed past its end (a panic).
        let robot = Robot::paper_arm(60.0).unwrap();
        let pts = [[300.0, 0.0, 0.0], [310.0, 0.0, 0.0], [310.0 + 2.5e-6, 0.0, 0.0], [310.0 + 2.5e-6 - 4.2e-5, 0.0, 0.0], [305.0, 0.0, 0.0]];
        let traj = plan(&pts, &robot, &PlanOptions::new(20.0, 20.0)).unwrap();
        assert!(traj.certificate().unwrap().ok);
        assert_eq!(traj.input_times().len(), 5);
    }

    #[test]
    fn reversals_stop_on_the_path_regression() {
        // 4 points on 50 mm with a reversal once swung the tool 128 mm off the path.
        let robot = Robot::paper_arm(60.0).unwrap();
        for pts in [
            vec![[300.0, 0.0, 0.0], [310.0, 0.0, 0.0], [270.0, 0.0, 0.0]],
            vec![[300.0, -50.0, 0.0], [300.0, 50.0, 0.0], [300.0, -50.0, 0.0]],
        ] {
            let traj = plan(&pts, &robot, &PlanOptions::new(20.0, 123.0)).unwrap();
            let rep = traj.report(2000.0).unwrap();
            assert!(rep.max_deviation_mm < 0.02, "{pts:?}: deviation {} mm", rep.max_deviation_mm);
            assert!(traj.duration() < 20.0, "{pts:?}: {} s", traj.duration());
        }
    }
}
