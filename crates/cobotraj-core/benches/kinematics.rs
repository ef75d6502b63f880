//! Criterion benches of stage 3 (kinematics): closed-form IK of the 686-point reference path on
//! the paper's arm (target ≤ 30 µs; peers: numpy 50 µs, RTB `ik_LM` 14 µs per point), the same
//! path through the numerical IK (DLS, seeded from the previous point) on the paper arm and a
//! UR5-like 6-DOF chain, and on the UR5 through the UR family's closed form (its orientation
//! held: a pose per point); FK + Jacobian per configuration; and the same UR5 from a URDF
//! (joint frames) against its D-H table: FK and the certificate's order-4 tool jets.

use std::f64::consts::FRAC_PI_2;

use cobotraj_core::kinematics::{Convention, DhLink, IkMethod, IkOptions, JointLimits, Robot, UrdfChain, JET_LEN};
use cobotraj_core::path::{reference_path, Point};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use nalgebra::Isometry3;
use std::hint::black_box;

/// UR5-like chain (standard D-H, mm).
fn ur5() -> Robot {
    let d = [89.159, 0.0, 0.0, 109.15, 94.65, 82.3];
    let a = [0.0, -425.0, -392.25, 0.0, 0.0, 0.0];
    let al = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0];
    let links: Vec<DhLink> = (0..6)
        .map(|i| DhLink::new(d[i], a[i], al[i], 0.0))
        .collect();
    let tau = 2.0 * std::f64::consts::PI;
    let limits = JointLimits {
        range_lo: vec![-tau; 6],
        range_hi: vec![tau; 6],
        v_max: vec![3.0; 6],
        a_max: vec![5.0; 6],
        j_max: None,
    };
    Robot::from_dh(
        &links,
        Convention::Standard,
        limits,
        Isometry3::identity(),
        Isometry3::identity(),
    )
    .unwrap()
}

/// A configuration reaching the reference path's point 0 whose orientation the UR5 can hold
/// along the whole path away from singularities.
const UR5_SEED: [f64; 6] = [0.025, -2.18, 3.51, -0.91, -1.10, 0.0];

fn bench_ik(c: &mut Criterion) {
    let path: Vec<Point> = reference_path();
    let arm = Robot::paper_arm(60.0).unwrap();
    let ur = ur5();
    let opts = IkOptions::default();
    let numerical = IkOptions {
        method: IkMethod::Numerical,
        ..opts
    };
    let mut g = c.benchmark_group("ik_reference_686");
    g.throughput(Throughput::Elements(path.len() as u64));
    g.bench_function("paper_arm_closed_form", |b| {
        b.iter(|| arm.ik_path(black_box(&path), None, &opts).unwrap())
    });
    let arm_seed = arm.ik_path(&path[..1], None, &opts).unwrap();
    g.bench_function("paper_arm_dls", |b| {
        b.iter(|| {
            arm.ik_path(black_box(&path), Some(&arm_seed), &numerical)
                .unwrap()
        })
    });
    g.bench_function("ur5_dls", |b| {
        b.iter(|| {
            ur.ik_path(black_box(&path), Some(&UR5_SEED), &numerical)
                .unwrap()
        })
    });
    g.bench_function("ur5_closed_form", |b| {
        b.iter(|| ur.ik_path(black_box(&path), Some(&UR5_SEED), &opts).unwrap())
    });
    g.finish();
}

fn bench_fk(c: &mut Criterion) {
    let path = reference_path();
    let mut g = c.benchmark_group("fk_686");
    g.throughput(Throughput::Elements(path.len() as u64));
    for (name, robot, seed) in [
        ("paper_arm", Robot::paper_arm(60.0).unwrap(), None),
        ("ur5", ur5(), Some(&UR5_SEED[..])),
    ] {
        let q = robot.ik_path(&path, seed, &IkOptions::default()).unwrap();
        g.bench_function(format!("{name}_fk_positions"), |b| {
            b.iter(|| robot.fk_positions(black_box(&q)).unwrap())
        });
        let qd = vec![0.1; q.len()];
        g.bench_function(format!("{name}_tool_accelerations"), |b| {
            b.iter(|| robot.tool_accelerations(black_box(&q), &qd, &qd).unwrap())
        });
        let n = robot.dof();
        g.bench_function(format!("{name}_fk_pose_and_jacobian"), |b| {
            b.iter(|| {
                q.chunks_exact(n)
                    .map(|qi| {
                        let m = robot.fk_pose(black_box(qi)).unwrap();
                        let j = robot.jacobian(qi).unwrap();
                        m[(0, 3)] + j[(0, 0)]
                    })
                    .sum::<f64>()
            })
        });
        let v = vec![[100.0, 50.0, 0.0]; path.len()];
        g.bench_function(format!("{name}_joint_velocities"), |b| {
            b.iter(|| robot.joint_velocities(black_box(&q), &v, false).unwrap())
        });
    }
    g.finish();
}

/// The UR5 of [`ur5`] as a URDF: joint i at the row before it, `RotZ(q) TransZ(d) TransX(a)
/// RotX(alpha)` = origin `xyz = (a, 0, d)`, `rpy = (alpha, 0, 0)`, in metres.
fn ur5_urdf() -> Robot {
    let d = [89.159, 0.0, 0.0, 109.15, 94.65, 82.3];
    let a = [0.0, -425.0, -392.25, 0.0, 0.0, 0.0];
    let al = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0];
    let mut x = String::from(r#"<robot name="ur5"><link name="l0"/>"#);
    for i in 0..6 {
        let o = if i == 0 { String::new() } else { format!(r#"<origin xyz="{} 0 {}" rpy="{} 0 0"/>"#, a[i - 1] / 1e3, d[i - 1] / 1e3, al[i - 1]) };
        x += &format!(r#"<link name="l{}"/><joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{}"/>{o}<axis xyz="0 0 1"/><limit lower="-6.3" upper="6.3" velocity="3" effort="1"/></joint>"#, i + 1, i + 1);
    }
    x += &format!(r#"<link name="tool0"/><joint name="f" type="fixed"><parent link="l6"/><child link="tool0"/><origin xyz="0 0 {}"/></joint></robot>"#, d[5] / 1e3);
    let c = UrdfChain::parse(&x, None, None).unwrap();
    let limits = JointLimits { range_lo: c.range_lo.clone(), range_hi: c.range_hi.clone(), v_max: vec![3.0; 6], a_max: vec![5.0; 6], j_max: None };
    c.robot(limits, Isometry3::identity()).unwrap()
}

fn bench_urdf(c: &mut Criterion) {
    let path = reference_path();
    let mut g = c.benchmark_group("ur5_dh_vs_urdf_686");
    g.throughput(Throughput::Elements(path.len() as u64));
    let q = ur5().ik_path(&path, Some(&UR5_SEED), &IkOptions::default()).unwrap();
    for (name, robot) in [("dh", ur5()), ("urdf", ur5_urdf())] {
        g.bench_function(format!("{name}_fk_positions"), |b| b.iter(|| robot.fk_positions(black_box(&q)).unwrap()));
        let jets: Vec<[f64; JET_LEN]> = q.iter().map(|&v| [v, 0.3, -0.2, 0.1, 0.05]).collect();
        g.bench_function(format!("{name}_tool_jets_order4"), |b| {
            b.iter(|| jets.chunks_exact(6).map(|j| robot.tool_jet(black_box(j), 4)[4][0]).sum::<f64>())
        });
    }
    g.finish();
}

criterion_group!(benches, bench_ik, bench_fk, bench_urdf);
criterion_main!(benches);
