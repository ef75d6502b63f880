"""Check a planning request without planning it: the same checks :func:`cobotraj.plan` runs
first, and optionally the inverse kinematics of every point. Units: mm, rad, s.

Two forms over the same checks:

- :func:`validate` raises the first problem as its :class:`PlanningError` subclass
  (``InvalidInput``, ``UnreachablePoint``, ``JointRangeError``, ``SingularityError``), with
  ``index`` the offending point (or element) or ``None``;
- :func:`problems` never raises for bad input: it returns every :class:`Problem` found, in the
  order of the checks (arguments, limits, points by index, the path as a whole, reach, then IK).

The numeric envelope (coordinates, limits, durations, point counts) is documented in
``docs/pages/envelope.md``; inside it, what passes these checks is planned or fails with a clear
error.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from . import _core
from ._convert import as_flag, as_path, plan_arguments
from .robot import Robot

__all__ = ["Problem", "problems", "validate"]


class Problem(NamedTuple):
    """One thing wrong with a planning request.

    ``kind`` is one of ``"argument"`` (wrong type, shape or size, an option out of its domain),
    ``"non_finite"`` (NaN or inf), ``"limit"`` (zero or negative), ``"envelope"`` (finite but
    outside the numeric envelope), ``"too_few_points"`` (empty, one point, all points within
    1e-6 mm of each other), ``"unreachable"``, ``"joint_range"``, ``"singular"``,
    ``"branch_jump"`` (a point the IK reaches only off the previous point's branch).
    ``index`` is the offending point's index (or the element's, e.g. a joint's), else ``None``.
    """

    kind: str
    message: str
    index: int | None


def _pose_parts(points: Any) -> tuple[Any, np.ndarray | None]:
    """A pose path's positions and quaternions ((N, 7) or (N, 4, 4) input), else the points as
    given and ``None``. Raises the :class:`InvalidInput` of a malformed pose."""
    ndim = getattr(points, "ndim", None)
    if ndim is None:
        try:
            ndim = np.ndim(points)
        except Exception:  # anything the ordinary conversion will name
            return points, None
    shape = np.shape(points) if ndim in (2, 3) else ()
    if (ndim == 2 and shape[1] == 7) or (ndim == 3 and shape[1:] == (4, 4)):
        pts, quats, rots = as_path(points)
        return pts, (_core.quaternions_from_matrices(rots) if rots is not None else quats)
    return points, None


def problems(
    points: Any,
    robot: Robot,
    v_max: float,
    a_max: float,
    j_max: float | None = None,
    joint_j_max: Any = None,
    l_step: float | None = None,
    tolerance: float = _core.DEFAULT_TOLERANCE_MM,
    profile: str = "paper",
    allow_singular: bool = False,
    ik: bool = True,
    q_start: Any = None,
    w_max: float | None = None,
    alpha_max: float | None = None,
    orientation_tolerance: float = _core.DEFAULT_ORIENTATION_TOLERANCE_RAD,
) -> list[Problem]:
    """Every problem of planning ``points`` on ``robot`` with these limits; empty if none.

    Parameters
    ----------
    points : array_like, shape (N, 3), (N, 7) or (N, 4, 4)
        The tool path, mm, or a pose path as :func:`cobotraj.plan` takes it (its orientations
        are checked too, and with ``ik`` solved as poses).
    robot : Robot
        The arm.
    v_max, a_max : float
        Tool speed (mm/s) and acceleration-norm (mm/s²) limits.
    j_max : float, optional
        Tool jerk-norm limit, mm/s³.
    joint_j_max : float or array_like (p,), optional
        Joint jerk limits, rad/s³.
    l_step : float, optional
        Linear points every ``l_step`` mm.
    tolerance : float
        Path tolerance, mm (default 0.1; from 1e-4 to 1e3).
    profile : {"paper", "jerk_limited"}
        The shape of every speed change: ``"paper"`` (default) the paper's cubic ramps
        (Tab. 1-2, average 2/3 ``a_max``); ``"jerk_limited"`` the seven-phase S-curve under
        ``j_max`` (which it requires): trapezoidal acceleration up to the limits
        (docs/pages/timing.md).
    allow_singular : bool
        Accept points near a singularity.
    q_start : array_like, shape (p,), optional
        The robot's joints at the start (rad), as :func:`cobotraj.plan` takes them: checked, and
        the IK check starts from them.
    w_max, alpha_max, orientation_tolerance : float, optional
        As :func:`cobotraj.plan` takes them (rad/s, rad/s², rad).
    ik : bool
        Also solve the inverse kinematics of every point (seeded from the previous solved one),
        listing every point that is unreachable, reachable only outside the joint ranges, or
        singular. Without it the reach test is a cheap bound (exact for the paper's arm).

    Returns
    -------
    list of Problem
        In the order of the checks: arguments, limits, points by index, the path as a whole,
        reach, then IK.

    Notes
    -----
    An empty list means :func:`cobotraj.plan` will not reject the input up front; it can still
    fail later (e.g. the fitted spline leaving a joint range between two points).
    """
    found: list[str] = []
    try:
        points, quats = _pose_parts(points)
    except _core.InvalidInput as exc:
        return [Problem("argument", str(exc), exc.index)]
    core, pts, options = plan_arguments(
        robot, v_max, a_max, j_max, joint_j_max, l_step, tolerance, profile, allow_singular=allow_singular, points=points,
        allow_empty=True, found=found, q_start=q_start, w_max=w_max, alpha_max=alpha_max, orientation_tolerance=orientation_tolerance,
    )
    if found:
        return [Problem("argument", message, None) for message in found]
    return [Problem(k, m, i) for k, m, i in _core.problems(pts, core, options, as_flag(ik, "ik"), quats)]


def validate(
    points: Any,
    robot: Robot,
    v_max: float,
    a_max: float,
    j_max: float | None = None,
    joint_j_max: Any = None,
    l_step: float | None = None,
    tolerance: float = _core.DEFAULT_TOLERANCE_MM,
    profile: str = "paper",
    allow_singular: bool = False,
    ik: bool = True,
    q_start: Any = None,
    w_max: float | None = None,
    alpha_max: float | None = None,
    orientation_tolerance: float = _core.DEFAULT_ORIENTATION_TOLERANCE_RAD,
) -> None:
    """Raise the first of :func:`problems` as its :class:`PlanningError` subclass; return
    ``None`` if there is none. Same arguments as :func:`problems`.

    Raises
    ------
    InvalidInput, UnreachablePoint, JointRangeError, SingularityError, BranchJumpError
        With ``index`` the offending point (or element), or ``None``.
    """
    points, quats = _pose_parts(points)
    core, pts, options = plan_arguments(
        robot, v_max, a_max, j_max, joint_j_max, l_step, tolerance, profile, allow_singular=allow_singular, points=points,
        allow_empty=True, q_start=q_start, w_max=w_max, alpha_max=alpha_max, orientation_tolerance=orientation_tolerance,
    )
    _core.validate(pts, core, options, as_flag(ik, "ik"), quats)
