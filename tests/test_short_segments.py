"""Short segments (a closed contour's rounding, a CAD export's repeated point 1e-4 mm off): a
point of a position path closer than ``ABSORB_SHARE`` of the tolerance to the last point kept
is absorbed into it, and the certificate adds how far that moves the polyline (``corridor_slack``)
to every deviation. Checked independently: the tool's distance from the *input* polyline at
10 kHz (scipy's evaluation of the joint splines, our FK, numpy's distance to every segment)."""

from __future__ import annotations

import pickle
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import cobotraj as ct
from helpers import assert_passes_input_points, independent_check, path_deviation, workspace_paths

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benches"))
import corpus  # noqa: E402

ARM = ct.Robot.paper_arm()


def with_steps(points: np.ndarray, at: list[int], steps: list[np.ndarray]) -> np.ndarray:
    """``points`` with ``points[i] + step`` inserted after each ``points[i]``, ``i`` in ``at``."""
    out = np.asarray(points, float)
    for i, d in sorted(zip(at, steps), key=lambda x: -x[0]):
        out = np.insert(out, i + 1, out[i] + d, axis=0)
    return out


def along(points: np.ndarray, i: int, length: float) -> np.ndarray:
    d = points[i + 1] - points[i]
    return length * d / np.linalg.norm(d)


def deviation(traj: ct.Trajectory, points: np.ndarray, rate: float = 1e4) -> float:
    t = np.linspace(0.0, traj.duration, int(np.ceil(traj.duration * rate)) + 1)
    return path_deviation(ARM.fk(traj.to_scipy()(t)), points)


CASES = {name: p for _, name, p in corpus.corpus() if name in ("line_arc_line", "outer_arc_97pct", "rounded_rect_r40", "scripts:hello#0", "walk1")}


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("length", [1e-4, 3e-3])
def test_a_few_short_steps_cost_nothing(name, length):
    """Three steps of 1e-4 mm took these corpus paths from no refit to global time scales of
    1.02-10 (outer_arc_97pct 81.5 s instead of 12.4 s); absorbed, each plans as without them."""
    clean = CASES[name]
    rng = np.random.default_rng(len(name))
    at = sorted(rng.choice(np.arange(1, len(clean) - 1), size=3, replace=False).tolist())
    pts = with_steps(clean, at, [along(clean, i, length) for i in at])
    ref, traj = (ct.plan(p, ARM, 200.0, 100.0, tolerance=0.5) for p in (clean, pts))
    assert 0.0 < traj.corridor_slack <= length * (1 + 1e-9)
    assert len(traj.repair_rounds) - 1 <= 2 and traj.time_scale <= 1.01, (traj.repair_rounds, traj.time_scale)
    assert traj.duration <= 1.01 * ref.duration, (traj.duration, ref.duration)
    dev = deviation(traj, pts)
    certified = traj.report()["limit_ratios"]["path_deviation"] * 0.5
    assert dev <= certified * (1 + 1e-9) and certified <= 0.5, (dev, certified)
    # The absorbed point's time is its neighbour's.
    times = traj.times
    for k, i in enumerate(at):
        assert times[i + 1 + k] == times[i + k]


def test_a_step_back_is_absorbed_too():
    """A 1e-4 mm step backwards is a reversal: the tool would stop twice for nothing."""
    line = np.array([[300.0, 0.0, 0.0], [340.0, 0.0, 0.0], [380.0, 10.0, 0.0]])
    pts = with_steps(line, [1], [np.array([-1e-4, 0.0, 0.0])])
    traj = ct.plan(pts, ARM, 200.0, 100.0)
    ref = ct.plan(line, ARM, 200.0, 100.0)
    assert traj.duration <= 1.001 * ref.duration and traj.time_scale <= 1.01
    assert deviation(traj, pts) <= ct.DEFAULT_TOLERANCE_MM


def test_the_ends_stay_where_they_were():
    """A last segment of 1e-4 mm: the path still ends at the last input point, at rest."""
    line = np.array([[300.0, 0.0, 0.0], [340.0, 20.0, 0.0], [340.0, 20.0 + 1e-4, 0.0]])
    traj = ct.plan(line, ARM, 200.0, 100.0)
    end = ARM.fk(traj.q(np.array([0.0, traj.duration])))
    assert np.linalg.norm(end[0] - line[0]) < 1e-9 and np.linalg.norm(end[1] - line[-1]) < 1e-9
    assert np.abs(traj.tool_velocity(np.array([traj.duration]))).max() < 1e-9
    assert 0.0 < traj.corridor_slack <= 1e-4 * (1 + 1e-9)


def test_nothing_short_nothing_absorbed():
    traj = ct.plan(ct.reference_path(), ARM, 200.0, 100.0)
    assert traj.corridor_slack == 0.0


def test_pickle_keeps_the_slack():
    line = np.array([[300.0, 0.0, 0.0], [340.0, 0.0, 0.0], [340.0 + 1e-4, 0.0, 0.0], [380.0, 30.0, 0.0]])
    traj = ct.plan(line, ARM, 200.0, 100.0)
    back = pickle.loads(pickle.dumps(traj))
    assert back.corridor_slack == traj.corridor_slack > 0.0
    # Certified again from the parts (the planner scaled its certificate): the same to rounding.
    assert back.report()["limit_ratios"] == pytest.approx(traj.report()["limit_ratios"], rel=1e-8)


@settings(deadline=None, max_examples=30, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(
    workspace_paths(),
    st.floats(-3.0, 0.0).map(lambda e: 10**e),
    st.lists(st.tuples(st.floats(0.0, 1.0), st.floats(1e-6 * 1.5, 1.0), st.floats(-np.pi, np.pi)), min_size=1, max_size=4),
)
def test_short_steps_anywhere_stay_within_the_tolerance(pts, tolerance, steps):
    """Steps from just above the merge distance to ABSORB_SHARE of the tolerance and past it, in
    any direction (forward, back, aside), at any point: every limit holds and the tool stays
    within the tolerance of the input polyline, and passes each input point within
    SMOOTH_SHARE of it."""
    at = [int(u * (len(pts) - 1)) for u, _, _ in steps]
    d = [s * 2 * ct.ABSORB_SHARE * tolerance * np.array([np.cos(a), np.sin(a), 0.0]) for _, s, a in steps]
    d = [v if np.linalg.norm(v) > 1.5e-6 else v * 1.5e-6 / np.linalg.norm(v) for v in d]
    p = with_steps(pts, at, d)
    try:
        traj = ct.plan(p, ARM, 200.0, 100.0, tolerance=tolerance)
    except ct.UnreachablePoint:
        return
    assert traj.corridor_slack < ct.ABSORB_SHARE * tolerance
    dev = deviation(traj, p)
    certified = traj.report()["limit_ratios"]["path_deviation"] * tolerance
    assert dev <= certified * (1 + 1e-9) + 1e-12 and certified <= tolerance, (dev, certified)
    assert_passes_input_points(traj, ARM, p, tolerance)
    r = independent_check(traj, ARM, 200.0, 100.0)
    assert r["qd"] <= 1 + 1e-9 and r["qdd"] <= 1 + 1e-9 and r["v"] <= 1 + 1e-3 and r["a"] <= 1 + 1e-3, r
