//! The Python exception classes and the one mapping from core errors to them.
//!
//! Every core error kind has its class under `PlanningError(ValueError)`; the index of the
//! offending point (if any) is set as the exception's `index` attribute. A Rust panic is caught
//! at the boundary and becomes `InternalError`, so no panic ever reaches Python.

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
create_exception!(cobotraj, InternalError, PlanningError, "A bug in cobotraj: please report it with the input that caused it.");

/// Convert a core error to its Python exception, with `index` (and `joint`) attributes.
pub fn to_py(py: Python<'_>, e: PlanError) -> PyErr {
    let msg = e.message().to_owned();
    let err = match &e {
        PlanError::InvalidInput { .. } => InvalidInput::new_err(msg),
        PlanError::UnreachablePoint { .. } => UnreachablePoint::new_err(msg),
        PlanError::JointRange { .. } => JointRangeError::new_err(msg),
        PlanError::Singularity { .. } => SingularityError::new_err(msg),
        PlanError::Internal { .. } => InternalError::new_err(format!(
            "internal error: {msg} (this is a bug in cobotraj; please report it with the input)"
        )),
    };
    let value = err.value(py);
    let _ = value.setattr("index", e.index());
    if let PlanError::JointRange { joint, .. } = e {
        let _ = value.setattr("joint", joint);
    }
    if let PlanError::Singularity { condition, .. } = e {
        let _ = value.setattr("condition", condition);
    }
    err
}

/// Run core work with the GIL released, turning its error or a panic into a Python exception.
pub fn run<T: Send>(py: Python<'_>, f: impl FnOnce() -> cobotraj_core::Result<T> + Send) -> PyResult<T> {
    let out = py.detach(|| catch_unwind(AssertUnwindSafe(f)));
    match out {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(to_py(py, e)),
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(to_py(py, PlanError::internal(format!("panic: {what}"))))
        }
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("PlanningError", py.get_type::<PlanningError>())?;
    m.add("InvalidInput", py.get_type::<InvalidInput>())?;
    m.add("UnreachablePoint", py.get_type::<UnreachablePoint>())?;
    m.add("JointRangeError", py.get_type::<JointRangeError>())?;
    m.add("SingularityError", py.get_type::<SingularityError>())?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    Ok(())
}
