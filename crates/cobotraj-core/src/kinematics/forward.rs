//! Forward and differential kinematics: the tool's pose and motion from joint states (FK, the
//! geometric Jacobian, `Jdot·qdot`, tool velocities and accelerations, the certification's hot
//! loop), and joint velocities from tool velocities (`J^+ v`). Batched joint data are flat
//! row-major slices of `N * p` values.

use nalgebra::{Matrix3, Matrix4, Matrix6xX, SMatrix, SVector, UnitQuaternion, Vector3};

use super::chain::ChainState;
use super::{quaternion_of, Robot, MAX_DOF};
use crate::error::{PlanError, Result};
use crate::path::Point;
use crate::tolerances::{PINV_RCOND, SINGULAR_COND};

impl Robot {
    /// Tool position (mm) at joint angles `q` (rad).
    pub fn fk_position(&self, q: &[f64]) -> Result<Point> {
        self.check_config("q", q)?;
        Ok(self.chain.forward(q).tool.p.into())
    }

    /// Tool pose (homogeneous 4×4) at `q`.
    pub fn fk_pose(&self, q: &[f64]) -> Result<Matrix4<f64>> {
        self.check_config("q", q)?;
        Ok(self.chain.forward(q).tool.to_matrix4())
    }

    /// Tool orientation (rotation matrix, base frame) at `q` (rad).
    pub fn fk_rotation(&self, q: &[f64]) -> Result<Matrix3<f64>> {
        self.check_config("q", q)?;
        Ok(self.chain.forward(q).tool.r)
    }

    /// Tool orientation (unit quaternion, base frame) at `q` (rad), by [`quaternion_of`].
    pub fn fk_orientation(&self, q: &[f64]) -> Result<UnitQuaternion<f64>> {
        Ok(quaternion_of(self.fk_rotation(q)?))
    }

    /// Tool positions of `N` configurations, `q` flat row-major `N × p`.
    pub fn fk_positions(&self, q: &[f64]) -> Result<Vec<Point>> {
        self.check_states("q", q)?;
        Ok(q.chunks_exact(self.dof())
            .map(|qi| self.chain.forward(qi).tool.p.into())
            .collect())
    }

    /// Tool poses of `N` configurations, `q` flat row-major `N × p`.
    pub fn fk_poses(&self, q: &[f64]) -> Result<Vec<Matrix4<f64>>> {
        self.check_states("q", q)?;
        Ok(q.chunks_exact(self.dof())
            .map(|qi| self.chain.forward(qi).tool.to_matrix4())
            .collect())
    }

    /// Geometric Jacobian at `q` (6 × p): rows 0-2 the tool point's linear velocity (mm/rad),
    /// rows 3-5 the angular velocity (rad/rad), in the world frame.
    pub fn jacobian(&self, q: &[f64]) -> Result<Matrix6xX<f64>> {
        self.check_config("q", q)?;
        let j = self.chain.forward(q).jacobian();
        Ok(j.columns(0, self.dof()).into_owned())
    }

    /// `Jdot · qd` at `(q, qd)` (mm/s², rad/s²), so that the tool's acceleration is
    /// `J qdd + Jdot qd`.
    pub fn jdot_qdot(&self, q: &[f64], qd: &[f64]) -> Result<[f64; 6]> {
        self.check_config("q", q)?;
        self.check_config("qd", qd)?;
        Ok(self.chain.forward(q).jdot_qdot(qd).into())
    }

    /// Condition number of the position Jacobian at `q` (for the paper arm: with the pitch held,
    /// the Jacobian [`Robot::joint_velocities`] inverts); `inf` at a singularity.
    pub fn condition_number(&self, q: &[f64]) -> Result<f64> {
        self.check_config("q", q)?;
        Ok(self.task_pinv(&self.chain.forward(q), &Vector3::zeros()).1)
    }
    /// Joint velocities (flat `N × p`, rad/s) giving the tool velocities `v_tool` (mm/s) at the
    /// configurations `q` (flat `N × p`): `qd = J^+ v`, the minimal-norm solution on the position
    /// rows; for the paper arm on the Jacobian with the pitch held (`qd2 + qd3 + qd4 = 0`).
    /// A configuration with condition number above [`SINGULAR_COND`] is a
    /// [`PlanError::Singularity`] unless `allow_singular`.
    pub fn joint_velocities(
        &self,
        q: &[f64],
        v_tool: &[Point],
        allow_singular: bool,
    ) -> Result<Vec<f64>> {
        let n_states = self.check_states("q", q)?;
        if v_tool.len() != n_states {
            return Err(PlanError::invalid(format!(
                "v_tool has {} rows, q has {n_states}",
                v_tool.len()
            )));
        }
        check_finite_rows("v_tool", v_tool)?;
        let n = self.dof();
        let mut out = Vec::with_capacity(q.len());
        for (i, (qi, v)) in q.chunks_exact(n).zip(v_tool).enumerate() {
            let (qd, cond) = self.task_pinv(&self.chain.forward(qi), &Vector3::from(*v));
            if cond > SINGULAR_COND && !allow_singular {
                return Err(PlanError::Singularity {
                    message: format!(
                        "state {i}: the position Jacobian's condition number {cond:.3e} exceeds \
                         {SINGULAR_COND:.0e}; joint velocities would be huge"
                    ),
                    index: i,
                    condition: cond,
                });
            }
            out.extend_from_slice(&qd[..n]);
        }
        Ok(out)
    }

    /// Tool twists `J qd` (`[vx, vy, vz]` mm/s, `[wx, wy, wz]` rad/s) of `N` joint states
    /// (`q`, `qd` flat `N × p`).
    pub fn tool_velocities(&self, q: &[f64], qd: &[f64]) -> Result<Vec<[f64; 6]>> {
        let n_states = self.check_states("q", q)?;
        self.check_same_states("qd", qd, n_states)?;
        let n = self.dof();
        Ok(q.chunks_exact(n)
            .zip(qd.chunks_exact(n))
            .map(|(qi, qdi)| self.chain.forward(qi).twist(qdi).into())
            .collect())
    }

    /// Tool accelerations `J qdd + Jdot qd` (mm/s², rad/s²) of `N` joint states (flat `N × p`).
    pub fn tool_accelerations(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<Vec<[f64; 6]>> {
        let n_states = self.check_states("q", q)?;
        self.check_same_states("qd", qd, n_states)?;
        self.check_same_states("qdd", qdd, n_states)?;
        let n = self.dof();
        Ok(q.chunks_exact(n)
            .zip(qd.chunks_exact(n))
            .zip(qdd.chunks_exact(n))
            .map(|((qi, qdi), qddi)| {
                let st = self.chain.forward(qi);
                (st.twist(qddi) + st.jdot_qdot(qdi)).into()
            })
            .collect())
    }

    /// The tool point's position (mm), linear velocity `J qd` (mm/s) and acceleration
    /// `J qdd + Jdot qd` (mm/s²) of `N` joint states (`q`, `qd`, `qdd` flat `N × p`) into
    /// `pos[..N]`, `vel[..N]`, `acc[..N]`:
    /// the linear rows of [`Self::tool_velocities`] and [`Self::tool_accelerations`] in one
    /// forward pass per state, for the certification's hot loop. For the paper's arm it is the
    /// closed form in cylindrical coordinates (no chain product; equal to the chain's to
    /// rounding).
    ///
    /// Not validating: the values are not checked finite (a non-finite input gives non-finite
    /// output). Panics if the slice lengths disagree (`q`, `qd`, `qdd` must have `N p` values
    /// with `N = pos.len() = vel.len() = acc.len()`).
    pub fn tool_motion_into(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        pos: &mut [[f64; 3]],
        vel: &mut [[f64; 3]],
        acc: &mut [[f64; 3]],
    ) {
        let n = self.dof();
        let m = vel.len();
        assert!(
            pos.len() == m && acc.len() == m && q.len() == m * n && qd.len() == m * n && qdd.len() == m * n,
            "tool_motion_into: {m} states need q, qd, qdd of {} values and acc of {m} rows, got {}, {}, {}, {}",
            m * n,
            q.len(),
            qd.len(),
            qdd.len(),
            acc.len()
        );
        let states = q.chunks_exact(n).zip(qd.chunks_exact(n)).zip(qdd.chunks_exact(n));
        let outputs = pos.iter_mut().zip(vel.iter_mut()).zip(acc.iter_mut());
        match &self.closed_form {
            Some(arm) => {
                for (((qi, qdi), qddi), ((x, v), a)) in states.zip(outputs) {
                    (*x, *v, *a) = arm.tool_motion(qi, qdi, qddi);
                }
            }
            None => {
                for (((qi, qdi), qddi), ((x, v), a)) in states.zip(outputs) {
                    let st = self.chain.forward(qi);
                    let (lv, la) = st.linear_motion(qdi, qddi);
                    *x = st.tool.p.into();
                    *v = lv.into();
                    *a = la.into();
                }
            }
        }
    }

    /// [`Self::tool_motion_into`] by the generic chain even for the paper's arm (the oracle
    /// of the closed form in the tests).
    #[cfg(test)]
    pub(crate) fn tool_motion_chain(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> ([f64; 3], [f64; 3]) {
        let (v, a) = self.chain.forward(q).linear_motion(qd, qdd);
        (v.into(), a.into())
    }
    /// `J_t^+ v` expanded to joint rates, and the condition number of `J_t`, the position task
    /// Jacobian: the 3 × p position rows, or for the paper arm the 3 × 3 matrix
    /// `[J_1, J_2 - J_4, J_3 - J_4]` of joint rates with `qd_4 = -qd_2 - qd_3` (pitch held).
    pub(super) fn task_pinv(&self, st: &ChainState, v: &Vector3<f64>) -> ([f64; MAX_DOF], f64) {
        let mut jt = SMatrix::<f64, 3, MAX_DOF>::zeros();
        let cols = if self.closed_form.is_some() {
            let c = |i: usize| st.column(i).fixed_rows::<3>(0).into_owned();
            jt.set_column(0, &c(0));
            jt.set_column(1, &(c(1) - c(3)));
            jt.set_column(2, &(c(2) - c(3)));
            3
        } else {
            for i in 0..st.n {
                jt.set_column(i, &st.column(i).fixed_rows::<3>(0));
            }
            st.n
        };
        let (u, cond) = pinv_apply(&jt, cols, v);
        let mut qd = [0.0; MAX_DOF];
        if self.closed_form.is_some() {
            qd[..4].copy_from_slice(&[u[0], u[1], u[2], -u[1] - u[2]]);
        } else {
            qd.copy_from_slice(u.as_slice());
        }
        (qd, cond)
    }
}

/// Condition number of the 3 × p position rows of the Jacobian (top `min(3, p)` singular values).
pub(super) fn position_condition(st: &ChainState) -> f64 {
    let mut jt = SMatrix::<f64, 3, MAX_DOF>::zeros();
    for i in 0..st.n {
        jt.set_column(i, &st.column(i).fixed_rows::<3>(0));
    }
    pinv_apply(&jt, st.n, &Vector3::zeros()).1
}

/// The condition number of the full 6 × n Jacobian with its angular rows times `l_char` (mm),
/// so that both kinds of rows are mm/rad: what a pose task inverts (`inf` when rank-deficient
/// or with fewer than 6 joints).
pub(super) fn pose_condition(st: &ChainState, l_char: f64) -> f64 {
    let mut j = st.jacobian();
    for r in 3..6 {
        for c in 0..st.n {
            j[(r, c)] *= l_char;
        }
    }
    let eig = (j * j.transpose()).symmetric_eigen();
    let (lo, hi) = eig.eigenvalues.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    match lo > 0.0 && st.n >= 6 {
        true => (hi / lo).sqrt(),
        false => f64::INFINITY,
    }
}

/// `J^+ v` for a 3 × `cols` matrix (columns beyond `cols` zero) via `J^T (J J^T)^+ v`, and the
/// condition number over its `min(3, cols)` singular values (`inf` when rank-deficient).
fn pinv_apply(
    j: &SMatrix<f64, 3, MAX_DOF>,
    cols: usize,
    v: &Vector3<f64>,
) -> (SVector<f64, MAX_DOF>, f64) {
    let eig = (j * j.transpose()).symmetric_eigen();
    let mut order = [0usize, 1, 2];
    order.sort_unstable_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let lam_max = eig.eigenvalues[order[0]].max(0.0);
    let lam_k = eig.eigenvalues[order[cols.min(3) - 1]].max(0.0);
    let cond = if lam_k > 0.0 {
        (lam_max / lam_k).sqrt()
    } else {
        f64::INFINITY
    };
    let cut = (PINV_RCOND * PINV_RCOND) * lam_max;
    let mut y = Vector3::zeros();
    for &k in &order {
        let lam = eig.eigenvalues[k];
        if lam > cut && lam > 0.0 {
            let u = eig.eigenvectors.column(k);
            y += u * (u.dot(v) / lam);
        }
    }
    (j.transpose() * y, cond)
}

/// Every row of `rows` finite, else `InvalidInput` naming the row (`name i`) and its axis.
pub(super) fn check_finite_rows(name: &str, rows: &[Point]) -> Result<()> {
    for (i, p) in rows.iter().enumerate() {
        if let Some(k) = p.iter().position(|v| !v.is_finite()) {
            return Err(PlanError::invalid_at(
                i,
                format!(
                    "{name} {i} has a non-finite coordinate {} = {}",
                    ["x", "y", "z"][k],
                    p[k]
                ),
            ));
        }
    }
    Ok(())
}
