"""Stages 1 + 2: the tool's motion along the polyline, sampled independently at 10 kHz."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import cobotraj as ct
from helpers import limits, merge_duplicates, polylines

RATE_HZ = 10_000.0


def check_sampled_limits(plan, v_max, a_max):
    """Speed and tangential acceleration at 10 kHz, both as the plan reports them and by finite
    differences of the distance travelled (independent of the profile formulas)."""
    n = int(np.ceil(plan.duration * RATE_HZ)) + 1
    n = min(n, 2_000_001)
    t = np.linspace(0.0, plan.duration, max(n, 3))
    v, a = plan.speed(t), plan.acceleration(t)
    assert np.all(np.isfinite(v)) and np.all(np.isfinite(a))
    assert np.max(v) <= v_max * (1 + 1e-12)
    assert np.min(v) >= -1e-12 * v_max
    assert np.max(np.abs(a)) <= a_max * (1 + 1e-9)
    s = plan.distance(t)
    dt = t[1] - t[0]
    if dt > 0:
        v_fd = np.diff(s) / dt
        # Rounding of s (|s| up to ~1e4 mm) over dt bounds the FD error.
        tol = 1e-12 * np.max(np.abs(s)) / dt
        assert np.max(v_fd) <= v_max * (1 + 1e-9) + tol
        a_fd = np.diff(s, 2) / dt**2
        tol2 = 1e-11 * np.max(np.abs(s)) / dt**2
        assert np.max(np.abs(a_fd)) <= a_max * (1 + 1e-3) + tol2


@given(polylines(max_points=25), limits)
def test_random_paths_never_exceed_limits_at_10khz(pts, lim):
    v_max, a_max = lim
    plan = ct.cartesian_plan(pts, v_max, a_max)
    # Bound the sample count: very long, slow plans are sampled at what fits in memory.
    check_sampled_limits(plan, v_max, a_max)
    assert plan.speed(0.0) == 0.0 and abs(plan.speed(plan.duration)) <= 1e-9 * v_max
    # The motion passes through every input point at its time.
    np.testing.assert_allclose(plan.position(plan.times), pts, atol=1e-6 * (1 + np.abs(pts).max()))
    distinct, _ = merge_duplicates(pts)
    total = np.sum(np.linalg.norm(np.diff(distinct, axis=0), axis=1))
    assert plan.distance(plan.duration) == pytest.approx(total, rel=1e-9)


def test_reference_path_figures():
    plan = ct.cartesian_plan(ct.reference_path(), 200.0, 100.0)
    check_sampled_limits(plan, 200.0, 100.0)
    assert plan.times.shape == (686,) and plan.speeds.shape == (686,)
    assert np.all(np.diff(plan.times) > 0)
    assert set(np.unique(plan.cases)) <= set(range(1, 8))
    assert 10.0 < plan.duration < 30.0


def test_linear_points_at_l_step():
    pts = np.array([[0.0, 0, 0], [10.0, 0, 0], [10.0, 3.0, 0]])
    plan = ct.cartesian_plan(pts, 200.0, 100.0, l_step=1.0)
    lp, lt, lv = plan.linear_points()
    assert lp.shape == (14, 3)  # 0..9 on the first segment, 10, 11, 12 on the second, the end
    np.testing.assert_allclose(lp[:10, 0], np.arange(10.0))
    np.testing.assert_allclose(plan.position(lt), lp, atol=1e-9)
    np.testing.assert_allclose(plan.speed(lt), lv, atol=1e-9)
    assert np.all(np.diff(lt) > 0)


def test_profiles_are_exposed():
    plan = ct.cartesian_plan(ct.reference_path(), 200.0, 100.0)
    p0 = plan.profile(0)
    assert p0.v_start == 0.0 and p0.duration == pytest.approx(plan.times[1])
    with pytest.raises(ct.InvalidInput):
        plan.profile(10_000)


@given(st.floats(0.0, 1.0), st.floats(0.0, 1.0))
def test_end_speeds_are_kept(fs, fe):
    pts = np.array([[0.0, 0, 0], [3000.0, 0, 0]])
    plan = ct.cartesian_plan(pts, 200.0, 100.0, v_start=200 * fs, v_end=200 * fe)
    assert plan.speed(0.0) == pytest.approx(200 * fs)
    assert plan.speed(plan.duration) == pytest.approx(200 * fe, abs=1e-9)
