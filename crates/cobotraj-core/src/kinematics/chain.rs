//! The serial chain's forward pass: D-H link transforms (standard and modified), joint axes,
//! the tool frame, the geometric Jacobian and `Jdot·qdot`. Everything lives in fixed-size stack
//! buffers (at most [`MAX_DOF`] joints) so that the per-point loops never allocate.

use nalgebra::{Isometry3, Matrix3, Matrix4, SMatrix, Vector3, Vector6};

use super::{Convention, DhLink, MAX_DOF};

/// A rigid transform as a rotation matrix and a translation (mm). Cheaper to compose than
/// `Isometry3`'s quaternion form in the link-by-link products.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Frame {
    pub r: Matrix3<f64>,
    pub p: Vector3<f64>,
}

impl Frame {
    pub(crate) fn identity() -> Self {
        Frame {
            r: Matrix3::identity(),
            p: Vector3::zeros(),
        }
    }

    pub(crate) fn from_isometry(iso: &Isometry3<f64>) -> Self {
        Frame {
            r: *iso.rotation.to_rotation_matrix().matrix(),
            p: iso.translation.vector,
        }
    }

    /// `self * other`.
    #[inline]
    pub(crate) fn compose(&self, other: &Frame) -> Frame {
        Frame {
            r: self.r * other.r,
            p: self.p + self.r * other.p,
        }
    }

    pub(crate) fn to_matrix4(self) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.r);
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.p);
        m
    }
}

/// A D-H row with `cos alpha`, `sin alpha` precomputed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LinkConst {
    a: f64,
    d: f64,
    ca: f64,
    sa: f64,
    offset: f64,
}

impl LinkConst {
    pub(crate) fn new(l: &DhLink) -> Self {
        let (sa, ca) = l.alpha_rad.sin_cos();
        LinkConst {
            a: l.a_mm,
            d: l.d_mm,
            ca,
            sa,
            offset: l.offset_rad,
        }
    }

    /// `(a, d)` (mm).
    #[inline]
    pub(crate) fn a_d(&self) -> (f64, f64) {
        (self.a, self.d)
    }

    /// `(cos alpha, sin alpha)`.
    #[inline]
    pub(crate) fn cos_sin_alpha(&self) -> (f64, f64) {
        (self.ca, self.sa)
    }

    /// The joint angle's offset (rad).
    #[inline]
    pub(crate) fn offset(&self) -> f64 {
        self.offset
    }

    /// The link transform for joint angle `q` (the row's offset is added here).
    /// Standard: `RotZ(theta) TransZ(d) TransX(a) RotX(alpha)`;
    /// modified (Craig): `RotX(alpha_(i-1)) TransX(a_(i-1)) RotZ(theta_i) TransZ(d_i)`.
    #[inline]
    fn transform(&self, convention: Convention, q: f64) -> Frame {
        let (st, ct) = (q + self.offset).sin_cos();
        let (ca, sa) = (self.ca, self.sa);
        match convention {
            Convention::Standard => Frame {
                r: Matrix3::new(ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca),
                p: Vector3::new(self.a * ct, self.a * st, self.d),
            },
            Convention::Modified => Frame {
                r: Matrix3::new(ct, -st, 0.0, st * ca, ct * ca, -sa, st * sa, ct * sa, ca),
                p: Vector3::new(self.a, -sa * self.d, ca * self.d),
            },
        }
    }
}

/// The result of one forward pass: for every joint its axis (unit vector) and a point on it,
/// and the tool frame, all in the world (base) frame.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ChainState {
    pub n: usize,
    pub axis: [Vector3<f64>; MAX_DOF],
    pub origin: [Vector3<f64>; MAX_DOF],
    pub tool: Frame,
}

/// The links of a chain: a D-H table, or (a robot from a URDF) for every joint the fixed frame
/// that follows its turn. Either way joint i turns about the z axis of the frame before it.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Links {
    Dh(Convention, Vec<LinkConst>),
    /// `after[i]`: from joint i's frame, turned by `q_i` about its z axis, to the next joint's
    /// frame (the last: to the frame the tool is given in).
    Axes(Vec<Frame>),
}

/// The geometry of a chain, precomputed for the forward pass.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Chain {
    pub links: Links,
    pub base: Frame,
    pub tool: Frame,
}

/// `RotZ(q) f`.
#[inline]
pub(crate) fn turn_then(q: f64, f: &Frame) -> Frame {
    let (s, c) = q.sin_cos();
    let rows = |m: &Matrix3<f64>| Matrix3::from_fn(|r, k| match r {
        0 => c * m[(0, k)] - s * m[(1, k)],
        1 => s * m[(0, k)] + c * m[(1, k)],
        _ => m[(2, k)],
    });
    Frame {
        r: rows(&f.r),
        p: Vector3::new(c * f.p.x - s * f.p.y, s * f.p.x + c * f.p.y, f.p.z),
    }
}

impl Chain {
    /// Number of joints.
    pub(crate) fn len(&self) -> usize {
        match &self.links {
            Links::Dh(_, links) => links.len(),
            Links::Axes(after) => after.len(),
        }
    }

    /// Forward pass at `q` (`q.len()` = number of joints, checked by the caller).
    ///
    /// Standard D-H and axes: joint i turns about `z_(i-1)`, so its axis is read *before* link
    /// i's transform; modified D-H: joint i turns about `z_i`, read *after*.
    pub(crate) fn forward(&self, q: &[f64]) -> ChainState {
        let mut st = ChainState {
            n: self.len(),
            axis: [Vector3::zeros(); MAX_DOF],
            origin: [Vector3::zeros(); MAX_DOF],
            tool: Frame::identity(),
        };
        let mut t = self.base;
        match &self.links {
            Links::Dh(convention, links) => {
                for (i, (link, &qi)) in links.iter().zip(q).enumerate() {
                    if *convention == Convention::Standard {
                        st.axis[i] = t.r.column(2).into_owned();
                        st.origin[i] = t.p;
                    }
                    t = t.compose(&link.transform(*convention, qi));
                    if *convention == Convention::Modified {
                        st.axis[i] = t.r.column(2).into_owned();
                        st.origin[i] = t.p;
                    }
                }
            }
            Links::Axes(after) => {
                for (i, (f, &qi)) in after.iter().zip(q).enumerate() {
                    st.axis[i] = t.r.column(2).into_owned();
                    st.origin[i] = t.p;
                    t = t.compose(&turn_then(qi, f));
                }
            }
        }
        st.tool = t.compose(&self.tool);
        st
    }
}

impl ChainState {
    /// Column `i` of the geometric Jacobian: `[z_i × (p - o_i); z_i]` (revolute joint).
    #[inline]
    pub(crate) fn column(&self, i: usize) -> Vector6<f64> {
        let z = self.axis[i];
        let v = z.cross(&(self.tool.p - self.origin[i]));
        Vector6::new(v.x, v.y, v.z, z.x, z.y, z.z)
    }

    /// The geometric Jacobian, rows `[v; omega]`, columns beyond `n` zero.
    pub(crate) fn jacobian(&self) -> SMatrix<f64, 6, MAX_DOF> {
        let mut j = SMatrix::<f64, 6, MAX_DOF>::zeros();
        for i in 0..self.n {
            j.set_column(i, &self.column(i));
        }
        j
    }

    /// `J qd` (tool twist: mm/s, rad/s).
    pub(crate) fn twist(&self, qd: &[f64]) -> Vector6<f64> {
        (0..self.n).fold(Vector6::zeros(), |acc, i| acc + self.column(i) * qd[i])
    }

    /// `Jdot(q, qd) · qd`, so that the tool's acceleration is `J qdd + Jdot qd`.
    ///
    /// Body `k` (after joints 0..=k) turns at `w_k = sum_(j<=k) qd_j z_j`. The axis of joint i is
    /// fixed in body i-1, so `dz_i/dt = w_(i-1) × z_i`; its point `o_i` is fixed in body i-1 as
    /// is `o_(i-1)` (on joint i-1's axis), so `do_i/dt = do_(i-1)/dt + w_(i-1) × (o_i - o_(i-1))`,
    /// and `do_0/dt = 0` (joint 0's axis is fixed to the base in both conventions). Differentiating
    /// the column `[z_i × (p - o_i); z_i]` gives
    /// `[dz_i × (p - o_i) + z_i × (dp - do_i); dz_i]`, with `dp` the tool's linear velocity.
    pub(crate) fn jdot_qdot(&self, qd: &[f64]) -> Vector6<f64> {
        let n = self.n;
        let mut dz = [Vector3::zeros(); MAX_DOF];
        let mut dorig = [Vector3::zeros(); MAX_DOF];
        let mut w = Vector3::zeros();
        for i in 0..n {
            if i > 0 {
                dorig[i] = dorig[i - 1] + w.cross(&(self.origin[i] - self.origin[i - 1]));
            }
            dz[i] = w.cross(&self.axis[i]);
            w += self.axis[i] * qd[i];
        }
        let p = self.tool.p;
        let dp = self.twist(qd).fixed_rows::<3>(0).into_owned();
        let mut out = Vector6::zeros();
        for i in 0..n {
            let lin = dz[i].cross(&(p - self.origin[i])) + self.axis[i].cross(&(dp - dorig[i]));
            out += Vector6::new(lin.x, lin.y, lin.z, dz[i].x, dz[i].y, dz[i].z) * qd[i];
        }
        out
    }

    /// The tool point's linear velocity `J qd` and acceleration `J qdd + Jdot qd` (mm/s,
    /// mm/s²) in one pass over the joints: the linear rows of [`Self::twist`] and
    /// `twist(qdd) + jdot_qdot(qd)` without the angular rows or a second `twist`.
    #[inline]
    pub(crate) fn linear_motion(&self, qd: &[f64], qdd: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
        let n = self.n;
        let p = self.tool.p;
        let mut lever = [Vector3::zeros(); MAX_DOF];
        let mut v = Vector3::zeros();
        let mut a = Vector3::zeros();
        for i in 0..n {
            lever[i] = p - self.origin[i];
            let col = self.axis[i].cross(&lever[i]);
            v += col * qd[i];
            a += col * qdd[i];
        }
        // Jdot qd, as in `jdot_qdot`, linear rows only.
        let mut w = Vector3::zeros();
        let mut dorig = Vector3::zeros();
        for i in 0..n {
            if i > 0 {
                dorig += w.cross(&(self.origin[i] - self.origin[i - 1]));
            }
            let dz = w.cross(&self.axis[i]);
            a += (dz.cross(&lever[i]) + self.axis[i].cross(&(v - dorig))) * qd[i];
            w += self.axis[i] * qd[i];
        }
        (v, a)
    }
}
