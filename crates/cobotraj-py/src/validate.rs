//! Binding of the validation layer (`cobotraj_core::validate`): the raising `validate` and the
//! listing `problems`, with the same options as `plan`. `ik=True` adds the per-point IK check.

use crate::convert;
use crate::errors::{run, to_py};
use crate::robot::RobotCore;
use cobotraj_core::planner::PlanOptions;
use cobotraj_core::validate::{ik_problems, problems as core_problems, Problem};
use numpy::PyReadonlyArray2;
use pyo3::prelude::*;

fn options(v_max: f64, a_max: f64, j_max: Option<f64>, joint_j_max: Option<Vec<f64>>, l_step: Option<f64>, allow_singular: bool) -> PlanOptions {
    let mut opts = PlanOptions::new(v_max, a_max);
    opts.j_max = j_max;
    opts.joint_j_max = joint_j_max;
    opts.l_step = l_step;
    opts.ik.allow_singular = allow_singular;
    opts
}

/// Every problem: the core's checks, then (with `ik`) the IK's, in that order.
fn all_problems(py: Python<'_>, points: &PyReadonlyArray2<'_, f64>, robot: &RobotCore, opts: &PlanOptions, ik: bool) -> PyResult<Vec<Problem>> {
    let pts = convert::points(points).map_err(|e| to_py(py, e))?;
    let robot = &robot.inner;
    run(py, || {
        let mut found = core_problems(&pts, robot, opts);
        if ik {
            found.extend(ik_problems(&pts, robot, opts));
        }
        Ok(found)
    })
}

/// validate(points, robot, v_max, a_max, ...) -> None; raises the first problem's error.
#[pyfunction]
#[pyo3(signature = (points, robot, v_max, a_max, j_max = None, joint_j_max = None, l_step = None, allow_singular = false, ik = true))]
#[allow(clippy::too_many_arguments)]
pub fn validate(
    py: Python<'_>,
    points: PyReadonlyArray2<'_, f64>,
    robot: &RobotCore,
    v_max: f64,
    a_max: f64,
    j_max: Option<f64>,
    joint_j_max: Option<Vec<f64>>,
    l_step: Option<f64>,
    allow_singular: bool,
    ik: bool,
) -> PyResult<()> {
    let opts = options(v_max, a_max, j_max, joint_j_max, l_step, allow_singular);
    match all_problems(py, &points, robot, &opts, ik)?.into_iter().next() {
        Some(p) => Err(to_py(py, p.error)),
        None => Ok(()),
    }
}

/// problems(points, robot, v_max, a_max, ...) -> list[(kind, message, index)]
#[pyfunction]
#[pyo3(signature = (points, robot, v_max, a_max, j_max = None, joint_j_max = None, l_step = None, allow_singular = false, ik = true))]
#[allow(clippy::too_many_arguments)]
pub fn problems(
    py: Python<'_>,
    points: PyReadonlyArray2<'_, f64>,
    robot: &RobotCore,
    v_max: f64,
    a_max: f64,
    j_max: Option<f64>,
    joint_j_max: Option<Vec<f64>>,
    l_step: Option<f64>,
    allow_singular: bool,
    ik: bool,
) -> PyResult<Vec<(&'static str, String, Option<usize>)>> {
    let opts = options(v_max, a_max, j_max, joint_j_max, l_step, allow_singular);
    Ok(all_problems(py, &points, robot, &opts, ik)?
        .into_iter()
        .map(|p| (p.kind.name(), p.message().to_owned(), p.index()))
        .collect())
}
