"""The paper's figures for the reference path: plan the reference path on the paper's arm (v_m = 200 mm/s,
a_m = 100 mm/s², pen 60 mm, Tab. 5 joint limits) and draw the paper's Figs. 6, 7, 8, 10 and 11
into ``benches/results/`` as small PNGs, with the report table beside the paper's figures
(``benches/results/reference_plan.txt``, what ``cobotraj plan`` prints).

Run: ``.venv/bin/python benches/make_figures.py`` (needs the ``plot`` extra: matplotlib).
"""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import cobotraj as ct
from cobotraj import plots
from cobotraj.cli import FIGURES, main

OUT = Path(__file__).resolve().parent / "results"
DPI = 80


def run() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    traj = ct.plan(ct.reference_path(), ct.Robot.paper_arm(tool_length=60.0), v_max=200.0, a_max=100.0)
    for fname, func in FIGURES:
        fig = getattr(plots, func)(traj)
        fig.savefig(OUT / fname, dpi=DPI)
        plots.close(fig)
        print(f"wrote {OUT / fname} ({(OUT / fname).stat().st_size // 1024} KiB)")
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        main(["plan"])
    (OUT / "reference_plan.txt").write_text(buf.getvalue(), encoding="utf-8")
    print(buf.getvalue(), end="")


if __name__ == "__main__":
    run()
