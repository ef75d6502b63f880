//! Stage 2: the ACC/DEC profile of one straight segment (paper §2.2, Eq. 11, Tabs. 1-2).
//!
//! ```text
//!  speed                                 Every change of speed is the cubic of Eq. 11:
//!   v_peak ┤      ___________             V(τ) = V0 + (V1 - V0)(3x² - 2x³),  x = τ / T,
//!          │     /           \            T = |V1 - V0| / A_a,  A_a = 2/3 a_m (Eq. 12),
//!   V_s  ──┤ ___/             \           so the acceleration is 0 at both ends of a ramp
//!          │                   \___ V_e   and peaks at 1.5 A_a = a_m in its middle.
//!          └──┬────┬─────────┬────┬──► t
//!             0  t_acc   t_acc+t_c  T
//! ```
//! Paper typo: Eq. 11's last term prints `T0^3 (3 T1 - T0)`; it must be `T0^2 (3 T1 - T0)` for
//! `V(T0) = V0`. We use the shifted form above, the same cubic.
//!
//! The seven cases of Tab. 1 (with `A_a` in `L_b` and `V_a`, Correction 1):
//! `L_b = (2 V_m² - V_s² - V_e²) / (2 A_a)` is the length needed to reach `V_m` and come back;
//! `V_a = sqrt((2 A_a L + V_s² + V_e²) / 2)` is the peak speed when there is no uniform phase.
//!
//! | case | condition                    | shape                   | duration (Tab. 2)                         |
//! |------|------------------------------|-------------------------|-------------------------------------------|
//! | I    | L ≤ L_b, V_s = V_e           | up to V_a, back down    | 2 (V_a - V_s) / A_a                       |
//! | II   | L ≤ L_b, V_e = V_a           | ACC only                | (V_e - V_s) / A_a                         |
//! | III  | L ≤ L_b, V_s = V_a           | DEC only                | (V_s - V_e) / A_a                         |
//! | IV   | L > L_b, V_e = V_m           | ACC, uniform            | (2 A_a L + (V_m - V_s)²) / (2 A_a V_m)    |
//! | V    | L > L_b, V_s = V_m           | uniform, DEC            | (2 A_a L + (V_m - V_e)²) / (2 A_a V_m)    |
//! | VI   | L ≤ L_b, V_s, V_e < V_m      | ACC to V_a, DEC         | (2 V_a - V_s - V_e) / A_a                 |
//! | VII  | L > L_b, V_s, V_e < V_m      | ACC, uniform, DEC       | (2A_aL + (V_m-V_s)² + (V_m-V_e)²)/(2A_aV_m)|
//!
//! Case I is case VI with equal end speeds; both IV and V hold when `V_s = V_e = V_m` (pure
//! uniform motion), which we label IV. All seven are one formula here: ACC from `V_s` to
//! `v_peak = min(V_m, V_a)`, uniform at `v_peak`, DEC to `V_e`; `case` names the shape.

use crate::checks::{check_non_negative, check_positive};
use crate::error::{PlanError, Result};
use crate::tolerances::REL_SLACK;

/// The shape of every change of speed along the path (`PlanOptions::profile`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ProfileKind {
    /// Tab. 1-2: cubic ramps of average acceleration `2/3 a_m` (Eq. 12) per segment.
    #[default]
    Paper,
    /// Trapezoidal acceleration: the seven-phase S-curve under the tool jerk limit, as a
    /// moving-average filter of the acceleration-limited law ([`crate::jerk_filter`]).
    JerkLimited,
}

impl ProfileKind {
    /// `"paper"` or `"jerk_limited"`, as Python and the CLI spell it.
    pub fn name(&self) -> &'static str {
        match self {
            ProfileKind::Paper => "paper",
            ProfileKind::JerkLimited => "jerk_limited",
        }
    }

    pub fn parse(name: &str) -> Result<ProfileKind> {
        match name {
            "paper" => Ok(ProfileKind::Paper),
            "jerk_limited" => Ok(ProfileKind::JerkLimited),
            _ => Err(PlanError::invalid(format!("profile must be 'paper' or 'jerk_limited', got {name:?}"))),
        }
    }
}

/// Position, velocity, acceleration and jerk of one cubic ramp from `v0` to `v1` lasting `t`,
/// at local time `tau ∈ [0, t]` (Eq. 11 shifted to start at 0).
#[inline]
fn ramp(v0: f64, v1: f64, t: f64, tau: f64) -> [f64; 4] {
    if t <= 0.0 {
        return [v0 * tau, v0, 0.0, 0.0];
    }
    let d = v1 - v0;
    let x = tau / t;
    let x2 = x * x;
    [
        v0 * tau + d * t * (x2 * x - 0.5 * x2 * x2),
        v0 + d * (3.0 * x2 - 2.0 * x2 * x),
        d / t * 6.0 * (x - x2),
        d / (t * t) * (6.0 - 12.0 * x),
    ]
}

/// The duration of Tab. 2 for a segment of `length` from `v_start` to `v_end` under the cap
/// `v_max`, with ramps of average acceleration `a_avg` (`A_a`; any unit system). No validation:
/// the caller guarantees finite non-negative speeds, `length >= 0`, `a_avg > 0`, `v_max > 0` and
/// Eq. 8 (`|v_e² - v_s²| <= 2 a_avg L`, up to rounding). Used by the joint-space timing, which
/// evaluates it for every joint and segment.
#[inline]
pub fn segment_time(length: f64, v_start: f64, v_end: f64, v_max: f64, a_avg: f64) -> f64 {
    let (vs, ve) = (v_start, v_end);
    let l_b = (2.0 * v_max * v_max - vs * vs - ve * ve) / (2.0 * a_avg);
    if length <= l_b {
        // Cases I, II, III, VI: no uniform phase; V_a is at least the larger end speed.
        let v_a = ((2.0 * a_avg * length + vs * vs + ve * ve) / 2.0).max(0.0).sqrt().max(vs).max(ve);
        (2.0 * v_a - vs - ve) / a_avg
    } else {
        // Cases IV, V, VII.
        (2.0 * a_avg * length + (v_max - vs).powi(2) + (v_max - ve).powi(2)) / (2.0 * a_avg * v_max)
    }
}

/// One segment's ACC/DEC profile. Lengths mm, speeds mm/s, times s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Profile {
    pub length: f64,
    pub v_start: f64,
    pub v_end: f64,
    pub v_max: f64,
    pub a_max: f64,
    /// The case of Tab. 1, 1 to 7.
    pub case: u8,
    /// The top speed of the profile: `V_m` with a uniform phase, else `V_a` (or an end speed).
    pub v_peak: f64,
    pub t_acc: f64,
    pub t_uniform: f64,
    pub t_dec: f64,
}

impl Profile {
    /// Build the profile of a segment of `length` mm from `v_start` to `v_end` (mm/s) under the
    /// speed cap `v_max` (mm/s) and peak acceleration `a_max` (mm/s²).
    ///
    /// Errors: non-finite or non-positive length or limits, negative speeds, end speeds above
    /// `v_max`, or end speeds that no profile can join within `length` (Eq. 8 with `A_a` violated).
    pub fn new(length: f64, v_start: f64, v_end: f64, v_max: f64, a_max: f64) -> Result<Self> {
        check_positive("length", length)?;
        check_positive("v_max", v_max)?;
        check_positive("a_max", a_max)?;
        check_non_negative("v_start", v_start)?;
        check_non_negative("v_end", v_end)?;
        for (name, v) in [("v_start", v_start), ("v_end", v_end)] {
            if v > v_max * (1.0 + REL_SLACK) {
                return Err(PlanError::invalid(format!(
                    "{name} = {v} mm/s is above v_max = {v_max} mm/s"
                )));
            }
        }
        let (vs, ve) = (v_start.min(v_max), v_end.min(v_max));
        let a = 2.0 / 3.0 * a_max; // A_a, Eq. 12
        let reach = 2.0 * a * length;
        // Slack: relative to the reach, plus a few ulps of v² (squaring a square root of a
        // look-ahead v² need not give it back exactly).
        let ulps = 8.0 * f64::EPSILON * vs.max(ve).powi(2);
        if (ve * ve - vs * vs).abs() > reach * (1.0 + REL_SLACK) + ulps {
            return Err(PlanError::invalid(format!(
                "no ACC/DEC profile joins {vs} mm/s to {ve} mm/s within {length} mm at a_max = {a_max} mm/s^2 (Eq. 8 needs |v_e^2 - v_s^2| <= 4/3 a_max L)"
            )));
        }
        let l_b = (2.0 * v_max * v_max - vs * vs - ve * ve) / (2.0 * a); // Tab. 1
        let v_a = ((reach + vs * vs + ve * ve) / 2.0).sqrt(); // Tab. 1
        // Equal speeds up to rounding, relative to the speeds compared: relative to v_max, a
        // v_max of 1e10 mm/s once made 0 "near" a peak of 1.15 mm/s (case 2 with no speed at
        // all: an infinite duration).
        let near = |x: f64, y: f64| (x - y).abs() <= REL_SLACK * x.max(y);
        let (case, v_peak) = if length > l_b {
            let case = if near(ve, v_max) {
                4
            } else if near(vs, v_max) {
                5
            } else {
                7
            };
            (case, v_max)
        } else if ve >= v_a || near(ve, v_a) {
            (2, ve)
        } else if vs >= v_a || near(vs, v_a) {
            (3, vs)
        } else if near(vs, ve) {
            (1, v_a)
        } else {
            (6, v_a)
        };
        let t_acc = (v_peak - vs) / a;
        let t_dec = (v_peak - ve) / a;
        let l_ramps = (v_peak + vs) / 2.0 * t_acc + (v_peak + ve) / 2.0 * t_dec;
        // Rounding may leave a pure ramp a hair (ulps of v² / a) longer than `length`; the ramp
        // is kept as it is, so its acceleration stays exactly a_m, and `state` clamps the
        // position to `length`.
        let t_uniform = if l_ramps < length { (length - l_ramps) / v_peak } else { 0.0 };
        Ok(Profile { length, v_start: vs, v_end: ve, v_max, a_max, case, v_peak, t_acc, t_uniform, t_dec })
    }

    /// Total time of the profile, s (Tab. 2).
    pub fn duration(&self) -> f64 {
        self.t_acc + self.t_uniform + self.t_dec
    }

    /// Distance (mm), speed (mm/s), acceleration (mm/s²) and jerk (mm/s³) at time `t` (s) from
    /// the segment's start. `t` is clamped to `[0, duration]`.
    pub fn state(&self, t: f64) -> [f64; 4] {
        let t = t.clamp(0.0, self.duration());
        if t < self.t_acc {
            let [s, v, a, j] = ramp(self.v_start, self.v_peak, self.t_acc, t);
            return [s.min(self.length), v, a, j];
        }
        let l_acc = (self.v_start + self.v_peak) / 2.0 * self.t_acc;
        let t1 = self.t_acc + self.t_uniform;
        if t < t1 || self.t_dec <= 0.0 {
            return [(l_acc + self.v_peak * (t - self.t_acc)).min(self.length), self.v_peak, 0.0, 0.0];
        }
        let l1 = l_acc + self.v_peak * self.t_uniform;
        let [s, v, a, j] = ramp(self.v_peak, self.v_end, self.t_dec, t - t1);
        [(l1 + s).min(self.length), v, a, j]
    }

    /// The time (s) at which the profile has covered `s` mm (0 ≤ s ≤ length): the inverse of the
    /// position, found by bisection on the monotone position (speed ≥ 0).
    pub fn time_at(&self, s: f64) -> f64 {
        let s = s.clamp(0.0, self.length);
        let (mut lo, mut hi) = (0.0, self.duration());
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if self.state(mid)[0] < s {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const VM: f64 = 200.0;
    const AM: f64 = 100.0;
    const AA: f64 = 2.0 / 3.0 * AM;

    /// Checks every case: duration (Tab. 2), end states, continuity at the joins, peak
    /// acceleration, monotone position ending at `length`.
    fn check(p: &Profile, case: u8, duration: f64) {
        assert_eq!(p.case, case, "{p:?}");
        assert!((p.duration() - duration).abs() <= 1e-12 * duration.max(1.0), "{p:?} vs {duration}");
        let end = p.state(p.duration());
        assert!((end[0] - p.length).abs() <= 1e-9 * p.length);
        assert!((end[1] - p.v_end).abs() <= 1e-9 * VM);
        assert!(end[2].abs() < 1e-9);
        assert!((p.state(0.0)[1] - p.v_start).abs() < 1e-12);
        assert!(p.state(0.0)[2].abs() < 1e-12);
        // Joins: speed and acceleration continuous.
        for tj in [p.t_acc, p.t_acc + p.t_uniform] {
            let (a, b) = (p.state(tj - 1e-9), p.state(tj + 1e-9));
            assert!((a[1] - b[1]).abs() < 1e-6 && (a[2] - b[2]).abs() < 1e-5, "{a:?} {b:?}");
        }
        // Peak acceleration: a_m exactly when a full ACC (or DEC) ramp exists, never above.
        let n = 20000;
        let mut peak: f64 = 0.0;
        let mut last_s = -1.0;
        for k in 0..=n {
            let st = p.state(p.duration() * k as f64 / n as f64);
            peak = peak.max(st[2].abs());
            assert!(st[0] >= last_s - 1e-12);
            last_s = st[0];
            assert!(st[1] <= VM * (1.0 + 1e-12) && st[1] >= -1e-12);
        }
        assert!(peak <= AM * (1.0 + 1e-12));
        if p.t_acc > 0.0 {
            let mid = p.state(p.t_acc / 2.0)[2];
            assert!((mid - AM).abs() <= 1e-12 * AM, "peak of ACC {mid}");
        }
        if p.t_dec > 0.0 {
            let mid = p.state(p.t_acc + p.t_uniform + p.t_dec / 2.0)[2];
            assert!((mid + AM).abs() <= 1e-12 * AM, "peak of DEC {mid}");
        }
    }

    fn v_a(l: f64, vs: f64, ve: f64) -> f64 {
        ((2.0 * AA * l + vs * vs + ve * ve) / 2.0).sqrt()
    }

    #[test]
    fn case_1_symmetric_up_and_down() {
        let p = Profile::new(50.0, 20.0, 20.0, VM, AM).unwrap();
        let va = v_a(50.0, 20.0, 20.0);
        check(&p, 1, 2.0 * (va - 20.0) / AA);
    }

    #[test]
    fn case_2_acc_only() {
        let (vs, l) = (10.0, 100.0);
        let ve = (vs * vs + 2.0 * AA * l).sqrt();
        let p = Profile::new(l, vs, ve, VM, AM).unwrap();
        check(&p, 2, (ve - vs) / AA);
    }

    #[test]
    fn case_3_dec_only() {
        let (ve, l) = (0.0, 80.0);
        let vs = (ve * ve + 2.0 * AA * l).sqrt();
        let p = Profile::new(l, vs, ve, VM, AM).unwrap();
        check(&p, 3, (vs - ve) / AA);
    }

    #[test]
    fn case_4_acc_then_uniform() {
        let (l, vs) = (1000.0, 50.0);
        let p = Profile::new(l, vs, VM, VM, AM).unwrap();
        check(&p, 4, (2.0 * AA * l + (VM - vs).powi(2)) / (2.0 * AA * VM));
    }

    #[test]
    fn case_5_uniform_then_dec() {
        let (l, ve) = (1000.0, 30.0);
        let p = Profile::new(l, VM, ve, VM, AM).unwrap();
        check(&p, 5, (2.0 * AA * l + (VM - ve).powi(2)) / (2.0 * AA * VM));
    }

    #[test]
    fn case_6_acc_to_v_a_then_dec() {
        let (l, vs, ve) = (100.0, 0.0, 40.0);
        let p = Profile::new(l, vs, ve, VM, AM).unwrap();
        check(&p, 6, (2.0 * v_a(l, vs, ve) - vs - ve) / AA);
    }

    #[test]
    fn case_7_acc_uniform_dec() {
        let (l, vs, ve) = (2000.0, 0.0, 0.0);
        let p = Profile::new(l, vs, ve, VM, AM).unwrap();
        check(&p, 7, (2.0 * AA * l + (VM - vs).powi(2) + (VM - ve).powi(2)) / (2.0 * AA * VM));
    }

    #[test]
    fn pure_uniform_motion_is_case_4() {
        let p = Profile::new(100.0, VM, VM, VM, AM).unwrap();
        check(&p, 4, 100.0 / VM);
    }

    #[test]
    fn boundary_l_equals_l_b_is_case_6() {
        let (vs, ve) = (20.0, 60.0);
        let l_b = (2.0 * VM * VM - vs * vs - ve * ve) / (2.0 * AA);
        let p = Profile::new(l_b, vs, ve, VM, AM).unwrap();
        assert_eq!(p.case, 6);
        assert!((p.v_peak - VM).abs() < 1e-9);
    }

    #[test]
    fn a_huge_speed_limit_does_not_blur_the_cases() {
        // 1 mm from rest to rest never reaches v_max: case 1 with the same peak for any v_max.
        let small = Profile::new(1.0, 0.0, 0.0, 1e9, 1.0).unwrap();
        for v_max in [1e10, 1e12, 1e300] {
            let p = Profile::new(1.0, 0.0, 0.0, v_max, 1.0).unwrap();
            assert_eq!((p.case, p.v_peak, p.duration()), (1, small.v_peak, small.duration()), "v_max {v_max}");
        }
    }

    #[test]
    fn infeasible_and_bad_profiles_are_errors() {
        assert!(Profile::new(1.0, 0.0, 150.0, VM, AM).is_err());
        assert!(Profile::new(0.0, 0.0, 0.0, VM, AM).is_err());
        assert!(Profile::new(1.0, 0.0, 0.0, -1.0, AM).is_err());
        assert!(Profile::new(1.0, 0.0, 0.0, VM, f64::NAN).is_err());
        assert!(Profile::new(1.0, 250.0, 0.0, VM, AM).is_err());
    }

    #[test]
    fn segment_time_is_tab2_duration_in_all_cases() {
        let cases = [
            (50.0, 20.0, 20.0),
            (100.0, 10.0, (100.0f64 + 2.0 * AA * 100.0).sqrt()),
            (80.0, (2.0 * AA * 80.0f64).sqrt(), 0.0),
            (1000.0, 50.0, VM),
            (1000.0, VM, 30.0),
            (100.0, 0.0, 40.0),
            (2000.0, 0.0, 0.0),
        ];
        for (l, vs, ve) in cases {
            let p = Profile::new(l, vs, ve, VM, AM).unwrap();
            let t = segment_time(l, vs, ve, VM, AA);
            assert!((t - p.duration()).abs() <= 1e-9 * p.duration(), "case {}: {t} vs {}", p.case, p.duration());
        }
    }

    #[test]
    fn time_at_inverts_position() {
        let p = Profile::new(100.0, 0.0, 40.0, VM, AM).unwrap();
        for s in [0.0, 1e-3, 10.0, 55.5, 99.99, 100.0] {
            let t = p.time_at(s);
            assert!((p.state(t)[0] - s).abs() < 1e-9, "{s}");
        }
    }
}
