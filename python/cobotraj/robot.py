"""Stage 3: the robot model, forward and inverse kinematics, Jacobians (paper Tab. 3).

Units: mm, rad, s. Joint data are ``(N, p)`` float64 arrays; every method also takes a single
configuration of shape ``(p,)`` (or a single point ``(3,)``) and then returns one result without
the leading axis. The work is done in Rust, with the GIL released.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from ._convert import as_array, as_count, as_flag, as_float, as_path, as_points, as_vector
from .errors import InvalidInput, invalid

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

    Build with :meth:`paper_arm` (the paper's 4-DOF arm with its closed-form IK),
    :meth:`from_dh` (any chain of 1 to 8 joints; numerical IK by damped least squares),
    :meth:`from_urdf` (the chain between two links of a URDF) or :meth:`from_toml` (the CLI's
    robot file). A chain built like a UR (six joints, axes 2-4 parallel, the last two meeting),
    from D-H or URDF, has the UR family's closed-form IK (:attr:`closed_form_ik`).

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
    joint_names : list of str
        The joints' names (a URDF's; ``joint_0``, ``joint_1``, ... for a D-H table unless named).
    """

    __slots__ = ("_core", "_spec")

    def __init__(self) -> None:
        raise TypeError("use Robot.paper_arm(...), Robot.from_dh(...), Robot.from_urdf(...) or Robot.from_toml(...)")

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
        joint_names: Any = None,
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
        joint_names : list of str, optional
            One distinct name per joint (default ``joint_0``, ``joint_1``, ...): the names a
            controller's message carries (:meth:`Trajectory.to_joint_trajectory`).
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
        names = _names(joint_names, p)
        core = _core.RobotCore.from_dh(
            table, convention == "modified", ranges[:, 0].tolist(), ranges[:, 1].tolist(), vm, am, jm, tool_m, base_m, names
        )
        spec = {
            "joint_names": names,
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

    @classmethod
    def from_urdf(
        cls,
        urdf: str | os.PathLike[str],
        base_link: str | None = None,
        tip_link: str | None = None,
        tool: Any = None,
        a_max: Any = None,
        j_max: Any = None,
        v_max: Any = None,
        joint_ranges: Any = None,
        joint_limits: Any = None,
    ) -> Robot:
        """The chain between two links of a URDF, parsed in Rust by ``urdf-rs``.

        Revolute and continuous joints move; fixed joints are folded into their neighbours; a
        prismatic, planar, floating or spherical joint in the chain is :class:`InvalidInput`
        naming it. The URDF's metres are read as mm.

        Parameters
        ----------
        urdf : str or path-like
            The URDF's XML (a string starting with ``<``) or the path of a ``.urdf`` file.
        base_link, tip_link : str, optional
            The chain's ends. Default: the tree's root, and the leaf with the most revolute
            joints above it (an error lists the candidates when several have as many).
        tool : array_like, shape (4, 4), optional
            The tool's pose in ``tip_link``'s frame (mm).
        a_max : float or array_like, shape (p,)
            Joint acceleration limits (rad/s²): a URDF has none. Required unless
            ``joint_limits`` gives every joint's.
        j_max : float or array_like, shape (p,), optional
            Joint jerk limits (rad/s³).
        v_max : float or array_like, shape (p,), optional
            Joint velocity limits (rad/s) instead of the URDF's ``<limit velocity=...>``.
        joint_ranges : array_like, shape (p, 2), optional
            ``[lo, hi]`` per joint (rad) instead of the URDF's ``lower``/``upper``. A
            continuous joint's range is otherwise ``±1000`` rad (unbounded).
        joint_limits : str, path-like or dict, optional
            A MoveIt ``joint_limits.yaml`` (its path, or the dict it holds):
            ``joint_limits: {NAME: {has_velocity_limits, max_velocity, has_acceleration_limits,
            max_acceleration, has_jerk_limits, max_jerk, has_position_limits, min_position,
            max_position}}``. Joints not in the chain are ignored. Reading a file needs PyYAML
            (``pip install 'cobotraj[ros]'``). Explicit arguments override it; it overrides the
            URDF.
        """
        xml = _urdf_text(urdf)
        for name, value in (("base_link", base_link), ("tip_link", tip_link)):
            if value is not None and not isinstance(value, str):
                raise invalid(f"{name} must be a link's name (str), got {value!r}")
        parsed = _core.RobotCore.urdf_chain(xml, base_link, tip_link)
        chain = parsed.info()
        names: list[str] = list(chain["joint_names"])
        p = len(names)
        lo, hi = list(chain["range_lo"]), list(chain["range_hi"])
        vm: list[float | None] = list(chain["v_max"])
        am: list[float | None] = [None] * p
        jm: list[float | None] = [None] * p
        if joint_limits is not None:
            table = _joint_limits(joint_limits)
            for j, name in enumerate(names):
                e = table.get(name)
                if e is None:
                    continue
                if not isinstance(e, dict):
                    raise invalid(f"joint_limits: the entry of joint {name!r} is not a mapping", j)
                for flag, key, out in (("has_velocity_limits", "max_velocity", vm), ("has_acceleration_limits", "max_acceleration", am), ("has_jerk_limits", "max_jerk", jm)):
                    if e.get(flag) and key in e:
                        out[j] = as_float(e[key], f"joint_limits[{name!r}][{key!r}]")
                if e.get("has_position_limits") and "min_position" in e and "max_position" in e:
                    lo[j] = as_float(e["min_position"], f"joint_limits[{name!r}]['min_position']")
                    hi[j] = as_float(e["max_position"], f"joint_limits[{name!r}]['max_position']")
        if joint_ranges is not None:
            ranges = as_array(joint_ranges, "joint_ranges")
            if ranges.shape != (p, 2):
                raise invalid(f"joint_ranges must have shape ({p}, 2) for the {p} joints {names}, got shape {ranges.shape}")
            lo, hi = ranges[:, 0].tolist(), ranges[:, 1].tolist()
        for name, value, out in (("v_max", v_max, vm), ("a_max", a_max, am), ("j_max", j_max, jm)):
            if value is not None:
                out[:] = as_vector(value, name, p, f"one value per joint: {names}")
        for name, out, where in (("v_max", vm, "the URDF's <limit velocity=...>"), ("a_max", am, "a URDF has none")):
            missing = [j for j, v in enumerate(out) if v is None]
            if missing:
                j = missing[0]
                raise invalid(f"joint {j} ({names[j]!r}) has no {name} ({where}): pass {name}=... or joint_limits=joint_limits.yaml", j)
        given = [v is not None for v in jm]
        if any(given) and not all(given):
            j = given.index(False)
            raise invalid(f"joint {j} ({names[j]!r}) has no j_max while other joints have one: give every joint's", j)
        jerk = [float(v) for v in jm if v is not None] if all(given) else None
        tool_m = _transform(tool, "tool")
        core = parsed.robot(lo, hi, vm, am, jerk, tool_m)
        spec = {
            "urdf": xml,
            "base_link": chain["base_link"],
            "tip_link": chain["tip_link"],
            "tool": tool_m,
            "a_max": am,
            "j_max": jerk,
            "v_max": vm,
            "joint_ranges": np.column_stack([lo, hi]),
        }
        return cls._wrap(core, ("from_urdf", spec))

    @classmethod
    def from_toml(cls, path: str | os.PathLike[str]) -> Robot:
        """The robot of a TOML file, the CLI's ``--robot FILE.toml`` (format in the CLI's docs):
        ``dh``, ``joint_ranges``, ``v_max``, ``a_max`` and optionally ``name``, ``convention``,
        ``j_max``, ``tool``, ``base``, ``joint_names``; or ``urdf = "FILE.urdf"`` (relative to
        the TOML file) with ``base_link``, ``tip_link``, ``tool``, ``a_max``, ``j_max``,
        ``v_max``, ``joint_ranges``, ``joint_limits``. Units mm, rad, s."""
        doc = _read_toml(path)
        here = Path(path).parent
        try:
            if "urdf" in doc:
                _known(doc, _URDF_KEYS, path)
                limits = doc.get("joint_limits")
                return cls.from_urdf(
                    here / doc["urdf"],
                    base_link=doc.get("base_link"),
                    tip_link=doc.get("tip_link"),
                    tool=doc.get("tool"),
                    a_max=doc.get("a_max"),
                    j_max=doc.get("j_max"),
                    v_max=doc.get("v_max"),
                    joint_ranges=doc.get("joint_ranges"),
                    joint_limits=here / limits if isinstance(limits, str) else limits,
                )
            _known(doc, _DH_KEYS, path)
            for key in ("dh", "joint_ranges", "v_max", "a_max"):
                if key not in doc:
                    raise invalid(f"missing key {key!r} (a robot file needs dh, joint_ranges, v_max, a_max, or urdf)")
            return cls.from_dh(
                doc["dh"],
                convention=doc.get("convention", "standard"),
                joint_ranges=doc["joint_ranges"],
                v_max=doc["v_max"],
                a_max=doc["a_max"],
                j_max=doc.get("j_max"),
                tool=doc.get("tool"),
                base=doc.get("base"),
                joint_names=doc.get("joint_names"),
            )
        except InvalidInput as exc:
            raise invalid(f"{os.fspath(path)}: {exc}", getattr(exc, "index", None)) from None

    def __reduce__(self) -> tuple[Any, ...]:
        kind, spec = self._spec
        return (_restore, (kind, spec))

    def __repr__(self) -> str:
        if self._core.is_paper_arm:
            return f"Robot.paper_arm(tool_length={self._core.tool_length}, pitch={self._core.pitch})"
        if self._core.convention is None:
            spec = self._spec[1]
            return f"Robot.from_urdf(<{self.dof} joints: {spec['base_link']} to {spec['tip_link']}>)"
        return f"Robot.from_dh(<{self.dof} joints>, convention={self._core.convention!r})"

    # --- attributes -------------------------------------------------------------------------
    @property
    def dof(self) -> int:
        return int(self._core.dof)

    @property
    def is_paper_arm(self) -> bool:
        return bool(self._core.is_paper_arm)

    @property
    def convention(self) -> str | None:
        """``"standard"`` or ``"modified"`` D-H; None for a robot from a URDF."""
        c = self._core.convention
        return None if c is None else str(c)

    @property
    def dh(self) -> np.ndarray | None:
        """(p, 4): d (mm), a (mm), alpha (rad), offset (rad); None for a robot from a URDF."""
        return self._core.dh

    @property
    def joint_names(self) -> list[str]:
        return list(self._core.joint_names)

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

        ``points`` are positions ``(N, 3)`` or poses, ``(N, 7)`` (x, y, z, qx, qy, qz, qw) or
        ``(N, 4, 4)``; one point ``(3,)``, ``(7,)`` or ``(4, 4)`` gives ``(p,)``. On a chain of 6
        or more joints a position path holds point 0's orientation.

        ``method="auto"`` uses a closed form where the robot has one (:attr:`closed_form_ik`:
        the paper's arm; a chain built like a UR, whose 8 solutions are searched for the one
        nearest the previous point's joints, then polished to ``tol``) and damped least squares
        otherwise (with null-space motion towards the previous joints on a redundant chain);
        ``"numerical"`` forces damped least squares. ``tol`` is the position tolerance (mm) and,
        for poses, the orientation tolerance (rad).

        Raises
        ------
        UnreachablePoint, JointRangeError, SingularityError
            With ``index`` the point's index.
        BranchJumpError
            A point reachable only on another branch than the previous point's (the way
            between them followed by halving until the joints would jump: a range or a
            singularity ends the branch); ``index`` and ``joint`` name where and which.
        """
        arr = as_array(points, "points")
        single = arr.ndim == 1 or arr.shape == (4, 4)
        pts, quats, rots = as_path(arr[None] if single else arr)
        if method not in ("auto", "numerical"):
            raise invalid(f'method must be "auto" or "numerical", got {method!r}')
        seed_list = None
        if seed is not None:
            s = as_array(seed, "seed")
            if s.shape != (self.dof,):
                raise invalid(f"seed must have shape ({self.dof},), got shape {s.shape}")
            seed_list = s.tolist()
        out = self._core.ik(as_points(pts), seed_list, method == "numerical", as_flag(allow_singular, "allow_singular"), as_float(tol, "tol"), as_count(max_iterations, "max_iterations", 1), quats, rots)
        return out[0] if single else out

    @property
    def closed_form_ik(self) -> str | None:
        """The closed-form IK :meth:`ik` and :func:`cobotraj.plan` use: ``"paper_arm"``,
        ``"ur"`` (six joints, axes 2-4 parallel and the last two meeting, from any D-H table or
        URDF) or ``None`` (damped least squares)."""
        return self._core.closed_form_ik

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


_DH_KEYS = {"name", "convention", "dh", "joint_ranges", "v_max", "a_max", "j_max", "tool", "base", "joint_names"}
_URDF_KEYS = {"name", "urdf", "base_link", "tip_link", "tool", "a_max", "j_max", "v_max", "joint_ranges", "joint_limits"}


def _read_toml(path: Any) -> dict[str, Any]:
    try:
        import tomllib as toml  # Python >= 3.11
    except ModuleNotFoundError:  # pragma: no cover - Python 3.10
        try:
            import tomli as toml  # type: ignore[no-redef]
        except ModuleNotFoundError:
            raise invalid("reading a TOML robot file needs Python >= 3.11 or the tomli package (pip install tomli)") from None
    try:
        with open(path, "rb") as fh:
            return dict(toml.load(fh))
    except FileNotFoundError:
        raise invalid(f"{os.fspath(path)}: no such file") from None
    except OSError as exc:
        raise invalid(f"{os.fspath(path)}: cannot read: {exc.strerror or exc}") from None
    except toml.TOMLDecodeError as exc:
        raise invalid(f"{os.fspath(path)}: not valid TOML: {exc}") from None


def _known(doc: dict[str, Any], keys: set[str], path: Any) -> None:
    unknown = sorted(set(doc) - keys)
    if unknown:
        raise invalid(f"unknown key {unknown[0]!r} (known: {', '.join(sorted(keys))})")


def _names(joint_names: Any, p: int) -> list[str] | None:
    if joint_names is None:
        return None
    if isinstance(joint_names, str) or not all(isinstance(n, str) for n in joint_names):
        raise invalid(f"joint_names must be a list of {p} str, got {joint_names!r}")
    return list(joint_names)


def _urdf_text(urdf: Any) -> str:
    """The XML of ``urdf``: itself if it is a string starting with ``<``, else a file's text."""
    if isinstance(urdf, bytes):
        urdf = urdf.decode("utf-8")
    if isinstance(urdf, str) and urdf.lstrip().startswith("<"):
        return urdf
    if not isinstance(urdf, (str, os.PathLike)):
        raise invalid(f"urdf must be the URDF's XML or a file's path, got {type(urdf).__name__}")
    try:
        return Path(urdf).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise invalid(f"urdf: {os.fspath(urdf)}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise invalid(f"urdf: {os.fspath(urdf)}: cannot read: {exc}") from None


def _joint_limits(source: Any) -> dict[str, Any]:
    """The ``joint_limits`` mapping of a MoveIt ``joint_limits.yaml`` (path or loaded dict)."""
    if isinstance(source, dict):
        doc: Any = source
    else:
        try:
            import yaml
        except ModuleNotFoundError:
            raise invalid("joint_limits: reading a YAML file needs PyYAML: pip install 'cobotraj[ros]' (or pass the loaded dict)") from None
        try:
            with open(source, encoding="utf-8") as fh:
                doc = yaml.safe_load(fh)
        except FileNotFoundError:
            raise invalid(f"joint_limits: {os.fspath(source)}: no such file") from None
        except (OSError, yaml.YAMLError) as exc:
            raise invalid(f"joint_limits: {os.fspath(source)}: not a readable YAML file: {exc}") from None
    table = doc.get("joint_limits", doc) if isinstance(doc, dict) else None
    if not isinstance(table, dict):
        raise invalid("joint_limits: expected a mapping 'joint_limits: {JOINT: {max_acceleration: ..., ...}}'")
    return table


def _restore(kind: str, spec: dict[str, Any]) -> Robot:
    return getattr(Robot, kind)(**spec)
