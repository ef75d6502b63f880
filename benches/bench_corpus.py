"""cobotraj on the path corpus (benches/corpus.py) against TOPP-RA's time-optimal duration.

    python benches/bench_corpus.py [--quick] [--out benches/results/corpus.md]

For every corpus path and planner setting (the ``paper`` and ``jerk_limited`` profiles, each at
a deviation tolerance of 0.5 mm and the default 0.1 mm; jerk_limited with j_max = 20 a_max;
v_max = 200 mm/s, a_max = 100 mm/s² as in the paper): the duration, its ratio to TOPP-RA's,
the refits of the local repair, the global time scale, the binding limit, planning time per
point relative to the reference path's (medians, the two timed alternately in the same run, so
that other work on the machine slows both alike) and the deviation (certified:
``limit_ratios["path_deviation"]`` x tolerance; measured: ``report()["max_deviation_mm"]``).
A setting that needs a ``ct.plan`` argument the installed build lacks is marked n/a; a path
that fails to plan is recorded with its error.

TOPP-RA (``harness/peers.py``: joint + tool limits) runs once per path, on the same points with
edges longer than 2 mm subdivided linearly (cobotraj adds such linear points too; a joint
spline through two far-apart points leaves the straight line, by 20 mm on the 233 mm line).
Its gridpoint count doubles from max(200, 2 N) until the duration changes by less than 0.3 %
(no doubling past 8000: such a path is reported as not converged). It enforces its limits at the gridpoints only (and the tool acceleration as a
16-gon inscribed in the disc), so its duration is the time-optimal reference, not a certified
trajectory. Progress goes to stderr, one line per path; the full run takes a few minutes.
"""

from __future__ import annotations

import argparse
import inspect
import os
import platform
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Callable

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE), str(HERE / "harness")]  # run from anywhere: corpus and the harness's modules

import cobotraj as ct  # noqa: E402
import corpus  # noqa: E402
import peers  # noqa: E402
from timing import cpus  # noqa: E402

V_MAX, A_MAX = 200.0, 100.0  # mm/s, mm/s^2 (the paper's)
DEFAULT_TOLERANCE = 0.1  # mm: ct.plan's documented default
TOPPRA_STEP_MM = 2.0
TOPPRA_CONVERGED = 0.003  # relative change of the duration between two grids
TOPPRA_MAX_GRID = 8000
TIMING_REPEAT, TIMING_MIN_RUNS, TIMING_BUDGET_S = 9, 3, 1.0  # per path and setting, after a warm-up
LONG_PATH = 40  # points: the planning-time ratio is summarised over paths at least this long
PACKAGES = ("cobotraj", "numpy", "scipy", "toppra", "Hershey-Fonts")


@dataclass(frozen=True)
class Setting:
    profile: str
    tolerance: float
    j_max: float | None = None

    @property
    def label(self) -> str:
        return f"{self.profile}, tolerance {self.tolerance:g} mm" + (
            f", j_max {self.j_max:g} mm/s³" if self.j_max else "")


SETTINGS = (Setting("paper", 0.5), Setting("paper", DEFAULT_TOLERANCE),
            Setting("jerk_limited", 0.5, 20 * A_MAX), Setting("jerk_limited", DEFAULT_TOLERANCE, 20 * A_MAX))


def plan_kwargs(s: Setting, params) -> tuple[dict | None, str]:
    """(keyword arguments of ct.plan for `s`, note). None when the build cannot run `s`: an
    argument it lacks is left out only where its value is what the build does anyway (its one
    profile, "paper"; its default tolerance)."""
    kw, left_out = {}, []
    for key, value, implied in (("profile", s.profile, "paper"), ("tolerance", s.tolerance, DEFAULT_TOLERANCE)):
        if key in params:
            kw[key] = value
        elif value == implied:
            left_out.append(f"`{key}`")
        else:
            return None, f"n/a: this build's ct.plan has no `{key}` argument"
    if s.j_max is not None:
        kw["j_max"] = s.j_max
    return kw, f"plan() without {' and '.join(left_out)}: not in this build" if left_out else ""


# ---------------------------------------------------------------------------- measurements
def time_interleaved(fn: Callable[[], ct.Trajectory], ref: Callable[[], object] | None
                     ) -> tuple[float, float | None, ct.Trajectory]:
    """Median wall times of `fn` and of `ref` (None: not timed), run alternately after a
    warm-up of each, so that both see the same load: the machine may be building or testing
    something else meanwhile. Also the last result of `fn`."""
    obj = fn()
    if ref is not None:
        ref()
    ts: list[float] = []
    rs: list[float] = []
    start = time.perf_counter()
    while len(ts) < TIMING_REPEAT and (len(ts) < TIMING_MIN_RUNS or time.perf_counter() - start < TIMING_BUDGET_S):
        t0 = time.perf_counter()
        obj = fn()
        t1 = time.perf_counter()
        if ref is not None:
            ref()
            rs.append(time.perf_counter() - t1)
        ts.append(t1 - t0)
    return statistics.median(ts), statistics.median(rs) if rs else None, obj


# The reference path's planned-point count per setting (`repr` of its keywords), planned once.
_REF_PLANNED: dict[str, int] = {}


def plan_row(points, robot, kw: dict, tolerance: float, ref_points: np.ndarray | None) -> dict:
    """One setting on one path: what the trajectory reports, and its planning time per point
    relative to the reference path's (`ref_points`; None when that does not plan)."""
    ref, n_ref = None, 0
    if ref_points is not None:
        ref, n_ref = (lambda: ct.plan(ref_points, robot, V_MAX, A_MAX, **kw)), len(ref_points)
    try:
        plan_s, ref_s, traj = time_interleaved(lambda: ct.plan(points, robot, V_MAX, A_MAX, **kw), ref)
    except Exception as e:  # noqa: BLE001 - a failed plan is a result of the bench
        return {"error": f"{type(e).__name__}: {e}"}
    key = repr(sorted(kw.items()))
    if ref is not None and key not in _REF_PLANNED:
        _REF_PLANNED[key] = len(ref().planned_points)
    ref_planned = _REF_PLANNED.get(key)
    rep = traj.report()
    ratios = rep["limit_ratios"]
    binding = max(ratios, key=ratios.get)
    dev = ratios.get("path_deviation")
    return {"duration_s": traj.duration, "refits": len(traj.repair_rounds) - 1,
            "time_scale": traj.time_scale, "binding": binding, "binding_ratio": ratios[binding],
            "certified_dev_mm": None if dev is None else dev * tolerance,
            "max_dev_mm": rep["max_deviation_mm"], "plan_s": plan_s,
            "per_point_ratio": None if ref_s is None else (plan_s / len(points)) / (ref_s / n_ref),
            "planned": len(traj.planned_points),
            "per_planned_ratio": None if ref_s is None else (plan_s / len(traj.planned_points)) / (ref_s / ref_planned)}


def toppra_reference(points, robot) -> dict:
    """TOPP-RA's duration on a grid that has converged (see the module doc). Only whole
    doublings count: a last step capped at less than 2x would pass the test too easily."""
    dense = corpus.sampled(points, TOPPRA_STEP_MM)
    n, prev = min(max(200, 2 * len(dense)), TOPPRA_MAX_GRID), None
    grids: list[dict] = []
    out: dict = {"points": len(dense), "grids": grids, "converged": False, "duration_s": None, "last_change": None}
    while True:
        e = peers.toppra_at(dense, robot, V_MAX, A_MAX, n)
        if isinstance(e, peers.Skip):
            return {"skipped": e.reason}
        t0 = time.perf_counter()
        try:
            duration = float(e.run().duration)
        except Exception as err:  # noqa: BLE001 - recorded: does TOPP-RA fail on this path?
            grids.append({"n": n, "error": f"{type(err).__name__}: {err}"})
        else:
            grids.append({"n": n, "duration_s": duration, "solve_s": time.perf_counter() - t0})
            out.update(duration_s=duration, grid=n, solve_s=grids[-1]["solve_s"])
            if prev is not None:
                out["last_change"] = abs(duration - prev) / prev
                if out["last_change"] < TOPPRA_CONVERGED:
                    out["converged"] = True
                    return out
            prev = duration
        if 2 * n > TOPPRA_MAX_GRID:
            return out
        n *= 2


def _plans(points, robot, kw) -> bool:
    try:
        ct.plan(points, robot, V_MAX, A_MAX, **kw)
        return True
    except Exception:  # noqa: BLE001 - its own row records the error
        return False


def run(quick: bool) -> dict:
    robot = ct.Robot.paper_arm()
    params = inspect.signature(ct.plan).parameters
    paths = corpus.corpus(quick)
    plans = {s: plan_kwargs(s, params) for s in SETTINGS}
    ref_points = np.asarray(ct.reference_path(), float)
    refs = {s: ref_points if kw is not None and _plans(ref_points, robot, kw) else None for s, (kw, _) in plans.items()}
    rows: list[dict] = []
    load_start = os.getloadavg()[0]
    t_start = time.perf_counter()
    for k, (category, name, pts) in enumerate(paths):
        print(f"  [{time.perf_counter() - t_start:6.1f} s] {k + 1}/{len(paths)} {category}/{name} "
              f"({len(pts)} points)", file=sys.stderr, flush=True)
        row: dict = {"category": category, "name": name, "points": len(pts),
               "length_mm": float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()), "plans": {}}
        for s, (kw, _) in plans.items():
            if kw is not None:
                row["plans"][s] = plan_row(pts, robot, kw, s.tolerance, refs[s])
        row["toppra"] = toppra_reference(pts, robot)
        top = row["toppra"].get("duration_s")
        for p in row["plans"].values():
            p["ratio_toppra"] = p["duration_s"] / top if "error" not in p and top else None
        rows.append(row)
    return {"rows": rows, "plans": plans, "quick": quick, "wall_s": time.perf_counter() - t_start,
            "load": (load_start, os.getloadavg()[0]), "signature": str(inspect.signature(ct.plan))}


# ---------------------------------------------------------------------------- report
def fmt(x, spec: str = ".3f") -> str:
    return "n/a" if x is None else format(x, spec)


def summary(rows: list[dict], s: Setting) -> dict:
    done = [(r, r["plans"][s]) for r in rows if s in r["plans"] and "error" not in r["plans"][s]]
    errors = sum(1 for r in rows if "error" in r["plans"].get(s, {}))

    def worst(items, key, fn=max):
        items = [(r, p) for r, p in items if p[key] is not None]
        if not items:
            return None
        r, p = fn(items, key=lambda rp: rp[1][key])
        return p[key], f"{r['category']}/{r['name']}"

    ratios = [p["ratio_toppra"] for _, p in done if p["ratio_toppra"] is not None]
    refits = [p["refits"] for _, p in done]
    return {
        "planned": len(done), "errors": errors,
        "ratio_median": statistics.median(ratios) if ratios else None,
        "ratio_worst": worst(done, "ratio_toppra"),
        "refits": (refits.count(0), refits.count(1), refits.count(2), sum(1 for x in refits if x > 2)),
        "scale_worst": worst(done, "time_scale"),
        "binding_fewest": worst(done, "binding_ratio", min),
        "per_point_worst": worst([(r, p) for r, p in done if r["points"] >= LONG_PATH], "per_point_ratio"),
        "per_planned_worst": worst([(r, p) for r, p in done if r["points"] >= LONG_PATH], "per_planned_ratio"),
        "max_dev_worst": worst(done, "max_dev_mm"),
        "certified_dev_worst": worst(done, "certified_dev_mm"),
    }


def _at(w, spec=".3f") -> str:
    return "n/a" if w is None else f"{w[0]:{spec}} ({w[1]})"


def markdown(res: dict) -> str:
    rows, plans = res["rows"], res["plans"]
    v = {}
    for pkg in PACKAGES:
        try:
            v[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            v[pkg] = "not installed"
    try:
        head = subprocess.run(["git", "-C", str(HERE), "log", "-1", "--format=%h %cs"], capture_output=True,
                              text=True, timeout=10).stdout.strip() or "unknown"
    except OSError:
        head = "unknown"
    built = time.strftime("%Y-%m-%d %H:%M", time.gmtime(Path(ct._core.__file__).stat().st_mtime))
    categories = [r["category"] for r in rows]
    counts = ", ".join(f"{c} {categories.count(c)}" for c in dict.fromkeys(categories))
    out = [
        "# cobotraj on the path corpus vs TOPP-RA's time-optimal duration",
        "",
        f"`python benches/bench_corpus.py{' --quick' if res['quick'] else ''}`: {len(rows)} paths ({counts}), "
        f"v_max {V_MAX:g} mm/s, a_max {A_MAX:g} mm/s², paper arm. Whole run {res['wall_s']:.0f} s on "
        f"{cpus()} cores ({platform.machine()}, Python {platform.python_version()}, load average "
        f"{res['load'][0]:.1f} at the start, {res['load'][1]:.1f} at the end); checkout {head}, "
        f"extension built {built} UTC; "
        + ", ".join(f"{k} {x}" for k, x in v.items()) + ".",
        "",
        f"Installed `ct.plan{res['signature']}`.",
        "",
        "Columns: T = cobotraj's duration; ratio = T / TOPP-RA's; refits = `len(repair_rounds) - 1`; "
        "scale = `time_scale`; binding = the largest of `report()[\"limit_ratios\"]` and its ratio; "
        "t/pt = planning time per point / the reference path's (medians, same setting, the two timed "
        "alternately); planned = `len(planned_points)`; t/planned = planning time per planned point / the "
        "reference path's; plan ms = median planning time; "
        "cert. dev = `limit_ratios[\"path_deviation\"]` x tolerance; max dev = `report()[\"max_deviation_mm\"]`.",
        "",
        "## Summary",
        "",
        "| setting | planned | errors | ratio median | ratio worst | refits 0/1/2/>2 | worst scale | "
        f"fewest binding ratio | worst t/pt (>= {LONG_PATH} points) | worst t/planned (>= {LONG_PATH} points) | "
        "worst max dev mm | worst cert. dev mm |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s, (kw, note) in plans.items():
        if kw is None:
            out.append(f"| {s.label} | {note} |" + " n/a |" * 10)
            continue
        m = summary(rows, s)
        out.append(f"| {s.label}{' (' + note + ')' if note else ''} | {m['planned']} | {m['errors']} | "
                   f"{fmt(m['ratio_median'])} | {_at(m['ratio_worst'])} | {'/'.join(map(str, m['refits']))} | "
                   f"{_at(m['scale_worst'], '.4f')} | {_at(m['binding_fewest'])} | {_at(m['per_point_worst'], '.2f')} | "
                   f"{_at(m['per_planned_worst'], '.2f')} | {_at(m['max_dev_worst'])} | {_at(m['certified_dev_worst'])} |")
    top = [r["toppra"] for r in rows if "skipped" not in r["toppra"]]
    if not top:
        out += ["", f"TOPP-RA skipped: {rows[0]['toppra']['skipped']}." if rows else ""]
    else:
        used = [t["grid"] for t in top if t["duration_s"] is not None]
        grid = f"grid used {min(used)}-{max(used)} gridpoints (median {statistics.median(used):g})" if used else "no grid solved"
        out += ["", f"TOPP-RA: {grid}; {sum(not t['converged'] for t in top)} of {len(top)} paths not converged "
                f"(a doubling past {TOPPRA_MAX_GRID} not run); {sum(t['duration_s'] is None for t in top)} paths "
                f"where it failed on every grid, {sum(any('error' in g for g in t['grids']) for t in top)} with a failed grid."]
    for s, (kw, note) in plans.items():
        out += ["", f"## {s.label}", ""]
        if kw is None:
            out.append(note)
            continue
        if note:
            out += [f"({note})", ""]
        out += ["| category | path | N | length mm | T s | TOPP-RA s | ratio | refits | scale | binding | ratio | "
                "t/pt | planned | t/planned | plan ms | cert. dev mm | max dev mm |",
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            p = r["plans"][s]
            lead = f"| {r['category']} | {r['name']} | {r['points']} | {r['length_mm']:.1f} |"
            if "error" in p:
                out.append(f"{lead} error: {p['error'].replace('|', '/')} |" + " |" * 12)
                continue
            out.append(f"{lead} {p['duration_s']:.3f} | {fmt(r['toppra'].get('duration_s'))} | "
                       f"{fmt(p['ratio_toppra'])} | {p['refits']} | {p['time_scale']:.4f} | {p['binding']} | "
                       f"{p['binding_ratio']:.4f} | {fmt(p['per_point_ratio'], '.2f')} | {p['planned']} | "
                       f"{fmt(p['per_planned_ratio'], '.2f')} | {p['plan_s'] * 1e3:.2f} | "
                       f"{fmt(p['certified_dev_mm'], '.4f')} | {p['max_dev_mm']:.4f} |")
    out += ["", "## TOPP-RA", "",
            f"Points: the path's with edges over {TOPPRA_STEP_MM:g} mm subdivided. Grids: gridpoints: duration s "
            f"(doubled until it changes by < {TOPPRA_CONVERGED:.1%}). Solve: wall time on the grid used.", "",
            "| category | path | N | TOPP-RA points | grids | grid used | converged | T s | solve s |",
            "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        t = r["toppra"]
        lead = f"| {r['category']} | {r['name']} | {r['points']} |"
        if "skipped" in t:
            out.append(f"{lead} skipped: {t['skipped']} |" + " |" * 5)
            continue
        grids = ", ".join(f"{g['n']}: " + (f"{g['duration_s']:.4f}" if "duration_s" in g else "failed")
                          for g in t["grids"])
        conv = "yes" if t["converged"] else f"no (last change {fmt(t['last_change'], '.2%')})"
        out.append(f"{lead} {t['points']} | {grids} | {t.get('grid', 'n/a')} | {conv} | "
                   f"{fmt(t['duration_s'], '.4f')} | {fmt(t.get('solve_s'), '.2f')} |")
    errors = [(r, f"TOPP-RA at {g['n']} gridpoints", g["error"]) for r in rows for g in r["toppra"].get("grids", [])
              if "error" in g]
    errors += [(r, s.label, p["error"]) for r in rows for s, p in r["plans"].items() if "error" in p]
    if errors:
        out += ["", "## Errors", ""] + [f"- {r['category']}/{r['name']}, {what}: {e}" for r, what, e in errors]
    return "\n".join(out) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="corpus(quick=True): one or two paths per category")
    ap.add_argument("--out", type=Path, default=HERE / "results" / "corpus.md")
    args = ap.parse_args()
    text = markdown(run(args.quick))
    print(text)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(f"wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
