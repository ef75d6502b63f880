"""Stage 3: the robot model, forward and inverse kinematics, Jacobians (paper Tab. 3).

Units: mm, rad, s. Joint data are ``(N, p)`` float64 arrays; every method also takes a single
configuration of shape ``(p,)`` (or a single point ``(3,)``) and then returns one result without
the leading axis. The work is done in Rust, with the GIL released.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import _core
from ._convert import as_array, as_count, as_flag, as_float, as_points, as_vector
from .errors import invalid

__all__ = ["Robot"]


def _transform(x: Any, name: str) -> np.ndarray:
    if x is None:
        return np.eye(4)
    arr = as_array(x, name)
    if arr.shape != (4, 4):
        raise invalid(f"{name} must be a 4x4 homogeneous transform, got shape {arr.shape}")
    return arr


class Robot:
    """A serial chain of revolute joints with its joint limits.

    Build with :meth:`paper_arm` (the paper's 4-DOF arm with its closed-form IK) or
    :meth:`from_dh` (any chain of 1 to 8 joints; numerical IK by damped least squares).

    Attributes
    ----------
    dof : int
        Number of joints ``p``.
    joint_ranges : ndarray, shape (p, 2)
        ``[lo, hi]`` per joint, rad.
    v_max, a_max : ndarray, shape (p,)
        Joint velocity (rad/s) and acceleration (rad/s²) limits.
    j_max : ndarray, shape (p,), or None
        Joint jerk limits (rad/s³), if given.
    """

    __slots__ = ("_core", "_spec")

    def __init__(self) -> None:
        raise TypeError("use Robot.paper_arm(...) or Robot.from_dh(...)")

    @classmethod
    def _wrap(cls, core: _core.RobotCore, spec: tuple[str, dict[str, Any]]) -> Robot:
        self = object.__new__(cls)
        self._core = core
        self._spec = spec
        return self

    @classmethod
    def paper_arm(cls, tool_length: float = 60.0, pitch: float = 0.0) -> Robot:
        """The paper's arm (Tab. 3, standard D-H) with a pen of ``tool_length`` mm along frame 4's
        x axis held at pitch ``q2 + q3 + q4 = pitch`` rad (0: pen straight down), and the joint
        limits of Tab. 5. Its IK is the closed form (both elbow branches, the one in range and
        continuous with the previous point)."""
        tl, pi = as_float(tool_length, "tool_length"), as_float(pitch, "pitch")
        return cls._wrap(_core.RobotCore.paper_arm(tl, pi), ("paper_arm", {"tool_length": tl, "pitch": pi}))

    @classmethod
    def from_dh(
        cls,
        dh: Any,
        convention: str = "standard",
        joint_ranges: Any = None,
        v_max: Any = None,
        a_max: Any = None,
        j_max: Any = None,
        tool: Any = None,
        base: Any = None,
    ) -> Robot:
        """A chain from its D-H table.

        Parameters
        ----------
        dh : array_like, shape (p, 4)
            One row per joint: ``d`` (mm), ``a`` (mm), ``alpha`` (rad), ``offset`` (rad); the joint
            angle is ``theta = q + offset``. For ``convention="modified"`` (Craig) row i holds
            ``a_(i-1)``, ``alpha_(i-1)``, ``d_i`` and joint i's offset.
        convention : {"standard", "modified"}
        joint_ranges : array_like, shape (p, 2)
            ``[lo, hi]`` per joint, rad (required).
        v_max, a_max : float or array_like, shape (p,)
            Joint velocity (rad/s) and acceleration (rad/s²) limits (required).
        j_max : float or array_like, shape (p,), optional
            Joint jerk limits, rad/s³.
        tool, base : array_like, shape (4, 4), optional
            The tool's pose in the last link's frame and the base's pose in the world (mm).
        """
        table = as_array(dh, "dh")
        if table.ndim != 2 or table.shape[1] != 4:
            raise invalid(f"dh must have shape (p, 4): d, a, alpha, offset per joint; got shape {table.shape}")
        p = table.shape[0]
        if convention not in ("standard", "modified"):
            raise invalid(f'convention must be "standard" or "modified", got {convention!r}')
        for name, value in (("joint_ranges", joint_ranges), ("v_max", v_max), ("a_max", a_max)):
            if value is None:
                raise invalid(f"{name} is required")
        ranges = as_array(joint_ranges, "joint_ranges")
        if ranges.shape != (p, 2):
            raise invalid(f"joint_ranges must have shape ({p}, 2), got shape {ranges.shape}")
        vm, am = as_vector(v_max, "v_max", p), as_vector(a_max, "a_max", p)
        jm = None if j_max is None else as_vector(j_max, "j_max", p)
        tool_m, base_m = _transform(tool, "tool"), _transform(base, "base")
        core = _core.RobotCore.from_dh(
            table, convention == "modified", ranges[:, 0].tolist(), ranges[:, 1].tolist(), vm, am, jm, tool_m, base_m
        )
        spec = {
            "dh": table,
            "convention": convention,
            "joint_ranges": ranges,
            "v_max": vm,
            "a_max": am,
            "j_max": jm,
            "tool": tool_m,
            "base": base_m,
        }
        return cls._wrap(core, ("from_dh", spec))

    def __reduce__(self) -> tuple[Any, ...]:
        kind, spec = self._spec
        return (_restore, (kind, spec))

    def __repr__(self) -> str:
        if self._core.is_paper_arm:
            return f"Robot.paper_arm(tool_length={self._core.tool_length}, pitch={self._core.pitch})"
        return f"Robot.from_dh(<{self.dof} joints>, convention={self._core.convention!r})"

    # --- attributes -------------------------------------------------------------------------
    @property
    def dof(self) -> int:
        return int(self._core.dof)

    @property
    def is_paper_arm(self) -> bool:
        return bool(self._core.is_paper_arm)

    @property
    def convention(self) -> str:
        return str(self._core.convention)

    @property
    def dh(self) -> np.ndarray:
        """(p, 4): d (mm), a (mm), alpha (rad), offset (rad)."""
        return self._core.dh

    @property
    def joint_ranges(self) -> np.ndarray:
        return self._core.joint_ranges

    @property
    def v_max(self) -> np.ndarray:
        return self._core.v_max

    @property
    def a_max(self) -> np.ndarray:
        return self._core.a_max

    @property
    def j_max(self) -> np.ndarray | None:
        return self._core.j_max

    @property
    def tool(self) -> np.ndarray:
        return self._core.tool

    @property
    def base(self) -> np.ndarray:
        return self._core.base

    # --- kinematics -------------------------------------------------------------------------
    def _states(self, q: Any, name: str = "q") -> tuple[np.ndarray, bool]:
        arr = as_array(q, name)
        single = arr.ndim == 1
        if single:
            arr = arr[None, :]
        if arr.ndim != 2 or arr.shape[1] != self.dof:
            raise invalid(f"{name} must have shape (N, {self.dof}) or ({self.dof},), got shape {np.shape(q)}")
        return arr, single

    def fk(self, q: Any) -> np.ndarray:
        """Tool positions (mm): ``(N, p)`` -> ``(N, 3)``, ``(p,)`` -> ``(3,)``."""
        arr, single = self._states(q)
        out = self._core.fk(arr)
        return out[0] if single else out

    def fk_pose(self, q: Any) -> np.ndarray:
        """Tool poses: ``(N, p)`` -> ``(N, 4, 4)`` homogeneous transforms (mm)."""
        arr, single = self._states(q)
        out = self._core.fk_pose(arr)
        return out[0] if single else out

    def jacobian(self, q: Any) -> np.ndarray:
        """Geometric Jacobians ``(N, 6, p)``: rows 0-2 linear velocity of the tool point (mm/rad),
        rows 3-5 angular velocity (rad/rad), in the world frame."""
        arr, single = self._states(q)
        out = self._core.jacobian(arr)
        return out[0] if single else out

    def jdot_qdot(self, q: Any, qd: Any) -> np.ndarray:
        """``Jdot · qd`` (N, 6), mm/s² and rad/s²: the tool acceleration is ``J qdd + Jdot qd``."""
        arr, single = self._states(q)
        vel, _ = self._states(qd, "qd")
        out = _finite(self._core.jdot_qdot(arr, vel), "jdot_qdot")
        return out[0] if single else out

    def condition_number(self, q: Any) -> np.ndarray | float:
        """Condition number of the position Jacobian (for the paper arm with the pitch held)."""
        arr, single = self._states(q)
        out = self._core.condition_number(arr)
        return float(out[0]) if single else out

    def ik(
        self,
        points: Any,
        seed: Any = None,
        method: str = "auto",
        allow_singular: bool = False,
        tol: float = 1e-9,
        max_iterations: int = 100,
    ) -> np.ndarray:
        """Joint angles (rad) reaching ``points`` (mm) in order, each seeded with the previous
        point's solution so that the path stays on one branch; the first from ``seed`` (default:
        zeros, clamped into the ranges).

        ``method="auto"`` uses the closed form for the paper's arm and damped least squares
        otherwise; ``"numerical"`` forces damped least squares (position only). ``(N, 3)`` ->
        ``(N, p)``; ``(3,)`` -> ``(p,)``.

        Raises
        ------
        UnreachablePoint, JointRangeError, SingularityError
            With ``index`` the point's index.
        """
        pts_in = as_array(points, "points")
        single = pts_in.ndim == 1
        pts = as_points(pts_in[None, :] if single else pts_in)
        if method not in ("auto", "numerical"):
            raise invalid(f'method must be "auto" or "numerical", got {method!r}')
        seed_list = None
        if seed is not None:
            s = as_array(seed, "seed")
            if s.shape != (self.dof,):
                raise invalid(f"seed must have shape ({self.dof},), got shape {s.shape}")
            seed_list = s.tolist()
        out = self._core.ik(pts, seed_list, method == "numerical", as_flag(allow_singular, "allow_singular"), as_float(tol, "tol"), as_count(max_iterations, "max_iterations", 1))
        return out[0] if single else out

    def joint_velocities(self, q: Any, v: Any, allow_singular: bool = False) -> np.ndarray:
        """Joint velocities ``J⁺ v`` (rad/s) for tool velocities ``v`` (mm/s) at ``q``: the
        minimal-norm solution on the position rows (paper arm: with the pitch held)."""
        arr, single = self._states(q)
        vel = as_array(v, "v")
        vel = as_points(vel[None, :] if vel.ndim == 1 else vel, "v")
        out = self._core.joint_velocities(arr, vel, as_flag(allow_singular, "allow_singular"))
        return out[0] if single else out

    def tool_velocity(self, q: Any, qd: Any) -> np.ndarray:
        """Tool twists ``J qd``: (N, 6), linear mm/s then angular rad/s."""
        arr, single = self._states(q)
        out = _finite(self._core.tool_velocity(arr, self._states(qd, "qd")[0]), "tool_velocity")
        return out[0] if single else out

    def tool_acceleration(self, q: Any, qd: Any, qdd: Any) -> np.ndarray:
        """Tool accelerations ``J qdd + Jdot qd``: (N, 6), mm/s² then rad/s²."""
        arr, single = self._states(q)
        out = _finite(self._core.tool_acceleration(arr, self._states(qd, "qd")[0], self._states(qdd, "qdd")[0]), "tool_acceleration")
        return out[0] if single else out


def _finite(out: np.ndarray, what: str) -> np.ndarray:
    """``out``, or InvalidInput naming the first state whose result overflowed float64 (joint
    rates of ~1e150 rad/s and beyond square past its range)."""
    bad = ~np.isfinite(out).all(axis=-1)
    if bad.any():
        i = int(np.argmax(bad))
        raise invalid(f"{what} of state {i} overflows float64: the joint rates are too large", i)
    return out


def _restore(kind: str, spec: dict[str, Any]) -> Robot:
    return getattr(Robot, kind)(**spec)
