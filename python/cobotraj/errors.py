"""The exception hierarchy of cobotraj.

Every error is a :class:`PlanningError`, itself a :class:`ValueError`. Each carries an ``index``
attribute: the index of the offending point (or element), or ``None`` when the error is about an
argument as a whole. The classes are defined in the Rust binding, so that errors raised there
and here are the same types.
"""

from ._core import (
    BranchJumpError,
    InternalError,
    InvalidInput,
    JointRangeError,
    PlanningError,
    SingularityError,
    UnreachablePoint,
)

__all__ = [
    "PlanningError",
    "InvalidInput",
    "UnreachablePoint",
    "JointRangeError",
    "SingularityError",
    "BranchJumpError",
    "InternalError",
]


def invalid(message: str, index: int | None = None) -> InvalidInput:
    """An :class:`InvalidInput` with its ``index`` attribute set."""
    err = InvalidInput(message)
    err.index = index
    return err
