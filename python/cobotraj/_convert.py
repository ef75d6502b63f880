"""Conversion of user input to what the Rust core takes: float64 arrays of the right shape,
plain floats and counts, and the one conversion of ``plan``'s arguments
(:func:`plan_arguments`) that :func:`cobotraj.plan`, :func:`cobotraj.plan_batch`,
:func:`cobotraj.validate` and :func:`cobotraj.problems` share. Values (NaN, inf, non-positive
limits, the numeric envelope) are checked in the core; here only types and shapes, so that the
message can name the argument as the user wrote it.

Real numbers are converted to float64 by the core's one real-array conversion
(``_core.real_array``): ints, unsigned ints, float16/32/64 (any memory layout, read-only arrays
included). Everything else is rejected with a message naming the dtype: bool, complex, object,
str, datetime. Units: mm, rad, s."""

from __future__ import annotations

import numbers
from typing import Any, Callable

import numpy as np

from . import _core
from .errors import InvalidInput, invalid

# Counts cross into the core as 64-bit integers (usize); a larger Python int would overflow there.
_MAX_COUNT = 2**63 - 1


def as_array(x: Any, name: str) -> np.ndarray:
    """A C-contiguous float64 array (any shape) from any array-like of real numbers."""
    return _core.real_array(x, name)


def as_points(points: Any, name: str = "points", allow_empty: bool = False) -> np.ndarray:
    """An (N, 3) float64 array of points in mm from any array-like of real numbers.
    ``allow_empty``: let an empty path through, for the core to report."""
    arr = as_array(points, name)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise invalid(f"{name} must have shape (N, 3) (x, y, z in mm), got shape {arr.shape}")
    if arr.shape[0] == 0 and not allow_empty:
        raise invalid(f"{name} is empty: give at least two distinct points")
    return arr


def as_path(points: Any, name: str = "points") -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """A path as the core takes it: ``(positions (N, 3), quaternions (N, 4) or None, rotations
    (N, 9) or None)``, from positions ``(N, 3)`` (mm), poses ``(N, 7)`` (x, y, z in mm, then the
    unit quaternion qx, qy, qz, qw) or homogeneous matrices ``(N, 4, 4)`` (translation in mm).
    Norms and orthonormality are checked in the core; here the shapes, and a matrix's last row
    (0, 0, 0, 1), naming the point."""
    arr = as_array(points, name)
    if arr.ndim == 3 and arr.shape[1:] == (4, 4):
        bottom = arr[:, 3, :] - np.array([0.0, 0.0, 0.0, 1.0])
        bad = np.flatnonzero(~(np.abs(bottom) <= 1e-9).all(axis=1))
        if bad.size:
            i = int(bad[0])
            raise invalid(f"{name}[{i}] is not a homogeneous transform: its last row is {arr[i, 3].tolist()}, not [0, 0, 0, 1]", index=i)
        if arr.shape[0] == 0:
            raise invalid(f"{name} is empty: give at least two distinct points")
        return np.ascontiguousarray(arr[:, :3, 3]), None, np.ascontiguousarray(arr[:, :3, :3].reshape(-1, 9))
    if arr.ndim != 2 or arr.shape[1] not in (3, 7):
        raise invalid(f"{name} must have shape (N, 3) (x, y, z in mm), (N, 7) (x, y, z, qx, qy, qz, qw) or (N, 4, 4) (poses), got shape {arr.shape}")
    if arr.shape[0] == 0:
        raise invalid(f"{name} is empty: give at least two distinct points")
    if arr.shape[1] == 7:
        return np.ascontiguousarray(arr[:, :3]), np.ascontiguousarray(arr[:, 3:]), None
    return arr, None, None


def as_float(value: Any, name: str) -> float:
    """A Python float from a real scalar (bool and non-numbers are rejected)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise invalid(f"{name} must be a real number, got {value!r}")
    try:
        return float(value)
    except OverflowError:  # an int beyond the float range
        raise invalid(f"{name} is beyond the float64 range (more than 1.8e308)") from None


def as_optional_float(value: Any, name: str) -> float | None:
    return None if value is None else as_float(value, name)


def as_count(value: Any, name: str, lo: int) -> int:
    """A Python int in [lo, 2**63) from an integer (bool, floats and non-numbers are rejected)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise invalid(f"{name} must be an integer >= {lo}, got {value!r}")
    if not lo <= value <= _MAX_COUNT:
        raise invalid(f"{name} must be an integer in [{lo}, 2**63), got {value!r}")
    return int(value)


def as_vector(value: Any, name: str, p: int, what: str = "one value per joint") -> list[float]:
    """``p`` real values (a scalar applies to all ``p``); values are checked in the core."""
    if isinstance(value, float):
        return [float(value)] * p
    arr = as_array(value, name)
    if arr.ndim == 0:
        return [float(arr)] * p
    if arr.shape != (p,):
        raise invalid(f"{name} must be a scalar or have shape ({p},) ({what}), got shape {arr.shape}")
    return arr.tolist()


def as_configuration(value: Any, name: str, p: int) -> list[float]:
    """One joint configuration: exactly ``p`` real values (rad); finite and in range are checked in the core."""
    arr = as_array(value, name)
    if arr.shape != (p,):
        raise invalid(f"{name} must have shape ({p},), one angle per joint (rad), got shape {arr.shape}")
    return arr.tolist()


def as_flag(value: Any, name: str) -> bool:
    """A Python bool from True/False (numpy's bool too, and the ints 0 and 1). Anything else is
    rejected rather than read by truthiness: ``allow_singular="no"`` would otherwise mean True."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, numbers.Integral) and value in (0, 1):
        return bool(value)
    raise invalid(f"{name} must be True or False, got {value!r}")


def as_method(method: Any) -> str:
    if method not in ("two_pass", "iterative"):
        raise invalid(f'method must be "two_pass" or "iterative", got {method!r}')
    return str(method)


_NO_POINTS = object()


PROFILES = ("paper", "jerk_limited")


def as_profile(x: Any) -> str:
    """``"paper"`` or ``"jerk_limited"``, else :class:`InvalidInput`."""
    if not isinstance(x, str) or x not in PROFILES:
        raise invalid(f"profile must be 'paper' or 'jerk_limited', got {x!r}")
    return x


def plan_arguments(
    robot: Any,
    v_max: Any,
    a_max: Any,
    j_max: Any = None,
    joint_j_max: Any = None,
    l_step: Any = None,
    tolerance: Any = _core.DEFAULT_TOLERANCE_MM,
    profile: Any = "paper",
    max_repair_rounds: Any = _core.MAX_REPAIR_ROUNDS,
    allow_singular: Any = False,
    points: Any = _NO_POINTS,
    allow_empty: bool = False,
    found: list[str] | None = None,
    q_start: Any = None,
    w_max: Any = None,
    alpha_max: Any = None,
    orientation_tolerance: Any = _core.DEFAULT_ORIENTATION_TOLERANCE_RAD,
) -> tuple[Any, np.ndarray | None, Any]:
    """``plan``'s arguments as the core takes them: ``(robot core, points, PlanOptions)``.

    ``points`` (mm) is converted to (N, 3) if given (``allow_empty``: an empty path is let
    through, for the core to report), else ``None`` comes back. Units: mm/s, mm/s², mm/s³ for the tool limits, rad/s³
    for ``joint_j_max``, mm for ``l_step`` and ``tolerance``, rad for ``q_start``, rad/s and
    rad/s² for ``w_max`` and ``alpha_max``, rad for ``orientation_tolerance``.

    Without ``found`` the first bad argument raises its :class:`InvalidInput`. With a list,
    every bad argument's message is appended to it (robot, points, then the order of the
    signature) and ``(None, None, None)`` comes back if there was any. A flag that is not a
    bool raises in both modes (it says how to plan, not what).
    """
    from .robot import Robot

    def read(fn: Callable[..., Any], *args: Any) -> Any:
        if found is None:
            return fn(*args)
        try:
            return fn(*args)
        except InvalidInput as exc:
            found.append(str(exc))
            return None

    def robot_core(r: Any) -> Any:
        if not isinstance(r, Robot):
            raise invalid(f"robot must be a cobotraj.Robot, got {type(r).__name__}")
        return r._core

    before = 0 if found is None else len(found)
    core = read(robot_core, robot)
    pts = None if points is _NO_POINTS else read(as_points, points, "points", allow_empty)
    vm, am = read(as_float, v_max, "v_max"), read(as_float, a_max, "a_max")
    jm, ls = read(as_optional_float, j_max, "j_max"), read(as_optional_float, l_step, "l_step")
    jj = None
    if joint_j_max is not None and core is not None:
        jj = read(as_vector, joint_j_max, "joint_j_max", robot.dof)
    tol = read(as_float, tolerance, "tolerance")
    prof = read(as_profile, profile)
    rounds = read(as_count, max_repair_rounds, "max_repair_rounds", 0)
    qs = None
    if q_start is not None and core is not None:
        qs = read(as_configuration, q_start, "q_start", robot.dof)
    wm, alm = read(as_optional_float, w_max, "w_max"), read(as_optional_float, alpha_max, "alpha_max")
    otol = read(as_float, orientation_tolerance, "orientation_tolerance")
    if found is not None and len(found) > before:
        return None, None, None
    return core, pts, _core.PlanOptions(vm, am, jm, jj, ls, tol, prof, rounds, as_flag(allow_singular, "allow_singular"), qs, wm, alm, otol)
