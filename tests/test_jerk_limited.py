"""``profile="jerk_limited"``: the seven-phase S-curve under the tool jerk limit ``j_max``.
Checked independently at 10 kHz (scipy's evaluation of the joint splines, FK, finite
differences of the tool positions, the third one for the jerk) and on hypothesis paths."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import cobotraj as ct
from helpers import assert_passes_input_points, independent_check, path_deviation, workspace_paths

ARM = ct.Robot.paper_arm()
LINE = np.array([[260.0, -120.0, 0.0], [260.0, 113.0, 0.0]])  # 233 mm
SQUARE = np.array([[300.0, -40, 0], [380, -40, 0], [380, 40, 0], [300, 40, 0]])


def tool_jerk(traj: ct.Trajectory, rate: float = 5000.0) -> float:
    """Largest tool jerk norm, mm/s³: third differences of the FK of scipy's joint samples."""
    t = np.linspace(0.0, traj.duration, int(np.ceil(traj.duration * rate)) + 1)
    x = ARM.fk(traj.to_scipy()(t))
    dt = t[1] - t[0]
    return float(np.linalg.norm(np.diff(x, 3, axis=0), axis=1).max() / dt**3)


def check(traj: ct.Trajectory, v_max: float, a_max: float, j_max: float, points: np.ndarray, tolerance: float) -> None:
    r = independent_check(traj, ARM, v_max, a_max)
    assert r["qd"] <= 1 + 1e-9 and r["qdd"] <= 1 + 1e-9 and r["v"] <= 1 + 1e-3 and r["a"] <= 1 + 1e-3, r
    assert tool_jerk(traj) <= j_max * (1 + 1e-2)
    t = np.linspace(0.0, traj.duration, int(np.ceil(traj.duration * 2000)) + 1)
    assert path_deviation(ARM.fk(traj.to_scipy()(t)), points) <= tolerance * (1 + 1e-9)


@pytest.mark.parametrize("name, points", [("line", LINE), ("square", SQUARE), ("reference", ct.reference_path())])
def test_jerk_limited_holds_every_limit(name, points):
    traj = ct.plan(points, ARM, 200.0, 100.0, j_max=2000.0, profile="jerk_limited")
    rep = traj.report()
    assert rep["limit_ratios"]["tool_jerk"] <= 1.0
    check(traj, 200.0, 100.0, 2000.0, points, ct.DEFAULT_TOLERANCE_MM)
    assert np.all(np.isfinite(traj.control_points))
    assert_passes_input_points(traj, ARM, points)


def test_a_line_reaches_the_acceleration_limit_and_beats_the_paper_profile():
    jl = ct.plan(LINE, ARM, 200.0, 100.0, j_max=2000.0, profile="jerk_limited")
    paper = ct.plan(LINE, ARM, 200.0, 100.0)
    # Both bind (the global time scale compresses a fit that stays below every limit).
    for traj in (jl, paper):
        assert independent_check(traj, ARM, 200.0, 100.0)["a"] >= 0.99
    # Bang-bang at 100 mm/s² takes 2 sqrt(233 / 100) = 3.053 s; the filter adds 2 A / j_max.
    assert 3.05 < jl.duration < 3.05 * 1.06 < paper.duration, (jl.duration, paper.duration)


def test_a_low_jerk_limit_takes_gentler_ramps():
    """j_max 500 mm/s³ against a_max 1000 mm/s² on a 60 mm line: the jerk alone limits it
    (rest to rest in 4 (L / 2 j)^(1/3) = 1.566 s, peak acceleration 196 mm/s²). With ramps at
    0.97 a_max the filter was 4.6 s wide and the plan took 3.02 s; the timing now halves the
    ramps while that is faster (1.90 s). The paper's profile needs a global stretch of 3.2
    (3.48 s)."""
    line = np.array([[300.0, -30.0, 0.0], [300.0, 30.0, 0.0]])
    jl = ct.plan(line, ARM, 200.0, 1000.0, j_max=500.0, profile="jerk_limited")
    paper = ct.plan(line, ARM, 200.0, 1000.0, j_max=500.0)
    optimum = 4.0 * (60.0 / (2 * 500.0)) ** (1 / 3)
    assert jl.duration <= 1.25 * optimum and jl.duration < 0.6 * paper.duration, (jl.duration, paper.duration)
    assert len(jl.repair_rounds) == 1 and jl.time_scale <= 1.0
    assert 0.99 <= jl.report()["limit_ratios"]["tool_jerk"] <= 1.0
    r = independent_check(jl, ARM, 200.0, 1000.0)
    assert r["qd"] <= 1 + 1e-9 and r["qdd"] <= 1 + 1e-9 and r["v"] <= 1 + 1e-3 and r["a"] <= 1 + 1e-3, r


def test_jerk_limited_needs_j_max_and_a_known_profile():
    with pytest.raises(ct.InvalidInput, match="j_max"):
        ct.plan(LINE, ARM, 200.0, 100.0, profile="jerk_limited")
    with pytest.raises(ct.InvalidInput, match="profile"):
        ct.plan(LINE, ARM, 200.0, 100.0, j_max=2000.0, profile="s_curve")
    assert any("j_max" in p.message for p in ct.problems(LINE, ARM, 200.0, 100.0, profile="jerk_limited"))
    a, b = ct.plan_batch([LINE, SQUARE], ARM, 200.0, 100.0, j_max=2000.0, profile="jerk_limited")
    assert a.report()["limit_ratios"]["tool_jerk"] <= 1.0 and b.report()["limit_ratios"]["tool_jerk"] <= 1.0


def test_cli_profile(tmp_path):
    out = subprocess.run([sys.executable, "-m", "cobotraj", "plan", "--json", "--profile", "jerk_limited", "--j-max", "2000"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    assert doc["limits"]["profile"] == "jerk_limited" and "paper" not in doc
    assert doc["report"]["limit_ratios"]["tool_jerk"] <= 1.0
    out = subprocess.run([sys.executable, "-m", "cobotraj", "plan", "--profile", "jerk_limited"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "j_max" in out.stderr, out.stderr


@settings(deadline=None, max_examples=25, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(workspace_paths(), st.floats(20.0, 400.0), st.floats(20.0, 400.0), st.floats(2.0, 50.0), st.sampled_from([0.01, 0.1, 0.5]))
def test_random_paths_hold_every_limit(pts, v_max, a_max, jerk_per_accel, tolerance):
    j_max = jerk_per_accel * a_max
    traj = ct.plan(pts, ARM, v_max, a_max, j_max=j_max, profile="jerk_limited", tolerance=tolerance)
    check(traj, v_max, a_max, j_max, pts, tolerance)
