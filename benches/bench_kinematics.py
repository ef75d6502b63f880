"""Python-level benchmark of stage 3 against the Robotics Toolbox for Python, same run.

- cobotraj closed-form IK of the 686-point reference path (paper arm);
- on a UR5-like 6-DOF chain, a 200-point circle with the tool's orientation held (every point
  a pose): the UR family's closed form (``method="auto"``) and damped least squares
  (``method="numerical"``), both seeded point to point, and a pose path turning the tool 1 rad
  about its axis on the same circle;
- cobotraj FK + Jacobian per point;
- RTB (optional, ``pip install roboticstoolbox-python``): ``DHRobot.ikine_LM`` (Python) and
  ``DHRobot.ik_LM`` (C++) per point on the same chain and the same pose targets (full 6-D),
  each answer checked with FK (RTB 1.5.0's ``ik_LM`` applied the tool transform twice; we give
  it no tool, so that bug cannot bite here, and report the FK error anyway).

Reports median, IQR and worst, and ratios to cobotraj's closed form.

    python benches/bench_kinematics.py [--repeat 50]
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np

import cobotraj as ct
from stats import describe, timeit

PI = np.pi
UR5_DH = np.array(
    [
        [89.159, 0.0, PI / 2, 0.0],
        [0.0, -425.0, 0.0, 0.0],
        [0.0, -392.25, 0.0, 0.0],
        [109.15, 0.0, PI / 2, 0.0],
        [94.65, 0.0, -PI / 2, 0.0],
        [82.3, 0.0, 0.0, 0.0],
    ]
)
Q0 = np.array([0.3, -1.2, 1.4, -0.5, 1.1, 0.4])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=50)
    args = ap.parse_args()
    rep = args.repeat

    arm = ct.Robot.paper_arm()
    path = ct.reference_path()
    t_cf = timeit(lambda: arm.ik(path), rep * 10)
    print(f"closed-form IK, reference path (686 points):   {describe(t_cf)} per path")

    ur5 = ct.Robot.from_dh(UR5_DH, joint_ranges=np.tile([-2 * PI, 2 * PI], (6, 1)), v_max=3.0, a_max=3.0)
    assert ur5.closed_form_ik == "ur"
    th = np.linspace(0, 2 * PI, 200)
    t0 = ur5.fk_pose(Q0)
    start = t0[:3, 3]
    ur5_path = start + 100.0 * np.c_[np.cos(th) - 1, np.sin(th), np.zeros_like(th)]
    n = len(ur5_path)
    poses = np.repeat(t0[None], n, axis=0)
    poses[:, :3, 3] = ur5_path
    turn = th / (2 * PI)  # 1 rad about the tool's z axis over the circle
    c, s_ = np.cos(turn), np.sin(turn)
    rz = np.zeros((n, 3, 3))
    rz[:, 0, 0], rz[:, 0, 1], rz[:, 1, 0], rz[:, 1, 1], rz[:, 2, 2] = c, -s_, s_, c, 1.0
    turning = poses.copy()
    turning[:, :3, :3] = t0[:3, :3] @ rz
    timings = {}
    for name, targets in (("circle, orientation held", poses), ("circle, tool turning 1 rad", turning)):
        t_cf = timeit(lambda: ur5.ik(targets, seed=Q0), rep)
        t_num = timeit(lambda: ur5.ik(targets, seed=Q0, method="numerical"), rep)
        gap = np.abs(ur5.ik(targets, seed=Q0) - ur5.ik(targets, seed=Q0, method="numerical")).max()
        timings[name] = t_cf
        ratio = statistics.median(t_num) / statistics.median(t_cf)
        print(f"UR5 {name}, 200 poses:")
        print(f"  closed form (UR family):                    {describe(t_cf, n)} per point")
        print(f"  damped least squares:                       {describe(t_num, n)} per point   ({ratio:.2f}x the closed form; largest difference {gap:.1e} rad)")
    q_path = ur5.ik(poses, seed=Q0)
    t_fkj = timeit(lambda: (ur5.fk(q_path), ur5.jacobian(q_path)), rep)
    print(f"FK + Jacobian, UR5:                             {describe(t_fkj, n)} per point")

    try:
        import roboticstoolbox as rtb
        from spatialmath import SE3
    except ImportError:
        print("roboticstoolbox-python not installed: RTB comparison skipped (pip install roboticstoolbox-python)")
        return
    links = [rtb.RevoluteDH(d=d / 1000, a=a / 1000, alpha=al, offset=off) for d, a, al, off in UR5_DH]
    robot = rtb.DHRobot(links, name="UR5-like")
    targets = []
    for m in poses:
        m = m.copy()
        m[:3, 3] /= 1000.0
        targets.append(SE3(m, check=False))

    def rtb_solve(method: str) -> np.ndarray:
        q = Q0.copy()
        out = np.empty((n, 6))
        for k, tgt in enumerate(targets):
            if method == "ikine_LM":
                sol = robot.ikine_LM(tgt, q0=q)
                q = sol.q
            else:
                q, *_ = robot.ik_LM(tgt, q0=q)
            out[k] = q
        return out

    t_cf = timings["circle, orientation held"]
    for method, reps in (("ikine_LM", max(3, rep // 10)), ("ik_LM", rep)):
        ts = timeit(lambda: rtb_solve(method), reps)
        q_rtb = rtb_solve(method)
        err_mm = np.max(np.linalg.norm(ur5.fk(q_rtb) - ur5_path, axis=1))
        ratio = statistics.median(ts) / statistics.median(t_cf)
        print(f"RTB {method:9s} UR5, same 200 poses:            {describe(ts, n)} per point"
              f"   ({ratio:.1f}x cobotraj's closed form; max FK error {err_mm:.2e} mm)")


if __name__ == "__main__":
    main()
