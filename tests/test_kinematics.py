"""Stage 3: kinematics, checked against an independent numpy D-H product written here."""

import pickle

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import cobotraj as ct

PI = np.pi
PAPER_DH = np.array([[255.0, 0.0, PI / 2, 0.0], [0.0, 257.0, 0.0, PI / 2], [0.0, 250.0, 0.0, -PI / 2], [0.0, 140.0, 0.0, -PI / 2]])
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
IIWA_DH = np.array(
    [
        [340.0, 0.0, -PI / 2, 0.0],
        [0.0, 0.0, PI / 2, 0.0],
        [400.0, 0.0, PI / 2, 0.0],
        [0.0, 0.0, -PI / 2, 0.0],
        [400.0, 0.0, -PI / 2, 0.0],
        [0.0, 0.0, PI / 2, 0.0],
        [126.0, 0.0, 0.0, 0.0],
    ]
)


def rot_z(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def rot_x(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def trans(x, y, z):
    m = np.eye(4)
    m[:3, 3] = [x, y, z]
    return m


def numpy_fk(dh, q, convention="standard", tool=np.eye(4), base=np.eye(4)):
    """The D-H product, straightforwardly."""
    m = base.copy()
    for (d, a, alpha, off), qi in zip(dh, q):
        th = qi + off
        if convention == "standard":
            m = m @ rot_z(th) @ trans(0, 0, d) @ trans(a, 0, 0) @ rot_x(alpha)
        else:
            m = m @ rot_x(alpha) @ trans(a, 0, 0) @ rot_z(th) @ trans(0, 0, d)
    return m @ tool


def chain(dh, convention="standard", tool=None):
    p = len(dh)
    return ct.Robot.from_dh(dh, convention=convention, joint_ranges=np.tile([-2 * PI, 2 * PI], (p, 1)), v_max=2.0, a_max=1.0, tool=tool)


RNG = np.random.default_rng(7)


@pytest.mark.parametrize("convention", ["standard", "modified"])
@pytest.mark.parametrize("dh", [PAPER_DH, UR5_DH, IIWA_DH], ids=["paper", "ur5", "iiwa"])
def test_fk_matches_numpy_dh_product(dh, convention):
    tool = trans(10.0, -5.0, 30.0) @ rot_x(0.3)
    robot = chain(dh, convention, tool)
    q = RNG.uniform(-PI, PI, (50, len(dh)))
    poses = robot.fk_pose(q)
    ref = np.array([numpy_fk(dh, qi, convention, tool) for qi in q])
    np.testing.assert_allclose(poses, ref, atol=1e-9)
    np.testing.assert_allclose(robot.fk(q), ref[:, :3, 3], atol=1e-9)
    assert robot.fk(q[0]).shape == (3,)


def test_paper_arm_zero_pose_and_limits():
    r = ct.Robot.paper_arm()
    np.testing.assert_allclose(r.fk(np.zeros(4)), [250.0, 0.0, 312.0], atol=1e-12)
    np.testing.assert_allclose(r.fk_pose(np.zeros(4)), numpy_fk(PAPER_DH, np.zeros(4), tool=trans(60, 0, 0)), atol=1e-12)
    np.testing.assert_allclose(r.joint_ranges, [[-0.75 * PI, 0.75 * PI]] * 2 + [[-0.25 * PI, 1.25 * PI]] * 2)
    np.testing.assert_allclose(r.v_max, [2.0, 2.5, 3.0, 3.0])
    np.testing.assert_allclose(r.a_max, [1.0, 1.2, 1.5, 1.8])
    assert r.j_max is None and r.dof == 4 and r.is_paper_arm


def test_reference_path_ik_round_trip_and_continuity():
    r = ct.Robot.paper_arm()
    path = ct.reference_path()
    q = r.ik(path)
    assert q.shape == (686, 4)
    np.testing.assert_allclose(r.fk(q), path, atol=1e-9, rtol=0)
    np.testing.assert_allclose(q[:, 1] + q[:, 2] + q[:, 3], 0.0, atol=1e-12)  # pen straight down
    assert np.max(np.abs(np.diff(q, axis=0))) < 0.05  # one branch, no jumps
    lo, hi = r.joint_ranges.T
    assert np.all(q >= lo) and np.all(q <= hi)
    # Closed form and numerical IK agree on the paper arm.
    qn = r.ik(path, seed=q[0], method="numerical")
    np.testing.assert_allclose(r.fk(qn), path, atol=1e-9, rtol=0)


pen_down_configs = st.tuples(
    st.floats(-0.75 * PI, 0.75 * PI), st.floats(-1.2, 1.2), st.floats(0.2, 2.2)
).map(lambda t: np.array([t[0], t[1], t[2], -t[1] - t[2]]))


@given(st.lists(pen_down_configs, min_size=1, max_size=20))
def test_fk_ik_round_trip_on_reachable_points(configs):
    r = ct.Robot.paper_arm()
    lo, hi = r.joint_ranges.T
    q = np.array([c for c in configs if np.all(c >= lo) and np.all(c <= hi)])
    if len(q) == 0:
        return
    pts = r.fk(q)
    for k, p in enumerate(pts):
        if np.hypot(p[0], p[1]) < 1.0:
            continue  # on the base axis q1 is free; covered elsewhere
        q_ik = r.ik(p, seed=q[k], allow_singular=True)  # stretched elbows are near-singular
        np.testing.assert_allclose(r.fk(q_ik), p, atol=1e-9, rtol=0)


@pytest.mark.parametrize("dh", [PAPER_DH, UR5_DH, IIWA_DH], ids=["paper", "ur5", "iiwa"])
def test_jacobian_and_jdot_against_finite_differences(dh):
    tool = trans(0.0, 0.0, 50.0)
    robot = chain(dh, tool=tool)
    p = len(dh)
    h = 1e-6
    for _ in range(10):
        q, qd = RNG.uniform(-PI, PI, p), RNG.uniform(-1, 1, p)
        jac = robot.jacobian(q)
        x0 = robot.fk_pose(q)
        for j in range(p):
            dq = np.zeros(p)
            dq[j] = h
            xp, xm = robot.fk_pose(q + dq), robot.fk_pose(q - dq)
            np.testing.assert_allclose(jac[:3, j], (xp[:3, 3] - xm[:3, 3]) / (2 * h), atol=1e-5)
            dr = (xp[:3, :3] - xm[:3, :3]) / (2 * h) @ x0[:3, :3].T  # skew(omega)
            np.testing.assert_allclose(jac[3:, j], [dr[2, 1], dr[0, 2], dr[1, 0]], atol=1e-6)
        # Jdot qd = d/dt (J(q + t qd)) qd at t = 0.
        jd = (robot.jacobian(q + h * qd) - robot.jacobian(q - h * qd)) / (2 * h) @ qd
        np.testing.assert_allclose(robot.jdot_qdot(q, qd), jd, atol=1e-4)
        # Tool acceleration = J qdd + Jdot qd, and velocity = J qd.
        qdd = RNG.uniform(-1, 1, p)
        np.testing.assert_allclose(robot.tool_velocity(q, qd), jac @ qd, atol=1e-9)
        np.testing.assert_allclose(robot.tool_acceleration(q, qd, qdd), jac @ qdd + robot.jdot_qdot(q, qd), atol=1e-9)


@pytest.mark.parametrize(
    "dh, q0",
    [(UR5_DH, [0.3, -1.2, 1.4, -0.5, 1.1, 0.4]), (IIWA_DH, [0.3, 0.8, 0.2, -1.5, 0.4, 1.0, 0.0])],
    ids=["ur5", "iiwa"],
)
def test_numerical_ik_converges_and_stays_continuous(dh, q0):
    p = len(dh)
    robot = ct.Robot.from_dh(dh, joint_ranges=np.tile([-2 * PI, 2 * PI], (p, 1)), v_max=2.0, a_max=1.0)
    q0 = np.array(q0)
    # From a nearby seed.
    target = robot.fk(q0)
    q = robot.ik(target, seed=q0 + 0.05)
    np.testing.assert_allclose(robot.fk(q), target, atol=1e-9, rtol=0)
    # Along a path: a 100 mm circle around the start point.
    th = np.linspace(0, 2 * PI, 400)
    path = target + 100.0 * np.c_[np.cos(th) - 1, np.sin(th), np.zeros_like(th)]
    qs = robot.ik(path, seed=q0)
    np.testing.assert_allclose(robot.fk(qs), path, atol=1e-9, rtol=0)
    assert np.max(np.abs(np.diff(qs, axis=0))) < 0.1


def test_joint_velocities_reproduce_tool_velocity():
    r = ct.Robot.paper_arm()
    q = r.ik(ct.reference_path()[:50])
    v = RNG.uniform(-100, 100, (50, 3))
    qd = r.joint_velocities(q, v)
    np.testing.assert_allclose(r.tool_velocity(q, qd)[:, :3], v, atol=1e-9)
    np.testing.assert_allclose(qd[:, 1] + qd[:, 2] + qd[:, 3], 0.0, atol=1e-12)


def test_unreachable_and_out_of_range_points_name_the_index():
    r = ct.Robot.paper_arm()
    path = ct.reference_path()[:10].copy()
    path[6] = [2000.0, 0.0, 0.0]
    with pytest.raises(ct.UnreachablePoint, match="point 6") as exc:
        r.ik(path)
    assert exc.value.index == 6
    # Close to the base on the table: the elbow (joint index 2) would have to bend below its range.
    path[6] = [100.0, 0.0, 0.0]
    with pytest.raises(ct.JointRangeError, match="point 6") as exc:
        r.ik(path)
    assert exc.value.index == 6 and exc.value.joint == 2
    ur5 = ct.Robot.from_dh(UR5_DH, joint_ranges=np.tile([-2 * PI, 2 * PI], (6, 1)), v_max=2.0, a_max=1.0)
    with pytest.raises(ct.UnreachablePoint) as exc:
        ur5.ik(np.array([[300.0, 100.0, 200.0], [5000.0, 0.0, 0.0]]))
    assert exc.value.index == 1


def test_nan_and_bad_shapes_are_rejected():
    r = ct.Robot.paper_arm()
    with pytest.raises(ct.InvalidInput):
        r.fk([0.0, np.nan, 0.0, 0.0])
    with pytest.raises(ct.InvalidInput, match="point 1"):
        r.ik([[300.0, 0, 0], [np.nan, 0, 0]])
    with pytest.raises(ct.InvalidInput, match="shape"):
        r.fk(np.zeros((3, 5)))
    with pytest.raises(ct.InvalidInput):
        ct.Robot.from_dh(PAPER_DH, joint_ranges=[[1, 0]] * 4, v_max=1.0, a_max=1.0)
    with pytest.raises(ct.InvalidInput, match="v_max"):
        ct.Robot.from_dh(PAPER_DH, joint_ranges=[[-1, 1]] * 4, v_max=-1.0, a_max=1.0)
    with pytest.raises(ct.InvalidInput):
        ct.Robot.from_dh(PAPER_DH * np.nan, joint_ranges=[[-1, 1]] * 4, v_max=1.0, a_max=1.0)
    with pytest.raises(ct.InvalidInput, match="tool"):
        ct.Robot.from_dh(PAPER_DH, joint_ranges=[[-1, 1]] * 4, v_max=1.0, a_max=1.0, tool=np.ones((4, 4)))


def test_robot_pickles():
    for r in (ct.Robot.paper_arm(tool_length=50.0), chain(UR5_DH, "modified")):
        r2 = pickle.loads(pickle.dumps(r))
        q = RNG.uniform(-1, 1, (5, r.dof))
        np.testing.assert_array_equal(r2.fk(q), r.fk(q))
