//! One fuzz case of the whole planner, decoded from raw bytes, and the checks every outcome must
//! pass. Shared by the proptest harness (`tests/fuzz_plan.rs`) and the cargo-fuzz target
//! (`fuzz/fuzz_targets/plan.rs`), so that a crash file of one replays in the other.
//!
//! ```text
//! bytes ─► robot (paper arm closed form / paper arm numerical / 3-DOF chain)
//!       ─► 0..8 points: workspace box, near the previous one (1e-9..10 mm), A→B→A, repeats,
//!          special values (NaN, ±inf, ±0, 1e300, subnormals, envelope edges)
//!       ─► v_max, a_max, j_max, joint_j_max, l_step: log-uniform 1e-4..1e7 or special values;
//!          tolerance (1e-4..1e3 mm or special), profile (paper / jerk_limited)
//!       ─► plan ─► Ok: every number finite, every tool limit held at 100 kHz samples of the
//!                      exact states (an independent check of the enclosures), the tool through
//!                      every input point
//!                  Err: a message, an input index, never an internal error
//! ```

use cobotraj_core::bspline::QuinticSpline;
use cobotraj_core::certify::Limits;
use cobotraj_core::kinematics::{Convention, DhLink, IkMethod, JointLimits, Robot};
use cobotraj_core::path::Point;
use cobotraj_core::options::PlanOptions;
use cobotraj_core::planner::plan;
use cobotraj_core::tolerances::SMOOTH_SHARE;
use cobotraj_core::PlanError;
use nalgebra::Isometry3;

/// The values that break numerics most often.
const SPECIAL: [f64; 20] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -0.0,
    1e300,
    -1e300,
    5e-324,
    -5e-324,
    f64::MIN_POSITIVE,
    f64::MAX,
    f64::EPSILON,
    1e-3,
    1e6,
    1e5,
    -1e5,
    1e-6,
    1.0,
    -1.0,
    0.5e-6,
];

/// Reads the bytes front to back; past the end everything is zero.
pub struct Bytes<'a> {
    data: &'a [u8],
    at: usize,
}

impl<'a> Bytes<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        Bytes { data, at: 0 }
    }

    fn u8(&mut self) -> u8 {
        let b = self.data.get(self.at).copied().unwrap_or(0);
        self.at += 1;
        b
    }

    fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }

    /// Uniform in `[lo, hi]` from 16 bits.
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.u16() as f64 / u16::MAX as f64)
    }

    /// Log-uniform in `[10^lo, 10^hi]`.
    fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
        10f64.powf(self.uniform(lo, hi))
    }

    fn special(&mut self) -> f64 {
        SPECIAL[self.u8() as usize % SPECIAL.len()]
    }

    /// Any f64 bit pattern.
    fn raw(&mut self) -> f64 {
        f64::from_bits(u64::from_le_bytes(std::array::from_fn(|_| self.u8())))
    }

    /// A limit: mostly log-uniform over and beyond the envelope, sometimes special or raw.
    fn limit(&mut self) -> f64 {
        match self.u8() % 8 {
            0 => self.special(),
            1 => self.raw(),
            _ => self.log_uniform(-4.0, 7.0),
        }
    }
}

/// A decoded case: the points, the robot and the options.
#[derive(Debug, Clone)]
pub struct Case {
    pub points: Vec<Point>,
    pub robot: Robot,
    pub opts: PlanOptions,
}

/// A 3-DOF arm of D-H rows (numerical IK): shoulder, upper arm, forearm, a 50 mm tool.
pub fn three_dof() -> Robot {
    let links = [
        DhLink::new(200.0, 0.0, std::f64::consts::FRAC_PI_2, 0.0),
        DhLink::new(0.0, 300.0, 0.0, 0.0),
        DhLink::new(0.0, 250.0, 0.0, 0.0),
    ];
    let limits = JointLimits {
        range_lo: vec![-3.0, -3.0, -3.0],
        range_hi: vec![3.0, 3.0, 3.0],
        v_max: vec![2.0, 2.0, 2.5],
        a_max: vec![4.0, 4.0, 5.0],
        j_max: None,
    };
    Robot::from_dh(&links, Convention::Standard, limits, Isometry3::identity(), Isometry3::translation(50.0, 0.0, 0.0))
        .expect("a valid chain")
}

pub fn decode(data: &[u8]) -> Case {
    let mut b = Bytes::new(data);
    let mut opts = PlanOptions::new(0.0, 0.0);
    let robot = match b.u8() % 8 {
        0 => three_dof(),
        1 => {
            opts.ik.method = IkMethod::Numerical;
            Robot::paper_arm(60.0).expect("the paper arm")
        }
        _ => Robot::paper_arm(60.0).expect("the paper arm"),
    };
    let n = (b.u8() % 9) as usize;
    let mut points: Vec<Point> = Vec::with_capacity(n);
    for i in 0..n {
        let prev = points.last().copied().unwrap_or([350.0, 0.0, 0.0]);
        let p = match b.u8() % 16 {
            0 => [b.special(), b.special(), b.special()],
            1 => [b.raw(), b.raw(), b.raw()],
            2 if i >= 2 => points[i - 2], // A → B → A
            3 => prev,
            4..=8 => {
                // Near the previous point: segments from 1e-9 to 10 mm.
                let scale = b.log_uniform(-9.0, 1.0);
                [prev[0] + scale * b.uniform(-1.0, 1.0), prev[1] + scale * b.uniform(-1.0, 1.0), prev[2] + scale * b.uniform(-1.0, 1.0)]
            }
            9 => {
                // On the line through the last two points, a hair off it (near-collinear).
                let q = if i >= 2 { points[i - 2] } else { [300.0, 0.0, 0.0] };
                let off = b.log_uniform(-13.0, -3.0);
                [2.0 * prev[0] - q[0], 2.0 * prev[1] - q[1] + off, 2.0 * prev[2] - q[2]]
            }
            _ => [b.uniform(-100.0, 650.0), b.uniform(-400.0, 400.0), b.uniform(-200.0, 400.0)],
        };
        points.push(p);
    }
    opts.v_max = b.limit();
    opts.a_max = b.limit();
    if b.u8() % 4 == 0 {
        opts.j_max = Some(b.limit());
    }
    if b.u8() % 4 == 0 {
        opts.joint_j_max = Some((0..robot.dof()).map(|_| b.limit()).collect());
    }
    opts.l_step = match b.u8() % 8 {
        0 => Some(b.special()),
        1 => Some(b.log_uniform(-1.5, 3.0)),
        _ => None,
    };
    opts.ik.allow_singular = b.u8() % 4 == 0;
    // Read last, so that older cases (the regressions) decode as before: 0 is the default.
    match b.u8() % 8 {
        1 => opts.tolerance = b.log_uniform(-4.0, 3.0),
        2 => opts.tolerance = b.special(),
        _ => {}
    }
    if b.u8() % 3 == 1 {
        opts.profile = cobotraj_core::profile::ProfileKind::JerkLimited;
    }
    Case { points, robot, opts }
}

/// Trajectories that would last longer than this (s), or pass through more planned points than
/// [`MOST_PLANNED_POINTS`], are only validated, not planned: the independent check samples the
/// tool at 100 kHz (up to 1e6 samples), and a fuzz case must take well under a second. The big
/// ones are the envelope tests' business.
const LONGEST_PLANNED_S: f64 = 100.0;
const MOST_PLANNED_POINTS: f64 = 20_000.0;

/// Run the planner on `case` and check the outcome; panics on a finding. Returns what happened:
/// `"planned"`, `"too big"` (only validated), or the error's kind.
pub fn check(case: &Case) -> &'static str {
    let n = case.points.len();
    let pts = &case.points;
    let length: f64 = pts.windows(2).map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2) + (w[1][2] - w[0][2]).powi(2)).sqrt()).sum();
    let (v, a) = (case.opts.v_max, case.opts.a_max);
    let pieces = length / case.opts.l_step.unwrap_or(cobotraj_core::tolerances::MAX_PIECE_MM);
    let t_jerk = case.opts.j_max.map_or(0.0, |j| (32.0 * length / j).cbrt());
    if (length / v).max(2.0 * (length / a).sqrt()).max(t_jerk) > LONGEST_PLANNED_S || pieces > MOST_PLANNED_POINTS {
        let _ = cobotraj_core::validate::problems(pts, &case.robot, &case.opts);
        return "too big";
    }
    match plan(&case.points, &case.robot, &case.opts) {
        Err(e) => {
            assert!(!e.message().is_empty(), "an error without a message: {e:?}");
            assert!(!matches!(e, PlanError::Internal { .. }), "internal error: {e:?}\n{case:?}");
            if let Some(i) = e.index() {
                let limit_index = matches!(e, PlanError::InvalidInput { .. });
                assert!(i < n || limit_index, "error index {i} out of range (n = {n}): {e:?}");
            }
            match e {
                PlanError::InvalidInput { .. } => "invalid input",
                PlanError::UnreachablePoint { .. } => "unreachable",
                PlanError::JointRange { .. } => "joint range",
                PlanError::Singularity { .. } => "singular",
                PlanError::BranchJump { .. } => "branch jump",
                PlanError::Internal { .. } => unreachable!(),
            }
        }
        Ok(traj) => {
            let spline = traj.spline();
            assert!(spline.knots().iter().all(|t| t.is_finite()), "non-finite knot\n{case:?}");
            assert!(spline.control_points().iter().all(|c| c.is_finite()), "non-finite control point\n{case:?}");
            let d = traj.duration();
            assert!(d.is_finite() && d > 0.0, "duration {d}\n{case:?}");
            assert!(traj.lookahead_speeds().iter().all(|v| v.is_finite()), "non-finite look-ahead speed\n{case:?}");
            let times = traj.input_times();
            assert_eq!(times.len(), n);
            assert!(times.windows(2).all(|w| w[0] <= w[1]) && times.iter().all(|t| t.is_finite()), "input times {times:?}\n{case:?}");
            let cert = traj.certificate().expect("a planned trajectory carries its certificate");
            assert!(cert.ok && cert.max_ratio.iter().all(|r| r.is_finite() && *r <= 1.0), "certificate {cert:?}\n{case:?}");
            // Independently: the tool limits at 100 kHz (at most 1e6 samples), no margin. The
            // joint limits are exact roots, tested on their own.
            let ratios = sampled_tool_ratios(spline, traj.robot(), traj.limits());
            for (name, r) in ["tool_speed", "tool_acceleration", "tool_jerk", "path_deviation"].iter().zip(ratios) {
                assert!(r.is_finite() && r <= 1.0 + 1e-9, "{name}: {r} at 100 kHz\n{case:?}");
            }
            // The tool passes every input point at its time within the smoothing's budget, the
            // first and the last exactly.
            let (pos, vel, acc) = traj.tool_states(&times).expect("tool states at the input times");
            let budget = SMOOTH_SHARE * case.opts.tolerance;
            for (i, (p, q)) in pos.iter().zip(&case.points).enumerate() {
                let err = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
                let allowed = if i == 0 || i + 1 == n { 1e-6 } else { budget + 1e-6 };
                assert!(err < allowed, "input point {i} missed by {err} mm (allowed {allowed})\n{case:?}");
            }
            assert!(vel.iter().chain(&acc).flatten().all(|v| v.is_finite()), "non-finite tool state\n{case:?}");
            let rate = (1e5 / d).min(1000.0);
            let rep = traj.report(rate).expect("report");
            let figures = [rep.duration, rep.mean_tool_acceleration, rep.time_above_half, rep.time_above_08, rep.peak_tool_speed, rep.peak_tool_acceleration, rep.max_deviation_mm, rep.time_scale];
            assert!(figures.iter().chain(&rep.max_ratio).all(|v| v.is_finite()), "non-finite report {rep:?}\n{case:?}");
            "planned"
        }
    }
}

/// The tool's ratios to its limits at 100 kHz (at most 1e6 samples, both ends included), from
/// the B-spline's derivatives and [`Robot::tool_motion_into`] (Jacobian and `J' q'`: not the
/// certificate's jets): speed, acceleration, jerk (central difference of the exact acceleration
/// at ±1 µs, inside the trajectory) and distance from the corridor (0 for an absent limit).
fn sampled_tool_ratios(spline: &QuinticSpline, robot: &Robot, limits: &Limits) -> [f64; 4] {
    let (t0, t1) = (spline.t_start(), spline.t_end());
    let n = ((t1 - t0) * 1e5).ceil().clamp(1.0, 1e6) as usize;
    let p = robot.dof();
    let h = 1e-6f64.min(0.25 * (t1 - t0) / n as f64);
    let times: Vec<f64> = (0..=n).map(|i| t0 + (t1 - t0) * (i as f64 / n as f64)).collect();
    let state = |t: &[f64]| {
        let m = t.len();
        let mut v = vec![0.0; 3 * m * p];
        spline.eval_many_derivs(t, 2, &mut v).expect("spline derivatives");
        let (mut x, mut vel, mut acc) = (vec![[0.0; 3]; m], vec![[0.0; 3]; m], vec![[0.0; 3]; m]);
        robot.tool_motion_into(&v[..m * p], &v[m * p..2 * m * p], &v[2 * m * p..], &mut x, &mut vel, &mut acc);
        (x, vel, acc)
    };
    let plus: Vec<f64> = times.iter().map(|&t| (t + h).min(t1)).collect();
    let minus: Vec<f64> = times.iter().map(|&t| (t - h).max(t0)).collect();
    let ((x, vel, acc), (_, _, ap), (_, _, am)) = (state(&times), state(&plus), state(&minus));
    let len = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let b = spline.breakpoints();
    let mut out = [0.0f64; 4];
    for i in 0..=n {
        out[0] = out[0].max(len(vel[i]) / limits.tool_v_max);
        out[1] = out[1].max(len(acc[i]) / limits.tool_a_max);
        if let Some(jm) = limits.tool_j_max {
            let j = [0, 1, 2].map(|r| (ap[i][r] - am[i][r]) / (plus[i] - minus[i]));
            out[2] = out[2].max(len(j) / jm);
        }
        if let Some(c) = &limits.corridor {
            let span = b.partition_point(|&bt| bt <= times[i]).saturating_sub(1).min(spline.n_spans() - 1);
            out[3] = out[3].max(c.deviation(span, &x[i]) / c.tolerance);
        }
    }
    out
}
