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
//!                          └──► tool limits: dense samples (ends incl.)
//!                                |J qd|, |J qdd + Jdot qd| (, jerk)
//!                                × (1 + tool_margin)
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
//! * **Tool speed, acceleration, jerk: sampled.** Per span at least `min_samples_per_span`
//!   uniform samples, both ends included, no more than `max_sample_dt` (scaled time) apart. At a
//!   sample that is a local maximum the parabola through it and its two neighbours gives the
//!   peak between them (third-order accurate, no extra evaluations; also across a breakpoint,
//!   where the sharp corners put their peaks), and the reported
//!   ratio is that maximum over the limit times `1 + tool_margin`: with the margin, an
//!   independent 10 kHz check finds nothing above a certified 1 (the tests check it).
//! * **Tool jerk** is the central difference of the exact tool acceleration `J qdd + Jdot qd`
//!   with the step [`JERK_FD_REL`] times the span's length; the shifted joint states are the
//!   span's own quintic, Taylor-expanded exactly from its derivatives 0..5.
//!
//! Cost `O(spans + samples)`: spans are processed in chunks whose buffers are reused, and the
//! kinematics run on whole chunks of samples.
//!
//! | file | what |
//! |---|---|
//! | `mod.rs` | the limits, options, peaks and certificate; [`certify`] splits long splines into parallel parts and merges their tallies |
//! | `joint.rs` | the exact joint pass: extrema of every span from the roots of the next derivative |
//! | `roots.rs` | real roots of the span polynomials on `[0, 1]` |
//! | `tool.rs` | the sampled tool pass: speed, acceleration and jerk norms with the parabolic peak |

mod joint;
mod roots;
#[cfg(test)]
mod tests;
mod tool;

use crate::bspline::QuinticSpline;
use crate::checks::check_non_negative;
use crate::error::{PlanError, Result};
use crate::kinematics::{JointLimits, Robot};
use crate::path::{deviation_near, Point};
use std::sync::Arc;
use crate::tolerances::{MAX_SAMPLE_DT_S, MAX_TOOL_SAMPLES, MIN_SAMPLES_PER_SPAN, TOOL_MARGIN};
use joint::joint_pass;
use rayon::prelude::*;
use tool::ToolPass;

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
}

/// Number of [`LimitKind`]s: the length of [`Certificate::max_ratio`] and [`Certificate::worst`].
pub const N_LIMIT_KINDS: usize = 8;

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
        }
    }

    /// The power of the time scale that divides this limit's ratio when the time axis is
    /// stretched by `s` (`q(t/s)`): 0 for the range and the path deviation (where the tool
    /// goes), 1 for speeds, 2 for accelerations, 3 for jerks. For the tool too: `J q̇` scales as
    /// `1/s`, `J q̈ + J̇ q̇` as `1/s²`.
    pub fn time_order(&self) -> i32 {
        match self {
            LimitKind::JointRange | LimitKind::PathDeviation => 0,
            LimitKind::JointVelocity | LimitKind::ToolSpeed => 1,
            LimitKind::JointAcceleration | LimitKind::ToolAcceleration => 2,
            LimitKind::JointJerk | LimitKind::ToolJerk => 3,
        }
    }
}

/// Joint limits (range rad, velocity rad/s, acceleration rad/s², optional jerk rad/s³ from
/// `joint.j_max`) and tool limits: speed mm/s, acceleration mm/s², optional jerk mm/s³, and
/// optionally the corridor around the path the tool must stay in. A tool limit of
/// `f64::INFINITY` means none (its ratio is then 0).
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    pub joint: JointLimits,
    pub tool_v_max: f64,
    pub tool_a_max: f64,
    pub tool_j_max: Option<f64>,
    pub corridor: Option<Arc<Corridor>>,
}

/// The path tolerance: the tool stays within `tolerance` (mm) of the polyline through `points`
/// (mm), whose segment `k` is followed by the spline's span `k`. A sample of span `k` is
/// measured against segments `k - 1 ..= k + 1` only: the distance to a subset of the segments
/// is never below the distance to the whole polyline, so the certified deviation bounds the
/// true one from above.
#[derive(Debug, Clone, PartialEq)]
pub struct Corridor {
    pub points: Vec<Point>,
    pub tolerance: f64,
}

impl Corridor {
    /// The upper bound (above) of the distance (mm) of `x` from the polyline, for a sample of
    /// span `span`.
    #[inline]
    pub fn deviation(&self, span: usize, x: &Point) -> f64 {
        deviation_near(&self.points, span, x)
    }
}

impl Limits {
    /// The limits of a trajectory on `robot`: its joint limits, with `joint_j_max` (rad/s³) as
    /// their jerk limits if given, and the tool's speed (mm/s), acceleration (mm/s²) and jerk
    /// (mm/s³) limits.
    pub fn new(robot: &Robot, joint_j_max: Option<&[f64]>, tool_v_max: f64, tool_a_max: f64, tool_j_max: Option<f64>) -> Limits {
        Limits { joint: robot.limits().with_jerk(joint_j_max), tool_v_max, tool_a_max, tool_j_max, corridor: None }
    }

    /// These limits with the tool held within `tolerance` (mm) of the polyline `points`.
    pub fn with_corridor(self, points: Vec<Point>, tolerance: f64) -> Limits {
        Limits { corridor: Some(Arc::new(Corridor { points, tolerance })), ..self }
    }
}

/// How the tool limits are sampled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CertifyOptions {
    /// Relative safety margin on the sampled tool maxima (dimensionless, ≥ 0).
    pub tool_margin: f64,
    /// Largest time between tool samples inside a span (s, scaled time; `inf`: only
    /// `min_samples_per_span`).
    pub max_sample_dt: f64,
    /// Fewest tool samples per span, both ends included (≥ 2), however short the span: the
    /// parabolic peak estimate is accurate to a fraction of the span, not of a fixed time
    /// (see [`MIN_SAMPLES_PER_SPAN`]).
    pub min_samples_per_span: usize,
}

impl Default for CertifyOptions {
    /// 1 ms between samples, at least [`MIN_SAMPLES_PER_SPAN`] (24) per span however short, with the parabolic peak estimate at every local maximum and the
    /// 0.1 % margin. Measured: on a hypothesis path (fine 0.05 mm arcs at 31 mm/s) a 5 ms-wide
    /// acceleration bump inside an 11 ms span was under-read by 0.3 % at 2 ms spacing
    /// (certified 0.9991, a 100 kHz check found 1.0011); at 1 ms and at 0.5 ms the same spline
    /// reads 1.0021 (with the margin), i.e. caught. On the reference path 2 ms matched a 10 kHz
    /// check to 2.4e-5, so 1 ms leaves room.
    fn default() -> Self {
        CertifyOptions { tool_margin: TOOL_MARGIN, max_sample_dt: MAX_SAMPLE_DT_S, min_samples_per_span: MIN_SAMPLES_PER_SPAN }
    }
}

impl CertifyOptions {
    pub fn validate(&self) -> Result<()> {
        check_non_negative("tool_margin", self.tool_margin)?;
        if self.max_sample_dt.is_nan() || self.max_sample_dt <= 0.0 {
            return Err(PlanError::invalid(format!(
                "max_sample_dt must be > 0 (s; inf allowed), got {}",
                self.max_sample_dt
            )));
        }
        if self.min_samples_per_span < 2 {
            return Err(PlanError::invalid(format!(
                "min_samples_per_span must be at least 2 (both span ends), got {}",
                self.min_samples_per_span
            )));
        }
        Ok(())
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
    /// `|value| / limit` (joint range: `|q - mid| / (half-width + RANGE_SLACK_RAD)`; tool limits times
    /// `1 + tool_margin`); ≤ 1 is within the limit.
    pub ratio: f64,
}

/// What [`certify`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct Certificate {
    /// Largest ratio of each limit (index `kind as usize`); 0 for an absent limit.
    pub max_ratio: [f64; N_LIMIT_KINDS],
    /// Where each largest ratio is; `None` for an absent limit (no jerk limit given).
    pub worst: [Option<Peak>; N_LIMIT_KINDS],
    /// One peak per (span, kind, joint) whose ratio exceeds 1, the worst of that span, sorted by
    /// span, then kind, then joint.
    pub violations: Vec<Peak>,
    /// No violation: every ratio ≤ 1.
    pub ok: bool,
}

impl Certificate {
    /// The certificate of the same spline with its time axis stretched by `s ≥ 1`, derived
    /// without sampling again: every ratio is divided by `s^time_order`, every time multiplied
    /// by `s`. Exact for the joint limits (certified per span); for the tool limits the samples
    /// keep their places on the curve and end `s` times further apart in time, so a certificate
    /// sampled at `max_sample_dt / s` stands for one sampled at `max_sample_dt`.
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
/// whose number of joints differs from the spline's columns, invalid limits or options, or a
/// sampling that would exceed [`MAX_TOOL_SAMPLES`]; [`PlanError::Internal`] if any value turns
/// out not finite (the certificate never holds a NaN).
pub fn certify(
    spline: &QuinticSpline,
    time_scale: f64,
    robot: &Robot,
    limits: &Limits,
    opts: &CertifyOptions,
) -> Result<Certificate> {
    check_certifiable(spline, time_scale, robot, limits, opts)?;
    let n = spline.n_spans();
    // Long splines in contiguous parts, one per thread of the current rayon pool (one thread:
    // one part, as inside a serial batch). Each part's tool pass runs one span past its end,
    // so that the peaks at the part's last breakpoint see both neighbours; that span's tool
    // maxima are offered twice and `Tally::merge` keeps the larger.
    let parts = rayon::current_num_threads().min(n / PARALLEL_MIN_SPANS).max(1);
    let cut: Vec<usize> = (0..=parts).map(|k| k * n / parts).collect();
    let tallies = (0..parts)
        .into_par_iter()
        .map(|k| {
            let mut tally = Tally::new();
            let end = (cut[k + 1] + 1).min(n);
            let mut tool = ToolPass::new(spline, time_scale, robot, limits, opts, cut[k], end);
            joint_pass(spline, time_scale, &limits.joint, &mut tool, &mut tally, cut[k]..cut[k + 1])?;
            tool.finish(&mut tally)?;
            Ok(tally)
        })
        .collect::<Result<Vec<Tally>>>()?;
    tallies.into_iter().reduce(Tally::merge).expect("at least one part").finish()
}

/// Every check [`certify`] makes before it samples: the options, the limits, the robot against
/// the spline, and the number of tool samples. A trajectory rebuilt from parts runs them at once
/// and certifies later, on first use.
pub fn check_certifiable(
    spline: &QuinticSpline,
    time_scale: f64,
    robot: &Robot,
    limits: &Limits,
    opts: &CertifyOptions,
) -> Result<()> {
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
    ];
    if let Some(c) = &limits.corridor {
        if !(c.tolerance.is_finite() && c.tolerance > 0.0) {
            return Err(PlanError::invalid(format!("the path tolerance must be a finite number > 0 (mm), got {}", c.tolerance)));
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
    opts.validate()?;
    let b = spline.breakpoints();
    let total: f64 = (0..spline.n_spans()).map(|k| intervals(b, time_scale, opts, k)).sum::<f64>() + 1.0;
    if total > MAX_TOOL_SAMPLES {
        return Err(PlanError::invalid(format!(
            "the tool check would take {total:.3e} samples (more than {MAX_TOOL_SAMPLES:.0e}): \
             raise max_sample_dt ({} s) or lower time_scale ({time_scale})",
            opts.max_sample_dt
        )));
    }
    Ok(())
}

/// Splines of at least twice this many spans are certified in parallel parts (per-part work
/// of ~10 ms and more, well above the cost of a rayon task).
pub const PARALLEL_MIN_SPANS: usize = 32_768;

/// Intervals of span `k` (breakpoints `b`, time scale `s`): spacing ≤ `max_sample_dt` in scaled
/// time, and at least `min_samples_per_span - 1`.
pub(super) fn intervals(b: &[f64], s: f64, opts: &CertifyOptions, k: usize) -> f64 {
    let h = s * (b[k + 1] - b[k]);
    (h / opts.max_sample_dt).ceil().max((opts.min_samples_per_span - 1) as f64)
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

    /// The tally of two parts: the larger worst peak, every violation, and of a (span, kind,
    /// joint) offered by both (the span the parts share for the tool) the larger.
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
        // Of duplicates (parts' shared spans) keep the larger: sorted by key, so adjacent.
        self.violations.dedup_by(|later, kept| {
            let same = (later.span, later.kind, later.joint) == (kept.span, kept.kind, kept.joint);
            if same && later.ratio > kept.ratio {
                *kept = *later;
            }
            same
        });
        let max_ratio = std::array::from_fn(|k| self.worst[k].map_or(0.0, |p| p.ratio));
        Ok(Certificate {
            max_ratio,
            worst: self.worst,
            ok: self.violations.is_empty(),
            violations: self.violations,
        })
    }
}
