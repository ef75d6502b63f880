//! The whole pipeline, stages 1-6 (DESIGN "The pipeline"):
//!
//! ```text
//! points ─► Polyline (validate, merge, l_step) ─► IK (stage 3) ─► Geometry (stage 4 caps)
//!        ─► ┌► timing (stage 4) ─► quintic fit (stage 5) ─► certify (stage 6) ─┐
//!           └──────────── local repair: lower caps where a limit broke ◄──────────┘
//!        ─► global time scale s ≥ 1 for what is left (certificate scaled with it, or certified again) ─► Trajectory
//! ```
//! The repair (DESIGN §6; rules from `benches/timing_prototype/final.py`) works per violating
//! span k, on the v² caps of its two end points and on its average acceleration:
//! - tool acceleration mostly normal (tangential part `a_t < 0.6 mu a_m`): v² times
//!   `sqrt((mu a_m)² - a_t²) / a_N` (the normal part scales with v²); otherwise v² and the
//!   segment's acceleration both times `mu a_m / |a|`;
//! - joint acceleration: both times `mu / ratio`; speeds: v² times `(mu / ratio)²`;
//!   jerk: both times `(mu / ratio)^(2/3)` (jerk scales with v³ along a fixed path).
//! Spans only a little over (ratio ≤ `repair_threshold`) are left to the global scale, which
//! divides velocities by s, accelerations by s², jerks by s³ and so always ends.

use crate::bspline::{fit_quintic_at_rest, QuinticSpline};
use crate::certify::{certify, CertifyOptions, LimitKind, Limits};
use crate::error::{PlanError, Result};
use crate::kinematics::{IkOptions, Robot};
use crate::lookahead::CartesianLimits;
use crate::path::{Point, Polyline};
use crate::timing::{Geometry, TimingOptions, TimingState};
use crate::tolerances::{DUPLICATE_MM, MAX_PIECE_MM, PIECE_COUNT_SLACK, RESCALE_WITHOUT_RESAMPLING, REVERSAL_PIECE_MM, SCALE_HEADROOM};
use crate::trajectory::{RepairRound, Trajectory};
use crate::validate::{check_duration, validate};

/// Everything `plan` takes besides the points and the robot. Units mm, rad, s.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanOptions {
    /// Tool speed limit, mm/s.
    pub v_max: f64,
    /// Tool acceleration (norm) limit, mm/s².
    pub a_max: f64,
    /// Tool jerk (norm) limit, mm/s³ (certified by the global scale only).
    pub j_max: Option<f64>,
    /// Joint jerk limits, rad/s³; `None` = the robot's own (if any).
    pub joint_j_max: Option<Vec<f64>>,
    /// Subdivide segments longer than this (mm) into linear points before planning.
    pub l_step: Option<f64>,
    pub ik: IkOptions,
    pub timing: TimingOptions,
    pub certify: CertifyOptions,
    /// Refits of the local repair before the global scale.
    pub max_repair_rounds: usize,
    /// Target share of a limit a repaired span is brought to (`mu`).
    pub repair_share: f64,
    /// Spans whose worst ratio is at most this are left to the global scale.
    pub repair_threshold: f64,
}

impl PlanOptions {
    pub fn new(v_max: f64, a_max: f64) -> Self {
        PlanOptions {
            v_max,
            a_max,
            j_max: None,
            joint_j_max: None,
            l_step: None,
            ik: IkOptions::default(),
            timing: TimingOptions::default(),
            certify: CertifyOptions::default(),
            max_repair_rounds: 4,
            repair_share: 0.995,
            repair_threshold: 1.002,
        }
    }
}

/// Positions (from 0, excluding `l`) of the pieces of a segment of length `l` whose pieces start
/// at size `h0`, end at size `h1`, never exceed `hmax`, and grow by at most 1.5x from piece to
/// piece: graded from both ends towards the middle, the middle gap shared out evenly.
fn pieces(l: f64, h0: f64, h1: f64, hmax: f64, out: &mut Vec<f64>) {
    const GROWTH: f64 = 1.5;
    let (h0, h1) = (h0.min(hmax), h1.min(hmax));
    if h0 >= 0.5 * l.min(2.0 * hmax) && h1 >= 0.5 * l.min(2.0 * hmax) {
        // Neighbours at least half as long: equal pieces of at most hmax.
        let c = (l / hmax - PIECE_COUNT_SLACK).ceil().max(1.0) as usize;
        out.extend((0..c).map(|k| l * k as f64 / c as f64));
        return;
    }
    let (mut left, mut a) = (vec![0.0], h0);
    while left[left.len() - 1] + a < 0.5 * l {
        left.push(left[left.len() - 1] + a);
        a = (a * GROWTH).min(hmax);
    }
    let (mut right, mut b) = (vec![l], h1);
    while right[right.len() - 1] - b > 0.5 * l {
        right.push(right[right.len() - 1] - b);
        b = (b * GROWTH).min(hmax);
    }
    // The gap in the middle: merged into the last left piece if small, else shared out.
    let last_piece = |v: &Vec<f64>| if v.len() > 1 { (v[v.len() - 1] - v[v.len() - 2]).abs() } else { f64::INFINITY };
    let (pl, pr) = (last_piece(&left), last_piece(&right));
    let mut gap = right[right.len() - 1] - left[left.len() - 1];
    if left.len() > 1 && gap < 0.5 * pl.min(pr) {
        left.pop();
        gap = right[right.len() - 1] - left[left.len() - 1];
    }
    let c = (gap / pl.min(pr).min(hmax) - PIECE_COUNT_SLACK).ceil().max(1.0) as usize;
    let s0 = left[left.len() - 1];
    out.extend_from_slice(&left);
    out.extend((1..c).map(|k| s0 + gap * k as f64 / c as f64));
    out.extend(right[1..].iter().rev());
}

/// Pieces per speed-change distance `v_max² / a_max` next to a point where the speed changes
/// hard (the ends, reversals, sharp corners). With slow, brisk limits (1e-3 mm/s, 1e6 mm/s²)
/// the tool reaches full speed within nanometres, and a quintic through points millimetres
/// apart cannot follow that: from rest its peak speed is 15/8 of its mean, which the global
/// time scale then pays for (measured: 1.87x the Cartesian time on a 1 mm line).
pub const PIECES_PER_SPEED_CHANGE: f64 = 8.0;

/// The polyline to plan: the input's distinct points with linear points on the segments, so
/// that pieces are at most `l_step` (default [`MAX_PIECE_MM`]), grade smoothly between
/// neighbours, shrink to [`REVERSAL_PIECE_MM`] where the path turns back on itself and to
/// `v_max² / (PIECES_PER_SPEED_CHANGE a_max)` where the speed changes hard; and for every input
/// point the index of its planned point.
fn planned_path(points: &[Point], opts: &PlanOptions) -> Result<(Polyline, Vec<usize>)> {
    let poly = Polyline::new(points)?;
    let (n, m) = (poly.n_points(), poly.n_segments());
    let hmax = opts.l_step.unwrap_or(MAX_PIECE_MM);
    let h_speed_change = opts.v_max * opts.v_max / (PIECES_PER_SPEED_CHANGE * opts.a_max);
    // Piece size wanted at every point: its neighbouring segments' length, small at reversals.
    let mut h_point = vec![0.0; n];
    for i in 0..n {
        let l_in = if i > 0 { poly.lengths[i - 1] } else { f64::INFINITY };
        let l_out = if i < m { poly.lengths[i] } else { f64::INFINITY };
        let mut h = l_in.min(l_out).min(hmax);
        // Never below a few merge distances, so that no piece is merged away.
        let floor = (4.0 * DUPLICATE_MM).min(h);
        let k = if i > 0 && i < m {
            let (a, b) = (poly.units[i - 1], poly.units[i]);
            ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2) + (b[2] - a[2]).powi(2)).sqrt()
        } else {
            f64::INFINITY // the ends: at rest
        };
        if k >= opts.timing.corner_k {
            h = h.min(h_speed_change.max(floor));
        }
        if k >= opts.timing.reversal_k && k.is_finite() {
            h = h.min(REVERSAL_PIECE_MM).min(l_in.min(l_out) / 4.0).max(floor);
        }
        h_point[i] = h;
    }
    let mut pts = Vec::with_capacity(n);
    let mut merged_to_planned = Vec::with_capacity(n);
    let mut at = Vec::new();
    for i in 0..m {
        merged_to_planned.push(pts.len());
        let (p0, u, l) = (poly.points[i], poly.units[i], poly.lengths[i]);
        at.clear();
        pieces(l, h_point[i], h_point[i + 1], hmax.min(l), &mut at);
        for &s in &at {
            pts.push([p0[0] + u[0] * s, p0[1] + u[1] * s, p0[2] + u[2] * s]);
        }
    }
    merged_to_planned.push(pts.len());
    pts.push(poly.points[n - 1]);
    let planned = Polyline::new(&pts)?;
    // Through the planned polyline's own merge map, in case rounding merged a piece.
    let map = poly.input_to_merged.iter().map(|&m| planned.input_to_merged[merged_to_planned[m]]).collect();
    Ok((planned, map))
}

/// Re-point an error about planned point `i` to the first input point that became it.
fn at_input(e: PlanError, planned_to_input: &[usize]) -> PlanError {
    let remap = |i: usize| planned_to_input.get(i).copied().unwrap_or(i);
    let fix = |m: String, i: usize, j: usize| m.replacen(&format!("point {i} "), &format!("point {j} "), 1);
    match e {
        PlanError::UnreachablePoint { message, index } => {
            let j = remap(index);
            PlanError::UnreachablePoint { message: fix(message, index, j), index: j }
        }
        PlanError::JointRange { message, index, joint } => {
            let j = remap(index);
            PlanError::JointRange { message: fix(message, index, j), index: j, joint }
        }
        PlanError::Singularity { message, index, condition } => {
            let j = remap(index);
            PlanError::Singularity { message: fix(message, index, j), index: j, condition }
        }
        other => other,
    }
}

/// Plan a certified, jerk-continuous joint trajectory through `points` (mm) for `robot`.
///
/// Errors: invalid input or limits (`InvalidInput`), points out of reach (`UnreachablePoint`),
/// out of the joint ranges — also when the fitted spline leaves a range between two points —
/// (`JointRange`), near a singularity (`Singularity`); every index is an input point's.
pub fn plan(points: &[Point], robot: &Robot, opts: &PlanOptions) -> Result<Trajectory> {
    validate(points, robot, opts)?;
    let cart = CartesianLimits::new(opts.v_max, opts.a_max)?;
    let (path, input_to_planned) = planned_path(points, opts)?;
    // planned point -> first input point mapped to it (or the nearest earlier one).
    let mut planned_to_input = vec![0usize; path.n_points()];
    for (inp, &pl) in input_to_planned.iter().enumerate().rev() {
        planned_to_input[pl] = inp;
    }
    for i in 1..planned_to_input.len() {
        if input_to_planned[planned_to_input[i]] != i {
            planned_to_input[i] = planned_to_input[i - 1];
        }
    }
    let q = match robot.ik_path(&path.points, None, &opts.ik) {
        Ok(q) => q,
        Err(e) => {
            // A linear point failed: the input points alone say which input point is at fault;
            // if none is, the straight segment between two of them leaves the workspace.
            let k = e.index().unwrap_or(0);
            if input_to_planned.get(planned_to_input[k.min(planned_to_input.len() - 1)]) == Some(&k) {
                return Err(at_input(e, &planned_to_input));
            }
            robot.ik_path(points, None, &opts.ik)?;
            let i = planned_to_input[k.min(planned_to_input.len() - 1)];
            return Err(PlanError::UnreachablePoint {
                message: format!(
                    "the straight segment from point {i} to the next input point leaves the reachable workspace: its linear point {}",
                    e.message().trim_start_matches("point ")
                ),
                index: i,
            });
        }
    };
    let mut joint = robot.limits().clone();
    if let Some(jj) = &opts.joint_j_max {
        joint.j_max = Some(jj.clone());
    }
    let limits = Limits { joint: joint.clone(), tool_v_max: opts.v_max, tool_a_max: opts.a_max, tool_j_max: opts.j_max };
    let geom = Geometry::new(&path, &q, &cart, &joint, &opts.timing)?;
    let p = robot.dof();
    let mut state = geom.initial_state();
    let mut rounds = Vec::new();
    // Sampled a little denser than asked, so that a final time scale up to
    // RESCALE_WITHOUT_RESAMPLING keeps the requested spacing and its certificate follows from
    // this one by `Certificate::time_scaled`, without a second certification.
    let dense = CertifyOptions {
        max_sample_dt: opts.certify.max_sample_dt / RESCALE_WITHOUT_RESAMPLING,
        ..opts.certify
    };
    let (spline, cert, timing) = loop {
        let timing = geom.timing(&cart, &joint, &opts.timing, &state)?;
        check_duration(timing.times[timing.times.len() - 1])?;
        let spline = fit_quintic_at_rest(&timing.times, &q, p)?;
        let cert = certify(&spline, 1.0, robot, &limits, &dense)?;
        let worst = cert.max_ratio.iter().copied().fold(0.0, f64::max);
        rounds.push(RepairRound {
            duration: spline.t_end(),
            worst_ratio: worst,
            violations: cert.violations.len(),
        });
        let range = cert.max_ratio[LimitKind::JointRange as usize];
        if range > 1.0 {
            let peak = cert.worst[LimitKind::JointRange as usize].clone();
            let (span, j) = peak.map_or((0, 0), |pk| (pk.span, pk.joint.unwrap_or(0)));
            // Span k runs from the last input point at or before planned point k to the next.
            let i = planned_to_input[span.min(planned_to_input.len() - 1)];
            return Err(PlanError::JointRange {
                message: format!(
                    "between points {i} and {} the fitted trajectory leaves joint {j}'s range [{:.6}, {:.6}] rad (by {:.3e} of its half-width); the points are too close to the range bound",
                    input_to_planned.partition_point(|&pl| pl <= span).min(points.len() - 1),
                    joint.range_lo[j],
                    joint.range_hi[j],
                    range - 1.0
                ),
                index: i,
                joint: j,
            });
        }
        let to_repair: Vec<_> = cert.violations.iter().filter(|pk| pk.ratio > opts.repair_threshold).collect();
        if to_repair.is_empty() || rounds.len() > opts.max_repair_rounds {
            break (spline, cert, timing);
        }
        state = repair(&state, &timing.speeds, &to_repair, opts);
    };
    // The global time scale for what is left (velocity ~ 1/s, acceleration ~ 1/s², jerk ~ 1/s³).
    // Up to RESCALE_WITHOUT_RESAMPLING the certificate is scaled with the spline; beyond it the
    // tool samples would end too far apart, so the scaled spline is certified again and, rarely,
    // stretched once more.
    let mut scale = 1.0f64;
    let fitted = (spline.knots().to_vec(), cert.clone());
    let (mut spline, mut cert) = (spline, cert);
    for _ in 0..4 {
        let r = |k: LimitKind| cert.max_ratio[k as usize];
        let needed = 1.0f64
            .max(r(LimitKind::JointVelocity))
            .max(r(LimitKind::ToolSpeed))
            .max(r(LimitKind::JointAcceleration).sqrt())
            .max(r(LimitKind::ToolAcceleration).sqrt())
            .max(r(LimitKind::JointJerk).cbrt())
            .max(r(LimitKind::ToolJerk).cbrt());
        if cert.ok && needed <= 1.0 {
            break;
        }
        let step = needed * (1.0 + SCALE_HEADROOM);
        scale *= step;
        let knots: Vec<f64> = fitted.0.iter().map(|t| t * scale).collect();
        spline = QuinticSpline::from_parts(knots, spline.control_points().to_vec(), p)?;
        cert = if scale <= RESCALE_WITHOUT_RESAMPLING {
            fitted.1.time_scaled(scale)
        } else {
            certify(&spline, 1.0, robot, &limits, &opts.certify)?
        };
    }
    if !cert.ok {
        return Err(PlanError::internal(format!(
            "the trajectory failed certification after the global time scale {scale}: {:?}",
            cert.worst
        )));
    }
    Ok(Trajectory::new(
        robot.clone(),
        limits,
        spline,
        scale,
        path,
        input_to_planned,
        timing.speeds.clone(),
        cert,
        rounds,
        timing.joint_bound_segments,
    ))
}

/// One round of the local repair (module docs): new caps and acceleration factors.
fn repair(st: &TimingState, speeds: &[f64], peaks: &[&crate::certify::Peak], opts: &PlanOptions) -> TimingState {
    let n = speeds.len();
    let mu = opts.repair_share;
    let mut fv = vec![1.0f64; n - 1];
    let mut fa = vec![1.0f64; n - 1];
    for pk in peaks {
        let k = pk.span.min(n - 2);
        match pk.kind {
            LimitKind::ToolAcceleration => {
                let lim = mu * opts.a_max;
                let (at, an) = (pk.tangential, pk.normal);
                let total = (at * at + an * an).sqrt().max(f64::MIN_POSITIVE);
                if at < 0.6 * lim && an > 0.0 {
                    fv[k] = fv[k].min((lim * lim - at * at).max(0.0).sqrt() / an);
                } else {
                    fv[k] = fv[k].min(lim / total);
                    fa[k] = fa[k].min(lim / total);
                }
            }
            LimitKind::JointAcceleration => {
                fv[k] = fv[k].min(mu / pk.ratio);
                fa[k] = fa[k].min(mu / pk.ratio);
            }
            LimitKind::ToolSpeed | LimitKind::JointVelocity => fv[k] = fv[k].min((mu / pk.ratio).powi(2)),
            LimitKind::JointJerk | LimitKind::ToolJerk => {
                let f = (mu / pk.ratio).powf(2.0 / 3.0);
                fv[k] = fv[k].min(f);
                fa[k] = fa[k].min(f);
            }
            LimitKind::JointRange => {}
        }
    }
    let mut cap2 = st.cap2.clone();
    // The end points are at rest by the boundary conditions, not by a cap: leave them.
    for i in 1..n - 1 {
        let left = if i > 0 { fv[i - 1] } else { 1.0 };
        let right = if i < n - 1 { fv[i] } else { 1.0 };
        let f = left.min(right);
        if f < 1.0 {
            cap2[i] = cap2[i].min(speeds[i] * speeds[i] * f);
        }
    }
    let accel_factor = st.accel_factor.iter().zip(&fa).map(|(a, b)| a.min(*b)).collect();
    TimingState { cap2, accel_factor }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::path::reference_path;

    #[test]
    fn reference_path_is_certified_within_the_target() {
        let robot = Robot::paper_arm(60.0).unwrap();
        let traj = plan(&reference_path(), &robot, &PlanOptions::new(200.0, 100.0)).unwrap();
        let d = traj.duration();
        eprintln!(
            "reference: {d:.4} s, scale {:.6}, rounds {:?}, ratios {:?}",
            traj.time_scale(),
            traj.rounds(),
            traj.certificate().unwrap().max_ratio
        );
        assert!(traj.certificate().unwrap().ok);
        assert!(d <= 17.8, "duration {d}");
        assert_eq!(traj.input_times().len(), 686);
    }

    #[test]
    fn errors_name_the_input_point() {
        let robot = Robot::paper_arm(60.0).unwrap();
        let mut pts = reference_path()[..20].to_vec();
        pts[3] = pts[2];
        pts[10] = [2000.0, 0.0, 0.0];
        let e = plan(&pts, &robot, &PlanOptions::new(200.0, 100.0)).unwrap_err();
        assert_eq!(e.index(), Some(10), "{e}");
        assert!(e.message().contains("point 10 "), "{e}");
    }

    #[test]
    fn l_step_adds_linear_points_and_keeps_the_input_times() {
        let robot = Robot::paper_arm(60.0).unwrap();
        let pts = [[300.0, 0.0, 0.0], [400.0, 0.0, 0.0], [400.0, 50.0, 0.0]];
        let mut opts = PlanOptions::new(200.0, 100.0);
        opts.l_step = Some(5.0);
        let traj = plan(&pts, &robot, &opts).unwrap();
        assert_eq!(traj.path().n_points(), 20 + 10 + 1);
        assert_eq!(traj.input_to_planned(), &[0, 20, 30]);
        assert!(traj.path().lengths.iter().all(|&l| (l - 5.0).abs() < 1e-9));
        assert!(traj.certificate().unwrap().ok);
    }

    #[test]
    fn uneven_segments_are_graded_regression_60mm_next_to_half_mm() {
        // Hypothesis found this: the spline rang 12 % of joint 3's range past its bound.
        let robot = Robot::paper_arm(60.0).unwrap();
        let pts = [[260.0, 0.0, 0.0], [320.0, 0.0, 0.0], [320.5, 0.0, 0.0], [321.0, 0.0, 0.0], [321.5, 0.0, 0.0], [322.0, 0.0, 0.0]];
        let traj = plan(&pts, &robot, &PlanOptions::new(20.0, 63.0)).unwrap();
        assert!(traj.certificate().unwrap().ok);
        let l = &traj.path().lengths;
        for w in l.windows(2) {
            assert!(w[0] <= 2.0 * w[1] * (1.0 + 1e-6) && w[1] <= 2.0 * w[0] * (1.0 + 1e-6), "{w:?}");
        }
    }

    #[test]
    fn reversal_between_micron_segments_regression() {
        // Hypothesis found this: a reversal after a 2.5e-6 mm segment made 6e-7 mm pieces, which
        // the planned polyline merged, and the input map pointed past its end (a panic).
        let robot = Robot::paper_arm(60.0).unwrap();
        let pts = [[300.0, 0.0, 0.0], [310.0, 0.0, 0.0], [310.0 + 2.5e-6, 0.0, 0.0], [310.0 + 2.5e-6 - 4.2e-5, 0.0, 0.0], [305.0, 0.0, 0.0]];
        let traj = plan(&pts, &robot, &PlanOptions::new(20.0, 20.0)).unwrap();
        assert!(traj.certificate().unwrap().ok);
        assert_eq!(traj.input_times().len(), 5);
    }

    #[test]
    fn reversals_stop_on_the_path_regression() {
        // 4 points on 50 mm with a reversal once swung the tool 128 mm off the path.
        let robot = Robot::paper_arm(60.0).unwrap();
        for pts in [
            vec![[300.0, 0.0, 0.0], [310.0, 0.0, 0.0], [270.0, 0.0, 0.0]],
            vec![[300.0, -50.0, 0.0], [300.0, 50.0, 0.0], [300.0, -50.0, 0.0]],
        ] {
            let traj = plan(&pts, &robot, &PlanOptions::new(20.0, 123.0)).unwrap();
            let rep = traj.report(2000.0).unwrap();
            assert!(rep.max_deviation_mm < 0.02, "{pts:?}: deviation {} mm", rep.max_deviation_mm);
            assert!(traj.duration() < 20.0, "{pts:?}: {} s", traj.duration());
        }
    }
}
