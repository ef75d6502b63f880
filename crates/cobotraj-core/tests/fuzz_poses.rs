//! Pose paths under proptest: random legs (lines turning and tilting the tool, with random
//! quaternion signs and norms up to 1e-7 from 1) from a UR5 start pose. No panic, no NaN; every
//! error names an input point; every trajectory's certificate holds and its angular speed,
//! angular acceleration and orientation deviation hold at 20 kHz, computed independently: the
//! Jacobian's `w = J_w q'`, central differences of it at ±1 µs, and nalgebra's slerp at the
//! projection on the corridor's segment.

use std::f64::consts::{FRAC_PI_2, PI};

use cobotraj_core::error::PlanError;
use cobotraj_core::kinematics::{Convention, DhLink, JointLimits, Robot};
use cobotraj_core::options::PlanOptions;
use cobotraj_core::planner::plan_poses;
use nalgebra::{DVector, Isometry3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;

const W_MAX: f64 = 1.5;
const ALPHA_MAX: f64 = 4.0;
const Q_START: [f64; 6] = [0.3, -1.6, 1.6, -1.57, -1.57, 0.0];

/// A UR5 (Universal Robots' published D-H table) with a 100 mm tool, 3.14 rad/s and 3 rad/s².
fn ur5() -> Robot {
    let d = [89.159, 0.0, 0.0, 109.15, 94.65, 82.3];
    let a = [0.0, -425.0, -392.25, 0.0, 0.0, 0.0];
    let al = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0];
    let links: Vec<DhLink> = (0..6).map(|i| DhLink::new(d[i], a[i], al[i], 0.0)).collect();
    let limits = JointLimits { range_lo: vec![-2.0 * PI; 6], range_hi: vec![2.0 * PI; 6], v_max: vec![3.14; 6], a_max: vec![3.0; 6], j_max: None };
    let tool = Isometry3::from_parts(Translation3::new(0.0, 0.0, 100.0), UnitQuaternion::identity());
    Robot::from_dh(&links, Convention::Standard, limits, Isometry3::identity(), tool).unwrap()
}

/// Legs: (direction, length mm, turn about the tool's z, tilt about its x, sign flip, norm error).
fn legs() -> impl Strategy<Value = Vec<([f64; 3], f64, f64, f64, bool, f64)>> {
    prop::collection::vec(
        (
            [-1.0f64..1.0, -1.0f64..1.0, -0.5f64..0.5],
            5.0f64..100.0,
            -0.8f64..0.8,
            -0.3f64..0.3,
            any::<bool>(),
            -1e-7f64..1e-7,
        ),
        1..5,
    )
}

fn check(robot: &Robot, legs: &[([f64; 3], f64, f64, f64, bool, f64)]) -> Result<(), TestCaseError> {
    let start = robot.chain_pose(&Q_START);
    let (p0, r0) = (start.translation.vector, start.rotation);
    let mut pts = vec![[p0.x, p0.y, p0.z]];
    let mut rots = vec![r0];
    let mut quats = vec![[r0.i, r0.j, r0.k, r0.w]];
    for (dir, len, turn, tilt, flip, err) in legs {
        let d = Vector3::from(*dir);
        let d = if d.norm() < 0.1 { Vector3::y() } else { d.normalize() };
        let last = Vector3::from(*pts.last().unwrap());
        let r = *rots.last().unwrap() * UnitQuaternion::from_euler_angles(*tilt, 0.0, *turn);
        let p = last + d * *len;
        pts.push([p.x, p.y, p.z]);
        rots.push(r);
        let s = if *flip { -1.0 } else { 1.0 } * (1.0 + err);
        quats.push([s * r.i, s * r.j, s * r.k, s * r.w]);
    }
    let mut opts = PlanOptions::new(200.0, 100.0);
    opts.q_start = Some(Q_START.to_vec());
    opts.w_max = Some(W_MAX);
    opts.alpha_max = Some(ALPHA_MAX);
    let traj = match plan_poses(&pts, &quats, robot, &opts) {
        Ok(t) => t,
        Err(e) => {
            prop_assert!(!matches!(e, PlanError::Internal { .. }), "internal error: {e}");
            prop_assert!(e.index().is_some_and(|i| i < pts.len()), "an error without a point: {e}");
            return Ok(());
        }
    };
    let cert = traj.certificate().unwrap();
    prop_assert!(cert.ok && cert.max_ratio.iter().all(|r| r.is_finite() && *r <= 1.0), "{:?}", cert.max_ratio);
    let o = traj.limits().orientation.clone().expect("a pose path keeps its orientations");
    let spline = traj.spline();
    let (t0, t1) = (spline.t_start(), spline.t_end());
    let n = ((t1 - t0) * 2e4).ceil() as usize;
    let b = spline.breakpoints();
    let omega = |t: f64| -> Vector3<f64> {
        let v = traj.joint_states(&[t.clamp(t0, t1)], 1).unwrap();
        robot.jacobian(&v[..6]).unwrap().fixed_rows::<3>(3) * DVector::from_vec(v[6..12].to_vec())
    };
    let (mut w, mut alpha, mut orient) = (0.0f64, 0.0f64, 0.0f64);
    for i in 0..=n {
        let t = t0 + (t1 - t0) * i as f64 / n as f64;
        w = w.max(omega(t).norm());
        let (tp, tm) = ((t + 1e-6).min(t1), (t - 1e-6).max(t0));
        alpha = alpha.max(((omega(tp) - omega(tm)) / (tp - tm)).norm());
        let q = traj.joint_states(&[t], 0).unwrap();
        let pose = robot.chain_pose(&q);
        let x = pose.translation.vector;
        let k = b.partition_point(|&bt| bt <= t).saturating_sub(1).min(spline.n_spans() - 1);
        let (a, c) = (Vector3::from(o.points[k]), Vector3::from(o.points[k + 1]));
        let u = ((x - a).dot(&(c - a)) / (c - a).norm_squared()).clamp(0.0, 1.0);
        let g = o.rotations[k].slerp(&o.rotations[k + 1], u);
        orient = orient.max(g.angle_to(&pose.rotation));
    }
    prop_assert!(w <= W_MAX * (1.0 + 1e-9), "angular speed {w}");
    prop_assert!(alpha <= ALPHA_MAX * (1.0 + 1e-6), "angular acceleration {alpha}");
    prop_assert!(orient <= o.tolerance * (1.0 + 1e-9), "orientation {orient}");
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, failure_persistence: None, ..ProptestConfig::default() })]
    #[test]
    fn random_pose_paths_hold_every_limit(legs in legs()) {
        check(&ur5(), &legs)?;
    }
}

/// The tool's pose of a configuration, for the checks above.
trait ChainPose {
    fn chain_pose(&self, q: &[f64]) -> Isometry3<f64>;
}

impl ChainPose for Robot {
    fn chain_pose(&self, q: &[f64]) -> Isometry3<f64> {
        let m = self.fk_pose(q).unwrap();
        let r = nalgebra::Rotation3::from_matrix_unchecked(m.fixed_view::<3, 3>(0, 0).into_owned());
        Isometry3::from_parts(Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]), UnitQuaternion::from_rotation_matrix(&r))
    }
}
