//! The result of `plan`: the certified quintic B-spline of every joint, with what limited it
//! (the certificate's worst peaks) and how it was obtained (the repair rounds, the global time
//! scale), evaluation of joint and tool states at arrays of times, and the report of the
//! paper's figures. Units mm, rad, s.

use std::sync::OnceLock;

use crate::bspline::QuinticSpline;
use crate::certify::{certify, check_certifiable, Certificate, Limits, Peak, N_LIMIT_KINDS};
use crate::checks::{check_positive, check_sample_count};
use crate::error::{PlanError, Result};
use crate::kinematics::Robot;
use crate::path::{deviation_near, Point, Polyline};

/// One fit of the repair loop.
#[derive(Debug, Clone, PartialEq)]
pub struct RepairRound {
    /// Duration of that fit, s (before the global scale).
    pub duration: f64,
    /// Its largest limit ratio (certificate).
    pub worst_ratio: f64,
    /// Its number of violating (span, limit, joint) triples.
    pub violations: usize,
}

/// The paper's figures plus the certificate's, for one trajectory (`Trajectory::report`).
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// Execution time, s.
    pub duration: f64,
    /// Mean of the tool's acceleration norm over time, mm/s² (the paper: 66.8).
    pub mean_tool_acceleration: f64,
    /// Time with the tool's acceleration above 0.5 and 0.8 `a_max`, s (the paper's Fig. 11).
    pub time_above_half: f64,
    pub time_above_08: f64,
    /// The same times as shares of the duration (the paper: about 75 % above 0.5 `a_max`).
    pub share_above_half: f64,
    pub share_above_08: f64,
    pub peak_tool_speed: f64,
    pub peak_tool_acceleration: f64,
    /// Largest ratio of every limit (index = `LimitKind as usize`) and where it is.
    pub max_ratio: [f64; N_LIMIT_KINDS],
    pub worst: [Option<Peak>; N_LIMIT_KINDS],
    /// Largest distance of the tool from the input polyline, mm: sampled from the corridor's
    /// polyline, plus its slack where points were absorbed (then a bound, at most the slack
    /// above the sampled distance from the input's).
    pub max_deviation_mm: f64,
    /// Refits after the first fit, and the global time scale (1 = none).
    pub repair_rounds: usize,
    pub time_scale: f64,
    /// Segments whose time a joint set in Eq. 15.
    pub joint_bound_segments: usize,
    /// The sampling rate of the sampled figures, Hz.
    pub rate_hz: f64,
}

/// What a trajectory is made of, as it is stored (a pickle holds exactly these): the robot,
/// the limits, the joint splines in final (scaled) time and how they were obtained. No
/// certificate: that is computed from these, never stored.
#[derive(Debug, Clone)]
pub struct TrajectoryParts {
    pub robot: Robot,
    pub limits: Limits,
    pub spline: QuinticSpline,
    /// The global time scale applied after the local repair (1 = none).
    pub time_scale: f64,
    /// The planned polyline (distinct input points plus linear points).
    pub path: Polyline,
    /// For every input point, its index among the planned points.
    pub input_to_planned: Vec<usize>,
    /// Tool speed at every planned point from the look-ahead (before the global scale), mm/s.
    pub lookahead_speeds: Vec<f64>,
    pub rounds: Vec<RepairRound>,
    /// Segments whose time a joint set in Eq. 15.
    pub joint_bound_segments: usize,
}

/// A certified joint trajectory.
#[derive(Debug, Clone)]
pub struct Trajectory {
    parts: TrajectoryParts,
    /// Set by the planner; for a trajectory rebuilt from parts, computed on first use.
    certificate: OnceLock<Certificate>,
}

fn norm3(v: &[f64]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

impl Trajectory {
    /// The planner's trajectory with its certificate.
    pub fn certified(parts: TrajectoryParts, certificate: Certificate) -> Self {
        Trajectory { parts, certificate: OnceLock::from(certificate) }
    }

    /// A trajectory from its stored parts (a pickle): the parts are checked for consistency
    /// now, and the certificate is never taken from the store but computed again from the
    /// spline, the robot and the limits on first use ([`Trajectory::certificate`]), so that
    /// loading many trajectories costs no certification until one is asked for.
    pub fn from_parts(parts: TrajectoryParts) -> Result<Self> {
        let TrajectoryParts { robot, limits, spline, path, input_to_planned, lookahead_speeds, .. } = &parts;
        if path.n_points() != spline.breakpoints().len() || lookahead_speeds.len() != path.n_points() {
            return Err(PlanError::invalid("inconsistent trajectory parts: points, speeds and knots differ in count"));
        }
        if let Some(&bad) = input_to_planned.iter().find(|&&i| i >= path.n_points()) {
            return Err(PlanError::invalid(format!("inconsistent trajectory parts: planned index {bad} out of range")));
        }
        check_certifiable(spline, 1.0, robot, limits)?;
        Ok(Trajectory { parts, certificate: OnceLock::new() })
    }

    /// The stored parts.
    pub fn parts(&self) -> &TrajectoryParts {
        &self.parts
    }

    pub fn duration(&self) -> f64 {
        self.parts.spline.t_end()
    }
    pub fn robot(&self) -> &Robot {
        &self.parts.robot
    }
    pub fn limits(&self) -> &Limits {
        &self.parts.limits
    }
    /// The joint splines, in final (scaled) time.
    pub fn spline(&self) -> &QuinticSpline {
        &self.parts.spline
    }
    pub fn time_scale(&self) -> f64 {
        self.parts.time_scale
    }
    /// The planned polyline (distinct input points plus linear points).
    pub fn path(&self) -> &Polyline {
        &self.parts.path
    }
    /// Tool speed at every planned point from the look-ahead (before the global scale), mm/s.
    pub fn lookahead_speeds(&self) -> &[f64] {
        &self.parts.lookahead_speeds
    }
    /// The certificate of the final trajectory (the planner's; for one rebuilt from parts,
    /// certified now if not yet).
    pub fn certificate(&self) -> Result<&Certificate> {
        if let Some(c) = self.certificate.get() {
            return Ok(c);
        }
        let c = self.verify()?;
        Ok(self.certificate.get_or_init(|| c))
    }
    /// Certify the final trajectory again, from its spline, robot and limits: what Python's
    /// `Trajectory.verify()` reports.
    pub fn verify(&self) -> Result<Certificate> {
        certify(&self.parts.spline, 1.0, &self.parts.robot, &self.parts.limits)
    }
    pub fn rounds(&self) -> &[RepairRound] {
        &self.parts.rounds
    }
    pub fn joint_bound_segments(&self) -> usize {
        self.parts.joint_bound_segments
    }
    /// Time of every planned point, s.
    pub fn times(&self) -> &[f64] {
        self.parts.spline.breakpoints()
    }
    /// Time of every input point, s (a merged duplicate gets its twin's).
    pub fn input_times(&self) -> Vec<f64> {
        let t = self.times();
        self.parts.input_to_planned.iter().map(|&i| t[i]).collect()
    }
    /// For every input point, its index among the planned points.
    pub fn input_to_planned(&self) -> &[usize] {
        &self.parts.input_to_planned
    }

    /// Joint derivatives `0..=max_deriv` at `times` (clamped to `[0, duration]`): `max_deriv + 1`
    /// blocks, each row-major `len(times) × p`.
    pub fn joint_states(&self, times: &[f64], max_deriv: usize) -> Result<Vec<f64>> {
        let mut out = vec![0.0; (max_deriv + 1) * times.len() * self.parts.spline.columns()];
        self.parts.spline.eval_many_derivs(times, max_deriv, &mut out)?;
        Ok(out)
    }

    /// Tool position (mm), velocity (mm/s) and acceleration (mm/s²) at `times`.
    pub fn tool_states(&self, times: &[f64]) -> Result<(Vec<Point>, Vec<Point>, Vec<Point>)> {
        let m = times.len() * self.parts.spline.columns();
        let st = self.joint_states(times, 2)?;
        let (q, rest) = st.split_at(m);
        let (qd, qdd) = rest.split_at(m);
        let pos = self.parts.robot.fk_positions(q)?;
        let vel = self.parts.robot.tool_velocities(q, qd)?.into_iter().map(|v| [v[0], v[1], v[2]]).collect();
        let acc = self.parts.robot.tool_accelerations(q, qd, qdd)?.into_iter().map(|a| [a[0], a[1], a[2]]).collect();
        Ok((pos, vel, acc))
    }

    /// The report, with the sampled figures taken at `rate_hz`.
    pub fn report(&self, rate_hz: f64) -> Result<Report> {
        check_positive("rate_hz", rate_hz)?;
        let t_end = self.duration();
        check_sample_count(t_end, rate_hz)?;
        let cert = self.certificate()?;
        let n = ((t_end * rate_hz).ceil() as usize).max(1);
        let times: Vec<f64> = (0..=n).map(|k| t_end * k as f64 / n as f64).collect();
        let dt = t_end / n as f64;
        let a_max = self.parts.limits.tool_a_max;
        let (mut sum_a, mut above_half, mut above_08, mut peak_v, mut peak_a, mut dev) = (0.0, 0.0, 0.0, 0.0f64, 0.0f64, 0.0f64);
        let bp = self.parts.spline.breakpoints();
        // The deviation from the path: the corridor's polyline (the planned points before smoothing).
        let pts = self.parts.limits.corridor.as_ref().map_or(&self.parts.path.points, |c| &c.points);
        let slack = self.parts.limits.corridor.as_ref().map_or(0.0, |c| c.slack);
        // In chunks, so that memory stays small at any rate.
        for chunk in times.chunks(8192) {
            let (pos, vel, acc) = self.tool_states(chunk)?;
            for (k, &t) in chunk.iter().enumerate() {
                let a = norm3(&acc[k]);
                sum_a += a;
                if a > 0.5 * a_max {
                    above_half += dt;
                }
                if a > 0.8 * a_max {
                    above_08 += dt;
                }
                peak_v = peak_v.max(norm3(&vel[k]));
                peak_a = peak_a.max(a);
                let span = bp.partition_point(|&x| x <= t).clamp(1, bp.len() - 1) - 1;
                dev = dev.max(deviation_near(pts, span, &pos[k]));
            }
        }
        let report = Report {
            duration: t_end,
            mean_tool_acceleration: sum_a / times.len() as f64,
            time_above_half: above_half,
            time_above_08: above_08,
            share_above_half: above_half / t_end,
            share_above_08: above_08 / t_end,
            peak_tool_speed: peak_v,
            peak_tool_acceleration: peak_a,
            max_ratio: cert.max_ratio,
            worst: cert.worst,
            max_deviation_mm: dev + slack,
            repair_rounds: self.parts.rounds.len().saturating_sub(1),
            time_scale: self.parts.time_scale,
            joint_bound_segments: self.parts.joint_bound_segments,
            rate_hz,
        };
        if !(report.mean_tool_acceleration.is_finite() && dev.is_finite()) {
            return Err(PlanError::internal("non-finite figure in the report"));
        }
        Ok(report)
    }
}
