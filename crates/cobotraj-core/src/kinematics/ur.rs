//! Closed-form IK of the UR family: six revolute joints whose axes 1, 2 and 3 (from 0) are
//! parallel and whose last two axes meet (Universal Robots' arms, and any chain built like
//! them, from a D-H table of either convention or a URDF). Up to 8 solutions per pose: two
//! shoulders, two wrists, two elbows.
//!
//! Solved from the chain's own geometry at `q = 0` (product of exponentials, Paden-Kahan
//! subproblems), so no D-H table needs to be recovered and no sign convention assumed: joint i
//! turns about the line through `o_i` along `w_i`, and the tool pose is
//! `g = E_0(q_0) ... E_5(q_5) M`, with `M` the tool frame at `q = 0`. With `n = w_1`:
//! 1. `p56`, where axes 4 and 5 meet, is moved by joints 0-3 only, and joints 1-3 turn about
//!    lines along `n`, so they keep `n · x` of any point: `n · E_0^-1 g M^-1 p56 = n · p56`
//!    gives `q_0` (two solutions).
//! 2. `W = R_0^T R_g R_M^T = R_123 R_4 R_5` and `R_123` keeps `n`, so
//!    `n · R_4 w_5 = n · W w_5` gives `q_4` (two), then `R_5 (W^T n) = R_4^T n` gives `q_5`.
//! 3. `R_123 = W R_5^T R_4^T` is a turn about `n` by `q_1 + s_2 q_2 + s_3 q_3` (`s_i = n · w_i`).
//! 4. `G = E_0^-1 g M^-1 E_5^-1 E_4^-1 = E_1 E_2 E_3` moves `o_3` (on axis 3, which `E_3` keeps)
//!    to `G o_3 = E_1 E_2 o_3`: its distance from `o_1` gives `q_2` (two: the elbows), then the
//!    direction `q_1`, then step 3 `q_3`.
//!
//! Where the wrist is singular (`W^T n` along `w_5`: axes 3 and 5 in line) only `q_3 + q_5` is
//! fixed, and `q_5` is kept at the previous point's value. The solutions are polished by the
//! damped least squares ([`super::dls`]) to the IK tolerance: the closed form picks the branch.

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

use super::chain::{Chain, Frame};

/// Axes closer to parallel than this (|w_a × w_b|) count as parallel.
const PARALLEL_TOL: f64 = 1e-6;
/// Axes 4 and 5 must pass within this distance (mm) of each other to count as meeting. The
/// closed form is then exact up to this much; the polish removes the rest.
const MEET_TOL_MM: f64 = 1e-4;
/// Least sine of the angle between axes that must not be parallel (0 and 1, 1 and 4, 4 and 5).
const CROSSING_MIN: f64 = 1e-3;
/// A trigonometric equation `A cos + B sin = c` with `|c| / hypot(A, B)` up to `1 + TANGENT_SLACK`
/// has its one (double) root: a pose at the edge of reach, off by rounding.
const TANGENT_SLACK: f64 = 1e-9;

/// The geometry of a UR-like chain at `q = 0`, in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UrArm {
    w: [Vector3<f64>; 6],
    o: [Vector3<f64>; 6],
    /// Where axes 4 and 5 meet.
    p56: Vector3<f64>,
    /// `M^-1`: the world in the tool frame at `q = 0`.
    m_inv: Frame,
    /// `n · w_2`, `n · w_3` (±1).
    s2: f64,
    s3: f64,
    /// A unit vector normal to `n`, to read the turn about `n`.
    t: Vector3<f64>,
}

impl UrArm {
    /// The closed form of `chain` if it is built like a UR (see the module's doc), else `None`.
    pub(crate) fn detect(chain: &Chain) -> Option<UrArm> {
        if chain.len() != 6 {
            return None;
        }
        let st = chain.forward(&[0.0; 6]);
        let w: [Vector3<f64>; 6] = std::array::from_fn(|i| st.axis[i].normalize());
        let o: [Vector3<f64>; 6] = std::array::from_fn(|i| st.origin[i]);
        let n = w[1];
        if w[2].cross(&n).norm() > PARALLEL_TOL || w[3].cross(&n).norm() > PARALLEL_TOL {
            return None;
        }
        if [w[0].cross(&n), w[4].cross(&n), w[4].cross(&w[5])].iter().any(|c| c.norm() < CROSSING_MIN) {
            return None;
        }
        let (p56, gap) = meeting_point(&o[4], &w[4], &o[5], &w[5]);
        // The elbow's two links, seen along n, must have a length.
        let flat = |v: Vector3<f64>| v - n * n.dot(&v);
        if gap > MEET_TOL_MM || flat(o[2] - o[1]).norm() < MEET_TOL_MM || flat(o[3] - o[2]).norm() < MEET_TOL_MM {
            return None;
        }
        let t = w[0].cross(&n).normalize();
        Some(UrArm { w, o, p56, m_inv: inverse(&st.tool), s2: n.dot(&w[2]).signum(), s3: n.dot(&w[3]).signum(), t })
    }

    /// `each` of the solutions (rad, each joint in `(-pi, pi]` before the caller's wrapping)
    /// that put the tool at `target`; `q5_singular` is `q_5` where the wrist is singular. No
    /// allocation: this runs at every planned point.
    pub(crate) fn for_each_solution(&self, target: &Frame, q5_singular: f64, mut each: impl FnMut([f64; 6])) {
        let (w, o, n) = (&self.w, &self.o, self.w[1]);
        let gm = target.compose(&self.m_inv);
        let x = gm.r * self.p56 + gm.p;
        // Step 1: n · Rot(w_0, -q_0)(x - o_0) = n · (p56 - o_0).
        let (a, b, c) = dot_turned(&n, &w[0], &(x - o[0]));
        for phi in trig_roots(a, b, n.dot(&(self.p56 - o[0])) - c).into_iter().flatten() {
            let q0 = -phi;
            let e0_inv = inverse(&turn_about(&w[0], &o[0], q0));
            let g0 = e0_inv.compose(&gm);
            let wm = g0.r;
            // Step 2.
            let (a, b, c) = dot_turned(&n, &w[4], &w[5]);
            for q4 in trig_roots(a, b, n.dot(&(wm * w[5])) - c).into_iter().flatten() {
                let r4 = rot(&w[4], q4);
                let q5 = turn_taking(&w[5], &(wm.transpose() * n), &(r4.transpose() * n)).unwrap_or(q5_singular);
                let r5 = rot(&w[5], q5);
                // Step 3.
                let r123 = wm * r5.transpose() * r4.transpose();
                let psi = n.dot(&self.t.cross(&(r123 * self.t))).atan2(self.t.dot(&(r123 * self.t)));
                // Step 4.
                let g = g0.compose(&inverse(&turn_about(&w[5], &o[5], q5))).compose(&inverse(&turn_about(&w[4], &o[4], q4)));
                let y = g.r * o[3] + g.p;
                let along = n.dot(&(y - o[1]));
                let reach2 = (y - o[1]).norm_squared() - along * along;
                let flat = |v: Vector3<f64>| v - n * n.dot(&v);
                let (u, v) = (flat(o[3] - o[2]), flat(o[1] - o[2]));
                // |Rot(q_2) u - v|^2 = reach2, i.e. v · Rot(w_2, q_2) u = (|u|^2 + |v|^2 - reach2) / 2.
                let (a, b, c) = dot_turned(&v, &w[2], &u);
                for q2 in trig_roots(a, b, 0.5 * (u.norm_squared() + v.norm_squared() - reach2) - c).into_iter().flatten() {
                    let elbow = o[2] + rot(&w[2], q2) * (o[3] - o[2]);
                    let Some(q1) = turn_taking(&w[1], &(elbow - o[1]), &(y - o[1])) else {
                        continue;
                    };
                    let q3 = self.s3 * (psi - q1 - self.s2 * q2);
                    each([q0, q1, q2, q3, q4, q5].map(wrap_pi));
                }
            }
        }
    }
}

impl UrArm {
    /// The solution nearest `prev` (Euclidean, rad) with every joint inside `[lo, hi]`, each
    /// joint taken at its turn nearest `prev` (or one turn off, to fit the range); `None` if no
    /// solution fits.
    pub(crate) fn nearest(&self, target: &Frame, prev: &[f64], lo: &[f64], hi: &[f64]) -> Option<[f64; 6]> {
        let place = |j: usize, theta: f64| {
            let mut t = prev[j] + wrap_pi(theta - prev[j]);
            if t > hi[j] {
                t -= std::f64::consts::TAU;
            } else if t < lo[j] {
                t += std::f64::consts::TAU;
            }
            (lo[j] <= t && t <= hi[j]).then_some(t)
        };
        let dist = |q: &[f64; 6]| q.iter().zip(prev).map(|(a, b)| (a - b) * (a - b)).sum::<f64>();
        let mut best: Option<([f64; 6], f64)> = None;
        self.for_each_solution(target, prev[5], |s| {
            let mut q = [0.0; 6];
            for j in 0..6 {
                match place(j, s[j]) {
                    Some(t) => q[j] = t,
                    None => return,
                }
            }
            let d = dist(&q);
            if best.is_none_or(|(_, bd)| d < bd) {
                best = Some((q, d));
            }
        });
        best.map(|(q, _)| q)
    }
}

/// `a · Rot(w, theta) b = A cos(theta) + B sin(theta) + C` (Rodrigues; `w` a unit vector).
fn dot_turned(a: &Vector3<f64>, w: &Vector3<f64>, b: &Vector3<f64>) -> (f64, f64, f64) {
    let c = a.dot(w) * w.dot(b);
    (a.dot(b) - c, a.dot(&w.cross(b)), c)
}

/// The roots of `a cos(theta) + b sin(theta) = c`: none, or two (equal at a tangent).
fn trig_roots(a: f64, b: f64, c: f64) -> Option<[f64; 2]> {
    let r = a.hypot(b);
    if r == 0.0 || c.abs() > r * (1.0 + TANGENT_SLACK) {
        return None;
    }
    let base = b.atan2(a);
    let d = (c / r).clamp(-1.0, 1.0).acos();
    Some([base + d, base - d])
}

/// The turn about `w` taking `u` to `v` (both seen along `w`); `None` where `u` is along `w`.
fn turn_taking(w: &Vector3<f64>, u: &Vector3<f64>, v: &Vector3<f64>) -> Option<f64> {
    let (uf, vf) = (u - w * w.dot(u), v - w * w.dot(v));
    if uf.norm() <= 1e-9 * u.norm().max(1.0) {
        return None;
    }
    Some(w.dot(&uf.cross(&vf)).atan2(uf.dot(&vf)))
}

fn rot(w: &Vector3<f64>, theta: f64) -> Matrix3<f64> {
    *Rotation3::from_axis_angle(&Unit::new_unchecked(*w), theta).matrix()
}

/// The rigid turn by `theta` about the line through `o` along `w`.
fn turn_about(w: &Vector3<f64>, o: &Vector3<f64>, theta: f64) -> Frame {
    let r = rot(w, theta);
    Frame { r, p: o - r * o }
}

fn inverse(f: &Frame) -> Frame {
    let rt = f.r.transpose();
    Frame { r: rt, p: -(rt * f.p) }
}

/// The midpoint of the shortest segment between two lines (not parallel), and its length.
fn meeting_point(oa: &Vector3<f64>, wa: &Vector3<f64>, ob: &Vector3<f64>, wb: &Vector3<f64>) -> (Vector3<f64>, f64) {
    let d = ob - oa;
    let k = wa.dot(wb);
    let den = 1.0 - k * k;
    let sa = (wa.dot(&d) - k * wb.dot(&d)) / den;
    let sb = (k * wa.dot(&d) - wb.dot(&d)) / den;
    let (pa, pb) = (oa + wa * sa, ob + wb * sb);
    ((pa + pb) * 0.5, (pa - pb).norm())
}

fn wrap_pi(a: f64) -> f64 {
    let r = a.rem_euclid(std::f64::consts::TAU);
    if r > std::f64::consts::PI {
        r - std::f64::consts::TAU
    } else {
        r
    }
}
