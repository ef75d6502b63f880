"""The ``cobotraj`` command line.

``cobotraj cartesian [PATH.csv]`` plans stages 1-2 (look-ahead and ACC/DEC profiles) of a path
(default: the reference path) and prints its figures. Units: mm, mm/s, mm/s², s.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from .cartesian import cartesian_plan, reference_path
from .errors import PlanningError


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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="cobotraj", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    cart = sub.add_parser("cartesian", help="plan the Cartesian stage of a path and print its figures")
    cart.add_argument("path", nargs="?", help="CSV of x,y,z in mm (default: the reference path)")
    cart.add_argument("--v-max", type=float, default=200.0, help="tool speed limit, mm/s")
    cart.add_argument("--a-max", type=float, default=100.0, help="tool acceleration limit, mm/s^2")
    cart.add_argument("--l-step", type=float, default=None, help="step length of the path, mm")
    cart.set_defaults(run=_cartesian)
    args = parser.parse_args(argv)
    try:
        return int(args.run(args))
    except (PlanningError, OSError, ValueError) as exc:
        print(f"cobotraj: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
