"""Batch planning: many independent paths through the whole pipeline, in parallel in Rust.

The paths are planned by ``cobotraj_core::batch::plan_batch`` on a rayon thread pool built for
the call (no global state), with the GIL released for the whole batch; results keep the order
of the input. Units: mm, rad, s.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any, Literal

import numpy as np

from . import _core
from ._convert import as_count, as_path, plan_arguments
from .errors import PlanningError, invalid
from .robot import Robot
from .trajectory import Trajectory

__all__ = ["plan_batch"]


def read_paths(paths: Iterable[Any]) -> tuple[list[Any], list[np.ndarray], list[int], list[np.ndarray | None]]:
    """The paths as (N, 3) arrays: ``(slots, good, where, quats)`` with one slot per path
    (``None``, or the :class:`PlanningError` of a path that is not an (N, 3), (N, 7) or
    (N, 4, 4) array of numbers, with ``path_index`` set), the good paths' positions, the slot of
    each good path, and each good path's quaternions (``None`` for positions only)."""
    if isinstance(paths, (str, bytes)) or not isinstance(paths, Iterable):
        raise invalid(f"paths must be an iterable of (N, 3) arrays, got {type(paths).__name__}")
    slots: list[Any] = []
    good: list[np.ndarray] = []
    where: list[int] = []
    quats: list[np.ndarray | None] = []
    for k, p in enumerate(paths):
        try:
            pts, q, rots = as_path(p, f"paths[{k}]")
            if rots is not None:
                q = _core.quaternions_from_matrices(rots)
            good.append(pts)
            quats.append(q)
            where.append(k)
            slots.append(None)
        except PlanningError as exc:
            exc.path_index = k  # type: ignore[attr-defined]
            slots.append(exc)
    return slots, good, where, quats


def raise_first(slots: list[Any]) -> None:
    """Raise the error of the first failed path (lowest index), if any."""
    for r in slots:
        if isinstance(r, BaseException):
            raise r


def plan_batch(
    paths: Iterable[Any],
    robot: Robot,
    v_max: float,
    a_max: float,
    j_max: float | None = None,
    joint_j_max: Any = None,
    l_step: float | None = None,
    tolerance: float = _core.DEFAULT_TOLERANCE_MM,
    profile: str = "paper",
    max_repair_rounds: int = _core.MAX_REPAIR_ROUNDS,
    allow_singular: bool = False,
    threads: int | None = None,
    errors: Literal["raise", "return"] = "raise",
    q_start: Any = None,
    w_max: float | None = None,
    alpha_max: float | None = None,
    orientation_tolerance: float = _core.DEFAULT_ORIENTATION_TOLERANCE_RAD,
) -> list[Any]:
    """Plan every path of ``paths`` on ``robot`` with the same limits, in parallel.

    Parameters
    ----------
    paths : iterable of array_like, each shape (N_k, 3), (N_k, 7) or (N_k, 4, 4)
        The tool paths, mm (a (B, N, 3) array is B paths), or pose paths as
        :func:`cobotraj.plan` takes them.
    robot : Robot
        The arm, the same for every path.
    v_max, a_max : float
        Tool speed (mm/s) and acceleration-norm (mm/s²) limits.
    j_max : float, optional
        Tool jerk-norm limit, mm/s³.
    joint_j_max : float or array_like (p,), optional
        Joint jerk limits, rad/s³.
    l_step : float, optional
        Linear points every ``l_step`` mm.
    tolerance : float
        Path tolerance, mm (default 0.1): the tool stays within it of the polyline through
        ``points``, certified (``report()["limit_ratios"]["path_deviation"]``).
    profile : {"paper", "jerk_limited"}
        The shape of every speed change: ``"paper"`` (default) the paper's cubic ramps
        (Tab. 1-2, average 2/3 ``a_max``); ``"jerk_limited"`` the seven-phase S-curve under
        ``j_max`` (which it requires): trapezoidal acceleration up to the limits
        (docs/pages/timing.md).
    max_repair_rounds : int
        Refits of the local repair before the global time scale (default ``MAX_REPAIR_ROUNDS``, 2).
    allow_singular : bool
        Plan through points near a singularity instead of failing them.
    threads : int, optional
        Worker threads, 1 to 1024 (default: one per available core; 1 plans serially).
    errors : {"raise", "return"}
        ``"raise"``: raise the error of the first path that failed (lowest index), after the
        whole batch ran. ``"return"``: a failed path's slot holds its exception object (a
        :class:`PlanningError`); the others hold their :class:`Trajectory`.
    q_start : array_like, shape (p,), optional
        The robot's joints at the start of every path (rad), as :func:`cobotraj.plan` takes them.
    w_max, alpha_max, orientation_tolerance : float, optional
        Tool angular speed (rad/s) and acceleration (rad/s²) limits and the orientation
        tolerance (rad), as :func:`cobotraj.plan` takes them.

    Returns
    -------
    list of Trajectory or PlanningError
        In the order of ``paths``: a :class:`Trajectory` per path, or with ``errors="return"``
        the failed path's exception. Every error carries ``path_index`` (which path) besides
        ``index`` (which point).
    """
    if errors not in ("raise", "return"):
        raise invalid(f'errors must be "raise" or "return", got {errors!r}')
    core, _, options = plan_arguments(
        robot, v_max, a_max, j_max, joint_j_max, l_step, tolerance, profile, max_repair_rounds, allow_singular,
        q_start=q_start, w_max=w_max, alpha_max=alpha_max, orientation_tolerance=orientation_tolerance,
    )
    n_threads = None if threads is None else as_count(threads, "threads", 1)
    out, good, where, quats = read_paths(paths)
    poses = quats if any(q is not None for q in quats) else None
    for k, r in zip(where, _core.plan_batch(good, core, options, n_threads, poses)):
        if isinstance(r, BaseException):
            r.path_index = k  # type: ignore[attr-defined]
            out[k] = r
        else:
            out[k] = Trajectory._wrap(r, robot)
    if errors == "raise":
        raise_first(out)
    return out
