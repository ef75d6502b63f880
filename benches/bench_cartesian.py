"""Python-level benchmark of stages 1-2 against a peer measured in the same run.

The peer is a straightforward numpy + Python implementation of the same two-pass look-ahead
(Eq. 4 caps vectorised in numpy, the passes in a Python loop) — what a user would write without
cobotraj. Reports median, spread (IQR) and worst of repeated runs, and the ratio to cobotraj.

    python benches/bench_cartesian.py [--repeat 200]
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np

import cobotraj as ct
from stats import describe, timeit


def numpy_two_pass(points: np.ndarray, v_max: float, a_max: float) -> np.ndarray:
    seg = np.diff(points, axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    units = seg / lengths[:, None]
    k = np.linalg.norm(units[1:] - units[:-1], axis=1)
    v2 = np.full(len(points), v_max**2)
    with np.errstate(divide="ignore"):
        v2[1:-1] = np.where(k > 1e-12, np.minimum(v_max**2, a_max * lengths[:-1] / k), v_max**2)
    v2[0] = v2[-1] = 0.0
    reach = 2.0 * (2.0 / 3.0 * a_max) * lengths
    out = v2.tolist()
    r = reach.tolist()
    for i in range(len(r) - 1, -1, -1):
        out[i] = min(out[i], out[i + 1] + r[i])
    for i in range(len(r)):
        out[i + 1] = min(out[i + 1], out[i] + r[i])
    return np.sqrt(out)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=200)
    args = ap.parse_args()
    for name, pts in [("reference (686)", ct.reference_path()), ("spiral (100,000)", ct.spiral_path(100_000))]:
        rep = args.repeat if len(pts) < 10_000 else max(5, args.repeat // 20)
        np.testing.assert_allclose(ct.lookahead(pts, 200.0, 100.0), numpy_two_pass(pts, 200.0, 100.0), rtol=1e-9)
        ours = timeit(lambda: ct.lookahead(pts, 200.0, 100.0), rep)
        ours_it = timeit(lambda: ct.lookahead(pts, 200.0, 100.0, method="iterative"), rep)
        plan = timeit(lambda: ct.cartesian_plan(pts, 200.0, 100.0), rep)
        peer = timeit(lambda: numpy_two_pass(pts, 200.0, 100.0), rep)
        ratio = statistics.median(peer) / statistics.median(ours)
        print(f"{name}")
        print(f"  ct.lookahead two_pass   {describe(ours)}")
        print(f"  ct.lookahead iterative  {describe(ours_it)}")
        print(f"  ct.cartesian_plan       {describe(plan)}")
        print(f"  numpy+python two-pass   {describe(peer)}   (peer / cobotraj = {ratio:.1f}x)")


if __name__ == "__main__":
    main()
