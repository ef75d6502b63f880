"""Regression tests for the defects measured before the path tolerance and the jerk-limited
profile (docs/pages/timing.md): a right-angle path near the edge of reach bound no limit above
0.92, and jagged strokes took four refits and a global stretch of up to 5 %; a dense arc (1 mm chords,
radius 8 mm) at a tolerance of 0.018 mm could not be planned. Every trajectory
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
        assert traj.time_scale <= 1.01, (seed, traj.time_scale)
    # Measured with the points smoothed within half the tolerance, the stretch tapered over 6
    # segments and the pieces graded across input points: jerk_limited 1 refit each, paper 1, 1,
    # 1, 1, 1, 2, 1, 2, 1, 1, scales up to 1.003 (ungraded, with 4 refits allowed, paper 1, 1, 1,
    # 1, 3, 2, 2, 2, 1, 2; unsmoothed jerk_limited 4, 2, 3, 3, 3, 3, 4, 3, 4, 3: the kinks'
    # jerk at speed, first fits 1.5-4x over; smoothed with the taper over 4 segments, seed 14
    # took 4 refits and 1.029). The refits are capped at MAX_REPAIR_ROUNDS; the scale is not.
    assert np.median(refits) <= 1 and max(refits) <= 2, refits


def test_a_sketch_with_short_pieces_beside_a_long_segment_needs_no_large_scale():
    """The corpus's longest sketch walk (800 points): 0.24 mm pieces next to a 1.32 mm segment
    made the fit ring to 1.16 a_m, the refit moved the violation upstream, and the global time
    scale was 1.077; with the pieces graded across input points it is 1.003."""
    points = dict((n, p) for n, p in corpus._sketch())["walk4"]
    traj = ct.plan(points, ARM, 200.0, 100.0, tolerance=0.5)
    holds(traj, points, 0.5)
    assert len(traj.repair_rounds) - 1 <= 2 and traj.time_scale <= 1.01, (traj.repair_rounds, traj.time_scale)


def arcs_then_line(sweep: float, chords: int) -> np.ndarray:
    """The paths hypothesis found (the construction of helpers.workspace_paths): from (260, 0)
    heading along x, an arc of radius 5 mm in 0.05 mm chords turning -1 rad, an arc of radius
    8 mm turning `sweep` rad in `chords` chords of 1 mm, then 3 mm of line in 0.5 mm steps."""
    pts, heading = [(260.0, 0.0)], 0.0
    for r, turn, m in ((5.0, -1.0, 100), (8.0, sweep, chords)):
        cx, cy = pts[-1][0] - r * np.sin(heading) * np.sign(turn), pts[-1][1] + r * np.cos(heading) * np.sign(turn)
        a0 = np.arctan2(pts[-1][1] - cy, pts[-1][0] - cx)
        pts += [(cx + r * np.cos(a0 + turn * k / m), cy + r * np.sin(a0 + turn * k / m)) for k in range(1, m + 1)]
        heading += turn
    for _ in range(6):
        pts.append((pts[-1][0] + 0.5 * np.cos(heading), pts[-1][1] + 0.5 * np.sin(heading)))
    return np.array([(x, y, 0.0) for x, y in pts])


@pytest.mark.parametrize("sweep, chords", [(-2.0, 16), (-3.0, 24)])
def test_a_dense_arc_meets_a_tight_tolerance(sweep, chords):
    """Found by hypothesis: the violation moved two points along the 8 mm arc per re-plan while
    only the pieces at the violating span's two input points shrank, and the plan failed after
    five re-plans; the neighbours' pieces now shrink with them (the 16-chord arc), and the
    pieces are sized for an arc's bulge from the start (the 24-chord one)."""
    points = arcs_then_line(sweep, chords)
    for tolerance in (10**-1.75, 0.005):
        traj = ct.plan(points, ARM, 20.0, 20.0, tolerance=tolerance)
        t = np.linspace(0.0, traj.duration, int(np.ceil(traj.duration * 10000)) + 1)
        assert path_deviation(ARM.fk(traj.to_scipy()(t)), points) <= tolerance * (1 + 1e-9)


# A glyph's start (timesr:Plan#9 of the corpus): a 2.6 mm square of right angles, then a 45° and
# an 18° turn that the 0.5 mm tolerance rounds; and a 3-point stroke that turns by 164° (just short
# of a reversal). mm, on the paper arm's table.
GLYPH_START = np.array(
    [[331.30952381, -31.07142857, 0.0], [331.30952381, -33.69047619, 0.0], [328.69047619, -33.69047619, 0.0],
     [328.69047619, -31.07142857, 0.0], [331.30952381, -28.45238095, 0.0], [336.54761905, -25.83333333, 0.0],
     [347.02380952, -25.83333333, 0.0]]
)
SHARP_STROKE = np.array([[362.44294767, -73.67683684, 0.0], [364.43928112, -64.74469005, 0.0], [352.05032514, -87.88436989, 0.0]])


@pytest.mark.parametrize("points", [GLYPH_START, SHARP_STROKE], ids=["rounded_after_a_corner", "164_degree_turn"])
def test_jerk_limited_first_fit_is_nearly_certified_at_slow_corners(points):
    """The first jerk-limited fit was 1.68 a_m (normal) on the glyph: the timing took the curve
    the tolerance rounds right after the square's corner as straight. And 1.13 a_m at the 164°
    turn, passed at 0.7 mm/s with a 2 mm piece on each side (0.19 s each)."""
    kw = dict(profile="jerk_limited", j_max=2000.0, tolerance=0.5)
    first = ct.plan(points, ARM, 200.0, 100.0, max_repair_rounds=0, **kw)
    assert first.repair_rounds[0][1] <= 1.08, first.repair_rounds
    traj = ct.plan(points, ARM, 200.0, 100.0, **kw)
    holds(traj, points, 0.5)
    assert len(traj.repair_rounds) - 1 <= 1 and traj.time_scale <= 1.01


def test_jerk_limited_first_fit_from_rest_sees_the_jerk_ramp():
    """From rest, a 2 mm first piece lasted 3-5x its neighbour and the fit rounded the jerk ramp
    into an acceleration 1.119 a_m (this path: 10 mm of line, then a 45° turn); the first and
    last pieces are now a_max³ / j_max² (0.25 mm here), and the first fit stays within 2 %."""
    a = np.radians(45.0)
    points = np.array([[300.0, -50.0, 0.0], [310.0, -50.0, 0.0], [310.0 + 30.0 * np.cos(a), -50.0 + 30.0 * np.sin(a), 0.0]])
    kw = dict(profile="jerk_limited", j_max=2000.0, tolerance=0.5)
    first = ct.plan(points, ARM, 200.0, 100.0, max_repair_rounds=0, **kw)
    assert first.repair_rounds[0][1] <= 1.02, first.repair_rounds
    steps = np.linalg.norm(np.diff(first.planned_points, axis=0), axis=1)
    assert abs(steps[0] - 0.25) < 0.01 and abs(steps[-1] - 0.25) < 0.01, steps  # smoothed points
    holds(ct.plan(points, ARM, 200.0, 100.0, **kw), points, 0.5)


def test_jerk_limited_corners_need_no_refit():
    """Three 30 mm legs turning 60° twice: the pieces at the corners last 2-4x the pieces before
    them, and the fit overshot the braking into each turn to 1.036 a_m, which took a refit; the
    segments next to sharp corners now ramp at CORNER_ACCEL_SHARE of the acceleration."""
    p, heading = [np.array([300.0, -60.0, 0.0])], 0.0
    for turn in (0.0, 60.0, 60.0):
        heading += np.radians(turn)
        p.append(p[-1] + 30.0 * np.array([np.cos(heading), np.sin(heading), 0.0]))
    points = np.array(p)
    traj = ct.plan(points, ARM, 200.0, 100.0, profile="jerk_limited", j_max=2000.0, tolerance=0.5)
    assert traj.repair_rounds[0][1] <= 1.016 and len(traj.repair_rounds) == 1, traj.repair_rounds
    assert traj.time_scale <= 1.01
    holds(traj, points, 0.5)


def test_paper_corners_short_of_a_stop_need_no_refit():
    """30 mm, a 100° turn, 30 mm: the paper's cubic ramp reaches such a corner still slowing
    down, and the fit overshot the acceleration to 1.034 a_m there, which took a refit; corners
    of 81-106° now get PAPER_CORNER_SHARE of their cap on v² (below 106° the tool does not stop)."""
    p, heading = [np.array([300.0, -60.0, 0.0])], 0.0
    for turn in (0.0, 100.0):
        heading += np.radians(turn)
        p.append(p[-1] + 30.0 * np.array([np.cos(heading), np.sin(heading), 0.0]))
    points = np.array(p)
    traj = ct.plan(points, ARM, 200.0, 100.0, tolerance=0.5)
    assert traj.repair_rounds[0][1] <= 1.0 and len(traj.repair_rounds) == 1, traj.repair_rounds
    assert traj.time_scale <= 1.01
    holds(traj, points, 0.5)
