//! Stage 4: the time of every point (paper §3.1, Tab. 2, Eq. 15), with Correction 2 and the
//! caps that keep the later quintic fit within the limits.
//!
//! ```text
//!   path geometry ──► caps on v² per point ──► two passes (closed-form steps) ──► Tab. 2 per
//!   (curvature,        (curvature, corner,       with a per-segment average     segment, Cartesian
//!    corners, q(s))     joint velocity/accel)     acceleration A_i                and per joint ──► Eq. 15
//! ```
//! The paper times the joint points from its Cartesian look-ahead (Eq. 4 at every break point)
//! and a per-joint look-ahead; read literally, the quintic fit through those times takes the
//! tool to 2.6 a_m at sharp corners and line-to-arc joins (`docs/pages/timing.md`). The numpy
//! prototype in `docs/research/timing-prototype/` chose the rules below, which on the reference
//! path give 17.78 s with every limit held and no refit. Their constants are in
//! [`crate::tolerances`] (`CORNER_K`, `CORNER_FACTOR`, `REVERSAL_K`, `CURVATURE_SHARE`,
//! `ACCEL_SHARE`, `CURVATURE_SAMPLES`).
//!
//! 1. **Curvature from the path's own quintic spline** (in arc length) instead of Eq. 4 on
//!    smooth stretches: the spline reproduces the ringing at line-to-arc joins that the joint
//!    fit later shows. `kappa_i` is its largest curvature on segment i (sampled), 0 next to
//!    sharp corners and within `RINGING_SPANS` segments of a right angle or sharper (where the
//!    path spline rings and the fit, slowed to the corner cap, does not); there the curvature
//!    of the circle through either end and its neighbours (unless that end is a sharp corner)
//!    stands in, which the fit follows; a point's curvature is the larger of its two segments'.
//! 2. **Caps per point on v²**: `v_m²`; `share · a_m / kappa` (centripetal); for every joint
//!    `(omega_j / |q'_j|)²` and `A_j / |q''_j|` with `q' = dq/ds`, `q'' = d²q/ds²` and
//!    `A_j = 2/3 alpha_j`: the joint limits as caps on the path speed.
//! 3. **Corner cap** where the direction turns sharply (`K > CORNER_K`, Eq. 6):
//!    `v_c² <= a_m l_in / (K · CORNER_FACTOR)`, Eq. 4 made `CORNER_FACTOR` times stricter,
//!    since the spline rounds a 90° corner with a radius of only ~0.3 mm. Where the path turns
//!    back on itself (`K >= REVERSAL_K`, a turn of 170° or more) the tool stops: any speed there
//!    would carry it past the point. The paper profile stops from `PAPER_STOP_K` (106°) on: its
//!    ramps reach the corner decelerating, and the fit turns that into a normal acceleration
//!    spike at any small corner speed; a stop costs less than the refits and the global stretch.
//! 4. **Per-segment average acceleration** `A_i = min(2/3 a_m, sqrt((mu a_m)² - (kappa_i v²)²),
//!    min_j (A_j - |q''_j| v²) / |q'_j|)` with v² the larger end: tangential and normal parts
//!    share `a_m`, and each joint's `q' a_t + q'' v²` stays within `A_j`.
//! 5. **Two passes** (stage 1's [`passes_v2`]) whose every step solves `x - y <= 2 l A_i(x)`
//!    for the largest x in closed form.
//! 6. **Tab. 2 durations** with the segment's own cap `V_m = max(sqrt(min(cap_i, cap_i+1)),
//!    v_i, v_i+1)`, so that a profile cannot speed up between two capped points; a corner's cap
//!    is a point's, not its segments', and is left out of `V_m`.
//! 7. **Eq. 15 with Correction 2**: `dT_i = max(dT_cart,i, dT_1,i, ..., dT_p,i)`. Each joint's
//!    time comes from the paper's per-joint look-ahead (Step 3: speeds `|q'_j| v`, lowered only,
//!    `A_j`, lengths `|Δq_j|`); Step 1 (zero velocity) only where the joint really reverses at a
//!    sharp corner, not at smooth extrema (`docs/pages/timing.md`).
//!
//! The shares above (`2/3 a_m`, `2/3 alpha_j`, `ACCEL_SHARE`) are the paper's profile's. For
//! `profile = jerk_limited` they are `JERK_ACCEL_SHARE` (ramps at their peak), the law passes a
//! sharp corner slower by what the filter's average adds there, a cap keeps the normal jerk, and
//! the times come from [`crate::jerk_filter`]'s moving average of this law (`Geometry::timing`).

use crate::bspline::fit_quintic_unchecked;
use crate::error::{PlanError, Result};
use crate::kinematics::JointLimits;
use crate::jerk_filter::Segment;
use crate::lookahead::{passes_v2, two_pass_v2, CartesianLimits};
use crate::path::Polyline;
use crate::profile::{segment_time, ProfileKind};
use crate::tolerances::{
    ACCEL_SHARE, ARC_SPEED_FLOOR, CORNER_ACCEL_SHARE, CORNER_FACTOR, CORNER_K, CORNER_LOW_SHARE, CURVATURE_SAMPLES,
    CURVATURE_SHARE,
    DQ_DS_FLOOR_RAD_MM, JERK_ACCEL_SHARE, JERK_CORNER_SPANS, JERK_SHARE, MIN_SEGMENT_ACCEL_MM_S2, PAPER_CORNER_K,
    PAPER_CORNER_SHARE, PAPER_STOP_K, PARALLEL_MIN_SPANS, REVERSAL_K, RINGING_K,
    RAMP_HALVINGS, RINGING_SPANS, ROUNDING_REL,
    STRAIGHT_KAPPA_PER_MM,
};
use rayon::prelude::*;

/// Everything about the path that the timing needs and that the repair never changes.
#[derive(Debug, Clone)]
pub struct Geometry {
    /// Number of points `n` and of joints `p`.
    pub n: usize,
    pub p: usize,
    pub lengths: Vec<f64>,
    /// Arc length of every point (mm).
    pub s: Vec<f64>,
    /// The profile's accelerations: the tool's average per ramp (mm/s²; `2/3 a_m` for the
    /// paper's cubic ramps, `JERK_ACCEL_SHARE a_m` for the trapezoids), the joints' as a share
    /// of `alpha_j`, and `mu`, the share of `a_m` that tangential and normal parts split.
    pub tool_accel: f64,
    pub joint_share: f64,
    pub mu: f64,
    /// `jerk_limited`: the width (s) of the moving-average filter, `2 A / (JERK_SHARE j_max)`.
    pub tau: Option<f64>,
    pub corner: Vec<bool>,
    /// Largest curvature of the path spline on each segment (1/mm), 0 next to sharp corners.
    pub kappa: Vec<f64>,
    /// `Δq` per segment, row-major `(n-1) × p` (rad).
    pub dq: Vec<f64>,
    /// `|dq/ds|` per point, row-major `n × p` (rad/mm).
    pub dq_ds: Vec<f64>,
    /// Per segment and joint, `A_j / max|q'_j|` (mm/s²) and `max|q''_j| / max|q'_j|` (1/mm) over
    /// the segment's ends: the joint coupling of rules 4 and 5.
    pub joint_b: Vec<f64>,
    pub joint_m: Vec<f64>,
    /// The caps of rules 2 and 3 on v², per point (mm²/s²).
    pub cap2: Vec<f64>,
    /// The joint limits the geometry was built for (one more coordinate than the robot's
    /// joints when the planner times the tool's turning as one).
    pub joint: JointLimits,
}

/// The result of stage 4.
#[derive(Debug, Clone, PartialEq)]
pub struct Timing {
    /// Time of every point (s), `times[0] = 0`, strictly increasing.
    pub times: Vec<f64>,
    /// Tool speed at every point from the passes (mm/s).
    pub speeds: Vec<f64>,
    /// Segments where a joint's time beat the Cartesian time in Eq. 15.
    pub joint_bound_segments: usize,
    /// `jerk_limited`: the width (s) of the moving-average filter the times were made with
    /// (0 for the paper's profile).
    pub tau: f64,
}

/// Rule 1's input: per segment of a path, the largest curvature (1/mm) and `|S'''|` (1/mm²)
/// of its quintic spline in arc length ([`spline_curvature`]). It depends on the points alone,
/// so the planner computes it beside the IK ([`Geometry::with_curvature`]).
#[derive(Debug, Clone)]
pub struct PathCurvature(Vec<(f64, f64)>);

impl PathCurvature {
    /// The path spline's curvature of `path`, `CURVATURE_SAMPLES + 1` samples per segment.
    pub fn new(path: &Polyline) -> Result<PathCurvature> {
        spline_curvature(path, &arc_lengths(path), CURVATURE_SAMPLES).map(PathCurvature)
    }
}

/// The arc length (mm) of every point of `path`, from 0.
fn arc_lengths(path: &Polyline) -> Vec<f64> {
    let mut s = Vec::with_capacity(path.n_points());
    s.push(0.0);
    for (i, l) in path.lengths.iter().enumerate() {
        s.push(s[i] + l);
    }
    s
}

/// The largest curvature (1/mm) and the largest `|S'''|` (1/mm², the third derivative: the
/// jerk per (mm/s)³ at constant speed) of the path's quintic spline `S` in arc length on every
/// segment, sampled `samples + 1` times per segment. End conditions: the unit tangents of the first and
/// last segments and zero second derivative, so that the spline is parameterised by arc length
/// at the ends too.
fn spline_curvature(path: &Polyline, s: &[f64], samples: usize) -> Result<Vec<(f64, f64)>> {
    let n = path.n_points();
    let flat = path.points.as_flattened();
    let (u0, u1) = (path.units[0], path.units[n - 2]);
    let spline = fit_quintic_unchecked(&s, flat, &u0, &[0.0; 3], &u1, &[0.0; 3])?;
    // Per segment (= span) the polynomials of the first and second derivative in local arc
    // length, from the derivatives 1..5 at the span's start (Horner at the samples instead of
    // de Boor's evaluation per sample; the same values to rounding). In chunks of
    // PARALLEL_MIN_SPANS segments, so that memory stays small for long paths, and side by side
    // on rayon (beside the IK, [`crate::planner`]) from two chunks on.
    const CHUNK: usize = PARALLEL_MIN_SPANS;
    let per = samples + 1;
    // `ends`: the derivative buffer, one per task, reused from chunk to chunk.
    let chunk = |ends: &mut Vec<f64>, start: usize| -> Result<Vec<(f64, f64)>> {
        let end = (start + CHUNK).min(n - 1);
        let nb = end - start;
        let mut kappa = Vec::with_capacity(nb);
        ends.resize(6 * nb * 3, 0.0);
        spline.eval_many_derivs(&s[start..end], 5, ends)?;
        for (seg, i) in (start..end).enumerate() {
            // d1[c][r], d2[c][r]: ascending coefficients of S'(tau), S''(tau) of column c.
            let d = |r: usize, c: usize| ends[(r * nb + seg) * 3 + c];
            let d1: [[f64; 5]; 3] = std::array::from_fn(|c| {
                [d(1, c), d(2, c), d(3, c) * 0.5, d(4, c) * (1.0 / 6.0), d(5, c) * (1.0 / 24.0)]
            });
            let d2: [[f64; 4]; 3] =
                std::array::from_fn(|c| [d(2, c), d(3, c), d(4, c) * 0.5, d(5, c) * (1.0 / 6.0)]);
            let d3: [[f64; 3]; 3] = std::array::from_fn(|c| [d(3, c), d(4, c), d(5, c) * 0.5]);
            let (mut worst, mut worst3): (f64, f64) = (0.0, 0.0);
            for k in 0..per {
                let tau = path.lengths[i] * k as f64 / samples as f64;
                let d1: [f64; 3] = std::array::from_fn(|c| {
                    let a = &d1[c];
                    (((a[4] * tau + a[3]) * tau + a[2]) * tau + a[1]) * tau + a[0]
                });
                let d2: [f64; 3] = std::array::from_fn(|c| {
                    let a = &d2[c];
                    ((a[3] * tau + a[2]) * tau + a[1]) * tau + a[0]
                });
                let cross = [
                    d1[1] * d2[2] - d1[2] * d2[1],
                    d1[2] * d2[0] - d1[0] * d2[2],
                    d1[0] * d2[1] - d1[1] * d2[0],
                ];
                let speed = (d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2]).sqrt().max(ARC_SPEED_FLOOR);
                let c = (cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]).sqrt();
                worst = worst.max(c / (speed * speed * speed));
                let d3: [f64; 3] = std::array::from_fn(|c| {
                    let a = &d3[c];
                    (a[2] * tau + a[1]) * tau + a[0]
                });
                worst3 = worst3.max((d3[0] * d3[0] + d3[1] * d3[1] + d3[2] * d3[2]).sqrt());
            }
            if !(worst.is_finite() && worst3.is_finite()) {
                return Err(PlanError::internal(format!("non-finite path curvature on segment {i}")));
            }
            kappa.push((worst, worst3));
        }
        Ok(kappa)
    };
    let starts: Vec<usize> = (0..n - 1).step_by(CHUNK).collect();
    let parts = starts.into_par_iter().map_init(Vec::new, chunk).collect::<Result<Vec<_>>>()?;
    Ok(parts.concat())
}

impl Geometry {
    /// Rules 1-3 for `path` with joint angles `q` (row-major `n × p`, one row per point), for
    /// the `profile` (`JerkLimited` needs the tool jerk limit `j_max`, mm/s³).
    pub fn new(
        path: &Polyline,
        q: &[f64],
        cart: &CartesianLimits,
        joint: &JointLimits,
        profile: ProfileKind,
        j_max: Option<f64>,
    ) -> Result<Geometry> {
        Geometry::with_curvature(path, PathCurvature::new(path)?, q, cart, joint, profile, j_max)
    }

    /// [`Geometry::new`] with the path spline's curvature of `path` computed already.
    pub fn with_curvature(
        path: &Polyline,
        curvature: PathCurvature,
        q: &[f64],
        cart: &CartesianLimits,
        joint: &JointLimits,
        profile: ProfileKind,
        j_max: Option<f64>,
    ) -> Result<Geometry> {
        let n = path.n_points();
        if curvature.0.len() + 1 != n {
            return Err(PlanError::internal(format!("the curvature has {} segments, the path {}", curvature.0.len(), n - 1)));
        }
        let p = joint.v_max.len();
        if q.len() != n * p {
            return Err(PlanError::internal(format!("q has {} values, expected {n} x {p}", q.len())));
        }
        let (tool_accel, joint_share, mu, tau) = match (profile, j_max) {
            (ProfileKind::Paper, _) => (cart.a_avg(), 2.0 / 3.0, ACCEL_SHARE, None),
            (ProfileKind::JerkLimited, Some(j)) => {
                let a = JERK_ACCEL_SHARE * cart.a_max;
                (a, JERK_ACCEL_SHARE, JERK_ACCEL_SHARE, Some(2.0 * a / (JERK_SHARE * j)))
            }
            (ProfileKind::JerkLimited, None) => {
                return Err(PlanError::invalid("profile 'jerk_limited' needs the tool jerk limit j_max (mm/s³)"))
            }
        };
        let s = arc_lengths(path);
        let l = &path.lengths;
        // K at every point (Eq. 6) and the sharp corners.
        let mut corner = vec![false; n];
        let mut k = vec![0.0; n];
        for i in 1..n - 1 {
            k[i] = path.turn_at(i);
            corner[i] = k[i] > CORNER_K;
        }
        let near = |i: usize| corner[i] || (i > 0 && corner[i - 1]) || (i + 1 < n && corner[i + 1]);
        // Whether any point `a..=b` is a sharp corner, or turns by RINGING_K or more: from the
        // counts of such points before each, in O(1) per window.
        let counts = |f: &dyn Fn(usize) -> bool| {
            let mut c = Vec::with_capacity(n + 1);
            c.push(0usize);
            for i in 0..n {
                c.push(c[i] + usize::from(f(i)));
            }
            c
        };
        let (corners, sharp) = (counts(&|i| corner[i]), counts(&|i| k[i] >= RINGING_K));
        let any_in = |c: &[usize], a: usize, b: usize| c[b + 1] > c[a];
        // The path spline rings for a few segments after a right angle or a sharper corner; the
        // fit in time, slowed down to the corner cap there, does not.
        let ringing = |i: usize| any_in(&sharp, i.saturating_sub(RINGING_SPANS), (i + 1 + RINGING_SPANS).min(n - 1));
        // Where the path spline's curvature is left out, the points' own turning stands in: the
        // curvature of the circle through a point and its neighbours (`2 sin(turn) / chord`),
        // at either end of the segment that is not a sharp corner.
        let circle = |i: usize| {
            if i == 0 || i == n - 1 || corner[i] {
                return 0.0;
            }
            // From the point's K = 2 sin(turn / 2) (Eq. 6): sin(turn) = K sqrt(1 - K² / 4).
            let sin = k[i] * (1.0 - 0.25 * k[i] * k[i]).max(0.0).sqrt();
            let d: [f64; 3] = std::array::from_fn(|a| path.points[i + 1][a] - path.points[i - 1][a]);
            2.0 * sin / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
        };
        let mut curv = curvature.0;
        for (i, c) in curv.iter_mut().enumerate() {
            if near(i) || near(i + 1) || ringing(i) {
                *c = (circle(i).max(circle(i + 1)), 0.0); // corners get rule 3 instead
            }
        }
        let kappa: Vec<f64> = curv.iter().map(|c| c.0).collect();
        // |S'''| away from sharp corners only: the path spline rings for several segments
        // after a corner, which the fit in time, slowed down there, does not.
        let clear = |i: usize| !any_in(&corners, i.saturating_sub(JERK_CORNER_SPANS), (i + 1 + JERK_CORNER_SPANS).min(n - 1));
        let third: Vec<f64> = curv.iter().enumerate().map(|(i, c)| if clear(i) { c.1 } else { 0.0 }).collect();
        // Joint path derivatives: slopes Δq/l per segment; q' at a point is the mean of its two
        // slopes, q'' their difference over the mean length (0 at the ends and at corners).
        let mut dq = vec![0.0; (n - 1) * p];
        for i in 0..n - 1 {
            for j in 0..p {
                dq[i * p + j] = q[(i + 1) * p + j] - q[i * p + j];
            }
        }
        let slope = |i: usize, j: usize| dq[i * p + j] / l[i];
        let mut d1 = vec![0.0; n * p];
        let mut d2 = vec![0.0; n * p];
        for j in 0..p {
            d1[j] = slope(0, j).abs();
            d1[(n - 1) * p + j] = slope(n - 2, j).abs();
        }
        for i in 1..n - 1 {
            for j in 0..p {
                let (a, b) = (slope(i - 1, j), slope(i, j));
                d1[i * p + j] = (0.5 * (a + b)).abs();
                if !corner[i] {
                    d2[i * p + j] = ((b - a) / (0.5 * (l[i - 1] + l[i]))).abs();
                }
            }
        }
        // Caps on v² (rules 2 and 3).
        let vm2 = cart.v_max * cart.v_max;
        let stop_k = match profile {
            ProfileKind::Paper => PAPER_STOP_K,
            ProfileKind::JerkLimited => REVERSAL_K,
        };
        let mut cap2 = vec![vm2; n];
        for i in 0..n {
            let kp = match i {
                0 => kappa[0],
                _ if i == n - 1 => kappa[n - 2],
                _ => kappa[i - 1].max(kappa[i]),
            };
            let c = &mut cap2[i];
            // jerk_limited: the normal jerk v³ dκ/ds within the jerk limit, with dκ/ds the
            // change of the segments' curvature across the point, and the path's own
            // `v³ |S'''|` (S in arc length: the jerk at constant speed) on both segments.
            if let (Some(j), true) = (j_max.filter(|_| profile == ProfileKind::JerkLimited), i > 0 && i < n - 1) {
                let dk = (kappa[i] - kappa[i - 1]).abs() / (0.5 * (l[i - 1] + l[i]));
                for d in [dk, third[i].max(third[i - 1])] {
                    if d > 0.0 {
                        *c = c.min((JERK_SHARE * j / d).powf(2.0 / 3.0));
                    }
                }
            }
            if kp > STRAIGHT_KAPPA_PER_MM {
                *c = c.min(CURVATURE_SHARE * cart.a_max / kp);
            }
            if corner[i] {
                *c = c.min(cart.a_max * l[i - 1] / (k[i] * CORNER_FACTOR));
                if profile == ProfileKind::Paper && k[i] >= PAPER_CORNER_K {
                    *c *= PAPER_CORNER_SHARE;
                }
                if k[i] >= stop_k {
                    *c = 0.0;
                }
            }
            for j in 0..p {
                let a_j = joint_share * joint.a_max[j];
                let (s1, s2) = (d1[i * p + j], d2[i * p + j]);
                if s1 > 0.0 {
                    *c = c.min((joint.v_max[j] / s1).powi(2));
                }
                if s2 > 0.0 {
                    *c = c.min(a_j / s2);
                }
            }
        }
        // Joint coupling per segment (rules 4 and 5).
        let mut joint_b = vec![0.0; (n - 1) * p];
        let mut joint_m = vec![0.0; (n - 1) * p];
        for i in 0..n - 1 {
            for j in 0..p {
                let a1 = d1[i * p + j].max(d1[(i + 1) * p + j]).max(DQ_DS_FLOOR_RAD_MM);
                let a2 = d2[i * p + j].max(d2[(i + 1) * p + j]);
                joint_b[i * p + j] = joint_share * joint.a_max[j] / a1;
                joint_m[i * p + j] = a2 / a1;
            }
        }
        Ok(Geometry {
            n,
            p,
            lengths: l.clone(),
            s,
            tool_accel,
            joint_share,
            mu,
            tau,
            corner,
            kappa,
            dq,
            dq_ds: d1,
            joint_b,
            joint_m,
            cap2,
            joint: joint.clone(),
        })
    }

    /// The ramp acceleration on segment `i` (mm/s²): `accel`, with `jerk_limited`
    /// [`CORNER_ACCEL_SHARE`] of it next to a sharp corner.
    fn ramp_accel(&self, i: usize, accel: f64) -> f64 {
        match self.tau.is_some() && (self.corner[i] || self.corner[i + 1]) {
            true => CORNER_ACCEL_SHARE * accel,
            false => accel,
        }
    }

    /// Rule 5: the largest `x` (v² at the larger end of segment i) with `x - y <= 2 l A_i(x)`,
    /// given `y` (v² at the other end) and the length `l` (mm) the ramp has (the segment's,
    /// less any holds).
    fn step(&self, cart: &CartesianLimits, mu: f64, y: f64, i: usize, l: f64, accel: f64) -> f64 {
        let mut x = y + 2.0 * l * self.ramp_accel(i, accel);
        let kap = self.kappa[i];
        if kap > 0.0 {
            // (x - y)² <= 4 l² (a² - kappa² x²), the root of the quadratic in x.
            let a = cart.a_max * mu;
            let c = 1.0 + 4.0 * l * l * kap * kap;
            let disc = (y * y - c * (y * y - 4.0 * l * l * a * a)).max(0.0);
            x = x.min((y + disc.sqrt()) / c);
        }
        let p = self.p;
        for j in 0..p {
            let (b, m) = (self.joint_b[i * p + j], self.joint_m[i * p + j]);
            x = x.min((y + 2.0 * l * b) / (1.0 + 2.0 * l * m));
        }
        x
    }

    /// Rules 4-7: the times of all points. For `jerk_limited` the caps are first spread over the
    /// filter's window, segments a joint slowed down (Eq. 15) lower the caps at their ends to
    /// their mean speed (twice at most: the filter needs a speed profile that agrees with the
    /// times), and the times are the filtered law's.
    ///
    /// `jerk_limited` also chooses its ramp acceleration `A`: the filter adds its width
    /// `tau = 2 A / (JERK_SHARE j_max)` to every stop, so where the jerk limit is low against
    /// the acceleration limit (a `tau` of seconds) gentler ramps with a narrower filter are
    /// faster. `A` is halved while the filtered law's duration falls, at most
    /// [`RAMP_HALVINGS`] times.
    pub fn timing(&self, cart: &CartesianLimits) -> Result<Timing> {
        let Some(tau) = self.tau else {
            let law = self.segments(cart, &self.joint, &self.cap2, self.tool_accel, None);
            return Ok(Timing { times: cumulative(&law.dt)?, speeds: law.v, joint_bound_segments: law.joint_bound, tau: 0.0 });
        };
        // The filtered law lasts the law plus `tau` per stop (the end and each dwell,
        // [`crate::jerk_filter::filtered_times`]): candidates are compared by that, and only
        // the chosen one is filtered.
        let candidate = |f: f64| {
            let law = self.law(cart, f * self.tool_accel, f * tau);
            let segments = self.filter_segments(&law);
            let end = crate::jerk_filter::filtered_end(&segments, &law.v, f * tau);
            (law, segments, f * tau, end)
        };
        let mut best = candidate(1.0);
        for k in 1..=RAMP_HALVINGS {
            let next = candidate(0.5f64.powi(k as i32));
            if next.3 >= best.3 {
                break;
            }
            best = next;
        }
        let (law, segments, tau, _) = best;
        self.filter(law, &segments, tau)
    }

    /// What the filter needs of every segment of `law`.
    fn filter_segments(&self, law: &SegmentLaw) -> Vec<Segment> {
        let hold = &law.hold;
        (0..self.n - 1)
            .map(|i| Segment { length: self.lengths[i], dt: law.dt[i], accel: law.accel[i], v_cap: law.v_cap[i], hold: [hold[i], hold[i + 1]] })
            .collect()
    }

    /// `jerk_limited`'s times with ramps of `accel` (mm/s²) and the filter's width `tau` (s).
    #[cfg(test)]
    fn filtered(&self, cart: &CartesianLimits, accel: f64, tau: f64) -> Result<Timing> {
        let law = self.law(cart, accel, tau);
        let segments = self.filter_segments(&law);
        self.filter(law, &segments, tau)
    }

    /// `jerk_limited`'s law with ramps of `accel` (mm/s²) and the filter's width `tau` (s):
    /// the caps spread over the window, then lowered where a joint set the time (rule 7).
    fn law(&self, cart: &CartesianLimits, accel: f64, tau: f64) -> SegmentLaw {
        let joint = &self.joint;
        let mut cap2 = crate::jerk_filter::dilate_caps(&self.cap2, &self.s, tau);
        let mut law = self.segments(cart, joint, &cap2, accel, Some(tau));
        for _ in 0..2 {
            let mut lowered = false;
            for i in 0..self.n - 1 {
                if law.bound[i] {
                    let mean2 = (self.lengths[i] / law.dt[i]).powi(2);
                    for k in [i, i + 1] {
                        if cap2[k] > mean2 {
                            cap2[k] = mean2;
                            lowered = true;
                        }
                    }
                }
            }
            if !lowered {
                break;
            }
            law = self.segments(cart, joint, &cap2, accel, Some(tau));
        }
        law
    }

    /// The times of `law` (whose segments are `segments`) through the filter of width `tau` (s).
    fn filter(&self, law: SegmentLaw, segments: &[Segment], tau: f64) -> Result<Timing> {
        let times = crate::jerk_filter::filtered_times(segments, &law.v, tau)?;
        Ok(Timing { times, speeds: law.v, joint_bound_segments: law.joint_bound, tau })
    }

    /// Rules 4-7 for the caps `cap2`, ramps of `ramp` (mm/s²) and with `jerk_limited` the
    /// filter's width `tau` (s): the passes' speeds and every segment's duration and ramp
    /// acceleration.
    fn segments(&self, cart: &CartesianLimits, joint: &JointLimits, cap2: &[f64], ramp: f64, tau: Option<f64>) -> SegmentLaw {
        let (n, p) = (self.n, self.p);
        let mu = self.mu;
        // jerk_limited: a sharp corner's speed is a minimum the filter's average would exceed
        // (its cap reaches less than a piece). With ramps of at most `A` on both sides the
        // average over the window exceeds the law's corner speed by at most `A tau / 4`: the
        // law goes through the corner that much slower, but never below `CORNER_LOW_SHARE` of
        // the cap; what is left it makes up by holding that speed for `h` on each side, the
        // average then exceeding it by `A (tau/2 - h)² / tau` (`hold`, in mm; the ramps next
        // to it have that much less room).
        let mut corner_cap2 = Vec::new();
        let hold: Vec<f64> = match tau {
            Some(tau) => {
                corner_cap2 = cap2.to_vec();
                let a = ramp;
                (0..n)
                    .map(|i| {
                        if !self.corner[i] {
                            return 0.0;
                        }
                        let vc = cap2[i].max(0.0).sqrt();
                        let v_low = (vc - 0.25 * a * tau).max(CORNER_LOW_SHARE * vc);
                        corner_cap2[i] = v_low * v_low;
                        let h = (0.5 * tau - ((vc - v_low) * tau / a).max(0.0).sqrt()).max(0.0);
                        h * v_low
                    })
                    .collect()
            }
            None => Vec::new(),
        };
        let cap2 = if corner_cap2.is_empty() { cap2 } else { &corner_cap2[..] };
        let room = |i: usize| match hold.is_empty() {
            true => self.lengths[i],
            false => self.lengths[i] - hold[i].min(self.lengths[i] / 3.0) - hold[i + 1].min(self.lengths[i] / 3.0),
        };
        let mut v2 = cap2.to_vec();
        v2[0] = 0.0;
        v2[n - 1] = 0.0;
        passes_v2(&mut v2, |y, i| self.step(cart, mu, y, i, room(i), ramp));
        let v: Vec<f64> = v2.iter().map(|x| x.max(0.0).sqrt()).collect();
        // Cartesian segment times (rules 4 and 6).
        let mut dt = Vec::with_capacity(n - 1);
        let mut accel = Vec::with_capacity(n - 1);
        let mut v_cap = Vec::with_capacity(n - 1);
        for i in 0..n - 1 {
            let l = self.lengths[i];
            let hi = v2[i].max(v2[i + 1]);
            let mut a = self.ramp_accel(i, ramp);
            let budget = (cart.a_max * mu).powi(2) - (self.kappa[i] * hi).powi(2);
            a = a.min(budget.max(0.0).sqrt());
            for j in 0..p {
                a = a.min(self.joint_b[i * p + j] - self.joint_m[i * p + j] * hi);
            }
            // Never below what the passes already used, nor zero.
            a = a.max((v2[i + 1] - v2[i]).abs() / (2.0 * l) * (1.0 + ROUNDING_REL)).max(MIN_SEGMENT_ACCEL_MM_S2);
            let seg_cap = |i: usize| if self.corner[i] { f64::INFINITY } else { cap2[i] };
            let vm = seg_cap(i).min(seg_cap(i + 1)).min(cart.v_max * cart.v_max).sqrt().max(v[i]).max(v[i + 1]);
            dt.push(segment_time(l, v[i], v[i + 1], vm, a));
            accel.push(a);
            v_cap.push(vm);
        }
        // Each joint's own look-ahead and Tab. 2 times (rule 7, paper Steps 1-3).
        let mut bound = vec![false; n - 1];
        let mut w2 = vec![0.0; n];
        let mut len = vec![0.0; n - 1];
        for j in 0..p {
            let (omega, a_j) = (joint.v_max[j], self.joint_share * joint.a_max[j]);
            for i in 0..n {
                w2[i] = (self.dq_ds[i * p + j] * v[i]).min(omega).powi(2);
                let reverses = i > 0 && i < n - 1 && self.corner[i] && self.dq[(i - 1) * p + j] * self.dq[i * p + j] < 0.0;
                if reverses {
                    w2[i] = 0.0; // Step 1 at a real reversal
                }
            }
            for i in 0..n - 1 {
                len[i] = self.dq[i * p + j].abs();
            }
            two_pass_v2(&mut w2, &len, a_j); // Step 3: only lowers
            for i in 0..n - 1 {
                let tj = segment_time(len[i], w2[i].sqrt(), w2[i + 1].sqrt(), omega, a_j);
                if tj > dt[i] * (1.0 + ROUNDING_REL) {
                    dt[i] = tj; // Eq. 15
                    bound[i] = true;
                }
            }
        }
        let joint_bound = bound.iter().filter(|&&b| b).count();
        SegmentLaw { v, dt, accel, v_cap, hold, bound, joint_bound }
    }
}

/// What [`Geometry::segments`] gives: speeds at the points (mm/s), segment durations (s) and
/// ramp accelerations (mm/s²), speed caps (mm/s), how far each point's speed is held (mm; empty
/// for the paper's profile), the
/// segments Eq. 15 gave to a joint, and their number.
struct SegmentLaw {
    v: Vec<f64>,
    dt: Vec<f64>,
    accel: Vec<f64>,
    v_cap: Vec<f64>,
    hold: Vec<f64>,
    bound: Vec<bool>,
    joint_bound: usize,
}

/// The times of the points from the segment durations: strictly increasing and finite, else an
/// internal error naming the segment.
fn cumulative(dt: &[f64]) -> Result<Vec<f64>> {
    let mut times = Vec::with_capacity(dt.len() + 1);
    times.push(0.0);
    for (i, d) in dt.iter().enumerate() {
        let t = times[i] + d;
        if !(t.is_finite() && t > times[i]) {
            return Err(PlanError::internal(format!("segment {i} got a non-positive or non-finite duration {d} s")));
        }
        times.push(t);
    }
    Ok(times)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Robot;
    use crate::path::reference_path;

    fn reference() -> (Polyline, Vec<f64>, Robot, CartesianLimits) {
        let poly = Polyline::new(&reference_path()).unwrap();
        let robot = Robot::paper_arm(60.0).unwrap();
        let q = robot.ik_path(&poly.points, None, &Default::default()).unwrap();
        (poly, q, robot, CartesianLimits::new(200.0, 100.0).unwrap())
    }

    #[test]
    fn reference_path_timing_matches_the_prototype() {
        let (poly, q, robot, cart) = reference();
        let g = Geometry::new(&poly, &q, &cart, robot.limits(), ProfileKind::Paper, None).unwrap();
        assert_eq!(g.corner.iter().filter(|&&c| c).count(), 2, "two sharp 90° corners");
        let t = g.timing(&cart).unwrap();
        let total = *t.times.last().unwrap();
        // docs/research/timing-prototype/final.py, variant B: 17.7791 s; rule 1 leaving out the
        // path spline's ringing next to the two right angles (`RINGING_K`) takes 0.014 s off,
        // their lower cap (`PAPER_CORNER_SHARE`) adds 0.041 s.
        assert!((total - 17.8068).abs() < 0.005, "duration {total}");
        eprintln!("reference duration {total:.5} s, joint-bound segments {}", t.joint_bound_segments);
        assert!(t.speeds.iter().all(|&v| v <= 200.0 + 1e-9));
        assert_eq!(t.speeds[0], 0.0);
        assert_eq!(*t.speeds.last().unwrap(), 0.0);
    }

    /// `jerk_limited` with a jerk limit low against the acceleration's (`j_max = a_max` per
    /// second: a filter 2.3 s wide at `A = 0.97 a_max`): the timing halves `A` while the
    /// duration falls, and comes out faster than with the full `A`; at `j_max = 20 a_max` it
    /// keeps the full `A`.
    #[test]
    fn jerk_limited_chooses_gentler_ramps_under_a_low_jerk_limit() {
        let (poly, q, robot, cart) = reference();
        for (j, halved) in [(100.0, true), (2000.0, false)] {
            let g = Geometry::new(&poly, &q, &cart, robot.limits(), ProfileKind::JerkLimited, Some(j)).unwrap();
            let chosen = g.timing(&cart).unwrap();
            let full = g.filtered(&cart, g.tool_accel, g.tau.unwrap()).unwrap();
            let (t_chosen, t_full) = (chosen.times[g.n - 1], full.times[g.n - 1]);
            // The end the candidates are compared by is the filtered law's.
            let law = g.law(&cart, g.tool_accel, g.tau.unwrap());
            let end = crate::jerk_filter::filtered_end(&g.filter_segments(&law), &law.v, g.tau.unwrap());
            assert!((end - t_full).abs() <= 1e-9 * t_full, "predicted {end}, filtered {t_full}");
            if halved {
                assert!(chosen.tau < g.tau.unwrap() && t_chosen < t_full, "j_max {j}: {t_chosen} s against {t_full} s");
            } else {
                assert!(chosen.tau == g.tau.unwrap() && t_chosen == t_full, "j_max {j}: tau {}", chosen.tau);
            }
        }
    }

    #[test]
    fn lowering_caps_only_slows_down() {
        let (poly, q, robot, cart) = reference();
        let g = Geometry::new(&poly, &q, &cart, robot.limits(), ProfileKind::Paper, None).unwrap();
        let base = g.timing(&cart).unwrap();
        let mut lowered = g.clone();
        for c in lowered.cap2[300..320].iter_mut() {
            *c *= 0.5;
        }
        let slower = lowered.timing(&cart).unwrap();
        for (a, b) in base.times.windows(2).zip(slower.times.windows(2)) {
            assert!(b[1] - b[0] >= (a[1] - a[0]) * (1.0 - 1e-12));
        }
    }

    /// `spline_curvature` by Horner on the span polynomials equals de Boor's evaluation at
    /// every sample (the former implementation) to 1e-12 relative, on the reference path.
    #[test]
    fn spline_curvature_matches_de_boor_sampling() {
        let path = Polyline::new(&crate::path::reference_path()).unwrap();
        let samples = 8;
        let n = path.n_points();
        let mut s = vec![0.0];
        for (i, l) in path.lengths.iter().enumerate() {
            s.push(s[i] + l);
        }
        let fast: Vec<f64> = spline_curvature(&path, &s, samples).unwrap().into_iter().map(|c| c.0).collect();
        let flat: Vec<f64> = path.points.iter().flatten().copied().collect();
        let spline = fit_quintic_unchecked(&s, &flat, &path.units[0], &[0.0; 3], &path.units[n - 2], &[0.0; 3]).unwrap();
        let mut out = vec![0.0; 9];
        for i in 0..n - 1 {
            let mut worst: f64 = 0.0;
            for k in 0..=samples {
                let t = s[i] + path.lengths[i] * k as f64 / samples as f64;
                spline.eval_many_derivs(&[t], 2, &mut out).unwrap();
                let (d1, d2) = (&out[3..6], &out[6..9]);
                let cross = [
                    d1[1] * d2[2] - d1[2] * d2[1],
                    d1[2] * d2[0] - d1[0] * d2[2],
                    d1[0] * d2[1] - d1[1] * d2[0],
                ];
                let speed = (d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2]).sqrt().max(1e-12);
                let c = (cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]).sqrt();
                worst = worst.max(c / (speed * speed * speed));
            }
            assert!((fast[i] - worst).abs() <= 1e-12 * worst.max(1e-6), "segment {i}: {} vs {worst}", fast[i]);
        }
    }
}
