"""The peer benchmark harness: every shape x every planner, timed and checked in the same run.

    python benches/harness/run.py [--quick] [--out benches/results/harness] [--repeat N]

For each shape (shapes.py) and planner (peers.py): compute time of repeated runs after one
warm-up (median, IQR, worst; ratio of medians to cobotraj's plan() on the same shape in the same
run), the trajectory's duration, and the independent 10 kHz checker's verdict (checker.py):
largest ratio of every limit, largest acceleration jump, tool deviation from the input polyline.
Writes harness.md (the table) and harness.json (everything) to --out and prints the table.
--quick: the reference path only, few repeats, the two smallest TOPP-RA grids (a CI smoke run).
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
from importlib import metadata
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # run as a script from anywhere: import the harness's siblings

import cobotraj as ct  # noqa: E402
import checker  # noqa: E402
import peers  # noqa: E402
import shapes  # noqa: E402

V_MAX, A_MAX = 200.0, 100.0  # tool limits of the reference scenario (mm/s, mm/s^2)


def time_runs(fn, repeat: int, budget_s: float) -> tuple[list[float], object]:
    """Wall times of up to `repeat` calls after one untimed warm-up; stops early (at >= 3 runs)
    when `budget_s` is spent, so slow peers (TOPP-RA at 11,000 gridpoints) do not dominate the
    run. Returns the times and the last call's result (the one checked)."""
    obj = fn()
    ts: list[float] = []
    t_start = time.perf_counter()
    for _ in range(repeat):
        t0 = time.perf_counter()
        obj = fn()
        ts.append(time.perf_counter() - t0)
        if len(ts) >= 3 and time.perf_counter() - t_start > budget_s:
            break
    return ts, obj


def stats(ts: list[float]) -> dict:
    q = statistics.quantiles(ts, n=4) if len(ts) > 1 else [ts[0]] * 3
    return {"runs": len(ts), "median_s": statistics.median(ts), "iqr_s": q[2] - q[0], "worst_s": max(ts)}


def versions() -> dict:
    out = {"python": platform.python_version(), "machine": platform.machine(), "cpus": _cpus()}
    for pkg in ("cobotraj", "numpy", "scipy", "toppra", "ruckig"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = None
    return out


def _cpus() -> int:
    import os

    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def fmt_time(s: float) -> str:
    return f"{s * 1e3:.3f} ms" if s < 1 else f"{s:.3f} s"


def run(quick: bool, repeat: int, budget_s: float) -> dict:
    robot = ct.Robot.paper_arm()
    all_shapes = shapes.shapes()
    if quick:
        all_shapes = {"reference": all_shapes["reference"]}
    rows, skips = [], []
    for sname, path in all_shapes.items():
        robot.ik(path)  # reachable, or this raises with the index of the bad point
        base = None  # cobotraj's median, the denominator of every ratio on this shape
        for adapter in peers.ADAPTERS:
            try:
                entries = adapter(path, robot, V_MAX, A_MAX, quick)
            except Exception as e:  # noqa: BLE001 - a broken peer is reported, not fatal
                skips.append({"shape": sname, "planner": adapter.__name__, "variant": "",
                              "reason": f"adapter failed: {type(e).__name__}: {e}"})
                continue
            for e in entries:
                if isinstance(e, peers.Skip):
                    skips.append({"shape": sname, "planner": e.planner, "variant": e.variant, "reason": e.reason})
                    continue
                print(f"  {sname:13s} {e.planner:9s} {e.variant} ...", file=sys.stderr, flush=True)
                try:
                    ts, obj = time_runs(e.run, repeat, budget_s)
                except Exception as err:  # noqa: BLE001
                    skips.append({"shape": sname, "planner": e.planner, "variant": e.variant,
                                  "reason": f"failed: {type(err).__name__}: {err}"})
                    continue
                st = stats(ts)
                if e.planner == "cobotraj":
                    base = st["median_s"]
                q, qd, qdd, duration = e.view(obj)
                verdict = checker.check(q, duration, robot, V_MAX, A_MAX, path, qd, qdd)
                rows.append({
                    "shape": sname, "points": len(path), "planner": e.planner, "variant": e.variant,
                    "note": e.note, "time": st,
                    "ratio_to_cobotraj": st["median_s"] / base if base else None,
                    "duration_s": duration, "check": verdict,
                })
    return {"config": {"quick": quick, "repeat": repeat, "budget_s": budget_s, "v_max_mm_s": V_MAX,
                       "a_max_mm_s2": A_MAX, "checker_rate_hz": 10_000.0, "robot": "paper_arm(tool_length=60)",
                       "versions": versions()},
            "rows": rows, "skipped": skips}


def markdown(res: dict) -> str:
    lim = ["joint_range", "joint_velocity", "joint_acceleration", "tool_speed", "tool_acceleration"]
    head = ("| shape | planner | variant | time median | IQR | worst | × cobotraj | duration (s) | "
            + " | ".join(lim) + " | ok | max Δqdd (rad/s²) | max Δa tool (mm/s²) | deviation (mm) |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in res["rows"]:
        t, c = r["time"], r["check"]
        ratio = f"{r['ratio_to_cobotraj']:.2f}" if r["ratio_to_cobotraj"] is not None else "—"
        lines.append(
            f"| {r['shape']} ({r['points']}) | {r['planner']} | {r['variant']} | {fmt_time(t['median_s'])} | "
            f"{fmt_time(t['iqr_s'])} | {fmt_time(t['worst_s'])} | {ratio} | {r['duration_s']:.3f} | "
            + " | ".join(f"{c['limit_ratios'][k]:.3f}" for k in lim)
            + f" | {'yes' if c['ok'] else '**no**'} | {c['joint_acc_jump_rad_s2']:.4f} | "
              f"{c['tool_acc_jump_mm_s2']:.3f} | {c['max_deviation_mm']:.4f} |")
    cfg = res["config"]
    out = ["# cobotraj peer harness", "",
           f"Command: `python benches/harness/run.py{' --quick' if cfg['quick'] else ''}`; "
           f"tool limits v_max {cfg['v_max_mm_s']:g} mm/s, a_max {cfg['a_max_mm_s2']:g} mm/s²; "
           f"joint limits of the paper arm; checker at {cfg['checker_rate_hz']:g} Hz. "
           f"Times: up to {cfg['repeat']} runs after a warm-up (fewer for slow peers, budget "
           f"{cfg['budget_s']:g} s per entry); ratio = median / cobotraj's median on the same shape.",
           "Limit ratios > 1 are violations; Δ columns are the largest jump between consecutive "
           "10 kHz samples (a continuous acceleration gives small, rate-dependent jumps).", "",
           "Versions: " + ", ".join(f"{k} {v}" for k, v in cfg["versions"].items()), "", *lines]
    if res["skipped"]:
        out += ["", "Skipped:", ""]
        seen = set()
        for s in res["skipped"]:
            key = (s["planner"], s["variant"], s["reason"])
            if key in seen:  # the same reason on every shape: say it once
                continue
            seen.add(key)
            out.append(f"- {s['planner']} {s['variant']}: {s['reason']}")
    return "\n".join(out) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="reference path only, few repeats (CI smoke)")
    ap.add_argument("--out", default="benches/results/harness", help="folder for harness.md and harness.json")
    ap.add_argument("--repeat", type=int, default=None, help="timed runs per entry (default 30, quick 5)")
    ap.add_argument("--budget", type=float, default=None, help="seconds of timing per entry (default 10, quick 2)")
    args = ap.parse_args()
    repeat = args.repeat or (5 if args.quick else 30)
    budget = args.budget or (2.0 if args.quick else 10.0)
    res = run(args.quick, repeat, budget)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    md = markdown(res)
    (out / "harness.md").write_text(md)
    (out / "harness.json").write_text(json.dumps(res, indent=2, default=float))
    print(md)
    print(f"wrote {out / 'harness.md'} and {out / 'harness.json'}", file=sys.stderr)


if __name__ == "__main__":
    main()
