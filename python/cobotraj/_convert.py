"""Conversion of user input to what the Rust core takes: float64 arrays of the right shape and
plain floats. Values (NaN, inf, non-positive limits, the numeric envelope) are checked in the
core; here only types and shapes, so that the message can name the argument as the user wrote it.

Real numbers are converted to float64: ints, unsigned ints, float16/32/64 (any memory layout,
read-only arrays included; the core gets a C-contiguous copy when needed). Everything else is
rejected with a message naming the dtype: bool, complex, object, str, datetime."""

from __future__ import annotations

import numbers
from typing import Any

import numpy as np

from .errors import invalid


def as_array(x: Any, name: str) -> np.ndarray:
    """A C-contiguous float64 array from any array-like of real numbers (float or int)."""
    try:
        arr = np.asarray(x)
    except (ValueError, TypeError) as exc:  # ragged lists and the like
        raise invalid(f"{name} must be an array of numbers: {exc}") from None
    if arr.dtype.kind not in "fiu":
        raise invalid(f"{name} must hold real numbers (float or int), got dtype {arr.dtype}")
    return np.asarray(arr, dtype=np.float64, order="C")


def as_points(points: Any, name: str = "points", allow_empty: bool = False) -> np.ndarray:
    """An (N, 3) float64 array of points in mm from any array-like of real numbers.
    ``allow_empty``: let an empty path through, for the core to report."""
    arr = as_array(points, name)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise invalid(f"{name} must have shape (N, 3) (x, y, z in mm), got shape {arr.shape}")
    if arr.shape[0] == 0 and not allow_empty:
        raise invalid(f"{name} is empty: give at least two distinct points")
    return arr


def as_float(value: Any, name: str) -> float:
    """A Python float from a real scalar (bool and non-numbers are rejected)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise invalid(f"{name} must be a real number, got {value!r}")
    try:
        return float(value)
    except OverflowError:  # an int beyond the float range
        raise invalid(f"{name} is beyond the float64 range (more than 1.8e308)") from None


# Counts cross into the core as 64-bit integers (usize); a larger Python int would overflow there.
_MAX_COUNT = 2**63 - 1


def as_count(value: Any, name: str, lo: int) -> int:
    """A Python int in [lo, 2**63) from an integer (bool, floats and non-numbers are rejected)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise invalid(f"{name} must be an integer >= {lo}, got {value!r}")
    if not lo <= value <= _MAX_COUNT:
        raise invalid(f"{name} must be an integer in [{lo}, 2**63), got {value!r}")
    return int(value)


def as_limit_vector(value: Any, name: str, p: int) -> list[float]:
    """One real value per joint (a scalar applies to every joint); values are checked in the core."""
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError) as exc:  # ragged lists and the like
        raise invalid(f"{name} must be a number or one number per joint: {exc}") from None
    if arr.dtype.kind not in "fiu":
        raise invalid(f"{name} must hold real numbers, got dtype {arr.dtype}")
    arr = arr.astype(np.float64)
    if arr.ndim == 0:
        return [float(arr)] * p
    if arr.shape != (p,):
        raise invalid(f"{name} must be a scalar or have shape ({p},) (one value per joint), got shape {arr.shape}")
    return arr.tolist()


def as_flag(value: Any, name: str) -> bool:
    """A Python bool from True/False (numpy's bool too, and the ints 0 and 1). Anything else is
    rejected rather than read by truthiness: ``allow_singular="no"`` would otherwise mean True."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, numbers.Integral) and value in (0, 1):
        return bool(value)
    raise invalid(f"{name} must be True or False, got {value!r}")


def as_optional_float(value: Any, name: str) -> float | None:
    return None if value is None else as_float(value, name)


def as_method(method: Any) -> str:
    if method not in ("two_pass", "iterative"):
        raise invalid(f'method must be "two_pass" or "iterative", got {method!r}')
    return str(method)
