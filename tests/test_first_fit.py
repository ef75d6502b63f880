"""Regression tests for the defects measured before the path tolerance and the jerk-limited
profile (docs/pages/timing.md): a right-angle path near the edge of reach bound no limit above
0.92, and jagged strokes took four refits and a global stretch of up to 5 %. Every trajectory
is checked independently at 10 kHz (scipy's evaluation of the joint splines, FK, finite
differences); the refits and the time scale are what the planner reports."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import cobotraj as ct
from helpers import independent_check, path_deviation

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benches"))
import corpus  # noqa: E402

ARM = ct.Robot.paper_arm()
PROFILES = [dict(), dict(profile="jerk_limited", j_max=2000.0)]


def jagged_stroke(seed: int, n: int = 60) -> np.ndarray:
    """A hand-sketch-like stroke: heading drifts and sometimes jumps, segments of 0.3-5 mm,
    tremor on every point (the corpus's sketch walks, shorter)."""
    rng = np.random.default_rng(seed)
    p, heading, pts = corpus.CENTRE + rng.uniform(-20, 20, 2), rng.uniform(0, 2 * np.pi), []
    for _ in range(n):
        pts.append(p + rng.normal(0.0, 0.08, 2))
        heading += rng.normal(0.0, 0.25)
        if rng.random() < 0.06:
            heading += rng.uniform(-2.6, 2.6)
        p = p + rng.uniform(0.3, 5.0) * np.array([np.cos(heading), np.sin(heading)])
    return corpus.dedupe(corpus._lift(np.array(pts)))


def holds(traj: ct.Trajectory, points: np.ndarray, tolerance: float) -> dict:
    r = independent_check(traj, ARM, 200.0, 100.0)
    assert r["range_over"] <= 1e-12 and r["qd"] <= 1 + 1e-9 and r["qdd"] <= 1 + 1e-9, r
    assert r["v"] <= 1 + 1e-3 and r["a"] <= 1 + 1e-3, r
    t = np.linspace(0.0, traj.duration, int(np.ceil(traj.duration * 2000)) + 1)
    assert path_deviation(ARM.fk(traj.to_scipy()(t)), points) <= tolerance * (1 + 1e-9)
    return r


@pytest.mark.parametrize("kw", PROFILES, ids=["paper", "jerk_limited"])
def test_right_angles_near_the_reach_edge_bind_without_a_stretch(kw):
    points = dict((n, p) for n, p in corpus._reach(ARM))["outer_corners_95pct"]
    traj = ct.plan(points, ARM, 200.0, 100.0, tolerance=0.5, **kw)
    r = holds(traj, points, 0.5)
    assert r["a"] >= 0.99, r  # was 0.92 of a_max, joints lower
    assert len(traj.repair_rounds) - 1 <= 2 and traj.time_scale <= 1.01


@pytest.mark.parametrize("kw", PROFILES, ids=["paper", "jerk_limited"])
def test_jagged_strokes_need_few_refits_and_little_scale(kw):
    refits = []
    for seed in range(10, 20):
        points = jagged_stroke(seed)
        traj = ct.plan(points, ARM, 200.0, 100.0, tolerance=0.5, **kw)
        holds(traj, points, 0.5)
        refits.append(len(traj.repair_rounds) - 1)
        assert traj.time_scale <= 1.02, (seed, traj.time_scale)
    # Measured: paper 2, 4, 3, 2, 1, 2, 2, 4, 3, 2; jerk_limited 3, 3, 2, 3, 3, 2, 3, 3, 3, 2.
    assert np.median(refits) <= 3 and sum(r <= 2 for r in refits) >= 3, refits
