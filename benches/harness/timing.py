"""Timing helpers shared by the harness's sections: repeated wall-clock runs, reported as
median, interquartile range and worst."""

from __future__ import annotations

import os
import statistics
import time
from typing import Callable


def time_runs(fn: Callable[[], object], repeat: int, budget_s: float, warmup: bool = True,
              min_runs: int = 3) -> tuple[list[float], object]:
    """Wall times of up to `repeat` calls, after one untimed warm-up unless `warmup` is False;
    stops early (at >= `min_runs` runs) when `budget_s` is spent, so slow peers (TOPP-RA at many
    gridpoints) do not dominate the run. A warm-up call that alone takes longer than the budget
    is kept as the only run (such a call has no start-up cost worth discarding). Returns the
    times and the last call's result (the one that gets checked)."""
    ts: list[float] = []
    if warmup:
        t0 = time.perf_counter()
        obj = fn()
        first = time.perf_counter() - t0
        if first > budget_s:
            return [first], obj
    t_start = time.perf_counter()
    for _ in range(repeat):
        t0 = time.perf_counter()
        obj = fn()
        ts.append(time.perf_counter() - t0)
        if len(ts) >= min(min_runs, repeat) and time.perf_counter() - t_start > budget_s:
            break
    return ts, obj


def stats(ts: list[float]) -> dict:
    q = statistics.quantiles(ts, n=4) if len(ts) > 1 else [ts[0]] * 3
    return {"runs": len(ts), "median_s": statistics.median(ts), "iqr_s": q[2] - q[0], "worst_s": max(ts)}


def fmt_time(s: float) -> str:
    if s < 1e-3:
        return f"{s * 1e6:.1f} µs"
    return f"{s * 1e3:.3f} ms" if s < 1 else f"{s:.3f} s"


def cpus() -> int:
    """Cores this process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
