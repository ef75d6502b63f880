"""The paper's figures for a planned trajectory (matplotlib, the ``plot`` extra).

Each ``figure_*`` function takes a :class:`cobotraj.Trajectory` and returns a
``matplotlib.figure.Figure`` drawn off screen (Agg canvas, no GUI, no global pyplot state):

- :func:`figure_path` (Fig. 6): the path, its start point and the spots where each limit binds;
- :func:`figure_speed` (Fig. 7): tool speed along the path, look-ahead and final trajectory;
- :func:`figure_joints` (Fig. 8): each joint's angle, velocity and acceleration, limits dashed;
- :func:`figure_tool` (Fig. 10): tool speed and acceleration over time with ``v_m``, ``a_m``;
- :func:`figure_time_above` (Fig. 11): the share of time above each fraction of ``a_m``.

Units: mm, rad, s. Install with ``pip install 'cobotraj[plot]'``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

try:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
except ImportError as exc:  # pragma: no cover - depends on the environment
    raise ImportError("cobotraj.plots needs matplotlib: pip install 'cobotraj[plot]'") from exc

from .trajectory import Trajectory

__all__ = ["figure_path", "figure_speed", "figure_joints", "figure_tool", "figure_time_above", "close"]

_LIMIT_STYLE = {"color": "0.35", "linestyle": "--", "linewidth": 0.9}


def _figure(figsize: tuple[float, float], **kw: Any) -> Figure:
    fig = Figure(figsize=figsize, layout="constrained", **kw)
    FigureCanvasAgg(fig)
    return fig


def close(fig: Figure) -> None:
    """Release a figure's memory (figures from this module are not held by pyplot)."""
    fig.clear()


def _samples(traj: Trajectory, rate_hz: float) -> np.ndarray:
    n = max(2, int(np.ceil(traj.duration * rate_hz)) + 1)
    return np.linspace(0.0, traj.duration, n)


def _tool_limits(traj: Trajectory) -> tuple[float, float]:
    v_m, a_m, _, _ = traj._core.tool_limits
    return float(v_m), float(a_m)


def figure_path(traj: Trajectory, rate_hz: float = 1000.0) -> Figure:
    """Fig. 6: the planned path (x-y, mm) and the tool's trajectory, the start point, and where
    each limit binds hardest (from ``report()["binding"]``, labelled with its ratio)."""
    pts = traj.planned_points
    t = _samples(traj, rate_hz)
    tool = traj.tool_position(t)
    rep = traj.report(rate_hz)
    fig = _figure((6.4, 5.2))
    ax = fig.add_subplot()
    ax.plot(pts[:, 0], pts[:, 1], color="0.75", linewidth=3.0, label="input polyline")
    ax.plot(tool[:, 0], tool[:, 1], color="C0", linewidth=1.0, label="tool (planned)")
    ax.plot(pts[0, 0], pts[0, 1], "o", color="k", markersize=7, label="start S")
    if len(pts) > 1:
        d = pts[min(len(pts) - 1, max(1, len(pts) // 50))] - pts[0]
        ax.annotate("", xy=pts[0, :2] + d[:2], xytext=pts[0, :2], arrowprops={"arrowstyle": "->", "color": "k"})
    markers = "sD^vP*Xh"
    for k, (lim, where) in enumerate(sorted(rep["binding"].items())):
        p = traj.tool_position(float(where["time"]))
        ratio = rep["limit_ratios"][lim]
        ax.plot(p[0], p[1], markers[k % len(markers)], color=f"C{(k + 1) % 10}", markersize=8, markerfacecolor="none",
                markeredgewidth=1.6, label=f"{lim} {ratio:.3f}")  # fmt: skip
    z = pts[:, 2]
    title = "Fig. 6: path, start, where each limit binds"
    if np.ptp(z) > 1e-6:
        title += f" (x-y view; z in [{z.min():.1f}, {z.max():.1f}] mm)"
    ax.set_title(title, fontsize=10)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7, loc="best")
    ax.grid(alpha=0.3)
    return fig


def figure_speed(traj: Trajectory, rate_hz: float = 1000.0) -> Figure:
    """Fig. 7: tool speed (mm/s) along the path (mm): the look-ahead's speeds at the planned
    points (stage 1, before the global time scale) and the final trajectory's ``|J qd|``."""
    pts = traj.planned_points
    s_pts = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    t = _samples(traj, rate_hz)
    tool = traj.tool_position(t)
    s_traj = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(tool, axis=0), axis=1))])
    speed = np.linalg.norm(traj.tool_velocity(t), axis=1)
    v_m, _ = _tool_limits(traj)
    fig = _figure((8.0, 3.8))
    ax = fig.add_subplot()
    ax.plot(s_pts, traj.lookahead_speeds, ".-", color="C1", markersize=2.5, linewidth=0.8, label="look-ahead (planned points)")
    ax.plot(s_traj, speed, color="C0", linewidth=1.0, label="final trajectory")
    ax.axhline(v_m, label=f"v_m = {v_m:g} mm/s", **_LIMIT_STYLE)
    ax.set_title("Fig. 7: Cartesian speed along the path", fontsize=10)
    ax.set_xlabel("distance along the path (mm)")
    ax.set_ylabel("tool speed (mm/s)")
    ax.set_ylim(0.0, 1.08 * max(v_m, float(speed.max()), float(np.max(traj.lookahead_speeds))))
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)
    return fig


def figure_joints(traj: Trajectory, rate_hz: float = 1000.0) -> Figure:
    """Fig. 8: every joint's angle (rad), velocity (rad/s) and acceleration (rad/s²) over time,
    one column per joint, with its range and limits as dashed lines."""
    t = _samples(traj, rate_hz)
    q, qd, qdd = traj.q(t), traj.qd(t), traj.qdd(t)
    robot = traj.robot
    p = traj.dof
    fig = _figure((2.6 * p + 1.0, 6.6))
    axes = fig.subplots(3, p, sharex=True, squeeze=False)
    rows = (
        (q, "angle (rad)", robot.joint_ranges[:, 0], robot.joint_ranges[:, 1]),
        (qd, "velocity (rad/s)", -robot.v_max, robot.v_max),
        (qdd, "acceleration (rad/s²)", -robot.a_max, robot.a_max),
    )
    for r, (data, label, lo, hi) in enumerate(rows):
        for j in range(p):
            ax = axes[r, j]
            ax.plot(t, data[:, j], color=f"C{j}", linewidth=0.9)
            for lim in (lo[j], hi[j]):
                if np.isfinite(lim):
                    ax.axhline(lim, **_LIMIT_STYLE)
            ax.grid(alpha=0.3)
            ax.tick_params(labelsize=7)
            if r == 0:
                ax.set_title(f"joint {j + 1}", fontsize=9)
            if j == 0:
                ax.set_ylabel(label, fontsize=8)
            if r == 2:
                ax.set_xlabel("t (s)", fontsize=8)
    fig.suptitle("Fig. 8: joint angles, velocities, accelerations (limits dashed)", fontsize=10)
    return fig


def figure_tool(traj: Trajectory, rate_hz: float = 1000.0) -> Figure:
    """Fig. 10: tool speed |J qd| (mm/s) and acceleration norm |J qdd + Jdot qd| (mm/s²) over
    time, with ``v_m`` and ``a_m`` dashed."""
    t = _samples(traj, rate_hz)
    speed = np.linalg.norm(traj.tool_velocity(t), axis=1)
    acc = np.linalg.norm(traj.tool_acceleration(t), axis=1)
    v_m, a_m = _tool_limits(traj)
    fig = _figure((8.0, 5.0))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    ax1.plot(t, speed, color="C0", linewidth=0.9)
    ax1.axhline(v_m, label=f"v_m = {v_m:g} mm/s", **_LIMIT_STYLE)
    ax1.set_ylabel("tool speed (mm/s)")
    ax1.legend(fontsize=8, loc="lower right")
    ax2.plot(t, acc, color="C3", linewidth=0.7)
    ax2.axhline(a_m, label=f"a_m = {a_m:g} mm/s²", **_LIMIT_STYLE)
    ax2.set_ylabel("tool acceleration (mm/s²)")
    ax2.set_xlabel("t (s)")
    ax2.legend(fontsize=8, loc="lower right")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    fig.suptitle(f"Fig. 10: tool speed and acceleration ({traj.duration:.2f} s)", fontsize=10)
    return fig


def time_above(traj: Trajectory, fractions: Any, rate_hz: float = 1000.0) -> np.ndarray:
    """Time (s) during which the tool acceleration norm is at or above ``f * a_m``, for each
    fraction ``f`` (sampled at ``rate_hz``, as ``report()`` does)."""
    t = _samples(traj, rate_hz)
    acc = np.linalg.norm(traj.tool_acceleration(t), axis=1)
    _, a_m = _tool_limits(traj)
    f = np.asarray(fractions, dtype=np.float64)
    dt = traj.duration / (len(t) - 1)
    return np.array([(acc >= x * a_m).sum() * dt for x in f.ravel()]).reshape(f.shape)


def figure_time_above(traj: Trajectory, rate_hz: float = 1000.0) -> Figure:
    """Fig. 11: the share of the motion's time (and the time, s) at or above each fraction of
    ``a_m``, with the paper's figures at 0.5 and 0.8 (> 20 s and > 15 s of 26.8 s) marked."""
    f = np.linspace(0.0, 1.0, 101)
    secs = time_above(traj, f, rate_hz)
    share = secs / traj.duration
    fig = _figure((6.4, 4.0))
    ax = fig.add_subplot()
    ax.plot(f, 100.0 * share, color="C0", label=f"cobotraj ({traj.duration:.2f} s)")
    paper = np.array([[0.5, 20.0 / 26.8], [0.8, 15.0 / 26.8]])
    ax.plot(paper[:, 0], 100.0 * paper[:, 1], "v", color="C1", markersize=8, label="paper: > 20 s, > 15 s of 26.8 s")
    for x in (0.5, 0.8):
        y = float(np.interp(x, f, share))
        ax.plot([x], [100.0 * y], "o", color="C0")
        ax.annotate(f"{100 * y:.0f}% ({float(np.interp(x, f, secs)):.1f} s)", (x, 100.0 * y), textcoords="offset points",
                    xytext=(6, -14), fontsize=8)  # fmt: skip
    ax.set_title("Fig. 11: share of time above each fraction of a_m", fontsize=10)
    ax.set_xlabel("fraction of a_m")
    ax.set_ylabel("share of the motion's time (%)")
    ax.set_xlim(0.0, 1.0)
    ax.set_ylim(0.0, 102.0)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return fig
