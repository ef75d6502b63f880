"""The ``cobotraj`` command line.

``cobotraj plan [PATH.csv]`` plans a path (default: the reference path) end to end and prints its
report (beside the paper's figures where they apply: the reference path on the paper's arm at the
paper's limits); with ``--out DIR`` it writes the sampled trajectory
(``trajectory.csv``), ``report.json``, the ROS 2 JointTrajectory (``joint_trajectory.yaml``
and the MCAP bag ``joint_trajectory_bag/``, with the ``ros`` extra) and the plots. ``cobotraj batch DIR_OR_GLOB --out DIR``
plans many CSV files in parallel. ``cobotraj cartesian [PATH.csv]`` plans only stages 1-2
(look-ahead and ACC/DEC profiles). Units: mm, rad, s.

Bad input (a missing file, a malformed row, NaN, too few points, an unreachable point, a bad
robot file) is one line on stderr naming the file and line, and exit code 2.
"""

from __future__ import annotations

import argparse
import glob
import json
import math
import os
import shutil
import sys
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from .cartesian import cartesian_plan, reference_path
from .errors import PlanningError
from .robot import Robot, _read_toml
from .trajectory import Trajectory, plan

# The paper's own figures on its path (§4): execution time, mean tool acceleration, time above
# 0.5 and 0.8 a_m (Fig. 11: "more than 20 s" and "more than 15 s"), and its claim that the
# motion runs at high efficiency for about 75% of the time.
PAPER = {"duration_s": 26.8, "mean_tool_acceleration_mm_s2": 66.8, "time_above_0.5_a_max_s": 20.0, "time_above_0.8_a_max_s": 15.0}
PAPER_SHARE = 0.75


def paper_applies(args: argparse.Namespace) -> bool:
    """The paper's figures are for its own path on its arm at its limits (Tabs. 3-5): they are
    shown beside ours only for the reference path on the paper's arm with the 60 mm pen at
    v_max 200 mm/s and a_max 100 mm/s², without a jerk limit, the paper's profile and the
    default tolerance."""
    return (
        getattr(args, "path", "") is None
        and args.robot == "paper"
        and args.tool_length in (None, 60.0)
        and (args.v_max, args.a_max, args.j_max) == (200.0, 100.0, None)
        and getattr(args, "tolerance", _core.DEFAULT_TOLERANCE_MM) == _core.DEFAULT_TOLERANCE_MM
        and getattr(args, "profile", "paper") == "paper"
    )

PLOT_HINT = "pip install 'cobotraj[plot]' (or: pip install matplotlib)"

_HEADERS = (("x", "y", "z"), ("x_mm", "y_mm", "z_mm"))
# A pose path's quaternion columns, scalar last (after a position header).
_QUAT = ("qx", "qy", "qz", "qw")


class CliError(Exception):
    """A user error: printed as one line, exit code 2."""


# --- input ----------------------------------------------------------------------------------
def _split(line: str) -> list[str]:
    return [tok.strip() for tok in line.split(",")] if "," in line else line.split()


def read_points(path: str) -> tuple[np.ndarray, list[int]]:
    """Read an (N, 3) path (mm), or an (N, 7) pose path, from a CSV file: an optional header
    naming ``x, y, z`` (or ``x_mm, y_mm, z_mm``) and, for poses, ``qx, qy, qz, qw`` (other
    columns are ignored), then one point a row, comma or whitespace separated (without a
    header: 3 numbers a row, or 7 for poses, x, y, z, qx, qy, qz, qw). Blank lines and lines
    starting with ``#`` are skipped. Returns the points and the 1-based line number of each.
    Raises :class:`CliError` with the line number on bad input."""
    try:
        with open(path, encoding="utf-8-sig") as fh:
            lines = fh.read().splitlines()
    except FileNotFoundError:
        raise CliError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise CliError(f"{path}: is a directory, not a CSV file") from None
    except UnicodeDecodeError:
        raise CliError(f"{path}: not a text file (expected CSV of x, y, z in mm)") from None
    except OSError as exc:
        raise CliError(f"{path}: cannot read: {exc.strerror or exc}") from None
    cols: tuple[int, ...] | None = None
    width = 0  # values a headerless row has: 3, or 7 for poses (the first row's)
    rows: list[list[float]] = []
    line_of: list[int] = []
    for no, raw in enumerate(lines, start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        toks = _split(line)
        if cols is None and not rows:
            try:
                [float(t) for t in toks]
            except ValueError:
                names = [t.strip().strip('"').strip("'").lower() for t in toks]
                for hdr in _HEADERS:
                    if all(h in names for h in hdr):
                        cols = tuple(names.index(h) for h in hdr)
                        if all(h in names for h in _QUAT):
                            cols += tuple(names.index(h) for h in _QUAT)
                        break
                else:
                    raise CliError(
                        f"{path}:{no}: neither a header naming x, y, z (or x_mm, y_mm, z_mm) nor a row of 3 numbers: {line[:60]!r}"
                    ) from None
                continue
        if cols is None and not width:
            width = 7 if len(toks) == 7 else 3
        want = width if cols is None else max(cols) + 1
        if len(toks) != want and not (cols is not None and len(toks) >= want):
            raise CliError(f"{path}:{no}: malformed row {line[:60]!r}: expected {want} values, got {len(toks)}")
        picked = toks if cols is None else [toks[c] for c in cols]
        try:
            vals = [float(t) for t in picked]
        except ValueError:
            raise CliError(f"{path}:{no}: malformed row {line[:60]!r}: x, y, z{', qx, qy, qz, qw' if len(picked) == 7 else ''} must be numbers (mm)") from None
        for name, v in zip(("x", "y", "z") + _QUAT, vals):
            if not math.isfinite(v):
                raise CliError(f"{path}:{no}: {name} = {v} is not a finite number{' (mm)' if name in 'xyz' else ''}")
        rows.append(vals)
        line_of.append(no)
    if len(rows) < 2:
        raise CliError(f"{path}: {len(rows)} point{'s' if len(rows) != 1 else ''}; a path needs at least 2")
    return np.asarray(rows, dtype=np.float64), line_of


def load_robot(spec: str, tool_length: float | None, args: argparse.Namespace | None = None) -> tuple[Robot, str]:
    """The robot of ``--robot``: ``paper`` (the paper's arm with a pen of ``tool_length`` mm), a
    URDF (``.urdf``: its acceleration limits from ``--joint-limits``, a ``joint_limits.yaml``
    beside it, or ``--joint-a-max``) or a TOML robot file (format in ``docs/pages/cli.md``).
    Returns it and a description."""
    if spec == "paper":
        tl = 60.0 if tool_length is None else tool_length
        return Robot.paper_arm(tool_length=tl), f"paper arm (pen {tl:g} mm)"
    if tool_length is not None:
        raise CliError("--tool-length applies to the paper arm only; give the tool transform in the robot file")
    if not Path(spec).is_file():
        raise CliError(f"{spec}: no such file (--robot takes 'paper', a .urdf or a .toml file)")
    try:
        if spec.lower().endswith(".urdf"):
            limits = getattr(args, "joint_limits", None)
            beside = Path(spec).with_name("joint_limits.yaml")
            if limits is None and beside.is_file():
                limits = str(beside)
            a_max = getattr(args, "joint_a_max", None)
            if limits is None and a_max is None:
                raise CliError(f"{spec}: a URDF carries no acceleration limits: give --joint-limits joint_limits.yaml "
                               "(MoveIt's format), put one beside the URDF, or give --joint-a-max RAD_S2")
            robot = Robot.from_urdf(spec, base_link=getattr(args, "base_link", None), tip_link=getattr(args, "tip_link", None),
                                    a_max=a_max, joint_limits=limits)
            chain = robot._spec[1]
            return robot, f"{Path(spec).name} ({robot.dof} joints, URDF {chain['base_link']} to {chain['tip_link']})"
        robot = Robot.from_toml(spec)
        name = _read_toml(spec).get("name", Path(spec).name)
    except PlanningError as exc:
        raise CliError(str(exc) if str(exc).startswith(spec) else f"{spec}: {exc}") from None
    kind = f"{robot.convention} D-H" if robot.convention else f"URDF {robot._spec[1]['base_link']} to {robot._spec[1]['tip_link']}"
    return robot, f"{name} ({robot.dof} joints, {kind})"


# --- output ---------------------------------------------------------------------------------
def trajectory_columns(dof: int) -> list[str]:
    """The columns of ``trajectory.csv``."""
    cols = ["t_s"]
    for stem, unit in (("q", "rad"), ("qd", "rad_s"), ("qdd", "rad_s2"), ("qddd", "rad_s3")):
        cols += [f"{stem}{j + 1}_{unit}" for j in range(dof)]
    return cols + ["x_mm", "y_mm", "z_mm", "tool_speed_mm_s", "tool_acceleration_mm_s2"]


def write_trajectory_csv(traj: Trajectory, path: Path, rate_hz: float) -> int:
    """Sample ``traj`` at ``rate_hz`` and write it as CSV; returns the number of rows."""
    s = traj.sample(rate_hz)
    pos = traj.tool_position(s.t)
    speed = np.linalg.norm(traj.tool_velocity(s.t), axis=1)
    acc = np.linalg.norm(traj.tool_acceleration(s.t), axis=1)
    data = np.column_stack([s.t, s.q, s.qd, s.qdd, s.qddd, pos, speed, acc])
    np.savetxt(path, data, delimiter=",", header=",".join(trajectory_columns(traj.dof)), comments="", fmt="%.12g")
    return len(s.t)


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating, float)):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, np.integer):
        return int(x)
    return x


def report_document(traj: Trajectory, rep: dict[str, Any], name: str, n_points: int, robot_desc: str, args: argparse.Namespace) -> dict[str, Any]:
    """What ``--json`` prints and ``report.json`` holds (``paper``: only where it applies)."""
    doc = {
        "input": {"path": name, "points": n_points, "robot": robot_desc},
        "limits": {"v_max_mm_s": args.v_max, "a_max_mm_s2": args.a_max, "j_max_mm_s3": args.j_max, "l_step_mm": args.l_step, "tolerance_mm": args.tolerance, "profile": args.profile},
        "report": rep,
        "verify_ok": bool(traj.verify()["ok"]),
    }
    if paper_applies(args):
        doc["paper"] = {**PAPER, "share_above_0.5_a_max": PAPER_SHARE}
    return _jsonable(doc)


FIGURES = (
    ("fig6_path.png", "figure_path"),
    ("fig7_speed.png", "figure_speed"),
    ("fig8_joints.png", "figure_joints"),
    ("fig10_tool.png", "figure_tool"),
    ("fig11_time_above.png", "figure_time_above"),
)


def write_plots(traj: Trajectory, out: Path, dpi: int = 80) -> list[Path] | None:
    """The five figures as PNGs in ``out``; ``None`` (and a note on stderr) without matplotlib."""
    try:
        from . import plots
    except ImportError:
        print(f"cobotraj: plots skipped: matplotlib is not installed ({PLOT_HINT})", file=sys.stderr)
        return None
    written = []
    for fname, func in FIGURES:
        fig = getattr(plots, func)(traj)
        fig.savefig(out / fname, dpi=dpi)
        plots.close(fig)
        written.append(out / fname)
    return written


def write_controller(traj: Trajectory, out: Path, rate_hz: float) -> list[Path]:
    """The ROS 2 JointTrajectory as ``joint_trajectory.yaml`` and as the rosbag2 bag
    ``joint_trajectory_bag/`` (MCAP); each skipped, with a note on stderr, without the ``ros``
    extra."""
    from . import ros

    msg = traj.to_joint_trajectory(rate_hz)
    written = []
    try:
        written.append(ros.write_yaml(msg, out / "joint_trajectory.yaml"))
        bag = out / "joint_trajectory_bag"
        if bag.exists():
            shutil.rmtree(bag)
        written.append(ros.write_bag(msg, bag))
    except ModuleNotFoundError as exc:
        print(f"cobotraj: {exc}; skipped", file=sys.stderr)
    return written


def write_outputs(traj: Trajectory, doc: dict[str, Any], out: Path, rate_hz: float, with_plots: bool = True, controller_hz: float | None = None) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    write_trajectory_csv(traj, out / "trajectory.csv", rate_hz)
    (out / "report.json").write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    files = [out / "trajectory.csv", out / "report.json"]
    if controller_hz is not None:
        files += write_controller(traj, out, controller_hz)
    if with_plots:
        files += write_plots(traj, out) or []
    return files


def _located(exc: PlanningError, name: str, line_of: list[int] | None) -> CliError:
    """A planning error as one line, with the CSV line of the offending point."""
    msg = " ".join(str(exc).split())
    idx = getattr(exc, "index", None)
    if line_of is not None and isinstance(idx, int) and 0 <= idx < len(line_of):
        return CliError(f"{name}:{line_of[idx]}: {msg}")
    return CliError(f"{name}: {msg}")


# --- commands -------------------------------------------------------------------------------
def _cartesian(args: argparse.Namespace) -> int:
    points = reference_path() if args.path is None else read_points(args.path)[0]
    plan_ = cartesian_plan(points, v_max=args.v_max, a_max=args.a_max, l_step=args.l_step)
    t = np.linspace(0.0, plan_.duration, max(2, int(plan_.duration * 10_000) + 1))
    speed = plan_.speed(t)
    accel = np.abs(plan_.acceleration(t))
    name = "reference path" if args.path is None else args.path
    print(f"cobotraj cartesian stage (look-ahead + ACC/DEC), {name}: {len(points)} points")
    print(f"  v_max = {args.v_max:g} mm/s, a_max = {args.a_max:g} mm/s^2")
    print(f"  duration            {plan_.duration:10.3f} s")
    print(f"  peak speed          {speed.max():10.3f} mm/s")
    print(f"  peak tangential acc {accel.max():10.3f} mm/s^2")
    print(f"  mean tangential acc {accel.mean():10.3f} mm/s^2")
    return 0


def print_table(rep: dict[str, Any], name: str, n_points: int, robot_desc: str, args: argparse.Namespace) -> None:
    print(f"cobotraj plan: {name}, {n_points} points, {robot_desc}")
    print(f"  limits: v_max = {args.v_max:g} mm/s, a_max = {args.a_max:g} mm/s^2, joints of {'Tab. 5' if args.robot == 'paper' else 'the robot file'}")
    paper = paper_applies(args)
    print(f"  {'figure':<34}{'cobotraj':>12}" + (f"{'paper':>12}" if paper else ""))
    rows = [
        ("execution time (s)", "duration_s", "{:.3f}"),
        ("mean tool acceleration (mm/s^2)", "mean_tool_acceleration_mm_s2", "{:.1f}"),
        ("time above 0.5 a_max (s)", "time_above_0.5_a_max_s", "{:.2f}"),
        ("time above 0.8 a_max (s)", "time_above_0.8_a_max_s", "{:.2f}"),
    ]
    for label, key, fmt in rows:
        prefix = "> " if key.startswith("time_above") else ""
        theirs = f"{prefix + format(PAPER[key], 'g'):>12}" if paper else ""
        print(f"  {label:<34}{fmt.format(rep[key]):>12}{theirs}")
    theirs = f"{f'~{PAPER_SHARE:.0%}':>12}" if paper else ""
    print(f"  {'share of time above 0.5 a_max':<34}{rep['share_above_0.5_a_max']:>12.0%}{theirs}")
    print("  largest ratio of every limit (certified; <= 1 holds; exact: roots, enclosed: a bound over each span):")
    for lim, ratio in rep["limit_ratios"].items():
        where = rep["binding"][lim]
        joint = "" if where["joint"] is None else f", joint q{where['joint'] + 1}"
        print(f"    {lim:<20}{ratio:9.4f}   {where['method']:<8}  at t = {where['time']:.3f} s (span {where['span']}{joint})")
    print(f"  deviation from the polyline: {rep['max_deviation_mm']:.4f} mm sampled, certified <= {rep['limit_ratios']['path_deviation'] * args.tolerance:.4f} mm (tolerance {args.tolerance:g} mm)")
    print(f"  repair rounds: {rep['repair_rounds']}, global time scale: {rep['time_scale']:.6f}")


def _q_start(text: str | None) -> list[float] | None:
    """``--q-start``: comma- or space-separated joint angles, rad."""
    if text is None:
        return None
    try:
        return [float(v) for v in text.replace(",", " ").split()]
    except ValueError:
        raise CliError(f"--q-start must be the robot's joint angles in rad, separated by commas, got {text!r}") from None


def _limits(args: argparse.Namespace) -> dict[str, Any]:
    return {"v_max": args.v_max, "a_max": args.a_max, "j_max": args.j_max, "l_step": args.l_step, "tolerance": args.tolerance,
            "profile": args.profile, "q_start": _q_start(args.q_start), "w_max": args.w_max, "alpha_max": args.alpha_max,
            "orientation_tolerance": args.orientation_tolerance}


def _plan(args: argparse.Namespace) -> int:
    if not (math.isfinite(args.rate) and args.rate > 0):
        raise CliError(f"--rate must be a finite number > 0 (Hz), got {args.rate:g}")
    robot, robot_desc = load_robot(args.robot, args.tool_length, args)
    if args.path is None:
        points, line_of, name = reference_path(), None, "reference path"
    else:
        (points, line_of), name = read_points(args.path), args.path
    try:
        traj = plan(points, robot, **_limits(args))
    except PlanningError as exc:
        raise _located(exc, name, line_of) from None
    rep = traj.report(rate_hz=args.rate)
    doc = report_document(traj, rep, name, len(points), robot_desc, args)
    if args.json:
        print(json.dumps(doc, indent=2))
    else:
        print_table(rep, name, len(points), robot_desc, args)
    if args.out is not None:
        out = Path(args.out)
        files = write_outputs(traj, doc, out, args.rate, controller_hz=args.controller_rate)
        where = sys.stderr if args.json else sys.stdout
        print(f"  wrote {', '.join(f.name for f in files)} to {out}", file=where)
    return 0


def expand_inputs(spec: str) -> list[Path]:
    """The CSV files of ``batch``: every ``*.csv`` in a directory, or the files a glob matches."""
    p = Path(spec)
    if p.is_dir():
        files = sorted(f for f in p.iterdir() if f.suffix.lower() == ".csv" and f.is_file())
    else:
        files = sorted(Path(f) for f in glob.glob(spec, recursive=True) if os.path.isfile(f))
    if not files:
        raise CliError(f"{spec}: no CSV files found (give a directory of *.csv or a glob such as 'paths/*.csv')")
    return files


def _progress(total: int) -> Any:
    """A tqdm bar on stderr if tqdm is installed and stderr a terminal, else plain counts."""
    try:
        from tqdm import tqdm

        if sys.stderr.isatty():
            return tqdm(total=total, unit="path", file=sys.stderr)
    except ImportError:
        pass

    class Counts:
        plain = True

        def __init__(self) -> None:
            self.n = 0

        def update(self, k: int = 1) -> None:
            self.n += k

        def write(self, msg: str) -> None:
            print(f"  [{self.n}/{total}] {msg}", file=sys.stderr)

        def close(self) -> None:
            pass

    return Counts()


SUMMARY_COLUMNS = [
    "file", "status", "points", "duration_s", "mean_tool_acceleration_mm_s2", "share_above_0.5_a_max",
    "worst_limit", "worst_ratio", "max_deviation_mm", "out_dir", "error",
]  # fmt: skip


def _batch(args: argparse.Namespace) -> int:
    from .batch import plan_batch

    if not (math.isfinite(args.rate) and args.rate > 0):
        raise CliError(f"--rate must be a finite number > 0 (Hz), got {args.rate:g}")
    robot, robot_desc = load_robot(args.robot, args.tool_length, args)
    files = expand_inputs(args.inputs)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    # One folder per input, named for the file (made unique if two inputs share a name).
    used: set[str] = set()
    dirs = []
    for f in files:
        stem, k = f.stem, 1
        while stem in used:
            k += 1
            stem = f"{f.stem}_{k}"
        used.add(stem)
        dirs.append(out / stem)
    rows: list[dict[str, Any]] = [{"file": str(f)} for f in files]
    bar = _progress(len(files))
    failed = 0

    def fail(i: int, msg: str) -> None:
        nonlocal failed
        failed += 1
        rows[i].update(status="error", error=msg)
        bar.update(1)
        bar.write(f"error: {msg}")

    readable: list[tuple[int, np.ndarray, list[int]]] = []
    for i, f in enumerate(files):
        try:
            pts, line_of = read_points(str(f))
            readable.append((i, pts, line_of))
        except CliError as exc:
            fail(i, str(exc))
    chunk = max(8, 4 * (args.threads or os.cpu_count() or 1))
    for c0 in range(0, len(readable), chunk):
        part = readable[c0 : c0 + chunk]
        results = plan_batch([p for _, p, _ in part], robot, **_limits(args), threads=args.threads, errors="return")
        for (i, pts, line_of), res in zip(part, results):
            if isinstance(res, BaseException):
                fail(i, str(_located(res, str(files[i]), line_of)))  # type: ignore[arg-type]
                continue
            try:
                rep = res.report(rate_hz=args.rate)
                doc = report_document(res, rep, str(files[i]), len(pts), robot_desc, args)
                write_outputs(res, doc, dirs[i], args.rate, with_plots=args.plots, controller_hz=args.controller_rate if args.ros else None)
            except (PlanningError, OSError) as exc:
                fail(i, f"{files[i]}: {' '.join(str(exc).split())}")
                continue
            worst = max(rep["limit_ratios"].items(), key=lambda kv: kv[1])
            rows[i].update(
                status="ok", out_dir=str(dirs[i]), points=len(pts), duration_s=f"{rep['duration_s']:.6f}",
                mean_tool_acceleration_mm_s2=f"{rep['mean_tool_acceleration_mm_s2']:.4f}",
                **{"share_above_0.5_a_max": f"{rep['share_above_0.5_a_max']:.4f}"},
                worst_limit=worst[0], worst_ratio=f"{worst[1]:.6f}", max_deviation_mm=f"{rep['max_deviation_mm']:.6f}",
            )  # fmt: skip
            bar.update(1)
            if getattr(bar, "plain", False):
                bar.write(f"{files[i]}: ok, {rep['duration_s']:.3f} s")
    bar.close()
    import csv

    with open(out / "summary.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=SUMMARY_COLUMNS, restval="")
        w.writeheader()
        w.writerows(rows)
    print(f"cobotraj batch: {len(files) - failed} of {len(files)} planned, {failed} failed; summary in {out / 'summary.csv'}")
    return 1 if failed else 0


def _add_limits(p: argparse.ArgumentParser) -> None:
    p.add_argument("--v-max", type=float, default=200.0, help="tool speed limit, mm/s (default 200)")
    p.add_argument("--a-max", type=float, default=100.0, help="tool acceleration limit, mm/s^2 (default 100)")
    p.add_argument("--j-max", type=float, default=None, help="tool jerk limit, mm/s^3 (default: none)")
    p.add_argument("--l-step", type=float, default=None, help="linear points every l_step mm (default: none)")
    p.add_argument("--tolerance", type=float, default=_core.DEFAULT_TOLERANCE_MM, help="path tolerance: largest distance of the tool from the polyline, mm (default 0.1)")
    p.add_argument("--w-max", type=float, default=None, metavar="RAD_S", help="tool angular speed limit, rad/s (default: none)")
    p.add_argument("--alpha-max", type=float, default=None, metavar="RAD_S2", help="tool angular acceleration limit, rad/s^2 (default: none)")
    p.add_argument("--orientation-tolerance", type=float, default=_core.DEFAULT_ORIENTATION_TOLERANCE_RAD, metavar="RAD", help="largest angle of the tool from the path's orientation (pose paths, or the held one on a 6- or 7-joint arm), rad (default 1e-3)")
    p.add_argument("--profile", choices=("paper", "jerk_limited"), default="paper", help="speed changes: the paper's cubic ramps (default) or the jerk-limited S-curve (needs --j-max)")
    p.add_argument("--tool-length", type=float, default=None, help="pen length of the paper arm, mm (default 60)")
    p.add_argument("--robot", default="paper", help="'paper' (the paper's arm, default), a URDF (.urdf) or a TOML robot file (a D-H table and limits, or a URDF's)")
    p.add_argument("--joint-limits", default=None, metavar="YAML", help="a URDF's acceleration (and jerk) limits: MoveIt's joint_limits.yaml (default: joint_limits.yaml beside the URDF); needs PyYAML")
    p.add_argument("--joint-a-max", type=float, default=None, metavar="RAD_S2", help="a URDF's joint acceleration limit, every joint (rad/s^2), instead of --joint-limits")
    p.add_argument("--base-link", default=None, help="a URDF's chain starts here (default: the tree's root)")
    p.add_argument("--tip-link", default=None, help="a URDF's chain ends here (default: the deepest leaf)")
    p.add_argument("--q-start", default=None, metavar="Q0,Q1,...", help="the robot's joints at the start, rad (point 0 must be where they put the tool, within the tolerance)")
    p.add_argument("--controller-rate", type=float, default=100.0, metavar="HZ", help="points per second of the JointTrajectory written with --out (default 100)")
    p.add_argument("--rate", type=float, default=1000.0, help="sampling rate of the outputs and the report's figures, Hz (default 1000)")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="cobotraj", description=(__doc__ or "").splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    cart = sub.add_parser("cartesian", help="plan the Cartesian stage of a path and print its figures")
    cart.add_argument("path", nargs="?", help="CSV of x,y,z in mm (default: the reference path)")
    cart.add_argument("--v-max", type=float, default=200.0, help="tool speed limit, mm/s")
    cart.add_argument("--a-max", type=float, default=100.0, help="tool acceleration limit, mm/s^2")
    cart.add_argument("--l-step", type=float, default=None, help="step length of the path, mm")
    cart.set_defaults(run=_cartesian)
    pl = sub.add_parser("plan", help="plan a path end to end and print its report beside the paper's figures")
    pl.add_argument("path", nargs="?", help="CSV of x,y,z in mm (default: the reference path)")
    _add_limits(pl)
    pl.add_argument("--out", default=None, help="write trajectory.csv, report.json, the ROS 2 JointTrajectory (joint_trajectory.yaml, joint_trajectory_bag/ as MCAP: the ros extra) and PNG plots to this directory")
    pl.add_argument("--json", action="store_true", help="print the report as JSON instead of the table")
    pl.set_defaults(run=_plan)
    ba = sub.add_parser("batch", help="plan many CSV files in parallel; one result folder each and summary.csv")
    ba.add_argument("inputs", metavar="DIR_OR_GLOB", help="a directory of *.csv files or a glob (quote it)")
    ba.add_argument("--out", required=True, help="result directory")
    _add_limits(ba)
    ba.add_argument("--threads", type=int, default=None, help="worker threads (default: all cores)")
    ba.add_argument("--plots", action="store_true", help="also write the PNG plots for every input (slower)")
    ba.add_argument("--ros", action="store_true", help="also write the ROS 2 JointTrajectory (YAML and MCAP) for every input (slower; the ros extra)")
    ba.set_defaults(run=_batch)
    args = parser.parse_args(argv)
    try:
        return int(args.run(args))
    except BrokenPipeError:  # e.g. `cobotraj plan --json | head`
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except CliError as exc:
        print(f"cobotraj: error: {exc}", file=sys.stderr)
        return 2
    except (PlanningError, OSError, ValueError) as exc:
        print(f"cobotraj: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
