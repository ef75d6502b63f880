//! The one conversion of `plan`'s options: Python's `cobotraj._convert.plan_arguments` builds a
//! `PlanOptions` once, and `plan`, `plan_batch`, `validate` and `problems` all take it.

use crate::errors::Error;
use cobotraj_core::options::PlanOptions as CoreOptions;
use cobotraj_core::profile::ProfileKind;
use pyo3::prelude::*;

/// The options of a plan (see `cobotraj.plan`): tool limits in mm/s, mm/s², mm/s³, joint jerk
/// limits in rad/s³, `l_step` and `tolerance` in mm; every argument is given (Python's `plan_arguments` holds
/// the defaults). Values are checked by the core's request scan, not here.
#[pyclass(frozen, module = "cobotraj._core", name = "PlanOptions")]
pub struct PlanOptions {
    pub(crate) inner: CoreOptions,
}

#[pymethods]
impl PlanOptions {
    #[new]
    #[pyo3(signature = (v_max, a_max, j_max, joint_j_max, l_step, tolerance, profile, max_repair_rounds, allow_singular, q_start = None, w_max = None, alpha_max = None, orientation_tolerance = cobotraj_core::tolerances::DEFAULT_ORIENTATION_TOLERANCE_RAD))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        v_max: f64,
        a_max: f64,
        j_max: Option<f64>,
        joint_j_max: Option<Vec<f64>>,
        l_step: Option<f64>,
        tolerance: f64,
        profile: &str,
        max_repair_rounds: usize,
        allow_singular: bool,
        q_start: Option<Vec<f64>>,
        w_max: Option<f64>,
        alpha_max: Option<f64>,
        orientation_tolerance: f64,
    ) -> PyResult<Self> {
        let mut inner = CoreOptions::new(v_max, a_max);
        inner.j_max = j_max;
        inner.joint_j_max = joint_j_max;
        inner.l_step = l_step;
        inner.tolerance = tolerance;
        inner.profile = ProfileKind::parse(profile).map_err(Error::from)?;
        inner.max_repair_rounds = max_repair_rounds;
        inner.ik.allow_singular = allow_singular;
        inner.q_start = q_start;
        inner.w_max = w_max;
        inner.alpha_max = alpha_max;
        inner.orientation_tolerance = orientation_tolerance;
        Ok(PlanOptions { inner })
    }

    fn __repr__(&self) -> String {
        let o = &self.inner;
        format!(
            "PlanOptions(v_max={}, a_max={}, j_max={:?}, joint_j_max={:?}, l_step={:?}, tolerance={}, profile={:?}, max_repair_rounds={}, allow_singular={}, q_start={:?}, w_max={:?}, alpha_max={:?}, orientation_tolerance={})",
            o.v_max, o.a_max, o.j_max, o.joint_j_max, o.l_step, o.tolerance, o.profile.name(), o.max_repair_rounds, o.ik.allow_singular, o.q_start, o.w_max, o.alpha_max, o.orientation_tolerance
        )
    }
}
