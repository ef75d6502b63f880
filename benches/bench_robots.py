"""The issue's circle on the real cobots: a UR5e and a Franka Panda from their URDFs (the test
robots of ``tests/urdf_robots.py``), the tool's orientation at the start held.

For each: the duration, refits and time scale; planning time (median of ``--repeat`` runs after
one warm-up, and the IQR); every certified limit ratio; and the largest angle of the tool from
its start orientation sampled at 10 kHz by Pinocchio's FK of the same URDF (the ``pin`` wheel),
not ours.

    python benches/bench_robots.py [--repeat 15]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

import cobotraj as ct
from stats import describe, timeit

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from urdf_robots import PANDA_JOINTS, PANDA_LIMITS, UR5E_JOINTS, PinocchioFk, panda_urdf, ur5e_urdf  # noqa: E402

UR5E_START = np.array([0.3, -1.6, 1.6, -1.57, -1.57, 0.0])
PANDA_READY = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])


def circle(p0: np.ndarray, radius: float = 50.0, n: int = 73) -> np.ndarray:
    """A circle of ``radius`` mm in the base's xy plane through ``p0``, ``n`` points."""
    th = np.linspace(0.0, 2 * np.pi, n)
    return p0 + np.column_stack([radius * (np.cos(th) - 1), radius * np.sin(th), np.zeros_like(th)])


def angle(r0: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Angles (rad) between r0 and each of r (m, 3, 3), accurate near 0."""
    f = np.linalg.norm(r - r0, axis=(1, 2))
    return 2.0 * np.arcsin(np.clip(f / (2.0 * np.sqrt(2.0)), 0.0, 1.0))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=15)
    args = ap.parse_args()
    cases = {
        "UR5e": (ct.Robot.from_urdf(ur5e_urdf(), a_max=2.0), PinocchioFk(ur5e_urdf(), UR5E_JOINTS, "tool0"), UR5E_START),
        "Panda": (
            ct.Robot.from_urdf(panda_urdf(), tip_link="panda_hand_tcp", joint_limits=PANDA_LIMITS),
            PinocchioFk(panda_urdf(), PANDA_JOINTS, "panda_hand_tcp"),
            PANDA_READY,
        ),
    }
    print(f"circle: 73 points, 50 mm radius, 200 mm/s, 100 mm/s^2, from q_start; {args.repeat} runs")
    for name, (robot, ref, q0) in cases.items():
        path = circle(robot.fk(q0))
        plan = lambda: ct.plan(path, robot, 200.0, 100.0, q_start=q0)  # noqa: E731
        times = timeit(plan, args.repeat)
        traj = plan()
        s = traj.sample(10_000.0)
        err = angle(ref.poses(q0)[0, :3, :3], ref.poses(s.q)[:, :3, :3]).max()
        print(f"{name}: duration {traj.duration:.4f} s, refits {len(traj._core.rounds) - 1}, scale {traj._core.time_scale:.4f}; "
              f"plan {describe(times, unit='ms')}; orientation error (Pinocchio, 10 kHz) {err:.2e} rad")
        print("  limit ratios: " + ", ".join(f"{k} {v:.4f}" for k, v in traj.report()["limit_ratios"].items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
