//! Binding of `cobotraj_core::batch::plan_batch`: the paths are copied in with the GIL held,
//! then the whole batch runs with the GIL released. Each slot of the result is either a
//! `TrajectoryCore` or the exception object of that path's error (the Python wrapper raises it
//! or returns it, per `errors=`), with `path_index` set.

use crate::convert;
use crate::errors::{run, with_path_index, Result};
use crate::options::PlanOptions;
use crate::plan::TrajectoryCore;
use crate::robot::RobotCore;
use cobotraj_core::batch::plan_batch_poses as core_plan_batch_poses;
use numpy::PyReadonlyArray2;
use pyo3::prelude::*;
use pyo3::IntoPyObjectExt;

/// plan_batch(paths, robot, options, threads=None, quaternions=None) -> list[TrajectoryCore | PlanningError]
///
/// `quaternions[k]`, if given and not None, is path `k`'s orientations, (N_k, 4) `[x, y, z, w]`.
#[pyfunction]
#[pyo3(signature = (paths, robot, options, threads = None, quaternions = None))]
pub fn plan_batch(
    py: Python<'_>,
    paths: Vec<PyReadonlyArray2<'_, f64>>,
    robot: &RobotCore,
    options: &PlanOptions,
    threads: Option<usize>,
    quaternions: Option<Vec<Option<PyReadonlyArray2<'_, f64>>>>,
) -> Result<Vec<Py<PyAny>>> {
    let mut pts = Vec::with_capacity(paths.len());
    for (k, p) in paths.iter().enumerate() {
        pts.push(convert::points(p).map_err(|e| with_path_index(py, e, k).unwrap_or_else(|e| e))?);
    }
    drop(paths);
    let mut quats = Vec::new();
    for (k, q) in quaternions.iter().flatten().enumerate() {
        quats.push(match convert::orientations(q.as_ref(), None).map_err(|e| with_path_index(py, e, k).unwrap_or_else(|e| e))? {
            Some(convert::Orientations::Quaternions(q)) => Some(q),
            _ => None,
        });
    }
    let (robot, opts) = (&robot.inner, &options.inner);
    let results = run(py, || core_plan_batch_poses(&pts, &quats, robot, opts, threads))?;
    let slots = results.into_iter().enumerate().map(|(k, r)| match r {
        Ok(inner) => TrajectoryCore { inner }.into_py_any(py),
        Err(e) => with_path_index(py, crate::errors::Error::from(e), k)?.value(py).clone().into_py_any(py),
    });
    Ok(slots.collect::<PyResult<_>>()?)
}
