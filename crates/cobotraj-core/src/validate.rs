//! The request scan: every check of a planning request, run before any maths.
//!
//! ```text
//! options ─► limits: finite, > 0, inside the envelope ─┐
//! q_start ─► one finite angle per joint, in its range  │
//!         ─► point 0 within the tolerance of fk(q_start)│
//! points  ─► finite, inside the envelope, ≥ 2 distinct ├─► every Problem (problems)
//!        ─► path length: duration and point count     │   or the first as PlanError (validate)
//!        ─► reach test per point (no IK)             ─┘
//! points  ─► IK per point, going on past failures ─────► ik_problems (Python: ik=True)
//! poses   ─► unit quaternions, repeats keep theirs,  ─► orientation_problems (then the pose
//!            point 0 at q_start's orientation            IK per point with ik), or
//!                                                        validate_orientations (plan_poses)
//! ```
//! - [`problems`] lists everything that is wrong; [`validate`] stops at the first and returns it
//!   as its [`PlanError`] (`InvalidInput`, or `UnreachablePoint` for the reach test), which is
//!   what `planner::plan` does first. The order is the order of the checks: options, then
//!   points by index, then the path as a whole, then reach.
//! - It sits above the stages and uses their own checks: a path's points
//!   ([`crate::path::scan_points`]), the limits' envelope ([`crate::checks`]), the robot's reach
//!   ([`Robot::reach_error`]). A [`Robot`] is checked when it is built, so a `Robot` value is
//!   always valid and is not checked again per request.
//! - The limits of the numeric envelope are in [`crate::tolerances`]; outside them is an error,
//!   never an answer computed out of range.
//! - Points closer than [`DUPLICATE_MM`](crate::tolerances::DUPLICATE_MM) are one point (merged,
//!   never divided by), so "all points identical" means fewer than two distinct points after
//!   merging.

pub use crate::checks::{Problem, ProblemKind};

use nalgebra::UnitQuaternion;
use rayon::prelude::*;

use crate::checks::Found;
use crate::error::{PlanError, Result};
use crate::kinematics::Robot;
use crate::options::PlanOptions;
use crate::orientation::{check_quaternions, Quat};
use crate::path::{count_planned_points, distance, in_envelope, point_error, scan_points, Point};
use crate::profile::ProfileKind;
use crate::subdivide::{end_piece, tolerance_piece};
use crate::tolerances::{
    DUPLICATE_MM, GRADE_RATIO, LIMIT_RANGE, MAX_DURATION_S, MAX_PIECE_MM, MIN_L_STEP_MM, ORIENTATION_TOLERANCE_RANGE, PAIR_PIECE_SHARE, PARALLEL_MIN_SPANS,
    RANGE_SLACK_RAD, ROUNDING_TURN_CAP_RAD, SLOW_CORNER_PIECE_MM, TOLERANCE_RANGE,
};

/// Every problem of planning `points` on `robot` with `opts`, without IK (see [`ik_problems`]).
/// Empty: `planner::plan` will not reject the input before planning (it may still fail later,
/// e.g. a point reachable only outside the joint ranges).
pub fn problems(points: &[Point], robot: &Robot, opts: &PlanOptions) -> Vec<Problem> {
    let mut found = Found::all();
    scan_request(points, robot, opts, &mut found);
    found.problems
}

/// The first of [`problems`] as its error; what `planner::plan` runs before any maths.
pub fn validate(points: &[Point], robot: &Robot, opts: &PlanOptions) -> Result<()> {
    let mut found = Found::first();
    scan_request(points, robot, opts, &mut found);
    found.into_result()
}

/// Every point the robot's IK cannot solve (unreachable, only outside the joint ranges, or
/// singular unless `opts.ik.allow_singular`), each seeded with the last solved point, as
/// `planner::plan` would meet them. Points that [`problems`] rejects (not finite, outside the
/// envelope, out of reach) are left out; an invalid IK option is one `Argument` problem.
pub fn ik_problems(points: &[Point], robot: &Robot, opts: &PlanOptions) -> Vec<Problem> {
    let skip = |i: usize| point_error(i, &points[i]).is_some() || robot.reach_error(i, &points[i], &opts.ik).is_some();
    match robot.ik_failures(points, opts.q_start.as_deref(), &opts.ik, skip) {
        Ok(errors) => errors.into_iter().map(|e| Problem { kind: ProblemKind::of(&e), error: e }).collect(),
        Err(e) => vec![Problem { kind: ProblemKind::Argument, error: e }],
    }
}

/// The orientations of a pose path, after [`validate`] passed its points: one quaternion
/// `[x, y, z, w]` per point, finite and of unit norm (normalised, signs made continuous); a
/// point that repeats the position before it keeps its orientation (a turn in place has no
/// distance to happen along); point 0's orientation within the orientation tolerance of where
/// `q_start` turns the tool. Errors name the point.
pub fn validate_orientations(points: &[Point], quats: &[Quat], robot: &Robot, opts: &PlanOptions) -> Result<Vec<UnitQuaternion<f64>>> {
    if quats.len() != points.len() {
        return Err(PlanError::invalid(format!("{} orientations for {} points: give one per point", quats.len(), points.len())));
    }
    let rot = check_quaternions(quats)?;
    let tol = opts.orientation_tolerance;
    let mut last = 0;
    for i in 1..points.len() {
        if distance(&points[last], &points[i]) > DUPLICATE_MM {
            last = i;
            continue;
        }
        let off = rot[last].angle_to(&rot[i]);
        if off > tol {
            return Err(PlanError::invalid_at(
                i,
                format!(
                    "point {i} repeats point {last}'s position (within {DUPLICATE_MM} mm) but turns the tool by {off:.6} rad (more than the orientation tolerance, {tol} rad): a turn in place has no path to be timed along; give it a distance, or one orientation"
                ),
            ));
        }
    }
    if let Some(q) = &opts.q_start {
        let at = robot.fk_orientation(q)?;
        let off = at.angle_to(&rot[0]);
        if off > tol {
            return Err(PlanError::invalid_at(
                0,
                format!("point 0's orientation is {off:.6} rad from where q_start turns the tool: more than the orientation tolerance, {tol} rad"),
            ));
        }
    }
    Ok(rot)
}

/// The problems of a pose path's orientations ([`validate_orientations`], the first), and with
/// `ik` every point the pose IK cannot solve, as [`ik_problems`] lists them for positions. On an
/// arm whose position fixes its orientation (the paper's), the first point asking for another
/// ([`check_orientations_taken`]).
pub fn orientation_problems(points: &[Point], quats: &[Quat], robot: &Robot, opts: &PlanOptions, ik: bool) -> Vec<Problem> {
    let rot = match validate_orientations(points, quats, robot, opts) {
        Ok(r) => r,
        Err(e) => return vec![Problem { kind: ProblemKind::of(&e), error: e }],
    };
    if !robot.holds_orientation(&opts.ik) {
        return match check_orientations_taken(points, &rot, robot, opts) {
            Err(e) => vec![Problem { kind: ProblemKind::of(&e), error: e }],
            Ok(()) => Vec::new(),
        };
    }
    if !ik {
        return Vec::new();
    }
    let m: Vec<nalgebra::Matrix3<f64>> = rot.iter().map(|q| *q.to_rotation_matrix().matrix()).collect();
    let skip = |i: usize| point_error(i, &points[i]).is_some() || robot.reach_error(i, &points[i], &opts.ik).is_some();
    match robot.ik_pose_failures(points, &m, opts.q_start.as_deref(), &opts.ik, skip) {
        Ok(errors) => errors.into_iter().map(|e| Problem { kind: ProblemKind::of(&e), error: e }).collect(),
        Err(e) => vec![Problem { kind: ProblemKind::Argument, error: e }],
    }
}

/// On an arm whose position fixes its orientation (the paper's, its pitch held; any chain of
/// fewer than 6 joints), an input point whose asked orientation is further than the
/// orientation tolerance from the one the arm takes there is `InvalidInput` at its index.
pub fn check_orientations_taken(points: &[Point], aims: &[UnitQuaternion<f64>], robot: &Robot, opts: &PlanOptions) -> Result<()> {
    let q = robot.ik_path(points, opts.q_start.as_deref(), &opts.ik)?;
    for (i, (qi, aim)) in q.chunks_exact(robot.dof()).zip(aims).enumerate() {
        let off = robot.fk_orientation(qi)?.angle_to(aim);
        if off > opts.orientation_tolerance {
            return Err(PlanError::invalid_at(
                i,
                format!(
                    "point {i}'s orientation is {off:.6} rad from the one this {}-joint arm takes there (more than the orientation tolerance, {} rad): {}",
                    robot.dof(),
                    opts.orientation_tolerance,
                    match robot.closed_form() {
                        Some(_) => "the paper's arm holds its pitch and its position fixes its yaw; give its orientation, or the points alone",
                        None => "it cannot turn the tool as the pose asks; give the points alone",
                    }
                ),
            ));
        }
    }
    Ok(())
}

fn scan_request(points: &[Point], robot: &Robot, opts: &PlanOptions, found: &mut Found) {
    let limits_ok = scan_options(opts, robot.dof(), found);
    let start_ok = scan_start(robot, opts, found);
    if found.done() {
        return;
    }
    let Some(length) = scan_points(points, found) else { return };
    if limits_ok {
        scan_length(&length, opts, found);
    }
    if let (true, Some(q), Some(p0)) = (start_ok && limits_ok, &opts.q_start, points.first()) {
        scan_start_point(robot, q, p0, opts.tolerance, found);
    }
    if found.done() {
        return;
    }
    // Every valid point's reach, in order (each chunk's first unreachable point alone when the
    // scan stops at the first problem); a long path's chunks side by side.
    let most = if found.first_only() { 1 } else { usize::MAX };
    let reach = |(c, chunk): (usize, &[Point])| -> Vec<PlanError> {
        let at = c * PARALLEL_MIN_SPANS;
        let valid = chunk.iter().enumerate().filter(|(_, p)| in_envelope(p));
        valid.filter_map(|(k, p)| robot.reach_error(at + k, p, &opts.ik)).take(most).collect()
    };
    let errors: Vec<Vec<PlanError>> = match points.len() >= 2 * PARALLEL_MIN_SPANS {
        true => points.par_chunks(PARALLEL_MIN_SPANS).enumerate().map(reach).collect(),
        false => points.chunks(PARALLEL_MIN_SPANS).enumerate().map(reach).collect(),
    };
    for e in errors.into_iter().flatten() {
        found.add(ProblemKind::Unreachable, e);
    }
}

/// `q_start`: one finite value per joint, inside the ranges; true if it is.
fn scan_start(robot: &Robot, opts: &PlanOptions, found: &mut Found) -> bool {
    let Some(q) = &opts.q_start else { return true };
    let before = found.problems.len();
    let dof = robot.dof();
    if q.len() != dof {
        found.invalid(ProblemKind::Argument, None, format!("q_start has {} values, the robot has {dof} joints", q.len()));
        return false;
    }
    let l = robot.limits();
    for (j, &v) in q.iter().enumerate() {
        if !v.is_finite() {
            found.invalid(ProblemKind::NonFinite, Some(j), format!("q_start[{j}] = {v} is not finite (rad)"));
        } else if v < l.range_lo[j] - RANGE_SLACK_RAD || v > l.range_hi[j] + RANGE_SLACK_RAD {
            found.invalid(ProblemKind::Argument, Some(j), format!("q_start[{j}] = {v} rad is outside joint {j}'s range [{}, {}] rad", l.range_lo[j], l.range_hi[j]));
        }
    }
    found.problems.len() == before
}

/// Point 0 within `tolerance` of where `q_start` puts the tool.
fn scan_start_point(robot: &Robot, q: &[f64], p0: &Point, tolerance: f64, found: &mut Found) {
    if point_error(0, p0).is_some() {
        return;
    }
    let Ok(at) = robot.fk_position(q) else { return };
    let d = ((at[0] - p0[0]).powi(2) + (at[1] - p0[1]).powi(2) + (at[2] - p0[2]).powi(2)).sqrt();
    if d > tolerance {
        found.invalid(
            ProblemKind::Argument,
            Some(0),
            format!(
                "point 0 ({:.6}, {:.6}, {:.6}) mm is {d:.6} mm from where q_start puts the tool, ({:.6}, {:.6}, {:.6}) mm: more than the tolerance, {tolerance} mm",
                p0[0], p0[1], p0[2], at[0], at[1], at[2]
            ),
        );
    }
}

/// The options' checks; true if the limits that bound the duration and point count are valid.
fn scan_options(opts: &PlanOptions, dof: usize, found: &mut Found) -> bool {
    let before = found.problems.len();
    found.limit(None, "v_max", opts.v_max, "mm/s", &LIMIT_RANGE);
    found.limit(None, "a_max", opts.a_max, "mm/s²", &LIMIT_RANGE);
    if let Some(j) = opts.j_max {
        found.limit(None, "j_max", j, "mm/s³", &LIMIT_RANGE);
    }
    if let Some(l) = opts.l_step {
        found.limit(None, "l_step", l, "mm", &(MIN_L_STEP_MM..=f64::MAX));
    }
    found.limit(None, "tolerance", opts.tolerance, "mm", &TOLERANCE_RANGE);
    found.limit(None, "orientation_tolerance", opts.orientation_tolerance, "rad", &ORIENTATION_TOLERANCE_RANGE);
    if let Some(w) = opts.w_max {
        found.limit(None, "w_max", w, "rad/s", &LIMIT_RANGE);
    }
    if let Some(a) = opts.alpha_max {
        found.limit(None, "alpha_max", a, "rad/s²", &LIMIT_RANGE);
    }
    if opts.profile == ProfileKind::JerkLimited && opts.j_max.is_none() {
        found.invalid(ProblemKind::Argument, None, "profile 'jerk_limited' needs the tool jerk limit j_max (mm/s³)".to_string());
    }
    let limits_ok = found.problems.len() == before;
    if let Some(jj) = &opts.joint_j_max {
        if jj.len() != dof {
            found.invalid(ProblemKind::Argument, None, format!("joint_j_max has {} values, the robot has {dof} joints", jj.len()));
        } else {
            for (j, &x) in jj.iter().enumerate() {
                found.limit(Some(j), &format!("joint_j_max[{j}]"), x, "rad/s³", &LIMIT_RANGE);
            }
        }
    }
    if let Err(e) = opts.ik.validate() {
        found.add(ProblemKind::Argument, e);
    }
    limits_ok
}

/// The path as a whole against the envelope: its shortest possible duration (rest to rest at
/// `v_max`, `a_max` and `j_max`, whatever the joints allow) and the number of points it is
/// planned through.
fn scan_length(lengths: &[f64], opts: &PlanOptions, found: &mut Found) {
    let total: f64 = lengths.iter().sum();
    // Rest to rest at the speed, the acceleration and (bang-bang, `L = j T³ / 32`) the jerk limit.
    let t_jerk = opts.j_max.map_or(0.0, |j| (32.0 * total / j).cbrt());
    let t_min = (total / opts.v_max).max(2.0 * (total / opts.a_max).sqrt()).max(t_jerk);
    if t_min > MAX_DURATION_S {
        found.invalid(
            ProblemKind::Envelope,
            None,
            format!(
                "the path is {total:.6e} mm long: at v_max = {} mm/s, a_max = {} mm/s² and j_max = {:?} mm/s³ it takes at least {t_min:.3e} s, more than the numeric envelope's {MAX_DURATION_S:e} s",
                opts.v_max, opts.a_max, opts.j_max
            ),
        );
    }
    let hmax = opts.l_step.unwrap_or(MAX_PIECE_MM);
    // The tolerance's pieces next to a vertex (`subdivide`), at their smallest (the sharpest
    // turn, next to another; with `jerk_limited` at most the slow corners' pieces), graded back
    // to hmax by 1.5x per piece, on both sides.
    let mut h_tol = PAIR_PIECE_SHARE * tolerance_piece(opts.tolerance, ROUNDING_TURN_CAP_RAD);
    if opts.profile == ProfileKind::JerkLimited {
        h_tol = h_tol.min(SLOW_CORNER_PIECE_MM);
    }
    let per_vertex = if h_tol < hmax { 2.0 * ((hmax / h_tol).ln() / 1.5f64.ln()).ceil() } else { 0.0 };
    // jerk_limited: the ends' short pieces (`a_max³ / j_max²`), graded the same way.
    let h_end = end_piece(opts).map_or(hmax, |h| h.max(4.0 * DUPLICATE_MM));
    let ends = if h_end < hmax { 2.0 * ((hmax / h_end).ln() / 1.5f64.ln()).ceil() } else { 0.0 };
    // The grading across input points: a short segment next to a long one splits the long
    // one's end into pieces doubling up to its size.
    let graded: f64 = lengths
        .windows(2)
        .map(|w| {
            let (a, b) = (w[0].min(hmax), w[1].min(hmax));
            (a.max(b) / a.min(b)).log(GRADE_RATIO).ceil()
        })
        .sum();
    count_planned_points(found, lengths, hmax, per_vertex * lengths.len().saturating_sub(1) as f64 + graded + ends);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::PlanError;
    use crate::kinematics::{check_dh_table, check_transform, DhLink, JointLimits};
    use crate::path::{check_path, reference_path};
    use nalgebra::Isometry3;

    fn arm() -> Robot {
        Robot::paper_arm(60.0).unwrap()
    }

    fn kinds(p: &[Problem]) -> Vec<(ProblemKind, Option<usize>)> {
        p.iter().map(|p| (p.kind, p.index())).collect()
    }

    #[test]
    fn a_good_request_has_no_problem() {
        let opts = PlanOptions::new(200.0, 100.0);
        assert!(problems(&reference_path(), &arm(), &opts).is_empty());
        assert!(validate(&reference_path(), &arm(), &opts).is_ok());
        assert!(ik_problems(&reference_path(), &arm(), &opts).is_empty());
    }

    #[test]
    fn a_small_tolerance_counts_the_points_it_adds() {
        // 400,000 points 2 mm apart on a zig-zag: 4e5 planned points at 0.1 mm; at 1e-4 mm up to
        // 36 more next to every vertex, 1.5e7, beyond the envelope's 1e7.
        let pts: Vec<Point> = (0..400_000).map(|i| [300.0 + 2.0 * (i % 2) as f64, 1e-3 * i as f64, 0.0]).collect();
        let mut opts = PlanOptions::new(200.0, 100.0);
        let count = |p: &[Problem]| p.iter().filter(|p| p.kind == ProblemKind::Envelope).count();
        assert_eq!(count(&problems(&pts, &arm(), &opts)), 0);
        opts.tolerance = 1e-4;
        let p = problems(&pts, &arm(), &opts);
        assert_eq!(count(&p), 1, "{p:?}");
        assert!(p.iter().any(|p| p.message().contains("tolerance")));
    }

    #[test]
    fn every_bad_point_is_listed_and_validate_returns_the_first() {
        let mut pts = reference_path()[..20].to_vec();
        pts[3][1] = f64::NAN;
        pts[5][2] = f64::INFINITY;
        pts[7][0] = 2e5;
        pts[9] = [2000.0, 0.0, 0.0];
        pts[11] = [0.0, 2000.0, 0.0];
        let opts = PlanOptions::new(200.0, 100.0);
        let p = problems(&pts, &arm(), &opts);
        use ProblemKind::*;
        assert_eq!(kinds(&p), vec![(NonFinite, Some(3)), (NonFinite, Some(5)), (Envelope, Some(7)), (Unreachable, Some(9)), (Unreachable, Some(11))]);
        assert!(p[0].message().contains("point 3 ") && p[0].message().contains("y = NaN"), "{}", p[0].message());
        assert!(p[2].message().contains("envelope"), "{}", p[2].message());
        assert_eq!(validate(&pts, &arm(), &opts).unwrap_err(), p[0].error);
        // Reach alone: validate gives the UnreachablePoint itself.
        let mut far = reference_path()[..20].to_vec();
        far[12] = [0.0, 0.0, 5000.0];
        assert!(matches!(validate(&far, &arm(), &opts), Err(PlanError::UnreachablePoint { index: 12, .. })));
    }

    #[test]
    fn limits_are_checked_for_sign_finiteness_and_envelope() {
        let pts = reference_path();
        use ProblemKind::*;
        for (v, kind) in [(0.0, Limit), (-1.0, Limit), (-0.0, Limit), (f64::NAN, NonFinite), (f64::INFINITY, NonFinite), (1e-300, Envelope), (1e300, Envelope), (5e-324, Envelope)] {
            let p = problems(&pts, &arm(), &PlanOptions::new(v, 100.0));
            assert_eq!(kinds(&p), vec![(kind, None)], "v_max = {v}");
            assert!(p[0].message().contains("v_max"), "{}", p[0].message());
        }
        // The ends of the envelope are valid (on a path short enough for the slowest limits).
        for v in [*LIMIT_RANGE.start(), *LIMIT_RANGE.end()] {
            assert_eq!(validate(&pts[..3], &arm(), &PlanOptions::new(v, v)), Ok(()), "{v}");
        }
        let mut opts = PlanOptions::new(200.0, 100.0);
        opts.j_max = Some(f64::NAN);
        opts.joint_j_max = Some(vec![1.0, 0.0, 1.0, f64::INFINITY]);
        opts.l_step = Some(1e-4);
        opts.ik.max_iterations = 0;
        let p = problems(&pts, &arm(), &opts);
        assert_eq!(kinds(&p), vec![(NonFinite, None), (Envelope, None), (Limit, Some(1)), (NonFinite, Some(3)), (Argument, None)]);
        opts = PlanOptions::new(200.0, 100.0);
        opts.joint_j_max = Some(vec![1.0; 3]);
        assert!(problems(&pts, &arm(), &opts)[0].message().contains("joint_j_max has 3 values"));
    }

    #[test]
    fn too_few_distinct_points() {
        let opts = PlanOptions::new(200.0, 100.0);
        let one = [[300.0, 0.0, 0.0]];
        let same = [[300.0, 0.0, 0.0], [300.0, 5e-7, 0.0], [300.0, 0.0, 9e-7]];
        let nan_and_one = [[f64::NAN, 0.0, 0.0], [300.0, 0.0, 0.0]];
        for (pts, msg) in [(&[][..], "empty"), (&one[..], "1 point"), (&same[..], "fewer than two distinct ones"), (&nan_and_one[..], "fewer than two distinct valid ones")] {
            let p = problems(pts, &arm(), &opts);
            let last = p.last().unwrap();
            assert_eq!(last.kind, ProblemKind::TooFewPoints);
            assert!(last.message().contains(msg), "{}", last.message());
        }
        // Two points 1.5e-6 mm apart are distinct: accepted, not merged.
        assert!(check_path(&[[300.0, 0.0, 0.0], [300.0, 1.5e-6, 0.0]]).is_ok());
    }

    #[test]
    fn a_path_too_long_for_the_envelope() {
        let pts = [[-1e5, 0.0, 0.0], [1e5, 0.0, 0.0], [-1e5, 0.0, 0.0]];
        let p = problems(&pts, &Robot::paper_arm(60.0).unwrap(), &PlanOptions::new(1e-3, 1e-3));
        assert!(p.iter().any(|p| p.kind == ProblemKind::Envelope && p.message().contains("takes at least")), "{p:?}");
        let mut opts = PlanOptions::new(200.0, 100.0);
        opts.l_step = Some(MIN_L_STEP_MM);
        let p = problems(&pts, &arm(), &opts);
        assert!(p.iter().any(|p| p.message().contains("planned through about")), "{p:?}");
    }

    #[test]
    fn ik_problems_go_on_past_a_failure() {
        let mut pts = reference_path()[..30].to_vec();
        pts[4] = [2000.0, 0.0, 0.0]; // out of reach: a `problems` problem, not an IK one
        pts[10] = [100.0, 0.0, 0.0]; // on the table next to the base: the elbow leaves its range
        pts[20] = [100.0, 0.0, 0.0];
        let opts = PlanOptions::new(200.0, 100.0);
        use ProblemKind::*;
        assert_eq!(kinds(&problems(&pts, &arm(), &opts)), vec![(Unreachable, Some(4))]);
        let ik = ik_problems(&pts, &arm(), &opts);
        assert_eq!(kinds(&ik), vec![(JointRange, Some(10)), (JointRange, Some(20))]);
        assert!(matches!(ik[0].error, PlanError::JointRange { joint: 2, .. }), "{:?}", ik[0]);
        let mut bad = opts.clone();
        bad.ik.tol_mm = 0.0;
        assert_eq!(kinds(&ik_problems(&pts, &arm(), &bad)), vec![(Argument, None)]);
    }

    #[test]
    fn generic_chain_reach_bound() {
        use crate::kinematics::{Convention, DhLink};
        let links = [DhLink::new(100.0, 0.0, std::f64::consts::FRAC_PI_2, 0.0), DhLink::new(0.0, 300.0, 0.0, 0.0), DhLink::new(0.0, 200.0, 0.0, 0.0)];
        let limits = JointLimits { range_lo: vec![-3.0; 3], range_hi: vec![3.0; 3], v_max: vec![2.0; 3], a_max: vec![4.0; 3], j_max: None };
        let robot = Robot::from_dh(&links, Convention::Standard, limits, Isometry3::identity(), Isometry3::translation(50.0, 0.0, 0.0)).unwrap();
        let opts = PlanOptions::new(200.0, 100.0);
        // Reach bound 100 + 300 + 200 + 50 = 650 mm from the base origin.
        let pts = [[300.0, 0.0, 100.0], [640.0, 0.0, 0.0], [0.0, 651.0, 0.0]];
        assert_eq!(kinds(&problems(&pts, &robot, &opts)), vec![(ProblemKind::Unreachable, Some(2))]);
    }

    #[test]
    fn robot_checks_name_the_row_and_joint() {
        let mut links = [DhLink::new(100.0, 0.0, 0.0, 0.0); 2];
        assert!(check_dh_table(&links, 8).is_ok());
        links[1].a_mm = f64::NAN;
        assert_eq!(check_dh_table(&links, 8).unwrap_err().index(), Some(1));
        links[1].a_mm = 2e5;
        assert!(check_dh_table(&links, 8).unwrap_err().message().contains("envelope"));
        assert!(check_dh_table(&[], 8).is_err());
        let mut lim = JointLimits { range_lo: vec![-1.0; 2], range_hi: vec![1.0; 2], v_max: vec![1.0; 2], a_max: vec![1.0; 2], j_max: Some(vec![1.0, 1e7]) };
        assert!(lim.validate(2).is_ok());
        let e = lim.check_envelope().unwrap_err();
        assert!(e.index() == Some(1) && e.message().contains("j_max[1]") && e.message().contains("envelope"), "{e}");
        lim.j_max = None;
        lim.range_hi[0] = 1e4;
        assert_eq!(lim.check_envelope().unwrap_err().index(), Some(0));
        lim.v_max[1] = -1.0;
        assert_eq!(lim.validate(2).unwrap_err().index(), Some(1));
        assert!(check_transform("tool", &Isometry3::translation(0.0, 2e5, 0.0)).is_err());
        assert!(check_transform("tool", &Isometry3::translation(0.0, f64::NAN, 0.0)).is_err());
    }
}
