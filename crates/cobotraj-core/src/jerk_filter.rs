//! Stage 4 for `profile = jerk_limited`: the seven-phase S-curve as a moving-average (FIR)
//! filter of the acceleration-limited time law.
//!
//! ```text
//!  v(u) of the passes, constant     box of width tau        v_f(t) = (1/tau) ∫ v over [t - tau/2, t + tau/2]
//!  acceleration ±A per phase   ──►  (moving average)  ──►   |a_f| <= A, |jerk_f| <= 2 A / tau = j_max
//!  (trapezoids: up, cruise, down)                           start and end at rest with zero acceleration
//! ```
//! A trapezoidal speed profile filtered by a box of width `tau` is exactly the double-S
//! (seven-phase) profile whose jerk phases last `tau`: the filtered acceleration is the change
//! of `v` across the window over `tau`, so it never exceeds the largest acceleration, and it
//! changes by at most `2 A` (from `+A` to `-A`) while the window slides by `tau`. With
//! `tau = 2 A / j_max` the tangential jerk is at most `j_max` everywhere, also at a switch from
//! speeding up to slowing down. The filter keeps the distance and adds `tau` to the duration.
//!
//! Two things the timing does before the filter, because the filtered speed at a point is the
//! average of the unfiltered one around it:
//! - every point's cap on v² is spread over the points within `sqrt(cap) tau` of it
//!   ([`dilate_caps`]), so that the average never exceeds the cap at the point;
//! - where the tool stops inside the path (a reversal), the unfiltered law dwells there for
//!   `tau`, so that the filtered tool comes to rest exactly on the point.
//!
//! The timing takes `tau = 2 A / (JERK_SHARE j_max)`: the quintic through the filtered law
//! overshoots its acceleration and jerk by a few per cent at the law's kinks.
//!
//! The times of the points are the roots of `s_f(t) = s_i` (Newton on the window integral,
//! kept inside the bracket `t_i ± tau/2` where the root must lie).

use crate::error::{PlanError, Result};
use crate::profile::segment_time;

/// One phase of the unfiltered law: from time `u0`, position `s0 + v0 (u - u0) + a (u - u0)² / 2`.
#[derive(Debug, Clone, Copy)]
struct Piece {
    u0: f64,
    s0: f64,
    v0: f64,
    a: f64,
}

/// Spread every cap on v² (mm²/s²) over the points within `sqrt(cap) tau` (mm) of it, along
/// the arc lengths `s` of the points: `cap'_j = min { cap_i : |s_i - s_j| <= sqrt(cap_i) tau }`.
pub fn dilate_caps(cap2: &[f64], s: &[f64], tau: f64) -> Vec<f64> {
    let n = cap2.len();
    let mut out = cap2.to_vec();
    for i in 0..n {
        let c = cap2[i];
        let reach = c.max(0.0).sqrt() * tau;
        let mut j = i;
        while j > 0 && s[i] - s[j - 1] <= reach {
            j -= 1;
            out[j] = out[j].min(c);
        }
        let mut j = i;
        while j + 1 < n && s[j + 1] - s[i] <= reach {
            j += 1;
            out[j] = out[j].min(c);
        }
    }
    out
}

/// The middle speed `v_m` (mm/s) of the three-phase profile `v0 -> v_m` (at acceleration `a`),
/// cruise at `v_m`, `v_m -> v1` that covers `l` mm in `dt` s, or `None` if none does at `a`
/// (its length grows with `v_m`: Newton's method on the piecewise quadratic length, kept
/// inside the bracket of the speeds whose ramps fit in `dt`, bisection where a step leaves it).
fn middle_speed(l: f64, dt: f64, v0: f64, v1: f64, a: f64) -> Option<f64> {
    // The length and its derivative in v_m.
    let length = |vm: f64| {
        let (t1, t3) = ((vm - v0).abs() / a, (vm - v1).abs() / a);
        let (d1, d3) = ((vm - v0).signum() / a, (vm - v1).signum() / a);
        let (t2, d2) = if dt - t1 - t3 > 0.0 { (dt - t1 - t3, -d1 - d3) } else { (0.0, 0.0) };
        let len = 0.5 * (v0 + vm) * t1 + vm * t2 + 0.5 * (vm + v1) * t3;
        let slope = 0.5 * t1 + 0.5 * (v0 + vm) * d1 + t2 + vm * d2 + 0.5 * t3 + 0.5 * (vm + v1) * d3;
        (len, slope)
    };
    let mut lo = (0.5 * (v0 + v1 - a * dt)).max(0.0);
    let mut hi = 0.5 * (v0 + v1 + a * dt);
    if length(lo).0 > l * (1.0 + 1e-12) || length(hi).0 < l * (1.0 - 1e-12) {
        return None;
    }
    let mut vm = 0.5 * (lo + hi);
    for _ in 0..100 {
        let (len, slope) = length(vm);
        if len == l {
            break;
        }
        if len < l {
            lo = vm;
        } else {
            hi = vm;
        }
        let newton = vm - (len - l) / slope;
        // Also catches a zero slope (the step is then inf or NaN, and the comparison false).
        let next = if newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
        let done = (next - vm).abs() <= 1e-15 * (1.0 + vm) || hi - lo <= 1e-15 * (1.0 + vm);
        vm = next;
        if done {
            break;
        }
    }
    Some(vm)
}

/// The unfiltered law of one segment (from `v0` to `v1` mm/s) appended to `out`, starting at
/// time `u0` and position `s0`: the end speeds held for `seg.hold`, the ramps between them in
/// the timing's duration less the holds' (or longer, if the holds leave too little room); the
/// time it ends at.
fn push_segment(out: &mut Vec<Piece>, u0: f64, s0: f64, seg: &Segment, v0: f64, v1: f64) -> f64 {
    let Phases { h0, t0, t1, l, dt } = phases(seg, v0, v1);
    let (mut u, mut s) = (u0, s0);
    if t0 > 0.0 {
        out.push(Piece { u0: u, s0: s, v0, a: 0.0 });
        u += t0;
        s += h0;
    }
    push_ramps(out, u, s, l, dt, v0, v1, seg.accel);
    u += dt;
    s += l;
    if t1 > 0.0 {
        out.push(Piece { u0: u, s0: s, v0: v1, a: 0.0 });
        u += t1;
    }
    u
}

/// One segment's unfiltered law: the first hold (mm) and the holds' times (s), the ramps'
/// length (mm) and time (s).
struct Phases {
    h0: f64,
    t0: f64,
    t1: f64,
    l: f64,
    dt: f64,
}

/// The phases of `seg` from `v0` to `v1` (mm/s): the end speeds held for `hold` mm next to
/// each end (at most a third of the segment each), the ramps between them in the timing's
/// duration less the holds' (or longer, if the holds leave too little room).
fn phases(seg: &Segment, v0: f64, v1: f64) -> Phases {
    let (h0, h1) = (seg.hold[0].min(seg.length / 3.0), seg.hold[1].min(seg.length / 3.0));
    let (t0, t1) = (if h0 > 0.0 { h0 / v0 } else { 0.0 }, if h1 > 0.0 { h1 / v1 } else { 0.0 });
    let l = seg.length - h0 - h1;
    let dt = (seg.dt - t0 - t1).max(segment_time(l, v0, v1, seg.v_cap.max(v0).max(v1), seg.accel));
    Phases { h0, t0, t1, l, dt }
}

/// What [`filtered_times`] needs of one segment: its length (mm), the timing's duration (s),
/// ramp acceleration (mm/s²) and speed cap (mm/s), and how far (mm) the unfiltered law holds
/// each end's speed.
#[derive(Debug, Clone, Copy)]
pub struct Segment {
    pub length: f64,
    pub dt: f64,
    pub accel: f64,
    pub v_cap: f64,
    pub hold: [f64; 2],
}

/// Three phases: `v0 -> v_m`, cruise, `v_m -> v1`, `l` mm in `dt` s at ramps of `a`.
#[allow(clippy::too_many_arguments)]
fn push_ramps(out: &mut Vec<Piece>, u0: f64, s0: f64, l: f64, dt: f64, v0: f64, v1: f64, a: f64) {
    match middle_speed(l, dt, v0, v1, a) {
        Some(vm) => {
            let (t1, t3) = ((vm - v0).abs() / a, (vm - v1).abs() / a);
            let t2 = (dt - t1 - t3).max(0.0);
            let (mut u, mut s) = (u0, s0);
            for (t, v, acc) in [(t1, v0, (vm - v0).signum() * a), (t2, vm, 0.0), (t3, vm, (v1 - vm).signum() * a)] {
                if t > 0.0 {
                    out.push(Piece { u0: u, s0: s, v0: v, a: acc });
                    s += v * t + 0.5 * acc * t * t;
                    u += t;
                }
            }
        }
        // End speeds the segment's time cannot join at `a` (a segment a joint slowed down
        // beyond what its Cartesian end speeds allow): one constant acceleration from v0 that
        // covers l in dt; the filter spreads the jump in speed at its end over tau.
        None => out.push(Piece { u0, s0, v0, a: 2.0 * (l - v0 * dt) / (dt * dt) }),
    }
}

/// `∫ (s(u) - target) du` over `[x0, x1]` inside piece `p`, in positions relative to `target`
/// so that long paths do not cancel.
#[inline]
fn piece_integral(p: &Piece, x0: f64, x1: f64, target: f64) -> f64 {
    let (a, b) = (x0 - p.u0, x1 - p.u0);
    (p.s0 - target) * (b - a) + p.v0 * 0.5 * (b * b - a * a) + p.a * (b * b * b - a * a * a) / 6.0
}

/// Newton's step on the window integral below which a point's filtered time is taken (relative
/// to `1 + t`, s): the step converges quadratically, so the time is then far closer than this.
const NEWTON_TOL_S: f64 = 1e-12;

/// When [`filtered_times`] of the same law ends (s): the unfiltered law with its dwells, plus
/// `tau`; without the filter's root finding.
pub fn filtered_end(segments: &[Segment], v: &[f64], tau: f64) -> f64 {
    let mut u = 0.0;
    for (i, seg) in segments.iter().enumerate() {
        if i > 0 && v[i] == 0.0 {
            u += tau;
        }
        let ph = phases(seg, v[i], v[i + 1]);
        u += ph.t0 + ph.dt + ph.t1;
    }
    u + tau
}

/// The filtered times (s, from 0) of the points of a path with `segments` and speeds `v` at the
/// points (mm/s; 0 at both ends), for the box width `tau` (s). Interior points with `v = 0`
/// get a dwell of `tau`. The last time is the unfiltered law's end plus `tau`.
pub fn filtered_times(segments: &[Segment], v: &[f64], tau: f64) -> Result<Vec<f64>> {
    let m = segments.len();
    let mut pieces = Vec::with_capacity(3 * m + 2);
    // Point i's unfiltered time and position.
    let mut t_point = Vec::with_capacity(m + 1);
    let mut s_point = Vec::with_capacity(m + 1);
    let (mut u, mut s) = (0.0f64, 0.0f64);
    for i in 0..m {
        if i > 0 && v[i] == 0.0 {
            // A stop inside the path: dwell for tau, the point at the dwell's middle.
            pieces.push(Piece { u0: u, s0: s, v0: 0.0, a: 0.0 });
            t_point.push(u + 0.5 * tau);
            u += tau;
        } else {
            t_point.push(u);
        }
        s_point.push(s);
        u = push_segment(&mut pieces, u, s, &segments[i], v[i], v[i + 1]);
        s += segments[i].length;
    }
    t_point.push(u);
    s_point.push(s);
    let (u_end, s_end) = (u, s);
    // Rest before the start and after the end.
    let piece_end = |k: usize| if k + 1 < pieces.len() { pieces[k + 1].u0 } else { u_end };
    let half = 0.5 * tau;
    // g(t) = ∫_{t - tau/2}^{t + tau/2} (s(u) - target) du, and its derivative (s(t+) - s(t-)).
    let window = |t: f64, target: f64, k0: &mut usize| -> (f64, f64) {
        let (lo, hi) = (t - half, t + half);
        let mut g = 0.0;
        if lo < 0.0 {
            g += (0.0 - target) * (hi.min(0.0) - lo);
        }
        if hi > u_end {
            g += (s_end - target) * (hi - lo.max(u_end));
        }
        // First piece that overlaps: move the hint back or forth.
        while *k0 > 0 && pieces[*k0].u0 > lo {
            *k0 -= 1;
        }
        while *k0 + 1 < pieces.len() && piece_end(*k0) <= lo {
            *k0 += 1;
        }
        let mut k = *k0;
        while k < pieces.len() && pieces[k].u0 < hi {
            let (x0, x1) = (lo.max(pieces[k].u0), hi.min(piece_end(k)));
            if x1 > x0 {
                g += piece_integral(&pieces[k], x0, x1, target);
            }
            k += 1;
        }
        // The position at `x` in the last piece that starts at or before it, searched from
        // piece `from` on (the window's first and last pieces are at hand).
        let pos = |x: f64, from: usize| -> f64 {
            if x <= 0.0 {
                return 0.0;
            }
            if x >= u_end {
                return s_end;
            }
            let mut k = from;
            while k + 1 < pieces.len() && pieces[k + 1].u0 <= x {
                k += 1;
            }
            let p = &pieces[k];
            let d = x - p.u0;
            p.s0 + p.v0 * d + 0.5 * p.a * d * d
        };
        (g, pos(hi, k.saturating_sub(1)) - pos(lo, *k0))
    };
    // The ends exactly, at rest (the filter's window would only find them within its
    // rounding, in some 60 steps each); the inner points by Newton on the window integral.
    let mut times = Vec::with_capacity(m + 1);
    times.push(0.0);
    let mut hint = 0usize;
    for i in 1..m {
        let target = s_point[i];
        // The root lies in [t_i - tau/2, t_i + tau/2]: the window is then wholly before or
        // after the point's unfiltered time.
        let (mut a, mut b) = (t_point[i] - half, t_point[i] + half);
        let mut t = t_point[i];
        for _ in 0..60 {
            let (g, dg) = window(t, target, &mut hint);
            if g == 0.0 {
                break;
            }
            if g < 0.0 {
                a = t;
            } else {
                b = t;
            }
            let newton = if dg > 0.0 { t - g / dg } else { f64::NAN };
            let tol = NEWTON_TOL_S * (1.0 + t.abs());
            // Converged before the bracket is asked: at the root the rounding of `g` can put
            // the step a hair outside it, and bisecting from there cost some 30 steps.
            if (newton - t).abs() <= tol {
                t = newton;
                break;
            }
            let next = if newton > a && newton < b { newton } else { 0.5 * (a + b) };
            if b - a <= tol {
                t = next;
                break;
            }
            t = next;
        }
        times.push(t + half);
    }
    times.push(u_end + tau);
    for i in 1..=m {
        if !(times[i] > times[i - 1] && times[i].is_finite()) {
            return Err(PlanError::internal(format!(
                "jerk filter: point {i} at {} s is not after point {} at {} s",
                times[i],
                i - 1,
                times[i - 1]
            )));
        }
    }
    Ok(times)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 233 mm line in 2 mm pieces, rest to rest at A = 100 mm/s² (no speed cap reached): the
    /// filtered law through the point times matches the double-S profile: duration the
    /// bang-bang time plus tau, and a quintic fit of it stays within the acceleration and the
    /// jerk limit to a few per cent.
    #[test]
    fn a_line_becomes_a_double_s() {
        let (total, a, j) = (233.0, 100.0, 2000.0);
        let m = 233 / 2 + 1;
        let lengths: Vec<f64> = (0..m).map(|i| if i + 1 < m { 2.0 } else { total - 2.0 * (m - 1) as f64 }).collect();
        let mut s = vec![0.0];
        for l in &lengths {
            s.push(s[s.len() - 1] + l);
        }
        let v: Vec<f64> = s.iter().map(|&x| (2.0 * a * x.min(total - x)).max(0.0).sqrt()).collect();
        let dt: Vec<f64> = (0..m).map(|i| 2.0 * lengths[i] / (v[i] + v[i + 1])).collect();
        let tau = 2.0 * a / j;
        let segs: Vec<Segment> = (0..m).map(|i| Segment { length: lengths[i], dt: dt[i], accel: a, v_cap: 1e3, hold: [0.0; 2] }).collect();
        let times = filtered_times(&segs, &v, tau).unwrap();
        let bang = 2.0 * (total / a).sqrt();
        // The peak lies inside a segment, where 2 l / (v_i + v_i+1) is not exact: 1e-5 s.
        assert!((times[m] - (bang + tau)).abs() < 1e-4, "{} vs {}", times[m], bang + tau);
        let spline = crate::bspline::fit_quintic_at_rest(&times, &s, 1).unwrap();
        let (mut acc, mut jerk) = (0.0f64, 0.0f64);
        let k = 20_000;
        let ts: Vec<f64> = (0..=k).map(|i| times[m] * i as f64 / k as f64).collect();
        let mut d = vec![0.0; 4 * ts.len()];
        spline.eval_many_derivs(&ts, 3, &mut d).unwrap();
        for i in 0..ts.len() {
            acc = acc.max(d[2 * ts.len() + i].abs());
            jerk = jerk.max(d[3 * ts.len() + i].abs());
        }
        eprintln!("line: duration {:.4} s, peak acceleration {acc:.2}, jerk {jerk:.1}", times[m]);
        // The quintic overshoots the filtered law's kinks by ~4 % (JERK_ACCEL_SHARE leaves room).
        assert!(acc <= 1.05 * a && acc >= 0.99 * a, "acceleration {acc}");
        assert!(jerk <= 1.05 * j, "jerk {jerk}");
    }

    #[test]
    fn caps_spread_over_the_window() {
        let s = [0.0, 1.0, 2.0, 3.0, 10.0];
        let caps = [1e4, 1e4, 4.0, 1e4, 1e4]; // 2 mm/s at s = 2: over 2 * 0.5 = 1 mm
        let out = dilate_caps(&caps, &s, 0.5);
        assert_eq!(out, vec![1e4, 4.0, 4.0, 4.0, 1e4]);
    }

    #[test]
    fn a_stop_inside_the_path_is_kept_exactly() {
        // 10 mm out and back, stopping at the turn: the filtered law reaches it at rest.
        let lengths = [5.0, 5.0, 5.0, 5.0];
        let v = [0.0, (2.0 * 100.0 * 5.0f64).sqrt(), 0.0, (2.0 * 100.0 * 5.0f64).sqrt(), 0.0];
        let dt: Vec<f64> = (0..4).map(|i| 2.0 * lengths[i] / (v[i] + v[i + 1])).collect();
        let segs: Vec<Segment> = (0..4).map(|i| Segment { length: lengths[i], dt: dt[i], accel: 100.0, v_cap: 1e3, hold: [0.0; 2] }).collect();
        let times = filtered_times(&segs, &v, 0.1).unwrap();
        assert!((times[4] - (dt.iter().sum::<f64>() + 0.2)).abs() < 1e-12, "{times:?} {dt:?}");
        // At rest the filtered position is flat to third order: the time is found to ~1e-6 s
        // (1e-18 mm of travel).
        assert!((times[2] - times[4] / 2.0).abs() < 1e-5, "{times:?}");
    }
}
