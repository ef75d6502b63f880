//! Tests of the certification: exact joint extrema against very dense sampling, a polynomial with
//! known interior extrema, time scaling, the tool ratios against an independent 10 kHz
//! finite-difference check, the reference path (not certified, violations at its sharp
//! corners), and bad inputs.
//!
//! `COBOTRAJ_CERTIFY_SWEEP` sets the number of random splines of the sweep (default 4).

use super::tool::{eval_poly, span_poly};
use super::*;
use crate::bspline::{fit_quintic, fit_quintic_at_rest};
use crate::cartesian::CartesianPlan;
use crate::lookahead::CartesianLimits;
use crate::kinematics::MAX_DOF;
use crate::path::{reference_path, Point, Polyline};
use crate::tolerances::RANGE_SLACK_RAD;

/// xorshift64*, uniform in [0, 1): the tests need no extra crate.
struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn signed(&mut self) -> f64 {
        2.0 * self.uniform() - 1.0
    }
}

fn arm() -> Robot {
    Robot::paper_arm(60.0).unwrap()
}

/// Joint limits of `p` joints: range `[-half, half]`, and `v`, `a`, `j` everywhere.
fn joint_limits(p: usize, half: f64, v: f64, a: f64, j: Option<f64>) -> JointLimits {
    JointLimits {
        range_lo: vec![-half; p],
        range_hi: vec![half; p],
        v_max: vec![v; p],
        a_max: vec![a; p],
        j_max: j.map(|j| vec![j; p]),
    }
}

/// Limits whose ratios are the raw values (joint and tool limits 1, range centred on 0 with
/// half-width 1), jerk included.
fn unit_limits(p: usize) -> Limits {
    Limits {
        joint: joint_limits(p, 1.0, 1.0, 1.0, Some(1.0)),
        tool_v_max: 1.0,
        tool_a_max: 1.0,
        tool_j_max: Some(1.0),
        corridor: None,
    }
}

fn ratio(c: &Certificate, kind: LimitKind) -> f64 {
    c.max_ratio[kind as usize]
}

/// A random 4-column spline: `n` points, neighbouring time steps differing by up to a factor
/// 10 (so that the fit rings), values and end derivatives of order 1.
/// `limits` with a 1 mm corridor around the polyline of the tool's positions at the spline's
/// breakpoints, shifted by 0.2 mm so that the deviation is never zero.
fn with_corridor(limits: Limits, spline: &QuinticSpline) -> Limits {
    let b = spline.breakpoints();
    let mut q = vec![0.0; b.len() * spline.columns()];
    spline.eval_many_derivs(b, 0, &mut q).unwrap();
    let pts = arm().fk_positions(&q).unwrap().into_iter().map(|x| [x[0] + 0.2, x[1], x[2]]).collect();
    limits.with_corridor(pts, 1.0)
}

fn random_spline(rng: &mut Rng, n: usize) -> QuinticSpline {
    let p = 4;
    let mut t = vec![0.0];
    for _ in 1..n {
        t.push(t[t.len() - 1] + 0.2 * 10f64.powf(rng.uniform()));
    }
    let q: Vec<f64> = (0..n * p).map(|_| rng.signed()).collect();
    let mut end = || (0..p).map(|_| rng.signed()).collect::<Vec<f64>>();
    let (v0, a0, v1, a1) = (end(), end(), end(), end());
    fit_quintic(&t, &q, &v0, &a0, &v1, &a1).unwrap()
}

/// The reference scenario (`docs/pages/reference-path.md`): the paper arm's closed-form IK of the reference path,
/// fitted at rest with the Cartesian plan's times (200 mm/s, 100 mm/s²).
fn reference_spline() -> (QuinticSpline, Vec<Point>) {
    let pts = reference_path();
    let robot = arm();
    let q = robot.ik_path(&pts, None, &Default::default()).unwrap();
    let plan = CartesianPlan::new(
        Polyline::new(&pts).unwrap(),
        CartesianLimits::new(200.0, 100.0).unwrap(),
        &Default::default(),
    )
    .unwrap();
    assert_eq!(plan.times.len(), pts.len());
    (fit_quintic_at_rest(&plan.times, &q, robot.dof()).unwrap(), pts)
}

/// Every span's exact joint maxima, read off the violations: with limits of 1e-9 every
/// (span, kind, joint) violates, and its peak's ratio times 1e-9 (the range: plus
/// RANGE_SLACK_RAD) is the maximum itself.
fn exact_maxima(spline: &QuinticSpline) -> Vec<Peak> {
    let tiny = 1e-9;
    let p = spline.columns();
    let limits = Limits {
        joint: joint_limits(p, tiny, tiny, tiny, Some(tiny)),
        tool_v_max: f64::INFINITY,
        tool_a_max: f64::INFINITY,
        tool_j_max: None,
        corridor: None,
    };
    let opts = CertifyOptions { max_sample_dt: f64::INFINITY, ..Default::default() };
    let c = certify(spline, 1.0, &arm(), &limits, &opts).unwrap();
    assert!(!c.ok);
    assert_eq!(c.violations.len(), spline.n_spans() * 4 * p);
    c.violations
}

/// Exact joint bounds against 1e5 samples per span: never below a sample (beyond rounding), and
/// within 1e-9 (relative) of the densest sample.
#[test]
fn certify_exact_joint_bounds_match_dense_sampling() {
    let sweeps: usize =
        std::env::var("COBOTRAJ_CERTIFY_SWEEP").ok().and_then(|v| v.parse().ok()).unwrap_or(4);
    let dense = 100_000;
    let p = 4;
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let mut buf = vec![0.0; 4 * (dense + 1) * p];
    for sweep in 0..sweeps {
        let spline = random_spline(&mut rng, 5);
        let peaks = exact_maxima(&spline);
        let b = spline.breakpoints();
        for span in 0..spline.n_spans() {
            let times: Vec<f64> =
                (0..=dense).map(|k| b[span] + (b[span + 1] - b[span]) * (k as f64 / dense as f64)).collect();
            spline.eval_many_derivs(&times, 3, &mut buf).unwrap();
            let m = (dense + 1) * p;
            for r in 0..4 {
                for j in 0..p {
                    let sampled = (0..=dense).map(|i| buf[r * m + i * p + j].abs()).fold(0.0, f64::max);
                    let peak = peaks
                        .iter()
                        .find(|pk| pk.span == span && pk.kind as usize == r && pk.joint == Some(j))
                        .unwrap();
                    // The range's half-width carries the rounding slack of the IK.
                    let exact = peak.ratio * if r == 0 { 1e-9 + RANGE_SLACK_RAD } else { 1e-9 };
                    let scale = exact.max(1.0);
                    let what = format!("sweep {sweep} span {span} {} joint {j}", peak.kind.name());
                    assert!(exact >= sampled - 1e-14 * scale, "{what}: exact {exact} < sample {sampled}");
                    assert!(exact - sampled <= 1e-9 * scale, "{what}: exact {exact}, dense {sampled}");
                    assert!(peak.time >= b[span] && peak.time <= b[span + 1], "{what}: time {}", peak.time);
                }
            }
        }
    }
}

/// The smootherstep `6t^5 - 15t^4 + 10t^3` (reproduced exactly by the fit at rest): velocity
/// peak 1.875 at t = 0.5, acceleration peak 10/sqrt(3) at t = (3 - sqrt 3)/6, both inside spans;
/// jerk peak 60 at the ends; position in [0, 1].
#[test]
fn certify_known_interior_extrema() {
    let t: [f64; 5] = [0.0, 0.3, 0.45, 0.7, 1.0];
    let scale = [1.0, -2.0, 0.5, 3.0];
    let q: Vec<f64> = t
        .iter()
        .flat_map(|&x| scale.map(|c| c * (6.0 * x.powi(5) - 15.0 * x.powi(4) + 10.0 * x.powi(3))))
        .collect();
    let spline = fit_quintic_at_rest(&t, &q, 4).unwrap();
    let mut limits = unit_limits(4);
    limits.joint.range_lo = vec![-10.0; 4];
    limits.joint.range_hi = vec![10.0; 4];
    let c = certify(&spline, 1.0, &arm(), &limits, &CertifyOptions::default()).unwrap();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);

    let v = c.worst[LimitKind::JointVelocity as usize].unwrap();
    assert!(close(v.ratio, 1.875 * 3.0), "{v:?}");
    assert_eq!((v.joint, v.span), (Some(3), 2));
    assert!((v.time - 0.5).abs() < 1e-9, "{v:?}");

    let a = c.worst[LimitKind::JointAcceleration as usize].unwrap();
    assert!(close(a.ratio, 10.0 / 3f64.sqrt() * 3.0), "{a:?}");
    assert_eq!(a.joint, Some(3));
    let t_a = if a.span == 0 { (3.0 - 3f64.sqrt()) / 6.0 } else { (3.0 + 3f64.sqrt()) / 6.0 };
    assert!((a.time - t_a).abs() < 1e-7, "{a:?}");

    let j = c.worst[LimitKind::JointJerk as usize].unwrap();
    assert!(close(j.ratio, 60.0 * 3.0), "{j:?}");
    let r = c.worst[LimitKind::JointRange as usize].unwrap();
    assert!(close(r.ratio, 3.0 / 10.0), "{r:?}");

    // Every joint's own peak: its limit set to that peak, the joint's ratio is exactly 1.
    for (jnt, &k) in scale.iter().enumerate() {
        let mut lim = limits.clone();
        lim.joint.v_max[jnt] = 1.875 * k.abs() * (1.0 - 1e-9);
        let c = certify(&spline, 1.0, &arm(), &lim, &CertifyOptions::default()).unwrap();
        let vv: Vec<&Peak> = c
            .violations
            .iter()
            .filter(|p| p.kind == LimitKind::JointVelocity && p.joint == Some(jnt))
            .collect();
        assert_eq!(vv.len(), 1, "joint {jnt}: {vv:?}");
        assert!(vv[0].span == 2 && close(vv[0].ratio, 1.0 / (1.0 - 1e-9)), "joint {jnt}: {vv:?}");
    }
}

/// s = 2 halves velocity ratios, quarters accelerations, eighths jerks (joint and tool), leaves
/// the range alone, and doubles the times. With `max_sample_dt = inf` both certify the same
/// spline times, so the tool ratios scale exactly too.
#[test]
fn certify_time_scaling() {
    let mut rng = Rng(7);
    let spline = random_spline(&mut rng, 8);
    let limits = with_corridor(unit_limits(4), &spline);
    let opts =
        CertifyOptions { max_sample_dt: f64::INFINITY, min_samples_per_span: 64, ..Default::default() };
    let c1 = certify(&spline, 1.0, &arm(), &limits, &opts).unwrap();
    let c2 = certify(&spline, 2.0, &arm(), &limits, &opts).unwrap();
    // The same samples on the curve: the derived certificate is the sampled one.
    let derived = c1.time_scaled(2.0);
    for kind in LimitKind::ALL {
        let (r1, r2) = (ratio(&c1, kind), ratio(&c2, kind));
        let want = r1 / 2f64.powi(kind.time_order());
        assert!(r1 > 0.0 && (r2 - want).abs() <= 1e-12 * want, "{}: {r1} -> {r2}", kind.name());
        assert!((ratio(&derived, kind) - r2).abs() <= 1e-12 * r2, "{}", kind.name());
        let (w1, w2) = (c1.worst[kind as usize].unwrap(), c2.worst[kind as usize].unwrap());
        assert_eq!(w2.span, w1.span, "{}", kind.name());
        assert!((w2.time - 2.0 * w1.time).abs() < 1e-12, "{}", kind.name());
        assert!((derived.worst[kind as usize].unwrap().time - w2.time).abs() < 1e-12, "{}", kind.name());
    }
    assert_eq!(derived.violations.len(), c2.violations.len());
    assert_eq!(derived.ok, c2.ok);
}

/// The tool maxima of an independent check: FK positions at 10 kHz (scaled time), speed and
/// acceleration by central differences at 0.1 ms, jerk by the third central difference at 1 ms
/// steps, all windows inside the trajectory. Each difference is a positive-weight average of
/// the derivative over its window, so it never exceeds the derivative's true maximum.
fn fd_tool_maxima(spline: &QuinticSpline, s: f64, robot: &Robot) -> [f64; 3] {
    let dt = 1e-4;
    let n = ((s * (spline.t_end() - spline.t_start())) / dt).floor() as usize;
    let times: Vec<f64> = (0..=n).map(|i| spline.t_start() + i as f64 * dt / s).collect();
    let mut q = vec![0.0; times.len() * robot.dof()];
    spline.eval_many(&times, 0, &mut q).unwrap();
    let x = robot.fk_positions(&q).unwrap();
    let len = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let comb = |i: usize, w: &[(isize, f64)]| {
        let mut v = [0.0; 3];
        for &(o, c) in w {
            let p = x[(i as isize + o) as usize];
            for k in 0..3 {
                v[k] += c * p[k];
            }
        }
        len(v)
    };
    let mut out = [0.0f64; 3];
    for i in 1..n {
        out[0] = out[0].max(comb(i, &[(1, 0.5), (-1, -0.5)]) / dt);
        out[1] = out[1].max(comb(i, &[(1, 1.0), (0, -2.0), (-1, 1.0)]) / (dt * dt));
    }
    let (k, h) = (10usize, 10.0 * dt);
    for i in 2 * k..n.saturating_sub(2 * k) {
        let k = k as isize;
        out[2] = out[2].max(comb(i, &[(2 * k, 0.5), (k, -1.0), (-k, 1.0), (-2 * k, -0.5)]) / (h * h * h));
    }
    out
}

/// Certified ≤ 1 ⇒ the 10 kHz check ≤ 1 + 1e-6: with every tool limit set to its certified
/// maximum (ratio exactly 1), the independent check stays below it, on the reference path's
/// spline (sharp corners, the hardest case) at two time scales. The certificate is also tight:
/// within 2% of the check.
#[test]
fn certify_tool_ratios_hold_at_10_khz() {
    let (spline, _) = reference_spline();
    let robot = arm();
    for s in [1.0, 1.37] {
        let c = certify(&spline, s, &robot, &unit_limits(4), &CertifyOptions::default()).unwrap();
        let fd = fd_tool_maxima(&spline, s, &robot);
        for (k, kind) in
            [LimitKind::ToolSpeed, LimitKind::ToolAcceleration, LimitKind::ToolJerk].into_iter().enumerate()
        {
            let cert = ratio(&c, kind);
            assert!(
                fd[k] / cert <= 1.0 + 1e-6,
                "s = {s}, {}: certified {cert}, 10 kHz check {}",
                kind.name(),
                fd[k]
            );
            assert!(
                fd[k] / cert >= 0.98,
                "s = {s}, {}: certified {cert}, 10 kHz check {}",
                kind.name(),
                fd[k]
            );
        }
    }
}

/// The paper read literally (Cartesian times, quintic fit) is not certified: the tool reaches
/// about 2.6 a_m (`docs/pages/certificate.md`), and the worst violations sit at the sharp corners (330, 50) and
/// (280, 50).
#[test]
fn certify_reference_path_violates_at_sharp_corners() {
    let (spline, pts) = reference_spline();
    let robot = arm();
    let limits =
        Limits { joint: robot.limits().clone(), tool_v_max: 200.0, tool_a_max: 100.0, tool_j_max: None, corridor: None };
    let c = certify(&spline, 1.0, &robot, &limits, &CertifyOptions::default()).unwrap();
    assert!(!c.ok);
    let acc = ratio(&c, LimitKind::ToolAcceleration);
    assert!((2.3..2.9).contains(&acc), "tool acceleration ratio {acc}");
    assert!(
        c.worst[LimitKind::JointJerk as usize].is_none() && c.worst[LimitKind::ToolJerk as usize].is_none()
    );
    assert_eq!(ratio(&c, LimitKind::ToolJerk), 0.0);

    let corner =
        |x: f64, y: f64| pts.iter().position(|p| (p[0] - x).abs() < 1e-9 && (p[1] - y).abs() < 1e-9).unwrap();
    let corners = [corner(330.0, 50.0), corner(280.0, 50.0)];
    // Spans i - 1 and i meet at point i; the overshoot spreads a few spans either side.
    let near = |span: usize, i: usize| span + 3 >= i && span <= i + 2;
    let worst = c.worst[LimitKind::ToolAcceleration as usize].unwrap();
    assert!(
        corners.iter().any(|&i| near(worst.span, i)),
        "worst at span {}, corners {corners:?}",
        worst.span
    );
    for &i in &corners {
        let here = c
            .violations
            .iter()
            .filter(|p| p.kind == LimitKind::ToolAcceleration && near(p.span, i))
            .map(|p| p.ratio)
            .fold(0.0, f64::max);
        assert!(here > 2.0, "corner at point {i}: worst tool acceleration ratio nearby {here}");
    }
    // Each violation is the worst of its (span, kind, joint): no duplicates, sorted.
    for w in c.violations.windows(2) {
        assert!((w[0].span, w[0].kind as usize, w[0].joint) < (w[1].span, w[1].kind as usize, w[1].joint));
    }
    for v in &c.violations {
        assert!(v.ratio > 1.0 && v.ratio.is_finite());
    }
}

#[test]
fn certify_rejects_bad_inputs() {
    let mut rng = Rng(3);
    let spline = random_spline(&mut rng, 4);
    let robot = arm();
    let limits = unit_limits(4);
    let opts = CertifyOptions::default();
    let invalid = |r: Result<Certificate>| matches!(r, Err(PlanError::InvalidInput { .. }));
    for s in [f64::NAN, f64::INFINITY, 0.999, -1.0] {
        assert!(invalid(certify(&spline, s, &robot, &limits, &opts)), "time_scale {s}");
    }
    // A 3-column spline on the 4-joint arm.
    let three = fit_quintic_at_rest(&[0.0, 1.0], &[0.0; 6], 3).unwrap();
    assert!(invalid(certify(&three, 1.0, &robot, &limits, &opts)));
    for bad in [0.0, -1.0, f64::NAN] {
        let mut l = limits.clone();
        l.tool_a_max = bad;
        assert!(invalid(certify(&spline, 1.0, &robot, &l, &opts)), "tool_a_max {bad}");
        let mut l = limits.clone();
        l.tool_j_max = Some(bad);
        assert!(invalid(certify(&spline, 1.0, &robot, &l, &opts)), "tool_j_max {bad}");
        let mut l = limits.clone();
        l.joint.v_max[2] = bad;
        assert!(invalid(certify(&spline, 1.0, &robot, &l, &opts)), "v_max {bad}");
        let o = CertifyOptions { max_sample_dt: bad, ..opts };
        assert!(invalid(certify(&spline, 1.0, &robot, &limits, &o)), "max_sample_dt {bad}");
    }
    let mut l = limits.clone();
    l.joint.a_max.pop();
    assert!(invalid(certify(&spline, 1.0, &robot, &l, &opts)));
    for o in [
        CertifyOptions { tool_margin: -1e-3, ..opts },
        CertifyOptions { tool_margin: f64::NAN, ..opts },
        CertifyOptions { min_samples_per_span: 1, ..opts },
        // 1e-13 s between samples over a few seconds: far more than MAX_TOOL_SAMPLES.
        CertifyOptions { max_sample_dt: 1e-13, ..opts },
    ] {
        assert!(invalid(certify(&spline, 1.0, &robot, &limits, &o)), "{o:?}");
    }
    // Infinite tool limits are "none": ratio 0, never NaN.
    let free = Limits { tool_v_max: f64::INFINITY, tool_a_max: f64::INFINITY, ..limits.clone() };
    let c = certify(&spline, 1.0, &robot, &free, &opts).unwrap();
    assert_eq!(ratio(&c, LimitKind::ToolSpeed), 0.0);
}

/// A spline whose derivatives overflow (control points ±1e308, finite themselves) is an
/// internal error, never a certificate holding inf or NaN.
#[test]
fn certify_overflow_is_an_error_not_nan() {
    let knots: Vec<f64> = [vec![0.0; 6], vec![1e-3], vec![2e-3; 6]].concat();
    let cp: Vec<f64> = (0..7 * 4).map(|i| if (i / 4) % 2 == 0 { 1e308 } else { -1e308 }).collect();
    let spline = QuinticSpline::from_parts(knots, cp, 4).unwrap();
    let r = certify(&spline, 1.0, &arm(), &unit_limits(4), &CertifyOptions::default());
    assert!(matches!(r, Err(PlanError::Internal { .. })), "{r:?}");
}

/// The tool pass takes the joint states at its samples from each span's polynomials (Horner on
/// the coefficients from the span start's derivatives) instead of de Boor's evaluation: on the
/// reference path's spline and on ringing random splines they agree within 1e-9 of each
/// column's largest |S|, |S'|, |S''| (the monomial form could cancel; it does not here).
#[test]
fn span_polynomials_match_de_boor_at_the_tool_samples() {
    let mut rng = Rng(11);
    let mut splines = vec![reference_spline().0];
    for _ in 0..8 {
        splines.push(random_spline(&mut rng, 40));
    }
    for (which, spline) in splines.iter().enumerate() {
        let p = spline.columns();
        let b = spline.breakpoints();
        let nb = b.len();
        let mut ends = vec![0.0; 6 * nb * p];
        spline.eval_many_derivs(b, 5, &mut ends).unwrap();
        // Samples: 33 per span, both ends included, and the states by both methods.
        let mut times = Vec::new();
        let mut horner = Vec::new();
        for span in 0..spline.n_spans() {
            let (t0, h) = (b[span], b[span + 1] - b[span]);
            for i in 0..=32 {
                let tau = h * (i as f64 / 32.0);
                times.push(t0 + tau);
                for j in 0..p {
                    horner.push(eval_poly(&span_poly(&ends, nb, p, span, j), tau));
                }
            }
        }
        let m = times.len();
        let mut vals = vec![0.0; 3 * m * p];
        spline.eval_many_derivs(&times, 2, &mut vals).unwrap();
        let mut scale = [[0.0f64; MAX_DOF]; 3];
        for d in 0..3 {
            for i in 0..m {
                for j in 0..p {
                    scale[d][j] = scale[d][j].max(vals[(d * m + i) * p + j].abs());
                }
            }
        }
        let mut worst = 0.0f64;
        for i in 0..m {
            for j in 0..p {
                for d in 0..3 {
                    // At a span's last sample de Boor evaluates the next span (the same value).
                    let err = (horner[i * p + j][d] - vals[(d * m + i) * p + j]).abs() / scale[d][j];
                    worst = worst.max(err);
                }
            }
        }
        assert!(worst <= 1e-9, "spline {which}: relative error {worst:.3e}");
        eprintln!("spline {which}: Horner vs de Boor, worst relative error {worst:.3e}");
    }
}

#[test]
fn certify_in_parts_matches_serial() {
    // Long enough for two parts; few samples per span so that the test stays quick.
    let mut rng = Rng(11);
    let spline = random_spline(&mut rng, 2 * PARALLEL_MIN_SPANS + 5);
    let limits = with_corridor(unit_limits(4), &spline);
    let opts = CertifyOptions { max_sample_dt: f64::INFINITY, min_samples_per_span: 3, ..Default::default() };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| certify(&spline, 1.0, &arm(), &limits, &opts).unwrap())
    };
    let (serial, parts) = (run(1), run(2));
    // The same samples; their values can differ in the last bits (the kinematics run in
    // batches, and a sample's place in its batch moves with the parts).
    let same = |a: &Peak, b: &Peak| {
        (a.kind, a.joint, a.span) == (b.kind, b.joint, b.span)
            && (a.ratio - b.ratio).abs() <= 1e-12 * a.ratio
            && (a.time - b.time).abs() <= 1e-9
    };
    for (a, b) in serial.worst.iter().zip(&parts.worst) {
        assert!(same(a.as_ref().unwrap(), b.as_ref().unwrap()), "{a:?} {b:?}");
    }
    assert_eq!(serial.violations.len(), parts.violations.len());
    for (a, b) in serial.violations.iter().zip(&parts.violations) {
        assert!(same(a, b), "{a:?} {b:?}");
    }
    assert!(!serial.violations.is_empty(), "unit limits: the test needs violations to compare");
}
