//! Criterion benches of stages 1 and 2: both look-ahead methods and the profile evaluation, on
//! the reference path (686 points) and on a 100,000-point spiral.

use cobotraj_core::cartesian::CartesianPlan;
use cobotraj_core::lookahead::{lookahead, CartesianLimits, Method, Options};
use cobotraj_core::path::{reference_path, spiral, Polyline};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::hint::black_box;

fn paths() -> Vec<(&'static str, Polyline)> {
    vec![
        ("reference_686", Polyline::new(&reference_path()).unwrap()),
        ("spiral_100000", Polyline::new(&spiral(100_000).unwrap()).unwrap()),
    ]
}

fn bench_lookahead(c: &mut Criterion) {
    let lim = CartesianLimits::new(200.0, 100.0).unwrap();
    let mut g = c.benchmark_group("lookahead");
    for (name, poly) in paths() {
        for (mname, method) in [("two_pass", Method::TwoPass), ("iterative", Method::Iterative)] {
            let opts = Options { method, ..Options::default() };
            g.bench_with_input(BenchmarkId::new(mname, name), &poly, |b, poly| {
                b.iter(|| lookahead(black_box(poly), &lim, &opts).unwrap())
            });
        }
    }
    g.finish();
}

fn bench_profiles(c: &mut Criterion) {
    let lim = CartesianLimits::new(200.0, 100.0).unwrap();
    let mut g = c.benchmark_group("cartesian");
    for (name, poly) in paths() {
        g.bench_with_input(BenchmarkId::new("plan", name), &poly, |b, poly| {
            b.iter(|| CartesianPlan::new(black_box(poly.clone()), lim, &Options::default()).unwrap())
        });
        let plan = CartesianPlan::new(poly.clone(), lim, &Options::default()).unwrap();
        let times: Vec<f64> =
            (0..10_000).map(|k| plan.duration() * k as f64 / 9_999.0).collect();
        g.bench_with_input(BenchmarkId::new("state_10000_times", name), &plan, |b, plan| {
            b.iter(|| times.iter().map(|&t| plan.state(black_box(t)).speed).sum::<f64>())
        });
    }
    g.finish();
}

criterion_group!(benches, bench_lookahead, bench_profiles);
criterion_main!(benches);
