"""Python-level benchmark of stage 3 against the Robotics Toolbox for Python, same run.

- cobotraj closed-form IK of the 686-point reference path (paper arm);
- cobotraj numerical IK (damped least squares, position only, seeded from the previous point)
  per point along a path, for a UR5-like 6-DOF chain;
- cobotraj FK + Jacobian per point;
- RTB (optional, ``pip install roboticstoolbox-python``): ``DHRobot.ikine_LM`` (Python) and
  ``DHRobot.ik_LM`` (C++) per point on the same chain and targets, position-only mask, each
  answer checked with FK (RTB 1.5.0's ``ik_LM`` applied the tool transform twice; we give it no
  tool, so that bug cannot bite here, and report the FK error anyway).

Reports median, IQR and worst, and ratios to cobotraj.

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
    th = np.linspace(0, 2 * PI, 200)
    start = ur5.fk(Q0)
    ur5_path = start + 100.0 * np.c_[np.cos(th) - 1, np.sin(th), np.zeros_like(th)]
    n = len(ur5_path)
    t_num = timeit(lambda: ur5.ik(ur5_path, seed=Q0), rep)
    q_path = ur5.ik(ur5_path, seed=Q0)
    print(f"numerical IK (DLS), UR5, 200-point circle:      {describe(t_num, n)} per point")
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
    targets = [SE3(*(p / 1000)) for p in ur5_path]
    mask = [1, 1, 1, 0, 0, 0]

    def rtb_solve(method: str) -> np.ndarray:
        q = Q0.copy()
        out = np.empty((n, 6))
        for k, tgt in enumerate(targets):
            if method == "ikine_LM":
                sol = robot.ikine_LM(tgt, q0=q, mask=mask)
                q = sol.q
            else:
                q, *_ = robot.ik_LM(tgt, q0=q, mask=mask)
            out[k] = q
        return out

    for method, reps in (("ikine_LM", max(3, rep // 10)), ("ik_LM", rep)):
        ts = timeit(lambda: rtb_solve(method), reps)
        q_rtb = rtb_solve(method)
        err_mm = np.max(np.linalg.norm(ur5.fk(q_rtb) - ur5_path, axis=1))
        ratio = statistics.median(ts) / statistics.median(t_num)
        print(f"RTB {method:9s} UR5, same targets:             {describe(ts, n)} per point"
              f"   ({ratio:.1f}x cobotraj's DLS; max FK error {err_mm:.2e} mm)")


if __name__ == "__main__":
    main()
