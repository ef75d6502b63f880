"""A position path on a 6- or 7-joint arm holds the tool's orientation at point 0 (issue 14:
"a (N, 3) path on a 6-DOF arm holds the first point's orientation"), judged between the knots
by Pinocchio's FK at 10 kHz."""

from __future__ import annotations

import numpy as np
import pytest

import cobotraj as ct
from urdf_robots import PANDA_JOINTS, PANDA_LIMITS, UR5E_JOINTS, PinocchioFk, panda_urdf, ur5e_urdf

pytest.importorskip("pinocchio")

UR5E_START = np.array([0.3, -1.6, 1.6, -1.57, -1.57, 0.0])
PANDA_READY = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])


def angle(r0: np.ndarray, r: np.ndarray) -> np.ndarray:
    """The angle (rad) between orientation r0 and each of r (m, 3, 3): |R - R0|_F = 2 sqrt(2)
    sin(angle / 2), accurate near 0 (arccos of the trace is not, below 3e-8)."""
    f = np.linalg.norm(r - r0, axis=(1, 2))
    return 2.0 * np.arcsin(np.clip(f / (2.0 * np.sqrt(2.0)), 0.0, 1.0))


def circle(p0: np.ndarray, radius: float = 50.0, n: int = 73) -> np.ndarray:
    th = np.linspace(0.0, 2 * np.pi, n)
    return p0 + np.column_stack([radius * (np.cos(th) - 1), radius * np.sin(th), np.zeros_like(th)])


@pytest.mark.parametrize("which", ["ur5e", "panda"])
def test_the_tool_keeps_its_orientation_between_the_knots(which):
    if which == "ur5e":
        robot, ref, q0 = ct.Robot.from_urdf(ur5e_urdf(), a_max=2.0), PinocchioFk(ur5e_urdf(), UR5E_JOINTS, "tool0"), UR5E_START
    else:
        robot = ct.Robot.from_urdf(panda_urdf(), tip_link="panda_hand_tcp", joint_limits=PANDA_LIMITS)
        ref, q0 = PinocchioFk(panda_urdf(), PANDA_JOINTS, "panda_hand_tcp"), PANDA_READY
    traj = ct.plan(circle(robot.fk(q0)), robot, 200.0, 100.0, q_start=q0)
    s = traj.sample(10_000.0)
    poses = ref.poses(s.q)
    err = angle(ref.poses(q0)[0, :3, :3], poses[:, :3, :3])
    assert err.max() < 1e-6, err.max()
    # At the knots, to the IK's tolerance.
    knots = ref.poses(traj.q(traj.planned_times))
    assert angle(ref.poses(q0)[0, :3, :3], knots[:, :3, :3]).max() < 1e-8


def test_the_issues_ur5_circle_keeps_its_tool_axis():
    # The README's UR5 (its TOML's D-H table), a 100 mm circle at z = 200 mm: the tool's z axis
    # swung through 17 degrees when the IK solved positions only.
    pi = np.pi
    dh = [[89.159, 0, pi / 2, 0], [0, -425, 0, 0], [0, -392.25, 0, 0], [109.15, 0, pi / 2, 0], [94.65, 0, -pi / 2, 0], [82.3, 0, 0, 0]]
    ur5 = ct.Robot.from_dh(dh, joint_ranges=[[-6.283, 6.283]] * 2 + [[-3.1416, 3.1416]] + [[-6.283, 6.283]] * 3, v_max=3.14, a_max=[5, 5, 5, 8, 8, 8])
    th = np.linspace(0, 2 * pi, 73)
    path = np.column_stack([-450 + 50 * np.cos(th), -150 + 50 * np.sin(th), np.full_like(th, 200.0)])
    traj = ct.plan(path, ur5, 200.0, 100.0)
    r = ur5.fk_pose(traj.sample(10_000.0).q)[:, :3, :3]
    assert np.degrees(angle(r[0], r)).max() < 1e-4


def test_a_held_orientation_out_of_reach_says_q_start_chooses_it():
    robot = ct.Robot.from_urdf(ur5e_urdf(), a_max=2.0)
    p0 = robot.fk(UR5E_START)
    far = np.array([p0, p0 + [0.0, 0.0, 400.0]])  # within the reach sphere, not with this orientation
    with pytest.raises(ct.UnreachablePoint, match="orientation at point 0 held: q_start") as e:
        ct.plan(far, robot, 200.0, 100.0, q_start=UR5E_START)
    assert e.value.index == 1


def test_a_wrist_singularity_is_refused_with_the_orientation_held():
    robot = ct.Robot.from_urdf(ur5e_urdf(), a_max=2.0)
    q = UR5E_START.copy()
    q[4] = 0.0  # wrist 2 at 0: wrist 1 and wrist 3 align
    with pytest.raises(ct.SingularityError, match=r"full \(position and orientation\) Jacobian") as e:
        ct.plan(circle(robot.fk(q), 20.0, 21), robot, 200.0, 100.0, q_start=q)
    assert e.value.index == 0
