//! Criterion benches of the whole `plan()` on the reference path and of each of its stages, so
//! that each stage's share can be read off one run.

use cobotraj_core::bspline::fit_quintic_at_rest;
use cobotraj_core::certify::{certify, Limits};
use cobotraj_core::kinematics::Robot;
use cobotraj_core::lookahead::CartesianLimits;
use cobotraj_core::path::{reference_path, Polyline};
use cobotraj_core::options::PlanOptions;
use cobotraj_core::planner::plan;
use cobotraj_core::profile::ProfileKind;
use cobotraj_core::timing::Geometry;
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn bench_plan(c: &mut Criterion) {
    let pts = reference_path();
    let robot = Robot::paper_arm(60.0).unwrap();
    let opts = PlanOptions::new(200.0, 100.0);
    let cart = CartesianLimits::new(200.0, 100.0).unwrap();
    let poly = Polyline::new(&pts).unwrap();
    let q = robot.ik_path(&poly.points, None, &Default::default()).unwrap();
    let geom = Geometry::new(&poly, &q, &cart, robot.limits(), ProfileKind::Paper, None).unwrap();
    let timing = geom.timing(&cart).unwrap();
    let spline = fit_quintic_at_rest(&timing.times, &q, 4).unwrap();
    let limits = Limits { joint: robot.limits().clone(), tool_v_max: 200.0, tool_a_max: 100.0, tool_j_max: None, tool_w_max: None, tool_alpha_max: None, corridor: None, orientation: None };

    let mut g = c.benchmark_group("plan_reference_686");
    g.bench_function("plan", |b| b.iter(|| plan(black_box(&pts), &robot, &opts).unwrap()));
    g.bench_function("stage_ik", |b| b.iter(|| robot.ik_path(black_box(&poly.points), None, &Default::default()).unwrap()));
    g.bench_function("stage_geometry", |b| {
        b.iter(|| Geometry::new(black_box(&poly), &q, &cart, robot.limits(), ProfileKind::Paper, None).unwrap())
    });
    g.bench_function("stage_timing", |b| {
        b.iter(|| black_box(&geom).timing(&cart).unwrap())
    });
    g.bench_function("stage_fit", |b| b.iter(|| fit_quintic_at_rest(black_box(&timing.times), &q, 4).unwrap()));
    g.bench_function("stage_certify", |b| {
        b.iter(|| certify(black_box(&spline), 1.0, &robot, &limits).unwrap())
    });
    // The second certification of plan(): the returned (globally scaled) spline.
    let planned = plan(&pts, &robot, &opts).unwrap();
    g.bench_function("stage_certify_final", |b| {
        b.iter(|| certify(black_box(planned.spline()), 1.0, &robot, &limits).unwrap())
    });
    // The tool pass's kinematics alone: one state per 10 ms of the planned trajectory.
    let sp = planned.spline();
    let times: Vec<f64> = (0..1779).map(|i| i as f64 * 1e-2).collect();
    let mut st = vec![0.0; 3 * times.len() * 4];
    sp.eval_many_derivs(&times, 2, &mut st).unwrap();
    let m = times.len();
    let (mut pos, mut vel, mut acc) = (vec![[0.0; 3]; m], vec![[0.0; 3]; m], vec![[0.0; 3]; m]);
    g.bench_function("tool_motion_into_1779", |b| {
        b.iter(|| {
            robot.tool_motion_into(black_box(&st[..4 * m]), &st[4 * m..8 * m], &st[8 * m..], &mut pos, &mut vel, &mut acc)
        })
    });
    g.finish();
}

criterion_group!(benches, bench_plan);
criterion_main!(benches);
