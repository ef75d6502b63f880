//! The Python exception classes and the one conversion from core errors to them.
//!
//! Every core error kind has its class under `PlanningError(ValueError)`; the index of the
//! offending point (if any) is set as the exception's `index` attribute. Binding functions
//! return [`Result`], whose error is either a core [`PlanError`] or a Python exception, so that
//! every call site is `?` on both; pyo3 turns it into the exception through
//! `impl From<Error> for PyErr`. A Rust panic is caught at the boundary ([`run`]) and becomes
//! `InternalError`, so no panic ever reaches Python.

use cobotraj_core::PlanError;
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};

create_exception!(cobotraj, PlanningError, PyValueError, "Base of every cobotraj error.");
create_exception!(cobotraj, InvalidInput, PlanningError, "Malformed input: shape, dtype, NaN/inf, limits, too few points.");
create_exception!(cobotraj, UnreachablePoint, PlanningError, "A point the robot cannot reach.");
create_exception!(cobotraj, JointRangeError, PlanningError, "A point reachable only outside the joint ranges.");
create_exception!(cobotraj, SingularityError, PlanningError, "A point at or too near a kinematic singularity.");
create_exception!(cobotraj, BranchJumpError, PlanningError, "A point the IK reaches only by leaving the previous point's branch (a joint would jump).");
create_exception!(cobotraj, InternalError, PlanningError, "A bug in cobotraj: please report it with the input that caused it.");

/// An error of a binding call: the core's, or one Python raised.
#[derive(Debug)]
pub enum Error {
    Core(PlanError),
    Py(PyErr),
}

pub type Result<T> = std::result::Result<T, Error>;

impl From<PlanError> for Error {
    fn from(e: PlanError) -> Self {
        Error::Core(e)
    }
}

impl From<PyErr> for Error {
    fn from(e: PyErr) -> Self {
        Error::Py(e)
    }
}

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        match e {
            Error::Py(e) => e,
            Error::Core(e) => Python::attach(|py| to_py(py, e)),
        }
    }
}

/// A core error as its Python exception, with `index` (and `joint`, `condition`) attributes.
fn to_py(py: Python<'_>, e: PlanError) -> PyErr {
    let msg = e.message().to_owned();
    let err = match &e {
        PlanError::InvalidInput { .. } => InvalidInput::new_err(msg),
        PlanError::UnreachablePoint { .. } => UnreachablePoint::new_err(msg),
        PlanError::JointRange { .. } => JointRangeError::new_err(msg),
        PlanError::Singularity { .. } => SingularityError::new_err(msg),
        PlanError::BranchJump { .. } => BranchJumpError::new_err(msg),
        PlanError::Internal { .. } => InternalError::new_err(format!(
            "internal error: {msg} (this is a bug in cobotraj; please report it with the input)"
        )),
    };
    let value = err.value(py);
    let _ = value.setattr("index", e.index());
    if let PlanError::JointRange { joint, .. } | PlanError::BranchJump { joint, .. } = e {
        let _ = value.setattr("joint", joint);
    }
    if let PlanError::Singularity { condition, .. } = e {
        let _ = value.setattr("condition", condition);
    }
    err
}

/// An `InvalidInput` with `message`.
pub fn invalid(message: impl Into<String>) -> Error {
    Error::Core(PlanError::invalid(message))
}

/// Run core work with the GIL released, turning a panic into `InternalError`.
pub fn run<T: Send>(py: Python<'_>, f: impl FnOnce() -> cobotraj_core::Result<T> + Send) -> Result<T> {
    let out = py.detach(|| catch_unwind(AssertUnwindSafe(f)));
    Ok(out.unwrap_or_else(|panic| Err(PlanError::from_panic(panic)))?)
}

/// The exception object of an error with `path_index` set: a failed path's slot of
/// `plan_batch`, which Python raises or returns.
pub fn with_path_index(py: Python<'_>, e: impl Into<PyErr>, k: usize) -> PyResult<PyErr> {
    let err: PyErr = e.into();
    err.value(py).setattr("path_index", k)?;
    Ok(err)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("PlanningError", py.get_type::<PlanningError>())?;
    m.add("InvalidInput", py.get_type::<InvalidInput>())?;
    m.add("UnreachablePoint", py.get_type::<UnreachablePoint>())?;
    m.add("JointRangeError", py.get_type::<JointRangeError>())?;
    m.add("SingularityError", py.get_type::<SingularityError>())?;
    m.add("BranchJumpError", py.get_type::<BranchJumpError>())?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    Ok(())
}
