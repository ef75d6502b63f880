//! Criterion bench of stage 6, the certification (`docs/pages/certificate.md`), on the reference
//! scenario: the paper arm's closed-form IK of the reference path, fitted at rest with the
//! Cartesian plan's times, checked against the Tab. 5 joint limits and 200 mm/s, 100 mm/s².
//!
//! * `full`: the joint limits exact, the tool speed and acceleration enclosed.
//! * `joint_exact`: the same with tool limits far above the motion (1e9), whose enclosures stay
//!   one interval per span: the exact joint pass plus two tool jets per span; `full -
//!   joint_exact` is the tightening of the tool enclosures.
//! * `tool_jerk`: `full` with a tool jerk limit too (jets to the snap).

use cobotraj_core::bspline::{fit_quintic_at_rest, QuinticSpline};
use cobotraj_core::cartesian::CartesianPlan;
use cobotraj_core::certify::{certify, Limits};
use cobotraj_core::kinematics::Robot;
use cobotraj_core::lookahead::CartesianLimits;
use cobotraj_core::path::{reference_path, Polyline};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn reference() -> (QuinticSpline, Robot) {
    let pts = reference_path();
    let robot = Robot::paper_arm(60.0).unwrap();
    let q = robot.ik_path(&pts, None, &Default::default()).unwrap();
    let times = CartesianPlan::new(
        Polyline::new(&pts).unwrap(),
        CartesianLimits::new(200.0, 100.0).unwrap(),
        &Default::default(),
    )
    .unwrap()
    .times;
    (fit_quintic_at_rest(&times, &q, robot.dof()).unwrap(), robot)
}

fn bench_certify(c: &mut Criterion) {
    let (spline, robot) = reference();
    let limits =
        Limits { joint: robot.limits().clone(), tool_v_max: 200.0, tool_a_max: 100.0, tool_j_max: None, tool_w_max: None, tool_alpha_max: None, corridor: None, orientation: None };
    let with_jerk = Limits { tool_j_max: Some(1000.0), ..limits.clone() };
    let far = Limits { tool_v_max: 1e9, tool_a_max: 1e9, ..limits.clone() };
    let mut g = c.benchmark_group("certify_reference_686");
    for (name, lim) in [("full", &limits), ("joint_exact", &far), ("tool_jerk", &with_jerk)] {
        g.bench_function(name, |b| b.iter(|| certify(black_box(&spline), 1.0, &robot, lim).unwrap()));
    }
    g.finish();
}

criterion_group!(benches, bench_certify);
criterion_main!(benches);
