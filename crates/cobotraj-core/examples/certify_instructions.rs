//! A fixed amount of certification work, for instruction counts under callgrind: on a shared
//! machine whose timings drift by tens of percent within minutes, the count of a fixed workload
//! is the comparison that repeats (`benches/results/certify.md`).
//!
//! `certify_instructions N plan`: plan the reference path N times (200 mm/s, 100 mm/s², the
//! paper arm), each with its certificate; `N full`: certify N times the literal-paper spline of
//! the reference path (its IK fitted at rest with the Cartesian plan's times, as the criterion
//! bench `certify_reference_686/full`), tool limits 200 mm/s and 100 mm/s².
//!
//! ```sh
//! cargo build --release --example certify_instructions
//! valgrind --tool=callgrind target/release/examples/certify_instructions 10 plan
//! callgrind_annotate --inclusive=yes callgrind.out.* | grep -E 'certify::certify[^:]|planner::plan[^_:]'
//! ```

use cobotraj_core::bspline::fit_quintic_at_rest;
use cobotraj_core::cartesian::CartesianPlan;
use cobotraj_core::certify::{certify, Limits};
use cobotraj_core::kinematics::Robot;
use cobotraj_core::lookahead::CartesianLimits;
use cobotraj_core::options::PlanOptions;
use cobotraj_core::path::{reference_path, Polyline};
use std::hint::black_box;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (n, what) = match (args.get(1).and_then(|a| a.parse::<usize>().ok()), args.get(2).map(String::as_str)) {
        (Some(n), Some(w @ ("plan" | "full"))) => (n, w),
        _ => {
            eprintln!("usage: certify_instructions N plan|full");
            std::process::exit(2);
        }
    };
    let pts = reference_path();
    let robot = Robot::paper_arm(60.0).expect("the paper arm");
    if what == "plan" {
        let opts = PlanOptions::new(200.0, 100.0);
        for _ in 0..n {
            black_box(cobotraj_core::planner::plan(&pts, &robot, &opts).expect("the reference path plans"));
        }
        return;
    }
    let q = robot.ik_path(&pts, None, &Default::default()).expect("the reference path is reachable");
    let path = Polyline::new(&pts).expect("a valid path");
    let limits = CartesianLimits::new(200.0, 100.0).expect("valid limits");
    let times = CartesianPlan::new(path, limits, &Default::default()).expect("a Cartesian plan").times;
    let spline = fit_quintic_at_rest(&times, &q, robot.dof()).expect("a fit");
    let limits = Limits {
        joint: robot.limits().clone(),
        tool_v_max: 200.0,
        tool_a_max: 100.0,
        tool_j_max: None,
        tool_w_max: None,
        tool_alpha_max: None,
        corridor: None,
        orientation: None,
    };
    for _ in 0..n {
        black_box(certify(black_box(&spline), 1.0, &robot, &limits).expect("certifies"));
    }
}
