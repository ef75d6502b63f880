//! Stage 6's repair (beyond the paper): fit, certify, and where a limit breaks stretch the time
//! locally there and fit again; what is left after the last refit is removed by one global time
//! scale, which always ends. A fit that no limit binds is compressed by it until one does.
//!
//! ```text
//!  ┌► timing (stage 4) ─► quintic fit (stage 5) ─► certify ─┐   at most max_repair_rounds refits
//!  └──────── stretch the time around the violating spans ◄──┘   for violations over REPAIR_THRESHOLD
//!  ─► global time scale s for the rest, or to bind ─► certificate scaled with it (or certified again)
//! ```
//! The local time stretch works on the segments' durations, after the timing: a violation of
//! order `r` (1 for speeds, 2 for accelerations, 3 for jerks) at ratio `x` on span k multiplies
//! the duration of segment k by `sigma = (x / REPAIR_SHARE)^(1/r)` (a speed ratio `x` stretches
//! by `x`, an acceleration by `sqrt(x)`, a jerk by `cbrt(x)`) and its neighbours' by
//! `1 + (sigma - 1) w`, `w` a raised cosine that falls to 0 over [`STRETCH_SPANS`] segments on
//! each side (with the jerk-limited profile over at least its filter width `tau` of time, which
//! its speed changes take), so that the speed changes smoothly into and out of the stretch. Several
//! violations take the larger factor per segment; a span still over in the next round is
//! stretched again on top (the factors multiply).
//!
//! Violations only a little over (their own scale `ratio^(1/order)` ≤ [`REPAIR_THRESHOLD`]) are
//! left to the global scale, which divides velocities by s, accelerations by s², jerks by s³.

use crate::bspline::{fit_quintic_at_rest, QuinticSpline};
use crate::certify::{certify, Certificate, LimitKind, Limits, Peak};
use crate::checks::check_duration;
use crate::error::{PlanError, Result};
use crate::kinematics::Robot;
use crate::lookahead::CartesianLimits;
use crate::timing::{Geometry, Timing};
use crate::tolerances::{REPAIR_SHARE, REPAIR_THRESHOLD, SCALE_HEADROOM, STRETCH_SPANS};
use crate::trajectory::RepairRound;

/// The best fit of the local repair (the shortest after the global time scale it still needs):
/// the spline, its certificate, the timing it was fitted to, and every round.
pub struct Fitted {
    pub spline: QuinticSpline,
    pub cert: Certificate,
    pub timing: Timing,
    pub rounds: Vec<RepairRound>,
}

/// What the caller's check says of a fit: repair it, or take it as it is (the caller will not
/// keep it: repairing would be wasted).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Check {
    Repair,
    Stop,
}

/// Time, fit and certify the joint path `q` (row-major `n × p`) over the geometry `geom`,
/// repairing locally up to `max_rounds` times; the fit that is shortest after the global time
/// scale it still needs is returned (usually the last; with `must_place`, preferably one
/// without a range or deviation violation, which no time scale removes). `check` sees every fit's certificate
/// first: it may end the plan (a joint range broken between two points is not repaired by
/// slowing down) or stop the repair ([`Check::Stop`]).
#[allow(clippy::too_many_arguments)]
pub fn fit_with_local_repair(
    geom: &Geometry,
    q: &[f64],
    robot: &Robot,
    cart: &CartesianLimits,
    limits: &Limits,
    max_rounds: usize,
    must_place: bool,
    check: impl Fn(&Certificate) -> Result<Check>,
) -> Result<Fitted> {
    let p = robot.dof();
    let timed = geom.timing(cart)?;
    // The factor on every segment's duration (the local time stretch).
    let mut stretch = vec![1.0f64; geom.n - 1];
    let mut rounds = Vec::new();
    // The fit whose duration after the global time scale it still needs is the shortest; with
    // `must_place` (no re-plan will follow), of those the scale can finish (no range or
    // deviation violation) if there are any.
    let mut best: Option<((bool, f64), QuinticSpline, Certificate, Timing)> = None;
    loop {
        let timing = stretched(&timed, &stretch);
        check_duration(timing.times[timing.times.len() - 1])?;
        let spline = fit_quintic_at_rest(&timing.times, q, p)?;
        let cert = certify(&spline, 1.0, robot, limits)?;
        let worst = cert.max_ratio.iter().copied().fold(0.0, f64::max);
        rounds.push(RepairRound { duration: spline.t_end(), worst_ratio: worst, violations: cert.violations.len() });
        let verdict = check(&cert)?;
        let finally = (must_place && !placed_ok(&cert), spline.t_end() * needed_scale(&cert));
        // The path deviation is the planner's (shorter pieces), not the timing's.
        let to_repair: Vec<_> =
            cert.violations.iter().filter(|pk| pk.kind.time_order() > 0 && own_scale(pk) > REPAIR_THRESHOLD).collect();
        // A refit can come out slower than scaling an earlier fit (a stretch changes the speed
        // at its ends, which the next fit can overshoot): keep the shortest, and stop stretching
        // once a refit is no better than the best so far (stretching on top of it diverges).
        let improved = best.as_ref().is_none_or(|b| finally < b.0);
        let again = improved && verdict == Check::Repair && !to_repair.is_empty() && rounds.len() <= max_rounds;
        if again {
            stretch_around(&mut stretch, &timing.times, timing.tau, &to_repair);
        }
        if improved {
            best = Some((finally, spline, cert, timing));
        }
        if !again {
            let (_, spline, cert, timing) = best.expect("the first fit is a candidate");
            return Ok(Fitted { spline, cert, timing, rounds });
        }
    }
}

/// The global time scale that would bring this one violation to its limit (`ratio^(1/order)`).
fn own_scale(pk: &Peak) -> f64 {
    pk.ratio.powf(1.0 / pk.kind.time_order() as f64)
}

/// The global time scale `s` that puts the worst timed ratio of a certificate exactly at 1
/// (velocity ratios divide by `s`, accelerations by `s²`, jerks by `s³`; the range and the
/// deviation do not change): above 1 a stretch, below 1 a compression.
fn needed_scale(cert: &Certificate) -> f64 {
    LimitKind::ALL.iter().fold(0.0f64, |s, k| match k.time_order() {
        0 => s,
        r => s.max(cert.max_ratio[*k as usize].powf(1.0 / r as f64)),
    })
}

/// The global time scale for what the local repair left (velocity ~ 1/s, acceleration ~ 1/s²,
/// jerk ~ 1/s³), or, when nothing is over, the compression that makes the binding limit bind:
/// the scaled spline, its certificate and the scale. The certificate is scaled with the spline
/// ([`Certificate::time_scaled`], exact), a step at a time while rounding leaves a ratio a hair
/// above 1.
pub fn global_time_scale(fitted: &Fitted, robot: &Robot) -> Result<(QuinticSpline, Certificate, f64)> {
    let p = robot.dof();
    let scaled = |s: f64| {
        let knots: Vec<f64> = fitted.spline.knots().iter().map(|t| t * s).collect();
        QuinticSpline::from_parts(knots, fitted.spline.control_points().to_vec(), p)
    };
    let needed = needed_scale(&fitted.cert);
    if timed_ok(&fitted.cert) && needed > 0.0 && needed < 1.0 {
        // Nothing over: the timing's shares and the fit left every limit below its bound, so
        // compress until the binding one binds. Every ratio scales by `s^order`, so the scaled
        // certificate is exact and none can pass 1.
        let scale = needed * (1.0 + SCALE_HEADROOM);
        return Ok((scaled(scale)?, fitted.cert.time_scaled(scale), scale));
    }
    let mut scale = 1.0f64;
    let (mut spline, mut cert) = (fitted.spline.clone(), fitted.cert.clone());
    for _ in 0..4 {
        let needed = needed_scale(&cert);
        if timed_ok(&cert) && needed <= 1.0 {
            break;
        }
        let step = needed * (1.0 + SCALE_HEADROOM);
        scale *= step;
        spline = scaled(scale)?;
        cert = fitted.cert.time_scaled(scale);
    }
    if !timed_ok(&cert) {
        return Err(PlanError::internal(format!(
            "the trajectory failed certification after the global time scale {scale}: {:?}",
            cert.worst
        )));
    }
    Ok((spline, cert, scale))
}

/// No violation of a limit that time scaling changes (the joint range and the path deviation
/// are where the tool goes, not how fast).
fn timed_ok(cert: &Certificate) -> bool {
    cert.violations.iter().all(|pk| pk.kind.time_order() == 0)
}

/// No violation of a limit that time scaling does not change: the joint range, the path
/// deviation.
fn placed_ok(cert: &Certificate) -> bool {
    cert.violations.iter().all(|pk| pk.kind.time_order() > 0)
}

/// The timing with every segment's duration multiplied by its stretch factor.
fn stretched(timing: &Timing, stretch: &[f64]) -> Timing {
    let mut times = Vec::with_capacity(timing.times.len());
    times.push(0.0);
    for (k, w) in timing.times.windows(2).enumerate() {
        times.push(times[k] + (w[1] - w[0]) * stretch[k]);
    }
    Timing { times, speeds: timing.speeds.clone(), joint_bound_segments: timing.joint_bound_segments, tau: timing.tau }
}

/// One round of the local repair (module docs): the stretch factors times this round's, each
/// violation's `sigma` on its span, tapered by a raised cosine over `STRETCH_SPANS` segments on
/// each side; with the jerk-limited profile over at least the filter's width `tau` (s) of time
/// on each side (0: the paper profile), since its speed changes take that long.
fn stretch_around(stretch: &mut [f64], times: &[f64], tau: f64, peaks: &[&Peak]) {
    let m = stretch.len();
    let mut round = vec![1.0f64; m];
    let mid = |j: usize| 0.5 * (times[j] + times[j + 1]);
    for pk in peaks {
        let sigma = own_scale(pk) / REPAIR_SHARE.powf(1.0 / pk.kind.time_order() as f64);
        let k = pk.span.min(m - 1);
        // The taper's half-width: in segments, or in time for the jerk-limited profile.
        let (lo, hi, h) = if tau > 0.0 {
            let h = ((STRETCH_SPANS + 1) as f64 * (times[k + 1] - times[k])).max(tau);
            let (mut lo, mut hi) = (k, k);
            while lo > 0 && mid(k) - mid(lo - 1) < h {
                lo -= 1;
            }
            while hi + 1 < m && mid(hi + 1) - mid(k) < h {
                hi += 1;
            }
            (lo, hi, h)
        } else {
            (k.saturating_sub(STRETCH_SPANS), (k + STRETCH_SPANS).min(m - 1), 0.0)
        };
        for j in lo..=hi {
            let d = match h > 0.0 {
                true => (mid(j) - mid(k)).abs() / h,
                false => j.abs_diff(k) as f64 / (STRETCH_SPANS + 1) as f64,
            };
            let w = 0.5 * (1.0 + (std::f64::consts::PI * d).cos());
            round[j] = round[j].max(1.0 + (sigma - 1.0) * w);
        }
    }
    for (s, r) in stretch.iter_mut().zip(round) {
        *s *= r;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn peak(kind: LimitKind, span: usize, ratio: f64) -> Peak {
        Peak { kind, joint: None, span, time: 0.0, ratio }
    }

    #[test]
    fn the_stretch_is_sized_by_the_order_and_tapers_to_one() {
        let times: Vec<f64> = (0..=20).map(|i| i as f64 * 0.1).collect();
        let mut s = vec![1.0; 20];
        stretch_around(&mut s, &times, 0.0, &[&peak(LimitKind::ToolAcceleration, 10, 1.21)]);
        let sigma = (1.21f64 / REPAIR_SHARE).sqrt();
        assert!((s[10] - sigma).abs() < 1e-15, "{}", s[10]);
        for d in 1..=STRETCH_SPANS {
            assert!(s[10 - d] == s[10 + d] && 1.0 < s[10 + d] && s[10 + d] < s[10 + d - 1], "{s:?}");
        }
        assert!(s[10 - STRETCH_SPANS - 1] == 1.0 && s[10 + STRETCH_SPANS + 1] == 1.0);
        // A second round multiplies; a jerk stretches by the cube root.
        stretch_around(&mut s, &times, 0.0, &[&peak(LimitKind::ToolJerk, 10, 1.1)]);
        assert!((s[10] - sigma * (1.1f64 / REPAIR_SHARE).cbrt()).abs() < 1e-14);
        // With the jerk-limited filter's width (0.8 s) the taper spans that much time.
        let mut w = vec![1.0; 20];
        stretch_around(&mut w, &times, 0.8, &[&peak(LimitKind::JointVelocity, 10, 1.05)]);
        assert!((w[10] - 1.05 / REPAIR_SHARE).abs() < 1e-15);
        assert!(w[3] > 1.0 && w[17] > 1.0 && w[2] == 1.0 && w[18] == 1.0, "{w:?}");
    }

    #[test]
    fn the_stretch_changes_only_durations() {
        let t = Timing { times: vec![0.0, 1.0, 3.0, 6.0], speeds: vec![0.0, 2.0, 1.0, 0.0], joint_bound_segments: 1, tau: 0.0 };
        let s = stretched(&t, &[1.0, 1.5, 2.0]);
        assert_eq!(s.times, vec![0.0, 1.0, 4.0, 10.0]);
        assert_eq!((s.speeds, s.joint_bound_segments), (t.speeds, 1));
    }
}
