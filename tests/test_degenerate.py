"""Degenerate geometry, handled on purpose: each case plans a certified trajectory that
the independent 10 kHz check of helpers.py confirms, or raises the PlanningError subclass the
case calls for, naming the point. Units: mm, rad, s.

`COBOTRAJ_DEGENERATE_MILLION=1` adds the 10⁶-point path (about 3 s and 0.5 GB).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

import cobotraj as ct
from helpers import assert_passes_input_points, independent_check

ARM = ct.Robot.paper_arm(tool_length=60.0)
# A 3-joint arm with its shoulder on the base axis (d1 = 300 mm, two 250 mm links): on the axis
# x = y = 0 its q1 is undefined. Numerical IK, position only.
AXIAL = ct.Robot.from_dh(
    [[300, 0, np.pi / 2, 0], [0, 250, 0, 0], [0, 250, 0, 0]],
    joint_ranges=[[-3, 3]] * 3,
    v_max=2.0,
    a_max=4.0,
)
P = np.array([300.0, 0.0, 0.0])
X, Y = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])


def planned(points, robot=ARM, v_max=200.0, a_max=100.0, **kw) -> ct.Trajectory:
    """Plan, check every limit independently at 10 kHz, and check the tool passes the points."""
    points = np.asarray(points, dtype=float)
    traj = ct.plan(points, robot, v_max=v_max, a_max=a_max, **kw)
    r = independent_check(traj, robot, v_max, a_max)
    assert r["range_over"] <= 1e-12, r
    assert r["qd"] <= 1 + 1e-9 and r["qdd"] <= 1 + 1e-9, r
    assert r["v"] <= 1 + 1e-3 and r["a"] <= 1 + 1e-3, r
    assert_passes_input_points(traj, robot, points, kw.get("tolerance", ct.DEFAULT_TOLERANCE_MM))
    for values in (traj.control_points, traj.knots, traj.times):
        assert np.isfinite(values).all()
    return traj


def near(cos_from: float, eps: float) -> np.ndarray:
    """The unit direction whose cosine with +x is `cos_from` moved by `eps` towards 0."""
    c = cos_from - np.sign(cos_from) * eps
    return np.array([c, np.sqrt(max(0.0, 1.0 - c * c)), 0.0])


# --- reversals and near-collinear corners ------------------------------------------------------
@pytest.mark.parametrize("length", [50.0, 0.01])
def test_reversal_a_b_a_stops_at_b(length):
    b = P + length * X
    traj = planned([P, b, P])
    # The tool (all but) stops at the turning point.
    t_b = traj.times[1]
    assert np.linalg.norm(traj.tool_velocity(t_b)) < 1e-2
    assert np.linalg.norm(ARM.fk(traj.q(t_b)) - b) < 1e-6


def test_repeated_reversals():
    planned([P, P + 50 * X, P, P + 50 * X, P])


@pytest.mark.parametrize("eps", [1e-6, 1e-9, 1e-12, 1e-14])
def test_near_reversal_corner(eps):
    # cos of the turn within eps of -1: the tool (all but) stops as at a reversal; the spline
    # passes the point with its neighbours' slope, micrometres per second.
    traj = planned([P, P + 50 * X, P + 50 * X + 50 * near(-1.0, eps)])
    assert np.linalg.norm(traj.tool_velocity(traj.times[1])) < 1e-2


@pytest.mark.parametrize("eps", [1e-6, 1e-9, 1e-12, 1e-14])
def test_near_straight_corner(eps):
    # cos within eps of +1: a straight run, no stop and no corner cap.
    traj = planned([P, P + 50 * X, P + 50 * X + 50 * near(1.0, eps)])
    assert np.linalg.norm(traj.tool_velocity(traj.times[1])) > 50.0


# --- fine and tiny geometry ----------------------------------------------------------------------
def test_arc_of_hundredth_millimetre_segments():
    r, seg = 20.0, 0.01
    ang = np.linspace(0.0, np.pi, int(np.pi * r / seg) + 1)
    arc = np.c_[300 + r * np.cos(ang), r * np.sin(ang), np.zeros_like(ang)]
    traj = planned(arc)
    assert len(traj.times) == len(arc)


@pytest.mark.parametrize("length", [1e-3, 1e-4, 1e-5, 2e-6])
def test_very_short_total_path(length):
    traj = planned([P, P + length * X])
    assert 0.0 < traj.duration < 0.01


@pytest.mark.parametrize("length", [1e-6, 5e-7, 0.0])
def test_path_shorter_than_the_merge_tolerance_is_rejected(length):
    with pytest.raises(ct.InvalidInput, match="fewer than two distinct"):
        ct.plan([P, P + length * X, P], ARM, v_max=200.0, a_max=100.0)


# --- kinematic degeneracies ----------------------------------------------------------------------
def test_only_the_base_joint_moves():
    ang = np.linspace(-0.5, 0.5, 200)
    traj = planned(np.c_[300 * np.cos(ang), 300 * np.sin(ang), 0 * ang])
    t = np.linspace(0, traj.duration, 1001)
    # The smoothing moves the arc's points inwards (a smoothing spline shrinks an arc), by at
    # most SMOOTH_SHARE of the tolerance: joints 2-4 only follow that change of radius, and the
    # tool stays in the arc's plane.
    x = ARM.fk(traj.q(t))
    r = np.hypot(x[:, 0], x[:, 1])
    assert np.abs(x[:, 2]).max() < 1e-6 and r.max() <= 300 + 1e-9 and r.min() >= 300 - ct.SMOOTH_SHARE * ct.DEFAULT_TOLERANCE_MM - 1e-9, (r.min(), r.max())
    assert np.ptp(traj.q(t)[:, 1:], axis=0).max() < 1e-3


def test_base_joint_holds_still_on_a_radial_line():
    traj = planned(np.c_[np.linspace(260, 400, 50), np.zeros(50), np.zeros(50)])
    assert np.ptp(traj.q(np.linspace(0, traj.duration, 1001))[:, 0]) < 1e-12


def test_base_axis_is_a_singularity_named_by_index():
    # On the axis q1 is undefined and the position Jacobian loses rank.
    line = [[50.0, 0, 500], [0.0, 0, 500], [-50.0, 0, 500]]
    with pytest.raises(ct.SingularityError) as exc:
        ct.plan(line, AXIAL, v_max=200.0, a_max=100.0)
    assert exc.value.index == 1 and "singularity" in str(exc.value)
    with pytest.raises(ct.SingularityError) as exc:
        ct.plan([[50.0, 0, 500], [1e-3, 0, 500]], AXIAL, v_max=200.0, a_max=100.0)
    assert exc.value.index == 1
    # Allowed on purpose: q1 keeps its value through the axis, the arm swings over.
    traj = planned(line, robot=AXIAL, allow_singular=True)
    assert np.ptp(traj.q(np.linspace(0, traj.duration, 1001))[:, 0]) < 1e-5  # the IK's tolerance


def test_paper_arm_cannot_reach_its_base_axis():
    # Its shoulder is 255 mm off the axis: the axis lies outside the joint ranges.
    with pytest.raises(ct.JointRangeError) as exc:
        ct.plan([[300.0, 0, 100], [0.0, 0, 100]], ARM, v_max=200.0, a_max=100.0)
    assert exc.value.index == 1


def _reach_along_x(**ik) -> float:
    """The largest x (mm) on the x axis at z = 0 that the IK reaches (bisection)."""
    lo, hi = 300.0, 900.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        try:
            ARM.ik(np.array([[mid, 0.0, 0.0]]), **ik)
            lo = mid
        except ct.PlanningError:
            hi = mid
    return lo


def test_elbow_fully_stretched():
    stretched = _reach_along_x(allow_singular=True)  # the wrist at a2 + a3 from the shoulder
    usable = _reach_along_x()  # where the position Jacobian's condition number reaches 1e3
    assert usable < stretched
    planned([[300.0, 0, 0], [usable, 0, 0]])
    for x in (usable + 1e-3, stretched):
        with pytest.raises(ct.SingularityError) as exc:
            ct.plan([[300.0, 0, 0], [x, 0, 0]], ARM, v_max=200.0, a_max=100.0)
        assert exc.value.index == 1 and "singularity" in str(exc.value)
    with pytest.raises(ct.UnreachablePoint) as exc:
        ct.plan([[300.0, 0, 0], [stretched + 1e-3, 0, 0]], ARM, v_max=200.0, a_max=100.0)
    assert exc.value.index == 1 and "out of reach" in str(exc.value)
    # Asked for: the tool arrives at full stretch (at rest, as at every path end).
    planned([[300.0, 0, 0], [stretched, 0, 0]], allow_singular=True)


# A 3-joint arm whose zero pose, the default IK seed, is fully stretched along x (d1 = 100 mm,
# links of 300 and 250 mm).
STRETCHED = ct.Robot.from_dh(
    [[100, 0, np.pi / 2, 0], [0, 300, 0, 0], [0, 250, 0, 0]],
    joint_ranges=[[-3, 3]] * 3,
    v_max=2.0,
    a_max=5.0,
)


def test_numerical_ik_leaves_a_stretched_seed():
    """From the stretched zero seed, a point straight inwards gives damped least squares a zero
    step (the error is orthogonal to every column of J). It used to be reported out of reach
    after one iteration; the solver now restarts from a kicked pose and reaches it."""
    for x in (200.0, 400.0, 549.0):
        q = STRETCHED.ik(np.array([[x, 0.0, 100.0]]), method="numerical")
        np.testing.assert_allclose(STRETCHED.fk(q), [[x, 0.0, 100.0]], atol=1e-9, rtol=0)
    planned([[400.0, 0, 100], [380, 50, 150], [300, 100, 200]], robot=STRETCHED, v_max=100.0, a_max=500.0)
    # Beyond full stretch it is still out of reach, at the point's index.
    with pytest.raises(ct.UnreachablePoint) as exc:
        ct.plan([[500.0, 0, 100], [600.0, 0, 100]], STRETCHED, v_max=100.0, a_max=500.0)
    assert exc.value.index == 1 and "out of reach" in str(exc.value)


def test_points_exactly_on_a_joint_range_bound():
    hi = ARM.joint_ranges[0, 1]
    q_a, q_b = ARM.ik(np.array([[300.0, 0, 0], [350.0, 0, 0]]))
    q_a[0] = q_b[0] = hi
    a, b = ARM.fk(np.array([q_a, q_b]))
    off = ARM.fk(np.array([[hi - 0.1, *q_a[1:]]]))[0]
    for path in ([off, a], [off, a, off], [a, b]):
        traj = planned(path)
        assert traj.q(traj.times)[:, 0].max() <= hi + 1e-12


def test_joint_range_left_between_points_is_named():
    # q1 just past its bound: the IK has the arm turned over the top instead (q1 - pi, in
    # range), which is another branch: reaching it would be a jump.
    hi = ARM.joint_ranges[0, 1]
    q = ARM.ik(np.array([[300.0, 0, 0]]))[0]
    start, past = ARM.fk(np.array([[hi - 0.1, *q[1:]], [hi + 1e-6, *q[1:]]]))
    with pytest.raises(ct.BranchJumpError) as exc:
        ct.plan([start, past], ARM, v_max=200.0, a_max=100.0)
    assert exc.value.index == 1 and "point 1 " in str(exc.value)
    assert f"joint 0 reaches its range bound, {hi:.6f} rad" in str(exc.value)


# --- extreme but valid limits --------------------------------------------------------------------
@pytest.mark.parametrize(
    ("v_max", "a_max", "length"),
    [(1e-3, 1e-3, 1.0), (1e-3, 1e6, 0.1), (1e6, 1e-3, 0.1), (1e6, 1e6, 50.0)],
)
def test_extreme_limits(v_max, a_max, length):
    pts = np.array([P, P + length * X, P + length * (X + Y)])
    traj = ct.plan(pts, ARM, v_max=v_max, a_max=a_max)
    cart = ct.cartesian_plan(pts, v_max=v_max, a_max=a_max)
    # Within a few percent of the Cartesian plan: the spline follows even nanometre-scale speed
    # changes (joint limits make the 1e6 case slower, not faster).
    assert traj.duration >= cart.duration * (1 - 1e-9)
    if v_max < 1e6:
        assert traj.duration <= 1.05 * cart.duration, (traj.duration, cart.duration)
    # The check's finite differences divide the FK's rounding (~1e-13 mm) by dt²: at 1e-3
    # mm/s² that is percents at 10 kHz, so the rate drops to keep it under 1e-4 of a_max.
    r = independent_check(traj, ARM, v_max, a_max, rate=min(1e4, np.sqrt(a_max / 4.4e-9)))
    assert r["qd"] <= 1 + 1e-9 and r["qdd"] <= 1 + 1e-9, r
    assert r["v"] <= 1 + 1e-3 and r["a"] <= 1 + 1e-3, r


# --- long paths ------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "n",
    [10**5, pytest.param(10**6, marks=pytest.mark.skipif(not os.environ.get("COBOTRAJ_DEGENERATE_MILLION"), reason="set COBOTRAJ_DEGENERATE_MILLION=1"))],
)
def test_very_long_path(n):
    path = ct.spiral_path(n)
    traj = ct.plan(path, ARM, v_max=200.0, a_max=100.0)
    assert traj.verify()["ok"] and len(traj.times) == n
    assert np.isfinite(traj.control_points).all()
    r = independent_check(traj, ARM, 200.0, 100.0)
    assert r["qd"] <= 1 + 1e-9 and r["qdd"] <= 1 + 1e-9 and r["a"] <= 1 + 1e-3, r


def _anon_huge_kb() -> int | None:
    """The process's anonymous memory on transparent huge pages (kB), or None where the
    kernel backs them only on advice is not this system (the test below then proves nothing)."""
    try:
        mode = Path("/sys/kernel/mm/transparent_hugepage/enabled").read_text()
        rollup = Path("/proc/self/smaps_rollup").read_text()
    except OSError:
        return None
    if "[madvise]" not in mode:
        return None
    return next(int(line.split()[1]) for line in rollup.splitlines() if line.startswith("AnonHugePages:"))


def test_long_plans_large_blocks_are_on_huge_pages():
    """The extension's allocator advises its blocks of 8 MB and more as huge pages (a 10⁶-point
    plan faults a quarter as often): the trajectory of a 3·10⁵-point path keeps blocks that
    large (its control points alone are 9.6 MB), on huge pages while it lives; and the plan is
    as sound as any."""
    before = _anon_huge_kb()
    if before is None:
        pytest.skip("transparent huge pages are not in madvise mode here")
    traj = ct.plan(ct.spiral_path(300_000), ARM, v_max=200.0, a_max=100.0)
    assert _anon_huge_kb() >= before + 2048
    assert traj.verify()["ok"] and np.isfinite(traj.control_points).all()
