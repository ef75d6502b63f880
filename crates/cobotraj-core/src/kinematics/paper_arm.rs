//! The paper's 4-DOF arm (Tab. 3) in closed form.
//!
//! ```text
//!        z                 Tab. 3 (standard D-H)       i   d    a    alpha   theta
//!        |   a3 = 250                                  1  255    0   pi/2    q1
//!        o-----------o     q = 0 (the home pose):      2    0  257   0       q2 + pi/2
//!   a2 = |           | a4 = 140 + pen (60)             3    0  250   0       q3 - pi/2
//!   257  |           v  pen tip at (250, 0, 312)       4    0  140   0       q4 - pi/2
//!  d1 = 255 (shoulder)
//! ```
//! Joint 1 turns the arm's vertical plane: `q1 = atan2(y, x)` (Tab. 3's `alpha_1 = pi/2`). In
//! that plane (horizontal coordinate `r` along frame 1's x axis, height `z`) the link directions
//! are `phi2 = q2 + pi/2`, `phi3 = q2 + q3`, `phi4 = q2 + q3 + q4 - pi/2` (angles from the `r`
//! axis), so the tool (link 4 plus the pen along frame 4's x axis, one segment of length `l4`)
//! points straight down when `q2 + q3 + q4 = 0`. Fixing that sum (the *pitch*, 0 = pen down)
//! resolves the redundancy: the wrist `W = (r, z - d1) - l4 (cos phi4, sin phi4)` is then reached
//! by the planar 2R chain `a2, a3`, elbow `beta = q3 - pi/2 = ±acos(D)` with
//! `D = (|W|^2 - a2^2 - a3^2) / (2 a2 a3)` (law of cosines).
//!
//! Candidates: `q1 = atan2(y, x)` with `r = |(x, y)|`, and the arm turned over the top,
//! `q1 ± pi` with `r < 0`; each with both elbows; each joint angle taken modulo 2π inside its
//! range, nearest the previous point's angle. Of the candidates inside the ranges the one nearest
//! the previous point (Euclidean in joint space) wins, so that a path stays on one branch. On the
//! base axis (`r = 0`) `q1` is free: the previous point's `q1` is kept.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI, TAU};

use crate::tolerances::{ON_AXIS_MM, RANGE_SLACK_RAD, REACH_SLACK};
use crate::path::Point;

/// Tab. 3: shoulder height `d1` (mm).
pub const PAPER_D1_MM: f64 = 255.0;
/// Tab. 3: upper arm `a2` (mm).
pub const PAPER_A2_MM: f64 = 257.0;
/// Tab. 3: forearm `a3` (mm).
pub const PAPER_A3_MM: f64 = 250.0;
/// Tab. 3: wrist link `a4` (mm), to which the pen adds its length along frame 4's x axis.
pub const PAPER_A4_MM: f64 = 140.0;
/// §4: the pen of the experiment is 60 mm long.
pub const PAPER_PEN_MM: f64 = 60.0;

/// The closed-form solver of the paper's arm with the tool pitch fixed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperArm {
    tool_length_mm: f64,
    pitch_rad: f64,
    /// Link 4 plus the pen (mm).
    l4: f64,
    /// `cos phi4`, `sin phi4` of the fixed tool direction in the arm's plane.
    c4: f64,
    s4: f64,
}

/// What the closed form found for one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Solution {
    /// Joint angles (rad).
    Found { q: [f64; 4] },
    /// Joint angles, but the pitch-held position Jacobian's condition number exceeds the bound.
    Singular { q: [f64; 4], condition: f64 },
    /// No candidate reaches the point: the wrist is `wrist_mm` from the shoulder, outside
    /// `[reach_min, reach_max]`.
    OutOfReach { wrist_mm: f64 },
    /// Reachable, but every candidate has a joint outside its range; the nearest candidate's
    /// first offending joint and the angle it would need.
    OutOfRange { joint: usize, angle: f64 },
}

impl PaperArm {
    /// `tool_length_mm` ≥ 0 and a finite `pitch_rad` are checked by the caller.
    pub(crate) fn new(tool_length_mm: f64, pitch_rad: f64) -> Self {
        let (s4, c4) = (pitch_rad - FRAC_PI_2).sin_cos();
        PaperArm {
            tool_length_mm,
            pitch_rad,
            l4: PAPER_A4_MM + tool_length_mm,
            c4,
            s4,
        }
    }

    /// The pen's length along frame 4's x axis (mm).
    pub fn tool_length_mm(&self) -> f64 {
        self.tool_length_mm
    }

    /// The fixed `q2 + q3 + q4` (rad); 0 = pen straight down.
    pub fn pitch_rad(&self) -> f64 {
        self.pitch_rad
    }

    /// Shortest and longest wrist distance from the shoulder the 2R chain reaches (mm).
    pub(crate) fn reach_mm() -> (f64, f64) {
        ((PAPER_A2_MM - PAPER_A3_MM).abs(), PAPER_A2_MM + PAPER_A3_MM)
    }

    /// The part of the solution that does not depend on the previous point: `q1 = atan2(y, x)`
    /// and the planar chain's elbow angle.
    #[inline]
    pub(crate) fn geometry(&self, p: &Point) -> Geometry {
        let [x, y, z] = *p;
        let rh = (x * x + y * y).sqrt();
        let wz = z - PAPER_D1_MM - self.l4 * self.s4;
        Geometry {
            rh,
            wz,
            q1: atan2(y, x),
            planar: self.planar(rh, wz),
        }
    }

    /// `Some(wrist distance from the shoulder, mm)` if no arm posture reaches `p` with the pitch
    /// held (the same test as [`PaperArm::select`]'s, without choosing a solution).
    pub(crate) fn out_of_reach(&self, p: &Point) -> Option<f64> {
        let g = self.geometry(p);
        let Planar::OutOfReach { wrist_mm } = g.planar else { return None };
        // Turned over the top (r < 0) is the other posture, except on the base axis.
        let other = g.rh > ON_AXIS_MM && matches!(self.planar(-g.rh, g.wz), Planar::Reached { .. });
        (!other).then_some(wrist_mm)
    }

    /// The planar 2R solution for the tool at signed horizontal distance `r` (mm) and wrist
    /// height `wz` above the shoulder (mm), or how far out of reach the wrist is.
    #[inline]
    fn planar(&self, r: f64, wz: f64) -> Planar {
        let (a2, a3) = (PAPER_A2_MM, PAPER_A3_MM);
        let wr = r - self.l4 * self.c4;
        let w2 = wr * wr + wz * wz;
        let d = (w2 - (a2 * a2 + a3 * a3)) * (0.5 / (a2 * a3));
        if d.abs() > 1.0 + REACH_SLACK {
            return Planar::OutOfReach {
                wrist_mm: w2.sqrt(),
            };
        }
        let d = d.clamp(-1.0, 1.0);
        Planar::Reached {
            cos_beta: d,
            beta: d.acos(),
            sin_beta: (1.0 - d * d).sqrt(),
            wr,
        }
    }

    /// `q2` of the elbow `sign * beta`: `phi2 = angle(W) - angle(k1, k2)` with
    /// `(k1, k2) = (a2 + a3 cos beta, sign a3 sin beta)`, folded into one atan2.
    #[inline]
    fn q2(&self, wr: f64, wz: f64, cos_beta: f64, sin_beta: f64, sign: f64) -> f64 {
        let k1 = PAPER_A2_MM + PAPER_A3_MM * cos_beta;
        let k2 = PAPER_A3_MM * sin_beta * sign;
        atan2(k1 * wz - k2 * wr, k1 * wr + k2 * wz) - FRAC_PI_2
    }

    /// The common case of [`PaperArm::select`] without its bookkeeping: the arm facing the
    /// point, the elbow nearer the previous one, every angle inside its range and within pi of
    /// the previous one (so no wrapping), and the other elbow and the turned-over arm provably
    /// farther from `prev` by the same bounds as the full search. `None`: run the full search.
    #[inline]
    fn nearest_direct(
        &self,
        g: &Geometry,
        prev: &[f64; 4],
        lo: &[f64],
        hi: &[f64],
    ) -> Option<([f64; 4], f64)> {
        let Planar::Reached {
            cos_beta,
            beta,
            sin_beta,
            wr,
        } = g.planar
        else {
            return None;
        };
        if g.rh <= ON_AXIS_MM {
            return None;
        }
        let sign = if (FRAC_PI_2 + beta - prev[2]).abs() <= (FRAC_PI_2 - beta - prev[2]).abs() {
            1.0
        } else {
            -1.0
        };
        let q3 = sign * beta + FRAC_PI_2;
        let q2 = self.q2(wr, g.wz, cos_beta, sin_beta, sign);
        let q = [g.q1, q2, q3, self.pitch_rad - q2 - q3];
        let mut dist = 0.0;
        for j in 0..4 {
            let dj = q[j] - prev[j];
            if !(q[j] >= lo[j] && q[j] <= hi[j] && dj.abs() <= PI) {
                return None;
            }
            dist += dj * dj;
        }
        let d1 = (q[0] - prev[0]).powi(2);
        let other_elbow = d1 + circular_lower_bound(FRAC_PI_2 - sign * beta, prev[2]).powi(2);
        let turned_over = (PI - (q[0] - prev[0]).abs()).powi(2);
        (other_elbow >= dist && turned_over >= dist).then_some((q, cos_beta))
    }

    /// Pick, among the candidates of `g`, the one inside the ranges (`lo`, `hi`) nearest to
    /// `prev` (the previous point's solution, or the seed); `max_condition` is the bound above
    /// which the point counts as singular. No allocation, no panics on finite input.
    pub(crate) fn select(
        &self,
        g: &Geometry,
        prev: &[f64; 4],
        lo: &[f64],
        hi: &[f64],
        max_condition: f64,
    ) -> Solution {
        if let Some((q, cos_beta)) = self.nearest_direct(g, prev, lo, hi) {
            return found(q, g.rh, cos_beta, max_condition);
        }
        let mut best: Option<([f64; 4], f64, f64)> = None; // (q, distance², cos beta)
        let mut nearest_bad: Option<(f64, usize, f64)> = None; // (distance², joint, angle)
        let mut reached = false;
        // The first out-of-reach candidate's wrist distance.
        let mut wrist_mm = None;
        // Once a solution exists, the candidates that fail need no bookkeeping.
        let mut note_bad =
            |best: &Option<([f64; 4], f64, f64)>, dist: f64, joint: usize, angle: f64| {
                if best.is_none() && nearest_bad.is_none_or(|(bd, _, _)| dist < bd) {
                    nearest_bad = Some((dist, joint, angle));
                }
            };
        // (q1, planar solution) candidates: the arm facing the point, then turned over the top
        // (q1 ± pi, r < 0). On the base axis q1 is free: the previous one is kept.
        let on_axis = g.rh <= ON_AXIS_MM;
        let n_cands = if on_axis { 1 } else { 2 };
        for c in 0..n_cands {
            let q1_raw = match (on_axis, c) {
                (true, _) => prev[0],
                (false, 0) => g.q1,
                _ => g.q1 - PI.copysign(g.q1),
            };
            // Branch and bound: a candidate whose partial distance to `prev` already exceeds
            // the best one's is dropped before its transcendental functions are evaluated.
            if best.is_some_and(|(_, bd, _)| circular_lower_bound(q1_raw, prev[0]).powi(2) >= bd) {
                continue;
            }
            let planar = if c == 0 {
                g.planar
            } else {
                self.planar(-g.rh, g.wz)
            };
            let Planar::Reached {
                cos_beta,
                beta,
                sin_beta,
                wr,
            } = planar
            else {
                if let Planar::OutOfReach { wrist_mm: w } = planar {
                    wrist_mm.get_or_insert(w);
                }
                continue;
            };
            reached = true;
            let Some(q1) = wrap_into_range(q1_raw, lo[0], hi[0], prev[0]) else {
                note_bad(&best, angle_diff(q1_raw, prev[0]).powi(2), 0, q1_raw);
                continue;
            };
            let d1 = (q1 - prev[0]).powi(2);
            // The elbow whose q3 is nearer the previous one first: it usually wins, and the
            // other is then dropped by the bound.
            let first = if (FRAC_PI_2 + beta - prev[2]).abs() <= (FRAC_PI_2 - beta - prev[2]).abs()
            {
                1.0
            } else {
                -1.0
            };
            for sign in [first, -first] {
                let q3_raw = sign * beta + FRAC_PI_2;
                if best.is_some_and(|(_, bd, _)| {
                    d1 + circular_lower_bound(q3_raw, prev[2]).powi(2) >= bd
                }) {
                    continue;
                }
                let Some(q3) = wrap_into_range(q3_raw, lo[2], hi[2], prev[2]) else {
                    note_bad(&best, d1 + angle_diff(q3_raw, prev[2]).powi(2), 2, q3_raw);
                    continue;
                };
                let d13 = d1 + (q3 - prev[2]).powi(2);
                let q2_raw = self.q2(wr, g.wz, cos_beta, sin_beta, sign);
                let q4_raw = self.pitch_rad - q2_raw - q3_raw;
                let q2 = wrap_into_range(q2_raw, lo[1], hi[1], prev[1]);
                let q4 = wrap_into_range(q4_raw, lo[3], hi[3], prev[3]);
                let (Some(q2), Some(q4)) = (q2, q4) else {
                    let (joint, angle) = if q2.is_some() {
                        (3, q4_raw)
                    } else {
                        (1, q2_raw)
                    };
                    let dist = d13
                        + angle_diff(q2_raw, prev[1]).powi(2)
                        + angle_diff(q4_raw, prev[3]).powi(2);
                    note_bad(&best, dist, joint, angle);
                    continue;
                };
                let dist = d13 + (q2 - prev[1]).powi(2) + (q4 - prev[3]).powi(2);
                if best.is_none_or(|(_, bd, _)| dist < bd) {
                    best = Some(([q1, q2, q3, q4], dist, cos_beta));
                }
            }
        }
        match (best, nearest_bad) {
            (Some((q, _, cos_beta)), _) => found(q, g.rh, cos_beta, max_condition),
            (None, Some((_, joint, angle))) if reached => Solution::OutOfRange { joint, angle },
            _ => Solution::OutOfReach {
                wrist_mm: wrist_mm.unwrap_or(f64::NAN),
            },
        }
    }

    /// The pen tip's linear velocity and acceleration (mm/s, mm/s², world frame) at joint state
    /// `q`, `qd`, `qdd` (4 values each), in closed form: the tip is `(R cos q1, R sin q1, Z)`
    /// with `R = sum_k L_k cos phi_k`, `Z = d1 + sum_k L_k sin phi_k` over the planar links
    /// `L = (a2, a3, l4)` at `phi = (q2 + pi/2, q2 + q3, q2 + q3 + q4 - pi/2)` (module docs;
    /// general `q4`, the pitch is not assumed held). In cylindrical components the velocity is
    /// `(R', R q1', Z')` and the acceleration `(R'' - R q1'^2, 2 R' q1' + R q1'', Z'')`.
    #[inline]
    pub(crate) fn tool_motion(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> ([f64; 3], [f64; 3], [f64; 3]) {
        let len = [PAPER_A2_MM, PAPER_A3_MM, self.l4];
        let phi = [q[1] + FRAC_PI_2, q[1] + q[2], q[1] + q[2] + q[3] - FRAC_PI_2];
        let w = [qd[1], qd[1] + qd[2], qd[1] + qd[2] + qd[3]];
        let al = [qdd[1], qdd[1] + qdd[2], qdd[1] + qdd[2] + qdd[3]];
        let (mut r, mut rd, mut rdd, mut z, mut zd, mut zdd) = (0.0, 0.0, 0.0, PAPER_D1_MM, 0.0, 0.0);
        for k in 0..3 {
            let (s, c) = phi[k].sin_cos();
            let (lc, ls) = (len[k] * c, len[k] * s);
            let w2 = w[k] * w[k];
            r += lc;
            z += ls;
            rd -= ls * w[k];
            zd += lc * w[k];
            rdd -= lc * w2 + ls * al[k];
            zdd += lc * al[k] - ls * w2;
        }
        let (th_d, th_dd) = (qd[0], qdd[0]);
        let (vr, vt) = (rd, r * th_d);
        let (ar, at) = (rdd - r * th_d * th_d, 2.0 * rd * th_d + r * th_dd);
        let (s1, c1) = q[0].sin_cos();
        (
            [c1 * r, s1 * r, z],
            [c1 * vr - s1 * vt, s1 * vr + c1 * vt, zd],
            [c1 * ar - s1 * at, s1 * ar + c1 * at, zdd],
        )
    }
}

/// `Found`, or `Singular` if the condition number exceeds `max_condition`.
fn found(q: [f64; 4], rh: f64, cos_beta: f64, max_condition: f64) -> Solution {
    match condition_above(rh, cos_beta, max_condition) {
        None => Solution::Found { q },
        Some(condition) => Solution::Singular { q, condition },
    }
}

/// The previous-point-independent part of one point's solution ([`PaperArm::geometry`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Geometry {
    /// Horizontal distance of the tool point from the base axis (mm).
    rh: f64,
    /// Height of the wrist above the shoulder (mm).
    wz: f64,
    /// `atan2(y, x)`.
    q1: f64,
    /// The planar chain for the arm facing the point.
    planar: Planar,
}

/// The planar 2R chain's solution up to the elbow's sign: `beta = acos(cos beta)` in `[0, pi]`,
/// `sin beta`, and the wrist's horizontal coordinate `wr` (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Planar {
    Reached {
        cos_beta: f64,
        beta: f64,
        sin_beta: f64,
        wr: f64,
    },
    OutOfReach {
        wrist_mm: f64,
    },
}

/// A lower bound of the distance from `near` to the nearest representative of `angle` modulo
/// 2 pi, without a rounding call: `|angle - near|` folded once.
#[inline]
fn circular_lower_bound(angle: f64, near: f64) -> f64 {
    let d = (angle - near).abs();
    if d <= PI {
        d
    } else if d <= TAU {
        TAU - d
    } else {
        0.0
    }
}

/// The condition number of the position Jacobian with the pitch held (`q4 = pitch - q2 - q3`)
/// if it exceeds `max` (else `None`, nearly always decided without a root or a division).
///
/// The Jacobian's columns are joint 1's (normal to the arm's plane, length `r`) and the planar
/// 2R Jacobian `M` of the wrist, whose singular values follow from `T = trace(M^T M) =
/// a2^2 + 2 a3^2 + 2 a2 a3 cos(beta)` and `det M = a2 a3 sin(beta)`:
/// `sigma^2 = (T ± sqrt(T^2 - 4 det^2)) / 2`, the small one as `det^2 / sigma_max^2`.
pub(crate) fn condition_above(rh: f64, cos_beta: f64, max: f64) -> Option<f64> {
    if max == f64::INFINITY {
        return None;
    }
    let (a2, a3) = (PAPER_A2_MM, PAPER_A3_MM);
    let t = a2 * a2 + 2.0 * a3 * a3 + 2.0 * a2 * a3 * cos_beta;
    let det2 = (a2 * a3).powi(2) * (1.0 - cos_beta * cos_beta).max(0.0);
    let r2 = rh * rh;
    let m2 = max * max;
    // Quick accept without a root: sigma_max^2 <= T and sigma_min^2 = det^2 / sigma_max^2 >=
    // det^2 / T, so cond^2 <= max(T, r^2) / min(det^2 / T, r^2), multiplied out.
    let hi2_bound = t.max(r2);
    if hi2_bound <= m2 * r2 && hi2_bound * t <= m2 * det2 {
        return None;
    }
    let s_max2 = 0.5 * (t + (t * t - 4.0 * det2).max(0.0).sqrt());
    let hi2 = s_max2.max(r2);
    let lo2 = (det2 / s_max2).min(r2);
    let cond = if lo2 > 0.0 {
        (hi2 / lo2).sqrt()
    } else {
        f64::INFINITY
    };
    (cond > max).then_some(cond)
}

/// `a - b` folded into `[-pi, pi]`.
fn angle_diff(a: f64, b: f64) -> f64 {
    let d = a - b;
    d - TAU * (d / TAU).round()
}

/// The representative `angle + 2 pi k` inside `[lo, hi]` nearest to `near`, if any. An angle at
/// most [`RANGE_SLACK_RAD`] outside the range (rounding) is clamped in.
#[inline]
pub(crate) fn wrap_into_range(angle: f64, lo: f64, hi: f64, near: f64) -> Option<f64> {
    // Fast path (nearly always along a path): the angle itself is in range and within pi of
    // `near`, so it is the nearest representative.
    if angle >= lo && angle <= hi && (angle - near).abs() <= PI {
        return Some(angle);
    }
    let (lo_s, hi_s) = (lo - RANGE_SLACK_RAD, hi + RANGE_SLACK_RAD);
    // The representatives in range form first, first + 2 pi, ..., up to last.
    let first = angle + TAU * ((lo_s - angle) / TAU).ceil();
    if first > hi_s {
        return None;
    }
    let count = ((hi_s - first) / TAU).floor();
    let k = ((near - first) / TAU).round().clamp(0.0, count);
    Some((first + TAU * k).clamp(lo, hi))
}

/// `atan2(y, x)` for finite arguments, within 1e-15 rad of libm's (tested) and faster (about 8
/// against 14 ns on the benchmark machine): the closed form's cost is its two `atan2`s, and the
/// 686-point path has a 30 µs budget. The octant reduction `t = min / max` in `[0, 1]`, above 0.66 shifted by pi/4 through
/// `(t - 1) / (t + 1)`, then the rational approximation of Cephes' `atan` (S. Moshier; relative
/// error ~1e-16 on the reduced range): `atan r = r + r z P(z) / Q(z)`, `z = r^2`. With
/// `r = n / d` the polynomials are evaluated homogeneously in `(n^2, d^2)`, so that the whole
/// result `n (Q_h + n^2 P_h) / (d Q_h)` costs one division. `d^10` must not overflow: arguments
/// beyond 1e25 (or below 1e-25) in size go to libm. `atan2(0, 0) = 0`.
#[inline]
#[allow(clippy::excessive_precision)] // Cephes' coefficients as published
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    const P: [f64; 5] = [
        -8.750608600031904122785E-1,
        -1.615753718733365076637E1,
        -7.500855792314704667340E1,
        -1.228866684490136173410E2,
        -6.485021904942025371773E1,
    ];
    const Q: [f64; 5] = [
        2.485846490142306297962E1,
        1.650270098316988542046E2,
        4.328810604912902668951E2,
        4.853903996359136964868E2,
        1.945506571482613964425E2,
    ];
    let (ay, ax) = (y.abs(), x.abs());
    let (hi, lo) = if ay > ax { (ay, ax) } else { (ax, ay) };
    if hi == 0.0 {
        return 0.0;
    }
    if !(1e-25..=1e25).contains(&hi) {
        return y.atan2(x);
    }
    let big = lo > 0.66 * hi;
    let (n, d) = if big { (lo - hi, lo + hi) } else { (lo, hi) };
    let (u, v) = (n * n, d * d);
    let (v2, v3) = (v * v, v * v * v);
    let (v4, v5) = (v2 * v2, v2 * v3);
    let ph = (((P[0] * u + P[1] * v) * u + P[2] * v2) * u + P[3] * v3) * u + P[4] * v4;
    let qh = ((((u + Q[0] * v) * u + Q[1] * v2) * u + Q[2] * v3) * u + Q[3] * v4) * u + Q[4] * v5;
    let mut a = n * (qh + u * ph) / (d * qh);
    if big {
        a += FRAC_PI_4;
    }
    if ay > ax {
        a = FRAC_PI_2 - a;
    }
    if x < 0.0 {
        a = PI - a;
    }
    if y < 0.0 {
        -a
    } else {
        a
    }
}
