"""Python-level benchmark of ``ct.plan`` on the reference path, against scipy's
``make_interp_spline(k=5)`` alone on the same (t, q) data, measured in the same run: the
three timed in turn, one call of each per round, so that a shared machine's load changes
reach all of them alike.

    python benches/bench_plan.py [--repeat 200]
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np

import cobotraj as ct
from stats import describe, timeit_interleaved


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=200)
    args = ap.parse_args()
    from scipy.interpolate import make_interp_spline

    robot = ct.Robot.paper_arm()
    path = ct.reference_path()
    traj = ct.plan(path, robot, 200.0, 100.0)
    t, q = traj.planned_times, traj.q(traj.planned_times)
    zeros = np.zeros(4)
    bc = ([(1, zeros), (2, zeros)], [(1, zeros), (2, zeros)])
    ours, fit, scipy_fit = timeit_interleaved(
        [lambda: ct.plan(path, robot, 200.0, 100.0), lambda: ct.fit_quintic(t, q), lambda: make_interp_spline(t, q, k=5, bc_type=bc)],
        args.repeat,
    )
    print(f"reference path: duration {traj.duration:.4f} s ({traj.duration / 16.2:.3f} x TOPP-RA's 16.2 s)")
    print(f"  ct.plan (all stages)          {describe(ours, unit='ms')}")
    print(f"  ct.fit_quintic alone          {describe(fit, unit='ms')}")
    print(f"  scipy make_interp_spline(k=5) {describe(scipy_fit, unit='ms')}")
    r = statistics.median(ours) / statistics.median(scipy_fit)
    print(f"  ct.plan / scipy fit = {r:.1f}   (target <= 0.5)")
    print(f"  scipy fit / ct.fit_quintic = {statistics.median(scipy_fit) / statistics.median(fit):.1f}")


if __name__ == "__main__":
    main()
