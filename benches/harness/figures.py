"""PNG plots of a harness result (matplotlib, Agg backend; nothing is drawn on screen).

- time_ratios.png: compute time / cobotraj plan() per planner and shape, log scale;
- limit_ratios.png: every limit ratio the checker found, per planner, one panel per shape, a
  line at 1 (above it: a violation);
- toppra_grid.png: TOPP-RA (joint + tool limits) worst limit ratio and duration against the
  gridpoint count, per shape, with and without the margin, cobotraj's duration for reference;
- scaling.png: plan() time and memory increase against the number of points, log-log.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

LIMITS = ("joint_range", "joint_velocity", "joint_acceleration", "tool_speed", "tool_acceleration")


def write(res: dict, out: Path) -> list[str]:
    """Draw every figure the result has data for; the file names written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    for name, draw in (("time_ratios.png", _time_ratios), ("limit_ratios.png", _limit_ratios),
                       ("toppra_grid.png", _toppra_grid), ("scaling.png", _scaling)):
        fig = draw(plt, res)
        if fig is None:
            continue
        fig.savefig(out / name, dpi=110, bbox_inches="tight")
        plt.close(fig)
        written.append(name)
    return written


def _label(r: dict) -> str:
    """Planner and variant without the per-shape numbers (Ruckig's target index, mstraj's tacc),
    so that every shape's bar of one variant lands in the same group."""
    variant = re.sub(r" q\[\d+\] -> q\[\d+\]|, tacc \d+ ms", "", r["variant"])
    return f"{r['planner']}: {variant}"


def _time_ratios(plt, res):
    rows = [r for r in res.get("peers", {}).get("rows", []) if r["planner"] != "cobotraj"]
    ik = [dict(r, shape=s["shape"]) for s in res.get("peers", {}).get("ik", []) for r in s["rows"]
          if r["planner"] != "cobotraj"]
    if not rows:
        return None
    shapes = list(dict.fromkeys(r["shape"] for r in rows))
    labels = list(dict.fromkeys(_label(r) for r in rows))
    ik_labels = list(dict.fromkeys(f"{r['planner']}: {r['variant']} (÷ cobotraj ik)" for r in ik))
    allx = labels + ik_labels
    fig, ax = plt.subplots(figsize=(10, 0.32 * len(allx) * len(shapes) / 2 + 2))
    h = 0.8 / len(shapes)
    for k, s in enumerate(shapes):
        vals = {_label(r): r["ratio_to_cobotraj"] for r in rows if r["shape"] == s}
        vals.update({f"{r['planner']}: {r['variant']} (÷ cobotraj ik)": r["ratio_to_cobotraj_ik"]
                     for r in ik if r["shape"] == s})
        y = np.arange(len(allx)) + k * h
        ax.barh(y, [vals.get(lab, np.nan) for lab in allx], height=h, label=s)
    ax.set_yticks(np.arange(len(allx)) + 0.4 - h / 2, allx, fontsize=7)
    ax.invert_yaxis()
    ax.set_xscale("log")
    ax.axvline(1.0, color="k", lw=0.8)
    ax.set_xlabel("compute time / cobotraj plan() (IK rows: / cobotraj robot.ik), log scale")
    ax.legend(fontsize=8)
    ax.grid(axis="x", which="both", alpha=0.3)
    return fig


def _limit_ratios(plt, res):
    rows = res.get("peers", {}).get("rows", [])
    if not rows:
        return None
    shapes = list(dict.fromkeys(r["shape"] for r in rows))
    fig, axes = plt.subplots(len(shapes), 1, figsize=(11, 3.2 * len(shapes)), squeeze=False)
    for ax, s in zip(axes[:, 0], shapes):
        rs = [r for r in rows if r["shape"] == s]
        x = np.arange(len(rs))
        for j, lim in enumerate(LIMITS):
            ax.scatter(x + (j - 2) * 0.1, [r["check"]["limit_ratios"][lim] for r in rs], s=14, label=lim)
        ax.axhline(1.0, color="r", lw=0.8)
        ax.set_yscale("log")
        ax.set_xticks(x, [_label(r) for r in rs], rotation=35, ha="right", fontsize=6)
        ax.set_title(f"{s}: largest ratio of every limit (10 kHz checker)", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, ncol=5)
    fig.tight_layout()
    return fig


def _toppra_grid(plt, res):
    searches = [s for s in res.get("grid_search", []) if s.get("steps")]
    if not searches:
        return None
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    colours = {}
    for s in searches:
        c = colours.setdefault(s["shape"], f"C{len(colours)}")
        n = [st["gridpoints"] for st in s["steps"]]
        style = "o-" if s["scale"] == 1.0 else "s:"
        lab = f"{s['shape']}, limits x{s['scale']:g}"
        a1.plot(n, [st["worst_ratio"] - 1.0 for st in s["steps"]], style, color=c, label=lab)
        a2.plot(n, [st["duration_s"] for st in s["steps"]], style, color=c, label=lab)
    for r in res.get("peers", {}).get("rows", []):
        if r["planner"] == "cobotraj" and r["shape"] in colours:
            a2.axhline(r["duration_s"], ls="--", lw=0.8, color=colours[r["shape"]])
    a1.axhline(0.0, color="r", lw=0.8)
    a1.set_yscale("symlog", linthresh=1e-4)
    a1.set(xscale="log", xlabel="gridpoints", ylabel="worst limit ratio - 1 (checker; < 0 passes)",
           title="TOPP-RA joint + tool limits: excess over the limit")
    a2.set(xscale="log", xlabel="gridpoints", ylabel="duration (s)",
           title="TOPP-RA duration (dashed: cobotraj, same colour)")
    for ax in (a1, a2):
        ax.grid(which="both", alpha=0.3)
    a1.legend(fontsize=6)
    fig.tight_layout()
    return fig


def _scaling(plt, res):
    sc = res.get("scaling")
    if not sc or not sc.get("rows"):
        return None
    n = np.array([r["n"] for r in sc["rows"]], float)
    t = np.array([r["time"]["median_s"] for r in sc["rows"]])
    m = np.array([r["memory"]["increase_mb"] for r in sc["rows"]])
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    a1.loglog(n, t, "o-", label="plan() median")
    a2.loglog(n, np.maximum(m, 1e-2), "o-", label="peak RSS increase over the import baseline")
    a2.loglog(n, [r["memory"]["peak_mb"] for r in sc["rows"]], "s--", label="absolute peak RSS")
    a1.loglog(n, t[-1] * n / n[-1], ":", color="gray", label="slope 1 (linear)")
    for f in sc["fits"]:
        lo, hi = f["range"]
        sel = (n >= lo) & (n <= hi)
        if f["time_exponent"] is not None and sel.sum() >= 2:
            c = np.polyfit(np.log10(n[sel]), np.log10(t[sel]), 1)
            a1.loglog(n[sel], 10 ** np.polyval(c, np.log10(n[sel])), "--",
                      label=f"fit {lo:.0e}..{hi:.0e}: n^{f['time_exponent']:.2f}")
    a1.set(xlabel="points n", ylabel="time (s)", title="ct.plan(ct.spiral_path(n))")
    a2.set(xlabel="points n", ylabel="MB", title="peak memory (fresh subprocess)")
    for ax in (a1, a2):
        ax.grid(which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig
