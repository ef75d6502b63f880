//! The one error type of the core. Every fallible function returns `Result<_, PlanError>`;
//! the binding maps each variant to one Python class under `cobotraj.PlanningError`.

/// What went wrong, with the index of the offending point (or joint, or argument) where there is one.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// Malformed input: NaN/inf, wrong sizes, too few points, non-positive limits.
    #[error("{message}")]
    InvalidInput { message: String, index: Option<usize> },
    /// A point the robot cannot reach at all.
    #[error("{message}")]
    UnreachablePoint { message: String, index: usize },
    /// A point reachable only outside the joint ranges.
    #[error("{message}")]
    JointRange { message: String, index: usize, joint: usize },
    /// A point at or too near a kinematic singularity.
    #[error("{message}")]
    Singularity { message: String, index: usize, condition: f64 },
    /// A point whose IK is not reachable from the previous point's on one continuous branch:
    /// joint `joint` would jump on the way (a range forcing another branch, or a wrist flip).
    #[error("{message}")]
    BranchJump { message: String, index: usize, joint: usize },
    /// A bug: a broken internal invariant (the binding also maps caught panics here).
    #[error("{message}")]
    Internal { message: String },
}

pub type Result<T> = std::result::Result<T, PlanError>;

impl PlanError {
    pub fn invalid(message: impl Into<String>) -> Self {
        PlanError::InvalidInput { message: message.into(), index: None }
    }

    pub fn invalid_at(index: usize, message: impl Into<String>) -> Self {
        PlanError::InvalidInput { message: message.into(), index: Some(index) }
    }

    pub fn internal(message: impl Into<String>) -> Self {
        PlanError::Internal { message: message.into() }
    }

    /// A panic caught at a boundary (a batch's path, the binding's call): a bug, reported as an
    /// internal error with the panic's message.
    pub fn from_panic(payload: Box<dyn std::any::Any + Send>) -> Self {
        let what = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        PlanError::internal(format!("panic: {what}"))
    }

    /// The point (or element) index the error is about, if any.
    pub fn index(&self) -> Option<usize> {
        match self {
            PlanError::InvalidInput { index, .. } => *index,
            PlanError::UnreachablePoint { index, .. }
            | PlanError::JointRange { index, .. }
            | PlanError::Singularity { index, .. }
            | PlanError::BranchJump { index, .. } => Some(*index),
            PlanError::Internal { .. } => None,
        }
    }

    pub fn message(&self) -> &str {
        match self {
            PlanError::InvalidInput { message, .. }
            | PlanError::UnreachablePoint { message, .. }
            | PlanError::JointRange { message, .. }
            | PlanError::Singularity { message, .. }
            | PlanError::BranchJump { message, .. }
            | PlanError::Internal { message } => message,
        }
    }
}
