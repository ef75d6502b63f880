"""Pose paths (issue 14, item 1): positions with orientations, as (N, 7) x, y, z, qx, qy, qz, qw
or (N, 4, 4) matrices; slerp between the points on the path parameter; tool angular speed and
acceleration limits; the orientation tolerance. Judged independently: Pinocchio's FK of the
same URDF at 10 kHz, the path's orientation by scipy's Slerp at the sample's projection on the
input polyline, the angular velocity and acceleration by differences of Pinocchio's rotations."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import cobotraj as ct
from urdf_robots import UR5E_JOINTS, PinocchioFk, ur5e_urdf

pytest.importorskip("pinocchio")
Rotation = pytest.importorskip("scipy.spatial.transform").Rotation
Slerp = pytest.importorskip("scipy.spatial.transform").Slerp

UR5E_START = np.array([0.3, -1.6, 1.6, -1.57, -1.57, 0.0])
RATE_HZ = 10_000.0
ROBOT = ct.Robot.from_urdf(ur5e_urdf(), a_max=2.0)
REF = PinocchioFk(ur5e_urdf(), UR5E_JOINTS, "tool0")


def start_pose() -> tuple[np.ndarray, Rotation]:
    t = REF.poses(UR5E_START)[0]
    return t[:3, 3], Rotation.from_matrix(t[:3, :3])


def pose_path(offsets: np.ndarray, turns: np.ndarray) -> np.ndarray:
    """(N, 7) poses: the start position plus `offsets` (mm), the start orientation turned by
    the rotation vectors `turns` (rad) about the tool's own axes."""
    p0, r0 = start_pose()
    rots = r0 * Rotation.from_rotvec(turns)
    return np.column_stack([p0 + offsets, rots.as_quat()])


def independent_check(traj: ct.Trajectory, poses: np.ndarray, w_max=None, alpha_max=None, tolerance=0.1, orientation_tolerance=1e-3):
    """Largest position and orientation deviations and angular speed and acceleration at 10 kHz
    by Pinocchio, each against its limit (ratios)."""
    s = traj.sample(RATE_HZ)
    t = REF.poses(s.q)
    x, r = t[:, :3, 3], Rotation.from_matrix(t[:, :3, :3])
    pts = poses[:, :3]
    # The distance from the input polyline; the path's orientation (scipy's Slerp) at the
    # projection on the input segment the sample is on in time (a path that passes a place
    # twice, or turns back, has two orientations there: the one of the time is the path's).
    at = np.clip(np.searchsorted(traj.times, s.t, side="right") - 1, 0, len(pts) - 2)
    best = np.full(len(x), np.inf)
    quats = Rotation.from_quat(poses[:, 3:])
    ang = np.zeros(len(x))
    for i in range(len(pts) - 1):
        d = pts[i + 1] - pts[i]
        if d @ d == 0.0:
            continue
        u = np.clip((x - pts[i]) @ d / (d @ d), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(pts[i] + u[:, None] * d - x, axis=1))
        m = at == i
        if m.any():
            ang[m] = (Slerp([0.0, 1.0], quats[[i, i + 1]])(u[m]).inv() * r[m]).magnitude()
    dt = 1.0 / RATE_HZ
    w = (r[1:] * r[:-1].inv()).as_rotvec() / dt  # the mean angular velocity of each step
    out = {"path_deviation": best.max() / tolerance, "orientation_deviation": ang.max() / orientation_tolerance}
    if w_max is not None:
        out["tool_angular_speed"] = np.linalg.norm(w, axis=1).max() / w_max
    if alpha_max is not None:
        out["tool_angular_acceleration"] = np.linalg.norm(np.diff(w, axis=0), axis=1).max() / dt / alpha_max
    return out


def test_a_line_turning_about_the_tool_axis_follows_the_slerp():
    s = np.linspace(0.0, 1.0, 21)[:, None]
    poses = pose_path(s * [0.0, 150.0, 0.0], s * [0.0, 0.0, np.pi / 2])
    traj = ct.plan(poses, ROBOT, 200.0, 100.0, q_start=UR5E_START)
    rep = traj.report()
    checked = independent_check(traj, poses)
    for k, v in checked.items():
        assert v <= 1.0, (k, v)
        assert v <= rep["limit_ratios"][k] * (1 + 1e-6) + 1e-9, (k, v, rep["limit_ratios"][k])
    # The tool turned the quarter turn, and reached the end pose to the IK's tolerance.
    end = REF.poses(traj.q(traj.duration))[0]
    assert np.abs(end[:3, 3] - poses[-1, :3]).max() < 1e-6
    assert (Rotation.from_matrix(end[:3, :3]).inv() * Rotation.from_quat(poses[-1, 3:])).magnitude() < 1e-8


def test_angular_limits_bind_and_hold():
    s = np.linspace(0.0, 1.0, 21)[:, None]
    poses = pose_path(s * [0.0, 150.0, 0.0], s * [0.0, 0.0, np.pi / 2])
    free = ct.plan(poses, ROBOT, 200.0, 100.0, q_start=UR5E_START)
    traj = ct.plan(poses, ROBOT, 200.0, 100.0, q_start=UR5E_START, w_max=0.5, alpha_max=1.0)
    rep = traj.report()["limit_ratios"]
    assert traj.duration > free.duration
    assert max(rep["tool_angular_speed"], rep["tool_angular_acceleration"]) >= 0.99, rep
    checked = independent_check(traj, poses, w_max=0.5, alpha_max=1.0)
    assert checked["tool_angular_speed"] <= rep["tool_angular_speed"] * (1 + 1e-6), (checked, rep)
    # The acceleration by a second difference of rotations: within 1e-4 of the derivative's.
    assert checked["tool_angular_acceleration"] <= rep["tool_angular_acceleration"] * (1 + 1e-4), (checked, rep)


def test_the_three_input_forms_are_one_path_and_the_quaternion_sign_does_not_matter():
    s = np.linspace(0.0, 1.0, 9)[:, None]
    poses = pose_path(s * [80.0, 60.0, -40.0], s * [0.3, -0.2, 0.8])
    a = ct.plan(poses, ROBOT, 200.0, 100.0, q_start=UR5E_START)
    mats = np.tile(np.eye(4), (len(poses), 1, 1))
    mats[:, :3, :3] = Rotation.from_quat(poses[:, 3:]).as_matrix()
    mats[:, :3, 3] = poses[:, :3]
    b = ct.plan(mats, ROBOT, 200.0, 100.0, q_start=UR5E_START)
    flipped = poses.copy()
    flipped[1::2, 3:] *= -1.0
    c = ct.plan(flipped, ROBOT, 200.0, 100.0, q_start=UR5E_START)
    for other in (b, c):
        assert other.duration == pytest.approx(a.duration, rel=1e-9)
        np.testing.assert_allclose(other.q(a.planned_times), a.q(a.planned_times), atol=1e-7)


def test_a_position_path_and_a_pose_path_with_the_held_orientation_agree():
    s = np.linspace(0.0, 1.0, 11)[:, None]
    poses = pose_path(s * [0.0, 100.0, 50.0], np.zeros((11, 3)))
    a = ct.plan(poses[:, :3], ROBOT, 200.0, 100.0, q_start=UR5E_START)
    b = ct.plan(poses, ROBOT, 200.0, 100.0, q_start=UR5E_START)
    assert b.duration == pytest.approx(a.duration, rel=1e-6)
    assert a.report()["limit_ratios"]["orientation_deviation"] <= 1.0


def test_a_pose_trajectory_pickles_with_its_orientation_certificate():
    s = np.linspace(0.0, 1.0, 9)[:, None]
    poses = pose_path(s * [50.0, 50.0, 0.0], s * [0.0, 0.4, 0.4])
    traj = ct.plan(poses, ROBOT, 200.0, 100.0, q_start=UR5E_START, w_max=2.0, alpha_max=5.0, orientation_tolerance=2e-3)
    again = pickle.loads(pickle.dumps(traj))
    v0, v1 = traj.verify(), again.verify()
    assert v1["ok"] and set(v1["limit_ratios"]) == set(v0["limit_ratios"])
    for k in ("tool_angular_speed", "tool_angular_acceleration", "orientation_deviation"):
        assert v1["limit_ratios"][k] == pytest.approx(v0["limit_ratios"][k], rel=1e-3)


@pytest.mark.parametrize(
    "change, match, index",
    [
        (lambda p: p.__setitem__((3, 4), np.nan), "non-finite component qy", 3),
        (lambda p: p.__setitem__((2, slice(3, 7)), p[2, 3:] * 1.001), "norm", 2),
        (lambda p: p.__setitem__((4, slice(0, 7)), np.r_[p[3, :3], p[5, 3:]]), "repeats point 3's position", 4),
    ],
)
def test_bad_orientations_name_the_point(change, match, index):
    s = np.linspace(0.0, 1.0, 9)[:, None]
    poses = pose_path(s * [0.0, 100.0, 0.0], s * [0.0, 0.0, 1.0])
    change(poses)
    with pytest.raises(ct.InvalidInput, match=match) as e:
        ct.plan(poses, ROBOT, 200.0, 100.0, q_start=UR5E_START)
    assert e.value.index == index


def test_a_quaternion_within_1e_6_of_unit_norm_is_normalised():
    s = np.linspace(0.0, 1.0, 9)[:, None]
    poses = pose_path(s * [0.0, 100.0, 0.0], s * [0.0, 0.0, 1.0])
    poses[2, 3:] *= 1 + 5e-7
    ct.plan(poses, ROBOT, 200.0, 100.0, q_start=UR5E_START)


def test_bad_matrices_name_the_point():
    s = np.linspace(0.0, 1.0, 5)[:, None]
    poses = pose_path(s * [0.0, 100.0, 0.0], s * [0.0, 0.0, 1.0])
    mats = np.tile(np.eye(4), (5, 1, 1))
    mats[:, :3, :3] = Rotation.from_quat(poses[:, 3:]).as_matrix()
    mats[:, :3, 3] = poses[:, :3]
    bad = mats.copy()
    bad[3, :3, 0] *= -1.0  # a mirror
    with pytest.raises(ct.InvalidInput, match="not a rotation") as e:
        ct.plan(bad, ROBOT, 200.0, 100.0, q_start=UR5E_START)
    assert e.value.index == 3
    bad = mats.copy()
    bad[1, 3, 0] = 1.0
    with pytest.raises(ct.InvalidInput, match="homogeneous") as e:
        ct.plan(bad, ROBOT, 200.0, 100.0, q_start=UR5E_START)
    assert e.value.index == 1
    with pytest.raises(ct.InvalidInput, match=r"\(N, 7\)"):
        ct.plan(np.zeros((5, 6)), ROBOT, 200.0, 100.0)


def test_point_0_must_have_q_starts_orientation():
    s = np.linspace(0.0, 1.0, 5)[:, None]
    poses = pose_path(s * [0.0, 100.0, 0.0], np.tile([0.0, 0.0, 0.1], (5, 1)))
    with pytest.raises(ct.InvalidInput, match="q_start turns the tool") as e:
        ct.plan(poses, ROBOT, 200.0, 100.0, q_start=UR5E_START)
    assert e.value.index == 0


def test_a_pose_out_of_reach_and_a_wrist_singularity_name_the_point():
    s = np.linspace(0.0, 1.0, 5)[:, None]
    poses = pose_path(s * [0.0, 0.0, 500.0], s * [0.0, 0.0, 0.5])
    with pytest.raises((ct.UnreachablePoint, ct.JointRangeError), match="orientation the pose asks for") as e:
        ct.plan(poses, ROBOT, 200.0, 100.0, q_start=UR5E_START)
    assert e.value.index is not None and e.value.index > 0
    q = UR5E_START.copy()
    q[4] = 0.0  # wrist 2 at 0: wrist 1 and wrist 3 align
    t = REF.poses(q)[0]
    p = np.column_stack([t[:3, 3] + s * [0.0, 20.0, 0.0], np.tile(Rotation.from_matrix(t[:3, :3]).as_quat(), (5, 1))])
    with pytest.raises(ct.SingularityError) as e:
        ct.plan(p, ROBOT, 200.0, 100.0, q_start=q)
    assert e.value.index == 0


def test_the_paper_arm_takes_only_its_own_orientations():
    arm = ct.Robot.paper_arm()
    pts = np.array([[300.0, 0.0, 0.0], [300.0, 60.0, 0.0], [260.0, 60.0, 20.0]])
    q = arm.ik(pts)
    own = Rotation.from_matrix(arm.fk_pose(q)[:, :3, :3]).as_quat()
    traj = ct.plan(np.column_stack([pts, own]), arm, 200.0, 100.0)
    assert traj.duration == pytest.approx(ct.plan(pts, arm, 200.0, 100.0).duration, rel=1e-9)
    other = own.copy()
    other[2] = (Rotation.from_quat(own[2]) * Rotation.from_rotvec([0.2, 0.0, 0.0])).as_quat()
    with pytest.raises(ct.InvalidInput, match="holds its pitch") as e:
        ct.plan(np.column_stack([pts, other]), arm, 200.0, 100.0)
    assert e.value.index == 2


@st.composite
def pose_paths(draw):
    """Random pose paths from the start pose: 2-5 legs, each a line or a quarter arc
    (10-120 mm), turning about the tool axis and tilting (up to 0.6 and 0.3 rad per leg)."""
    pts, turns = [np.zeros(3)], [np.zeros(3)]
    for _ in range(draw(st.integers(2, 5))):
        length = draw(st.floats(10.0, 120.0))
        direction = np.array([draw(st.floats(-1, 1)), draw(st.floats(-1, 1)), draw(st.floats(-0.5, 0.5))])
        if np.linalg.norm(direction) < 0.1:
            direction = np.array([0.0, 1.0, 0.0])
        direction /= np.linalg.norm(direction)
        turn = np.array([draw(st.floats(-0.3, 0.3)), draw(st.floats(-0.3, 0.3)), draw(st.floats(-0.6, 0.6))])
        arc = draw(st.booleans())
        normal = np.cross(direction, [0.0, 0.0, 1.0])
        normal = normal / np.linalg.norm(normal) if np.linalg.norm(normal) > 1e-3 else np.array([1.0, 0.0, 0.0])
        start, start_turn = pts[-1], turns[-1]
        k = 8 if arc else 2
        for j in range(1, k + 1):
            f = j / k
            if arc:
                step = length * (np.sin(f * np.pi / 2) * direction + (1 - np.cos(f * np.pi / 2)) * normal)
            else:
                step = length * f * direction
            pts.append(start + step)
            turns.append(start_turn + f * turn)
    return pose_path(np.array(pts), np.array(turns))


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(pose_paths())
def test_random_pose_paths_hold_every_limit_at_10_khz(poses):
    try:
        traj = ct.plan(poses, ROBOT, 200.0, 100.0, q_start=UR5E_START, w_max=1.5, alpha_max=4.0)
    except (ct.UnreachablePoint, ct.JointRangeError, ct.SingularityError, ct.BranchJumpError):
        # A random leg may leave the workspace, or pass a wrist singularity where the IK
        # branch ends (found by a long run: joint 4 flipping by 3.02 rad at a condition number
        # of 1.9e3): refused, with its index, is correct.
        return
    rep = traj.report()["limit_ratios"]
    assert max(rep.values()) <= 1.0, rep
    checked = independent_check(traj, poses, w_max=1.5, alpha_max=4.0)
    assert checked["path_deviation"] <= 1.0 and checked["orientation_deviation"] <= 1.0, checked
    assert checked["tool_angular_speed"] <= 1.0 + 1e-6, checked
    assert checked["tool_angular_acceleration"] <= 1.0 + 1e-4, checked


def test_plan_batch_takes_pose_paths_beside_position_paths():
    s = np.linspace(0.0, 1.0, 9)[:, None]
    poses = pose_path(s * [0.0, 100.0, 0.0], s * [0.0, 0.0, 1.0])
    mats = np.tile(np.eye(4), (len(poses), 1, 1))
    mats[:, :3, :3] = Rotation.from_quat(poses[:, 3:]).as_matrix()
    mats[:, :3, 3] = poses[:, :3]
    bad = poses.copy()
    bad[4, 3:] *= 2.0
    out = ct.plan_batch([poses, poses[:, :3], mats, bad], ROBOT, 200.0, 100.0, q_start=UR5E_START, errors="return", threads=2)
    one = ct.plan(poses, ROBOT, 200.0, 100.0, q_start=UR5E_START)
    assert out[0].duration == pytest.approx(one.duration, rel=1e-12)
    assert out[2].duration == pytest.approx(one.duration, rel=1e-9)
    # The position path holds the start orientation; the pose path ends turned by 1 rad.
    turned = [Rotation.from_matrix(ROBOT.fk_pose(t.q(t.duration))[:3, :3]) for t in (out[0], out[1])]
    assert (turned[0].inv() * turned[1]).magnitude() == pytest.approx(1.0, abs=1e-6)
    assert isinstance(out[3], ct.InvalidInput) and out[3].index == 4 and out[3].path_index == 3


def test_the_cli_plans_a_pose_csv(tmp_path):
    from cobotraj.cli import main

    (tmp_path / "ur5e.urdf").write_text(ur5e_urdf())
    s = np.linspace(0.0, 1.0, 9)[:, None]
    poses = pose_path(s * [0.0, 100.0, 0.0], s * [0.0, 0.0, 1.0])
    path = tmp_path / "poses.csv"
    np.savetxt(path, poses, delimiter=",", header="x,y,z,qx,qy,qz,qw", comments="", fmt="%.17g")
    q0 = ",".join(repr(float(v)) for v in UR5E_START)
    argv = [str(path), "--robot", str(tmp_path / "ur5e.urdf"), "--joint-a-max", "2", f"--q-start={q0}", "--w-max", "1.0", "--out", str(tmp_path / "out")]
    assert main(["plan", *argv]) == 0
    assert (tmp_path / "out" / "trajectory.csv").exists() and (tmp_path / "out" / "joint_trajectory.yaml").exists()
    one = ct.plan(poses, ROBOT, 200.0, 100.0, q_start=UR5E_START, w_max=1.0)
    rows = np.loadtxt(tmp_path / "out" / "trajectory.csv", delimiter=",", skiprows=1)
    assert rows[-1, 0] == pytest.approx(one.duration, rel=1e-9)


# Found by this test: a straight line whose orientation starts turning at a point where the
# position does not turn. The tolerance's re-plans shortened pieces only at position corners,
# so the fit's rounding of the orientation's kink (0.02 rad) never shrank.
TURN_ON_A_LINE = np.array([
    [418.582403, 269.097721, 487.639451, 8.04835229e-01, -5.93498051e-01, -5.56765146e-04, 8.41468217e-05],
    [418.582403, 274.097721, 487.639451, 8.04835229e-01, -5.93498051e-01, -5.56765146e-04, 8.41468217e-05],
    [418.582403, 279.097721, 487.639451, 8.04835229e-01, -5.93498051e-01, -5.56765146e-04, 8.41468217e-05],
    [418.582403, 284.097721, 487.639451, 7.24561426e-01, -6.89209999e-01, -5.41930096e-04, 1.52904826e-04],
    [418.582403, 289.097721, 487.639451, 6.32981084e-01, -7.74167056e-01, -5.18638409e-04, 2.19276802e-04],
])


# Found by this test: on the Panda these legs end in a half turn of the base frame (the tool
# straight down), whose rotation matrix nalgebra's iterative quaternion read as the identity;
# the turning then jumped by pi between two equal orientations, the timing crawled there and
# the fit strayed 12 mm (`Robot::fk_orientation` reads it in closed form).
HALF_TURN_ON_A_LINE = np.array([
    [418.5824027778011, 269.0977213163732, 487.6394506795482, 0.8048352294061296, -0.5934980509139585, -0.0005567651457393819, 8.414682170854411e-05],
    [418.5824027778011, 274.0977213163732, 487.6394506795482, 0.8048352294061296, -0.5934980509139585, -0.000556765145739349, 8.414682170849942e-05],
    [418.5824027778011, 279.0977213163732, 487.6394506795482, 0.8048352294061296, -0.5934980509139585, -0.000556765145739316, 8.414682170845476e-05],
    [418.5824027778011, 284.0977213163732, 487.6394506795482, 0.7566992346582307, -0.6537629166598032, -0.0005486237093239558, 0.00012680749457888305],
    [418.5824027778011, 289.0977213163732, 487.6394506795482, 0.7040616891928698, -0.7101385926301765, -0.0005372185489094039, 0.00016871379855073676],
    [418.5824027778011, 294.0977213163732, 487.6394506795482, 0.7040616891928698, -0.7101385926301765, -0.0005372185489094039, 0.00016871379855073676],
    [418.5824027778011, 299.0977213163732, 487.6394506795482, 0.7040616891928698, -0.7101385926301765, -0.0005372185489094039, 0.00016871379855073676],
    [418.5824027778011, 304.0977213163732, 487.6394506795482, 0.7040616891928698, -0.7101385926301765, -0.0005372185489094039, 0.00016871379855073676],
    [418.5824027778011, 309.0977213163732, 487.6394506795482, 0.7040616891928698, -0.7101385926301765, -0.0005372185489094039, 0.00016871379855073676],
])


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(pose_paths())
@example(TURN_ON_A_LINE)
@example(HALF_TURN_ON_A_LINE)
def test_random_pose_paths_on_the_panda_hold_every_limit(poses):
    # The 7-joint arm: the same legs from its ready pose (the damped least squares from the
    # previous point's solution moves its remaining freedom as little as it can).
    from urdf_robots import PANDA_JOINTS, PANDA_LIMITS, panda_urdf

    panda = ct.Robot.from_urdf(panda_urdf(), tip_link="panda_hand_tcp", joint_limits=PANDA_LIMITS)
    ref = PinocchioFk(panda_urdf(), PANDA_JOINTS, "panda_hand_tcp")
    ready = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])
    t0, (p0, r0) = ref.poses(ready)[0], start_pose()
    # The legs as offsets and turns from the UR5e's start, moved onto the Panda's.
    rel = Rotation.from_matrix(t0[:3, :3]) * r0.inv()
    local = np.column_stack([t0[:3, 3] + 0.5 * (poses[:, :3] - p0), (rel * Rotation.from_quat(poses[:, 3:])).as_quat()])
    try:
        traj = ct.plan(local, panda, 200.0, 100.0, q_start=ready, w_max=1.5, alpha_max=4.0)
    except (ct.UnreachablePoint, ct.JointRangeError, ct.SingularityError, ct.BranchJumpError):
        return
    assert max(traj.report()["limit_ratios"].values()) <= 1.0
    s = traj.sample(RATE_HZ)
    x = ref.poses(s.q)
    at = np.clip(np.searchsorted(traj.times, s.t, side="right") - 1, 0, len(local) - 2)
    quats = Rotation.from_quat(local[:, 3:])
    worst = 0.0
    for i in np.unique(at):
        m = at == i
        a, d = local[i, :3], local[i + 1, :3] - local[i, :3]
        u = np.clip((x[m, :3, 3] - a) @ d / (d @ d), 0.0, 1.0)
        g = Slerp([0.0, 1.0], quats[[i, i + 1]])(u)
        worst = max(worst, float((g.inv() * Rotation.from_matrix(x[m, :3, :3])).magnitude().max()))
    assert worst <= 1e-3, worst


def test_validate_and_problems_take_pose_paths():
    s = np.linspace(0.0, 1.0, 9)[:, None]
    poses = pose_path(s * [0.0, 100.0, 0.0], s * [0.0, 0.0, 1.0])
    assert ct.problems(poses, ROBOT, 200.0, 100.0, q_start=UR5E_START) == []
    ct.validate(poses, ROBOT, 200.0, 100.0, q_start=UR5E_START)
    bad = poses.copy()
    bad[5, 3:] *= 1.01
    found = ct.problems(bad, ROBOT, 200.0, 100.0, q_start=UR5E_START)
    assert [(p.kind, p.index) for p in found] == [("argument", 5)], found
    with pytest.raises(ct.InvalidInput, match="norm") as e:
        ct.validate(bad, ROBOT, 200.0, 100.0, q_start=UR5E_START)
    assert e.value.index == 5
    # With ik=True every pose the IK cannot solve, by index (here the last two, 500 mm up).
    far = pose_path(np.linspace(0.0, 1.0, 5)[:, None] * [0.0, 0.0, 500.0], np.zeros((5, 3)))
    found = ct.problems(far, ROBOT, 200.0, 100.0, q_start=UR5E_START)
    assert found and all(p.kind in ("unreachable", "joint_range") for p in found), found
    assert ct.problems(far, ROBOT, 200.0, 100.0, q_start=UR5E_START, ik=False) == []
    # The paper arm: an orientation it does not take, by index.
    arm = ct.Robot.paper_arm()
    pts = np.array([[300.0, 0.0, 0.0], [300.0, 60.0, 0.0]])
    own = Rotation.from_matrix(arm.fk_pose(arm.ik(pts))[:, :3, :3])
    turned = np.column_stack([pts, (own * Rotation.from_rotvec([0.3, 0.0, 0.0])).as_quat()])
    assert [p.index for p in ct.problems(turned, arm, 200.0, 100.0)] == [0]
