//! Criterion bench of stage 6, the certification (`docs/pages/certificate.md`), on the reference
//! scenario: the paper arm's closed-form IK of the reference path, fitted at rest with the
//! Cartesian plan's times, checked against the Tab. 5 joint limits and 200 mm/s, 100 mm/s².
//!
//! * `full`: the default options (tool samples at most 1 ms apart, at least 24 per span).
//! * `joint_exact`: the same with the tool sampling reduced to the two ends of every span
//!   (`max_sample_dt = inf`, 2 per span), so that it times the exact joint pass plus one
//!   kinematics call per breakpoint; `full - joint_exact` is the tool sampling.
//! * `tool_jerk`: `full` with a tool jerk limit too (two more acceleration evaluations per sample).

use cobotraj_core::bspline::{fit_quintic_at_rest, QuinticSpline};
use cobotraj_core::cartesian::CartesianPlan;
use cobotraj_core::certify::{certify, CertifyOptions, Limits};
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
        Limits { joint: robot.limits().clone(), tool_v_max: 200.0, tool_a_max: 100.0, tool_j_max: None, corridor: None };
    let with_jerk = Limits { tool_j_max: Some(1000.0), ..limits.clone() };
    let full = CertifyOptions::default();
    let ends_only = CertifyOptions { max_sample_dt: f64::INFINITY, min_samples_per_span: 2, ..full };
    let mut g = c.benchmark_group("certify_reference_686");
    for (name, lim, opts) in
        [("full", &limits, &full), ("joint_exact", &limits, &ends_only), ("tool_jerk", &with_jerk, &full)]
    {
        g.bench_function(name, |b| b.iter(|| certify(black_box(&spline), 1.0, &robot, lim, opts).unwrap()));
    }
    g.finish();
}

criterion_group!(benches, bench_certify);
criterion_main!(benches);
