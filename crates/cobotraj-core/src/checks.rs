//! The checks every stage shares: scalar arguments (finite and positive values, limits inside
//! the numeric envelope, the envelope's bounds on durations and sample counts) and the scan
//! that collects problems ([`Found`], [`Problem`]) for "the first problem" and "every problem"
//! alike. A leaf: it needs only [`crate::error`] and [`crate::tolerances`], so that any type can
//! check its own fields (a path its points, a robot its joint limits) without depending on the
//! request scan above the stages ([`crate::validate`]).

use std::ops::RangeInclusive;

use crate::error::{PlanError, Result};
use crate::tolerances::{LIMIT_RANGE, MAX_DURATION_S, MAX_REPORT_SAMPLES};

/// What kind of problem a check found: the Python `Problem.kind` is [`ProblemKind::name`].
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
    /// A point the IK reaches only by leaving the previous point's branch (IK check).
    BranchJump,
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
            ProblemKind::BranchJump => "branch_jump",
        }
    }

    /// The kind of a planning error (an IK failure's, or `Argument` for the others).
    pub fn of(e: &PlanError) -> ProblemKind {
        match e {
            PlanError::UnreachablePoint { .. } => ProblemKind::Unreachable,
            PlanError::JointRange { .. } => ProblemKind::JointRange,
            PlanError::Singularity { .. } => ProblemKind::Singular,
            PlanError::BranchJump { .. } => ProblemKind::BranchJump,
            PlanError::InvalidInput { .. } | PlanError::Internal { .. } => ProblemKind::Argument,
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

/// The problems found so far by a scan; `first_only` stops it at the first. Every check that
/// can list several problems (the request scan, a path's points, a robot's joint limits) writes
/// into one, so that "the first problem" and "every problem" come from the same code.
pub struct Found {
    pub problems: Vec<Problem>,
    first_only: bool,
}

impl Found {
    /// Collect every problem.
    pub fn all() -> Self {
        Found { problems: Vec::new(), first_only: false }
    }

    /// Stop at the first problem.
    pub fn first() -> Self {
        Found { problems: Vec::new(), first_only: true }
    }

    pub fn add(&mut self, kind: ProblemKind, error: PlanError) {
        if !self.done() {
            self.problems.push(Problem { kind, error });
        }
    }

    pub fn invalid(&mut self, kind: ProblemKind, index: Option<usize>, message: String) {
        self.add(kind, PlanError::InvalidInput { message, index });
    }

    /// The scan stops at the first problem.
    pub fn first_only(&self) -> bool {
        self.first_only
    }

    /// Nothing more is wanted.
    pub fn done(&self) -> bool {
        self.first_only && !self.problems.is_empty()
    }

    /// The first problem as its error, or `Ok`.
    pub fn into_result(mut self) -> Result<()> {
        match self.problems.drain(..).next() {
            Some(p) => Err(p.error),
            None => Ok(()),
        }
    }

    /// A limit `name` (element `index` of a vector, if any, in `unit`): finite, > 0, inside
    /// `range`.
    pub fn limit(&mut self, index: Option<usize>, name: &str, value: f64, unit: &str, range: &RangeInclusive<f64>) {
        if !value.is_finite() {
            self.invalid(ProblemKind::NonFinite, index, format!("{name} must be a finite number > 0 ({unit}), got {value}"));
        } else if value <= 0.0 {
            self.invalid(ProblemKind::Limit, index, format!("{name} must be a finite number > 0 ({unit}), got {value}"));
        } else if !range.contains(&value) {
            self.invalid(
                ProblemKind::Envelope,
                index,
                format!("{name} = {value:e} {unit} is outside the numeric envelope [{:e}, {:e}] {unit}", range.start(), range.end()),
            );
        }
    }
}

/// A tool limit (`name`, in `unit`): finite, > 0, inside [`LIMIT_RANGE`].
pub fn check_tool_limit(name: &str, value: f64, unit: &str) -> Result<()> {
    let mut found = Found::first();
    found.limit(None, name, value, unit, &LIMIT_RANGE);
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

/// A planned duration (s) against [`MAX_DURATION_S`]: the planner runs it on the first timing,
/// before any fit or certification.
pub fn check_duration(duration_s: f64) -> Result<()> {
    if duration_s <= MAX_DURATION_S {
        return Ok(());
    }
    Err(PlanError::invalid(format!(
        "the trajectory would take {duration_s:.3e} s, more than the numeric envelope's {MAX_DURATION_S:e} s: raise the limits or split the path"
    )))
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
