//! Batch planning: many independent paths through the whole pipeline (`planner::plan`) in
//! parallel, on a rayon thread pool local to the call.
//!
//! ```text
//! paths[0] ─► plan ─► Ok(traj) / Err(e) ─► out[0]
//! paths[1] ─► plan ─► ...               ─► out[1]      (order kept, one result per path)
//! ```
//! - The pool is built per call (`threads`: `None` = one per available core) and dropped at the
//!   end: no global state, so concurrent calls from several threads are independent.
//! - A path that fails yields its error in its slot; the others still complete. A panic while
//!   planning one path is caught there and becomes `PlanError::Internal` for that path alone.
//! - The core is sequential inside (faer without its parallel features), so threads don't nest.

use crate::error::{PlanError, Result};
use crate::kinematics::Robot;
use crate::path::Point;
use crate::options::PlanOptions;
use crate::orientation::Quat;
use crate::planner::{plan, plan_poses};
use crate::tolerances::MAX_THREADS;
use crate::trajectory::Trajectory;
use rayon::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Plan one path, turning a panic into `PlanError::Internal`.
fn plan_caught(points: &[Point], quats: Option<&Vec<Quat>>, robot: &Robot, opts: &PlanOptions) -> Result<Trajectory> {
    catch_unwind(AssertUnwindSafe(|| match quats {
        Some(q) => plan_poses(points, q, robot, opts),
        None => plan(points, robot, opts),
    }))
    .unwrap_or_else(|panic| Err(PlanError::from_panic(panic)))
}

/// Plan every path of `paths` on `robot` with the same options, in parallel; the result has one
/// entry per path, in order. `threads`: worker count (`None`: all cores; 0 or more than [`MAX_THREADS`] is an error;
/// `Some(1)` or a single path plans serially on the calling thread).
pub fn plan_batch(paths: &[Vec<Point>], robot: &Robot, opts: &PlanOptions, threads: Option<usize>) -> Result<Vec<Result<Trajectory>>> {
    plan_batch_poses(paths, &[], robot, opts, threads)
}

/// [`plan_batch`] of pose paths: path `k` has the orientations `quats[k]` (`[x, y, z, w]` per
/// point, [`crate::planner::plan_poses`]) if `quats` has a `Some` there; a shorter `quats`
/// leaves the rest position paths.
pub fn plan_batch_poses(
    paths: &[Vec<Point>],
    quats: &[Option<Vec<Quat>>],
    robot: &Robot,
    opts: &PlanOptions,
    threads: Option<usize>,
) -> Result<Vec<Result<Trajectory>>> {
    let one = |k: usize| plan_caught(&paths[k], quats.get(k).and_then(Option::as_ref), robot, opts);
    if let Some(t) = threads.filter(|t| !(1..=MAX_THREADS).contains(t)) {
        return Err(PlanError::invalid(format!("threads must be 1 to {MAX_THREADS} (or None for all cores), got {t}")));
    }
    let n = threads.unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)).min(paths.len().max(1));
    if n <= 1 {
        return Ok((0..paths.len()).map(one).collect());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .map_err(|e| PlanError::internal(format!("could not start {n} worker threads: {e}")))?;
    Ok(pool.install(|| (0..paths.len()).into_par_iter().map(one).collect()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Robot;

    fn square(side: f64, x0: f64) -> Vec<Point> {
        let c = [[x0, -side / 2.0, 0.0], [x0 + side, -side / 2.0, 0.0], [x0 + side, side / 2.0, 0.0], [x0, side / 2.0, 0.0]];
        let mut pts = Vec::new();
        for k in 0..4 {
            let (a, b) = (c[k], c[(k + 1) % 4]);
            for i in 0..10 {
                let s = i as f64 / 10.0;
                pts.push([a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]), 0.0]);
            }
        }
        pts.push(c[0]);
        pts
    }

    #[test]
    fn order_errors_and_serial_equality() {
        let robot = Robot::paper_arm(60.0).unwrap();
        let opts = PlanOptions::new(200.0, 100.0);
        let mut paths: Vec<Vec<Point>> = (0..6).map(|k| square(20.0 + 5.0 * k as f64, 250.0)).collect();
        paths[3] = vec![[5000.0, 0.0, 0.0], [5100.0, 0.0, 0.0]]; // out of reach
        let out = plan_batch(&paths, &robot, &opts, Some(3)).unwrap();
        assert_eq!(out.len(), paths.len());
        for (k, r) in out.iter().enumerate() {
            if k == 3 {
                assert!(matches!(r, Err(PlanError::UnreachablePoint { .. })), "{r:?}");
                continue;
            }
            let serial = plan(&paths[k], &robot, &opts).unwrap();
            let t = r.as_ref().unwrap();
            assert_eq!(t.duration(), serial.duration());
            assert_eq!(t.spline().control_points(), serial.spline().control_points());
        }
        assert!(plan_batch(&paths, &robot, &opts, Some(0)).is_err());
        assert!(plan_batch(&[], &robot, &opts, None).unwrap().is_empty());
    }
}
