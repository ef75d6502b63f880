//! Criterion benches of stage 5, the quintic B-spline fit: fits of 686 x 4 (the reference path's
//! size) and 100,000 x 4 points with uneven time steps, and the evaluation of position,
//! velocity, acceleration and jerk at 10,000 sorted times.

use cobotraj_core::bspline::{fit_quintic, QuinticSpline};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::hint::black_box;

const COLUMNS: usize = 4;

/// Fixed pseudo-random data (splitmix64): time steps between 1 and 10 ms, neighbouring steps
/// differing by up to a factor 10, smooth-ish joint values in rad.
fn data(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut state = 0x5EED_u64;
    let mut uniform = move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut t = Vec::with_capacity(n);
    let mut time = 0.0;
    for _ in 0..n {
        t.push(time);
        time += 0.001 * 10f64.powf(uniform());
    }
    let q = t
        .iter()
        .flat_map(|&x| (0..COLUMNS).map(move |c| (0.3 * x + c as f64).sin()))
        .zip(std::iter::repeat_with(uniform))
        .map(|(v, u)| v + 1e-3 * u)
        .collect();
    (t, q)
}

fn fit(t: &[f64], q: &[f64]) -> QuinticSpline {
    let z = [0.0; COLUMNS];
    fit_quintic(t, q, &z, &z, &z, &z).unwrap()
}

fn bench_fit(c: &mut Criterion) {
    let mut g = c.benchmark_group("bspline_fit");
    for n in [686, 100_000] {
        let (t, q) = data(n);
        g.bench_with_input(BenchmarkId::new("fit_x4", n), &(t, q), |b, (t, q)| {
            b.iter(|| fit(black_box(t), black_box(q)))
        });
    }
    g.finish();
}

fn bench_eval(c: &mut Criterion) {
    let (t, q) = data(686);
    let s = fit(&t, &q);
    let m = 10_000;
    let times: Vec<f64> =
        (0..m).map(|k| s.t_start() + (s.t_end() - s.t_start()) * k as f64 / (m - 1) as f64).collect();
    let mut g = c.benchmark_group("bspline_eval");
    let mut all = vec![0.0; 4 * m * COLUMNS];
    g.bench_function("derivs_0_to_3_at_10000_sorted", |b| {
        b.iter(|| s.eval_many_derivs(black_box(&times), 3, &mut all).unwrap())
    });
    let mut one = vec![0.0; m * COLUMNS];
    g.bench_function("eval_many_x4_derivs_at_10000_sorted", |b| {
        b.iter(|| {
            for r in 0..=3 {
                s.eval_many(black_box(&times), r, &mut one).unwrap();
            }
        })
    });
    g.finish();
}

criterion_group!(benches, bench_fit, bench_eval);
criterion_main!(benches);
