"""Stages 1 and 2 of the pipeline in Cartesian space: look-ahead at the break points (paper
§2.1) and the ACC/DEC profiles of the segments (§2.2). Units: mm, mm/s, mm/s², s."""

from __future__ import annotations

from typing import Any

import numpy as np

from . import _core
from ._convert import as_count, as_float, as_method, as_optional_float, as_points
from ._core import CartesianPlan, Profile

__all__ = ["lookahead", "cartesian_plan", "reference_path", "spiral_path", "Profile", "CartesianPlan"]


def _arguments(points: Any, v_max: Any, a_max: Any, method: Any, l_step: Any, v_start: Any, v_end: Any) -> tuple[Any, ...]:
    """The arguments of the Cartesian stage as the core takes them (mm, mm/s, mm/s²)."""
    return (
        as_points(points),
        as_float(v_max, "v_max"),
        as_float(a_max, "a_max"),
        as_method(method),
        as_optional_float(l_step, "l_step"),
        as_float(v_start, "v_start"),
        as_float(v_end, "v_end"),
    )


def lookahead(
    points: Any,
    v_max: float,
    a_max: float,
    method: str = "two_pass",
    l_step: float | None = None,
    v_start: float = 0.0,
    v_end: float = 0.0,
) -> np.ndarray:
    """Speed of the tool at every break point of a polyline (paper §2.1, Eqs. 1-10).

    Parameters
    ----------
    points : array_like, shape (N, 3)
        The path's points, mm. Consecutive points closer than 1e-6 mm are merged.
    v_max : float
        The tool's speed limit, mm/s.
    a_max : float
        The tool's acceleration limit, mm/s². The corner caps (Eq. 4) use it; the neighbour
        constraint (Eq. 8) uses the ACC/DEC profile's average ``2/3 a_max`` (Correction 1).
    method : {"two_pass", "iterative"}
        Backward + forward pass (default, O(N)) or the paper's repeated adjustment (Fig. 2).
        Both give the same, largest feasible, speeds.
    l_step : float, optional
        Step length of the discretised path, mm: the corner distance is ``min(l_step, l_i)``.
    v_start, v_end : float
        Speeds at the first and last point, mm/s (default 0: start and end at rest).

    Returns
    -------
    numpy.ndarray, shape (N,)
        Speed at every input point, mm/s; a merged duplicate gets its twin's speed.

    Raises
    ------
    InvalidInput
        NaN/inf coordinates (with the point index), wrong shape or dtype, fewer than two
        distinct points, non-positive or NaN limits, end speeds that cannot be kept.
    """
    return _core.lookahead(*_arguments(points, v_max, a_max, method, l_step, v_start, v_end))


def cartesian_plan(
    points: Any,
    v_max: float,
    a_max: float,
    l_step: float | None = None,
    method: str = "two_pass",
    v_start: float = 0.0,
    v_end: float = 0.0,
) -> CartesianPlan:
    """Plan the tool's motion along a polyline: look-ahead speeds, one ACC/DEC profile per
    segment, the time of every point, and the tool's state at any time (the paper's Fig. 7).

    Arguments as for :func:`lookahead`. The result's ``speeds``, ``times`` and ``distances``
    have one entry per input point; ``position(t)``, ``speed(t)``, ``acceleration(t)``
    (tangential), ``jerk(t)`` and ``distance(t)`` evaluate at scalar or array times (s,
    clamped to ``[0, duration]``); ``linear_points()`` gives the break points plus the points
    every ``l_step`` mm with their times and speeds.
    """
    return _core.cartesian_plan(*_arguments(points, v_max, a_max, method, l_step, v_start, v_end))


def reference_path() -> np.ndarray:
    """The (686, 3) reference closed path (mm), generated from the table in ``docs/pages/reference-path.md``: lines and
    arcs in the z = 0 plane, anticlockwise, the last point equal to the first."""
    return _core.reference_path()


def spiral_path(n: int) -> np.ndarray:
    """A reproducible (n, 3) benchmark path (mm): a ten-turn Archimedean spiral in z = 0, centre
    (330, 0), radius 60 to 140 mm. 2 to 10⁸ points (2.4 GB)."""
    return _core.spiral_path(as_count(n, "n", 2))
