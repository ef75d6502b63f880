//! Binding of the request scan (`cobotraj_core::validate`): the raising `validate` and the
//! listing `problems`, with the options of `plan`. `ik=True` adds the per-point IK check.

use crate::convert;
use crate::errors::{run, Result};
use crate::options::PlanOptions;
use crate::robot::RobotCore;
use cobotraj_core::validate::{ik_problems, problems as core_problems, Problem};
use numpy::PyReadonlyArray2;
use pyo3::prelude::*;

/// Every problem: the core's checks, then (with `ik`) the IK's, in that order.
fn all_problems(py: Python<'_>, points: &PyReadonlyArray2<'_, f64>, robot: &RobotCore, options: &PlanOptions, ik: bool) -> Result<Vec<Problem>> {
    let pts = convert::points(points)?;
    let (robot, opts) = (&robot.inner, &options.inner);
    run(py, || {
        let mut found = core_problems(&pts, robot, opts);
        if ik {
            found.extend(ik_problems(&pts, robot, opts));
        }
        Ok(found)
    })
}

/// validate(points, robot, options, ik) -> None; raises the first problem's error.
#[pyfunction]
pub fn validate(py: Python<'_>, points: PyReadonlyArray2<'_, f64>, robot: &RobotCore, options: &PlanOptions, ik: bool) -> Result<()> {
    match all_problems(py, &points, robot, options, ik)?.into_iter().next() {
        Some(p) => Err(p.error.into()),
        None => Ok(()),
    }
}

/// problems(points, robot, options, ik) -> list[(kind, message, index)]
#[pyfunction]
pub fn problems(py: Python<'_>, points: PyReadonlyArray2<'_, f64>, robot: &RobotCore, options: &PlanOptions, ik: bool) -> Result<Vec<(&'static str, String, Option<usize>)>> {
    Ok(all_problems(py, &points, robot, options, ik)?
        .into_iter()
        .map(|p| (p.kind.name(), p.message().to_owned(), p.index()))
        .collect())
}
