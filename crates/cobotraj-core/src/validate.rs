//! The one validation layer: every check of a planning request, run before any maths.
//!
//! ```text
//! options ─► limits: finite, > 0, inside the envelope ─┐
//! points  ─► finite, inside the envelope, ≥ 2 distinct ├─► every Problem (problems)
//!        ─► path length: duration and point count     │   or the first as PlanError (validate)
//!        ─► reach test per point (no IK)             ─┘
//! points  ─► IK per point, going on past failures ─────► ik_problems (Python: ik=True)
//! ```
//! - [`problems`] lists everything that is wrong; [`validate`] stops at the first and returns it
//!   as its [`PlanError`] (`InvalidInput`, or `UnreachablePoint` for the reach test), which is
//!   what `planner::plan` does first. The order is the order of the checks: options, then
//!   points by index, then the path as a whole, then reach.
//! - The limits of the numeric envelope are in [`crate::tolerances`]; outside them is an error,
//!   never an answer computed out of range.
//! - Points closer than [`DUPLICATE_MM`] are one point (merged, never divided by), so "all
//!   points identical" means fewer than two distinct points after merging.
//! - A [`Robot`] is checked when it is built (the D-H table, tool and base transforms, joint
//!   ranges and limits, by the helpers here); a `Robot` value is therefore always valid and is
//!   not checked again per request.
//! - The other entry points share these helpers: [`Polyline::new`](crate::path::Polyline::new)
//!   runs [`check_path`], the look-ahead's limits run [`check_tool_limit`].

use std::ops::RangeInclusive;

use nalgebra::Isometry3;

use crate::error::{PlanError, Result};
use crate::kinematics::{DhLink, JointLimits, Robot};
use crate::path::{distance, Point};
use crate::planner::PlanOptions;
use crate::tolerances::{
    DUPLICATE_MM, LIMIT_RANGE, MAX_ANGLE_RAD, MAX_COORD_MM, MAX_DURATION_S, MAX_PIECE_MM,
    MAX_PLANNED_POINTS, MAX_REPORT_SAMPLES, MIN_L_STEP_MM,
};

/// What kind of problem: the Python `Problem.kind` is [`ProblemKind::name`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ProblemKind {
    /// An argument of the wrong size or an option out of its domain.
    Argument,
    /// NaN or ±inf.
    NonFinite,
    /// A limit that is zero or negative.
    Limit,
    /// A finite value outside the numeric envelope ([`crate::tolerances`]).
    Envelope,
    /// Empty path, one point, or all points identical (after merging).
    TooFewPoints,
    /// A point out of the robot's reach.
    Unreachable,
    /// A point reachable only outside the joint ranges (IK check).
    JointRange,
    /// A point at or near a singularity (IK check).
    Singular,
}

impl ProblemKind {
    /// Snake-case name, as Python shows it.
    pub fn name(&self) -> &'static str {
        match self {
            ProblemKind::Argument => "argument",
            ProblemKind::NonFinite => "non_finite",
            ProblemKind::Limit => "limit",
            ProblemKind::Envelope => "envelope",
            ProblemKind::TooFewPoints => "too_few_points",
            ProblemKind::Unreachable => "unreachable",
            ProblemKind::JointRange => "joint_range",
            ProblemKind::Singular => "singular",
        }
    }
}

/// One thing wrong with a request: its kind and the error it raises (message, index of the
/// point or element, or `None` for an argument as a whole).
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    pub kind: ProblemKind,
    pub error: PlanError,
}

impl Problem {
    pub fn message(&self) -> &str {
        self.error.message()
    }

    pub fn index(&self) -> Option<usize> {
        self.error.index()
    }
}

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
    match robot.ik_failures(points, &opts.ik, skip) {
        Ok(errors) => errors.into_iter().map(|e| Problem { kind: kind_of(&e), error: e }).collect(),
        Err(e) => vec![Problem { kind: ProblemKind::Argument, error: e }],
    }
}

/// A planned duration (s) against [`MAX_DURATION_S`]: `planner::plan` runs it on the first
/// timing, before any fit or certification.
pub fn check_duration(duration_s: f64) -> Result<()> {
    if duration_s <= MAX_DURATION_S {
        return Ok(());
    }
    Err(PlanError::invalid(format!(
        "the trajectory would take {duration_s:.3e} s, more than the numeric envelope's {MAX_DURATION_S:e} s: raise the limits or split the path"
    )))
}

/// The checks of a path alone (what [`crate::path::Polyline::new`] needs): not empty, every
/// coordinate finite and inside [`MAX_COORD_MM`], at least two distinct points.
pub fn check_path(points: &[Point]) -> Result<()> {
    let mut found = Found::first();
    scan_points(points, &mut found);
    found.into_result()
}

/// `l_step` (mm): finite, at least [`MIN_L_STEP_MM`]; and the points it makes on segments of
/// `lengths` (one per `l_step` and the ends) at most [`MAX_PLANNED_POINTS`]. The look-ahead's
/// linear points run it too.
pub fn check_l_step(l_step: f64, lengths: &[f64]) -> Result<()> {
    let mut found = Found::first();
    limit(&mut found, None, "l_step", l_step, "mm", &(MIN_L_STEP_MM..=f64::MAX));
    if found.problems.is_empty() {
        point_count(&mut found, lengths, l_step);
    }
    found.into_result()
}

/// Samples of `duration_s` at `rate_hz` (both already positive): at most [`MAX_REPORT_SAMPLES`].
pub fn check_sample_count(duration_s: f64, rate_hz: f64) -> Result<()> {
    let n = duration_s * rate_hz;
    if n <= MAX_REPORT_SAMPLES {
        return Ok(());
    }
    Err(PlanError::invalid(format!(
        "rate_hz = {rate_hz:e} over {duration_s:.3e} s is {n:.3e} samples, more than the numeric envelope's {MAX_REPORT_SAMPLES:e}"
    )))
}

/// A tool limit (`name`, in `unit`): finite, > 0, inside [`LIMIT_RANGE`].
pub fn check_tool_limit(name: &str, value: f64, unit: &str) -> Result<()> {
    let mut found = Found::first();
    limit(&mut found, None, name, value, unit, &LIMIT_RANGE);
    found.into_result()
}

/// Reject a value that is not a finite positive number; `name` is the argument's name.
pub fn check_positive(name: &str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(PlanError::invalid(format!("{name} must be a finite number > 0, got {value}")))
    }
}

/// Reject a value that is not finite or is negative; `name` is the argument's name.
pub fn check_non_negative(name: &str, value: f64) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(PlanError::invalid(format!("{name} must be a finite number >= 0, got {value}")))
    }
}

/// A D-H table: 1 to `max_dof` rows, every entry finite, lengths within [`MAX_COORD_MM`],
/// angles within [`MAX_ANGLE_RAD`]; errors name the row.
pub fn check_dh_table(links: &[DhLink], max_dof: usize) -> Result<()> {
    if links.is_empty() || links.len() > max_dof {
        return Err(PlanError::invalid(format!(
            "a chain has 1 to {max_dof} joints, the D-H table has {} rows",
            links.len()
        )));
    }
    for (i, l) in links.iter().enumerate() {
        let entries = [("d", l.d_mm, MAX_COORD_MM, "mm"), ("a", l.a_mm, MAX_COORD_MM, "mm"), ("alpha", l.alpha_rad, MAX_ANGLE_RAD, "rad"), ("offset", l.offset_rad, MAX_ANGLE_RAD, "rad")];
        for (name, v, max, unit) in entries {
            if !v.is_finite() {
                return Err(PlanError::invalid_at(i, format!("D-H row {i}: {name} = {v} is not finite")));
            }
            if v.abs() > max {
                return Err(PlanError::invalid_at(i, format!("D-H row {i}: |{name}| = {:e} {unit} is outside the numeric envelope (at most {max:e} {unit})", v.abs())));
            }
        }
    }
    Ok(())
}

/// A base or tool transform: finite, translation within [`MAX_COORD_MM`].
pub fn check_transform(name: &str, iso: &Isometry3<f64>) -> Result<()> {
    let t = &iso.translation.vector;
    if !t.iter().chain(iso.rotation.coords.iter()).all(|v| v.is_finite()) {
        return Err(PlanError::invalid(format!("the {name} transform has a non-finite entry")));
    }
    if t.iter().any(|v| v.abs() > MAX_COORD_MM) {
        return Err(PlanError::invalid(format!(
            "the {name} transform's translation ({}, {}, {}) mm is outside the numeric envelope (|coordinate| <= {MAX_COORD_MM:e} mm)",
            t[0], t[1], t[2]
        )));
    }
    Ok(())
}

/// Joint limits of a `dof`-joint chain: one value per joint everywhere; finite ranges with
/// `lo < hi`; velocity, acceleration and jerk limits finite and > 0. Errors name the joint.
/// (The certification takes any such limits; a robot's must also pass [`check_joint_envelope`].)
pub fn check_joint_limits(limits: &JointLimits, dof: usize) -> Result<()> {
    let fields = joint_fields(limits);
    for (name, v, _) in &fields {
        if v.len() != dof {
            return Err(PlanError::invalid(format!("{name} has {} values, the chain has {dof} joints", v.len())));
        }
    }
    for j in 0..dof {
        let (lo, hi) = (limits.range_lo[j], limits.range_hi[j]);
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(PlanError::invalid_at(j, format!("joint {j}: the range must be finite with range_lo < range_hi, got [{lo}, {hi}] rad")));
        }
        for (name, v, unit) in &fields[2..] {
            if !(v[j].is_finite() && v[j] > 0.0) {
                return Err(PlanError::invalid_at(j, format!("{name}[{j}] (joint {j}) must be a finite number > 0 ({unit}), got {}", v[j])));
            }
        }
    }
    Ok(())
}

/// A robot's joint limits (already through [`check_joint_limits`]) against the envelope: range
/// bounds within [`MAX_ANGLE_RAD`], velocity, acceleration and jerk limits inside [`LIMIT_RANGE`].
pub fn check_joint_envelope(limits: &JointLimits) -> Result<()> {
    let fields = joint_fields(limits);
    let mut found = Found::first();
    for j in 0..limits.range_lo.len() {
        let (lo, hi) = (limits.range_lo[j], limits.range_hi[j]);
        if lo.abs().max(hi.abs()) > MAX_ANGLE_RAD {
            return Err(PlanError::invalid_at(j, format!("joint {j}: the range [{lo}, {hi}] rad is outside the numeric envelope (|angle| <= {MAX_ANGLE_RAD:e} rad)")));
        }
        for (name, v, unit) in &fields[2..] {
            limit(&mut found, Some(j), &format!("{name}[{j}] (joint {j})"), v[j], unit, &LIMIT_RANGE);
        }
    }
    found.into_result()
}

/// The per-joint vectors of `limits` with their names and units (ranges first).
fn joint_fields(limits: &JointLimits) -> Vec<(&'static str, &Vec<f64>, &'static str)> {
    let mut fields = vec![("range_lo", &limits.range_lo, "rad"), ("range_hi", &limits.range_hi, "rad"), ("v_max", &limits.v_max, "rad/s"), ("a_max", &limits.a_max, "rad/s²")];
    if let Some(j) = &limits.j_max {
        fields.push(("j_max", j, "rad/s³"));
    }
    fields
}

/// The problems found so far; `first_only` stops the scan at the first.
struct Found {
    problems: Vec<Problem>,
    first_only: bool,
}

impl Found {
    fn all() -> Self {
        Found { problems: Vec::new(), first_only: false }
    }

    fn first() -> Self {
        Found { problems: Vec::new(), first_only: true }
    }

    fn add(&mut self, kind: ProblemKind, error: PlanError) {
        if !self.done() {
            self.problems.push(Problem { kind, error });
        }
    }

    fn invalid(&mut self, kind: ProblemKind, index: Option<usize>, message: String) {
        self.add(kind, PlanError::InvalidInput { message, index });
    }

    /// Nothing more is wanted.
    fn done(&self) -> bool {
        self.first_only && !self.problems.is_empty()
    }

    fn into_result(mut self) -> Result<()> {
        match self.problems.drain(..).next() {
            Some(p) => Err(p.error),
            None => Ok(()),
        }
    }
}

fn kind_of(e: &PlanError) -> ProblemKind {
    match e {
        PlanError::UnreachablePoint { .. } => ProblemKind::Unreachable,
        PlanError::JointRange { .. } => ProblemKind::JointRange,
        PlanError::Singularity { .. } => ProblemKind::Singular,
        PlanError::InvalidInput { .. } | PlanError::Internal { .. } => ProblemKind::Argument,
    }
}

/// A limit `name` (element `index` of a vector, if any): finite, > 0, inside `range`.
fn limit(found: &mut Found, index: Option<usize>, name: &str, value: f64, unit: &str, range: &RangeInclusive<f64>) {
    if !value.is_finite() {
        found.invalid(ProblemKind::NonFinite, index, format!("{name} must be a finite number > 0 ({unit}), got {value}"));
    } else if value <= 0.0 {
        found.invalid(ProblemKind::Limit, index, format!("{name} must be a finite number > 0 ({unit}), got {value}"));
    } else if !range.contains(&value) {
        found.invalid(
            ProblemKind::Envelope,
            index,
            format!("{name} = {value:e} {unit} is outside the numeric envelope [{:e}, {:e}] {unit}", range.start(), range.end()),
        );
    }
}

/// An option that must be finite and > 0 (dimensionless unless named).
fn option(found: &mut Found, name: &str, value: f64) {
    if !(value.is_finite() && value > 0.0) {
        found.invalid(ProblemKind::Argument, None, format!("{name} must be a finite number > 0, got {value}"));
    }
}

fn scan_request(points: &[Point], robot: &Robot, opts: &PlanOptions, found: &mut Found) {
    let limits_ok = scan_options(opts, robot.dof(), found);
    if found.done() {
        return;
    }
    let Some(length) = scan_points(points, found) else { return };
    if limits_ok {
        scan_length(&length, opts, found);
    }
    for (i, p) in points.iter().enumerate() {
        if found.done() {
            return;
        }
        if point_error(i, p).is_none() {
            if let Some(e) = robot.reach_error(i, p, &opts.ik) {
                found.add(ProblemKind::Unreachable, e);
            }
        }
    }
}

/// The options' checks; true if the limits that bound the duration and point count are valid.
fn scan_options(opts: &PlanOptions, dof: usize, found: &mut Found) -> bool {
    let before = found.problems.len();
    limit(found, None, "v_max", opts.v_max, "mm/s", &LIMIT_RANGE);
    limit(found, None, "a_max", opts.a_max, "mm/s²", &LIMIT_RANGE);
    if let Some(j) = opts.j_max {
        limit(found, None, "j_max", j, "mm/s³", &LIMIT_RANGE);
    }
    if let Some(l) = opts.l_step {
        limit(found, None, "l_step", l, "mm", &(MIN_L_STEP_MM..=f64::MAX));
    }
    let limits_ok = found.problems.len() == before;
    if let Some(jj) = &opts.joint_j_max {
        if jj.len() != dof {
            found.invalid(ProblemKind::Argument, None, format!("joint_j_max has {} values, the robot has {dof} joints", jj.len()));
        } else {
            for (j, &x) in jj.iter().enumerate() {
                limit(found, Some(j), &format!("joint_j_max[{j}]"), x, "rad/s³", &LIMIT_RANGE);
            }
        }
    }
    let t = &opts.timing;
    for (name, v) in [
        ("timing.corner_k", t.corner_k),
        ("timing.corner_factor", t.corner_factor),
        ("timing.reversal_k", t.reversal_k),
        ("timing.curvature_share", t.curvature_share),
        ("timing.accel_share", t.accel_share),
    ] {
        option(found, name, v);
    }
    if t.curvature_samples == 0 {
        found.invalid(ProblemKind::Argument, None, "timing.curvature_samples must be at least 1".into());
    }
    option(found, "repair_share", opts.repair_share);
    if opts.repair_share > 1.0 {
        found.invalid(ProblemKind::Argument, None, format!("repair_share must be at most 1, got {}", opts.repair_share));
    }
    if !(opts.repair_threshold.is_finite() && opts.repair_threshold >= 1.0) {
        found.invalid(ProblemKind::Argument, None, format!("repair_threshold must be a finite number >= 1, got {}", opts.repair_threshold));
    }
    for r in [opts.ik.validate(), opts.certify.validate()] {
        if let Err(e) = r {
            found.add(ProblemKind::Argument, e);
        }
    }
    limits_ok
}

/// Point `i` not finite or outside the envelope: its problem.
fn point_error(i: usize, p: &Point) -> Option<(ProblemKind, String)> {
    const AXES: [&str; 3] = ["x", "y", "z"];
    if let Some(k) = p.iter().position(|c| !c.is_finite()) {
        return Some((ProblemKind::NonFinite, format!("point {i} has a non-finite coordinate {} = {}", AXES[k], p[k])));
    }
    let k = p.iter().position(|c| c.abs() > MAX_COORD_MM)?;
    Some((
        ProblemKind::Envelope,
        format!("point {i} has {} = {:e} mm, outside the numeric envelope (|coordinate| <= {MAX_COORD_MM:e} mm)", AXES[k], p[k]),
    ))
}

/// The point checks; `None` if the path cannot be measured (empty or too few valid distinct
/// points), else the lengths of the segments between consecutive distinct valid points.
fn scan_points(points: &[Point], found: &mut Found) -> Option<Vec<f64>> {
    if points.is_empty() {
        found.invalid(ProblemKind::TooFewPoints, None, "the path is empty: give at least two distinct points".into());
        return None;
    }
    let mut lengths = Vec::new();
    let mut last: Option<Point> = None;
    let mut all_valid = true;
    for (i, p) in points.iter().enumerate() {
        if let Some((kind, message)) = point_error(i, p) {
            all_valid = false;
            found.invalid(kind, Some(i), message);
            if found.done() {
                return None;
            }
            continue;
        }
        match last {
            None => last = Some(*p),
            Some(q) => {
                let l = distance(&q, p);
                if l > DUPLICATE_MM {
                    lengths.push(l);
                    last = Some(*p);
                }
            }
        }
    }
    if lengths.is_empty() {
        let which = if all_valid { "" } else { " valid" };
        let message = match points.len() {
            1 => "the path has 1 point: give at least two distinct points (fewer than two distinct ones)".to_string(),
            n => format!("the path has {n} points but fewer than two distinct{which} ones (points closer than {DUPLICATE_MM} mm are one point)"),
        };
        found.invalid(ProblemKind::TooFewPoints, None, message);
        return None;
    }
    Some(lengths)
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
    point_count(found, lengths, opts.l_step.unwrap_or(MAX_PIECE_MM));
}

/// The points a path of segments `lengths` is cut into with pieces of at most `hmax` mm (the
/// distinct points plus the linear ones) against [`MAX_PLANNED_POINTS`].
fn point_count(found: &mut Found, lengths: &[f64], hmax: f64) {
    let planned = 1.0 + lengths.iter().map(|l| (l / hmax).ceil()).sum::<f64>();
    if planned > MAX_PLANNED_POINTS {
        let total: f64 = lengths.iter().sum();
        found.invalid(
            ProblemKind::Envelope,
            None,
            format!(
                "the path ({total:.6e} mm, pieces of at most {hmax} mm) would be planned through about {planned:.3e} points, more than the numeric envelope's {MAX_PLANNED_POINTS:e}; give a larger l_step"
            ),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::path::reference_path;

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
        opts.repair_share = 1.5;
        opts.ik.max_iterations = 0;
        let p = problems(&pts, &arm(), &opts);
        assert_eq!(kinds(&p), vec![(NonFinite, None), (Envelope, None), (Limit, Some(1)), (NonFinite, Some(3)), (Argument, None), (Argument, None)]);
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
        assert!(check_joint_limits(&lim, 2).is_ok());
        let e = check_joint_envelope(&lim).unwrap_err();
        assert!(e.index() == Some(1) && e.message().contains("j_max[1]") && e.message().contains("envelope"), "{e}");
        lim.j_max = None;
        lim.range_hi[0] = 1e4;
        assert_eq!(check_joint_envelope(&lim).unwrap_err().index(), Some(0));
        lim.v_max[1] = -1.0;
        assert_eq!(check_joint_limits(&lim, 2).unwrap_err().index(), Some(1));
        assert!(check_transform("tool", &Isometry3::translation(0.0, 2e5, 0.0)).is_err());
        assert!(check_transform("tool", &Isometry3::translation(0.0, f64::NAN, 0.0)).is_err());
    }
}
