"""``ct.plan_batch`` of many reference-size paths against a serial loop of ``ct.plan``.

The paths are the reference path, each rotated about its centroid by up to ±4°, scaled by
0.97..1.03 and shifted by up to ±5 mm in x and y (numpy's default_rng(seed)), so every path is
a different planning problem of the reference's size and kind (lines, arcs, corners) inside the
same working area. Both sides plan the same list with the same limits, without a warm-up (one
run plans `count` paths, far more work than any one-time cost), alternating so that a load change
on the shared machine hits both alike. The batch uses every available core (``threads=None``),
and its results are compared with the serial ones. Each run's CPU time over its wall time says
how many cores it actually got.
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

import numpy as np

import cobotraj as ct
from timing import cpus, stats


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

    sides = {"serial": serial, "batch": batch}
    wall: dict[str, list[float]] = {k: [] for k in sides}
    cpu: dict[str, list[float]] = {k: [] for k in sides}
    last = {}
    for _ in range(repeat):
        for side, fn in sides.items():
            c0, t0 = time.process_time(), time.perf_counter()
            last[side] = fn()
            wall[side].append(time.perf_counter() - t0)
            cpu[side].append(time.process_time() - c0)
    same = all(a.duration == b.duration and np.array_equal(a.control_points, b.control_points)
               for a, b in zip(last["serial"], last["batch"]))
    st = {side: stats(wall[side]) for side in sides}
    # CPU time / wall time: the cores each side actually got (on a machine shared with other
    # work, the batch's speed-up cannot exceed what it was given).
    cores = {side: statistics.median(c / w for c, w in zip(cpu[side], wall[side])) for side in sides}
    return {"paths": count, "points_per_path": len(paths[0]), "threads": cpus(),
            "serial": st["serial"], "batch": st["batch"],
            "speedup": st["serial"]["median_s"] / st["batch"]["median_s"],
            "per_path_serial_s": st["serial"]["median_s"] / count,
            "cores_used_serial": cores["serial"], "cores_used_batch": cores["batch"],
            "autogroup_scheduling": _autogroup(),
            "identical_results": bool(same)}


def _autogroup() -> bool | None:
    """Is Linux's autogroup scheduling on? Then a busy machine's CPU is shared per session, not
    per thread, and a process gets no more of it with two threads than with one."""
    try:
        return Path("/proc/sys/kernel/sched_autogroup_enabled").read_text().strip() == "1"
    except OSError:
        return None
