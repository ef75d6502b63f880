//! Jets of the tool point: its position and time derivatives up to order 4 along a joint
//! trajectory, exactly (no finite difference), for the certificate's enclosures; and the
//! configuration-free bound `R` that turns bounds of the joint derivatives into bounds of the
//! tool's (`docs/pages/certificate.md`).
//!
//! The tool point is carried from the last link inwards: in link `i`'s frame it is `x_i`, and
//! `x_(i-1) = T_i(theta_i) x_i` is a constant rigid map and a rotation about `z` by
//! `theta_i(t)`. A rotation about `z` is a complex product on `(x, y)`: with
//! `E(t) = e^(i theta(t))`, `(x + i y)' = E (u + i v)`, and every derivative follows by Leibniz,
//! `(E U)^(k) = sum_j C(k, j) E^(j) U^(k-j)`, with `E^(k+1) = i sum_j C(k, j) theta^(j+1) E^(k-j)`.
//! The constant maps act on each order alone (the translation on order 0 only).

use super::chain::{Chain, Frame, LinkConst, Links};
use super::{Convention, Robot};

/// Orders in a jet: 0 (position) to 4 (snap).
pub const JET_LEN: usize = 5;

/// `C(k, j)` for `k, j < JET_LEN`.
const BINOM: [[f64; JET_LEN]; JET_LEN] = [
    [1.0, 0.0, 0.0, 0.0, 0.0],
    [1.0, 1.0, 0.0, 0.0, 0.0],
    [1.0, 2.0, 1.0, 0.0, 0.0],
    [1.0, 3.0, 3.0, 1.0, 0.0],
    [1.0, 4.0, 6.0, 4.0, 1.0],
];

/// A jet of points: `x[k]` is the `k`-th time derivative (mm/s^k).
pub type PointJet = [[f64; 3]; JET_LEN];

/// `E^(0..N)` of `E = e^(i theta)` from the jet of `theta`, as `(re, im)` pairs.
#[inline(always)]
fn phase_jet<const N: usize>(theta: &[f64; JET_LEN]) -> [[f64; 2]; JET_LEN] {
    let mut e = [[0.0; 2]; JET_LEN];
    let (s, c) = theta[0].sin_cos();
    e[0] = [c, s];
    for k in 0..N - 1 {
        // E^(k+1) = i sum_j C(k, j) theta^(j+1) E^(k-j)
        let (mut re, mut im) = (0.0, 0.0);
        for j in 0..=k {
            let w = BINOM[k][j] * theta[j + 1];
            re += w * e[k - j][0];
            im += w * e[k - j][1];
        }
        e[k + 1] = [-im, re];
    }
    e
}

/// The jet of `RotZ(theta(t)) x(t)`, orders `0..N`.
#[inline(always)]
fn rotate_z<const N: usize>(e: &[[f64; 2]; JET_LEN], x: &PointJet) -> PointJet {
    let mut out = [[0.0; 3]; JET_LEN];
    for k in 0..N {
        let (mut re, mut im) = (0.0, 0.0);
        for j in 0..=k {
            let w = BINOM[k][j];
            let (er, ei) = (e[j][0], e[j][1]);
            let (ur, ui) = (x[k - j][0], x[k - j][1]);
            re += w * (er * ur - ei * ui);
            im += w * (er * ui + ei * ur);
        }
        out[k] = [re, im, x[k][2]];
    }
    out
}

/// `RotX(alpha) x` on orders `0..N`.
#[inline(always)]
fn rotate_x<const N: usize>(l: &LinkConst, x: &mut PointJet) {
    let (ca, sa) = l.cos_sin_alpha();
    for v in x.iter_mut().take(N) {
        let (y, z) = (v[1], v[2]);
        v[1] = ca * y - sa * z;
        v[2] = sa * y + ca * z;
    }
}

/// A rigid map on a jet: the rotation on orders `0..N`, the translation on order 0 of a point.
#[inline(always)]
fn rigid<const N: usize, const POINT: bool>(f: &Frame, x: &mut PointJet) {
    for (k, v) in x.iter_mut().take(N).enumerate() {
        let r = f.r * nalgebra::Vector3::new(v[0], v[1], v[2]);
        let r = if POINT && k == 0 { r + f.p } else { r };
        *v = [r.x, r.y, r.z];
    }
}

impl Chain {
    /// The tool point's jet up to `order` (≤ 4) from the joints' jets `q[j][r]`, the `r`-th
    /// time derivative of joint `j` (rad/s^r); entries above `order` are left 0.
    pub(crate) fn tool_jet(&self, q: &[[f64; JET_LEN]], order: usize) -> PointJet {
        let x0 = [self.tool.p.x, self.tool.p.y, self.tool.p.z];
        // The orders as a constant, so that the short loops unroll.
        match order {
            0 => self.carry::<1, true>(q, x0),
            1 => self.carry::<2, true>(q, x0),
            2 => self.carry::<3, true>(q, x0),
            3 => self.carry::<4, true>(q, x0),
            _ => self.carry::<5, true>(q, x0),
        }
    }

    /// The jets of the tool frame's three axes (the columns of its rotation, unit vectors) up
    /// to order 3: the same maps as the tool point's, without the translations (a free vector
    /// only turns).
    pub(crate) fn axes_jet(&self, q: &[[f64; JET_LEN]]) -> [PointJet; 3] {
        let r = &self.tool.r;
        std::array::from_fn(|a| self.carry::<4, false>(q, [r[(0, a)], r[(1, a)], r[(2, a)]]))
    }

    /// The jet of a point (`POINT`) or free vector held in the tool frame as `x0`, carried
    /// from the last link to the base.
    fn carry<const N: usize, const POINT: bool>(&self, q: &[[f64; JET_LEN]], x0: [f64; 3]) -> PointJet {
        let mut x = [[0.0; 3]; JET_LEN];
        x[0] = x0;
        match &self.links {
            Links::Dh(convention, links) => {
                for (l, qj) in links.iter().zip(q).rev() {
                    let mut theta = *qj;
                    theta[0] += l.offset();
                    let e = phase_jet::<N>(&theta);
                    let (a, d) = if POINT { l.a_d() } else { (0.0, 0.0) };
                    match convention {
                        // RotZ(theta) TransZ(d) TransX(a) RotX(alpha)
                        Convention::Standard => {
                            rotate_x::<N>(l, &mut x);
                            x[0][0] += a;
                            x[0][2] += d;
                            x = rotate_z::<N>(&e, &x);
                        }
                        // RotX(alpha) TransX(a) RotZ(theta) TransZ(d)
                        Convention::Modified => {
                            x[0][2] += d;
                            x = rotate_z::<N>(&e, &x);
                            x[0][0] += a;
                            rotate_x::<N>(l, &mut x);
                        }
                    }
                }
            }
            // RotZ(q_i) after_i
            Links::Axes(after) => {
                for (f, qj) in after.iter().zip(q).rev() {
                    rigid::<N, POINT>(f, &mut x);
                    x = rotate_z::<N>(&phase_jet::<N>(qj), &x);
                }
            }
        }
        rigid::<N, POINT>(&self.base, &mut x);
        x
    }

    /// An upper bound `R` (mm) of the distance of the tool point from any joint's axis, in any
    /// configuration: every partial derivative of the tool point in the joint angles, of any
    /// order, is a nested cross product of unit axes with the lever from the last differentiated
    /// joint's axis, so its norm is at most `R`. Standard D-H: joint `i` turns about `z_(i-1)`,
    /// from which link `i` moves the point by `a_i` across the axis and `d_i` along it, then by
    /// at most `sqrt(a_k^2 + d_k^2)` per later link and `|tool|`; modified: joint `i` turns
    /// about `z_i` after its own `a`, `d`; axes: by at most `|after_k|` per link from joint
    /// `i`'s on. The largest is the first joint's.
    pub(crate) fn reach_bound(&self) -> f64 {
        let tool = self.tool.p.norm();
        match &self.links {
            Links::Dh(convention, links) => {
                let later: f64 = links.iter().skip(1).map(|l| l.a_d().0.hypot(l.a_d().1)).sum();
                let first = links.first().map_or(0.0, |l| match convention {
                    Convention::Standard => l.a_d().0.abs(),
                    Convention::Modified => 0.0,
                });
                first + later + tool
            }
            Links::Axes(after) => after.iter().map(|f| f.p.norm()).sum::<f64>() + tool,
        }
    }

    /// An upper bound (mm) of the tool point's distance from the base frame's origin: the sum
    /// of the link translations and the tool offset.
    pub(crate) fn max_reach(&self) -> f64 {
        let links: f64 = match &self.links {
            Links::Dh(_, links) => links.iter().map(|l| l.a_d().0.hypot(l.a_d().1)).sum(),
            Links::Axes(after) => after.iter().map(|f| f.p.norm()).sum(),
        };
        links + self.tool.p.norm()
    }
}

/// The complete Bell polynomials `B_0..B_(N-1)` of `s_1..s_(N-1)` (`s[0]` unused):
/// `B_(n+1) = sum_i C(n, i) B_(n-i) s_(i+1)`. With `s_r` bounds of the joints' `|q^(r)|_1`,
/// `R B_n` bounds `|p^(n)|` (Faà di Bruno).
pub fn bell<const N: usize>(s: &[f64; N]) -> [f64; N] {
    let mut b = [0.0; N];
    b[0] = 1.0;
    for n in 0..N - 1 {
        let mut c = 1.0; // C(n, i)
        let mut sum = 0.0;
        for i in 0..=n {
            sum += c * b[n - i] * s[i + 1];
            c = c * (n - i) as f64 / (i + 1) as f64;
        }
        b[n + 1] = sum;
    }
    b
}

impl Robot {
    /// The tool point's position and time derivatives up to `order` (≤ 4: mm, mm/s, mm/s²,
    /// mm/s³, mm/s⁴) from the joints' derivatives `q[j][r]` (rad/s^r, `r ≤ order`), exact to
    /// rounding. Panics if `q` has fewer rows than joints or `order > 4`.
    pub fn tool_jet(&self, q: &[[f64; JET_LEN]], order: usize) -> PointJet {
        assert!(q.len() >= self.dof() && order < JET_LEN, "tool_jet: {} joint jets of order {order}", q.len());
        self.chain.tool_jet(&q[..self.dof()], order)
    }

    /// The tool frame's axes (its rotation's columns) and their time derivatives up to order 3
    /// from the joints' derivatives `q[j][r]` (rad/s^r, `r ≤ 3`), exact to rounding: what the
    /// tool's angular velocity and its derivatives come from ([`angular_jet`]). Panics if `q`
    /// has fewer rows than joints.
    pub fn axes_jet(&self, q: &[[f64; JET_LEN]]) -> [PointJet; 3] {
        assert!(q.len() >= self.dof(), "axes_jet: {} joint jets", q.len());
        self.chain.axes_jet(&q[..self.dof()])
    }

    /// [`Chain::reach_bound`]: mm, configuration-free.
    pub fn reach_bound(&self) -> f64 {
        self.chain.reach_bound()
    }
}

/// The tool's angular velocity `w` (rad/s, in the base frame) and its first two derivatives
/// from the jets of the frame's axes `c_a` ([`Robot::axes_jet`]): with `W = R' R^T` skew,
/// `w = 1/2 sum_a c_a x c_a'`, and by Leibniz
/// `w^(m) = 1/2 sum_a sum_i C(m, i) c_a^(m-i) x c_a^(i+1)`.
pub fn angular_jet(axes: &[PointJet; 3]) -> [[f64; 3]; 3] {
    let mut w = [[0.0; 3]; 3];
    for (m, wm) in w.iter_mut().enumerate() {
        for c in axes {
            for i in 0..=m {
                let (u, v) = (&c[m - i], &c[i + 1]);
                let f = 0.5 * BINOM[m][i];
                wm[0] += f * (u[1] * v[2] - u[2] * v[1]);
                wm[1] += f * (u[2] * v[0] - u[0] * v[2]);
                wm[2] += f * (u[0] * v[1] - u[1] * v[0]);
            }
        }
    }
    w
}

/// An upper bound of `|w^(m)|` over a span from the Bell bounds `bell` of the joints
/// ([`bell`]): every axis is a unit vector the joints turn, so `|c_a^(j)| <= B_j` (the reach
/// bound's argument with a lever of 1), and the sum above gives
/// `3/2 sum_i C(m, i) B_(m-i) B_(i+1)`; `m <= 6`.
pub fn angular_bound<const N: usize>(bell: &[f64; N], m: usize) -> f64 {
    let mut c = 1.0; // C(m, i)
    let mut sum = 0.0;
    for i in 0..=m {
        sum += c * bell[m - i] * bell[i + 1];
        c = c * (m - i) as f64 / (i + 1) as f64;
    }
    1.5 * sum
}
