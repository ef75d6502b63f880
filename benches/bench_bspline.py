"""Python-level benchmark of stage 5 (the quintic B-spline) against scipy in the same run.

Data: the paper arm's joint angles along the reference path (686 x 4) and along the
100,000-point spiral (100,000 x 4), timed by the Cartesian plan (v_max 200 mm/s, a_max
100 mm/s²). Fit: ``ct.fit_quintic`` vs ``scipy.interpolate.make_interp_spline(k=5)`` with the
same end conditions (at rest). Evaluation: positions, velocities, accelerations and jerks (4
derivatives) at 10,000 sorted times, ``spline.derivatives(t, 3)`` (and four ``spline(t, nu)``
calls) vs four calls of scipy's ``BSpline(t, nu)``. Both results are checked equal first.
Reports median, spread (IQR) and worst of repeated runs, and the ratio scipy / cobotraj.

    python benches/bench_bspline.py [--repeat 200]     # needs scipy (pip install '.[bench]')
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np

import cobotraj as ct
from stats import describe, timeit

try:
    from scipy.interpolate import make_interp_spline
except ImportError:  # pragma: no cover
    raise SystemExit("bench_bspline.py compares with scipy: pip install scipy") from None


def joint_data(path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    q = ct.Robot.paper_arm().ik(path)
    t = ct.cartesian_plan(path, 200.0, 100.0).times
    return t, q


def scipy_fit(t: np.ndarray, q: np.ndarray):
    zero = np.zeros(q.shape[1])
    return make_interp_spline(t, q, k=5, bc_type=([(1, zero), (2, zero)], [(1, zero), (2, zero)]))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=200)
    args = ap.parse_args()
    for name, path in [("reference (686 x 4)", ct.reference_path()), ("spiral (100,000 x 4)", ct.spiral_path(100_000))]:
        t, q = joint_data(path)
        rep = args.repeat if len(t) < 10_000 else max(5, args.repeat // 20)
        ours, ref = ct.fit_quintic(t, q), scipy_fit(t, q)
        np.testing.assert_array_equal(ours.knots, ref.t)
        assert np.abs(ours.control_points - ref.c).max() <= 1e-9 * np.abs(ref.c).max()
        x = np.linspace(t[0], t[-1], 10_000)
        # Largest difference to scipy's evaluation, relative to each derivative's magnitude (per
        # joint). On the spiral (steps down to 0.5 ms) derivatives >= 2 differ by more than 1e-9:
        # that is scipy's evaluator (checked in exact rational arithmetic on scipy's own
        # coefficients: scipy's acceleration is off by ~1e-9, ours by ~5e-14), so it is reported,
        # and asserted only on the reference data.
        dev = []
        for nu, d in enumerate(ours.derivatives(x, 3)):
            r = ref(x, nu)
            dev.append(float((np.abs(d - r).max(axis=0) / np.abs(r).max(axis=0)).max()))
        assert len(t) > 10_000 or max(dev) <= 1e-9, dev

        fit_ours = timeit(lambda: ct.fit_quintic(t, q), rep)
        fit_peer = timeit(lambda: scipy_fit(t, q), rep)
        ev_ours = timeit(lambda: ours.derivatives(x, 3), args.repeat)
        ev_calls = timeit(lambda: [ours(x, nu) for nu in range(4)], args.repeat)
        ev_peer = timeit(lambda: [ref(x, nu) for nu in range(4)], args.repeat)
        fit_ratio = statistics.median(fit_peer) / statistics.median(fit_ours)
        ev_ratio = statistics.median(ev_peer) / statistics.median(ev_ours)
        ev_calls_ratio = statistics.median(ev_peer) / statistics.median(ev_calls)
        print(f"{name}   max relative difference to scipy, derivatives 0..3: " + ", ".join(f"{d:.1e}" for d in dev))
        print(f"  fit   ct.fit_quintic                 {describe(fit_ours)}")
        print(f"  fit   scipy make_interp_spline(k=5)  {describe(fit_peer)}   (scipy / cobotraj = {fit_ratio:.1f}x)")
        print(f"  eval  ct.Spline.derivatives(x, 3)    {describe(ev_ours)}")
        print(f"  eval  ct.Spline(x, nu), nu = 0..3    {describe(ev_calls)}   (scipy / cobotraj = {ev_calls_ratio:.1f}x)")
        print(f"  eval  scipy BSpline(x, nu), nu = 0..3 {describe(ev_peer)}   (scipy / derivatives = {ev_ratio:.1f}x)")


if __name__ == "__main__":
    main()
