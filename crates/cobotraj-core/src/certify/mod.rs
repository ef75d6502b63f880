//! Stage 6: certification (beyond the paper: construct, then verify; `docs/pages/certificate.md`).
//!
//! Interpolating splines overshoot between their data points, so nothing the fit produced is
//! trusted: [`certify`] checks the time-scaled trajectory `q(t) = S(t / s)` against every limit
//! and says, per polynomial span, which limit it breaks and by how much, so that the repair can
//! slow down only where it must.
//!
//! ```text
//!  span [t_i, t_(i+1)] of S ──► joint limits: EXACT extrema          ──► Peak per (span, kind, joint)
//!                          │     roots of S', S'', S''' (, S'''')        ratio = |value| / limit
//!                          │     + span ends, values by B-spline eval
//!                          └──► tool limits: ENCLOSED                ──► Peak per (span, kind)
//!                                Bézier hull of the exact jets           ratio = bound / limit
//!                                + remainder R B_(k+4) h⁴ / 384            + ENCLOSURE_ROUNDING
//! ```
//!
//! * **Time scale.** `s >= 1` stretches time: `qd = S'/s`, `qdd = S''/s^2`, `qddd = S'''/s^3`
//!   (the global scale of the repair, [`crate::repair`]). Every time in a [`Peak`] is scaled time `s t`
//!   for the spline's time `t`.
//! * **Joint range, velocity, acceleration, jerk: exact.** On each span `S` is a quintic; the
//!   extremum of `|S^(r)|` is at a span end or at a sign change of `S^(r+1)`. The roots of the
//!   chain `S'''' → S''' → S'' → S'` are isolated level by level ([`roots`]), in the span's
//!   monomial form, and the values at those candidate times are then taken from the B-spline
//!   evaluation (the monomial form can cancel badly on ringing spans; the B-spline form does
//!   not). All derivatives are evaluated at the union of every column's candidates: a superset of
//!   the span's points that contains every extremum, so the maximum over it is still exact.
//! * **Tool speed, acceleration, jerk and the path deviation: enclosed.** On every span an
//!   upper bound that is provably not below the true maximum over the span ([`tool`]): the
//!   tool's exact jets (position to snap, [`Robot::tool_jet`]) at the ends of each interval, the
//!   Bernstein hull of the cubic Hermite curve through them, and a remainder from a bound of the
//!   next four derivatives over the span. Intervals are bisected where a bound matters and is
//!   not yet within [`ENCLOSURE_GAP`](crate::tolerances::ENCLOSURE_GAP) of the values at their
//!   ends. The tool jerk is `p'''` of the jet (`J q''' + 2 J' q'' + J'' q'`), exactly.
//! * **Scaling.** Every bound is homogeneous in the time scale (a quantity of order `k` and its
//!   remainder both divide by `s^k`), so the certificate of the same spline stretched by `s` is
//!   this one's ratios over `s^k`: [`Certificate::time_scaled`], exact.
//!
//! Cost `O(spans + jets)`: spans are processed in chunks whose derivative buffers are reused;
//! a long smooth span takes one interval, and intervals are bisected only near a binding limit.
//!
//! | file | what |
//! |---|---|
//! | `mod.rs` | the limits, peaks and certificate; [`certify`] splits long splines into parallel parts and merges their tallies |
//! | `joint.rs` | the exact joint pass: extrema of every span from the roots of the next derivative |
//! | `roots.rs` | real roots of the span polynomials on `[0, 1]` |
//! | `tool.rs` | the enclosed tool pass: speed, acceleration, jerk and deviation bounds per span |

mod joint;
mod roots;
#[cfg(test)]
mod tests;
mod tool;

use crate::bspline::QuinticSpline;
use crate::error::{PlanError, Result};
use crate::kinematics::{JointLimits, Robot};
use crate::path::{deviation_near, Point};
use crate::tolerances::PARALLEL_MIN_SPANS;
use nalgebra::UnitQuaternion;
use std::sync::Arc;
use joint::joint_pass;
use rayon::prelude::*;
use tool::{ToolPass, FLOOR_BLOCK_SPANS};

/// `1 / r!`, `r = 0..5`: Taylor and monomial coefficients from derivatives.
const INV_FACT: [f64; 6] = [1.0, 1.0, 0.5, 1.0 / 6.0, 1.0 / 24.0, 1.0 / 120.0];

/// The limits a trajectory is certified against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LimitKind {
    JointRange,
    JointVelocity,
    JointAcceleration,
    JointJerk,
    ToolSpeed,
    ToolAcceleration,
    ToolJerk,
    /// The tool's distance from the path polyline against the path tolerance.
    PathDeviation,
    /// The norm of the tool's angular velocity, rad/s.
    ToolAngularSpeed,
    /// The norm of the tool's angular acceleration, rad/s².
    ToolAngularAcceleration,
    /// The angle (rad) between the tool's orientation and the path's, against the orientation
    /// tolerance.
    OrientationDeviation,
}

/// Number of [`LimitKind`]s: the length of [`Certificate::max_ratio`] and [`Certificate::worst`].
pub const N_LIMIT_KINDS: usize = 11;

impl LimitKind {
    /// Every kind, in index order (`kind as usize`).
    pub const ALL: [LimitKind; N_LIMIT_KINDS] = [
        LimitKind::JointRange,
        LimitKind::JointVelocity,
        LimitKind::JointAcceleration,
        LimitKind::JointJerk,
        LimitKind::ToolSpeed,
        LimitKind::ToolAcceleration,
        LimitKind::ToolJerk,
        LimitKind::PathDeviation,
        LimitKind::ToolAngularSpeed,
        LimitKind::ToolAngularAcceleration,
        LimitKind::OrientationDeviation,
    ];

    /// The snake-case name (`"joint_range"`, .. , `"tool_jerk"`), as reports and Python use it.
    pub fn name(&self) -> &'static str {
        match self {
            LimitKind::JointRange => "joint_range",
            LimitKind::JointVelocity => "joint_velocity",
            LimitKind::JointAcceleration => "joint_acceleration",
            LimitKind::JointJerk => "joint_jerk",
            LimitKind::ToolSpeed => "tool_speed",
            LimitKind::ToolAcceleration => "tool_acceleration",
            LimitKind::ToolJerk => "tool_jerk",
            LimitKind::PathDeviation => "path_deviation",
            LimitKind::ToolAngularSpeed => "tool_angular_speed",
            LimitKind::ToolAngularAcceleration => "tool_angular_acceleration",
            LimitKind::OrientationDeviation => "orientation_deviation",
        }
    }

    /// A limit of the tool (enclosed) rather than of a joint (exact).
    pub fn is_tool(&self) -> bool {
        !matches!(self, LimitKind::JointRange | LimitKind::JointVelocity | LimitKind::JointAcceleration | LimitKind::JointJerk)
    }

    /// A tolerance on where the tool goes (the path's or the orientation's), which shorter
    /// pieces meet rather than time.
    pub fn is_tolerance(&self) -> bool {
        matches!(self, LimitKind::PathDeviation | LimitKind::OrientationDeviation)
    }

    /// The power of the time scale that divides this limit's ratio when the time axis is
    /// stretched by `s` (`q(t/s)`): 0 for the range and the path deviation (where the tool
    /// goes), 1 for speeds, 2 for accelerations, 3 for jerks. For the tool too: `J q̇` scales as
    /// `1/s`, `J q̈ + J̇ q̇` as `1/s²`.
    pub fn time_order(&self) -> i32 {
        match self {
            LimitKind::JointRange | LimitKind::PathDeviation | LimitKind::OrientationDeviation => 0,
            LimitKind::JointVelocity | LimitKind::ToolSpeed | LimitKind::ToolAngularSpeed => 1,
            LimitKind::JointAcceleration | LimitKind::ToolAcceleration | LimitKind::ToolAngularAcceleration => 2,
            LimitKind::JointJerk | LimitKind::ToolJerk => 3,
        }
    }
}

/// Joint limits (range rad, velocity rad/s, acceleration rad/s², optional jerk rad/s³ from
/// `joint.j_max`) and tool limits: speed mm/s, acceleration mm/s², optional jerk mm/s³,
/// optional angular speed rad/s and angular acceleration rad/s², and optionally the corridor
/// around the path the tool must stay in and the orientations it must keep. A tool limit of
/// `f64::INFINITY` means none (its ratio is then 0).
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    pub joint: JointLimits,
    pub tool_v_max: f64,
    pub tool_a_max: f64,
    pub tool_j_max: Option<f64>,
    pub tool_w_max: Option<f64>,
    pub tool_alpha_max: Option<f64>,
    pub corridor: Option<Arc<Corridor>>,
    pub orientation: Option<Arc<OrientationCorridor>>,
}

/// The orientation tolerance: the tool's orientation stays within `tolerance` (rad) of the
/// path's, which turns from `rotations[k]` to `rotations[k + 1]` along segment `k` of the
/// polyline `points` (mm) on the geodesic (slerp) in proportion to the distance along it
/// ([`crate::orientation`]). A sample of span `k` is measured against the orientation of
/// segment `k` at its position's projection onto the segment (clamped to the segment): an
/// orientation on the path's, so the angle to it bounds the distance from the path's
/// orientations from above.
#[derive(Debug, Clone, PartialEq)]
pub struct OrientationCorridor {
    pub points: Vec<Point>,
    pub rotations: Vec<UnitQuaternion<f64>>,
    pub tolerance: f64,
}

/// The path tolerance: the tool stays within `tolerance` (mm) of the polyline through `points`
/// (mm), whose segment `k` is followed by the spline's span `k`. A sample of span `k` is
/// measured against segments `k - 1 ..= k + 1` only: the distance to a subset of the segments
/// is never below the distance to the whole polyline, so the certified deviation bounds the
/// true one from above. `slack` (mm) is added to every distance: the input polyline may be
/// that far from this one (its absorbed points, `Polyline::absorbing`), so the sum bounds the
/// distance from the input's.
#[derive(Debug, Clone, PartialEq)]
pub struct Corridor {
    pub points: Vec<Point>,
    pub tolerance: f64,
    pub slack: f64,
}

impl Corridor {
    /// The upper bound (above) of the distance (mm) of `x` from the polyline, for a sample of
    /// span `span`.
    #[inline]
    pub fn deviation(&self, span: usize, x: &Point) -> f64 {
        deviation_near(&self.points, span, x) + self.slack
    }
}

impl Limits {
    /// The limits of a trajectory on `robot`: its joint limits, with `joint_j_max` (rad/s³) as
    /// their jerk limits if given, and the tool's speed (mm/s), acceleration (mm/s²) and jerk
    /// (mm/s³) limits.
    pub fn new(robot: &Robot, joint_j_max: Option<&[f64]>, tool_v_max: f64, tool_a_max: f64, tool_j_max: Option<f64>) -> Limits {
        Limits {
            joint: robot.limits().with_jerk(joint_j_max),
            tool_v_max,
            tool_a_max,
            tool_j_max,
            tool_w_max: None,
            tool_alpha_max: None,
            corridor: None,
            orientation: None,
        }
    }

    /// These limits with the tool's angular speed (rad/s) and acceleration (rad/s²) limited.
    pub fn with_angular(self, w_max: Option<f64>, alpha_max: Option<f64>) -> Limits {
        Limits { tool_w_max: w_max, tool_alpha_max: alpha_max, ..self }
    }

    /// These limits with the tool held within `tolerance` (rad) of the orientations
    /// `rotations`, one per point of the polyline `points` (mm).
    pub fn with_orientation(self, points: Vec<Point>, rotations: Vec<UnitQuaternion<f64>>, tolerance: f64) -> Limits {
        Limits { orientation: Some(Arc::new(OrientationCorridor { points, rotations, tolerance })), ..self }
    }

    /// These limits with the tool held within `tolerance` (mm) of a polyline at most `slack`
    /// (mm) from the polyline `points`.
    pub fn with_corridor(self, points: Vec<Point>, tolerance: f64, slack: f64) -> Limits {
        Limits { corridor: Some(Arc::new(Corridor { points, tolerance, slack })), ..self }
    }
}

/// The worst point of one limit on one span (or overall).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    pub kind: LimitKind,
    /// The joint, for joint limits; `None` for tool limits.
    pub joint: Option<usize>,
    /// The span `[t_span, t_(span+1)]` of the spline.
    pub span: usize,
    /// Scaled time (s) of the extremum (tool limits: of the worst sample).
    pub time: f64,
    /// `|value| / limit` (joint range: `|q - mid| / (half-width + RANGE_SLACK_RAD)`; tool limits:
    /// the enclosure's bound over the limit plus `ENCLOSURE_ROUNDING`); ≤ 1 is within the limit.
    pub ratio: f64,
}

/// What [`certify`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct Certificate {
    /// Largest ratio of each limit (index `kind as usize`); 0 for an absent limit.
    pub max_ratio: [f64; N_LIMIT_KINDS],
    /// Where each largest ratio is; `None` for an absent limit (no jerk limit given). For a tool
    /// limit the time is that of the interval end with the larger value.
    pub worst: [Option<Peak>; N_LIMIT_KINDS],
    /// One peak per (span, kind, joint) whose ratio exceeds 1, the worst of that span, sorted by
    /// span, then kind, then joint.
    pub violations: Vec<Peak>,
    /// No violation: every ratio ≤ 1.
    pub ok: bool,
}

impl Certificate {
    /// The certificate of the same spline with its time axis stretched by `s ≥ 1`, derived
    /// without certifying again: every ratio is divided by `s^time_order`, every time multiplied
    /// by `s`. Exact for the joint limits (certified per span) and for the tool enclosures (each
    /// bound and its remainder are homogeneous of that order in the time scale; the rounding
    /// allowance only shrinks with it).
    pub fn time_scaled(&self, s: f64) -> Certificate {
        let scale = |p: &Peak| {
            let f = s.powi(p.kind.time_order());
            Peak { time: p.time * s, ratio: p.ratio / f, ..*p }
        };
        let worst = std::array::from_fn(|k| self.worst[k].as_ref().map(scale));
        let violations: Vec<Peak> = self.violations.iter().map(scale).filter(|p| p.ratio > 1.0).collect();
        Certificate {
            max_ratio: std::array::from_fn(|k| self.worst[k].as_ref().map_or(0.0, |p| scale(p).ratio)),
            worst,
            ok: violations.is_empty(),
            violations,
        }
    }
}

/// Certify `q(t) = spline(t / time_scale)` on `robot` against `limits` (module docs).
///
/// Errors: [`PlanError::InvalidInput`] for a time scale that is not finite or below 1, a robot
/// whose number of joints differs from the spline's columns, or invalid limits;
/// [`PlanError::Internal`] if any value turns out not finite (the certificate never holds a NaN).
pub fn certify(spline: &QuinticSpline, time_scale: f64, robot: &Robot, limits: &Limits) -> Result<Certificate> {
    check_certifiable(spline, time_scale, robot, limits)?;
    let n = spline.n_spans();
    // Long splines in contiguous parts of whole floor blocks, one per thread of the current
    // rayon pool (one thread: one part, as inside a serial batch); every block is certified on
    // its own, so that the certificate is the same however many parts there are.
    let parts = rayon::current_num_threads().min(n / PARALLEL_MIN_SPANS).max(1);
    let block = FLOOR_BLOCK_SPANS;
    let cut: Vec<usize> = (0..=parts).map(|k| if k == parts { n } else { (k * n / parts + block / 2) / block * block }).collect();
    let tallies = (0..parts)
        .into_par_iter()
        .map(|k| {
            let mut tally = Tally::new();
            let mut tool = ToolPass::new(spline, time_scale, robot, limits);
            joint_pass(spline, time_scale, &limits.joint, &mut tool, &mut tally, cut[k]..cut[k + 1])?;
            Ok(tally)
        })
        .collect::<Result<Vec<Tally>>>()?;
    tallies.into_iter().reduce(Tally::merge).expect("at least one part").finish()
}

/// Every check [`certify`] makes before it evaluates anything: the limits and the robot against
/// the spline. A trajectory rebuilt from parts runs them at once and certifies later, on first
/// use.
pub fn check_certifiable(spline: &QuinticSpline, time_scale: f64, robot: &Robot, limits: &Limits) -> Result<()> {
    if !(time_scale.is_finite() && time_scale >= 1.0) {
        return Err(PlanError::invalid(format!("time_scale must be a finite number >= 1, got {time_scale}")));
    }
    if robot.dof() != spline.columns() {
        return Err(PlanError::invalid(format!(
            "the robot has {} joints, the spline {} columns",
            robot.dof(),
            spline.columns()
        )));
    }
    limits.joint.validate(robot.dof())?;
    let tool = [
        ("tool_v_max", Some(limits.tool_v_max)),
        ("tool_a_max", Some(limits.tool_a_max)),
        ("tool_j_max", limits.tool_j_max),
        ("w_max", limits.tool_w_max),
        ("alpha_max", limits.tool_alpha_max),
    ];
    if let Some(o) = &limits.orientation {
        if !(o.tolerance.is_finite() && o.tolerance > 0.0) {
            return Err(PlanError::invalid(format!("the orientation tolerance must be a finite number > 0 (rad), got {}", o.tolerance)));
        }
        if o.points.len() != spline.n_spans() + 1 || o.rotations.len() != o.points.len() {
            return Err(PlanError::invalid(format!(
                "the orientation corridor has {} points and {} orientations, the spline {} spans",
                o.points.len(),
                o.rotations.len(),
                spline.n_spans()
            )));
        }
    }
    if let Some(c) = &limits.corridor {
        if !(c.tolerance.is_finite() && c.tolerance > 0.0) {
            return Err(PlanError::invalid(format!("the path tolerance must be a finite number > 0 (mm), got {}", c.tolerance)));
        }
        if !(c.slack >= 0.0 && c.slack < c.tolerance) {
            return Err(PlanError::invalid(format!("the corridor's slack must be >= 0 and below the tolerance {} mm, got {}", c.tolerance, c.slack)));
        }
        if c.points.len() != spline.n_spans() + 1 {
            return Err(PlanError::invalid(format!(
                "the corridor's polyline has {} points, the spline {} spans",
                c.points.len(),
                spline.n_spans()
            )));
        }
    }
    for (name, value) in tool {
        if let Some(v) = value {
            if v.is_nan() || v <= 0.0 {
                return Err(PlanError::invalid(format!("{name} must be > 0 (inf for none), got {v}")));
            }
        }
    }
    Ok(())
}

/// The running result: the overall worst peak of each kind and the violations.
pub(super) struct Tally {
    worst: [Option<Peak>; N_LIMIT_KINDS],
    violations: Vec<Peak>,
    /// A ratio was NaN (kept to the end so that the hot loops stay branch-light).
    nan: bool,
}

impl Tally {
    /// Every present limit is offered once per span (and there is at least one span), so
    /// `worst` ends `Some` exactly for the present limits.
    fn new() -> Self {
        Tally { worst: [None; N_LIMIT_KINDS], violations: Vec::new(), nan: false }
    }

    /// The worst ratio of `kind` so far (`-inf` before the first).
    pub(super) fn worst_ratio(&self, kind: LimitKind) -> f64 {
        self.worst[kind as usize].map_or(f64::NEG_INFINITY, |w| w.ratio)
    }

    /// The worst peak of one (span, kind, joint).
    pub(super) fn offer(&mut self, peak: Peak) {
        if peak.ratio.is_nan() {
            self.nan = true;
            return;
        }
        if peak.ratio > 1.0 {
            self.violations.push(peak);
        }
        let w = &mut self.worst[peak.kind as usize];
        if w.is_none_or(|w| peak.ratio > w.ratio) {
            *w = Some(peak);
        }
    }

    /// The tally of two parts (disjoint spans): the larger worst peak, every violation.
    fn merge(mut self, other: Tally) -> Tally {
        self.nan |= other.nan;
        for (w, o) in self.worst.iter_mut().zip(other.worst) {
            if let Some(o) = o {
                if w.is_none_or(|w| o.ratio > w.ratio) {
                    *w = Some(o);
                }
            }
        }
        self.violations.extend(other.violations);
        self
    }

    fn finish(mut self) -> Result<Certificate> {
        if self.nan {
            return Err(PlanError::internal("certify: a limit ratio is NaN"));
        }
        self.violations.sort_by_key(|p| (p.span, p.kind as usize, p.joint));
        let max_ratio = std::array::from_fn(|k| self.worst[k].map_or(0.0, |p| p.ratio));
        Ok(Certificate {
            max_ratio,
            worst: self.worst,
            ok: self.violations.is_empty(),
            violations: self.violations,
        })
    }
}
