"""The ``cobotraj`` command line.

``cobotraj plan [PATH.csv]`` plans a path (default: the reference path) on the paper's arm end to
end and prints its report beside the paper's figures; ``cobotraj cartesian [PATH.csv]`` plans
only stages 1-2 (look-ahead and ACC/DEC profiles). Units: mm, mm/s, mm/s², s.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from .cartesian import cartesian_plan, reference_path
from .errors import PlanningError
from .robot import Robot
from .trajectory import plan

# The paper's own figures on its path (§4): execution time, mean tool acceleration, time above
# 0.5 and 0.8 a_m (Fig. 11: "more than 20 s" and "more than 15 s").
PAPER = {"duration_s": 26.8, "mean_tool_acceleration_mm_s2": 66.8, "time_above_0.5_a_max_s": 20.0, "time_above_0.8_a_max_s": 15.0}


def _read_csv(path: str) -> np.ndarray:
    with open(path, encoding="utf-8") as fh:
        first = fh.readline()
    has_header = any(c.isalpha() for c in first.replace("e", "").replace("E", ""))
    return np.loadtxt(path, delimiter="," if "," in first else None, skiprows=int(has_header), ndmin=2)


def _cartesian(args: argparse.Namespace) -> int:
    points = reference_path() if args.path is None else _read_csv(args.path)
    plan = cartesian_plan(points, v_max=args.v_max, a_max=args.a_max, l_step=args.l_step)
    t = np.linspace(0.0, plan.duration, max(2, int(plan.duration * 10_000) + 1))
    speed = plan.speed(t)
    accel = np.abs(plan.acceleration(t))
    name = "reference path" if args.path is None else args.path
    print(f"cobotraj cartesian stage (look-ahead + ACC/DEC), {name}: {len(points)} points")
    print(f"  v_max = {args.v_max:g} mm/s, a_max = {args.a_max:g} mm/s^2")
    print(f"  duration            {plan.duration:10.3f} s")
    print(f"  peak speed          {speed.max():10.3f} mm/s")
    print(f"  peak tangential acc {accel.max():10.3f} mm/s^2")
    print(f"  mean tangential acc {accel.mean():10.3f} mm/s^2")
    return 0


def _plan(args: argparse.Namespace) -> int:
    points = reference_path() if args.path is None else _read_csv(args.path)
    robot = Robot.paper_arm(tool_length=args.tool_length)
    traj = plan(points, robot, v_max=args.v_max, a_max=args.a_max, j_max=args.j_max, l_step=args.l_step)
    rep = traj.report(rate_hz=args.rate)
    name = "reference path" if args.path is None else args.path
    print(f"cobotraj plan: {name}, {len(points)} points, paper arm (pen {args.tool_length:g} mm)")
    print(f"  limits: v_max = {args.v_max:g} mm/s, a_max = {args.a_max:g} mm/s^2, joints of Tab. 5")
    print(f"  {'figure':<34}{'cobotraj':>12}{'paper':>12}")
    rows = [
        ("execution time (s)", "duration_s", "{:.3f}"),
        ("mean tool acceleration (mm/s^2)", "mean_tool_acceleration_mm_s2", "{:.1f}"),
        ("time above 0.5 a_max (s)", "time_above_0.5_a_max_s", "{:.2f}"),
        ("time above 0.8 a_max (s)", "time_above_0.8_a_max_s", "{:.2f}"),
    ]
    for label, key, fmt in rows:
        paper = PAPER[key]
        prefix = "> " if key.startswith("time_above") else ""
        print(f"  {label:<34}{fmt.format(rep[key]):>12}{prefix + format(paper, 'g'):>12}")
    share = rep["time_above_0.5_a_max_s"] / rep["duration_s"]
    print(f"  {'share of time above 0.5 a_max':<34}{share:>12.0%}{'~75%':>12}")
    print("  largest ratio of every limit (certified; <= 1 holds):")
    for lim, ratio in rep["limit_ratios"].items():
        where = rep["binding"][lim]
        joint = "" if where["joint"] is None else f", joint {where['joint']}"
        print(f"    {lim:<20}{ratio:9.4f}   at t = {where['time']:.3f} s (span {where['span']}{joint})")
    print(f"  deviation from the polyline: {rep['max_deviation_mm']:.4f} mm")
    print(f"  repair rounds: {rep['repair_rounds']}, global time scale: {rep['time_scale']:.6f}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="cobotraj", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    cart = sub.add_parser("cartesian", help="plan the Cartesian stage of a path and print its figures")
    cart.add_argument("path", nargs="?", help="CSV of x,y,z in mm (default: the reference path)")
    cart.add_argument("--v-max", type=float, default=200.0, help="tool speed limit, mm/s")
    cart.add_argument("--a-max", type=float, default=100.0, help="tool acceleration limit, mm/s^2")
    cart.add_argument("--l-step", type=float, default=None, help="step length of the path, mm")
    cart.set_defaults(run=_cartesian)
    pl = sub.add_parser("plan", help="plan a path end to end on the paper's arm and print its report")
    pl.add_argument("path", nargs="?", help="CSV of x,y,z in mm (default: the reference path)")
    pl.add_argument("--v-max", type=float, default=200.0, help="tool speed limit, mm/s")
    pl.add_argument("--a-max", type=float, default=100.0, help="tool acceleration limit, mm/s^2")
    pl.add_argument("--j-max", type=float, default=None, help="tool jerk limit, mm/s^3")
    pl.add_argument("--l-step", type=float, default=None, help="linear points every l_step mm")
    pl.add_argument("--tool-length", type=float, default=60.0, help="pen length, mm")
    pl.add_argument("--rate", type=float, default=1000.0, help="sampling rate of the report's figures, Hz")
    pl.set_defaults(run=_plan)
    args = parser.parse_args(argv)
    try:
        return int(args.run(args))
    except (PlanningError, OSError, ValueError) as exc:
        print(f"cobotraj: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
