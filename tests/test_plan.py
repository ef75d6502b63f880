"""The whole pipeline: every limit checked independently at 10 kHz.

Joint states are evaluated with scipy's BSpline (``to_scipy()``, independent of our evaluation
code); tool speed and acceleration are finite differences of the FK of the sampled joint angles.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import cobotraj as ct
from helpers import assert_passes_input_points, independent_check, workspace_paths

ARM = ct.Robot.paper_arm(tool_length=60.0)


@pytest.fixture(scope="module")
def reference():
    path = ct.reference_path()
    return path, ct.plan(path, ARM, v_max=200.0, a_max=100.0)


def test_reference_path_holds_every_limit_at_10khz(reference):
    path, traj = reference
    r = independent_check(traj, ARM, 200.0, 100.0)
    assert r["range_over"] <= 1e-12  # RANGE_SLACK_RAD: a point on a bound, fitted to rounding
    assert r["qd"] <= 1 + 1e-9 and r["qdd"] <= 1 + 1e-9
    assert r["v"] <= 1 + 1e-3 and r["a"] <= 1 + 1e-3, r
    # The target: within 10 % of TOPP-RA's time-optimal 16.2 s.
    assert traj.duration <= 17.8
    # The tool passes every input point within the smoothing's share of the tolerance, starts
    # and ends at rest.
    assert_passes_input_points(traj, ARM, path)
    for f in (traj.qd, traj.qdd):
        np.testing.assert_allclose(f(np.array([0.0, traj.duration])), 0.0, atol=1e-9)
    rep = traj.report()
    print(
        f"\nreference path: {rep['duration_s']:.3f} s (paper 26.8 s), mean tool acceleration "
        f"{rep['mean_tool_acceleration_mm_s2']:.1f} mm/s^2 (paper 66.8), above 0.5 a_m "
        f"{rep['time_above_0.5_a_max_s']:.2f} s, above 0.8 a_m {rep['time_above_0.8_a_max_s']:.2f} s, "
        f"ratios {rep['limit_ratios']}, deviation {rep['max_deviation_mm']:.3f} mm, "
        f"rounds {rep['repair_rounds']}, scale {rep['time_scale']:.6f}"
    )


def test_trajectory_api(reference):
    path, traj = reference
    p = ARM.dof
    t = np.linspace(0, traj.duration, 101)
    assert traj.q(t).shape == (101, p) and traj.qddd(t).shape == (101, p)
    assert traj.q(1.0).shape == (p,)
    assert traj.tool_position(t).shape == (101, 3)
    np.testing.assert_allclose(traj.tool_position(t), ARM.fk(traj.q(t)), atol=1e-9)
    np.testing.assert_allclose(traj.tool_velocity(t), ARM.tool_velocity(traj.q(t), traj.qd(t))[:, :3], atol=1e-9)
    s = traj.sample(100.0)
    assert s.t[0] == 0.0 and s.t[-1] == pytest.approx(traj.duration)
    np.testing.assert_allclose(s.q, traj.q(s.t), atol=1e-12)
    bs = traj.to_scipy()
    for nu, f in enumerate((traj.q, traj.qd, traj.qdd, traj.qddd)):
        np.testing.assert_allclose(f(t), bs(t, nu), atol=1e-9 * (1 + np.abs(bs(t, nu)).max()))
    assert traj.knots.shape == (len(traj.planned_times) + 10,)
    assert traj.control_points.shape == (len(traj.planned_times) + 4, p)
    assert traj.times.shape == (len(path),)
    v = traj.verify()
    assert v["ok"] and v["violations"] == 0
    rep = traj.report()
    for key in ("duration_s", "mean_tool_acceleration_mm_s2", "time_above_0.5_a_max_s", "time_above_0.8_a_max_s",
                "limit_ratios", "binding", "max_deviation_mm", "repair_rounds", "time_scale"):
        assert key in rep
    assert all(r <= 1.0 for r in rep["limit_ratios"].values())
    # How each limit is certified: joints from roots, tool limits enclosed, with the rounding.
    for result in (rep, v):
        assert result["enclosure_rounding"] == 1e-9
        for lim, where in result["binding"].items():
            want = "exact" if lim.startswith("joint_") else "enclosed"
            assert where["method"] == want, (lim, where)


@pytest.mark.parametrize("profile, j_max", [("paper", None), ("jerk_limited", 2000.0)])
def test_verify_samples_densely_below_the_certificate(profile, j_max):
    """``verify(density_hz=...)``: every sampled tool ratio at most the certified one (the
    enclosures are upper bounds) and close to it where the limit binds."""
    traj = ct.plan(ct.reference_path()[:120], ct.Robot.paper_arm(), 200.0, 100.0, j_max=j_max, profile=profile)
    v = traj.verify(density_hz=20_000.0)
    sampled = v["sampled"]["limit_ratios"]
    assert set(sampled) == {"tool_speed", "tool_acceleration", "path_deviation"} | ({"tool_jerk"} if j_max else set())
    for lim, r in sampled.items():
        assert r <= v["limit_ratios"][lim] * (1 + 1e-9), (lim, r, v["limit_ratios"][lim])
    assert sampled["tool_acceleration"] >= 0.99 * v["limit_ratios"]["tool_acceleration"]
    with pytest.raises(ct.InvalidInput):
        traj.verify(density_hz=-1.0)


def test_a_stretched_trajectory_certifies_again():
    """The global stretch leaves the binding limit the same headroom as the compression: a new
    certification (``verify()``) bisects elsewhere and reads up to 2e-4 higher. Found by the
    property tests: with 1e-6 this reversal's tool jerk was certified 0.999997, verified
    1.000002."""
    points = np.array([[330.0, 0.0, 0.0], [331.0, 0.0, 0.0], [331.00000316, 0.0, 0.0], [331.0, 0.0, 0.0]])
    traj = ct.plan(points, ct.Robot.paper_arm(), 1.0, 1.0, j_max=1.0, max_repair_rounds=0)
    assert traj.time_scale > 1.0
    assert traj.verify()["ok"]
    assert max(traj.report()["limit_ratios"].values()) >= 0.998


def test_pickle_round_trip(reference):
    _, traj = reference
    blob = pickle.dumps(traj)
    back = pickle.loads(blob)
    t = np.linspace(0, traj.duration, 57)
    np.testing.assert_array_equal(back.q(t), traj.q(t))
    assert back.duration == traj.duration and back.verify()["ok"]
    # Compact: knots, control points, points and limits, no sampled arrays.
    assert len(blob) < 200 * len(traj.planned_times)


def test_unpickled_trajectory_certifies_itself_on_first_use(reference):
    """The certificate is not in the pickle: a trajectory loaded from parts reports the same
    certificate as the planned one, computed again from its own spline, and one whose control
    points were altered in the pickle reports the violation instead."""
    _, traj = reference
    back = pickle.loads(pickle.dumps(traj))
    # The planner derived its final certificate from the unscaled fit's (Certificate::time_scaled):
    # the joint ratios agree to rounding, the tool enclosures to their gap (they bisect anew).
    mine, again = traj.report()["limit_ratios"], back.report()["limit_ratios"]
    assert again.keys() == mine.keys() and again == pytest.approx(mine, rel=1e-3)
    fn, parts = traj.__reduce__()
    cps = np.array(parts[2]) * 1.0
    cps[len(cps) // 2] += 0.05  # one control point 0.05 rad off: a kink the limits cannot hold
    tampered = fn(*parts[:2], cps, *parts[3:])
    rep = tampered.report()
    assert max(rep["limit_ratios"].values()) > 1.0
    assert not tampered.verify()["ok"]
    with pytest.raises(ct.InvalidInput, match="inconsistent trajectory parts"):
        fn(*parts[:7], parts[7][:-1], *parts[8:])


@settings(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(workspace_paths(), st.floats(20.0, 400.0), st.floats(20.0, 400.0))
def test_random_paths_never_exceed_limits(pts, v_max, a_max):
    traj = ct.plan(pts, ARM, v_max=v_max, a_max=a_max)
    r = independent_check(traj, ARM, v_max, a_max)
    assert r["range_over"] <= 1e-12, r
    assert r["qd"] <= 1 + 1e-9 and r["qdd"] <= 1 + 1e-9, r
    assert r["v"] <= 1 + 1e-3 and r["a"] <= 1 + 1e-3, r
    assert_passes_input_points(traj, ARM, pts)
    np.testing.assert_allclose(traj.qd(np.array([0.0, traj.duration])), 0.0, atol=1e-9)
    assert np.all(np.isfinite(traj.control_points))


def test_plan_errors_name_the_input_index():
    path = ct.reference_path()[:20].copy()
    path[3] = path[2]  # a duplicate before the bad point shifts merged indices
    path[10] = [2000.0, 0.0, 0.0]
    with pytest.raises(ct.UnreachablePoint) as exc:
        ct.plan(path, ARM, 200.0, 100.0)
    assert exc.value.index == 10 and "point 10 " in str(exc.value)
    with pytest.raises(ct.InvalidInput, match="a_max"):
        ct.plan(ct.reference_path(), ARM, 200.0, -1.0)
    with pytest.raises(ct.InvalidInput, match="robot"):
        ct.plan(ct.reference_path(), "paper", 200.0, 100.0)
