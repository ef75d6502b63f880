//! Stages 1 + 2 joined: the tool's motion along the polyline in Cartesian space (the paper's
//! Fig. 7). Look-ahead speeds at the break points, one ACC/DEC profile per segment, the time of
//! every point, the linear points at `l_step`, and the tool's state at any time.
//!
//! This is the paper's Cartesian stage on its own, as Python's `ct.cartesian_plan` gives it.
//! `plan()` does not run it: its joint-space timing (stage 4, [`crate::timing`]) redoes the
//! Cartesian look-ahead with the caps the quintic fit needs, on the same passes
//! ([`crate::lookahead::passes_v2`]) and the same Tab. 2 durations
//! ([`crate::profile::segment_time`]).

use crate::error::Result;
use crate::lookahead::{lookahead, CartesianLimits, Options};
use crate::path::{check_l_step, Point, Polyline};
use crate::profile::Profile;
use crate::tolerances::LINEAR_POINT_REMAINDER;

/// The tool's planned motion along a polyline. Units mm, mm/s, mm/s², s.
#[derive(Debug, Clone)]
pub struct CartesianPlan {
    pub path: Polyline,
    pub limits: CartesianLimits,
    /// Look-ahead speed at every merged point, mm/s.
    pub speeds: Vec<f64>,
    /// Time at every merged point, s; `times[0] = 0`.
    pub times: Vec<f64>,
    /// Distance along the path at every merged point, mm.
    pub distances: Vec<f64>,
    /// Profile of every segment.
    pub profiles: Vec<Profile>,
}

/// The tool's state at one time: position (mm), speed along the path (mm/s), tangential
/// acceleration (mm/s²) and jerk (mm/s³), distance travelled along the path (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolState {
    pub position: Point,
    pub speed: f64,
    pub acceleration: f64,
    pub jerk: f64,
    pub distance: f64,
}

/// The points of the discretised path: break points plus linear points every `l_step` mm.
#[derive(Debug, Clone, Default)]
pub struct LinearPoints {
    pub points: Vec<Point>,
    pub times: Vec<f64>,
    pub speeds: Vec<f64>,
    /// Index of the segment each point lies on (a break point: the segment it starts).
    pub segment: Vec<usize>,
}

impl CartesianPlan {
    /// Plan stages 1 and 2 for `path`.
    pub fn new(path: Polyline, limits: CartesianLimits, opts: &Options) -> Result<Self> {
        if let Some(l) = opts.l_step {
            check_l_step(l, &path.lengths)?;
        }
        let speeds = lookahead(&path, &limits, opts)?;
        let mut profiles = Vec::with_capacity(path.n_segments());
        let mut times = Vec::with_capacity(path.n_points());
        let mut distances = Vec::with_capacity(path.n_points());
        times.push(0.0);
        distances.push(0.0);
        for (i, &l) in path.lengths.iter().enumerate() {
            let p = Profile::new(l, speeds[i], speeds[i + 1], limits.v_max, limits.a_max)?;
            times.push(times[i] + p.duration());
            distances.push(distances[i] + l);
            profiles.push(p);
        }
        Ok(CartesianPlan { path, limits, speeds, times, distances, profiles })
    }

    pub fn duration(&self) -> f64 {
        self.times[self.times.len() - 1]
    }

    /// The segment that is under way at time `t` (the last one at or after the end).
    pub fn segment_at(&self, t: f64) -> usize {
        let n = self.profiles.len();
        // partition_point: first time > t; the segment starts one before it.
        self.times.partition_point(|&x| x <= t).clamp(1, n) - 1
    }

    /// The tool's state at time `t`, s (clamped to `[0, duration]`).
    pub fn state(&self, t: f64) -> ToolState {
        let t = t.clamp(0.0, self.duration());
        let i = self.segment_at(t);
        let [s, v, a, j] = self.profiles[i].state(t - self.times[i]);
        let (p0, u) = (self.path.points[i], self.path.units[i]);
        ToolState {
            position: [p0[0] + u[0] * s, p0[1] + u[1] * s, p0[2] + u[2] * s],
            speed: v,
            acceleration: a,
            jerk: j,
            distance: self.distances[i] + s,
        }
    }

    /// Break points and linear points every `l_step` mm along each segment, each with the time
    /// and speed its segment's profile gives it. The last break point closes the list.
    pub fn linear_points(&self, l_step: f64) -> LinearPoints {
        let mut out = LinearPoints::default();
        for (i, prof) in self.profiles.iter().enumerate() {
            let (p0, u) = (self.path.points[i], self.path.units[i]);
            let mut k = 0usize;
            loop {
                let s = k as f64 * l_step;
                // Stop short of the segment's end: a tiny remainder is its end point.
                if k > 0 && s >= prof.length - LINEAR_POINT_REMAINDER * l_step {
                    break;
                }
                let t = if k == 0 { 0.0 } else { prof.time_at(s) };
                out.points.push([p0[0] + u[0] * s, p0[1] + u[1] * s, p0[2] + u[2] * s]);
                out.times.push(self.times[i] + t);
                out.speeds.push(if k == 0 { self.speeds[i] } else { prof.state(t)[1] });
                out.segment.push(i);
                k += 1;
            }
        }
        let last = self.path.n_points() - 1;
        out.points.push(self.path.points[last]);
        out.times.push(self.times[last]);
        out.speeds.push(self.speeds[last]);
        out.segment.push(self.profiles.len() - 1);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::path::reference_path;

    fn reference_plan() -> CartesianPlan {
        let poly = Polyline::new(&reference_path()).unwrap();
        CartesianPlan::new(poly, CartesianLimits::new(200.0, 100.0).unwrap(), &Options::default())
            .unwrap()
    }

    #[test]
    fn sampled_motion_keeps_limits_and_ends_at_rest() {
        let plan = reference_plan();
        let n = (plan.duration() * 10_000.0) as usize;
        let mut last_d = 0.0;
        for k in 0..=n {
            let st = plan.state(plan.duration() * k as f64 / n as f64);
            assert!(st.speed <= 200.0 * (1.0 + 1e-12));
            assert!(st.acceleration.abs() <= 100.0 * (1.0 + 1e-12));
            assert!(st.distance >= last_d - 1e-9);
            last_d = st.distance;
        }
        assert_eq!(plan.state(0.0).speed, 0.0);
        assert!(plan.state(plan.duration()).speed.abs() < 1e-12);
        let end = plan.state(plan.duration()).position;
        assert!((end[0] - 260.0).abs() < 1e-9 && (end[1] + 140.0).abs() < 1e-9);
    }

    #[test]
    fn linear_points_lie_on_segments_in_time_order() {
        let plan = reference_plan();
        let lp = plan.linear_points(0.5);
        assert!(lp.points.len() > 686);
        for w in lp.times.windows(2) {
            assert!(w[1] > w[0]);
        }
        for (k, &t) in lp.times.iter().enumerate() {
            let st = plan.state(t);
            for ax in 0..3 {
                assert!((st.position[ax] - lp.points[k][ax]).abs() < 1e-6);
            }
        }
    }
}
