//! Tests of the certification: exact joint extrema against very dense sampling, a polynomial with
//! known interior extrema, time scaling, the tool enclosures against an independent 100 kHz
//! sampling and a 10 kHz finite-difference check, the reference path (not certified, violations
//! at its sharp corners), and bad inputs.
//!
//! `COBOTRAJ_CERTIFY_SWEEP` sets the number of random splines of the sweep (default 4).

use super::roots::horner;
use super::tool::{cubic_hermite, derivative_bounds, derivative_polys, deviation_hull, norm_hull, quintic_hermite, Near, WB, WB5};
use super::*;
use crate::bspline::{fit_quintic, fit_quintic_at_rest};
use crate::cartesian::CartesianPlan;
use crate::lookahead::CartesianLimits;
use crate::kinematics::{JET_LEN, MAX_DOF};
use crate::path::{reference_path, Point, Polyline};
use crate::tolerances::{ENCLOSURE_GAP, ENCLOSURE_TIGHT_FROM, RANGE_SLACK_RAD};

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
        tool_w_max: Some(1.0),
        tool_alpha_max: Some(1.0),
        corridor: None,
        orientation: None,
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
    let pts: Vec<Point> = arm().fk_positions(&q).unwrap().into_iter().map(|x| [x[0] + 0.2, x[1], x[2]]).collect();
    // The orientations at the breakpoints, turned by 0.01 rad about x.
    let tilt = nalgebra::UnitQuaternion::from_euler_angles(0.01, 0.0, 0.0);
    let rots = q.chunks_exact(spline.columns()).map(|qk| tilt * arm().fk_orientation(qk).unwrap()).collect();
    limits.with_corridor(pts.clone(), 1.0, 0.0).with_orientation(pts, rots, 0.1)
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
        tool_w_max: None,
        tool_alpha_max: None,
        corridor: None,
        orientation: None,
    };
    let c = certify(spline, 1.0, &arm(), &limits).unwrap();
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
    let c = certify(&spline, 1.0, &arm(), &limits).unwrap();
    // Exact, plus at most the evaluation's rounding bound (below 1e-9 of the limit, here 1).
    let close = |a: f64, b: f64| a - b >= -1e-12 * b.abs().max(1.0) && a - b <= 1e-12 * b.abs().max(1.0) + 1e-9;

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
        let c = certify(&spline, 1.0, &arm(), &lim).unwrap();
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
/// the range alone, and doubles the times: exactly for the joints; for the tool enclosures the
/// certificate derived from s = 1 and the one certified at s = 2 bisect differently, and both
/// are within the enclosure's gap of the true maximum.
#[test]
fn certify_time_scaling() {
    let mut rng = Rng(7);
    let spline = random_spline(&mut rng, 8);
    let limits = with_corridor(unit_limits(4), &spline);
    let c1 = certify(&spline, 1.0, &arm(), &limits).unwrap();
    let c2 = certify(&spline, 2.0, &arm(), &limits).unwrap();
    let derived = c1.time_scaled(2.0);
    for kind in LimitKind::ALL {
        let (r1, r2) = (ratio(&c1, kind), ratio(&c2, kind));
        let want = r1 / 2f64.powi(kind.time_order());
        let slack = if kind.is_tool() { 2.0 * ENCLOSURE_GAP } else { 1e-12 };
        assert!(r1 > 0.0 && (r2 - want).abs() <= slack * want.max(1.0), "{}: {r1} -> {r2}", kind.name());
        assert!((ratio(&derived, kind) - want).abs() <= 1e-12 * want, "{}", kind.name());
        let (w1, w2) = (c1.worst[kind as usize].unwrap(), c2.worst[kind as usize].unwrap());
        if !kind.is_tool() {
            assert_eq!(w2.span, w1.span, "{}", kind.name());
            assert!((w2.time - 2.0 * w1.time).abs() < 1e-12, "{}", kind.name());
        }
        assert!((derived.worst[kind as usize].unwrap().time - 2.0 * w1.time).abs() < 1e-12, "{}", kind.name());
    }
}

/// The tool's exact speed, acceleration, jerk and corridor distance at 100 kHz (scaled time),
/// independently of the enclosures: the speed and acceleration from [`Robot::tool_motion_into`]
/// (Jacobian and `J' q'`, not the jets), the jerk as the central difference of that acceleration
/// at ±1 µs, the distance from the corridor's nearby segments.
fn sampled_tool_maxima(spline: &QuinticSpline, s: f64, robot: &Robot, limits: &Limits) -> [f64; 4] {
    let (t0, t1) = (spline.t_start(), spline.t_end());
    let n = ((s * (t1 - t0)) * 1e5).ceil() as usize;
    let h = 1e-6 / s;
    let mut out = [0.0f64; 4];
    let p = robot.dof();
    let times: Vec<f64> = (0..=n).map(|i| t0 + (t1 - t0) * (i as f64 / n as f64)).collect();
    let state = |t: &[f64]| {
        let m = t.len();
        let mut v = vec![0.0; 3 * m * p];
        spline.eval_many_derivs(t, 2, &mut v).unwrap();
        let (mut x, mut vel, mut acc) = (vec![[0.0; 3]; m], vec![[0.0; 3]; m], vec![[0.0; 3]; m]);
        robot.tool_motion_into(&v[..m * p], &v[m * p..2 * m * p], &v[2 * m * p..], &mut x, &mut vel, &mut acc);
        (x, vel, acc)
    };
    let clamp = |t: f64| t.clamp(t0, t1);
    let (x, vel, acc) = state(&times);
    let (_, _, ap) = state(&times.iter().map(|&t| clamp(t + h)).collect::<Vec<_>>());
    let (_, _, am) = state(&times.iter().map(|&t| clamp(t - h)).collect::<Vec<_>>());
    let len = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let b = spline.breakpoints();
    for i in 0..=n {
        out[0] = out[0].max(len(&vel[i]) / s);
        out[1] = out[1].max(len(&acc[i]) / (s * s));
        let (tp, tm) = (clamp(times[i] + h), clamp(times[i] - h));
        let j = [0, 1, 2].map(|r| (ap[i][r] - am[i][r]) / (tp - tm));
        out[2] = out[2].max(len(&j) / (s * s * s));
        if let Some(c) = &limits.corridor {
            let span = b.partition_point(|&bt| bt <= times[i]).saturating_sub(1).min(spline.n_spans() - 1);
            out[3] = out[3].max(c.deviation(span, &x[i]));
        }
    }
    out
}

/// The enclosures are never below the true tool maxima: at 100 kHz on ringing random splines
/// (with a corridor) and the reference path's spline at two time scales, every sampled maximum
/// is at most the certified one (to rounding), and where the limit matters (a ratio above
/// `ENCLOSURE_TIGHT_FROM`) the certificate is within 1 % of it.
#[test]
fn tool_enclosures_are_never_below_a_100_khz_sampling() {
    let mut rng = Rng(0xE1C1_05ED);
    let robot = arm();
    let mut cases: Vec<(QuinticSpline, f64, Limits)> = Vec::new();
    let (reference, _) = reference_spline();
    let limits = Limits { joint: robot.limits().clone(), tool_v_max: 200.0, tool_a_max: 100.0, tool_j_max: Some(2000.0), tool_w_max: None, tool_alpha_max: None, corridor: None, orientation: None };
    for s in [1.0, 1.37] {
        cases.push((reference.clone(), s, limits.clone()));
    }
    for _ in 0..4 {
        let spline = random_spline(&mut rng, 6);
        let l = Limits {
            orientation: None,
            ..with_corridor(Limits { tool_v_max: 300.0, tool_a_max: 600.0, tool_j_max: Some(3000.0), tool_w_max: None, tool_alpha_max: None, ..unit_limits(4) }, &spline)
        };
        cases.push((spline, 1.5, l));
    }
    for (case, (spline, s, limits)) in cases.iter().enumerate() {
        let c = certify(spline, *s, &robot, limits).unwrap();
        let sampled = sampled_tool_maxima(spline, *s, &robot, limits);
        let kinds = [LimitKind::ToolSpeed, LimitKind::ToolAcceleration, LimitKind::ToolJerk, LimitKind::PathDeviation];
        let lims = [limits.tool_v_max, limits.tool_a_max, limits.tool_j_max.unwrap(), limits.corridor.as_ref().map_or(1.0, |c| c.tolerance)];
        for (k, kind) in kinds.into_iter().enumerate() {
            if kind == LimitKind::PathDeviation && limits.corridor.is_none() {
                continue;
            }
            let (cert, true_ratio) = (ratio(&c, kind), sampled[k] / lims[k]);
            let what = format!("case {case}, {}: certified {cert}, 100 kHz {true_ratio}", kind.name());
            assert!(true_ratio <= cert * (1.0 + 1e-9), "{what}");
            if cert > ENCLOSURE_TIGHT_FROM {
                assert!(true_ratio >= 0.99 * cert, "{what}");
            }
            eprintln!("{what}");
        }
    }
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

/// Certified ≤ 1 ⇒ the 10 kHz check ≤ 1 + 1e-6: the independent finite-difference check of the
/// positions stays below every certified tool maximum, on the reference path's spline (sharp
/// corners, the hardest case) at two time scales. The certificate is also tight: within 2 % of
/// the check.
#[test]
fn certify_tool_ratios_hold_at_10_khz() {
    let (spline, _) = reference_spline();
    let robot = arm();
    for s in [1.0, 1.37] {
        let c = certify(&spline, s, &robot, &unit_limits(4)).unwrap();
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
        Limits { joint: robot.limits().clone(), tool_v_max: 200.0, tool_a_max: 100.0, tool_j_max: None, tool_w_max: None, tool_alpha_max: None, corridor: None, orientation: None };
    let c = certify(&spline, 1.0, &robot, &limits).unwrap();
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
    let invalid = |r: Result<Certificate>| matches!(r, Err(PlanError::InvalidInput { .. }));
    for s in [f64::NAN, f64::INFINITY, 0.999, -1.0] {
        assert!(invalid(certify(&spline, s, &robot, &limits)), "time_scale {s}");
    }
    // A 3-column spline on the 4-joint arm.
    let three = fit_quintic_at_rest(&[0.0, 1.0], &[0.0; 6], 3).unwrap();
    assert!(invalid(certify(&three, 1.0, &robot, &limits)));
    for bad in [0.0, -1.0, f64::NAN] {
        let mut l = limits.clone();
        l.tool_a_max = bad;
        assert!(invalid(certify(&spline, 1.0, &robot, &l)), "tool_a_max {bad}");
        let mut l = limits.clone();
        l.tool_j_max = Some(bad);
        assert!(invalid(certify(&spline, 1.0, &robot, &l)), "tool_j_max {bad}");
        let mut l = limits.clone();
        l.joint.v_max[2] = bad;
        assert!(invalid(certify(&spline, 1.0, &robot, &l)), "v_max {bad}");
    }
    let mut l = limits.clone();
    l.joint.a_max.pop();
    assert!(invalid(certify(&spline, 1.0, &robot, &l)));
    // Infinite tool limits are "none": ratio 0, never NaN.
    let free = Limits { tool_v_max: f64::INFINITY, tool_a_max: f64::INFINITY, ..limits.clone() };
    let c = certify(&spline, 1.0, &robot, &free).unwrap();
    assert_eq!(ratio(&c, LimitKind::ToolSpeed), 0.0);
}

/// A spline whose derivatives overflow (control points ±1e308, finite themselves) is an
/// internal error, never a certificate holding inf or NaN.
#[test]
fn certify_overflow_is_an_error_not_nan() {
    let knots: Vec<f64> = [vec![0.0; 6], vec![1e-3], vec![2e-3; 6]].concat();
    let cp: Vec<f64> = (0..7 * 4).map(|i| if (i / 4) % 2 == 0 { 1e308 } else { -1e308 }).collect();
    let spline = QuinticSpline::from_parts(knots, cp, 4).unwrap();
    let r = certify(&spline, 1.0, &arm(), &unit_limits(4));
    assert!(matches!(r, Err(PlanError::Internal { .. })), "{r:?}");
}

/// The tool pass takes the joint states at its jets from each span's polynomials (Horner on
/// the coefficients from the span start's derivatives) instead of de Boor's evaluation: on the
/// reference path's spline and on ringing random splines they agree within 1e-9 of each
/// column's largest |S| .. |S| (the monomial form could cancel; it does not here).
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
        let mut by_horner = Vec::new();
        for span in 0..spline.n_spans() {
            let (t0, h) = (b[span], b[span + 1] - b[span]);
            for i in 0..=32 {
                let tau = h * (i as f64 / 32.0);
                times.push(t0 + tau);
                for j in 0..p {
                    let c: [f64; 6] = std::array::from_fn(|r| ends[(r * nb + span) * p + j] * INV_FACT[r]);
                    let polys = derivative_polys(&c);
                    by_horner.push(polys.map(|d| horner(&d, tau)));
                }
            }
        }
        let m = times.len();
        let mut vals = vec![0.0; 5 * m * p];
        spline.eval_many_derivs(&times, 4, &mut vals).unwrap();
        let mut scale = [[0.0f64; MAX_DOF]; 5];
        for d in 0..5 {
            for i in 0..m {
                for j in 0..p {
                    scale[d][j] = scale[d][j].max(vals[(d * m + i) * p + j].abs());
                }
            }
        }
        let mut worst = 0.0f64;
        for i in 0..m {
            for j in 0..p {
                for d in 0..5 {
                    // At a span's last sample de Boor evaluates the next span (the same value).
                    let err = (by_horner[i * p + j][d] - vals[(d * m + i) * p + j]).abs() / scale[d][j];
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
    // Long enough for three parts; tool limits far above the motion, so that the enclosures stay
    // coarse and the test quick (the joints violate).
    let mut rng = Rng(11);
    let spline = random_spline(&mut rng, 3 * PARALLEL_MIN_SPANS + 5);
    let far = Limits { tool_v_max: 1e6, tool_a_max: 1e6, tool_j_max: Some(1e6), tool_w_max: Some(1e6), tool_alpha_max: Some(1e6), ..unit_limits(4) };
    let near = with_corridor(far.clone(), &spline);
    let (corridor, orient) = (near.corridor.unwrap(), near.orientation.unwrap());
    let limits = far.with_corridor(corridor.points.clone(), 1e6, 0.0).with_orientation(orient.points.clone(), orient.rotations.clone(), 1e6);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| certify(&spline, 1.0, &arm(), &limits).unwrap())
    };
    // Every block of FLOOR_BLOCK_SPANS spans is certified on its own, from the same
    // evaluations: the same certificate to the bit, whatever the number of parts (a plan must
    // not depend on the machine's cores).
    let serial = run(1);
    for threads in [2, 3] {
        assert_eq!(serial, run(threads), "{threads} threads");
    }
    assert!(!serial.violations.is_empty(), "unit limits: the test needs violations to compare");
}

/// The Bernstein bound of `max |S^(r)|` on a span is never below the densest sampling of the
/// derivative and, for these random quintics, within a factor 3 of it.
#[test]
fn derivative_bounds_enclose_the_span_polynomials() {
    let mut rng = Rng(0xB0B5);
    for _ in 0..2000 {
        let c: [f64; 6] = std::array::from_fn(|_| rng.signed() * 10f64.powf(2.0 * rng.signed()));
        let h = 10f64.powf(-3.0 * rng.uniform());
        let polys = derivative_polys(&c);
        for r in 1..=5 {
            let sampled = (0..=2000)
                .map(|i| {
                    let tau = h * (i as f64 / 2000.0);
                    if r < 5 { horner(&polys[r], tau).abs() } else { (120.0 * c[5]).abs() }
                })
                .fold(0.0, f64::max);
            let bound = derivative_bounds(&c, h)[r];
            assert!(bound >= sampled * (1.0 - 1e-12), "r {r}: bound {bound} < sampled {sampled}, c {c:?} h {h}");
            assert!(bound <= 3.0 * sampled + 1e-300, "r {r}: bound {bound}, sampled {sampled}");
        }
    }
}

/// The corridor bound of a cubic or quintic Bézier curve (cut at the vertices' bisector
/// planes, control polygons against the segments) is never below its distance from the polyline
/// at 10^4 points of the curve, and within 5 % (or 1e-3 of the tolerance) of it; the distance it
/// saw on the curve is not above that maximum: random polylines of 2 to 4 points turning by up
/// to 90°, curves that pass their vertices within 0.1 mm. (The halvings stop at 1 %, or
/// `CORRIDOR_SPLITS` deep.)
#[test]
fn corridor_bounds_enclose_bezier_curves_past_vertices() {
    corridor_bounds_enclose::<4>(0xC0DD);
    corridor_bounds_enclose::<6>(0xC0DE);
}

fn corridor_bounds_enclose<const N: usize>(seed: u64) {
    let mut rng = Rng(seed);
    let tol = 0.1;
    let mut worst = 0.0f64;
    let binomial = |i: usize| (0..i).fold(1.0, |c, k| c * (N - 1 - k) as f64 / (k + 1) as f64);
    for case in 0..3000 {
        let m = 2 + case % 3;
        let mut pts: Vec<Point> = vec![[0.0, 0.0, 0.0]];
        let mut heading = 0.0f64;
        for _ in 1..m {
            heading += 0.5 * std::f64::consts::PI * rng.signed();
            let l = 0.2 + 2.0 * rng.uniform();
            let last = pts[pts.len() - 1];
            pts.push([last[0] + l * heading.cos(), last[1] + l * heading.sin(), 0.0]);
        }
        // Control points near the polyline: along it, off it by up to 0.1 mm.
        let total = pts.len() - 1;
        let c: [[f64; 3]; N] = std::array::from_fn(|i| {
            let u = (i as f64 + rng.uniform() * 0.5) / (N as f64 - 0.5) * total as f64;
            let (k, f) = ((u.floor() as usize).min(total - 1), u - u.floor().min((total - 1) as f64));
            let (a, b) = (pts[k], pts[k + 1]);
            [a[0] + f * (b[0] - a[0]) + 0.1 * rng.signed(), a[1] + f * (b[1] - a[1]) + 0.1 * rng.signed(), 0.02 * rng.signed()]
        });
        let at = |t: f64| -> [f64; 3] {
            let w: [f64; N] = std::array::from_fn(|i| binomial(i) * t.powi(i as i32) * (1.0 - t).powi((N - 1 - i) as i32));
            std::array::from_fn(|r| (0..N).map(|i| w[i] * c[i][r]).sum())
        };
        let dist = |x: &[f64; 3]| {
            pts.windows(2).map(|s| crate::path::distance_to_segment(x, &s[0], &s[1])).fold(f64::INFINITY, f64::min)
        };
        let sampled = (0..=10_000).map(|i| dist(&at(i as f64 / 1e4))).fold(0.0, f64::max);
        let (bound, seen) = deviation_hull(&c, [dist(&c[0]), dist(&c[N - 1])], &Near::new(&pts, case % (m - 1)), 1.0 / tol, f64::NEG_INFINITY);
        assert!(bound >= sampled * (1.0 - 1e-12), "N {N} case {case}: bound {bound} < sampled {sampled}");
        // `seen` is the curve's distance at points of its own: at most the sampled maximum plus
        // what the distance can change between two samples (|B'| <= (N - 1) max |c_(i+1) - c_i|).
        let step = (0..N - 1).map(|i| crate::path::distance(&c[i + 1], &c[i])).fold(0.0, f64::max);
        assert!(seen <= sampled + (N - 1) as f64 * step * 0.5e-4 + 1e-12, "N {N} case {case}: seen {seen} > sampled {sampled}");
        assert!(seen >= dist(&c[0]).max(dist(&c[N - 1])), "N {N} case {case}: seen {seen} below an end");
        assert!(bound <= sampled * 1.05 + 1e-3 * tol, "N {N} case {case}: bound {bound}, sampled {sampled}");
        worst = worst.max((bound - 1e-3 * tol) / sampled);
    }
    eprintln!("corridor bound / sampled distance (N = {N}), worst: {worst:.4}");
}

/// A UR5 (published D-H) with a tool 120 mm out and tilted, so that every axis of the tool
/// frame moves: the 6-joint arm of the angular enclosures' tests.
fn ur5_with_tool() -> Robot {
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};
    use std::f64::consts::{FRAC_PI_2, PI};
    let d = [89.159, 0.0, 0.0, 109.15, 94.65, 82.3];
    let a = [0.0, -425.0, -392.25, 0.0, 0.0, 0.0];
    let al = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0];
    let links: Vec<crate::kinematics::DhLink> = (0..6).map(|i| crate::kinematics::DhLink::new(d[i], a[i], al[i], 0.0)).collect();
    let mut lim = joint_limits(6, 2.0 * PI, 3.0, 5.0, None);
    lim.range_lo.iter_mut().for_each(|v| *v = -2.0 * PI);
    lim.range_hi.iter_mut().for_each(|v| *v = 2.0 * PI);
    let tool = Isometry3::from_parts(Translation3::new(10.0, -5.0, 120.0), UnitQuaternion::from_euler_angles(0.3, -0.2, 0.5));
    Robot::from_dh(&links, crate::kinematics::Convention::Standard, lim, Isometry3::identity(), tool).unwrap()
}

fn random_spline_p(rng: &mut Rng, n: usize, p: usize, amp: f64) -> QuinticSpline {
    let mut t = vec![0.0];
    for _ in 1..n {
        t.push(t[t.len() - 1] + 0.2 * 10f64.powf(rng.uniform()));
    }
    let q: Vec<f64> = (0..n * p).map(|_| amp * rng.signed()).collect();
    let mut end = || (0..p).map(|_| amp * rng.signed()).collect::<Vec<f64>>();
    let (v0, a0, v1, a1) = (end(), end(), end(), end());
    fit_quintic(&t, &q, &v0, &a0, &v1, &a1).unwrap()
}

#[test]
fn angular_jet_matches_the_jacobian_and_its_differences() {
    let robot = ur5_with_tool();
    let mut rng = Rng(0xA11E);
    for _ in 0..20 {
        let q: [[f64; JET_LEN]; 6] = std::array::from_fn(|_| std::array::from_fn(|_| rng.signed()));
        let w = crate::kinematics::angular_jet(&robot.axes_jet(&q));
        let at = |t: f64| -> nalgebra::Vector3<f64> {
            // q(t) by its Taylor polynomial, w(t) = J_w(q(t)) q'(t).
            let qt: Vec<f64> = q.iter().map(|j| j[0] + t * j[1] + t * t / 2.0 * j[2] + t * t * t / 6.0 * j[3] + t.powi(4) / 24.0 * j[4]).collect();
            let qd: Vec<f64> = q.iter().map(|j| j[1] + t * j[2] + t * t / 2.0 * j[3] + t * t * t / 6.0 * j[4]).collect();
            let jac = robot.jacobian(&qt).unwrap();
            jac.fixed_rows::<3>(3) * nalgebra::DVector::from_vec(qd)
        };
        let h = 1e-4;
        let (w0, wp, wm) = (at(0.0), at(h), at(-h));
        let d1 = (wp - wm) / (2.0 * h);
        let d2 = (wp - 2.0 * w0 + wm) / (h * h);
        for r in 0..3 {
            assert!((w[0][r] - w0[r]).abs() < 1e-9, "w {:?} vs {w0}", w[0]);
            assert!((w[1][r] - d1[r]).abs() < 1e-6, "w' {:?} vs {d1}", w[1]);
            assert!((w[2][r] - d2[r]).abs() < 1e-3, "w'' {:?} vs {d2}", w[2]);
        }
    }
}

/// The angular speed, angular acceleration and orientation deviation enclosures against a
/// sampling every 70 µs (scaled time): w = J_w q' (the Jacobian, not the jets), w' by central
/// differences of it at ±1 µs, the angle from the corridor's orientation at the projection by
/// nalgebra's slerp.
#[test]
fn angular_enclosures_are_never_below_a_dense_sampling() {
    use nalgebra::{DVector, UnitQuaternion};
    let robot = ur5_with_tool();
    let mut rng = Rng(0x0A1E_47ED);
    for case in 0..4 {
        let spline = random_spline_p(&mut rng, 6, 6, 0.6);
        let s = 1.0 + 0.4 * case as f64;
        let b = spline.breakpoints().to_vec();
        let mut q = vec![0.0; b.len() * 6];
        spline.eval_many_derivs(&b, 0, &mut q).unwrap();
        let pts: Vec<Point> = robot.fk_positions(&q).unwrap().into_iter().map(|x| [x[0] + 0.3, x[1], x[2] - 0.2]).collect();
        // The path's orientations: the spline's at the breakpoints, turned by up to 0.02 rad.
        let rots: Vec<UnitQuaternion<f64>> = q
            .chunks_exact(6)
            .map(|qk| {
                let tilt = UnitQuaternion::from_euler_angles(0.02 * rng.signed(), 0.02 * rng.signed(), 0.02 * rng.signed());
                tilt * robot.fk_orientation(qk).unwrap()
            })
            .collect();
        let limits = Limits::new(&robot, None, 1e4, 1e5, None)
            .with_angular(Some(1.0), Some(1.0))
            .with_corridor(pts.clone(), 1.0, 0.0)
            .with_orientation(pts.clone(), rots.clone(), 0.05);
        let c = certify(&spline, s, &robot, &limits).unwrap();
        let (t0, t1) = (spline.t_start(), spline.t_end());
        let n = ((s * (t1 - t0)) * 1e5).ceil() as usize;
        let h = 1e-6 / s;
        let omega = |t: f64| -> nalgebra::Vector3<f64> {
            let mut v = vec![0.0; 12];
            spline.eval_many_derivs(&[t.clamp(t0, t1)], 1, &mut v).unwrap();
            robot.jacobian(&v[..6]).unwrap().fixed_rows::<3>(3) * DVector::from_vec(v[6..].to_vec()) / s
        };
        let mut max = [0.0f64; 3];
        // 100 kHz points, every 7th.
        for i in (0..=n).step_by(7) {
            let t = t0 + (t1 - t0) * (i as f64 / n as f64);
            let w = omega(t);
            max[0] = max[0].max(w.norm());
            let (tp, tm) = ((t + h).min(t1), (t - h).max(t0));
            max[1] = max[1].max(((omega(tp) - omega(tm)) / ((tp - tm) * s)).norm());
            let mut qt = vec![0.0; 6];
            spline.eval_many_derivs(&[t], 0, &mut qt).unwrap();
            let x = robot.fk_position(&qt).unwrap();
            let r = robot.fk_orientation(&qt).unwrap();
            let k = b.partition_point(|&bt| bt <= t).saturating_sub(1).min(spline.n_spans() - 1);
            let d = [pts[k + 1][0] - pts[k][0], pts[k + 1][1] - pts[k][1], pts[k + 1][2] - pts[k][2]];
            let u = ((x[0] - pts[k][0]) * d[0] + (x[1] - pts[k][1]) * d[1] + (x[2] - pts[k][2]) * d[2]) / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            let g = rots[k].slerp(&rots[k + 1], u.clamp(0.0, 1.0));
            max[2] = max[2].max(g.angle_to(&r));
        }
        let kinds = [LimitKind::ToolAngularSpeed, LimitKind::ToolAngularAcceleration, LimitKind::OrientationDeviation];
        let lims = [1.0, 1.0, 0.05];
        for (k, kind) in kinds.into_iter().enumerate() {
            let (cert, sampled) = (ratio(&c, kind), max[k] / lims[k]);
            let what = format!("case {case}, {}: certified {cert}, sampled {sampled}", kind.name());
            eprintln!("{what}");
            assert!(sampled <= cert * (1.0 + 1e-9), "{what}");
            assert!(sampled > 0.0, "{what}");
        }
        // Tight where it matters: a certified ratio above 0.9 is within 2 % of the sampled one.
        for (k, kind) in kinds.into_iter().enumerate().take(2) {
            let cert = ratio(&c, kind);
            if cert > ENCLOSURE_TIGHT_FROM {
                assert!(max[k] / lims[k] >= 0.98 * cert, "case {case}, {}: {cert} vs {}", kind.name(), max[k] / lims[k]);
            }
        }
    }
}

/// The norm enclosure of a tool quantity on one interval: the Hermite curve's hull
/// ([`norm_hull`], cubic from `g, g'`, quintic from `g, g', g''` at the ends) plus its remainder
/// (`h⁴/384 max |g''''|`, `(h/2)⁶/6! max |g⁽⁶⁾|`) is never below `max |g|` sampled at 10^4 points,
/// and the norm it saw on the curve, less the remainder, never above it: random vector
/// polynomials of degree 7, near-constant norm (the binding acceleration along a curve) and
/// not.
#[test]
fn norm_hulls_with_their_remainders_enclose_the_quantity() {
    let mut rng = Rng(0xACC);
    let (h, samples) = (1.0f64, 10_000);
    let deriv = |a: &[f64; 8], r: usize, t: f64| -> f64 {
        (r..8).map(|i| a[i] * (0..r).map(|k| (i - k) as f64).product::<f64>() * t.powi((i - r) as i32)).sum()
    };
    // An upper bound of max |g^(r)| on [0, h]: per component the sum of |coefficients| h^i.
    let bound = |a: &[[f64; 8]; 3], r: usize| -> f64 {
        a.iter()
            .map(|ac| (r..8).map(|i| (ac[i] * (0..r).map(|k| (i - k) as f64).product::<f64>()).abs() * h.powi((i - r) as i32)).sum::<f64>().powi(2))
            .sum::<f64>()
            .sqrt()
    };
    for case in 0..2000 {
        let scale = [1.0, 0.3, 0.1, 0.03, 0.01, 0.003, 0.001, 0.0003];
        let a: [[f64; 8]; 3] = std::array::from_fn(|c| {
            std::array::from_fn(|i| if i == 0 { (if c == 0 { 5.0 } else { 0.0 }) + rng.signed() } else { scale[i] * rng.signed() * (1 + case % 3) as f64 })
        });
        let g = |r: usize, t: f64| -> [f64; 3] { std::array::from_fn(|c| deriv(&a[c], r, t)) };
        let norm = |x: [f64; 3]| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
        let sampled = (0..=samples).map(|i| norm(g(0, h * i as f64 / samples as f64))).fold(0.0, f64::max);
        // |d|g|/dt| <= |g'|: the most the norm can rise between two samples.
        let slack = bound(&a, 1) * 0.5 * h / samples as f64;
        let ends = [norm(g(0, 0.0)), norm(g(0, h))];
        let cubic = cubic_hermite(&g(0, 0.0), &g(1, 0.0), &g(0, h), &g(1, h), h);
        let quintic = quintic_hermite(&g(0, 0.0), &g(1, 0.0), &g(2, 0.0), &g(0, h), &g(1, h), &g(2, h), h);
        let (rem3, rem5) = (h.powi(4) / 384.0 * bound(&a, 4), h.powi(6) / 46080.0 * bound(&a, 6));
        for (name, (hull, seen), rem) in [
            ("cubic", norm_hull(&cubic, &WB, ends, 1, 1.0, f64::NEG_INFINITY, 4), rem3),
            ("quintic", norm_hull(&quintic, &WB5, ends, 1, 1.0, f64::NEG_INFINITY, 4), rem5),
        ] {
            assert!(hull + rem >= sampled * (1.0 - 1e-12), "case {case} {name}: {hull} + {rem} < {sampled}");
            assert!(seen - rem <= sampled + slack + 1e-12, "case {case} {name}: seen {seen} - {rem} > {sampled}");
            assert!(seen >= ends[0].max(ends[1]), "case {case} {name}: seen {seen} below an end");
        }
    }
}
