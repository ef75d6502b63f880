//! The tool's orientation along a pose path: the checks of the caller's quaternions and
//! rotation matrices, and the orientation of every planned point.
//!
//! ```text
//!  quaternions (x, y, z, w) ─► finite, norm within QUAT_NORM_TOL of 1 ─► normalised, sign kept
//!  or rotation matrices     ─► orthonormal, det +1 (within the same)  ─►  continuous (q . q_prev >= 0)
//!  ─► planned point on input segment i at fraction u of its length: exp(u w_i) Q_i (slerp)
//! ```
//! Between two input points the orientation turns on the geodesic (slerp) from one to the
//! next in proportion to the distance along the segment: the same path parameter as the
//! position. `q` and `-q` are one rotation; each quaternion takes the sign nearer the one
//! before, so that the slerp takes the short way and never flips the wrist. The certificate
//! holds the tool to these orientations ([`crate::certify::OrientationCorridor`]).

use nalgebra::{Matrix3, Quaternion, UnitQuaternion};

use crate::error::{PlanError, Result};
use crate::kinematics::quaternion_of;
use crate::tolerances::QUAT_NORM_TOL;

/// A unit quaternion as the caller gives it: `[x, y, z, w]` (scalar last, as in ROS
/// `geometry_msgs/Quaternion`, scipy's `Rotation.as_quat()` and Pinocchio's `XYZQUAT`).
pub type Quat = [f64; 4];

/// The caller's quaternions, one per point, as unit quaternions with continuous signs.
/// Errors name the point: a non-finite component, a norm further than [`QUAT_NORM_TOL`] from 1.
pub fn check_quaternions(quats: &[Quat]) -> Result<Vec<UnitQuaternion<f64>>> {
    const NAMES: [&str; 4] = ["qx", "qy", "qz", "qw"];
    let mut out: Vec<UnitQuaternion<f64>> = Vec::with_capacity(quats.len());
    for (i, q) in quats.iter().enumerate() {
        if let Some(k) = q.iter().position(|c| !c.is_finite()) {
            return Err(PlanError::invalid_at(i, format!("point {i}'s orientation has a non-finite component {} = {}", NAMES[k], q[k])));
        }
        let raw = Quaternion::new(q[3], q[0], q[1], q[2]);
        let norm = raw.norm();
        if (norm - 1.0).abs() > QUAT_NORM_TOL {
            return Err(PlanError::invalid_at(
                i,
                format!("point {i}'s quaternion has norm {norm:.9}: give a unit quaternion (norm within {QUAT_NORM_TOL:e} of 1), in the order x, y, z, w"),
            ));
        }
        let mut u = UnitQuaternion::new_normalize(raw);
        if out.last().is_some_and(|p| p.coords.dot(&u.coords) < 0.0) {
            u = UnitQuaternion::new_unchecked(-u.into_inner());
        }
        out.push(u);
    }
    Ok(out)
}

/// Rotation matrices (row-major 3 × 3, one per point) as quaternions `[x, y, z, w]`. Errors
/// name the point: a non-finite entry, or a matrix further than [`QUAT_NORM_TOL`] from a
/// rotation (`R^T R = I` entrywise, `det R = +1`).
pub fn quaternions_from_matrices(rotations: &[[f64; 9]]) -> Result<Vec<Quat>> {
    rotations
        .iter()
        .enumerate()
        .map(|(i, m)| {
            if m.iter().any(|v| !v.is_finite()) {
                return Err(PlanError::invalid_at(i, format!("point {i}'s rotation matrix has a non-finite entry")));
            }
            let r = Matrix3::from_row_slice(m);
            let off = (r.transpose() * r - Matrix3::identity()).abs().max();
            let det = r.determinant();
            if off > QUAT_NORM_TOL || (det - 1.0).abs() > QUAT_NORM_TOL {
                return Err(PlanError::invalid_at(
                    i,
                    format!("point {i}'s matrix is not a rotation: |R^T R - I| = {off:.3e}, det R = {det:.9} (within {QUAT_NORM_TOL:e} of I and 1)"),
                ));
            }
            let q = quaternion_of(r);
            Ok([q.i, q.j, q.k, q.w])
        })
        .collect()
}

/// The orientation at fraction `u` (0..=1) of the way from `a` to `b` on the geodesic:
/// `exp(u w) a`, `w` the rotation vector from `a` to `b` in the base frame (slerp).
pub fn slerp(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, u: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_scaled_axis((b * a.inverse()).scaled_axis() * u) * a
}

/// The orientation of every planned point: on the input segment from `a` to `b` (input
/// indices) at the fraction of its length the point is along it. `input_to_planned` maps the
/// input points to planned points, `lengths` are the planned segments' lengths.
pub fn planned_orientations(
    rotations: &[UnitQuaternion<f64>],
    input_to_planned: &[usize],
    lengths: &[f64],
) -> Vec<UnitQuaternion<f64>> {
    let n = lengths.len() + 1;
    let mut out = Vec::with_capacity(n);
    for (i, w) in input_to_planned.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        if b == a {
            continue;
        }
        let total: f64 = lengths[a..b].iter().sum();
        let mut along = 0.0;
        for k in a..b {
            out.push(slerp(&rotations[i], &rotations[i + 1], along / total));
            along += lengths[k];
        }
    }
    out.push(*rotations.last().expect("a path has points"));
    debug_assert_eq!(out.len(), n);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn signs_are_made_continuous_and_norms_checked() {
        let q = check_quaternions(&[[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, -0.1, -0.995]]).unwrap_err();
        assert_eq!(q.index(), Some(1), "{q}");
        let n = (0.1f64 * 0.1 + 0.995 * 0.995).sqrt();
        let q = check_quaternions(&[[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, -0.1 / n, -0.995 / n]]).unwrap();
        assert!(q[1].w > 0.0 && q[1].k > 0.0, "{:?}", q[1]);
        let e = check_quaternions(&[[0.0, 0.0, f64::NAN, 1.0]]).unwrap_err();
        assert!(e.message().contains("qz") && e.index() == Some(0), "{e}");
    }

    #[test]
    fn slerp_turns_at_a_constant_rate_about_one_axis() {
        let a = UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3);
        let b = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 1.2) * a;
        for k in 0..=10 {
            let u = k as f64 / 10.0;
            let g = slerp(&a, &b, u);
            assert!((a.angle_to(&g) - 1.2 * u).abs() < 1e-12);
        }
        assert!(slerp(&a, &b, 1.0).angle_to(&b) < 1e-12);
    }

    #[test]
    fn matrices_become_quaternions_and_non_rotations_are_refused() {
        let r = UnitQuaternion::from_euler_angles(0.4, -0.2, 1.0);
        let m = r.to_rotation_matrix();
        let flat: [f64; 9] = std::array::from_fn(|k| m[(k / 3, k % 3)]);
        let q = quaternions_from_matrices(&[flat]).unwrap()[0];
        let back = UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2]));
        assert!(back.angle_to(&r) < 1e-12);
        let mut mirrored = flat;
        mirrored[0] = -mirrored[0];
        mirrored[3] = -mirrored[3];
        mirrored[6] = -mirrored[6];
        assert_eq!(quaternions_from_matrices(&[flat, mirrored]).unwrap_err().index(), Some(1));
    }
}
