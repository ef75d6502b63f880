"""Timing helpers shared by the benchmark scripts: repeated runs after one warm-up, reported as
median, interquartile range and worst, against a peer measured in the same run."""

from __future__ import annotations

import statistics
import time
from typing import Callable

_UNITS = {"us": 1e6, "ms": 1e3, "s": 1.0}


def timeit(fn: Callable[[], object], repeat: int) -> list[float]:
    """Wall times (s) of `repeat` calls of `fn`, after one untimed warm-up call."""
    fn()
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def timeit_interleaved(fns: list[Callable[[], object]], repeat: int) -> list[list[float]]:
    """Wall times (s) of `repeat` calls of each of `fns`, the functions called in turn (one
    call of each per round, after one untimed warm-up of each), so that all of them see the
    same load of a shared machine: list `k` holds the times of `fns[k]`."""
    for fn in fns:
        fn()
    out: list[list[float]] = [[] for _ in fns]
    for _ in range(repeat):
        for fn, ts in zip(fns, out):
            t0 = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t0)
    return out


def describe(ts: list[float], per: int = 1, unit: str = "us") -> str:
    """'median … IQR … worst …' of `ts` divided by `per` (e.g. per point), in `unit`."""
    k = _UNITS[unit] / per
    q = statistics.quantiles(ts, n=4) if len(ts) > 1 else [ts[0]] * 3
    return f"median {statistics.median(ts) * k:10.3f} {unit}  IQR {(q[2] - q[0]) * k:9.3f}  worst {max(ts) * k:10.3f}"
