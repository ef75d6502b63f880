"""Stage 5: the quintic B-spline fit of the joint trajectories (paper §3.2, Eqs. 16-22).

Units: whatever the data are in (rad for joints, mm for positions), times in s. The fit is the
one scipy builds with ``make_interp_spline(t, q, k=5, bc_type=([(1, v0), (2, a0)], [(1, v1),
(2, a1)]))`` (same knots, same control points), solved in Rust on a banded LU with the GIL
released.
"""

from __future__ import annotations

from typing import Any


from . import _core
from ._convert import as_array, as_vector
from ._core import Spline
from .errors import invalid

__all__ = ["fit_quintic", "Spline"]


def fit_quintic(t: Any, q: Any, v0: Any = 0.0, a0: Any = 0.0, v1: Any = 0.0, a1: Any = 0.0) -> Spline:
    """The quintic B-spline through ``(t[i], q[i])`` with prescribed end velocities and
    accelerations (paper Eqs. 18 and 22), every column of ``q`` fitted on the same knots.

    Parameters
    ----------
    t : array_like, shape (n,)
        Strictly increasing, finite times, s; ``n >= 2``.
    q : array_like, shape (n,) or (n, p)
        The values to interpolate (joint angles in rad, positions in mm, any unit).
    v0, a0, v1, a1 : float or array_like, shape (p,)
        First and second derivatives at ``t[0]`` (``v0``, ``a0``) and ``t[-1]`` (``v1``, ``a1``),
        in units of q per s and per s²; a scalar applies to every column. Default 0: start and
        stop at rest.

    Returns
    -------
    Spline
        Degree 5, knots ``t[0]`` six-fold, ``t[1:-1]``, ``t[-1]`` six-fold (``n + 10``), and
        ``n + 4`` control points of shape ``(n + 4, p)`` (``(n + 4,)`` for a 1-D ``q``): the same
        spline as ``scipy.interpolate.make_interp_spline(t, q, k=5, bc_type=([(1, v0), (2, a0)],
        [(1, v1), (2, a1)]))``. Evaluate it with ``spline(t, nu)`` or
        ``spline.derivatives(t, max_nu)``. Unlike scipy's ``BSpline`` (which extrapolates the end
        pieces), it is *clamped* outside ``[t[0], t[-1]]``: there it returns the value and
        derivatives at the nearer end (the robot holds its end state).

    Raises
    ------
    InvalidInput
        Wrong dtype or shape (naming the argument), fewer than 2 points, NaN/inf or
        non-increasing times (``index`` the offending time), NaN/inf in ``q`` (``index`` its
        row) or in an end condition, or a fit that is numerically singular.
    """
    tt = as_array(t, "t")
    if tt.ndim != 1:
        raise invalid(f"t must have shape (n,) (times in s), got shape {tt.shape}")
    qq = as_array(q, "q")
    if qq.ndim not in (1, 2):
        raise invalid(f"q must have shape (n,) or (n, p), got shape {qq.shape}")
    if qq.shape[0] != tt.shape[0]:
        raise invalid(f"q must have one row per time: t has shape {tt.shape}, q has shape {qq.shape}")
    if qq.ndim == 2 and qq.shape[1] == 0:
        raise invalid(f"q must have at least one column, got shape {qq.shape}")
    p = 1 if qq.ndim == 1 else qq.shape[1]
    what = f"one value per column of q of shape {qq.shape}"
    ends = [as_vector(x, name, p, what) for x, name in ((v0, "v0"), (a0, "a0"), (v1, "v1"), (a1, "a1"))]
    return _core.fit_quintic(tt, qq, *ends)
