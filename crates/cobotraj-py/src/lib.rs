//! `cobotraj._core`: the thin pyo3 binding of `cobotraj-core`. It converts numpy arrays and
//! arguments (one conversion per kind, `convert`), releases the GIL around all work, and maps
//! core errors to the Python exception classes (one conversion, `errors`); no maths here.

#[cfg(target_os = "linux")]
mod alloc;
mod batch;
mod cartesian;
mod convert;
mod errors;
mod options;
mod plan;
mod robot;
mod spline;
mod validate;

use cobotraj_core::tolerances::{ABSORB_SHARE, DEFAULT_ORIENTATION_TOLERANCE_RAD, DEFAULT_TOLERANCE_MM, MAX_REPAIR_ROUNDS, MAX_REPORT_SAMPLES, SMOOTH_SHARE};
use pyo3::prelude::*;

#[cfg(target_os = "linux")]
#[global_allocator]
static ALLOCATOR: alloc::Allocator = alloc::Allocator;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    // The envelope constants Python needs, read from the core rather than copied.
    m.add("MAX_REPORT_SAMPLES", MAX_REPORT_SAMPLES)?;
    m.add("MAX_REPAIR_ROUNDS", MAX_REPAIR_ROUNDS)?;
    m.add("DEFAULT_TOLERANCE_MM", DEFAULT_TOLERANCE_MM)?;
    m.add("DEFAULT_ORIENTATION_TOLERANCE_RAD", DEFAULT_ORIENTATION_TOLERANCE_RAD)?;
    m.add("SMOOTH_SHARE", SMOOTH_SHARE)?;
    m.add("ABSORB_SHARE", ABSORB_SHARE)?;
    m.add_function(wrap_pyfunction!(convert::real_array, m)?)?;
    m.add_function(wrap_pyfunction!(cartesian::lookahead, m)?)?;
    m.add_function(wrap_pyfunction!(cartesian::cartesian_plan, m)?)?;
    m.add_function(wrap_pyfunction!(cartesian::reference_path, m)?)?;
    m.add_function(wrap_pyfunction!(cartesian::spiral_path, m)?)?;
    m.add_class::<cartesian::Profile>()?;
    m.add_class::<cartesian::CartesianPlan>()?;
    m.add_class::<robot::RobotCore>()?;
    m.add_class::<robot::UrdfChainCore>()?;
    m.add_function(wrap_pyfunction!(spline::fit_quintic, m)?)?;
    m.add_class::<spline::Spline>()?;
    m.add_class::<options::PlanOptions>()?;
    m.add_function(wrap_pyfunction!(plan::plan, m)?)?;
    m.add_function(wrap_pyfunction!(plan::trajectory_from_parts, m)?)?;
    m.add_function(wrap_pyfunction!(plan::quaternions_from_matrices_py, m)?)?;
    m.add_class::<plan::TrajectoryCore>()?;
    m.add_function(wrap_pyfunction!(batch::plan_batch, m)?)?;
    m.add_function(wrap_pyfunction!(validate::validate, m)?)?;
    m.add_function(wrap_pyfunction!(validate::problems, m)?)?;
    Ok(())
}
