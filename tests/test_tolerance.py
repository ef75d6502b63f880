"""The path tolerance: the tool stays within ``tolerance`` mm of the input polyline, by the
certificate and by an independent check (scipy's evaluation of the joint splines, our FK, and
the distance to every segment of the polyline in numpy, at 10 kHz)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import cobotraj as ct
from helpers import RATE_HZ, assert_passes_input_points, independent_check, path_deviation, workspace_paths

ARM = ct.Robot.paper_arm()
# A square with two right-angle corners and a five-point star (144° turns) in the workspace.
SQUARE = np.array([[300.0, -40, 0], [380, -40, 0], [380, 40, 0], [300, 40, 0]])
STAR = np.array([[340 + 60 * np.cos(a), 60 * np.sin(a), 0.0] for a in np.pi / 2 + 4 * np.pi / 5 * np.arange(6)])


def sampled_deviation(traj: ct.Trajectory, points: np.ndarray, rate: float = RATE_HZ) -> float:
    t = np.linspace(0.0, traj.duration, int(np.ceil(traj.duration * rate)) + 1)
    return path_deviation(ARM.fk(traj.to_scipy()(t)), points)


@pytest.mark.parametrize("name, points", [("square", SQUARE), ("star", STAR)])
@pytest.mark.parametrize("tolerance", [1e-3, 0.01, 0.1, 0.5])
def test_corners_stay_within_the_tolerance(name, points, tolerance):
    traj = ct.plan(points, ARM, 200.0, 100.0, tolerance=tolerance)
    rep = traj.report()
    certified = rep["limit_ratios"]["path_deviation"] * tolerance
    dev = sampled_deviation(traj, points)
    assert certified <= tolerance and dev <= tolerance * (1 + 1e-9), (certified, dev)
    # The certificate bounds the dense check from above (segments k-1..k+1 only), and closely:
    # within 1 % of the value or of the tolerance (ENCLOSURE_REL_GAP, ENCLOSURE_ABS_GAP), plus
    # what 10 kHz sampling misses.
    assert dev <= certified * (1 + 2e-3) and certified <= dev * 1.05 + 0.01 * tolerance + 1e-9, (certified, dev)
    r = independent_check(traj, ARM, 200.0, 100.0)
    assert r["qd"] <= 1 + 1e-9 and r["qdd"] <= 1 + 1e-9 and r["v"] <= 1 + 1e-3 and r["a"] <= 1 + 1e-3, r
    # Every input point is still passed, within the smoothing's share of the tolerance.
    assert_passes_input_points(traj, ARM, points, tolerance)


def test_a_small_tolerance_adds_points_at_the_vertices():
    coarse, fine = (ct.plan(STAR, ARM, 200.0, 100.0, tolerance=t) for t in (0.5, 1e-3))
    # 1 µm: pieces of a few µm next to every vertex, graded back to the segments' own.
    assert len(fine.planned_times) > len(coarse.planned_times) + 4 * 10
    assert fine.duration < 1.5 * coarse.duration, (fine.duration, coarse.duration)


def test_the_reference_path_is_within_the_default_tolerance():
    traj = ct.plan(ct.reference_path(), ARM, 200.0, 100.0)
    rep = traj.report()
    assert 0.5 < rep["limit_ratios"]["path_deviation"] <= 1.0
    assert rep["max_deviation_mm"] <= ct.DEFAULT_TOLERANCE_MM


def test_pickle_keeps_the_tolerance():
    traj = ct.plan(SQUARE, ARM, 200.0, 100.0, tolerance=0.05)
    again = pickle.loads(pickle.dumps(traj))
    assert again.report()["limit_ratios"]["path_deviation"] == pytest.approx(traj.report()["limit_ratios"]["path_deviation"], rel=1e-3)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), 1e-5, 1e4])
def test_bad_tolerance_is_invalid_input(bad):
    with pytest.raises(ct.InvalidInput, match="tolerance"):
        ct.plan(SQUARE, ARM, 200.0, 100.0, tolerance=bad)
    assert any("tolerance" in p.message for p in ct.problems(SQUARE, ARM, 200.0, 100.0, tolerance=bad))


def test_plan_batch_takes_the_tolerance():
    a, b = ct.plan_batch([SQUARE, STAR], ARM, 200.0, 100.0, tolerance=0.02)
    for traj, pts in ((a, SQUARE), (b, STAR)):
        assert traj.report()["limit_ratios"]["path_deviation"] <= 1.0
        assert sampled_deviation(traj, pts, 2000.0) <= 0.02


@settings(deadline=None, max_examples=25, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(workspace_paths(), st.floats(-3.0, 0.0).map(lambda e: 10**e), st.floats(20.0, 400.0), st.floats(20.0, 400.0))
def test_random_paths_stay_within_the_tolerance(pts, tolerance, v_max, a_max):
    traj = ct.plan(pts, ARM, v_max, a_max, tolerance=tolerance)
    dev = sampled_deviation(traj, pts)
    assert dev <= tolerance * (1 + 1e-9), (dev, tolerance)
    assert_passes_input_points(traj, ARM, pts, tolerance)
    r = independent_check(traj, ARM, v_max, a_max)
    assert r["qd"] <= 1 + 1e-9 and r["qdd"] <= 1 + 1e-9 and r["v"] <= 1 + 1e-3 and r["a"] <= 1 + 1e-3, r


@pytest.mark.parametrize("kw", [dict(), dict(profile="jerk_limited", j_max=2000.0)], ids=["paper", "jerk_limited"])
def test_two_close_turns_are_planned_once(kw):
    """Turns of 41° and 25° 1.9 mm apart (a glyph's): with 2 mm pieces the fit rounded them as one,
    0.2 mm off at a 0.1 mm tolerance, and the tolerance loop planned again with 0.5 mm pieces
    there. Their pieces are now half as long from the start (PAIR_PIECE_SHARE): no re-plan."""
    p, heading = [np.array([300.0, -60.0, 0.0])], 0.0
    for length, turn in ((10.0, 0.0), (1.9, 41.0), (10.0, 25.0)):
        heading += np.radians(turn)
        p.append(p[-1] + length * np.array([np.cos(heading), np.sin(heading), 0.0]))
    points = np.array(p)
    traj = ct.plan(points, ARM, 200.0, 100.0, tolerance=0.1, **kw)
    steps = np.linalg.norm(np.diff(traj.planned_points, axis=0), axis=1)
    near = np.linalg.norm(traj.planned_points[:-1] - points[1], axis=1) < 4.0
    assert steps[near].min() >= 0.9, steps  # the re-plan made them 0.5 mm
    t = np.linspace(0.0, traj.duration, int(np.ceil(traj.duration * 10000)) + 1)
    assert path_deviation(ARM.fk(traj.to_scipy()(t)), points) <= 0.1
