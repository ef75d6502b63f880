//! The enclosed tool pass of the certificate: on every span, an upper bound of the tool's speed,
//! acceleration and (if limited) jerk norms and (if a corridor is given) its distance from the
//! path that is provably not below the true maximum over the whole span (see the module docs of
//! [`super`] and `docs/pages/certificate.md`).
//!
//! Per interval `[a, b]` (length `h`) of a span, with the exact jets at both ends
//! ([`Robot::tool_jet`]) of a tool quantity `g = p^(k)` and of its derivative:
//! * the cubic Hermite interpolant `H` of `g, g'` at `a, b` is the Bézier curve with control
//!   points `g_a, g_a + h g'_a / 3, g_b - h g'_b / 3, g_b`; `|H|²` is a degree-6 polynomial whose
//!   Bernstein coefficients (sums of dot products of the control points) bound it from above,
//!   halved where loose ([`norm_hull`]); for the acceleration where the cubic's remainder is
//!   large, the quintic Hermite curve of `g, g', g''` ([`quintic_hermite`], remainder
//!   `h⁶ / 46080 R B_8`);
//! * `|g - H| <= h⁴ / 384 max |g''''|` on `[a, b]` (Hermite's remainder: the divided difference
//!   is an average of `g''''` with non-negative weights, so it holds for vectors in the norm);
//! * `max |g''''| = max |p^(k+4)| <= R B_(k+4)(s_1, .., s_5)`: `R` the reach bound
//!   ([`Robot::reach_bound`]), `B` the complete Bell polynomial (Faà di Bruno), `s_r` the sum
//!   over the joints of a Bernstein bound of `max |q_j^(r)|` on the span (0 for `r > 5`: the
//!   joints are quintics).
//!
//! For the distance from the corridor the same curve (position and velocity), cut where it
//! crosses a vertex's bisector plane, is bounded piece by piece by the largest distance of the
//! piece's control points from one of the span's segments (the distance from a convex set is
//! convex), plus the remainder with `B_4` ([`deviation_hull`]); on long spans, where that
//! remainder is large, the quintic Hermite curve of position, velocity and acceleration, with
//! the remainder `h⁶ / 46080 R B_6`. An interval is bisected while a bound is further above the
//! larger of its two end values (true values, so a lower bound of the maximum; for the
//! deviation also the curve's distance where its hull was cut, less the remainder) than
//! `allowed_gap` lets it be, at most [`MAX_BISECTIONS`] deep and
//! [`MAX_SPAN_JETS`] jets per span. Every ratio then gets [`ENCLOSURE_ROUNDING`] for the
//! floating-point rounding.

use super::roots::horner;
use super::{LimitKind, Limits, Peak, Tally, INV_FACT};
use crate::bspline::QuinticSpline;
use crate::error::{PlanError, Result};
use crate::kinematics::{angular_bound, angular_jet, bell, PointJet, Robot, JET_LEN, MAX_DOF};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use crate::path::Point;
use crate::tolerances::{
    ENCLOSURE_ABS_GAP, ENCLOSURE_GAP, ENCLOSURE_REL_GAP, ENCLOSURE_ROUNDING, ENCLOSURE_TIGHT_FROM, MAX_BISECTIONS,
    MAX_SPAN_JETS,
};

/// The tool quantities, in this order everywhere: their limit kinds and time orders `k`
/// (the first three are `p^(k)`; the deviation is a distance of `p`; then the angular velocity
/// `w` and its derivative, and the orientation's angle from the path's).
const KINDS: [(LimitKind, usize); NQ] = [
    (LimitKind::ToolSpeed, 1),
    (LimitKind::ToolAcceleration, 2),
    (LimitKind::ToolJerk, 3),
    (LimitKind::PathDeviation, 0),
    (LimitKind::ToolAngularSpeed, 1),
    (LimitKind::ToolAngularAcceleration, 2),
    (LimitKind::OrientationDeviation, 0),
];
const NQ: usize = 7;
/// `B_0..B_8`: the quintic curve of the acceleration needs `B_8`.
const BELL_LEN: usize = 9;
/// Indices into [`KINDS`].
const DEV: usize = 3;
const W: usize = 4;
const ALPHA: usize = 5;
const ORIENT: usize = 6;

/// `C(n, i) C(n, j) / C(2n, i + j)`: the degree-2n Bernstein coefficients of `|B|²` for the
/// Bézier curve `B` of degree `n` with control points `P_0..P_n` are
/// `sum_(i+j=k) W[i][j] P_i . P_j`; for the cubic (`WB`) and the quintic (`WB5`).
pub(super) const WB: [[f64; 4]; 4] = norm_weights();
pub(super) const WB5: [[f64; 6]; 6] = norm_weights();

const fn norm_weights<const N: usize>() -> [[f64; N]; N] {
    let mut w = [[0.0; N]; N];
    let n = N - 1;
    let mut i = 0;
    while i < N {
        let mut j = 0;
        while j < N {
            w[i][j] = binomial(n, i) * binomial(n, j) / binomial(2 * n, i + j);
            j += 1;
        }
        i += 1;
    }
    w
}

/// The cubic Hermite curve on an interval of length `h` of a quantity `g` with derivative `d` at
/// its ends, as a Bézier curve: `g_a, g_a + h d_a / 3, g_b - h d_b / 3, g_b`. Its distance from
/// `g` is at most `h⁴ / 384 max |g''''|`.
#[inline]
pub(super) fn cubic_hermite(ga: &[f64; 3], da: &[f64; 3], gb: &[f64; 3], db: &[f64; 3], h: f64) -> [[f64; 3]; 4] {
    [*ga, axpy(h / 3.0, da, ga), axpy(-h / 3.0, db, gb), *gb]
}

/// `(h/2)⁶ / 6!`: the quintic Hermite curve's remainder factor of `max |g^(6)|`.
#[inline]
fn quintic_remainder(h: f64) -> f64 {
    let h3 = h * h * h;
    h3 * h3 / 46080.0
}

/// The quintic Hermite curve on an interval of length `h` of a quantity `g` with derivatives
/// `d`, `e` at its ends, as a Bézier curve: `P_0 = g_a`, `P_1 = g_a + h d_a / 5`,
/// `P_2 = g_a + 2 h d_a / 5 + h² e_a / 20`, and their mirror images at `b`. Its distance from
/// `g` is at most `(h/2)⁶ / 6! max |g^(6)|` (the divided-difference argument of the cubic's,
/// nodes of multiplicity 3).
#[inline]
pub(super) fn quintic_hermite(ga: &[f64; 3], da: &[f64; 3], ea: &[f64; 3], gb: &[f64; 3], db: &[f64; 3], eb: &[f64; 3], h: f64) -> [[f64; 3]; 6] {
    let h2 = h * h / 20.0;
    [*ga, axpy(h / 5.0, da, ga), axpy(h2, ea, &axpy(0.4 * h, da, ga)), axpy(h2, eb, &axpy(-0.4 * h, db, gb)), axpy(-h / 5.0, db, gb), *gb]
}

/// One end of an interval: its local time in the span and the tool's jet there.
#[derive(Debug, Clone, Copy)]
struct Node {
    tau: f64,
    jet: PointJet,
    /// The angular velocity and its first two derivatives (spline time; 0 unless an angular
    /// quantity is certified).
    omega: [[f64; 3]; 3],
    /// The tool's orientation (its axes as columns; identity unless an angular quantity is
    /// certified).
    rot: Matrix3<f64>,
    /// The true values there: speed, acceleration, jerk norms, distance from the corridor,
    /// angular speed and acceleration norms, angle from the path's orientation (spline time, mm,
    /// rad; 0 for an inactive quantity).
    value: [f64; NQ],
}

/// A span's piece of the orientation corridor: segment `k` from `p0` along `d`, and the
/// geodesic `G(u) = exp(u w) start` of its orientations (`w` the rotation vector from the
/// segment's first orientation to its last, in the base frame: `G`'s angular velocity per
/// unit of `u`).
struct OrientNear {
    p0: [f64; 3],
    d: [f64; 3],
    inv_d2: f64,
    start: UnitQuaternion<f64>,
    w: Vector3<f64>,
}

impl OrientNear {
    fn new(pts: &[Point], rot: &[UnitQuaternion<f64>], k: usize) -> Self {
        let (a, b) = (pts[k], pts[k + 1]);
        let d = sub(&b, &a);
        OrientNear { p0: a, d, inv_d2: 1.0 / dot(&d, &d), start: rot[k], w: (rot[k + 1] * rot[k].inverse()).scaled_axis() }
    }

    /// `u` of the projection of `x` on the segment's line (1 at its end).
    #[inline]
    fn u(&self, x: &[f64; 3]) -> f64 {
        dot(&self.d, &sub(x, &self.p0)) * self.inv_d2
    }

    /// The angle (rad) between the frame with axes `r` and the path's orientation at `x`'s
    /// projection on the segment, clamped to it.
    fn angle(&self, x: &[f64; 3], r: &Matrix3<f64>) -> f64 {
        let g = UnitQuaternion::from_scaled_axis(self.w * self.u(x).clamp(0.0, 1.0)) * self.start;
        let m = g.to_rotation_matrix().matrix().transpose() * r;
        // M - M^T = 2 sin(angle) [n]x, trace = 1 + 2 cos(angle): atan2 stays exact near 0.
        let v = Vector3::new(m[(2, 1)] - m[(1, 2)], m[(0, 2)] - m[(2, 0)], m[(1, 0)] - m[(0, 1)]);
        (0.5 * v.norm()).atan2(0.5 * (m.trace() - 1.0))
    }
}

/// One quantity on one interval, as ratios to its limit: the upper bound, a lower bound of the
/// maximum (the larger of the two end values, true values; for the tool point's quantities also
/// the Hermite curve's values where its hull was cut or halved, less its remainder), and whether
/// the later end is the larger.
#[derive(Debug, Clone, Copy)]
struct Enclosure {
    bound: f64,
    ends: f64,
    later: bool,
}

/// The largest bound of one quantity on the current span and where.
#[derive(Debug, Clone, Copy)]
struct Best {
    ratio: f64,
    tau: f64,
}

/// The tool limits, enclosed span by span (module docs), fed one chunk of spans at a time by
/// the joint pass (which has just evaluated the chunk's breakpoint derivatives, from which each
/// span's polynomials come).
pub(super) struct ToolPass<'a> {
    robot: &'a Robot,
    b: &'a [f64],
    p: usize,
    s: f64,
    limits: &'a Limits,
    /// Which of the quantities ([`KINDS`]) are certified.
    active: [bool; NQ],
    /// An angular quantity is: the nodes need the jets of the tool's axes.
    angular: bool,
    /// `1 / (s^k limit)`: a bound in the spline's time to a ratio.
    inv: [f64; NQ],
    /// The highest jet order the active quantities need: 4 (the acceleration's quintic curve
    /// and the jerk's cubic need `p''''`).
    order: usize,
    /// The current span's piece of the orientation corridor.
    orient: Option<OrientNear>,
    /// [`Robot::reach_bound`] (mm).
    reach: f64,
    /// The current span's nodes (its start, its end, then the bisections'), and its intervals
    /// awaiting their bounds (their ends' indices into `nodes` and their bisection depth); both
    /// reused across spans.
    nodes: Vec<Node>,
    stack: Vec<(usize, usize, usize)>,
    /// The span whose start is the last span's end, `nodes[1]`: the spline is C⁴ at every
    /// breakpoint (its interior knots are simple), so the jet there is that span's start jet
    /// too, and each breakpoint's jet is computed once (and kept in place: a node is about
    /// 330 bytes).
    carry: Option<usize>,
    /// The largest ratio of each quantity offered so far in the current block of
    /// [`FLOOR_BLOCK_SPANS`] spans (the floor of [`ToolPass::span`]), the deviation's without
    /// `dev_slack`.
    block_worst: [f64; NQ],
    /// The corridor's slack as a ratio: added to every deviation bound as it is offered.
    dev_slack: f64,
}

impl<'a> ToolPass<'a> {
    /// The pass for `spline` at time scale `s`.
    pub(super) fn new(spline: &'a QuinticSpline, s: f64, robot: &'a Robot, limits: &'a Limits) -> Self {
        let with_jerk = limits.tool_j_max.is_some();
        let limit = [
            limits.tool_v_max,
            limits.tool_a_max,
            limits.tool_j_max.unwrap_or(f64::INFINITY),
            limits.corridor.as_ref().map_or(f64::INFINITY, |c| c.tolerance),
            limits.tool_w_max.unwrap_or(f64::INFINITY),
            limits.tool_alpha_max.unwrap_or(f64::INFINITY),
            limits.orientation.as_ref().map_or(f64::INFINITY, |c| c.tolerance),
        ];
        let active = [
            true,
            true,
            with_jerk,
            limits.corridor.is_some(),
            limits.tool_w_max.is_some(),
            limits.tool_alpha_max.is_some(),
            limits.orientation.is_some(),
        ];
        ToolPass {
            robot,
            b: spline.breakpoints(),
            p: spline.columns(),
            s,
            limits,
            active,
            angular: active[W] || active[ALPHA] || active[ORIENT],
            inv: std::array::from_fn(|q| 1.0 / (s.powi(KINDS[q].1 as i32) * limit[q])),
            dev_slack: limits.corridor.as_ref().map_or(0.0, |c| c.slack / c.tolerance),
            order: 4,
            orient: None,
            reach: robot.reach_bound(),
            nodes: Vec::new(),
            stack: Vec::new(),
            carry: None,
            block_worst: [f64::NEG_INFINITY; NQ],
        }
    }

    /// Enclose spans `s0..s1`, whose start derivatives 0..5 are rows `0..s1-s0` of `ends` (six
    /// blocks of `nb x p`) and whose Bernstein bounds of `max |S_j^(r)|` are `bounds[k p + j][r]`
    /// (`r = 1..=5`, span `s0 + k`).
    pub(super) fn spans(&mut self, s0: usize, s1: usize, ends: &[f64], nb: usize, bounds: &[[f64; 6]], tally: &mut Tally) -> Result<()> {
        let p = self.p;
        // coeffs[j]: the ascending coefficients of S_j in local time.
        let mut coeffs = [[0.0; 6]; MAX_DOF];
        for (k, span) in (s0..s1).enumerate() {
            let h = self.b[span + 1] - self.b[span];
            let mut sums = [0.0; BELL_LEN];
            for (j, c) in coeffs.iter_mut().enumerate().take(p) {
                *c = std::array::from_fn(|r| ends[(r * nb + k) * p + j] * INV_FACT[r]);
                for (r, sum) in sums.iter_mut().enumerate().take(6).skip(1) {
                    *sum += bounds[k * p + j][r];
                }
            }
            let bell = bell(&sums);
            // The span's ends from the breakpoint derivatives (the B-spline's values, exact to
            // rounding; the monomial form at `h` can cancel on a ringing span).
            let at = |i: usize| -> [[f64; JET_LEN]; MAX_DOF] {
                std::array::from_fn(|j| std::array::from_fn(|r| if j < p { ends[(r * nb + i) * p + j] } else { 0.0 }))
            };
            self.orient = self.limits.orientation.as_ref().filter(|_| self.active[ORIENT]).map(|o| OrientNear::new(&o.points, &o.rotations, span));
            let near = self.near(span);
            let near = near.as_ref();
            if self.carry == Some(span) {
                self.nodes[0] = self.nodes[1];
                self.nodes.truncate(1);
                let start = &mut self.nodes[0];
                start.tau = 0.0;
                place(start, near, self.orient.as_ref());
            } else {
                let start = self.node_at(near, &at(k), 0.0);
                self.nodes.clear();
                self.nodes.push(start);
            }
            let end = self.node_at(near, &at(k + 1), h);
            self.nodes.push(end);
            self.span(span, &coeffs[..p], &bell, near, tally)?;
            self.carry = Some(span + 1);
        }
        Ok(())
    }

    /// The segments span `span` may be near and their vertices' bisector planes, if the
    /// deviation is certified.
    fn near(&self, span: usize) -> Option<Near<'a>> {
        self.limits.corridor.as_ref().filter(|_| self.active[DEV]).map(|corridor| {
            let pts = &corridor.points;
            let last = pts.len() - 2;
            let (lo, hi) = (span.min(last).saturating_sub(1), (span + 1).min(last));
            Near::new(&pts[lo..=hi + 1], span.min(last) - lo)
        })
    }

    /// One span with its joint polynomials' coefficients, Bell bounds and piece of the corridor;
    /// its end nodes are `nodes[0]` and `nodes[1]`.
    fn span(&mut self, span: usize, coeffs: &[[f64; 6]], bell: &[f64; BELL_LEN], near: Option<&Near>, tally: &mut Tally) -> Result<()> {
        // The remainder constant of each quantity, R B_(k+4) for the tool point's (the
        // deviation's R B_4: of p itself), the bound of |w^(k+3)| for the angular ones (spline
        // time); the orientation's is made of these and R B_5. The span starts as one
        // interval: bisection goes only where a bound matters.
        let rem: [f64; NQ] = std::array::from_fn(|q| match q {
            W => angular_bound(bell, 4),
            ALPHA => angular_bound(bell, 5),
            ORIENT => self.reach * bell[5],
            _ => self.reach * bell[KINDS[q].1 + 4],
        });
        // The quintic Hermite curves' remainder constants: R B_6 (of p^(6)) for the deviation,
        // R B_8 (of p^(8)) for the acceleration.
        let rem_quintic = [self.reach * bell[6], self.reach * bell[8]];
        // A bound at or below a ratio already certified on an earlier span of the same block
        // of FLOOR_BLOCK_SPANS (and below the limit) changes neither the worst nor the
        // violations: such an interval needs no tighter bound, by halving or by bisection. In
        // blocks, so that the bounds do not depend on how the spans are split among threads.
        if span % FLOOR_BLOCK_SPANS == 0 {
            self.block_worst = [f64::NEG_INFINITY; NQ];
        }
        let over = |q: usize| if q == DEV { 1.0 - self.dev_slack } else { 1.0 };
        let floor: [f64; NQ] = std::array::from_fn(|q| self.block_worst[q].min(over(q)) - ENCLOSURE_ROUNDING);
        let mut best = [Best { ratio: f64::NEG_INFINITY, tau: 0.0 }; NQ];
        let mut jets = 2;
        // polys[j][r]: the ascending coefficients of S_j^(r), r = 0..=4, for the jets inside
        // the span; most spans need none.
        let mut polys: Option<[[[f64; 6]; JET_LEN]; MAX_DOF]> = None;
        self.stack.push((0, 1, 0));
        while let Some((ia, ib, depth)) = self.stack.pop() {
            let (a, b) = (&self.nodes[ia], &self.nodes[ib]);
            let bounds = self.bounds(a, b, &rem, rem_quintic, near, &floor);
            let loose = bounds.iter().enumerate().any(|(q, e)| e.bound > floor[q] && e.bound - e.ends > allowed_gap(q, e.bound, e.ends));
            if loose && depth < MAX_BISECTIONS && jets < MAX_SPAN_JETS {
                let tau = 0.5 * (a.tau + b.tau);
                let polys = polys.get_or_insert_with(|| std::array::from_fn(|j| coeffs.get(j).map_or([[0.0; 6]; JET_LEN], derivative_polys)));
                let mid = self.node(near, &polys[..coeffs.len()], tau);
                jets += 1;
                let im = self.nodes.len();
                self.nodes.push(mid);
                // Left first: the stack pops the last pushed.
                self.stack.push((im, ib, depth + 1));
                self.stack.push((ia, im, depth + 1));
            } else {
                for (bq, e) in best.iter_mut().zip(bounds) {
                    // NaN is kept so that the span's check reports it.
                    if e.bound > bq.ratio || e.bound.is_nan() {
                        *bq = Best { ratio: e.bound, tau: if e.later { b.tau } else { a.tau } };
                    }
                }
            }
        }
        let t0 = self.b[span];
        for (q, bq) in best.iter().enumerate().filter(|(q, _)| self.active[*q]) {
            if !bq.ratio.is_finite() {
                return Err(PlanError::internal(format!(
                    "certify: the {} bound on span {span} is not finite",
                    KINDS[q].0.name()
                )));
            }
            // An infinite limit (none) has ratio 0.
            let ratio = if self.inv[q] > 0.0 { bq.ratio + ENCLOSURE_ROUNDING } else { 0.0 };
            self.block_worst[q] = self.block_worst[q].max(ratio);
            tally.offer(Peak {
                kind: KINDS[q].0,
                joint: None,
                span,
                time: self.s * (t0 + bq.tau),
                ratio: if q == DEV { ratio + self.dev_slack } else { ratio },
            });
        }
        Ok(())
    }

    /// The jet of the tool at local time `tau` of the span (`near`: its piece of the corridor).
    #[inline]
    fn node(&self, near: Option<&Near>, polys: &[[[f64; 6]; JET_LEN]], tau: f64) -> Node {
        let mut q = [[0.0; JET_LEN]; MAX_DOF];
        for (qj, pj) in q.iter_mut().zip(polys) {
            for r in 0..=self.order {
                qj[r] = horner(&pj[r], tau);
            }
        }
        self.node_at(near, &q, tau)
    }

    /// The node at local time `tau` of the span whose piece of the corridor is `near`, where the
    /// joints' derivatives are `q[j][r]`.
    #[inline]
    fn node_at(&self, near: Option<&Near>, q: &[[f64; JET_LEN]; MAX_DOF], tau: f64) -> Node {
        let jet = self.robot.tool_jet(&q[..self.p], self.order);
        let mut value = [0.0; NQ];
        for q in (0..3).filter(|&q| self.active[q]) {
            value[q] = norm(&jet[KINDS[q].1]);
        }
        let mut omega = [[0.0; 3]; 3];
        let mut rot = Matrix3::identity();
        if self.angular {
            let axes = self.robot.axes_jet(&q[..self.p]);
            omega = angular_jet(&axes);
            value[W] = norm(&omega[0]);
            value[ALPHA] = norm(&omega[1]);
            rot = Matrix3::from_fn(|i, a| axes[a][0][i]);
        }
        let mut node = Node { tau, jet, omega, rot, value };
        place(&mut node, near, self.orient.as_ref());
        node
    }

    /// The enclosure of every active quantity on `[a, b]` (inactive ones: `-inf`), the
    /// deviation's from the segments `near` (`rem_quintic`: the remainder constants of the
    /// deviation's and the acceleration's quintic curves); a hull whose ratio is at most
    /// `floor` is not halved.
    #[inline]
    fn bounds(&self, a: &Node, b: &Node, rem: &[f64; NQ], rem_quintic: [f64; 2], near: Option<&Near>, floor: &[f64; NQ]) -> [Enclosure; NQ] {
        let h = b.tau - a.tau;
        let h4 = h * h * h * h / 384.0;
        let none = Enclosure { bound: f64::NEG_INFINITY, ends: f64::NEG_INFINITY, later: false };
        let mut out = [none; NQ];
        for q in (0..3).filter(|&q| self.active[q]) {
            let k = KINDS[q].1;
            let (g0, g1) = (&a.jet[k], &b.jet[k]);
            let (d0, d1) = (&a.jet[k + 1], &b.jet[k + 1]);
            let cubic = h4 * rem[q];
            // The acceleration, where the cubic's remainder is large against the tight gap, from
            // the quintic Hermite curve of p'', p''', p'''' (remainder (h/2)⁶/6! R B_8): near a
            // binding acceleration the cubic's needs a bisection on spans of 20 ms.
            let (e0, e1) = (a.value[q], b.value[q]);
            let inv = self.inv[q];
            let ((hull, seen), rem_q) = if q == 1 && cubic * inv > QUINTIC_FROM * ENCLOSURE_GAP {
                let c = quintic_hermite(g0, d0, &a.jet[k + 2], g1, d1, &b.jet[k + 2], h);
                let rem_q = quintic_remainder(h) * rem_quintic[1];
                (norm_hull(&c, &WB5, [e0, e1], q, inv, floor[q] / inv - rem_q, NORM_SPLITS), rem_q)
            } else {
                (norm_hull(&cubic_hermite(g0, d0, g1, d1, h), &WB, [e0, e1], q, inv, floor[q] / inv - cubic, NORM_SPLITS), cubic)
            };
            // As for the deviation: the curve's norm where its hull was halved, less the
            // remainder, is below the true maximum too.
            let low = e0.max(e1).max(seen - rem_q);
            out[q] = Enclosure { bound: (hull + rem_q) * inv, ends: low * inv, later: e1 > e0 };
        }
        if let Some(near) = near {
            let (x0, x1) = (&a.jet[0], &b.jet[0]);
            let (e0, e1) = (a.value[DEV], b.value[DEV]);
            let inv = self.inv[DEV];
            // The cubic Hermite curve of p, p' where its remainder is small against the gap;
            // else the quintic of p, p', p'' ([`quintic_hermite`]), whose remainder is
            // (h/2)⁶ / 6! max |p^(6)|: on the long, slow spans the cubic's would need bisection
            // by new jets, the quintic's hull needs only halvings.
            let cubic = h4 * rem[DEV];
            let ((hull, seen), rem) = if cubic * inv <= QUINTIC_FROM * ENCLOSURE_ABS_GAP {
                (deviation_hull(&cubic_hermite(x0, &a.jet[1], x1, &b.jet[1], h), [e0, e1], near, inv, floor[DEV] / inv - cubic), cubic)
            } else {
                let c = quintic_hermite(x0, &a.jet[1], &a.jet[2], x1, &b.jet[1], &b.jet[2], h);
                let rem = quintic_remainder(h) * rem_quintic[0];
                (deviation_hull(&c, [e0, e1], near, inv, floor[DEV] / inv - rem), rem)
            };
            // The curve's distance where the hull was cut, less the remainder, is below the
            // true maximum too: an interior maximum needs no new jet to be recognised.
            let low = e0.max(e1).max(seen - rem);
            out[DEV] = Enclosure { bound: (hull + rem) * inv, ends: low * inv, later: e1 > e0 };
        }
        if self.angular {
            self.angular_bounds(a, b, rem, &mut out);
        }
        out
    }

    /// The angular speed, acceleration and orientation bounds of [`ToolPass::bounds`].
    #[inline]
    fn angular_bounds(&self, a: &Node, b: &Node, rem: &[f64; NQ], out: &mut [Enclosure; NQ]) {
        let h = b.tau - a.tau;
        let h4 = h * h * h * h / 384.0;
        // |w| and |w'| as |p'| and |p''|, from w, w', w'' at the ends.
        let hermite = |g0: &[f64; 3], d0: &[f64; 3], g1: &[f64; 3], d1: &[f64; 3], rem: f64| {
            bernstein_norm_sq_max(&cubic_hermite(g0, d0, g1, d1, h), &WB).sqrt() + h4 * rem
        };
        let speed = hermite(&a.omega[0], &a.omega[1], &b.omega[0], &b.omega[1], rem[W]);
        for q in [W, ALPHA] {
            if self.active[q] {
                let bound = if q == W { speed } else { hermite(&a.omega[1], &a.omega[2], &b.omega[1], &b.omega[2], rem[ALPHA]) };
                let (e0, e1) = (a.value[q], b.value[q]);
                out[q] = Enclosure { bound: bound * self.inv[q], ends: e0.max(e1) * self.inv[q], later: e1 > e0 };
            }
        }
        let Some(o) = &self.orient else { return };
        // The angle e(t) from G(u(t)) changes no faster than |w - w_G|, w_G = w_seg u' the
        // path's angular velocity at the projection (0 where u is clamped), so on [a, b]
        // e <= (e_a + e_b + h max|w - w_G|) / 2. With u inside the segment all along,
        // w - w_G = w - m (d . p'), m = w_seg / |d|^2, bounded as |w| is (its remainder
        // |w^(4)| + |m| |d| |p^(5)|); else by the larger of that and the bound of |w|.
        let m = [o.w.x * o.inv_d2, o.w.y * o.inv_d2, o.w.z * o.inv_d2];
        let rel = |n: &Node, r: usize| axpy(-dot(&o.d, &n.jet[r + 1]), &m, &n.omega[r]);
        let rem_rel = rem[W] + norm(&m) * norm(&o.d) * rem[ORIENT];
        let mut rate = hermite(&rel(a, 0), &rel(a, 1), &rel(b, 0), &rel(b, 1), rem_rel);
        // u over the position's Bezier hull, widened by the remainder of p (R B_4 h^4 / 384).
        let (x0, x1) = (&a.jet[0], &b.jet[0]);
        let c = cubic_hermite(x0, &a.jet[1], x1, &b.jet[1], h);
        let slack = h4 * rem[DEV] * o.inv_d2.sqrt();
        let (lo, hi) = c.iter().map(|x| o.u(x)).fold((f64::INFINITY, f64::NEG_INFINITY), |(l, u), v| (l.min(v), u.max(v)));
        if !(lo - slack >= 0.0 && hi + slack <= 1.0) {
            rate = rate.max(speed);
        }
        let (e0, e1) = (a.value[ORIENT], b.value[ORIENT]);
        let bound = 0.5 * (e0 + e1 + h * rate);
        out[ORIENT] = Enclosure { bound: bound * self.inv[ORIENT], ends: e0.max(e1) * self.inv[ORIENT], later: e1 > e0 };
    }
}

/// The node's values that depend on the span's piece of the path: its distance from the
/// corridor (from the segments `near`, as [`Corridor::deviation`](super::Corridor::deviation))
/// and its angle from the path's orientation (from `orient`).
#[inline]
fn place(node: &mut Node, near: Option<&Near>, orient: Option<&OrientNear>) {
    if let Some(near) = near {
        node.value[DEV] = near.nearest(&node.jet[0]);
    }
    if let Some(o) = orient {
        node.value[ORIENT] = o.angle(&node.jet[0], &node.rot);
    }
}

/// How far an interval's bound of quantity `q` may stay above its end values (ratios): for the
/// timed limits near and above the limit [`ENCLOSURE_GAP`] of it (of the value, above it), the
/// binding limit's headroom; otherwise, and always for the deviation (which no time scale
/// changes, so nothing is compressed against it), a share [`ENCLOSURE_REL_GAP`] of the value,
/// and never less than [`ENCLOSURE_ABS_GAP`] of the limit (a quantity through zero would
/// otherwise be bisected to the end).
#[inline]
fn allowed_gap(q: usize, bound: f64, ends: f64) -> f64 {
    if bound > ENCLOSURE_TIGHT_FROM && KINDS[q].1 > 0 {
        ENCLOSURE_GAP * ends.max(1.0)
    } else {
        (ENCLOSURE_REL_GAP * ends).max(ENCLOSURE_ABS_GAP)
    }
}

/// The share of the allowed gap ([`ENCLOSURE_ABS_GAP`] for the deviation, [`ENCLOSURE_GAP`] for
/// the acceleration) up to which a cubic Hermite remainder is kept; above it the quintic curve
/// is bounded instead.
const QUINTIC_FROM: f64 = 0.5;

/// Halvings of a position curve's control polygon (without new jets) when its bound on the
/// distance from the corridor is still loose after the split at the vertices (below).
const CORRIDOR_SPLITS: usize = 6;

/// Spans per block of the floor of [`ToolPass::span`] (a count); the certificate's parallel
/// parts are whole blocks.
pub(super) const FLOOR_BLOCK_SPANS: usize = 64;

/// Bisection steps, then Newton steps kept inside the bracket, for the parameter at which a
/// curve crosses a vertex's bisector plane. The cut needs no precision for the bound to hold
/// (any piece's control points bound it, [`hull_distance`]), only for it to be tight: after
/// 2^-6 the cubic is nearly linear in the bracket, and three Newton steps take its error far
/// below 2^-30 of the interval.
const CROSSING_BISECTIONS: usize = 6;
const CROSSING_NEWTON: usize = 3;

/// A span's piece of the corridor: 2 to 4 points, and the normals of its inner vertices'
/// bisector planes (through the vertex, normal to the sum of the two segments' directions: the
/// points as far from both segments' lines).
pub(super) struct Near<'a> {
    pts: &'a [Point],
    normals: [[f64; 3]; 2],
    /// Each segment's direction `b - a` and `1 / |b - a|²` (0 for a repeated point), so that a
    /// distance takes no division.
    dirs: [([f64; 3], f64); 3],
    /// The span's own segment: the first tried for a control polygon.
    own: usize,
}

impl<'a> Near<'a> {
    /// The piece `pts` of the corridor, whose segment `own` the span follows.
    pub(super) fn new(pts: &'a [Point], own: usize) -> Self {
        debug_assert!((2..=4).contains(&pts.len()), "a span's corridor piece has 2 to 4 points");
        let mut dirs = [([0.0; 3], 0.0); 3];
        for (k, dir) in dirs.iter_mut().enumerate().take(pts.len() - 1) {
            let d = sub(&pts[k + 1], &pts[k]);
            let len2 = dot(&d, &d);
            *dir = (d, if len2 > 0.0 { 1.0 / len2 } else { 0.0 });
        }
        let mut normals = [[0.0; 3]; 2];
        for (v, normal) in (1..pts.len() - 1).zip(normals.iter_mut()) {
            // The sum of the two segments' unit directions (a repeated point's: 0, so that its
            // bisector is any plane, which only costs tightness, never validity).
            let ((u, iu), (w, iw)) = (dirs[v - 1], dirs[v]);
            let (su, sw) = (iu.sqrt(), iw.sqrt());
            *normal = std::array::from_fn(|i| u[i] * su + w[i] * sw);
        }
        Near { pts, normals, dirs, own: own.min(pts.len() - 2) }
    }

    /// Squared distance (mm²) of `x` from segment `k`.
    #[inline]
    fn distance_sq(&self, k: usize, x: &[f64; 3]) -> f64 {
        let (d, inv) = &self.dirs[k];
        let ap = sub(x, &self.pts[k]);
        let e = axpy(-(dot(&ap, d) * inv).clamp(0.0, 1.0), d, &ap);
        dot(&e, &e)
    }

    /// Distance (mm) of `x` from the piece.
    #[inline]
    fn nearest(&self, x: &[f64; 3]) -> f64 {
        (0..self.pts.len() - 1).map(|k| self.distance_sq(k, x)).fold(f64::INFINITY, f64::min).sqrt()
    }
}

/// An upper bound (mm) of the distance from the polyline `near` of the cubic Bézier curve with
/// control points `c`, whose ends are `ends` (mm) from it, and the largest distance of the
/// curve's own points that were evaluated on the way (its ends, cuts and halving points: a
/// lower bound of its maximum distance).
///
/// The curve is first cut where it crosses the bisector plane of an inner vertex, so that each
/// piece lies by one segment; each piece is then bounded by the
/// least, over the segments, largest distance of its control points (the piece lies in their
/// hull, and the distance from a segment is convex), halved further ([`hull_distance`]) where
/// that is still loose. A curve whose uncut hull is at most `floor` (mm) from one segment is
/// neither cut nor halved, and nor is a piece whose bound is at most `floor`.
pub(super) fn deviation_hull<const N: usize>(c: &[[f64; 3]; N], ends: [f64; 2], near: &Near, inv: f64, floor: f64) -> (f64, f64) {
    // (A distance is never negative: with no floor yet, the uncut hull would be thrown away.)
    if floor >= 0.0 {
        let whole = hull_distance(c, ends, near, near.own, inv, floor, 0);
        if whole.0 <= floor {
            return whole;
        }
    }
    let pts = near.pts;
    let mut cuts = [0.0; 4];
    let mut n = 0;
    for (v, normal) in (1..pts.len() - 1).zip(&near.normals) {
        // sigma(t) = normal . (B(t) - vertex): a polynomial with these Bernstein coefficients.
        let sigma: [f64; N] = std::array::from_fn(|i| dot(normal, &sub(&c[i], &pts[v])));
        let (s0, s1) = (sigma[0], sigma[N - 1]);
        if s0.signum() != s1.signum() && s0 != 0.0 && s1 != 0.0 {
            cuts[n] = crossing(&sigma);
            n += 1;
        }
    }
    let cuts = &mut cuts[..n];
    cuts.sort_by(f64::total_cmp);
    let mut out = (0.0f64, ends[0].max(ends[1]));
    let (mut t0, mut end0, mut rest) = (0.0, ends[0], *c);
    for &t in cuts.iter() {
        // Split what is left of the curve at the cut's parameter within it.
        let local = (t - t0) / (1.0 - t0);
        if !(local > 0.0 && local < 1.0) {
            continue;
        }
        let (piece, right) = split(&rest, local);
        let end1 = near.nearest(&piece[N - 1]);
        out = max2(out, hull_distance(&piece, [end0, end1], near, near.own, inv, floor, CORRIDOR_SPLITS));
        (t0, end0, rest) = (t, end1, right);
    }
    max2(out, hull_distance(&rest, [end0, ends[1]], near, near.own, inv, floor, CORRIDOR_SPLITS))
}

/// The larger of each of two (bound, seen) pairs.
#[inline]
fn max2(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0.max(b.0), a.1.max(b.1))
}

/// The parameter in `[0, 1]` where the polynomial with Bernstein coefficients `sigma` (of
/// opposite signs at the ends) changes sign: bisection, then Newton inside the bracket.
fn crossing<const N: usize>(sigma: &[f64; N]) -> f64 {
    let at = |t: f64| de_casteljau(sigma, t).0;
    let slope = |t: f64| de_casteljau(sigma, t).1;
    let (mut lo, mut hi) = (0.0, 1.0);
    let negative_first = sigma[0] < 0.0;
    for _ in 0..CROSSING_BISECTIONS {
        let mid = 0.5 * (lo + hi);
        if (at(mid) < 0.0) == negative_first {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let mut t = 0.5 * (lo + hi);
    for _ in 0..CROSSING_NEWTON {
        let d = slope(t);
        let next = t - at(t) / d;
        // A flat or wild step stays in the bracket's middle.
        if !(next > lo && next < hi) {
            break;
        }
        t = next;
    }
    t
}

/// The value and the derivative at `t` of the polynomial with Bernstein coefficients `b`
/// (de Casteljau: the derivative is the degree times the difference of the last two).
#[inline]
fn de_casteljau<const N: usize>(b: &[f64; N], t: f64) -> (f64, f64) {
    let mut w = *b;
    for n in (2..N).rev() {
        for i in 0..n {
            w[i] += t * (w[i + 1] - w[i]);
        }
    }
    (w[0] + t * (w[1] - w[0]), (N - 1) as f64 * (w[1] - w[0]))
}

/// The bound of [`deviation_hull`] on one piece: the least largest control-point distance, and
/// where that is further above the piece's end values than [`allowed_gap`] lets it be (`inv`:
/// mm to ratio) and above `floor` (mm), the halves (de Casteljau), `splits` deep; with the
/// largest end value seen.
/// Segment `first` is tried first (the best one of the parent piece): a segment's control points
/// are left as soon as one of them is further than the best segment's furthest, which leaves
/// the same least largest distance.
fn hull_distance<const N: usize>(c: &[[f64; 3]; N], ends: [f64; 2], near: &Near, first: usize, inv: f64, floor: f64, splits: usize) -> (f64, f64) {
    let (mut best, mut best_k) = (f64::INFINITY, first);
    let segments = near.pts.len() - 1;
    for k in (first..segments).chain(0..first) {
        let mut furthest = 0.0f64;
        for x in c {
            furthest = furthest.max(near.distance_sq(k, x));
            if furthest >= best {
                break;
            }
        }
        if furthest < best {
            (best, best_k) = (furthest, k);
        }
    }
    let bound = best.sqrt();
    let end = ends[0].max(ends[1]);
    if splits == 0 || bound <= floor || (bound - end) * inv <= allowed_gap(3, bound * inv, end * inv) {
        return (bound, end);
    }
    let (left, right) = split(c, 0.5);
    let at_m = near.nearest(&left[N - 1]);
    let l = hull_distance(&left, [ends[0], at_m], near, best_k, inv, floor, splits - 1);
    let r = hull_distance(&right, [at_m, ends[1]], near, best_k, inv, floor, splits - 1);
    max2(l, r)
}

/// The two halves of a Bézier curve at parameter `t` (de Casteljau).
fn split<const N: usize>(c: &[[f64; 3]; N], t: f64) -> ([[f64; 3]; N], [[f64; 3]; N]) {
    let (mut left, mut right, mut w) = ([[0.0; 3]; N], [[0.0; 3]; N], *c);
    for k in 0..N {
        left[k] = w[0];
        right[N - 1 - k] = w[N - 1 - k];
        for i in 0..N - 1 - k {
            w[i] = [w[i][0] + t * (w[i + 1][0] - w[i][0]), w[i][1] + t * (w[i + 1][1] - w[i][1]), w[i][2] + t * (w[i + 1][2] - w[i][2])];
        }
    }
    (left, right)
}

#[inline]
fn sub(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// The ascending coefficients of `S^(r)`, `r = 0..=4`, of the quintic with ascending
/// coefficients `c` (entries past the degree 0).
pub(super) fn derivative_polys(c: &[f64; 6]) -> [[f64; 6]; JET_LEN] {
    let mut out = [[0.0; 6]; JET_LEN];
    out[0] = *c;
    for r in 1..JET_LEN {
        for i in 0..6 - r {
            out[r][i] = out[r - 1][i + 1] * (i + 1) as f64;
        }
    }
    out
}

/// `C(k, i) / C(m, i)` for `i <= k <= m <= 4`: the monomial-to-Bernstein weights of degree `m`.
const TO_BERNSTEIN: [[[f64; 5]; 5]; 5] = {
    let mut t = [[[0.0; 5]; 5]; 5];
    let mut m = 0;
    while m < 5 {
        let mut k = 0;
        while k <= m {
            let mut i = 0;
            while i <= k {
                t[m][k][i] = binomial(k, i) / binomial(m, i);
                i += 1;
            }
            k += 1;
        }
        m += 1;
    }
    t
};

const fn binomial(n: usize, k: usize) -> f64 {
    let mut c = 1.0;
    let mut i = 0;
    while i < k {
        c = c * (n - i) as f64 / (i + 1) as f64;
        i += 1;
    }
    c
}

/// `n! / (n - r)!` for `r <= n <= 5`: the factor of `x^(n - r)` in the `r`-th derivative of
/// `x^n`.
const FALLING: [[f64; 6]; 6] = {
    let mut t = [[0.0; 6]; 6];
    let mut n = 0;
    while n < 6 {
        let (mut r, mut f) = (0, 1.0);
        while r <= n {
            t[n][r] = f;
            f *= (n - r) as f64;
            r += 1;
        }
        n += 1;
    }
    t
};

/// Upper bounds of `max |S^(r)|` on `[0, h]`, entry `r` for `1 <= r <= 5` (entry 0 is 0), for
/// the quintic with ascending coefficients `c` (local time): the largest Bernstein coefficient
/// of `S^(r)` on the interval (its graph lies in the convex hull of its control points).
#[inline]
pub(super) fn derivative_bounds(c: &[f64; 6], h: f64) -> [f64; 6] {
    [0.0, derivative_bound::<1>(c, h), derivative_bound::<2>(c, h), derivative_bound::<3>(c, h), derivative_bound::<4>(c, h), derivative_bound::<5>(c, h)]
}

/// Entry `R` of [`derivative_bounds`]; `R` a constant, so that every loop has a fixed length.
#[inline(always)]
fn derivative_bound<const R: usize>(c: &[f64; 6], h: f64) -> f64 {
    let m = 5 - R;
    // S^(r)(h u) = sum_i e_i u^i
    let mut e = [0.0; 5];
    let mut hp = 1.0;
    for (i, ei) in e.iter_mut().enumerate().take(m + 1) {
        *ei = c[i + R] * FALLING[i + R][R] * hp;
        hp *= h;
    }
    let w = &TO_BERNSTEIN[m];
    (0..=m).map(|k| (0..=k).map(|i| w[k][i] * e[i]).sum::<f64>().abs()).fold(0.0, f64::max)
}

/// Halvings of a tool quantity's Hermite curve (de Casteljau, no new jets) while its norm's hull
/// is loose against the norms at the halving points.
const NORM_SPLITS: usize = 4;

/// An upper bound of `max |B|` for the Bézier curve `c` (the square root of its norm's largest
/// Bernstein coefficient, [`bernstein_norm_sq_max`]), halved while that is further above the
/// larger of the norms at the piece's ends (`ends` at the curve's own) than half the allowed gap
/// of quantity `q` (`inv`: to a ratio) and above `floor`, `splits` deep; with the largest norm
/// seen at the ends.
#[allow(clippy::too_many_arguments)]
pub(super) fn norm_hull<const N: usize>(c: &[[f64; 3]; N], wb: &[[f64; N]; N], ends: [f64; 2], q: usize, inv: f64, floor: f64, splits: usize) -> (f64, f64) {
    let bound = bernstein_norm_sq_max(c, wb).sqrt();
    let end = ends[0].max(ends[1]);
    if splits == 0 || bound <= floor || (bound - end) * inv <= 0.5 * allowed_gap(q, bound * inv, end * inv) {
        return (bound, end);
    }
    let (left, right) = split(c, 0.5);
    let at_m = norm(&left[N - 1]);
    max2(norm_hull(&left, wb, [ends[0], at_m], q, inv, floor, splits - 1), norm_hull(&right, wb, [at_m, ends[1]], q, inv, floor, splits - 1))
}

/// The largest Bernstein coefficient (degree `2n`) of `|B(t)|²` for the Bézier curve of degree
/// `n = N - 1` with control points `c` (`wb`: [`WB`] or [`WB5`]): at least `max |B|²` on the
/// interval.
#[inline]
fn bernstein_norm_sq_max<const N: usize>(c: &[[f64; 3]; N], wb: &[[f64; N]; N]) -> f64 {
    let mut coef = [0.0; 11];
    for i in 0..N {
        for j in i..N {
            let w = if i == j { wb[i][j] } else { 2.0 * wb[i][j] };
            coef[i + j] += w * dot(&c[i], &c[j]);
        }
    }
    // The sum over i + j = k of C(3,i)C(3,j) is C(6,k), so the weights of each coefficient sum
    // to 1: the coefficients are averages of dot products.
    coef.iter().copied().fold(0.0, f64::max)
}

#[inline]
fn axpy(a: f64, x: &[f64; 3], y: &[f64; 3]) -> [f64; 3] {
    [y[0] + a * x[0], y[1] + a * x[1], y[2] + a * x[2]]
}

#[inline]
fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
fn norm(a: &[f64; 3]) -> f64 {
    dot(a, a).sqrt()
}
