//! Tests of stage 3 against independent references: a naive matrix-product FK, central finite
//! differences, FK of random in-range configurations (seeded xorshift; the number of cases comes
//! from `COBOTRAJ_SWEEP`, default 2000).

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{Isometry3, Matrix4, Vector3};

use super::*;
use crate::error::PlanError;
use crate::path::{reference_path, Point};
use crate::tolerances::{IK_TOL_MM, IK_TOL_RAD, SINGULAR_COND};

/// xorshift64*: a tiny reproducible PRNG (no `rand` dependency).
struct Rng(u64);

impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
    fn config(&mut self, robot: &Robot) -> Vec<f64> {
        let l = robot.limits();
        (0..robot.dof())
            .map(|j| self.uniform(l.range_lo[j], l.range_hi[j]))
            .collect()
    }
}

fn sweep() -> usize {
    std::env::var("COBOTRAJ_SWEEP")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2000)
}

fn limits(range: &[(f64, f64)]) -> JointLimits {
    let n = range.len();
    JointLimits {
        range_lo: range.iter().map(|r| r.0).collect(),
        range_hi: range.iter().map(|r| r.1).collect(),
        v_max: vec![3.0; n],
        a_max: vec![5.0; n],
        j_max: None,
    }
}

fn ur5() -> Robot {
    let d = [89.159, 0.0, 0.0, 109.15, 94.65, 82.3];
    let a = [0.0, -425.0, -392.25, 0.0, 0.0, 0.0];
    let al = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0];
    let links: Vec<DhLink> = (0..6)
        .map(|i| DhLink::new(d[i], a[i], al[i], 0.0))
        .collect();
    Robot::from_dh(
        &links,
        Convention::Standard,
        limits(&[(-2.0 * PI, 2.0 * PI); 6]),
        Isometry3::identity(),
        Isometry3::identity(),
    )
    .unwrap()
}

fn iiwa() -> Robot {
    let d = [340.0, 0.0, 400.0, 0.0, 400.0, 0.0, 126.0];
    let al = [
        -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2, 0.0,
    ];
    let links: Vec<DhLink> = (0..7).map(|i| DhLink::new(d[i], 0.0, al[i], 0.0)).collect();
    let deg = |v: f64| v.to_radians();
    let r = [170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 175.0].map(|v| (-deg(v), deg(v)));
    Robot::from_dh(
        &links,
        Convention::Standard,
        limits(&r),
        Isometry3::identity(),
        Isometry3::identity(),
    )
    .unwrap()
}

/// A modified-D-H chain with offsets, a base and a tool, to exercise every term of the FK.
fn craig_chain() -> Robot {
    let links = [
        DhLink::new(100.0, 0.0, 0.0, 0.1),
        DhLink::new(0.0, 30.0, -FRAC_PI_2, -0.3),
        DhLink::new(20.0, 300.0, 0.0, 0.2),
        DhLink::new(280.0, 25.0, -FRAC_PI_2, 0.0),
        DhLink::new(0.0, 0.0, FRAC_PI_2, 0.5),
        DhLink::new(0.0, 0.0, -FRAC_PI_2, 0.0),
    ];
    let base = Isometry3::new(Vector3::new(10.0, -20.0, 5.0), Vector3::new(0.1, 0.2, -0.3));
    let tool = Isometry3::new(Vector3::new(5.0, 0.0, 70.0), Vector3::new(0.0, 0.3, 0.0));
    Robot::from_dh(
        &links,
        Convention::Modified,
        limits(&[(-PI, PI); 6]),
        base,
        tool,
    )
    .unwrap()
}

/// Naive FK: the product of elementary 4×4 matrices, written from the convention's definition.
fn naive_fk(robot: &Robot, q: &[f64]) -> Matrix4<f64> {
    let rz = |t: f64| Matrix4::new_rotation(Vector3::z() * t);
    let rx = |t: f64| Matrix4::new_rotation(Vector3::x() * t);
    let tz = |d: f64| Matrix4::new_translation(&Vector3::new(0.0, 0.0, d));
    let tx = |a: f64| Matrix4::new_translation(&Vector3::new(a, 0.0, 0.0));
    let mut t = robot.base().to_homogeneous();
    let (links, convention) = robot.dh().unwrap();
    for (l, &qi) in links.iter().zip(q) {
        let th = qi + l.offset_rad;
        t *= match convention {
            Convention::Standard => rz(th) * tz(l.d_mm) * tx(l.a_mm) * rx(l.alpha_rad),
            Convention::Modified => rx(l.alpha_rad) * tx(l.a_mm) * rz(th) * tz(l.d_mm),
        };
    }
    t * robot.tool().to_homogeneous()
}

fn max_step(q: &[f64], n: usize) -> f64 {
    q.chunks_exact(n)
        .zip(q.chunks_exact(n).skip(1))
        .map(|(a, b)| {
            a.iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

fn dist(a: &Point, b: &Point) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[test]
fn paper_arm_home_pose_puts_the_pen_tip_at_250_0_312() {
    let robot = Robot::paper_arm(60.0).unwrap();
    let p = robot.fk_position(&[0.0; 4]).unwrap();
    assert!(dist(&p, &[250.0, 0.0, 312.0]) < 1e-12, "{p:?}");
    // Pen straight down: the tool's x axis (the pen) is -z of the base.
    let m = robot.fk_pose(&[0.0; 4]).unwrap();
    assert!((m.fixed_view::<3, 1>(0, 0) - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
}

#[test]
fn fk_matches_the_naive_product_in_both_conventions() {
    let mut rng = Rng(0x1234_5678);
    for robot in [
        Robot::paper_arm(60.0).unwrap(),
        ur5(),
        iiwa(),
        craig_chain(),
    ] {
        for _ in 0..200 {
            let q = rng.config(&robot);
            let m = robot.fk_pose(&q).unwrap();
            let naive = naive_fk(&robot, &q);
            assert!(
                (m - naive).abs().max() < 1e-9,
                "{:?}: {m} vs {naive}",
                robot.dh().map(|d| d.1)
            );
            let p = robot.fk_position(&q).unwrap();
            assert!((Vector3::from(p) - naive.fixed_view::<3, 1>(0, 3)).norm() < 1e-9);
        }
    }
}

#[test]
fn batched_fk_equals_single_fk() {
    let robot = ur5();
    let mut rng = Rng(7);
    let qs: Vec<f64> = (0..10).flat_map(|_| rng.config(&robot)).collect();
    let ps = robot.fk_positions(&qs).unwrap();
    let poses = robot.fk_poses(&qs).unwrap();
    for (k, q) in qs.chunks_exact(6).enumerate() {
        assert_eq!(ps[k], robot.fk_position(q).unwrap());
        assert_eq!(poses[k], robot.fk_pose(q).unwrap());
    }
}

#[test]
fn jacobian_and_jdot_qdot_match_central_differences() {
    let mut rng = Rng(99);
    let h = 1e-6;
    for robot in [
        Robot::paper_arm(60.0).unwrap(),
        ur5(),
        iiwa(),
        craig_chain(),
    ] {
        let n = robot.dof();
        for _ in 0..50 {
            let q = rng.config(&robot);
            let qd: Vec<f64> = (0..n).map(|_| rng.uniform(-2.0, 2.0)).collect();
            let j = robot.jacobian(&q).unwrap();
            // Linear rows: d p / d q_i; angular rows: from d R / d q_i = [w]x R.
            for i in 0..n {
                let (mut qp, mut qm) = (q.clone(), q.clone());
                qp[i] += h;
                qm[i] -= h;
                let (tp, tm) = (robot.fk_pose(&qp).unwrap(), robot.fk_pose(&qm).unwrap());
                let dp = (tp.fixed_view::<3, 1>(0, 3) - tm.fixed_view::<3, 1>(0, 3)) / (2.0 * h);
                let dr = (tp.fixed_view::<3, 3>(0, 0) - tm.fixed_view::<3, 3>(0, 0)) / (2.0 * h);
                let wx = dr
                    * robot
                        .fk_pose(&q)
                        .unwrap()
                        .fixed_view::<3, 3>(0, 0)
                        .transpose();
                let w = Vector3::new(wx[(2, 1)], wx[(0, 2)], wx[(1, 0)]);
                let scale = robot.characteristic_length_mm();
                assert!(
                    (j.fixed_view::<3, 1>(0, i) - dp).norm() < 1e-6 * scale,
                    "linear column {i}"
                );
                assert!(
                    (j.fixed_view::<3, 1>(3, i) - w).norm() < 1e-7,
                    "angular column {i}"
                );
            }
            // Jdot qd = d/dt (J qd) along q(t) = q + t qd.
            let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + h * b).collect();
            let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - h * b).collect();
            let vp = robot.tool_velocities(&qp, &qd).unwrap()[0];
            let vm = robot.tool_velocities(&qm, &qd).unwrap()[0];
            let jd = robot.jdot_qdot(&q, &qd).unwrap();
            for r in 0..6 {
                let fd = (vp[r] - vm[r]) / (2.0 * h);
                assert!(
                    (jd[r] - fd).abs() < 1e-5 * (1.0 + fd.abs()),
                    "row {r}: {} vs {fd}",
                    jd[r]
                );
            }
            // a = J qdd + Jdot qd.
            let qdd: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let a = robot.tool_accelerations(&q, &qd, &qdd).unwrap()[0];
            let jq = &j * nalgebra::DVector::from_column_slice(&qdd);
            for r in 0..6 {
                assert!((a[r] - jq[r] - jd[r]).abs() < 1e-9 * (1.0 + a[r].abs()));
            }
        }
    }
}

#[test]
fn closed_form_reaches_the_whole_reference_path_continuously() {
    let robot = Robot::paper_arm(60.0).unwrap();
    let path = reference_path();
    let q = robot.ik_path(&path, None, &IkOptions::default()).unwrap();
    assert_eq!(q.len(), path.len() * 4);
    let fk = robot.fk_positions(&q).unwrap();
    for (i, (a, b)) in fk.iter().zip(&path).enumerate() {
        assert!(dist(a, b) < 1e-9, "point {i}: {a:?} vs {b:?}");
    }
    for qi in q.chunks_exact(4) {
        assert!(
            (qi[1] + qi[2] + qi[3]).abs() < 1e-12,
            "pen not down: {qi:?}"
        );
    }
    // 686 points ~1 mm apart on a path ≥ 200 mm from the base: steps are a few mrad.
    let step = max_step(&q, 4);
    assert!(step < 0.05, "max joint step {step} rad");
    // The path is far from singular.
    let worst = q
        .chunks_exact(4)
        .map(|qi| robot.condition_number(qi).unwrap())
        .fold(0.0, f64::max);
    assert!(worst < 20.0, "worst condition {worst}");
}

#[test]
fn closed_form_inverts_fk_of_random_in_range_configurations() {
    let mut rng = Rng(0xdead_beef);
    let opts = IkOptions {
        allow_singular: true,
        ..IkOptions::default()
    };
    for pitch in [0.0, 0.4, -1.1] {
        let robot = Robot::paper_arm_with_pitch(60.0, pitch).unwrap();
        let l = robot.limits().clone();
        let mut done = 0;
        while done < sweep() {
            let mut q = rng.config(&robot);
            q[3] = pitch - q[1] - q[2];
            if q[3] < l.range_lo[3] || q[3] > l.range_hi[3] {
                continue;
            }
            done += 1;
            let p = robot.fk_position(&q).unwrap();
            // Without a seed: any valid branch, the position must match.
            let got = robot.ik_path(&[p], None, &opts).unwrap();
            assert!(
                dist(&robot.fk_position(&got).unwrap(), &p) < 1e-9,
                "q {q:?}, got {got:?}"
            );
            // The pitch holds modulo 2 pi (each joint angle is wrapped into its range).
            let s = (got[1] + got[2] + got[3] - pitch).rem_euclid(2.0 * PI);
            assert!(s.min(2.0 * PI - s) < 1e-9, "pitch {pitch}: {got:?}");
            // Seeded with the configuration itself: that branch comes back.
            let again = robot.ik_path(&[p], Some(&q), &opts).unwrap();
            let err = again
                .iter()
                .zip(&q)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            let cond = robot.condition_number(&q).unwrap();
            assert!(
                err < 1e-9 * cond.max(1.0) || cond > 1e6,
                "q {q:?} came back as {again:?}"
            );
        }
    }
}

#[test]
fn closed_form_agrees_with_the_numerical_oracle() {
    let robot = Robot::paper_arm(60.0).unwrap();
    let path = reference_path();
    let cf = robot.ik_path(&path, None, &IkOptions::default()).unwrap();
    // Full-pose DLS (a 4-DOF chain, 6 consistent rows) from a perturbed seed finds the same joints.
    let mut rng = Rng(5);
    for (i, q) in cf.chunks_exact(4).enumerate().step_by(7) {
        let target = isometry_from_matrix(&robot.fk_pose(q).unwrap()).unwrap();
        let seed: Vec<f64> = q.iter().map(|v| v + rng.uniform(-0.05, 0.05)).collect();
        let sol = robot
            .ik_pose(&target, &seed, &IkOptions::default())
            .unwrap();
        assert!(sol.converged, "point {i}: {sol:?}");
        let err = sol
            .q
            .iter()
            .zip(q)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-8, "point {i}: {:?} vs {q:?}", sol.q);
    }
    // Position-only DLS along the path (pitch free) reaches every point.
    let opts = IkOptions {
        method: IkMethod::Numerical,
        ..IkOptions::default()
    };
    let num = robot.ik_path(&path, Some(&cf[..4]), &opts).unwrap();
    for (a, b) in robot.fk_positions(&num).unwrap().iter().zip(&path) {
        assert!(dist(a, b) < 1e-9);
    }
    assert!(max_step(&num, 4) < 0.05);
}

#[test]
fn numerical_ik_converges_from_nearby_seeds() {
    let mut rng = Rng(42);
    let opts = IkOptions::default();
    for robot in [ur5(), iiwa(), craig_chain()] {
        let n = robot.dof();
        let (mut ok, mut total) = (0, 0);
        for _ in 0..sweep() / 4 {
            let q = rng.config(&robot);
            if robot.condition_number(&q).unwrap() > 100.0 {
                continue;
            }
            total += 1;
            let p = robot.fk_position(&q).unwrap();
            let l = robot.limits();
            let seed: Vec<f64> = (0..n)
                .map(|j| (q[j] + rng.uniform(-0.1, 0.1)).clamp(l.range_lo[j], l.range_hi[j]))
                .collect();
            let sol = robot.ik_position(&p, &seed, &opts).unwrap();
            if sol.converged {
                ok += 1;
                assert!(dist(&robot.fk_position(&sol.q).unwrap(), &p) < 1e-9);
                // At most 12 for the descent, and (these chains are redundant for a position)
                // a few more for the null-space rounds towards the seed.
                assert!(sol.iterations <= 24, "{} iterations", sol.iterations);
            }
            // Full pose as well.
            let target = {
                let m = robot.fk_pose(&q).unwrap();
                isometry_from_matrix(&m).unwrap()
            };
            let sol = robot.ik_pose(&target, &seed, &opts).unwrap();
            assert!(sol.converged || n < 6, "{sol:?} q {q:?} seed {seed:?}");
        }
        assert_eq!(ok, total, "{ok} of {total} converged");
    }
}

/// A stretched 3R arm (base yaw, shoulder, elbow; all zeros = elbow straight along x) and a
/// target nearer the shoulder, straight inwards: at the zero seed the error is orthogonal to
/// every column of `J`, so the first descent stalls at once; the kicked restart must reach it.
/// (Found by the validation work: a reachable first point was reported out of reach.)
#[test]
fn numerical_ik_leaves_a_stretched_singular_seed() {
    let links = [DhLink::new(100.0, 0.0, FRAC_PI_2, 0.0), DhLink::new(0.0, 300.0, 0.0, 0.0), DhLink::new(0.0, 250.0, 0.0, 0.0)];
    let robot = Robot::from_dh(&links, Convention::Standard, limits(&[(-3.0, 3.0); 3]), Isometry3::identity(), Isometry3::identity()).unwrap();
    let opts = IkOptions::default();
    assert!(dist(&robot.fk_position(&[0.0; 3]).unwrap(), &[550.0, 0.0, 100.0]) < 1e-12);
    for target in [[400.0, 0.0, 100.0], [200.0, 0.0, 100.0], [549.0, 0.0, 100.0]] {
        let sol = robot.ik_position(&target, &[0.0; 3], &opts).unwrap();
        assert!(sol.converged, "{target:?}: {sol:?}");
        assert!(dist(&robot.fk_position(&sol.q).unwrap(), &target) < 1e-9);
        assert!(sol.iterations <= opts.max_iterations);
        let q = robot.ik_path(&[target, [target[0] - 10.0, 20.0, 110.0]], None, &opts).unwrap();
        assert!(dist(&robot.fk_positions(&q).unwrap()[0], &target) < 1e-9);
    }
    // Out of reach it still fails, nearest the target along the stretched arm, within budget.
    let sol = robot.ik_position(&[600.0, 0.0, 100.0], &[0.0; 3], &opts).unwrap();
    assert!(!sol.converged && (sol.residual_mm - 50.0).abs() < 1e-6, "{sol:?}");
    assert!(sol.iterations <= opts.max_iterations);
}

#[test]
fn numerical_ik_follows_a_path_on_one_branch() {
    // The reference path moved into each arm's workspace, where the orientation at point 0
    // can be held all along (nearer the iiwa's base, joint 3 would leave its range). The UR5
    // starts at a configuration reaching point 0 whose orientation keeps it away from
    // singularities along the path (from [0, -1.2, 1.6, -1.9, -pi/2, 0] point 0's solution
    // nearest the seed holds an orientation that reaches a condition number of 1.2e3).
    for (robot, seed, off) in [
        (ur5(), vec![0.025, -2.18, 3.51, -0.91, -1.10, 0.0], [0.0, 0.0, 0.0]),
        (iiwa(), vec![0.0, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0], [200.0, 0.0, 150.0]),
    ] {
        let n = robot.dof();
        let path: Vec<Point> = reference_path()
            .iter()
            .map(|p| [p[0] + off[0], p[1] + off[1], p[2] + off[2]])
            .collect();
        let q = robot
            .ik_path(&path, Some(&seed), &IkOptions::default())
            .unwrap();
        for (a, b) in robot.fk_positions(&q).unwrap().iter().zip(&path) {
            assert!(dist(a, b) < 1e-9);
        }
        let step = max_step(&q, n);
        assert!(step < 0.1, "{n}-DOF: max joint step {step} rad");
    }
}

#[test]
fn joint_velocities_reproduce_the_tool_velocity() {
    let mut rng = Rng(3);
    for robot in [Robot::paper_arm(60.0).unwrap(), ur5(), iiwa()] {
        let n = robot.dof();
        for _ in 0..100 {
            let mut q = rng.config(&robot);
            if robot.closed_form().is_some() {
                q[3] = -q[1] - q[2];
            }
            if robot.condition_number(&q).unwrap() > 100.0 {
                continue;
            }
            let v = [
                rng.uniform(-200.0, 200.0),
                rng.uniform(-200.0, 200.0),
                rng.uniform(-200.0, 200.0),
            ];
            let qd = robot.joint_velocities(&q, &[v], false).unwrap();
            let tw = robot.tool_velocities(&q, &qd).unwrap()[0];
            for k in 0..3 {
                assert!((tw[k] - v[k]).abs() < 1e-8, "{n}-DOF: {tw:?} vs {v:?}");
            }
            if robot.closed_form().is_some() {
                assert!(
                    (qd[1] + qd[2] + qd[3]).abs() < 1e-12,
                    "pitch not held: {qd:?}"
                );
            }
        }
    }
}

#[test]
fn unreachable_and_out_of_range_points_name_their_index() {
    let robot = Robot::paper_arm(60.0).unwrap();
    let mut path = reference_path()[..20].to_vec();
    path[7] = [1000.0, 0.0, 0.0];
    match robot.ik_path(&path, None, &IkOptions::default()) {
        Err(PlanError::UnreachablePoint { index, message }) => {
            assert_eq!(index, 7);
            assert!(message.contains("point 7"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    // 20 mm from the shoulder's vertical through the wrist: the elbow would fold beyond 0.75 pi.
    path[7] = [20.0, 0.0, 55.0];
    match robot.ik_path(&path, None, &IkOptions::default()) {
        Err(PlanError::JointRange {
            index,
            joint,
            message,
        }) => {
            assert_eq!((index, joint), (7, 2), "{message}");
        }
        other => panic!("{other:?}"),
    }
    // The same through the numerical IK, on a UR5 (out of reach) and a range-limited chain.
    let opts = IkOptions {
        method: IkMethod::Numerical,
        ..IkOptions::default()
    };
    let ur = ur5();
    let pts = [[300.0, 100.0, 200.0], [2000.0, 0.0, 0.0]];
    match ur.ik_path(&pts, Some(&[0.0, -1.2, 1.6, -1.9, -FRAC_PI_2, 0.0]), &opts) {
        Err(PlanError::UnreachablePoint { index, .. }) => assert_eq!(index, 1),
        other => panic!("{other:?}"),
    }
    // A 2R planar arm whose elbow may not bend past 1 rad: a point needing 2 rad is out of range.
    let links = [
        DhLink::new(0.0, 300.0, 0.0, 0.0),
        DhLink::new(0.0, 300.0, 0.0, 0.0),
    ];
    let arm = Robot::from_dh(
        &links,
        Convention::Standard,
        limits(&[(-PI, PI), (-1.0, 1.0)]),
        Isometry3::identity(),
        Isometry3::identity(),
    )
    .unwrap();
    let target = arm.fk_position(&[0.3, 2.0]).unwrap();
    let pts = [arm.fk_position(&[0.3, 0.5]).unwrap(), target];
    let opts = IkOptions {
        allow_singular: true,
        ..IkOptions::default()
    };
    match arm.ik_path(&pts, Some(&[0.3, 0.5]), &opts) {
        Err(PlanError::JointRange { index, joint, .. }) => assert_eq!((index, joint), (1, 1)),
        other => panic!("{other:?}"),
    }
}

#[test]
fn singular_points_are_reported_unless_allowed() {
    let robot = Robot::paper_arm(60.0).unwrap();
    // On the base axis: q1 is undefined (kept from the previous point) and the Jacobian singular.
    let pts = [[250.0, 0.0, 100.0], [0.0, 0.0, 355.0]];
    match robot.ik_path(&pts, None, &IkOptions::default()) {
        Err(PlanError::Singularity {
            index, condition, ..
        }) => {
            assert_eq!(index, 1);
            assert!(condition > SINGULAR_COND);
        }
        other => panic!("{other:?}"),
    }
    let opts = IkOptions {
        allow_singular: true,
        ..IkOptions::default()
    };
    let seed = [0.3, 0.0, 0.0, 0.0];
    let q = robot
        .ik_path(&[[0.0, 0.0, 355.0]], Some(&seed), &opts)
        .unwrap();
    assert_eq!(q[0], 0.3, "q1 must be kept on the axis, got {q:?}");
    assert!(dist(&robot.fk_position(&q).unwrap(), &[0.0, 0.0, 355.0]) < 1e-9);
    // Joint velocities there are refused too.
    match robot.joint_velocities(&q, &[[10.0, 0.0, 0.0]], false) {
        Err(PlanError::Singularity { index: 0, .. }) => {}
        other => panic!("{other:?}"),
    }
    let qd = robot
        .joint_velocities(&q, &[[10.0, 0.0, 0.0]], true)
        .unwrap();
    assert!(qd.iter().all(|v| v.is_finite()));
}

#[test]
fn invalid_inputs_are_rejected() {
    let robot = Robot::paper_arm(60.0).unwrap();
    let opts = IkOptions::default();
    assert!(matches!(
        robot.fk_position(&[0.0, f64::NAN, 0.0, 0.0]),
        Err(PlanError::InvalidInput { .. })
    ));
    assert!(matches!(
        robot.fk_position(&[0.0; 3]),
        Err(PlanError::InvalidInput { .. })
    ));
    match robot.fk_positions(&[0.0, 0.0, 0.0, 0.0, 0.0, f64::INFINITY, 0.0, 0.0]) {
        Err(PlanError::InvalidInput { index: Some(1), .. }) => {}
        other => panic!("{other:?}"),
    }
    match robot.ik_path(&[[300.0, 0.0, 0.0], [f64::NAN, 0.0, 0.0]], None, &opts) {
        Err(PlanError::InvalidInput { index: Some(1), .. }) => {}
        other => panic!("{other:?}"),
    }
    assert!(robot
        .ik_path(
            &[[300.0, 0.0, 0.0]],
            Some(&[f64::NAN, 0.0, 0.0, 0.0]),
            &opts
        )
        .is_err());
    assert!(robot
        .jdot_qdot(&[0.0; 4], &[0.0, 0.0, f64::NAN, 0.0])
        .is_err());
    assert!(robot
        .tool_accelerations(&[0.0; 4], &[0.0; 4], &[0.0; 8])
        .is_err());
    assert!(robot
        .joint_velocities(&[0.0; 4], &[[f64::NAN, 0.0, 0.0]], true)
        .is_err());
    assert!(Robot::paper_arm(-1.0).is_err());
    assert!(Robot::paper_arm(f64::NAN).is_err());
    assert!(robot
        .ik_path(
            &[[300.0, 0.0, 0.0]],
            None,
            &IkOptions {
                tol_mm: 0.0,
                ..opts
            }
        )
        .is_err());
    // Robot construction.
    let id = Isometry3::identity();
    let l = DhLink::new(0.0, 100.0, 0.0, 0.0);
    let lim1 = limits(&[(-1.0, 1.0)]);
    assert!(Robot::from_dh(&[], Convention::Standard, limits(&[]), id, id).is_err());
    assert!(Robot::from_dh(
        &[l; 9],
        Convention::Standard,
        limits(&[(-1.0, 1.0); 9]),
        id,
        id
    )
    .is_err());
    assert!(Robot::from_dh(
        &[DhLink {
            a_mm: f64::NAN,
            ..l
        }],
        Convention::Standard,
        lim1.clone(),
        id,
        id
    )
    .is_err());
    assert!(Robot::from_dh(&[l], Convention::Standard, limits(&[(1.0, 1.0)]), id, id).is_err());
    assert!(Robot::from_dh(
        &[l],
        Convention::Standard,
        limits(&[(-f64::INFINITY, 1.0)]),
        id,
        id
    )
    .is_err());
    assert!(Robot::from_dh(
        &[l],
        Convention::Standard,
        limits(&[(-1.0, 1.0); 2]),
        id,
        id
    )
    .is_err());
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let v = JointLimits {
            v_max: vec![bad],
            ..lim1.clone()
        };
        assert!(
            Robot::from_dh(&[l], Convention::Standard, v, id, id).is_err(),
            "v_max {bad}"
        );
        let j = JointLimits {
            j_max: Some(vec![bad]),
            ..lim1.clone()
        };
        assert!(
            Robot::from_dh(&[l], Convention::Standard, j, id, id).is_err(),
            "j_max {bad}"
        );
    }
    let bad_tool = Isometry3::translation(f64::NAN, 0.0, 0.0);
    assert!(Robot::from_dh(&[l], Convention::Standard, lim1, id, bad_tool).is_err());
    // 4×4 transforms.
    assert!(isometry_from_matrix(&Matrix4::identity()).is_ok());
    assert!(isometry_from_matrix(&(Matrix4::identity() * 2.0)).is_err());
    let mirror = Matrix4::from_diagonal(&nalgebra::Vector4::new(1.0, 1.0, -1.0, 1.0));
    assert!(isometry_from_matrix(&mirror).is_err());
}

#[test]
fn rotation_vector_is_accurate_at_small_and_large_angles() {
    use super::dls::rotation_vector;
    let mut rng = Rng(11);
    for angle in [0.0, 1e-12, 3e-9, 1e-4, 0.7, 1.6, 3.0, PI - 1e-7, PI] {
        let axis = nalgebra::Unit::new_normalize(Vector3::new(
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            0.3,
        ));
        let r = nalgebra::Rotation3::from_axis_angle(&axis, angle);
        let w = rotation_vector(r.matrix());
        let expect = axis.into_inner() * angle;
        // At pi the axis' sign is arbitrary.
        let err = (w - expect).norm().min(if angle == PI {
            (w + expect).norm()
        } else {
            f64::INFINITY
        });
        assert!(
            err < 1e-14 * (1.0 + angle),
            "angle {angle}: {w} vs {expect}"
        );
    }
}

#[test]
fn closed_form_condition_number_matches_the_generic_one() {
    use super::paper_arm::condition_above;
    let robot = Robot::paper_arm(60.0).unwrap();
    let mut rng = Rng(8);
    for _ in 0..500 {
        let mut q = rng.config(&robot);
        q[3] = -q[1] - q[2];
        let p = robot.fk_position(&q).unwrap();
        let rh = p[0].hypot(p[1]);
        let cos_beta = (q[2] - FRAC_PI_2).cos();
        let generic = robot.condition_number(&q).unwrap();
        let closed = condition_above(rh, cos_beta, 0.0).unwrap();
        assert!(
            (closed - generic).abs() < 1e-6 * generic,
            "{closed} vs {generic} at {q:?}"
        );
        assert_eq!(condition_above(rh, cos_beta, generic * 1.000001), None);
        assert_eq!(condition_above(rh, cos_beta, f64::INFINITY), None);
    }
}

#[test]
fn fast_atan2_matches_libm() {
    use super::paper_arm::atan2;
    let mut rng = Rng(77);
    let mut worst: f64 = 0.0;
    for k in 0..200_000 {
        let scale = 10f64.powf(rng.uniform(-6.0, 6.0));
        let (y, x) = (
            rng.uniform(-1.0, 1.0) * scale,
            rng.uniform(-1.0, 1.0) * scale,
        );
        // Exact axes and diagonals too.
        let (y, x) = match k % 50 {
            0 => (0.0, x),
            1 => (y, 0.0),
            2 => (x, x),
            3 => (-x, x),
            _ => (y, x),
        };
        worst = worst.max((atan2(y, x) - y.atan2(x)).abs());
    }
    assert!(worst < 1e-15, "worst deviation {worst:e} rad");
    assert_eq!(atan2(0.0, 0.0), 0.0);
    assert_eq!(atan2(0.0, -1.0), PI);
}

#[test]
fn wrap_into_range_picks_the_representative_nearest_the_previous_angle() {
    use super::paper_arm::wrap_into_range;
    assert_eq!(wrap_into_range(0.5, -PI, PI, 0.0), Some(0.5));
    let w = wrap_into_range(0.5 + 2.0 * PI, -PI, PI, 0.0).unwrap();
    assert!((w - 0.5).abs() < 1e-12);
    assert_eq!(wrap_into_range(3.5, -1.0, 1.0, 0.0), None);
    // Two representatives in range: the one nearest `near`.
    let w = wrap_into_range(0.0, -4.0, 4.0, 5.0).unwrap();
    assert!((w - 2.0 * PI).abs() > 1.0 && w.abs() < 1e-12); // 2 pi is out of [-4, 4]
    let w = wrap_into_range(-2.5, -4.0, 4.0, 3.5).unwrap();
    assert!((w - (2.0 * PI - 2.5)).abs() < 1e-12);
    // Rounding just outside a bound is clamped onto it.
    assert_eq!(wrap_into_range(1.0 + 1e-14, -1.0, 1.0, 0.0), Some(1.0));
}

#[test]
fn tool_motion_into_matches_the_validating_batches_and_the_closed_form_the_chain() {
    let mut rng = Rng(2024);
    for robot in [
        Robot::paper_arm(60.0).unwrap(),
        Robot::paper_arm_with_pitch(0.0, 0.3).unwrap(),
        ur5(),
        iiwa(),
        craig_chain(),
    ] {
        let n = robot.dof();
        let m = 200;
        let mut q = Vec::new();
        let mut qd = Vec::new();
        let mut qdd = Vec::new();
        for _ in 0..m {
            q.extend(rng.config(&robot));
            qd.extend((0..n).map(|_| rng.uniform(-3.0, 3.0)));
            qdd.extend((0..n).map(|_| rng.uniform(-5.0, 5.0)));
        }
        let mut pos = vec![[0.0; 3]; m];
        let mut vel = vec![[0.0; 3]; m];
        let mut acc = vec![[0.0; 3]; m];
        robot.tool_motion_into(&q, &qd, &qdd, &mut pos, &mut vel, &mut acc);
        let x = robot.fk_positions(&q).unwrap();
        let v6 = robot.tool_velocities(&q, &qd).unwrap();
        let a6 = robot.tool_accelerations(&q, &qd, &qdd).unwrap();
        for i in 0..m {
            let s = n * i..n * (i + 1);
            let (cv, ca) = robot.tool_motion_chain(&q[s.clone()], &qd[s.clone()], &qdd[s]);
            let vs = 1.0 + (0..3).map(|r| v6[i][r].abs()).fold(0.0, f64::max);
            let as_ = 1.0 + (0..3).map(|r| a6[i][r].abs()).fold(0.0, f64::max);
            for r in 0..3 {
                assert!((pos[i][r] - x[i][r]).abs() <= 1e-9 * (1.0 + x[i][r].abs()), "pos {i} {r}: {} vs {}", pos[i][r], x[i][r]);
                assert!((vel[i][r] - v6[i][r]).abs() <= 1e-9 * vs, "vel {i} {r}: {} vs {}", vel[i][r], v6[i][r]);
                assert!((acc[i][r] - a6[i][r]).abs() <= 1e-9 * as_, "acc {i} {r}: {} vs {}", acc[i][r], a6[i][r]);
                assert!((cv[r] - v6[i][r]).abs() <= 1e-9 * vs);
                assert!((ca[r] - a6[i][r]).abs() <= 1e-9 * as_);
            }
        }
    }
}

/// The joints' jets of the polynomial `q(t) = sum_r c_r t^r / r!` (degree 4) at time `t`.
fn poly_jet(c: &[[f64; JET_LEN]], t: f64) -> Vec<[f64; JET_LEN]> {
    const F: [f64; JET_LEN] = [1.0, 1.0, 2.0, 6.0, 24.0];
    c.iter()
        .map(|cj| std::array::from_fn(|r| (r..JET_LEN).map(|k| cj[k] * t.powi((k - r) as i32) / F[k - r]).sum()))
        .collect()
}

#[test]
fn tool_jets_match_the_motion_and_central_differences_in_both_conventions() {
    let mut rng = Rng(0x5eed_0f_1e75);
    for robot in [Robot::paper_arm(60.0).unwrap(), Robot::paper_arm_with_pitch(0.0, 0.3).unwrap(), ur5(), iiwa(), craig_chain(), odd_robot()] {
        let n = robot.dof();
        for _ in 0..200 {
            let q0 = rng.config(&robot);
            let c: Vec<[f64; JET_LEN]> = (0..n)
                .map(|j| std::array::from_fn(|r| if r == 0 { q0[j] } else { rng.uniform(-2.0, 2.0) }))
                .collect();
            let jet = robot.tool_jet(&poly_jet(&c, 0.0), 4);
            let (q, qd, qdd): (Vec<f64>, Vec<f64>, Vec<f64>) = (c.iter().map(|x| x[0]).collect(), c.iter().map(|x| x[1]).collect(), c.iter().map(|x| x[2]).collect());
            let (mut pos, mut vel, mut acc) = ([[0.0; 3]], [[0.0; 3]], [[0.0; 3]]);
            robot.tool_motion_into(&q, &qd, &qdd, &mut pos, &mut vel, &mut acc);
            // Orders 3 and 4: central differences of the exact acceleration (order 2) along the
            // polynomial, step 1e-4 s: truncation ~1e-8 relative, rounding ~1e-9.
            let h = 1e-4;
            let (ap, am) = (robot.tool_jet(&poly_jet(&c, h), 2)[2], robot.tool_jet(&poly_jet(&c, -h), 2)[2]);
            let scale: f64 = 1.0 + jet.iter().flatten().map(|v| v.abs()).fold(0.0, f64::max);
            for r in 0..3 {
                assert!((jet[0][r] - pos[0][r]).abs() <= 1e-9 * scale, "position {r}");
                assert!((jet[1][r] - vel[0][r]).abs() <= 1e-9 * scale, "velocity {r}");
                assert!((jet[2][r] - acc[0][r]).abs() <= 1e-9 * scale, "acceleration {r}");
                let fd3 = (ap[r] - am[r]) / (2.0 * h);
                let fd4 = (ap[r] - 2.0 * jet[2][r] + am[r]) / (h * h);
                assert!((jet[3][r] - fd3).abs() <= 1e-6 * scale, "jerk {r}: {} vs {fd3}", jet[3][r]);
                assert!((jet[4][r] - fd4).abs() <= 1e-3 * scale, "snap {r}: {} vs {fd4}", jet[4][r]);
            }
        }
    }
}

/// The certificate's premise (`jet.rs`): `|p^(k)| <= R B_k(|q'|_1, .., |q^(k)|_1)` with the
/// complete Bell polynomial `B_k` and `R` the reach bound, at random states; and `R` is at
/// least the tool's distance from every joint's axis.
#[test]
fn tool_derivatives_are_bounded_by_the_reach_bound_times_the_bell_polynomial() {
    let mut rng = Rng(0xbe11_bead);
    for robot in [Robot::paper_arm(60.0).unwrap(), Robot::paper_arm_with_pitch(0.0, 0.3).unwrap(), ur5(), iiwa(), craig_chain(), odd_robot()] {
        let (n, reach) = (robot.dof(), robot.reach_bound());
        for _ in 0..500 {
            let q = rng.config(&robot);
            let jets: Vec<[f64; JET_LEN]> =
                (0..n).map(|j| std::array::from_fn(|r| if r == 0 { q[j] } else { rng.uniform(-3.0, 3.0) })).collect();
            let jet = robot.tool_jet(&jets, 4);
            let mut s = [0.0; 8];
            for (r, sr) in s.iter_mut().enumerate().take(JET_LEN).skip(1) {
                *sr = jets.iter().map(|x| x[r].abs()).sum();
            }
            let bell = bell(&s);
            for k in 1..JET_LEN {
                let norm = jet[k].iter().map(|v| v * v).sum::<f64>().sqrt();
                assert!(norm <= reach * bell[k] * (1.0 + 1e-12), "order {k}: {norm} > {}", reach * bell[k]);
            }
            let st_j = robot.jacobian(&q).unwrap();
            for i in 0..n {
                let lever = st_j.fixed_view::<3, 1>(0, i).norm();
                assert!(lever <= reach * (1.0 + 1e-12), "joint {i}: {lever} > {reach}");
            }
        }
    }
}

// ------------------------------------------------------------------------------------ URDF

/// A URDF of the standard D-H table `links` (offsets 0 or not): joint i at the frame `M_(i-1)`
/// of the row before it, `M = TransZ(d) RotZ(offset)... `: written from the definition
/// `RotZ(q + offset) TransZ(d) TransX(a) RotX(alpha) = RotZ(q) · [translation (a cos offset,
/// a sin offset, d), rotation RotZ(offset) RotX(alpha)]`, in metres; fixed joints at both ends.
fn dh_as_urdf(links: &[DhLink]) -> String {
    let m = |l: &DhLink| {
        let (s, c) = l.offset_rad.sin_cos();
        format!(r#"xyz="{} {} {}" rpy="{} 0 {}""#, l.a_mm * c / 1e3, l.a_mm * s / 1e3, l.d_mm / 1e3, l.alpha_rad, l.offset_rad)
    };
    let mut x = String::from(r#"<robot name="twin"><link name="world"/><link name="l0"/>"#);
    x += r#"<joint name="mount" type="fixed"><parent link="world"/><child link="l0"/></joint>"#;
    for (i, _) in links.iter().enumerate() {
        let origin = if i == 0 { r#"xyz="0 0 0""#.to_string() } else { m(&links[i - 1]) };
        x += &format!(
            r#"<link name="l{}"/><joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{}"/><origin {origin}/><axis xyz="0 0 1"/><limit lower="-6.2" upper="6.2" velocity="3" effort="1"/></joint>"#,
            i + 1,
            i + 1
        );
    }
    let n = links.len();
    x += &format!(r#"<link name="tool0"/><joint name="flange" type="fixed"><parent link="l{n}"/><child link="tool0"/><origin {}/></joint></robot>"#, m(&links[n - 1]));
    x
}

/// The UR5e's D-H table as Universal Robots publish it ("DH parameters for calculations of
/// kinematics and dynamics", UR5e: d1 162.5, a2 -425, a3 -392.2, d4 133.3, d5 99.7, d6 99.6 mm).
fn ur5e_dh() -> Vec<DhLink> {
    let d = [162.5, 0.0, 0.0, 133.3, 99.7, 99.6];
    let a = [0.0, -425.0, -392.2, 0.0, 0.0, 0.0];
    let al = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0];
    (0..6).map(|i| DhLink::new(d[i], a[i], al[i], 0.0)).collect()
}

fn urdf_robot(xml: &str, tool: Isometry3<f64>) -> Robot {
    let chain = UrdfChain::parse(xml, None, None).unwrap();
    let n = chain.dof();
    let lim = JointLimits { range_lo: chain.range_lo.clone(), range_hi: chain.range_hi.clone(), v_max: vec![3.0; n], a_max: vec![5.0; n], j_max: None };
    chain.robot(lim, tool).unwrap()
}

/// A chain whose axes are not z: y, -x, a diagonal, with fixed joints between and offsets in
/// every origin, a continuous joint, a tool.
const ODD_URDF: &str = r#"<robot name="odd">
  <link name="base"/><link name="a"/><link name="b"/><link name="c"/><link name="d"/><link name="e"/><link name="tip"/>
  <joint name="j0" type="revolute"><parent link="base"/><child link="a"/><origin xyz="0.01 -0.02 0.15" rpy="0.1 -0.2 0.3"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" velocity="2" effort="1"/></joint>
  <joint name="fix" type="fixed"><parent link="a"/><child link="b"/><origin xyz="0 0 0.3" rpy="0 0.5 0"/></joint>
  <joint name="j1" type="continuous"><parent link="b"/><child link="c"/><origin xyz="0.25 0 0.05" rpy="1.2 0 -0.4"/><axis xyz="-1 0 0"/></joint>
  <joint name="j2" type="revolute"><parent link="c"/><child link="d"/><origin xyz="0.0 0.2 0.0"/><axis xyz="0.6 0.8 0"/><limit lower="-2" upper="2.5" velocity="4" effort="1"/></joint>
  <joint name="j3" type="revolute"><parent link="d"/><child link="e"/><origin xyz="0.1 0 0.1" rpy="0 0 1.0"/><axis xyz="0 0 -2"/><limit lower="-3" upper="3" velocity="4" effort="1"/></joint>
  <joint name="tcp" type="fixed"><parent link="e"/><child link="tip"/><origin xyz="0 0.03 0.08" rpy="0.3 0 0"/></joint>
</robot>"#;

/// ODD_URDF's FK written from URDF's definition with nalgebra's own rotations: the product of
/// `origin · Rot(axis, q)` from the test's own numbers.
fn odd_naive_fk(q: &[f64], tool: &Isometry3<f64>) -> Matrix4<f64> {
    let o = |x: [f64; 3], rpy: [f64; 3]| Isometry3::from_parts(nalgebra::Translation3::new(x[0] * 1e3, x[1] * 1e3, x[2] * 1e3), nalgebra::UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]));
    let r = |ax: [f64; 3], q: f64| Isometry3::from_parts(nalgebra::Translation3::identity(), nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(Vector3::from(ax)), q));
    let t = o([0.01, -0.02, 0.15], [0.1, -0.2, 0.3]) * r([0.0, 1.0, 0.0], q[0])
        * o([0.0, 0.0, 0.3], [0.0, 0.5, 0.0])
        * o([0.25, 0.0, 0.05], [1.2, 0.0, -0.4]) * r([-1.0, 0.0, 0.0], q[1])
        * o([0.0, 0.2, 0.0], [0.0; 3]) * r([0.6, 0.8, 0.0], q[2])
        * o([0.1, 0.0, 0.1], [0.0, 0.0, 1.0]) * r([0.0, 0.0, -1.0], q[3])
        * o([0.0, 0.03, 0.08], [0.3, 0.0, 0.0])
        * tool;
    t.to_homogeneous()
}

fn odd_tool() -> Isometry3<f64> {
    Isometry3::new(Vector3::new(0.0, 5.0, 40.0), Vector3::new(0.2, 0.0, 0.1))
}

fn odd_robot() -> Robot {
    urdf_robot(ODD_URDF, odd_tool())
}

#[test]
fn urdf_chain_reads_joints_limits_and_names() {
    let c = UrdfChain::parse(ODD_URDF, None, None).unwrap();
    assert_eq!((c.robot_name.as_str(), c.base_link.as_str(), c.tip_link.as_str()), ("odd", "base", "tip"));
    assert_eq!(c.joint_names, ["j0", "j1", "j2", "j3"]);
    assert_eq!(c.continuous, [false, true, false, false]);
    assert_eq!(c.range_lo[0], -3.0);
    assert_eq!(c.range_hi[2], 2.5);
    assert_eq!(c.v_max, [Some(2.0), None, Some(4.0), Some(4.0)]);
    assert_eq!(odd_robot().joint_names(), ["j0", "j1", "j2", "j3"]);
    assert!(odd_robot().dh().is_none());
}

#[test]
fn urdf_fk_matches_the_urdf_definition_and_the_dh_twin() {
    let mut rng = Rng(0x0dd_a8e5);
    let robot = odd_robot();
    for _ in 0..300 {
        let q: Vec<f64> = (0..4).map(|_| rng.uniform(-3.0, 3.0)).collect();
        let m = robot.fk_pose(&q).unwrap();
        let naive = odd_naive_fk(&q, &odd_tool());
        assert!((m - naive).abs().max() < 1e-9, "{m} vs {naive}");
    }
    // The UR5e from its D-H table and from a URDF of the same table: the same robot.
    let dh = Robot::from_dh(&ur5e_dh(), Convention::Standard, limits(&[(-6.2, 6.2); 6]), Isometry3::identity(), Isometry3::identity()).unwrap();
    let urdf = urdf_robot(&dh_as_urdf(&ur5e_dh()), Isometry3::identity());
    for _ in 0..300 {
        let q = rng.config(&dh);
        let (a, b) = (dh.fk_pose(&q).unwrap(), urdf.fk_pose(&q).unwrap());
        assert!((a - b).abs().max() < 1e-9, "{a} vs {b}");
        let c: Vec<[f64; JET_LEN]> = (0..6).map(|j| std::array::from_fn(|r| if r == 0 { q[j] } else { rng.uniform(-2.0, 2.0) })).collect();
        let (ja, jb) = (dh.tool_jet(&poly_jet(&c, 0.0), 4), urdf.tool_jet(&poly_jet(&c, 0.0), 4));
        for k in 0..JET_LEN {
            for r in 0..3 {
                assert!((ja[k][r] - jb[k][r]).abs() <= 1e-9 * (1.0 + ja[k][r].abs()), "order {k}: {} vs {}", ja[k][r], jb[k][r]);
            }
        }
    }
}

#[test]
fn urdf_robots_solve_ik_and_keep_the_reach_test() {
    let robot = urdf_robot(&dh_as_urdf(&ur5e_dh()), Isometry3::identity());
    let q0 = [0.3, -1.2, 1.4, -1.6, -1.5, 0.2];
    let p0 = robot.fk_position(&q0).unwrap();
    let path: Vec<Point> = (0..20).map(|i| [p0[0] + 2.0 * i as f64, p0[1] - i as f64, p0[2]]).collect();
    let q = robot.ik_path(&path, Some(&q0), &IkOptions::default()).unwrap();
    for (i, p) in path.iter().enumerate() {
        assert!(dist(&robot.fk_position(&q[6 * i..6 * i + 6]).unwrap(), p) < 1e-6);
    }
    assert!(robot.reach_error(0, &[0.0, 0.0, 5000.0], &IkOptions::default()).is_some());
    assert!(robot.reach_error(0, &p0, &IkOptions::default()).is_none());
}

#[test]
fn bad_urdfs_are_refused_naming_what_and_where() {
    let msg = |xml: &str, base: Option<&str>, tip: Option<&str>| UrdfChain::parse(xml, base, tip).unwrap_err().message().to_string();
    assert!(msg("<robot name='x'><link name='a'/>", None, None).contains("malformed"));
    let prismatic = ODD_URDF.replace(r#"name="j2" type="revolute""#, r#"name="j2" type="prismatic""#);
    let m = msg(&prismatic, None, None);
    assert!(m.contains("'j2'") && m.contains("prismatic"), "{m}");
    let floating = ODD_URDF.replace(r#"name="fix" type="fixed""#, r#"name="fix" type="floating""#);
    assert!(msg(&floating, None, None).contains("'fix'"));
    assert!(msg(ODD_URDF, Some("nowhere"), None).contains("'nowhere' is not a link"));
    assert!(msg(ODD_URDF, Some("d"), Some("b")).contains("not below"));
    let zero = ODD_URDF.replace(r#"<axis xyz="0.6 0.8 0"/>"#, r#"<axis xyz="0 0 0"/>"#);
    assert!(msg(&zero, None, None).contains("'j2': its axis"));
    let empty = ODD_URDF.replace(r#"lower="-2" upper="2.5""#, r#"lower="1" upper="1""#);
    let e = UrdfChain::parse(&empty, None, None).unwrap_err();
    assert!(e.message().contains("'j2'") && e.index() == Some(2), "{e:?}");
    // Two leaves as deep: which is the tip?
    let branch = ODD_URDF.replace("</robot>", r#"<link name="other"/><joint name="o" type="fixed"><parent link="e"/><child link="other"/></joint></robot>"#);
    assert!(msg(&branch, None, None).contains("give tip_link"));
    assert_eq!(UrdfChain::parse(&branch, None, Some("other")).unwrap().tip_link, "other");
    assert!(msg(ODD_URDF, Some("e"), Some("tip")).contains("no revolute"));
    // A limit a joint lacks names the joint by its URDF name.
    let c = UrdfChain::parse(ODD_URDF, None, None).unwrap();
    let mut lim = JointLimits { range_lo: c.range_lo.clone(), range_hi: c.range_hi.clone(), v_max: vec![3.0; 4], a_max: vec![5.0; 4], j_max: None };
    lim.a_max[1] = -1.0;
    let e = c.robot(lim, Isometry3::identity()).unwrap_err();
    assert!(e.message().contains("'j1'") && e.index() == Some(1), "{e:?}");
}

#[test]
fn six_joint_paths_hold_the_tools_orientation_and_four_joint_ones_do_not() {
    let robot = urdf_robot(&dh_as_urdf(&ur5e_dh()), Isometry3::identity());
    let opts = IkOptions::default();
    assert!(robot.holds_orientation(&opts) && !Robot::paper_arm(60.0).unwrap().holds_orientation(&opts));
    let q0 = [0.3, -1.2, 1.4, -1.6, -1.5, 0.2];
    let r0 = robot.fk_pose(&q0).unwrap().fixed_view::<3, 3>(0, 0).into_owned();
    let p0 = robot.fk_position(&q0).unwrap();
    let path: Vec<Point> = (0..40).map(|i| {
        let a = 0.15 * i as f64;
        [p0[0] + 60.0 * (a.cos() - 1.0), p0[1] + 60.0 * a.sin(), p0[2] + i as f64]
    }).collect();
    let q = robot.ik_path(&path, Some(&q0), &opts).unwrap();
    assert!(q[..6].iter().zip(&q0).all(|(a, b)| (a - b).abs() < 1e-12), "point 0 is q_start");
    for (i, p) in path.iter().enumerate() {
        let m = robot.fk_pose(&q[6 * i..6 * i + 6]).unwrap();
        assert!((m.fixed_view::<3, 3>(0, 0) - r0).abs().max() < 1e-9, "point {i}");
        assert!(dist(&[m[(0, 3)], m[(1, 3)], m[(2, 3)]], p) < 1e-9);
    }
    // Without a seed, point 0's own solution's orientation is kept.
    let q = robot.ik_path(&path[..4], None, &opts).unwrap();
    let first = robot.fk_pose(&q[..6]).unwrap();
    let last = robot.fk_pose(&q[q.len() - 6..]).unwrap();
    assert!((first.fixed_view::<3, 3>(0, 0) - last.fixed_view::<3, 3>(0, 0)).abs().max() < 1e-9);
}

// ------------------------------------------------------------------------ UR closed form

/// The UR5e of [`ur5e_dh`] in modified (Craig) D-H: row i holds `a_(i-1)`, `alpha_(i-1)`, `d_i`.
fn ur5e_modified() -> Robot {
    let s = ur5e_dh();
    let links: Vec<DhLink> = (0..6)
        .map(|i| {
            let (a, al) = if i == 0 { (0.0, 0.0) } else { (s[i - 1].a_mm, s[i - 1].alpha_rad) };
            DhLink::new(s[i].d_mm, a, al, 0.0)
        })
        .collect();
    Robot::from_dh(&links, Convention::Modified, limits(&[(-2.0 * PI, 2.0 * PI); 6]), Isometry3::identity(), Isometry3::identity()).unwrap()
}

/// UR-built chains in every form the library takes: D-H of both conventions, a URDF, with a
/// base, a tool and joint offsets.
fn ur_family() -> Vec<(&'static str, Robot)> {
    let tool = Isometry3::new(Vector3::new(10.0, -5.0, 120.0), Vector3::new(0.3, -0.2, 0.1));
    let base = Isometry3::new(Vector3::new(100.0, 50.0, -20.0), Vector3::new(0.0, 0.4, 0.2));
    let offsets: Vec<DhLink> = ur5e_dh().iter().zip([0.2, -FRAC_PI_2, 0.0, -FRAC_PI_2, 0.3, -0.1]).map(|(l, o)| DhLink::new(l.d_mm, l.a_mm, l.alpha_rad, o)).collect();
    let lim = || limits(&[(-2.0 * PI, 2.0 * PI); 6]);
    vec![
        ("ur5 D-H", ur5()),
        ("ur5e D-H, offsets, base and tool", Robot::from_dh(&offsets, Convention::Standard, lim(), base, tool).unwrap()),
        ("ur5e modified D-H", ur5e_modified()),
        ("ur5e URDF with a tool", urdf_robot(&dh_as_urdf(&ur5e_dh()), tool)),
    ]
}

#[test]
fn the_ur_closed_form_is_found_for_ur_built_chains_only() {
    for (name, robot) in ur_family() {
        assert!(robot.ur_closed_form().is_some(), "{name}: not recognised");
    }
    assert!(iiwa().ur_closed_form().is_none());
    assert!(craig_chain().ur_closed_form().is_none());
    assert!(odd_robot().ur_closed_form().is_none());
    assert!(Robot::paper_arm(60.0).unwrap().ur_closed_form().is_none());
    // Axes 1-3 no longer parallel: alpha of row 1 off by 1e-3 rad.
    let mut bent = ur5e_dh();
    bent[1].alpha_rad = 1e-3;
    let robot = Robot::from_dh(&bent, Convention::Standard, limits(&[(-PI, PI); 6]), Isometry3::identity(), Isometry3::identity()).unwrap();
    assert!(robot.ur_closed_form().is_none());
}

#[test]
fn the_ur_closed_form_finds_eight_exact_solutions_one_of_them_the_configuration() {
    let mut rng = Rng(0x5eed_0e11);
    for (name, robot) in ur_family() {
        let ur = robot.ur_closed_form().unwrap();
        let mut eight = 0;
        let cases = sweep() / 4;
        for _ in 0..cases {
            let q = rng.config(&robot);
            let target = robot.chain.forward(&q).tool;
            let mut sols = Vec::new();
            ur.for_each_solution(&target, q[5], |s| sols.push(s));
            if sols.len() == 8 {
                eight += 1;
            }
            let mut found = false;
            for s in &sols {
                let f = robot.chain.forward(s).tool;
                let mm = (f.p - target.p).norm();
                let rad = super::dls::rotation_vector(&(f.r * target.r.transpose())).norm();
                assert!(mm < 1e-8 && rad < 1e-10, "{name}: a solution misses by {mm:e} mm, {rad:e} rad at q = {q:?}");
                // The polish to the IK tolerance is one or two iterations.
                let polish = super::dls::Dls::new(&robot, &IkOptions::default(), false).solve(&super::dls::Target::Pose(target), s);
                assert!(polish.converged && polish.iterations <= 2, "{name}: {polish:?}");
                let off = (0..6).map(|j| (s[j] - q[j] + PI).rem_euclid(2.0 * PI) - PI).fold(0.0f64, |m, v| m.max(v.abs()));
                found |= off < 1e-7;
            }
            assert!(found, "{name}: q = {q:?} is not among the {} solutions", sols.len());
        }
        // All eight where the other shoulder's elbow reaches too: most random configurations.
        assert!(eight as f64 >= 0.5 * cases as f64, "{name}: eight solutions in only {eight} of {cases}");
    }
}

/// A pose path on a UR: a 300 mm line tilting and turning the tool, from `q0`.
fn ur_pose_path(robot: &Robot, q0: &[f64], n: usize, turn: f64) -> (Vec<Point>, Vec<nalgebra::Matrix3<f64>>) {
    let start = robot.chain.forward(q0).tool;
    (0..n)
        .map(|k| {
            let u = k as f64 / (n - 1) as f64;
            let p = start.p + Vector3::new(-150.0, 120.0, 80.0) * u;
            let r = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), turn * u) * nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), 0.4 * u);
            ([p.x, p.y, p.z], r.matrix() * start.r)
        })
        .unzip()
}

#[test]
fn the_ur_closed_form_and_the_numerical_ik_agree_along_a_path() {
    let q0 = [0.3, -1.6, 1.6, -1.57, -1.57, 0.2];
    for (name, robot) in ur_family() {
        let (pts, rot) = ur_pose_path(&robot, &q0, 61, 1.2);
        let closed = robot.ik_poses(&pts, &rot, Some(&q0), &IkOptions::default()).unwrap();
        let numerical = robot.ik_poses(&pts, &rot, Some(&q0), &IkOptions { method: IkMethod::Numerical, ..Default::default() }).unwrap();
        let diff = closed.iter().zip(&numerical).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(diff < 1e-7, "{name}: the closed form and the DLS differ by {diff} rad");
        for (k, qk) in closed.chunks(6).enumerate() {
            let f = robot.chain.forward(qk).tool;
            assert!((f.p - Vector3::from(pts[k])).norm() <= IK_TOL_MM, "{name}: point {k}");
            assert!(super::dls::rotation_vector(&(f.r * rot[k].transpose())).norm() <= IK_TOL_RAD, "{name}: point {k}");
        }
        // Coarse points (steps of about 0.5 rad) on one branch pass the continuity check.
        let coarse: Vec<usize> = (0..61).step_by(15).collect();
        let (cp, cr): (Vec<Point>, Vec<_>) = coarse.iter().map(|&k| (pts[k], rot[k])).unzip();
        let q = robot.ik_poses(&cp, &cr, Some(&q0), &IkOptions::default()).unwrap();
        for (c, &k) in coarse.iter().enumerate() {
            let d = (0..6).fold(0.0f64, |m, j| m.max((q[c * 6 + j] - closed[k * 6 + j]).abs()));
            assert!(d < 1e-7, "{name}: coarse point {c} left the branch by {d} rad");
        }
    }
}

#[test]
fn a_path_with_no_continuous_branch_is_refused_at_the_point_where_it_jumps() {
    // The tool spins about its axis 2 rad over the path from q5 = 2.0: on a UR whose last
    // joint turns only within [-pi, pi] the branch ends where q5 would pass pi. Another
    // solution exists there (q5 a turn back, or the wrist flipped) but is a jump.
    let q0 = [0.3, -1.6, 1.6, -1.57, -1.57, 2.0];
    let free = ur5();
    let mut r = [(-2.0 * PI, 2.0 * PI); 6];
    r[5] = (-PI, PI);
    let (d, _) = free.dh().unwrap();
    let tight = Robot::from_dh(d, Convention::Standard, limits(&r), Isometry3::identity(), Isometry3::identity()).unwrap();
    let start = free.chain.forward(&q0).tool;
    let n = 41;
    let (pts, rot): (Vec<Point>, Vec<_>) = (0..n)
        .map(|k| {
            let u = k as f64 / (n - 1) as f64;
            let p = start.p + Vector3::new(0.0, 60.0, 0.0) * u;
            ([p.x, p.y, p.z], start.r * *nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), 2.0 * u).matrix())
        })
        .unzip();
    // Where the continuous branch leaves [-pi, pi], by the unrestricted robot's DLS.
    let q = free.ik_poses(&pts, &rot, Some(&q0), &IkOptions { method: IkMethod::Numerical, ..Default::default() }).unwrap();
    let first_out = (0..n).find(|&k| q[k * 6 + 5].abs() > PI).expect("the spin passes pi");
    assert!(first_out > 5 && first_out < n - 5, "{first_out}");
    match tight.ik_poses(&pts, &rot, Some(&q0), &IkOptions::default()) {
        Err(PlanError::BranchJump { index, joint, message }) => {
            assert_eq!(index, first_out, "{message}");
            assert!(message.contains(&format!("point {first_out} ")), "{message}");
            assert!(joint < 6 && message.contains(&format!("joint {joint} jumps")), "{message}");
        }
        other => panic!("expected a branch jump at point {first_out}, got {other:?}"),
    }
    // The numerical IK stops at the range, and says so at the same point.
    match tight.ik_poses(&pts, &rot, Some(&q0), &IkOptions { method: IkMethod::Numerical, ..Default::default() }) {
        Err(e @ (PlanError::BranchJump { .. } | PlanError::JointRange { .. })) => assert_eq!(e.index(), Some(first_out), "{e:?}"),
        other => panic!("expected an error at point {first_out}, got {other:?}"),
    }
    // The check that goes on past failures finds the same point.
    let failures = tight.ik_pose_failures(&pts, &rot, Some(&q0), &IkOptions::default(), |_| false).unwrap();
    assert_eq!(failures.first().and_then(|e| e.index()), Some(first_out), "{failures:?}");
    // Unrestricted, the closed form follows the branch through pi.
    let closed = free.ik_poses(&pts, &rot, Some(&q0), &IkOptions::default()).unwrap();
    let diff = closed.iter().zip(&q).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(diff < 1e-7, "{diff}");
}

#[test]
fn a_seven_joint_arm_takes_the_pose_nearest_the_previous_joints() {
    // On the self-motion manifold of each pose, the solution is where the distance to the
    // previous point's joints is stationary: its step has no null-space component.
    let robot = iiwa();
    let q0 = [0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.0];
    let (pts, rot) = ur_pose_path(&robot, &q0, 81, 0.6);
    let q = robot.ik_poses(&pts, &rot, Some(&q0), &IkOptions::default()).unwrap();
    let mut worst = 0.0f64;
    for k in 1..81 {
        let (a, b) = (&q[(k - 1) * 7..k * 7], &q[k * 7..(k + 1) * 7]);
        let j = robot.jacobian(b).unwrap();
        let pinv = j.clone().pseudo_inverse(1e-12).unwrap();
        let step = nalgebra::DVector::from_iterator(7, b.iter().zip(a).map(|(x, y)| x - y));
        let null = &step - &pinv * (&j * &step);
        worst = worst.max(null.amax() / step.amax());
    }
    assert!(worst < 1e-6, "a step's null-space share is {worst}");
}

#[test]
fn fk_orientation_holds_at_half_turns() {
    // A tool pointing straight down is a half turn of the base frame: its rotation matrix is
    // symmetric, where nalgebra's iterative `from_matrix` stops at the identity (found on a
    // Panda pose path, whose turning then read a jump of pi between two equal orientations).
    let xml = dh_as_urdf(&ur5e_dh());
    let bare = urdf_robot(&xml, Isometry3::identity());
    let mut rng = 0x5EEDu64;
    let mut uniform = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    for case in 0..200 {
        let q: Vec<f64> = (0..6).map(|_| 2.0 * PI * uniform() - PI).collect();
        let r0 = nalgebra::Rotation3::from_matrix_unchecked(bare.fk_rotation(&q).unwrap());
        // The half turn about a random axis (horizontal in every other case: pointing down).
        let z = if case % 2 == 0 { 0.0 } else { uniform() - 0.5 };
        let axis = nalgebra::Unit::new_normalize(Vector3::new(uniform() - 0.5, uniform() - 0.5, z));
        let half = nalgebra::UnitQuaternion::from_axis_angle(&axis, PI);
        let tool = Isometry3::from_parts(nalgebra::Translation3::identity(), nalgebra::UnitQuaternion::from_rotation_matrix(&r0).inverse() * half);
        let robot = urdf_robot(&xml, tool);
        let got = robot.fk_orientation(&q).unwrap();
        assert!(got.angle_to(&half) < 1e-12, "case {case}: {:.3e} rad off the half turn", got.angle_to(&half));
        // Elsewhere too: the quaternion is the matrix's.
        let q2: Vec<f64> = (0..6).map(|_| 2.0 * PI * uniform() - PI).collect();
        let m = robot.fk_rotation(&q2).unwrap();
        let err = (robot.fk_orientation(&q2).unwrap().to_rotation_matrix().into_inner() - m).abs().max();
        assert!(err < 1e-12, "case {case}: the quaternion's matrix is {err:.3e} off");
    }
}
