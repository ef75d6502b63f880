"""The benches' path corpus (benches/corpus.py): its quick subset is reachable, finite, free of
consecutive duplicates and deterministic, and cobotraj plans every quick path within every
limit by the independent 10 kHz checker. Text needs the Hershey font package and the drawings
the shared G-code folder: without them those categories are empty and their tests skip."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import numpy as np
import pytest

import cobotraj as ct
from helpers import assert_passes_input_points, independent_check

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benches"))
import corpus  # noqa: E402

ARM = ct.Robot.paper_arm()
QUICK = corpus.corpus(quick=True)
CATEGORIES = ("reference", "text", "drawing", "sketch", "cam", "star", "spiral", "reach", "short", "line", "rounding")


def _importable(module: str) -> bool:
    try:
        importlib.import_module(module)
        return True
    except ImportError:
        return False


MISSING = {
    "text": None if _importable("HersheyFonts") else "the Hershey font package is missing",
    "drawing": None if any(corpus.DRAWINGS.glob("*.gcode")) else f"no G-code in {corpus.DRAWINGS}",
}


@pytest.mark.parametrize("category", CATEGORIES)
def test_every_category_has_a_quick_path(category):
    present = [name for cat, name, _ in QUICK if cat == category]
    if MISSING.get(category):
        assert not present
        pytest.skip(MISSING[category])
    assert 1 <= len(present) <= 2


@pytest.mark.parametrize("category,name,points", QUICK, ids=[f"{c}/{n}" for c, n, _ in QUICK])
def test_quick_path_is_clean_and_reachable(category, name, points):
    assert points.dtype == np.float64 and points.ndim == 2 and points.shape[1] == 3 and len(points) >= 2
    assert np.isfinite(points).all()
    # "rounding" keeps its short steps on purpose (they are what it measures).
    assert np.linalg.norm(np.diff(points, axis=0), axis=1).min() >= (1e-5 if category == "rounding" else corpus.MIN_STEP_MM)
    q = ARM.ik(points)  # raises if any point is out of reach or outside the joint ranges
    lo, hi = ARM.joint_ranges.T
    assert ((q >= lo) & (q <= hi)).all()


@pytest.mark.parametrize("category,name,points", QUICK, ids=[f"{c}/{n}" for c, n, _ in QUICK])
@pytest.mark.parametrize("profile", ["paper", "jerk_limited"])
def test_quick_path_plans_within_every_limit(category, name, points, profile):
    traj = ct.plan(points, ARM, 200.0, 100.0, j_max=2000.0, profile=profile)
    r = independent_check(traj, ARM, 200.0, 100.0)
    assert r["range_over"] <= 1e-12, r
    assert r["qd"] <= 1 + 1e-9 and r["qdd"] <= 1 + 1e-9, r
    assert r["v"] <= 1 + 1e-3 and r["a"] <= 1 + 1e-3, r
    assert_passes_input_points(traj, ARM, points)
    # Some limit binds: by the independent check (joints exactly, tool at 10 kHz), not the report.
    assert max(r["qd"], r["qdd"], r["v"], r["a"]) >= 0.99 or traj.report()["limit_ratios"]["tool_jerk"] >= 0.99, r


def test_quick_is_a_deterministic_subset_of_the_corpus():
    full = {(c, n): p for c, n, p in corpus.corpus()}
    assert len(full) > len(QUICK)
    for c, n, p in QUICK:
        np.testing.assert_array_equal(full[(c, n)], p)


def test_gcode_strokes_start_where_the_pen_went_down(tmp_path):
    f = tmp_path / "t.gcode"
    f.write_text("G21 (metric)\nG1 X1 Y1\nM300 S30.00 (pen down)\nG1 X2 Y1\nG1 X2 Y3 F3500\n"
                 "M300 S50.00 (pen up)\nG0 X9 Y9\nM300 S30\nM300 S50\n"  # a dot: no stroke
                 "G1 X5 Y5\nM300 S30\nG1 X6 Y5\nM300 S255 (servo off)\n")
    strokes = corpus.read_gcode(f)
    assert [s.tolist() for s in strokes] == [[[1, 1], [2, 1], [2, 3]], [[5, 5], [6, 5]]]
