"""``ct.plan_batch`` of many reference-size paths against a serial loop of ``ct.plan``.

The paths are the reference path, each rotated about its centroid by up to ±4°, scaled by
0.97..1.03 and shifted by up to ±5 mm in x and y (numpy's default_rng(seed)), so every path is
a different planning problem of the reference's size and kind (lines, arcs, corners) inside the
same working area. Both sides plan the same list with the same limits, without a warm-up (one
run plans `count` paths, far more work than any one-time cost), alternating so that a load change
on the shared machine hits both alike. The batch uses every available core (``threads=None``),
and its results are compared with the serial ones.
"""

from __future__ import annotations

import numpy as np

import cobotraj as ct
from timing import cpus, stats, time_runs


def perturbed_references(count: int, seed: int = 6) -> list[np.ndarray]:
    base = np.asarray(ct.reference_path(), float)
    centre = base.mean(axis=0)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        th = np.deg2rad(rng.uniform(-4.0, 4.0))
        c, s = np.cos(th), np.sin(th)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        shift = np.r_[rng.uniform(-5.0, 5.0, 2), 0.0]
        out.append(centre + rng.uniform(0.97, 1.03) * (base - centre) @ rot.T + shift)
    return out


def run(robot, v_max, a_max, count: int, repeat: int) -> dict:
    paths = perturbed_references(count)
    for k, p in enumerate(paths):
        try:
            robot.ik(p)
        except ct.PlanningError as e:
            raise AssertionError(f"batch path {k} is not reachable: {e}") from None

    def serial():
        return [ct.plan(p, robot, v_max, a_max) for p in paths]

    def batch():
        return ct.plan_batch(paths, robot, v_max, a_max)

    t_serial, t_batch = [], []
    for _ in range(repeat):
        ts, res_s = time_runs(serial, 1, 0.0, warmup=False)
        t_serial += ts
        ts, res_b = time_runs(batch, 1, 0.0, warmup=False)
        t_batch += ts
    same = all(a.duration == b.duration and np.array_equal(a.control_points, b.control_points)
               for a, b in zip(res_s, res_b))
    s_serial, s_batch = stats(t_serial), stats(t_batch)
    return {"paths": count, "points_per_path": len(paths[0]), "threads": cpus(),
            "serial": s_serial, "batch": s_batch,
            "speedup": s_serial["median_s"] / s_batch["median_s"],
            "per_path_serial_s": s_serial["median_s"] / count,
            "identical_results": bool(same)}
