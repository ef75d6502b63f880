//! Tests of the quintic fit: a dense-LU oracle built from the textbook recursions, interpolation
//! and end conditions on uneven data, derivatives against finite differences, span polynomials,
//! polynomial reproduction, clamping and bad inputs.
#![allow(clippy::needless_range_loop)] // index loops mirror the formulas being checked

use super::*;
use faer::linalg::solvers::Solve;
use faer::Mat;

/// splitmix64, uniform in [0, 1): the tests need no extra crate.
struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn signed(&mut self) -> f64 {
        2.0 * self.uniform() - 1.0
    }
}

/// A random problem: `n` times whose neighbouring steps differ by up to a factor 100, `p`
/// columns of values, random end derivatives.
struct Problem {
    t: Vec<f64>,
    q: Vec<f64>,
    ends: [Vec<f64>; 4],
    p: usize,
}

fn problem(n: usize, p: usize, seed: u64) -> Problem {
    let mut rng = Rng(seed);
    let mut t = vec![1.5];
    for _ in 1..n {
        let h = 0.05 * 10f64.powf(-2.0 * rng.uniform());
        t.push(t[t.len() - 1] + h);
    }
    let q = (0..n * p).map(|_| 100.0 * rng.signed()).collect();
    let mut end = || (0..p).map(|_| 10.0 * rng.signed()).collect::<Vec<_>>();
    let ends = [end(), end(), end(), end()];
    Problem { t, q, ends, p }
}

fn fit(pb: &Problem) -> QuinticSpline {
    let [v0, a0, v1, a1] = &pb.ends;
    fit_quintic(&pb.t, &pb.q, v0, a0, v1, a1).unwrap()
}

/// `N_(i,deg)^(r)(x)` by the textbook recursions (Eq. 17 and its derivative, with 0/0 = 0),
/// intervals half-open except the last non-empty one, which is closed at the right end.
fn naive_basis(knots: &[f64], i: usize, deg: usize, r: usize, x: f64) -> f64 {
    let div = |a: f64, b: f64| if b == 0.0 { 0.0 } else { a / b };
    if deg == 0 {
        if r > 0 {
            return 0.0;
        }
        let end = knots[knots.len() - 1];
        let inside = knots[i] <= x && x < knots[i + 1];
        let last = x == end && knots[i] < knots[i + 1] && knots[i + 1] == end;
        return if inside || last { 1.0 } else { 0.0 };
    }
    let (a, b) = (knots[i + deg] - knots[i], knots[i + deg + 1] - knots[i + 1]);
    if r == 0 {
        div(x - knots[i], a) * naive_basis(knots, i, deg - 1, 0, x)
            + div(knots[i + deg + 1] - x, b) * naive_basis(knots, i + 1, deg - 1, 0, x)
    } else {
        deg as f64
            * (div(naive_basis(knots, i, deg - 1, r - 1, x), a)
                - div(naive_basis(knots, i + 1, deg - 1, r - 1, x), b))
    }
}

/// The oracle: the full dense collocation system in scipy's row order, solved by faer's dense
/// LU with partial pivoting. Returns row-major `(n + 4) x p` control points.
fn dense_oracle(pb: &Problem) -> Vec<f64> {
    let (t, p) = (&pb.t, pb.p);
    let n = t.len();
    let nt = n + 4;
    let knots = knot_vector(t);
    let row_spec = |row: usize| -> (f64, usize) {
        match row {
            0 => (t[0], 1),
            1 => (t[0], 2),
            r if r < n + 2 => (t[r - 2], 0),
            r => (t[n - 1], r - n - 1),
        }
    };
    let a = Mat::<f64>::from_fn(nt, nt, |row, col| {
        let (x, r) = row_spec(row);
        naive_basis(&knots, col, K, r, x)
    });
    let [v0, a0, v1, a1] = &pb.ends;
    let b = Mat::<f64>::from_fn(nt, p, |row, c| match row {
        0 => v0[c],
        1 => a0[c],
        r if r < n + 2 => pb.q[(r - 2) * p + c],
        r if r == n + 2 => v1[c],
        _ => a1[c],
    });
    let x = a.partial_piv_lu().solve(&b);
    let mut out = vec![0.0; nt * p];
    for j in 0..nt {
        for c in 0..p {
            out[j * p + c] = x[(j, c)];
        }
    }
    out
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

#[test]
fn matches_dense_lu_oracle() {
    for (seed, &n) in [2usize, 3, 4, 5, 7, 10, 25, 60].iter().enumerate() {
        let pb = problem(n, 3, 100 + seed as u64);
        let s = fit(&pb);
        let oracle = dense_oracle(&pb);
        let scale = max_abs(&oracle);
        let diff = s.control_points().iter().zip(&oracle).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(diff <= 1e-10 * scale, "n={n}: max diff {diff} vs scale {scale}");
    }
}

#[test]
fn span_constants_advanced_to_the_next_span_equal_those_loaded_there() {
    // Uneven steps (up to 100x between neighbours) and the six-fold end knots, every order.
    let pb = problem(12, 1, 9);
    let knots = knot_vector(&pb.t);
    let spans = pb.t.len() - 1;
    for max_deriv in 0..=K {
        let mut walked = SpanConsts::new(&knots, 0, max_deriv);
        for s in 1..spans {
            walked.advance(&knots);
            let loaded = SpanConsts::new(&knots, s, max_deriv);
            assert_eq!(walked.l, loaded.l);
            let bits = |t: &Table| t.map(|row| row.map(f64::to_bits));
            assert_eq!(bits(&walked.tri_inv), bits(&loaded.tri_inv), "span {s}, max_deriv {max_deriv}");
            assert_eq!(bits(&walked.dfac), bits(&loaded.dfac), "span {s}, max_deriv {max_deriv}");
        }
    }
}

#[test]
fn basis_and_end_rows_match_textbook_recursions() {
    let pb = problem(9, 1, 5);
    let t = &pb.t;
    let n = t.len();
    let knots = knot_vector(t);
    // Interpolation rows (division form, as in the fit): N_(l,k)(t_l) is an exact zero.
    for (i, &ti) in t.iter().enumerate().take(n - 1).skip(1) {
        let row = basis_at_knot(&knots, &KnotRecips::new(&knots), K + i);
        for c in 0..ORDER {
            let naive = naive_basis(&knots, i + c, K, 0, ti);
            let got = if c < K { row[c] } else { 0.0 };
            assert!((got - naive).abs() < 1e-12);
        }
        // The full triangle at the knot agrees (its last entry is the exact zero left out).
        let tri = SpanConsts::new(&knots, i, 0).triangle(&knots, ti);
        assert_eq!(tri[K][K], 0.0);
        for c in 0..K {
            assert!((tri[K][c] - row[c]).abs() < 1e-15);
        }
    }
    // The evaluation path: every derivative of every basis function on every span, at interior
    // points and at both ends of the span, through unit control points.
    let mut rng = Rng(8);
    for s in 0..n - 1 {
        let consts = SpanConsts::new(&knots, s, K);
        for f in [0.0, rng.uniform(), rng.uniform(), 0.999] {
            let x = t[s] + f * (t[s + 1] - t[s]);
            let tri = consts.triangle(&knots, x);
            for c in 0..ORDER {
                let mut unit = [0.0; ORDER];
                unit[c] = 1.0;
                let mut dcp = [[0.0; ORDER]; ORDER];
                consts.derivative_control_points(unit, &mut dcp);
                for r in 0..=K {
                    let naive = naive_basis(&knots, s + c, K, r, x);
                    let got = derivative(&tri, &dcp, r);
                    let scale = (t[s + 1] - t[s]).powi(-(r as i32));
                    assert!((got - naive).abs() < 1e-8 * scale, "s={s} f={f} c={c} r={r}: {got} vs {naive}");
                }
            }
        }
    }
    // The end rows of Eq. 22 against the textbook derivative recursion.
    for r in 1..=2 {
        let w = eq21_weights(&knots, r, r);
        for c in 0..=r {
            let naive = naive_basis(&knots, c, K, r, t[0]);
            assert!((w[c] - naive).abs() < 1e-9 * (1.0 + naive.abs()));
        }
        let m = n + 3;
        let w = eq21_weights(&knots, m, r);
        for c in 0..=r {
            let naive = naive_basis(&knots, m - r + c, K, r, t[n - 1]);
            assert!((w[c] - naive).abs() < 1e-9 * (1.0 + naive.abs()));
        }
    }
}

#[test]
fn interpolates_and_meets_end_conditions() {
    for (seed, &n) in [2usize, 3, 5, 10, 1000].iter().enumerate() {
        let pb = problem(n, 4, 7 + seed as u64);
        let s = fit(&pb);
        assert_eq!(s.n_control_points(), n + 4);
        assert_eq!(s.knots().len(), n + 10);
        assert_eq!(s.n_spans(), n - 1);
        assert_eq!(s.breakpoints(), &pb.t[..]);
        let mut vals = vec![0.0; n * 4];
        s.eval_many(&pb.t, 0, &mut vals).unwrap();
        let qscale = max_abs(&pb.q);
        for (i, (a, b)) in vals.iter().zip(&pb.q).enumerate() {
            assert!((a - b).abs() <= 1e-9 * qscale, "n={n} entry {i}: {a} vs {b}");
        }
        let mut out = [0.0; 4];
        for (end, time, deriv) in [(0, pb.t[0], 1), (1, pb.t[0], 2), (2, pb.t[n - 1], 1), (3, pb.t[n - 1], 2)] {
            s.eval(time, deriv, &mut out).unwrap();
            // The natural scale of a derivative of order r here: q / h_min^r.
            let hmin = pb.t.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min);
            let scale = qscale / hmin.powi(deriv as i32);
            for c in 0..4 {
                let want = pb.ends[end][c];
                assert!((out[c] - want).abs() <= 1e-9 * scale, "n={n} end {end} col {c}: {} vs {want}", out[c]);
            }
        }
    }
}

#[test]
fn reproduces_a_quintic_polynomial() {
    // Data from one quintic with its exact end derivatives: the spline is that quintic.
    let poly = |x: f64, r: usize| -> f64 {
        let c = [0.3, -1.2, 0.7, 2.0, -0.4, 0.05];
        (r..ORDER)
            .map(|i| {
                let f: f64 = (i - r + 1..=i).map(|v| v as f64).product();
                c[i] * f * x.powi((i - r) as i32)
            })
            .sum()
    };
    let t: Vec<f64> = vec![-1.0, -0.7, 0.1, 0.15, 1.3, 2.0, 2.02];
    let q: Vec<f64> = t.iter().map(|&x| poly(x, 0)).collect();
    let n = t.len();
    let s = fit_quintic(&t, &q, &[poly(t[0], 1)], &[poly(t[0], 2)], &[poly(t[n - 1], 1)], &[poly(t[n - 1], 2)]).unwrap();
    let mut out = [0.0];
    for i in 0..=200 {
        let x = -1.0 + 3.02 * i as f64 / 200.0;
        for r in 0..=K {
            s.eval(x, r, &mut out).unwrap();
            let want = poly(x, r);
            // Each derivative order loses about a factor 30 here: the shortest steps are 0.02
            // and 0.05 (scipy's own fit of this data does the same, within a factor 3-30).
            let tol = 1e-10 * 30f64.powi(r as i32);
            assert!((out[0] - want).abs() < tol * (1.0 + want.abs()), "x={x} r={r}: {} vs {want}", out[0]);
        }
    }
}

#[test]
fn derivatives_match_finite_differences() {
    let pb = problem(40, 2, 11);
    let s = fit(&pb);
    let mut rng = Rng(3);
    let (t0, t1) = (s.t_start(), s.t_end());
    let mut lo = [0.0; 2];
    let mut hi = [0.0; 2];
    let mut d = [0.0; 2];
    for _ in 0..200 {
        let x = t0 + (t1 - t0) * (0.01 + 0.98 * rng.uniform());
        let h = 1e-6;
        for r in 0..=3 {
            s.eval(x - h, r, &mut lo).unwrap();
            s.eval(x + h, r, &mut hi).unwrap();
            s.eval(x, r + 1, &mut d).unwrap();
            let mut d2 = [0.0; 2];
            s.eval(x, (r + 2).min(K), &mut d2).unwrap();
            for c in 0..2 {
                let fd = (hi[c] - lo[c]) / (2.0 * h);
                // Central differences are exact to O(h^2 f'''), and to rounding in f / h.
                let tol = 1e-5 * (1.0 + d[c].abs() + d2[c].abs() * h) + 1e-9 * lo[c].abs() / h;
                assert!((fd - d[c]).abs() <= tol, "x={x} r={r} c={c}: fd {fd} vs {}", d[c]);
            }
        }
    }
}

#[test]
fn span_polynomials_match_eval() {
    let pb = problem(30, 3, 21);
    let s = fit(&pb);
    let b = s.breakpoints().to_vec();
    let mut all = vec![[0.0; ORDER]; 3];
    let mut out = [0.0; 3];
    for span in 0..s.n_spans() {
        s.span_polynomials(span, &mut all).unwrap();
        for c in 0..3 {
            let poly = s.span_polynomial(span, c).unwrap();
            assert_eq!(poly, all[c]);
            for f in [0.0, 0.25, 0.5, 0.9, 1.0] {
                let x = b[span] + f * (b[span + 1] - b[span]);
                let tau = x - b[span];
                for r in 0..=3 {
                    // The r-th derivative of sum c_i tau^i.
                    let want: f64 = (r..ORDER)
                        .map(|i| {
                            let fac: f64 = (i - r + 1..=i).map(|v| v as f64).product();
                            poly[i] * fac * tau.powi((i - r) as i32)
                        })
                        .sum();
                    // The monomial form cancels: scale by the sum of the magnitudes of its terms.
                    let terms: f64 = (r..ORDER)
                        .map(|i| {
                            let fac: f64 = (i - r + 1..=i).map(|v| v as f64).product();
                            (poly[i] * fac * tau.powi((i - r) as i32)).abs()
                        })
                        .sum();
                    s.eval(x, r, &mut out).unwrap();
                    let scale = 1.0 + out[c].abs() + terms;
                    assert!((out[c] - want).abs() <= 1e-12 * scale, "span {span} col {c} r {r}: {} vs {want}", out[c]);
                }
            }
        }
    }
    assert!(s.span_polynomial(s.n_spans(), 0).is_err());
    assert!(s.span_polynomial(0, 3).is_err());
    assert!(s.span_polynomials(0, &mut [[0.0; ORDER]; 2]).is_err());
}

#[test]
fn eval_many_agrees_with_eval_in_any_order_and_clamps() {
    let pb = problem(50, 2, 31);
    let s = fit(&pb);
    let (t0, t1) = (s.t_start(), s.t_end());
    let mut rng = Rng(9);
    let mut sorted: Vec<f64> = (0..500).map(|_| t0 - 0.1 + (t1 - t0 + 0.2) * rng.uniform()).collect();
    sorted.extend_from_slice(&pb.t);
    sorted.extend([f64::NEG_INFINITY, f64::INFINITY, t0, t1]);
    sorted.sort_by(f64::total_cmp);
    let shuffled: Vec<f64> = {
        let mut v = sorted.clone();
        for i in (1..v.len()).rev() {
            let j = (rng.uniform() * (i + 1) as f64) as usize;
            v.swap(i, j.min(i));
        }
        v
    };
    let m = sorted.len();
    for times in [&sorted, &shuffled] {
        let mut all = vec![0.0; 4 * m * 2];
        s.eval_many_derivs(times, 3, &mut all).unwrap();
        for r in 0..=3 {
            let mut many = vec![0.0; m * 2];
            s.eval_many(times, r, &mut many).unwrap();
            assert_eq!(&many[..], &all[r * m * 2..(r + 1) * m * 2]);
            let mut one = [0.0; 2];
            for (i, &x) in times.iter().enumerate() {
                s.eval(x, r, &mut one).unwrap();
                assert_eq!(&one[..], &many[i * 2..i * 2 + 2]);
                // Clamping: outside the domain, the state at the nearer end.
                let mut clamped = [0.0; 2];
                s.eval(x.clamp(t0, t1), r, &mut clamped).unwrap();
                assert_eq!(one, clamped);
            }
        }
    }
}

#[test]
fn from_parts_round_trips_and_validates() {
    let pb = problem(6, 2, 41);
    let s = fit(&pb);
    let back = QuinticSpline::from_parts(s.knots().to_vec(), s.control_points().to_vec(), 2).unwrap();
    assert_eq!(back, s);
    assert!(QuinticSpline::from_parts(vec![0.0; 11], vec![], 0).is_err());
    assert!(QuinticSpline::from_parts(s.knots().to_vec(), s.control_points()[1..].to_vec(), 2).is_err());
    let mut knots = s.knots().to_vec();
    knots[0] -= 1.0;
    assert!(QuinticSpline::from_parts(knots, s.control_points().to_vec(), 2).is_err());
    let mut knots = s.knots().to_vec();
    knots[7] = knots[6];
    assert_eq!(QuinticSpline::from_parts(knots, s.control_points().to_vec(), 2).unwrap_err().index(), Some(7));
    let mut knots = s.knots().to_vec();
    knots[3] = f64::NAN;
    assert!(QuinticSpline::from_parts(knots, s.control_points().to_vec(), 2).is_err());
    let mut cp = s.control_points().to_vec();
    cp[5] = f64::INFINITY;
    assert!(QuinticSpline::from_parts(s.knots().to_vec(), cp, 2).is_err());
}

#[test]
fn at_rest_is_zero_end_derivatives() {
    let pb = problem(8, 2, 51);
    let s = fit_quintic_at_rest(&pb.t, &pb.q, 2).unwrap();
    let z = [0.0; 2];
    assert_eq!(s, fit_quintic(&pb.t, &pb.q, &z, &z, &z, &z).unwrap());
    let mut out = [0.0; 2];
    for (x, r) in [(s.t_start(), 1), (s.t_start(), 2), (s.t_end(), 1), (s.t_end(), 2)] {
        s.eval(x, r, &mut out).unwrap();
        assert!(out.iter().all(|v| v.abs() < 1e-6), "{out:?}");
    }
}

#[test]
fn bad_inputs_are_errors() {
    let z = [0.0];
    let ok_t = [0.0, 1.0, 2.0];
    let ok_q = [0.0, 1.0, 0.5];
    let f = |t: &[f64], q: &[f64]| fit_quintic(t, q, &z, &z, &z, &z);
    assert!(f(&ok_t, &ok_q).is_ok());
    // Too few points.
    assert!(f(&[0.0], &[1.0]).is_err());
    assert!(f(&[], &[]).is_err());
    // Not strictly increasing: the index of the second time.
    let e = f(&[0.0, 1.0, 1.0], &ok_q).unwrap_err();
    assert_eq!(e.index(), Some(2));
    assert!(e.message().contains("t[1] = 1") && e.message().contains("t[2] = 1"), "{}", e.message());
    assert_eq!(f(&[0.0, 2.0, 1.0], &ok_q).unwrap_err().index(), Some(2));
    // Non-finite times, values and end conditions.
    assert_eq!(f(&[0.0, f64::NAN, 2.0], &ok_q).unwrap_err().index(), Some(1));
    assert_eq!(f(&[0.0, 1.0, f64::INFINITY], &ok_q).unwrap_err().index(), Some(2));
    assert_eq!(f(&ok_t, &[0.0, 1.0, f64::NAN]).unwrap_err().index(), Some(2));
    let two = [0.0, 0.0];
    let e = fit_quintic(&[0.0, 1.0], &[0.0, 1.0, 2.0, f64::NEG_INFINITY], &two, &two, &two, &two).unwrap_err();
    assert_eq!(e.index(), Some(1));
    assert!(e.message().contains("q[1][1]"), "{}", e.message());
    let bad = [0.0, f64::NAN];
    assert_eq!(fit_quintic(&[0.0, 1.0], &[0.0; 4], &two, &two, &bad, &two).unwrap_err().index(), Some(1));
    // Mismatched lengths.
    assert!(f(&ok_t, &[0.0, 1.0]).is_err());
    assert!(fit_quintic(&ok_t, &ok_q, &z, &two, &z, &z).is_err());
    assert!(fit_quintic(&ok_t, &ok_q, &z, &z, &z, &[]).is_err());
    // Time steps so extreme that the system overflows or degenerates: an error, not NaN.
    assert!(f(&[0.0, 1e-310, 1.0], &ok_q).is_err());
    assert!(f(&[-1e308, 0.0, 1e308], &ok_q).is_err());
    // Zero columns is accepted (as scipy accepts an empty y): an empty spline on the knots.
    let s = fit_quintic(&ok_t, &[], &[], &[], &[], &[]).unwrap();
    assert_eq!(s.columns(), 0);
    assert!(s.eval(0.5, 0, &mut []).is_ok());

    let s = f(&ok_t, &ok_q).unwrap();
    let mut out = [0.0];
    assert!(s.eval(f64::NAN, 0, &mut out).is_err());
    assert!(s.eval(0.5, 6, &mut out).is_err());
    assert!(s.eval(0.5, 0, &mut [0.0; 2]).is_err());
    assert_eq!(s.eval_many(&[0.0, f64::NAN], 0, &mut [0.0; 2]).unwrap_err().index(), Some(1));
    assert!(s.eval_many(&[0.0, 1.0], 0, &mut [0.0; 3]).is_err());
    assert!(s.eval_many_derivs(&[0.0], 3, &mut [0.0; 3]).is_err());
    assert!(s.eval_many_derivs(&[0.0], 6, &mut [0.0; 7]).is_err());
    assert!(s.eval_many_derivs(&[f64::NAN], 1, &mut [0.0; 2]).is_err());
}

#[test]
fn a_fit_whose_derivatives_overflow_is_refused_and_a_normal_one_passes() {
    // A second derivative of 1e300 at the end, 1 ms after the last but one time: the fourth and
    // fifth derivatives are far beyond float64 (the Python fuzz finding F10).
    let t = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 8.001];
    let (q, z) = (vec![0.0; 27], [0.0; 3]);
    let e = fit_quintic(&t, &q, &z, &z, &z, &[1e300, 0.0, 0.0]).unwrap_err();
    assert!(matches!(e, PlanError::InvalidInput { .. }) && e.message().contains("not finite"), "{e}");
    // The planner's fit does not check (its data are inside the envelope; the certificate
    // checks every value it evaluates), so the same data fit, and their check fails.
    let spline = fit_quintic_unchecked(&t, &q, &z, &z, &z, &[1e300, 0.0, 0.0]).unwrap();
    assert!(spline.check_finite_derivatives().is_err());
    // Every evaluation of a spline that passes is finite, at every derivative order.
    let pb = problem(40, 3, 11);
    let ok = fit(&pb);
    ok.check_finite_derivatives().unwrap();
    let times: Vec<f64> = (0..=400).map(|k| pb.t[0] + (pb.t[39] - pb.t[0]) * k as f64 / 400.0).collect();
    let mut out = vec![0.0; 6 * times.len() * 3];
    ok.eval_many_derivs(&times, 5, &mut out).unwrap();
    assert!(out.iter().all(|v| v.is_finite()));
}

/// Double-double arithmetic (a value `hi + lo` to about 1e-32): the exact reference of the
/// rounding test below, accurate far beyond the float evaluation it checks.
#[derive(Clone, Copy)]
struct Dd(f64, f64);

impl Dd {
    fn of(x: f64) -> Dd {
        Dd(x, 0.0)
    }
    fn renorm(s: f64, e: f64) -> Dd {
        let hi = s + e;
        Dd(hi, e - (hi - s))
    }
    fn add(self, o: Dd) -> Dd {
        let s = self.0 + o.0;
        let v = s - self.0;
        let e = (self.0 - (s - v)) + (o.0 - v);
        Dd::renorm(s, e + self.1 + o.1)
    }
    fn sub(self, o: Dd) -> Dd {
        self.add(Dd(-o.0, -o.1))
    }
    fn mul(self, o: Dd) -> Dd {
        let p = self.0 * o.0;
        let e = self.0.mul_add(o.0, -p) + self.0 * o.1 + self.1 * o.0;
        Dd::renorm(p, e)
    }
    fn div(self, o: Dd) -> Dd {
        let q1 = self.0 / o.0;
        let r = self.sub(o.mul(Dd::of(q1)));
        let q2 = r.0 / o.0;
        let r = r.sub(o.mul(Dd::of(q2)));
        Dd::renorm(q1, q2).add(Dd::of(r.0 / o.0))
    }
}

/// `S^(r)(x)` of column `c` on span `s` in double-double: Eq. 21's derivative control points
/// and the Cox–de Boor basis of degree `k - r` (Eqs. 16-17), from the float knots and control
/// points taken as exact.
fn dd_derivative(spline: &QuinticSpline, s: usize, c: usize, r: usize, x: f64) -> Dd {
    let (u, p) = (spline.knots(), spline.columns());
    let l = s + K;
    let at = |i: usize| Dd::of(u[i]);
    let mut d: Vec<Dd> = (l - K..=l).map(|i| Dd::of(spline.control_points()[i * p + c])).collect();
    for level in 1..=r {
        // d^(level)_i, i = l-k+level ..= l.
        d = (0..d.len() - 1)
            .map(|m| {
                let i = l - K + level + m;
                let f = Dd::of((K - level + 1) as f64).div(at(i + K - level + 1).sub(at(i)));
                f.mul(d[m + 1].sub(d[m]))
            })
            .collect();
    }
    // N_(i, deg)(x) for i = l-deg ..= l.
    let deg = K - r;
    let mut n = vec![Dd::of(1.0)];
    for e in 1..=deg {
        let mut next = vec![Dd::of(0.0); e + 1];
        for (m, &nm) in n.iter().enumerate() {
            let i = l - (e - 1) + m;
            // N_(i, e-1) feeds N_(i-1, e) (right term) and N_(i, e) (left term).
            let right = at(i + e).sub(Dd::of(x)).div(at(i + e).sub(at(i)));
            let left = Dd::of(x).sub(at(i)).div(at(i + e).sub(at(i)));
            next[m] = next[m].add(right.mul(nm));
            next[m + 1] = next[m + 1].add(left.mul(nm));
        }
        n = next;
    }
    d.iter().zip(&n).fold(Dd::of(0.0), |acc, (&dm, &nm)| acc.add(dm.mul(nm)))
}

#[test]
fn evaluation_rounding_bounds_the_float_evaluation_on_microsecond_spans() {
    // Spans of 1-30 µs at t ~ 40 s (a stretched trajectory's), and one of 10 ms: the float
    // third derivative rounds by a visible fraction of itself there.
    let mut rng = Rng(5);
    let mut t = vec![40.0];
    for k in 1..30 {
        let h = if k == 15 { 1e-2 } else { 1e-6 * (1.0 + 29.0 * rng.uniform()) };
        t.push(t[k - 1] + h);
    }
    let mut knots = vec![t[0]; 5];
    knots.extend(&t);
    knots.extend([t[29]; 5]);
    let p = 2;
    let cp: Vec<f64> = (0..(knots.len() - 6) * p).map(|_| rng.signed()).collect();
    let spline = QuinticSpline::from_parts(knots, cp, p).unwrap();
    let (exact_only, coarse_too) = ([[0.0; ORDER]; 2], [[f64::INFINITY; ORDER]; 2]);
    let mut worst_share = 0.0f64;
    for s in 0..spline.n_spans() {
        let (mut bound, mut coarse) = ([[0.0; ORDER]; 2], [[0.0; ORDER]; 2]);
        spline.evaluation_rounding(s, 3, &exact_only, &mut bound);
        spline.evaluation_rounding(s, 3, &coarse_too, &mut coarse);
        let (b0, b1) = (spline.breakpoints()[s], spline.breakpoints()[s + 1]);
        let times: Vec<f64> = (0..=16).map(|k| b0 + (b1 - b0) * k as f64 / 16.0).filter(|&x| x < b1).collect();
        let mut out = vec![0.0; 4 * times.len() * p];
        spline.eval_many_derivs(&times, 3, &mut out).unwrap();
        for c in 0..p {
            for r in 0..=3 {
                assert!(bound[c][r].is_finite() && bound[c][r] >= 0.0);
                // The a priori bound is looser (it is only used where it is negligible).
                assert!(coarse[c][r] >= bound[c][r], "span {s} column {c} order {r}");
                for (i, &x) in times.iter().enumerate() {
                    let exact = dd_derivative(&spline, s, c, r, x);
                    let err = ((out[(r * times.len() + i) * p + c] - exact.0) - exact.1).abs();
                    assert!(err <= bound[c][r], "span {s} column {c} order {r} at {x}: error {err:e} > {:e}", bound[c][r]);
                    worst_share = worst_share.max(err / bound[c][r]);
                }
            }
        }
    }
    // Not vacuous, and not loose by orders of magnitude: somewhere the float evaluation is off
    // by a sizeable part of its bound (0.099 of it when written).
    assert!(worst_share > 0.02, "{worst_share}");
}
