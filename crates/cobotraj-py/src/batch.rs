//! Binding of `cobotraj_core::batch::plan_batch`: the paths are copied in with the GIL held,
//! then the whole batch runs with the GIL released. Each slot of the result is either a
//! `TrajectoryCore` or the exception object of that path's error (the Python wrapper raises it
//! or returns it, per `errors=`).

use crate::convert;
use crate::errors::{run, to_py};
use crate::plan::TrajectoryCore;
use crate::robot::RobotCore;
use cobotraj_core::batch::plan_batch as core_plan_batch;
use cobotraj_core::planner::PlanOptions;
use numpy::PyReadonlyArray2;
use pyo3::prelude::*;
use pyo3::IntoPyObjectExt;

/// plan_batch(paths, robot, v_max, a_max, ..., threads=None) -> list[TrajectoryCore | PlanningError]
#[pyfunction]
#[pyo3(signature = (paths, robot, v_max, a_max, j_max = None, joint_j_max = None, l_step = None, max_repair_rounds = 4, allow_singular = false, threads = None))]
#[allow(clippy::too_many_arguments)]
pub fn plan_batch(
    py: Python<'_>,
    paths: Vec<PyReadonlyArray2<'_, f64>>,
    robot: &RobotCore,
    v_max: f64,
    a_max: f64,
    j_max: Option<f64>,
    joint_j_max: Option<Vec<f64>>,
    l_step: Option<f64>,
    max_repair_rounds: usize,
    allow_singular: bool,
    threads: Option<usize>,
) -> PyResult<Vec<Py<PyAny>>> {
    let mut pts = Vec::with_capacity(paths.len());
    for (k, p) in paths.iter().enumerate() {
        pts.push(convert::points(p).map_err(|e| {
            let err = to_py(py, e);
            let _ = err.value(py).setattr("path_index", k);
            err
        })?);
    }
    drop(paths);
    let mut opts = PlanOptions::new(v_max, a_max);
    opts.j_max = j_max;
    opts.joint_j_max = joint_j_max;
    opts.l_step = l_step;
    opts.max_repair_rounds = max_repair_rounds;
    opts.ik.allow_singular = allow_singular;
    let robot = &robot.inner;
    let results = run(py, || core_plan_batch(&pts, robot, &opts, threads))?;
    results
        .into_iter()
        .enumerate()
        .map(|(k, r)| match r {
            Ok(inner) => TrajectoryCore { inner }.into_py_any(py),
            Err(e) => {
                let err = to_py(py, e);
                let value = err.value(py);
                value.setattr("path_index", k)?;
                value.clone().into_py_any(py)
            }
        })
        .collect()
}
