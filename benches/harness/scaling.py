"""``ct.plan`` time and peak memory against the number of points, on ``ct.spiral_path(n)``.

Time: in this process, median of repeated runs (fewer for the big paths, with a warm-up only
for the small ones, where one-time costs could show). Memory: the core allocates in Rust, which
tracemalloc cannot see, so each n runs in a fresh subprocess (``python scaling.py --child n``)
that imports numpy and cobotraj, reads its peak resident set, builds the path, plans it once and
reads the peak again: the table gives the absolute peak and the increase over the import
baseline. The peak is the kernel's VmHWM of the child's own address space (/proc/self/status):
on Linux ``ru_maxrss`` carries the parent's peak across fork + exec (a child of this harness
reported the harness's 1.7 GB), so it is only the fallback where /proc is missing.

The fitted exponent is the least-squares slope of log(time) against log(n) over a stated range.
The work follows the planned polyline, not n: the coarse small spirals (segments of 60 mm at
n = 100) get linear points every few mm (thousands of planned points) and sharp corners, so
below n = 10^4 time is not a function of n alone; the table gives the planned count.
"""

from __future__ import annotations

import json
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

SIZES = (100, 1_000, 10_000, 100_000, 1_000_000)
QUICK_SIZES = (100, 1_000, 10_000)
FIT_RANGES = ((1_000, 1_000_000), (10_000, 1_000_000))
QUICK_FIT_RANGES = ((100, 10_000),)
MEMORY_FIT_FROM = 10_000  # below this the increase is within the allocator's noise (a few MB)


def _peak_rss_mb() -> float:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return float(line.split()[1]) / 1024.0  # kB
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: KiB


def child(n: int, v_max: float, a_max: float) -> dict:
    import cobotraj as ct

    base = _peak_rss_mb()
    robot = ct.Robot.paper_arm()
    path = ct.spiral_path(n)
    ct.plan(path, robot, v_max, a_max)
    peak = _peak_rss_mb()
    # Kept for comparison: on Linux it includes the parent's peak (see the module docstring).
    ru = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return {"baseline_mb": base, "peak_mb": peak, "increase_mb": peak - base, "ru_maxrss_mb": ru}


def memory(n: int, v_max: float, a_max: float) -> dict:
    out = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--child", str(n), str(v_max), str(a_max)],
                         capture_output=True, text=True, timeout=600)
    if out.returncode != 0:
        raise RuntimeError(f"scaling child n={n} failed: {out.stderr.strip()[-500:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def fit(ns, ys, lo: int, hi: int) -> float | None:
    """Least-squares slope of log y on log n for lo <= n <= hi (None with < 2 sizes)."""
    pts = [(n, y) for n, y in zip(ns, ys) if lo <= n <= hi and y > 0]
    if len(pts) < 2:
        return None
    x, y = np.log10(np.array(pts, float)).T
    return float(np.polyfit(x, y, 1)[0])


def run(robot, v_max: float, a_max: float, quick: bool, budget_s: float) -> dict:
    import cobotraj as ct
    from timing import stats, time_runs

    rows = []
    for n in (QUICK_SIZES if quick else SIZES):
        path = ct.spiral_path(n)
        small = n <= 10_000
        cpu: list[float] = []

        def once():
            c0 = time.process_time()
            tr = ct.plan(path, robot, v_max, a_max)
            cpu.append(time.process_time() - c0)
            return tr

        ts, tr = time_runs(once, 10 if small else (5 if n <= 100_000 else 3), budget_s, warmup=small)
        # CPU time of the timed runs: plan() is single-threaded, so on an idle machine it equals
        # the wall time; on a shared one it is what the work cost without the waiting.
        rows.append({"n": n, "time": stats(ts), "cpu_median_s": statistics.median(cpu[-len(ts):]),
                     "planned_points": len(tr.planned_points), "duration_s": tr.duration,
                     "repair_rounds": len(tr.repair_rounds) - 1, "time_scale": tr.time_scale,
                     "memory": memory(n, v_max, a_max)})
    ns = [r["n"] for r in rows]
    t = [r["time"]["median_s"] for r in rows]
    mem = [r["memory"]["increase_mb"] for r in rows]
    fits = [{"range": [lo, hi], "time_exponent": fit(ns, t, lo, hi),
             "memory_exponent": fit(ns, mem, max(lo, MEMORY_FIT_FROM), hi)}
            for lo, hi in (QUICK_FIT_RANGES if quick else FIT_RANGES)]
    return {"rows": rows, "fits": fits}


if __name__ == "__main__":
    if len(sys.argv) == 5 and sys.argv[1] == "--child":
        print(json.dumps(child(int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]))))
    else:
        sys.exit("usage: scaling.py --child N V_MAX A_MAX (run by run.py)")
