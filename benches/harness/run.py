"""The peer benchmark harness: cobotraj against the planners people use, batch planning and
scaling, timed and checked in one run.

    python benches/harness/run.py [--quick] [--out benches/results/harness] [--repeat N] [--budget S]
                                  [--sections peers,grid,batch,scaling] [--render harness.json]

Sections, each a table of harness.md (everything in harness.json, plots as PNG):

- peers: for each shape (shapes.py) and planner (peers.py), compute time of repeated runs after
  one warm-up (median, IQR, worst; ratio of medians to cobotraj's plan() on the same shape in
  the same run), the trajectory's duration, and the independent 10 kHz checker's verdict
  (checker.py); then the IK step alone (ik_step.py);
- grid: TOPP-RA's smallest passing gridpoint count (grid_search.py);
- batch: plan_batch against a serial loop of plan (batch_speedup.py);
- scaling: plan() time and peak memory against the number of points (scaling.py).

--quick: the reference path only, few repeats, the two smallest TOPP-RA grids, 50 batch paths,
scaling up to 10^4 points (the CI smoke run, well under a minute).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shlex
import sys
import time
from importlib import metadata
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # run as a script from anywhere: import the harness's siblings

import cobotraj as ct  # noqa: E402
import batch_speedup  # noqa: E402
import checker  # noqa: E402
import grid_search  # noqa: E402
import ik_step  # noqa: E402
import peers  # noqa: E402
import scaling  # noqa: E402
import shapes  # noqa: E402
from timing import cpus, fmt_time, stats, time_runs  # noqa: E402

V_MAX, A_MAX = 200.0, 100.0  # tool limits of the reference scenario (mm/s, mm/s^2)
SECTIONS = ("peers", "grid", "batch", "scaling")
LIMITS = ("joint_range", "joint_velocity", "joint_acceleration", "tool_speed", "tool_acceleration")
PACKAGES = ("cobotraj", "numpy", "scipy", "toppra", "ruckig", "roboticstoolbox-python", "matplotlib")


def versions() -> dict:
    out = {"python": platform.python_version(), "machine": platform.machine(), "cpus": cpus()}
    for pkg in PACKAGES:
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = None
    return out


# ---------------------------------------------------------------------------- sections
def run_peers(robot, all_shapes, quick, repeat, budget_s) -> dict:
    rows, skips, ik = [], [], []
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
                _progress(sname, e.planner, e.variant)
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
                    "note": e.note, "extra": e.extra, "time": st,
                    "ratio_to_cobotraj": st["median_s"] / base if base else None,
                    "duration_s": duration, "check": verdict,
                })
        _progress(sname, "IK step", "")
        step = ik_step.run(path, robot, repeat, budget_s)
        for r in step["rows"]:
            r["ratio_to_cobotraj_plan"] = r["time"]["median_s"] / base if base else None
        ik.append({"shape": sname, **step})
        if step["skipped"]:
            skips.append({"shape": sname, "planner": "RTB", "variant": "ikine_LM / ik_LM", "reason": step["skipped"]})
    return {"rows": rows, "skipped": skips, "ik": ik}


def run_grid(robot, all_shapes, peer_rows, quick, budget_s) -> list[dict]:
    out = []
    grids = grid_search.QUICK_GRIDS if quick else grid_search.GRIDS
    for sname, path in all_shapes.items():
        base = next((r["time"]["median_s"] for r in peer_rows if r["shape"] == sname and r["planner"] == "cobotraj"), None)
        if base is None:
            base = stats(time_runs(lambda: ct.plan(path, robot, V_MAX, A_MAX), 10, 2.0)[0])["median_s"]
        for scale in (1.0, grid_search.MARGIN):
            known = {r["extra"]["gridpoints"]: r for r in peer_rows
                     if r["shape"] == sname and r["planner"] == "TOPP-RA" and r["extra"].get("tool_limits")
                     and r["extra"].get("scale") == scale}
            _progress(sname, "TOPP-RA grid search", f"limits x{scale:g}")
            res = grid_search.search(path, robot, V_MAX, A_MAX, scale, grids, budget_s, 1 if quick else 3, known, base)
            out.append({"shape": sname, "points": len(path), **res})
            if "skipped" in res:
                break
    return out


T_START = time.perf_counter()


def _progress(*what) -> None:
    elapsed = time.perf_counter() - T_START
    print(f"  [{elapsed:6.1f} s] " + " ".join(str(w) for w in what if w) + " ...", file=sys.stderr, flush=True)


def run(quick: bool, repeat: int, budget_s: float, sections: tuple[str, ...]) -> dict:
    robot = ct.Robot.paper_arm()
    all_shapes = shapes.shapes()
    if quick:
        all_shapes = {"reference": all_shapes["reference"]}
    res: dict = {"config": {
        "quick": quick, "repeat": repeat, "budget_s": budget_s, "sections": list(sections),
        "v_max_mm_s": V_MAX, "a_max_mm_s2": A_MAX, "checker_rate_hz": 10_000.0,
        "robot": "paper_arm(tool_length=60)", "versions": versions(), "load_average_start": _load()}}
    if "peers" in sections:
        res["peers"] = run_peers(robot, all_shapes, quick, repeat, budget_s)
    if "grid" in sections:
        res["grid_search"] = run_grid(robot, all_shapes, res.get("peers", {}).get("rows", []), quick,
                                      5.0 if quick else 6 * budget_s)
    if "batch" in sections:
        _progress("plan_batch vs serial plan")
        res["batch"] = batch_speedup.run(robot, V_MAX, A_MAX, 50 if quick else 1000, 3)
    if "scaling" in sections:
        _progress("scaling")
        res["scaling"] = scaling.run(robot, V_MAX, A_MAX, quick, budget_s)
    res["config"]["load_average_end"] = _load()
    return res


def _load() -> list[float] | None:
    """1-, 5- and 15-minute load averages: on a shared machine, what the timings competed with."""
    return list(os.getloadavg()) if hasattr(os, "getloadavg") else None


# ---------------------------------------------------------------------------- markdown
def _f(x, spec=".3f") -> str:
    return "—" if x is None else format(x, spec)


def md_summary(res: dict) -> list[str]:
    """The headline numbers: every planner on the reference path (trimmed columns), cobotraj and
    TOPP-RA's passing grid on every shape, then batch and scaling in a line each."""
    out = ["## Summary", ""]
    rows = res.get("peers", {}).get("rows", [])
    ref = [r for r in rows if r["shape"] == "reference"]
    if ref:
        out += [f"Reference path ({ref[0]['points']} points), every planner; worst = the checker's largest limit "
                "ratio (> 1: violated):", "",
                "| planner | variant | time (median) | × cobotraj | duration (s) | worst limit | ok | deviation (mm) |",
                "|---|---|---|---|---|---|---|---|"]
        for r in ref:
            c = r["check"]
            out.append(f"| {r['planner']} | {r['variant']} | {fmt_time(r['time']['median_s'])} | "
                       f"{_f(r['ratio_to_cobotraj'], '.3g')} | {r['duration_s']:.2f} | {c['worst_limit']} "
                       f"{c['worst_ratio']:.3f} | {'yes' if c['ok'] else '**no**'} | {c['max_deviation_mm']:.3f} |")
        for s in res["peers"].get("ik", []):
            if s["shape"] != "reference":
                continue
            for r in s["rows"][1:]:
                out.append(f"| {r['planner']} (IK step) | {r['variant']} | {fmt_time(r['time']['median_s'])} | "
                           f"{_f(r['ratio_to_cobotraj_plan'], '.3g')} ({r['ratio_to_cobotraj_ik']:.3g} × robot.ik) "
                           f"| — | FK error {r['fk_error_mm']:.3g} mm | — | — |")
        out.append("")
    grid = {(s["shape"], s.get("scale")): s for s in res.get("grid_search", [])}
    if rows:
        out += ["Every shape: cobotraj, and TOPP-RA (joint + tool limits) at the smallest gridpoint count the "
                "checker passes (limits as given / scaled by "
                f"{grid_search.MARGIN:g}; × = its time / cobotraj's):", "",
                "| shape | points | cobotraj plan() | repair rounds | cobotraj worst limit | TOPP-RA, limits as given "
                f"| TOPP-RA, limits × {grid_search.MARGIN:g} |", "|---|---|---|---|---|---|---|"]
        for r in (r for r in rows if r["planner"] == "cobotraj"):
            cells = []
            for scale in (1.0, grid_search.MARGIN):
                g = grid.get((r["shape"], scale))
                if g is None or "skipped" in g:
                    cells.append("—")
                elif g["first_pass"]:
                    fp = g["first_pass"]
                    cells.append(f"{fp['gridpoints']} gridpoints, {fmt_time(fp['time']['median_s'])}, "
                                 f"{fp['ratio_to_cobotraj']:.0f}×")
                else:
                    last = g["steps"][-1]
                    cells.append(f"none up to {last['gridpoints']} (worst {last['worst_ratio']:.4f})")
            out.append(f"| {r['shape']} | {r['points']} | {fmt_time(r['time']['median_s'])} | "
                       f"{r['extra']['repair_rounds']} | {r['check']['worst_limit']} {r['check']['worst_ratio']:.3f} "
                       f"| {cells[0]} | {cells[1]} |")
        out.append("")
    if "batch" in res:
        b = res["batch"]
        out.append(f"- plan_batch of {b['paths']} reference-size paths on {b['threads']} cores: "
                   f"{fmt_time(b['batch']['median_s'])} vs {fmt_time(b['serial']['median_s'])} serial, "
                   f"speed-up **{b['speedup']:.2f}** (target ≥ 1.8; cores it got: {b['cores_used_batch']:.2f}).")
    if "scaling" in res:
        sc = res["scaling"]
        big = sc["rows"][-1]
        fits = "; ".join(f"n^{_f(f['time_exponent'], '.2f')} over {f['range'][0]:,}..{f['range'][1]:,}" for f in sc["fits"])
        out.append(f"- Scaling on ct.spiral_path(n): time ∝ {fits} (target ≤ 1.1); n = {big['n']:,}: "
                   f"{fmt_time(big['time']['median_s'])}, peak {big['memory']['peak_mb']:.0f} MB "
                   f"(+{big['memory']['increase_mb']:.0f} MB over the imports).")
    out.append("")
    return out


def md_peers(res: dict) -> list[str]:
    p = res["peers"]
    out = ["## Peers, per shape", "",
           "Time: median, IQR and worst of repeated runs after a warm-up; × cobotraj = median / "
           "cobotraj plan()'s median on the same shape. Limit columns: the checker's largest ratio "
           "(> 1 is a violation, in bold). Δ columns: largest jump between consecutive 10 kHz samples "
           "(continuous acceleration: small and shrinking with the rate). Deviation: largest distance "
           "of the tool from the input polyline.", ""]
    head = ("| planner | variant | time median | IQR | worst | × cobotraj | duration (s) | "
            + " | ".join(LIMITS) + " | ok | max Δqdd (rad/s²) | max Δa tool (mm/s²) | deviation (mm) |")
    for sname in dict.fromkeys(r["shape"] for r in p["rows"]):
        rs = [r for r in p["rows"] if r["shape"] == sname]
        out += [f"### {sname} ({rs[0]['points']} points)", "", head, "|" + "---|" * (head.count("|") - 1)]
        for r in rs:
            t, c = r["time"], r["check"]
            variant = r["variant"]
            if r["planner"] == "cobotraj":
                variant += f" ({r['extra']['repair_rounds']} repair rounds, time scale {r['extra']['time_scale']:.4f})"
            lim = " | ".join((f"**{c['limit_ratios'][k]:.3f}**" if c["limit_ratios"][k] > 1 + 1e-9
                              else f"{c['limit_ratios'][k]:.3f}") for k in LIMITS)
            out.append(f"| {r['planner']} | {variant} | {fmt_time(t['median_s'])} | {fmt_time(t['iqr_s'])} | "
                       f"{fmt_time(t['worst_s'])} | {_f(r['ratio_to_cobotraj'], '.3g')} | {r['duration_s']:.3f} | "
                       f"{lim} | {'yes' if c['ok'] else '**no**'} | {c['joint_acc_jump_rad_s2']:.4f} | "
                       f"{c['tool_acc_jump_mm_s2']:.3f} | {c['max_deviation_mm']:.4f} |")
        out.append("")
    out += ["### The IK step alone", "",
            "Every shape's points solved one after the other (each seeded with the previous answer). "
            "FK error: largest distance of FK(answer) from the target point, by cobotraj's FK and by "
            "RTB's own `fkine`. Joint diff: largest |q − cobotraj's q|.", "",
            "| shape | solver | time median | IQR | worst | × cobotraj ik | × cobotraj plan() | solved "
            "| FK error (mm) | RTB fkine error (mm) | joint diff (rad) | in range |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for s in p["ik"]:
        for r in s["rows"]:
            t = r["time"]
            out.append(f"| {s['shape']} | {r['planner']} {r['variant']} | {fmt_time(t['median_s'])} | "
                       f"{fmt_time(t['iqr_s'])} | {fmt_time(t['worst_s'])} | {r['ratio_to_cobotraj_ik']:.3g} | "
                       f"{_f(r['ratio_to_cobotraj_plan'], '.3g')} | {r['success']}/{r['points']} | "
                       f"{r['fk_error_mm']:.3g} | {_f(r['fk_error_own_mm'], '.3g')} | {r['joint_diff_rad']:.3g} | "
                       f"{'yes' if r['in_range'] else '**no**'} |")
    out.append("")
    return out


def md_grid(res: dict) -> list[str]:
    out = ["## TOPP-RA: smallest gridpoint count the checker passes", "",
           "TOPP-RA with the joint and the tool limits (the peer table's 'joint + tool limits' rows), "
           "gridpoints going up until the 10 kHz checker finds no violation of the real limits; once "
           "with the limits as they are and once with every limit given to TOPP-RA scaled by "
           f"{grid_search.MARGIN:g}. Failing grids are timed once (grids the peer table already ran are "
           "reused, with its times), the passing one over repeated runs. × cobotraj = TOPP-RA time / "
           "cobotraj plan() on the same shape (the target: ≥ 1000).", "",
           "| shape | limits given | first passing grid | its time | × cobotraj plan() | duration (s) | search ended |",
           "|---|---|---|---|---|---|---|"]
    for s in res["grid_search"]:
        if "skipped" in s:
            out.append(f"| {s['shape']} | — | skipped: {s['skipped']} | | | | |")
            continue
        fp = s["first_pass"]
        lim = "as they are" if s["scale"] == 1.0 else f"× {s['scale']:g}"
        if fp:
            out.append(f"| {s['shape']} | {lim} | {fp['gridpoints']} | {fmt_time(fp['time']['median_s'])} "
                       f"({fp['time']['runs']} runs) | {fp['ratio_to_cobotraj']:.0f} | {fp['duration_s']:.3f} | passed |")
        else:
            last = s["steps"][-1]
            out.append(f"| {s['shape']} | {lim} | **none** (last tried {last['gridpoints']}: "
                       f"{last['worst_limit']} {last['worst_ratio']:.4f}) | — | — | — | {s['stopped']} |")
    out += ["", "Every grid tried:", "",
            "| shape | limits given | gridpoints | time | × cobotraj plan() | duration (s) | worst limit | ratio | ok |",
            "|---|---|---|---|---|---|---|---|---|"]
    for s in res["grid_search"]:
        for st in s.get("steps", []):
            lim = "as they are" if s["scale"] == 1.0 else f"× {s['scale']:g}"
            out.append(f"| {s['shape']} | {lim} | {st['gridpoints']} | {fmt_time(st['time']['median_s'])}"
                       f"{' (peer table)' if st['reused_from_peer_table'] else ''} | {st['ratio_to_cobotraj']:.0f} | "
                       f"{st['duration_s']:.3f} | {st['worst_limit']} | {st['worst_ratio']:.4f} | "
                       f"{'yes' if st['ok'] else '**no**'} |")
    out.append("")
    return out


def md_batch(res: dict) -> list[str]:
    b = res["batch"]
    return ["## plan_batch against a serial loop of plan()", "",
            f"{b['paths']} reference-size paths ({b['points_per_path']} points each: the reference path rotated "
            "by up to ±4°, scaled 0.97–1.03, shifted up to ±5 mm), the same limits; median of "
            f"{b['serial']['runs']} alternating runs each; plan_batch on all {b['threads']} cores.", "",
            "| paths | serial plan() loop | IQR | plan_batch | IQR | speed-up | per path (serial) | "
            "cores used serial / batch (CPU ÷ wall) | identical results |",
            "|---|---|---|---|---|---|---|---|---|",
            f"| {b['paths']} | {fmt_time(b['serial']['median_s'])} | {fmt_time(b['serial']['iqr_s'])} | "
            f"{fmt_time(b['batch']['median_s'])} | {fmt_time(b['batch']['iqr_s'])} | **{b['speedup']:.2f}** | "
            f"{fmt_time(b['per_path_serial_s'])} | {b['cores_used_serial']:.2f} / {b['cores_used_batch']:.2f} | "
            f"{'yes' if b['identical_results'] else '**no**'} |", "",
            *(["Linux autogroup scheduling is on here: when other sessions keep the cores busy, the CPU is "
               "shared per session, not per thread, so plan_batch gets no more cores than the serial loop "
               "(the 'cores used' column) and the speed-up cannot show; on an idle machine it gets both.", ""]
              if b.get("autogroup_scheduling") and b["cores_used_batch"] < 0.75 * b["threads"] else [])]


def md_scaling(res: dict) -> list[str]:
    sc = res["scaling"]
    out = ["## Scaling: plan() of ct.spiral_path(n)", "",
           "Time: median of repeated runs in this process. Memory: peak resident set (VmHWM) of a fresh "
           "subprocess that imports, builds the path and plans it once; 'increase' is over its own peak "
           "after the imports (ru_maxrss would carry this harness's own peak into the child).", "",
           "| n | planned points | time median | IQR | runs | CPU time median | time per point | "
           "trajectory duration (s) | repair rounds | peak memory (MB) | increase (MB) |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in sc["rows"]:
        t, m = r["time"], r["memory"]
        out.append(f"| {r['n']:,} | {r['planned_points']:,} | {fmt_time(t['median_s'])} | {fmt_time(t['iqr_s'])} | {t['runs']} | "
                   f"{fmt_time(r['cpu_median_s'])} | "
                   f"{fmt_time(t['median_s'] / r['n'])} | {r['duration_s']:.3f} | {r['repair_rounds']} | "
                   f"{m['peak_mb']:.1f} | {m['increase_mb']:.1f} |")
    out += ["", "Fitted exponents (least squares on log-log; memory from n ≥ "
            f"{scaling.MEMORY_FIT_FROM:,} only). Below 10⁴ points the spiral's segments are long (60 mm at "
            "n = 100), so the planner adds linear points and meets sharp corners: the work follows the "
            "planned points, not n, which flattens a fit that starts there.", ""]
    for f in sc["fits"]:
        lo, hi = f["range"]
        out.append(f"- n = {lo:,} .. {hi:,}: time ∝ n^{_f(f['time_exponent'])}, "
                   f"memory increase ∝ n^{_f(f['memory_exponent'])}")
    out.append("")
    return out


NOTES = [
    "cobotraj: `ct.plan` does every stage (look-ahead, ACC/DEC profiles, IK, timing, quintic fit, "
    "certification with repair).",
    "scipy: `make_interp_spline(k=5)` on cobotraj's own (planned_times, q) with zero end velocity and "
    "acceleration: one stage of cobotraj's pipeline (the fit alone), a timing peer; its curve is "
    "cobotraj's, so the checker agrees.",
    "TOPP-RA: the IK joint points as a cubic spline over the normalised chord length s ∈ [0, 1], joint "
    "velocity/acceleration constraints, and for 'joint + tool limits' the tool speed as a per-joint "
    "velocity bound and the tool acceleration as a 16-gon inscribed in the disc (plus |a_z|) of "
    "second-order constraints (`J q'' + J̇ q'`); `ParametrizeConstAccel`. It enforces the constraints at "
    "the gridpoints only.",
    "Ruckig (community build): state-to-state only. It is timed on a time-optimal, jerk-limited "
    "rest-to-rest move from the first joint point to the farthest one (jerk limit 10 × a_max, the robot "
    "has none); it does not follow the path, as its deviation shows. Waypoints need Ruckig Pro or its "
    "cloud API, which a benchmark must not call.",
    "RTB mstraj: `mstraj(q_via, dt=1 ms, tacc, qdmax=joint speed limits)` through `robot.ik` of "
    "cobotraj's planned polyline. On a dense path every segment lasts its 2·tacc minimum, so tacc sets "
    "the duration; two values: the smallest whose blends keep the joint accelerations within a_max "
    "(estimated from the via points, mstraj has no acceleration limit) and the one that gives cobotraj's "
    "duration. Its 1 kHz samples (q, qd, qdd) are joined for the 10 kHz checker by the quintic Hermite "
    "interpolant of each sample step, which reproduces mstraj's motion exactly (linear segments and "
    "quintic jtraj blends, all joining at samples). It knows no tool limit; its blends cut the via "
    "points and its last blend (half length, ending at rest) overshoots.",
    "RTB IK: `DHRobot` from the paper arm's D-H table (mm), ranges and tool, FK checked against "
    "cobotraj's; full target poses (pen straight down, pitch 0), default tolerances, each point seeded "
    "with the previous answer. roboticstoolbox 1.5.0 `DHRobot.ik_LM` removes the tool from the target "
    "and then solves with a chain that already ends in the tool: its answers report success but put the "
    "tool point one tool length (60 mm) off, by both FKs.",
    "Checker (benches/harness/checker.py), the same for every planner: samples q(t) at 10 kHz, tool "
    "motion by finite differences of cobotraj's FK of the samples (not the planner's Jacobians), exact "
    "point-to-segment deviation from the input polyline. Joint velocity/acceleration from the planner's "
    "own derivatives where it gives them (all here).",
]


def _fmt_load(load) -> str:
    return "unknown" if load is None else " / ".join(f"{x:.1f}" for x in load)


def markdown(res: dict, command: str) -> str:
    cfg = res["config"]
    out = ["# cobotraj peer harness", "",
           f"Command: `{command}`. Tool limits v_max {cfg['v_max_mm_s']:g} mm/s, a_max {cfg['a_max_mm_s2']:g} mm/s²; "
           f"joint limits of the paper arm (`ct.Robot.paper_arm(tool_length=60)`); checker at "
           f"{cfg['checker_rate_hz']:g} Hz. Peer times: up to {cfg['repeat']} runs after a warm-up (at least 3, "
           f"fewer when an entry's {cfg['budget_s']:g} s budget is spent). A 2-core machine shared with other "
           "work: ratios within one run are the comparable numbers. Load average (1, 5, 15 min) at the start "
           f"{_fmt_load(cfg['load_average_start'])}, at the end {_fmt_load(cfg['load_average_end'])}.", "",
           "Versions: " + ", ".join(f"{k} {v}" for k, v in cfg["versions"].items()), ""]
    out += md_summary(res)
    if "peers" in res:
        out += md_peers(res)
    if "grid_search" in res:
        out += md_grid(res)
    if "batch" in res:
        out += md_batch(res)
    if "scaling" in res:
        out += md_scaling(res)
    skips = res.get("peers", {}).get("skipped", [])
    if res.get("figures_skipped"):
        skips = skips + [{"planner": "plots", "variant": "", "reason": res["figures_skipped"]}]
    if skips:
        out += ["## Skipped", ""]
        seen = set()
        for s in skips:
            key = (s["planner"], s["variant"], s["reason"])
            if key in seen:  # the same reason on every shape: say it once
                continue
            seen.add(key)
            out.append(f"- {s['planner']} {s['variant']}: {s['reason']}")
        out.append("")
    if res.get("figures"):
        out += ["## Plots", "", *[f"![{f}]({f})" for f in res["figures"]], ""]
    out += ["## Notes", "", *[f"- {n}" for n in NOTES], ""]
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="reference path only, few repeats, small sizes (CI smoke)")
    ap.add_argument("--out", default="benches/results/harness", help="folder for harness.md, harness.json, PNGs")
    ap.add_argument("--repeat", type=int, default=None, help="timed runs per peer entry (default 30, quick 2)")
    ap.add_argument("--budget", type=float, default=None, help="seconds of timing per entry (default 5, quick 1)")
    ap.add_argument("--sections", default=",".join(SECTIONS), help=f"comma-separated subset of {','.join(SECTIONS)}")
    ap.add_argument("--render", metavar="JSON", help="only re-write harness.md and the plots of --out from "
                    "this harness.json (no measuring)")
    args = ap.parse_args()
    out = Path(args.out)
    if args.render:
        res = json.loads(Path(args.render).read_text())
        write(res, out, res["config"]["command"])
        return
    sections = tuple(s for s in args.sections.split(",") if s)
    bad = set(sections) - set(SECTIONS)
    if bad:
        ap.error(f"unknown sections {sorted(bad)}; choose from {SECTIONS}")
    repeat = args.repeat or (2 if args.quick else 30)
    budget = args.budget or (1.0 if args.quick else 5.0)
    res = run(args.quick, repeat, budget, sections)
    command = "python benches/harness/run.py" + "".join(f" {shlex.quote(a)}" for a in sys.argv[1:])
    res["config"]["command"] = command
    write(res, out, command)
    (out / "harness.json").write_text(json.dumps(res, indent=2, default=float))
    print(f"wrote {out / 'harness.md'}, {out / 'harness.json'} and the plots", file=sys.stderr)


def write(res: dict, out: Path, command: str) -> None:
    """harness.md and the PNG plots of `res` into `out`."""
    out.mkdir(parents=True, exist_ok=True)
    try:
        import figures

        res["figures"] = figures.write(res, out)
    except ImportError as e:
        res["figures"], res["figures_skipped"] = [], f"matplotlib missing ({e}); pip install matplotlib"
    md = markdown(res, command)
    (out / "harness.md").write_text(md)
    print(md)


if __name__ == "__main__":
    main()
