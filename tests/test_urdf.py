"""Robots from URDF (issue 14, item 2): the chain between two links, its limits, its errors;
judged by Pinocchio's FK of the same URDF (not ours), and by planning on it with an independent
10 kHz check."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import cobotraj as ct
from helpers import path_deviation
from urdf_robots import (
    PANDA_A_MAX,
    PANDA_J_MAX,
    PANDA_JOINTS,
    PANDA_LIMITS,
    PANDA_Q_HI,
    PANDA_Q_LO,
    PANDA_V,
    UR5E_DH,
    UR5E_JOINTS,
    UR5E_LIMITS_YAML,
    PinocchioFk,
    panda_urdf,
    ur5e_urdf,
)

pytest.importorskip("pinocchio")

TOOL = np.array([[1.0, 0, 0, 0], [0, 0, -1, 10.0], [0, 1, 0, 120.0], [0, 0, 0, 1]])  # a 120 mm tool, turned


def ur5e(**kw) -> ct.Robot:
    return ct.Robot.from_urdf(ur5e_urdf(), a_max=kw.pop("a_max", 2.0), **kw)


def panda(**kw) -> ct.Robot:
    return ct.Robot.from_urdf(panda_urdf(), tip_link="panda_hand_tcp", joint_limits=PANDA_LIMITS, **kw)


def test_names_and_limits_come_from_the_urdf():
    r = ur5e()
    assert r.joint_names == UR5E_JOINTS
    assert r.dof == 6 and r.dh is None and r.convention is None
    assert np.allclose(r.joint_ranges[1], [-2 * np.pi, 2 * np.pi]) and np.allclose(r.joint_ranges[2], [-np.pi, np.pi])
    assert np.all(r.v_max == 3.14) and np.all(r.a_max == 2.0) and r.j_max is None
    p = panda()
    assert p.joint_names == PANDA_JOINTS
    assert np.allclose(p.joint_ranges, np.column_stack([PANDA_Q_LO, PANDA_Q_HI]))
    assert np.allclose(p.v_max, PANDA_V) and np.allclose(p.a_max, PANDA_A_MAX) and np.allclose(p.j_max, PANDA_J_MAX)


@pytest.mark.parametrize("which", ["ur5e", "panda", "ur5e_tool"])
def test_fk_matches_pinocchio(which):
    rng = np.random.default_rng(7)
    if which == "panda":
        robot, ref = panda(), PinocchioFk(panda_urdf(), PANDA_JOINTS, "panda_hand_tcp")
    else:
        tool = TOOL if which == "ur5e_tool" else None
        robot, ref = ur5e(tool=tool), PinocchioFk(ur5e_urdf(), UR5E_JOINTS, "tool0", tool)
    lo, hi = robot.joint_ranges.T
    q = rng.uniform(lo, hi, (500, robot.dof))
    assert np.abs(robot.fk_pose(q) - ref.poses(q)).max() < 1e-9


def test_the_ur5e_urdf_is_its_published_dh_table():
    # ur_description's base_link is turned by pi about z from the D-H base.
    dh = ct.Robot.from_dh(UR5E_DH, joint_ranges=np.tile([-6.0, 6.0], (6, 1)), v_max=3.0, a_max=2.0,
                          base=np.diag([-1.0, -1.0, 1.0, 1.0]))
    q = np.random.default_rng(3).uniform(-3, 3, (300, 6))
    assert np.abs(dh.fk_pose(q) - ur5e().fk_pose(q)).max() < 1e-9


def test_limits_from_a_joint_limits_yaml_file_and_the_arguments(tmp_path):
    pytest.importorskip("yaml")
    f = tmp_path / "joint_limits.yaml"
    f.write_text(UR5E_LIMITS_YAML)
    r = ct.Robot.from_urdf(ur5e_urdf(), joint_limits=f)
    assert np.allclose(r.a_max, [2.0, 2.0, 3.0, 4.0, 4.0, 4.0])
    # Arguments override the file, the file overrides the URDF.
    r = ct.Robot.from_urdf(ur5e_urdf(), joint_limits=f, a_max=1.5, v_max=[1, 2, 3, 3, 3, 3])
    assert np.all(r.a_max == 1.5) and np.allclose(r.v_max, [1, 2, 3, 3, 3, 3])
    # From a file path, and the XML read from a file too.
    u = tmp_path / "ur5e.urdf"
    u.write_text(ur5e_urdf())
    assert ct.Robot.from_urdf(u, joint_limits=str(f)).joint_names == UR5E_JOINTS


def test_missing_and_partial_limits_name_the_joint():
    with pytest.raises(ct.InvalidInput, match=r"joint 0 \('shoulder_pan_joint'\) has no a_max") as e:
        ct.Robot.from_urdf(ur5e_urdf())
    assert e.value.index == 0
    partial = {"joint_limits": {"elbow_joint": {"has_jerk_limits": True, "max_jerk": 100.0}}}
    with pytest.raises(ct.InvalidInput, match="joint 0 .* no j_max") as e:
        ct.Robot.from_urdf(ur5e_urdf(), a_max=2.0, joint_limits=partial)
    with pytest.raises(ct.InvalidInput, match="'wrist_1_joint'") as e:
        ct.Robot.from_urdf(ur5e_urdf(), a_max=[2, 2, 2, -1, 2, 2])
    assert e.value.index == 3
    no_velocity = ur5e_urdf().replace('velocity="3.14"', 'velocity="0.0"', 1)
    with pytest.raises(ct.InvalidInput, match=r"joint 0 \('shoulder_pan_joint'\) has no v_max"):
        ct.Robot.from_urdf(no_velocity, a_max=2.0)
    assert ct.Robot.from_urdf(no_velocity, a_max=2.0, v_max=3.0).v_max[0] == 3.0


def test_bad_urdfs_say_what_and_where(tmp_path):
    cases = [
        ("<robot name='x'><link name='a'/>", {}, "malformed"),
        (ur5e_urdf(), {"tip_link": "nowhere"}, "'nowhere' is not a link"),
        (ur5e_urdf(), {"base_link": "tool0", "tip_link": "base_link"}, "not below"),
        (panda_urdf(), {"tip_link": "panda_leftfinger"}, "'panda_finger_joint1' .* is prismatic"),
        (panda_urdf(), {}, "give tip_link"),
        (ur5e_urdf().replace('type="revolute"', 'type="floating"', 1), {}, "'shoulder_pan_joint' .* is floating"),
        (str(tmp_path / "missing.urdf"), {}, "no such file"),
    ]
    for xml, kw, match in cases:
        with pytest.raises(ct.InvalidInput, match=match):
            ct.Robot.from_urdf(xml, a_max=2.0, **kw)
    with pytest.raises(ct.InvalidInput, match="tip_link must be"):
        ct.Robot.from_urdf(ur5e_urdf(), a_max=2.0, tip_link=3)


def test_urdf_robots_pickle_and_print():
    r = panda(tool=TOOL)
    r2 = pickle.loads(pickle.dumps(r))
    q = np.random.default_rng(1).uniform(PANDA_Q_LO, PANDA_Q_HI, (50, 7))
    assert np.array_equal(r.fk_pose(q), r2.fk_pose(q)) and r2.joint_names == PANDA_JOINTS
    assert "panda_link0 to panda_hand_tcp" in repr(r)


@pytest.mark.parametrize("which", ["ur5e", "panda"])
def test_plans_on_urdf_robots_hold_every_limit_under_pinocchio(which):
    robot, ref = (ur5e(), PinocchioFk(ur5e_urdf(), UR5E_JOINTS, "tool0")) if which == "ur5e" else (
        panda(), PinocchioFk(panda_urdf(), PANDA_JOINTS, "panda_hand_tcp"))
    # From the robot's joints: a UR5e elbow up, the Panda in its "ready" pose.
    q_start = np.array([0.3, -1.6, 1.6, -1.57, -1.57, 0.0]) if which == "ur5e" else np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])
    start = robot.fk(q_start)
    th = np.linspace(0.0, 2 * np.pi, 73)
    path = start + np.column_stack([50 * np.cos(th) - 50, 50 * np.sin(th), np.zeros_like(th)])
    v_max, a_max = 200.0, 100.0
    traj = ct.plan(path, robot, v_max, a_max, q_start=q_start)
    assert np.abs(traj.q(0.0) - q_start).max() < 1e-9
    n = int(np.ceil(traj.duration * 10_000.0)) + 1
    t = np.linspace(0.0, traj.duration, n)
    dt = t[1] - t[0]
    bs = traj.to_scipy()
    q, qd, qdd = bs(t), bs(t, 1), bs(t, 2)
    x = ref.fk(q)
    lo, hi = robot.joint_ranges.T
    assert np.all(q >= lo) and np.all(q <= hi)
    assert np.max(np.abs(qd) / robot.v_max) <= 1.0 + 1e-9
    assert np.max(np.abs(qdd) / robot.a_max) <= 1.0 + 1e-9
    v = np.linalg.norm(np.diff(x, axis=0), axis=1) / dt
    a = np.linalg.norm(x[2:] - 2 * x[1:-1] + x[:-2], axis=1) / dt**2
    assert v.max() <= v_max * (1 + 1e-6) and a.max() <= a_max * (1 + 1e-3)
    assert path_deviation(x, path) <= ct.DEFAULT_TOLERANCE_MM * (1 + 1e-6)
    assert max(traj.report()["limit_ratios"].values()) >= 0.99
