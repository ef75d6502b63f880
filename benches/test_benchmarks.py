"""Python-level benchmarks with pytest-benchmark (the `bench` extra). Not part of the test run
(pytest collects `tests/` only); run them with

    .venv/bin/python -m pytest benches/test_benchmarks.py --benchmark-only

Each group times cobotraj against the peer named in it, in the same run.
"""

from __future__ import annotations

import numpy as np
import pytest

import cobotraj as ct

pytest.importorskip("pytest_benchmark")
scipy_interpolate = pytest.importorskip("scipy.interpolate")

ROBOT = ct.Robot.paper_arm()
PATH = ct.reference_path()
TRAJ = ct.plan(PATH, ROBOT, 200.0, 100.0)
T, Q = TRAJ.planned_times, TRAJ.q(TRAJ.planned_times)
BC = ([(1, np.zeros(4)), (2, np.zeros(4))], [(1, np.zeros(4)), (2, np.zeros(4))])


@pytest.mark.benchmark(group="fit 686x4")
def test_fit_quintic(benchmark):
    benchmark(ct.fit_quintic, T, Q)


@pytest.mark.benchmark(group="fit 686x4")
def test_scipy_make_interp_spline(benchmark):
    benchmark(scipy_interpolate.make_interp_spline, T, Q, k=5, bc_type=BC)


@pytest.mark.benchmark(group="plan reference path")
def test_plan_reference_path(benchmark):
    traj = benchmark(ct.plan, PATH, ROBOT, 200.0, 100.0)
    assert traj.duration <= 17.8


@pytest.mark.benchmark(group="lookahead 686")
def test_lookahead_two_pass(benchmark):
    benchmark(ct.lookahead, PATH, 200.0, 100.0)


@pytest.mark.benchmark(group="ik 686")
def test_closed_form_ik(benchmark):
    benchmark(ROBOT.ik, PATH)
