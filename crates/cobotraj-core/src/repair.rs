//! Stage 6's repair (beyond the paper): fit, certify, and where a limit breaks lower the timing's
//! caps there and fit again; what is left after the last refit is removed by one global time
//! scale, which always ends. A fit that no limit binds is compressed by it until one does.
//!
//! ```text
//!  ┌► timing (stage 4) ─► quintic fit (stage 5) ─► certify ─┐   at most max_repair_rounds refits
//!  └──────── lower caps and accelerations at the spans ◄────┘   of spans over REPAIR_THRESHOLD
//!  ─► global time scale s for the rest, or to bind ─► certificate scaled with it (or certified again)
//! ```
//! The local repair works per violating span k, on the v² caps of its two end points and on its
//! average acceleration (rules from the timing prototype, `docs/research/timing-prototype/`),
//! with `mu` = [`REPAIR_SHARE`]:
//! - tool acceleration mostly normal (tangential part `a_t < 0.6 mu a_m`): v² times
//!   `sqrt((mu a_m)² - a_t²) / a_N` (the normal part scales with v²); otherwise v² and the
//!   segment's acceleration both times `mu a_m / |a|`;
//! - joint acceleration: both times `mu / ratio`; speeds: v² times `(mu / ratio)²`;
//!   jerk: both times `(mu / ratio)^(2/3)` (jerk scales with v³ along a fixed path).
//!
//! A span repaired in the last round and still over came down by only a share `gamma` of what
//! the rule predicted (a corner's peak depends on its neighbours' speeds too): its factors are
//! the rule's raised to `1 / gamma` (`gamma >= REPAIR_MIN_GAIN`), a secant step on the span's
//! own response.
//!
//! Violations only a little over (their own scale `ratio^(1/order)` ≤ [`REPAIR_THRESHOLD`]) are
//! left to the global scale, which divides velocities by s, accelerations by s², jerks by s³.

use crate::bspline::{fit_quintic_at_rest, QuinticSpline};
use crate::certify::{certify, Certificate, CertifyOptions, LimitKind, Limits, Peak};
use crate::checks::check_duration;
use crate::error::{PlanError, Result};
use crate::kinematics::Robot;
use crate::lookahead::CartesianLimits;
use crate::timing::{Geometry, Timing, TimingState};
use crate::tolerances::{REPAIR_MIN_GAIN, REPAIR_SHARE, REPAIR_THRESHOLD, RESCALE_WITHOUT_RESAMPLING, SCALE_HEADROOM};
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
    let mut state = geom.initial_state();
    let mut rounds = Vec::new();
    // Sampled a little denser than asked, so that a final time scale up to
    // RESCALE_WITHOUT_RESAMPLING keeps the requested spacing and its certificate follows from
    // this one by `Certificate::time_scaled`, without a second certification.
    let defaults = CertifyOptions::default();
    let dense = CertifyOptions { max_sample_dt: defaults.max_sample_dt / RESCALE_WITHOUT_RESAMPLING, ..defaults };
    // The fit whose duration after the global time scale it still needs is the shortest; with
    // `must_place` (no re-plan will follow), of those the scale can finish (no range or
    // deviation violation) if there are any.
    let mut best: Option<((bool, f64), QuinticSpline, Certificate, Timing)> = None;
    // The worst ratio of every span the last round repaired (0: not repaired).
    let mut repaired = vec![0.0f64; geom.n - 1];
    loop {
        let timing = geom.timing(cart, &limits.joint, &state)?;
        check_duration(timing.times[timing.times.len() - 1])?;
        let spline = fit_quintic_at_rest(&timing.times, q, p)?;
        let cert = certify(&spline, 1.0, robot, limits, &dense)?;
        let worst = cert.max_ratio.iter().copied().fold(0.0, f64::max);
        rounds.push(RepairRound { duration: spline.t_end(), worst_ratio: worst, violations: cert.violations.len() });
        let verdict = check(&cert)?;
        let finally = (must_place && !placed_ok(&cert), spline.t_end() * needed_scale(&cert));
        // The path deviation is the planner's (shorter pieces), not the timing's.
        let to_repair: Vec<_> =
            cert.violations.iter().filter(|pk| pk.kind.time_order() > 0 && own_scale(pk) > REPAIR_THRESHOLD).collect();
        let next = (verdict == Check::Repair && !to_repair.is_empty() && rounds.len() <= max_rounds)
            .then(|| repair(&state, &timing.speeds, &to_repair, limits.tool_a_max, &mut repaired));
        // A refit can come out slower than scaling an earlier fit (a lowered cap makes a dip the
        // next fit overshoots): keep the shortest.
        if best.as_ref().is_none_or(|b| finally < b.0) {
            best = Some((finally, spline, cert, timing));
        }
        match next {
            Some(s) => state = s,
            None => {
                let (_, spline, cert, timing) = best.expect("the first fit is a candidate");
                return Ok(Fitted { spline, cert, timing, rounds });
            }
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
/// the scaled spline, its certificate and the scale. Up to
/// [`RESCALE_WITHOUT_RESAMPLING`] the certificate is scaled with the spline; beyond it the tool
/// samples would end too far apart, so the scaled spline is certified again and, rarely,
/// stretched once more.
pub fn global_time_scale(fitted: &Fitted, robot: &Robot, limits: &Limits) -> Result<(QuinticSpline, Certificate, f64)> {
    let p = robot.dof();
    let scaled = |s: f64| {
        let knots: Vec<f64> = fitted.spline.knots().iter().map(|t| t * s).collect();
        QuinticSpline::from_parts(knots, fitted.spline.control_points().to_vec(), p)
    };
    let needed = needed_scale(&fitted.cert);
    if timed_ok(&fitted.cert) && needed > 0.0 && needed < 1.0 {
        // Nothing over: the timing's shares and the fit left every limit below its bound, so
        // compress until the binding one binds. Samples only come closer together and every
        // ratio scales by `s^order`, so the scaled certificate is exact and none can pass 1.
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
        cert = if scale <= RESCALE_WITHOUT_RESAMPLING {
            fitted.cert.time_scaled(scale)
        } else {
            certify(&spline, 1.0, robot, limits, &CertifyOptions::default())?
        };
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

/// One round of the local repair (module docs): new caps and acceleration factors, for the tool
/// acceleration limit `a_max` (mm/s²).
fn repair(st: &TimingState, speeds: &[f64], peaks: &[&Peak], a_max: f64, repaired: &mut [f64]) -> TimingState {
    let n = speeds.len();
    let mu = REPAIR_SHARE;
    let mut fv = vec![1.0f64; n - 1];
    let mut fa = vec![1.0f64; n - 1];
    let mut worst = vec![0.0f64; n - 1];
    for pk in peaks {
        let k = pk.span.min(n - 2);
        worst[k] = worst[k].max(pk.ratio);
        match pk.kind {
            LimitKind::ToolAcceleration => {
                let lim = mu * a_max;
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
            LimitKind::JointRange | LimitKind::PathDeviation => {}
        }
    }
    // A span repaired last round and still over came down by the share `gamma` of what the
    // rule predicted (from its ratio then to `mu`): the rule's factors raised to `1 / gamma`.
    for k in 0..n - 1 {
        let (before, now) = (repaired[k], worst[k]);
        if before > now && now > 0.0 && before > mu {
            let gamma = ((before / now).ln() / (before / mu).ln()).clamp(REPAIR_MIN_GAIN, 1.0);
            fv[k] = fv[k].powf(1.0 / gamma);
            fa[k] = fa[k].powf(1.0 / gamma);
        }
    }
    repaired.copy_from_slice(&worst);
    let mut cap2 = st.cap2.clone();
    // The end points are at rest by the boundary conditions, not by a cap: leave them.
    for i in 1..n - 1 {
        let f = fv[i - 1].min(fv[i]);
        if f < 1.0 {
            cap2[i] = cap2[i].min(speeds[i] * speeds[i] * f);
        }
    }
    let accel_factor = st.accel_factor.iter().zip(&fa).map(|(a, b)| a.min(*b)).collect();
    TimingState { cap2, accel_factor }
}
