//! Binding of the request scan (`cobotraj_core::validate`): the raising `validate` and the
//! listing `problems`, with the options of `plan`. `ik=True` adds the per-point IK check.

use crate::convert;
use crate::errors::{run, Result};
use crate::options::PlanOptions;
use crate::robot::RobotCore;
use cobotraj_core::validate::{ik_problems, orientation_problems, problems as core_problems, Problem};
use numpy::PyReadonlyArray2;
use pyo3::prelude::*;

/// Every problem: the core's checks, then (with `ik`) the IK's, in that order.
/// A pose path (`quaternions` (N, 4), `[x, y, z, w]`): the orientations' problems, once the
/// points have none, then the pose IK's.
fn all_problems(
    py: Python<'_>,
    points: &PyReadonlyArray2<'_, f64>,
    robot: &RobotCore,
    options: &PlanOptions,
    ik: bool,
    quaternions: Option<&PyReadonlyArray2<'_, f64>>,
) -> Result<Vec<Problem>> {
    let pts = convert::points(points)?;
    let quats = match convert::orientations(quaternions, None)? {
        Some(convert::Orientations::Quaternions(q)) => Some(q),
        _ => None,
    };
    let (robot, opts) = (&robot.inner, &options.inner);
    run(py, || {
        let mut found = core_problems(&pts, robot, opts);
        match &quats {
            Some(q) if found.is_empty() => found.extend(orientation_problems(&pts, q, robot, opts, ik)),
            Some(_) => {}
            None if ik => found.extend(ik_problems(&pts, robot, opts)),
            None => {}
        }
        Ok(found)
    })
}

/// validate(points, robot, options, ik, quaternions=None) -> None; raises the first problem's error.
#[pyfunction]
#[pyo3(signature = (points, robot, options, ik, quaternions = None))]
pub fn validate(py: Python<'_>, points: PyReadonlyArray2<'_, f64>, robot: &RobotCore, options: &PlanOptions, ik: bool, quaternions: Option<PyReadonlyArray2<'_, f64>>) -> Result<()> {
    match all_problems(py, &points, robot, options, ik, quaternions.as_ref())?.into_iter().next() {
        Some(p) => Err(p.error.into()),
        None => Ok(()),
    }
}

/// problems(points, robot, options, ik, quaternions=None) -> list[(kind, message, index)]
#[pyfunction]
#[pyo3(signature = (points, robot, options, ik, quaternions = None))]
pub fn problems(
    py: Python<'_>,
    points: PyReadonlyArray2<'_, f64>,
    robot: &RobotCore,
    options: &PlanOptions,
    ik: bool,
    quaternions: Option<PyReadonlyArray2<'_, f64>>,
) -> Result<Vec<(&'static str, String, Option<usize>)>> {
    Ok(all_problems(py, &points, robot, options, ik, quaternions.as_ref())?
        .into_iter()
        .map(|p| (p.kind.name(), p.message().to_owned(), p.index()))
        .collect())
}
