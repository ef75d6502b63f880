"""The planner (stages 1-6 of the pipeline) and its result, :class:`Trajectory`.

Units: mm, rad, s. Every limit of the result is certified: joint range, velocity, acceleration
and jerk exactly per polynomial span, the tool's speed, acceleration and jerk and its distance
from the path by enclosures: upper bounds over each whole span.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from . import _core
from ._convert import as_float, as_path, plan_arguments
from .errors import invalid
from .robot import Robot

__all__ = ["plan", "Trajectory", "Samples"]


class Samples(NamedTuple):
    """A trajectory sampled at a fixed rate: times (m,) s and joint states (m, p)."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    qddd: np.ndarray


def _times(t: Any) -> tuple[np.ndarray, tuple[int, ...]]:
    arr = np.asarray(t)
    if arr.dtype.kind not in "fiu":
        raise invalid(f"t must be real numbers (s), got dtype {arr.dtype}")
    return np.ascontiguousarray(arr, dtype=np.float64).reshape(-1), arr.shape


class Trajectory:
    """A certified, jerk-continuous joint trajectory: a quintic B-spline per joint.

    Build with :func:`plan`. Times are in s from the start; evaluation outside
    ``[0, duration]`` (``±inf`` included) holds the end states; a NaN time is ``InvalidInput``
    naming its index. Joint states are ``(len(t), p)`` arrays (rad,
    rad/s, rad/s², rad/s³), tool states ``(len(t), 3)`` (mm, mm/s, mm/s²); a scalar ``t`` gives
    one row without the leading axis.
    """

    __slots__ = ("_core", "robot")

    def __init__(self) -> None:
        raise TypeError("use cobotraj.plan(...)")

    @classmethod
    def _wrap(cls, core: _core.TrajectoryCore, robot: Robot) -> Trajectory:
        self = object.__new__(cls)
        self._core = core
        self.robot = robot
        return self

    # --- what it is -------------------------------------------------------------------------
    @property
    def duration(self) -> float:
        """Execution time, s."""
        return float(self._core.duration)

    @property
    def dof(self) -> int:
        return int(self._core.dof)

    @property
    def times(self) -> np.ndarray:
        """Time of every input point, s (the tool passes through the point then)."""
        return self._core.times

    @property
    def planned_times(self) -> np.ndarray:
        """Time of every planned point (distinct input points plus linear points), s."""
        return self._core.planned_times

    @property
    def planned_points(self) -> np.ndarray:
        """The points the joint splines pass through, (n, 3) mm: the planned polyline (distinct
        input points plus linear points) smoothed within half the path tolerance between its
        sharp corners (``docs/pages/tolerance.md``)."""
        return self._core.planned_points

    @property
    def corridor_points(self) -> np.ndarray:
        """The planned polyline before smoothing, on the input path, (n, 3) mm: what the path
        tolerance is certified against. Points of the input closer than ``ABSORB_SHARE`` of the
        tolerance to the one kept before them are not on it (see ``corridor_slack``)."""
        return self._core.corridor_points

    @property
    def corridor_slack(self) -> float:
        """How far (mm) ``corridor_points``' polyline may be from the input polyline, where
        input points were absorbed into a neighbour (at most ``ABSORB_SHARE`` of the tolerance;
        0 if none was). The certified deviation and ``report()["max_deviation_mm"]`` include
        it, so they bound the distance from the input polyline."""
        return float(self._core.corridor_slack)

    @property
    def lookahead_speeds(self) -> np.ndarray:
        """Tool speed at every planned point from the look-ahead (before the global scale), mm/s."""
        return self._core.lookahead_speeds

    @property
    def knots(self) -> np.ndarray:
        """The B-spline knots (n + 10,), s: the planned times, ends six-fold."""
        return self._core.knots

    @property
    def control_points(self) -> np.ndarray:
        """The B-spline control points (n + 4, p), rad."""
        return self._core.control_points

    @property
    def time_scale(self) -> float:
        """The global time scale applied after the local repair: above 1 it stretched what was
        over a limit, below 1 it compressed a fit that no limit bound (1: none)."""
        return float(self._core.time_scale)

    @property
    def repair_rounds(self) -> list[tuple[float, float, int]]:
        """(duration s, worst limit ratio, violations) of every fit, first fit included."""
        return list(self._core.rounds)

    # --- evaluation -------------------------------------------------------------------------
    def _joint(self, t: Any, r: int) -> np.ndarray:
        ts, shape = _times(t)
        out = self._core.joint_states(ts, r)[r]
        return out.reshape(shape + (self.dof,))

    def q(self, t: Any) -> np.ndarray:
        """Joint angles, rad."""
        return self._joint(t, 0)

    def qd(self, t: Any) -> np.ndarray:
        """Joint velocities, rad/s."""
        return self._joint(t, 1)

    def qdd(self, t: Any) -> np.ndarray:
        """Joint accelerations, rad/s²."""
        return self._joint(t, 2)

    def qddd(self, t: Any) -> np.ndarray:
        """Joint jerks, rad/s³."""
        return self._joint(t, 3)

    def _tool(self, t: Any, k: int) -> np.ndarray:
        ts, shape = _times(t)
        return self._core.tool_states(ts)[k].reshape(shape + (3,))

    def tool_position(self, t: Any) -> np.ndarray:
        """Tool position (FK of q(t)), mm."""
        return self._tool(t, 0)

    def tool_velocity(self, t: Any) -> np.ndarray:
        """Tool velocity ``J qd``, mm/s."""
        return self._tool(t, 1)

    def tool_acceleration(self, t: Any) -> np.ndarray:
        """Tool acceleration ``J qdd + Jdot qd``, mm/s²."""
        return self._tool(t, 2)

    def sample(self, rate_hz: float = 1000.0) -> Samples:
        """The trajectory sampled at ``rate_hz`` from 0 to ``duration`` (both included)."""
        n = self._sample_count(rate_hz)
        t = np.linspace(0.0, self.duration, n + 1)
        q, qd, qdd, qddd = self._core.joint_states(t, 3)
        return Samples(t, q, qd, qdd, qddd)

    def _sample_count(self, rate_hz: Any) -> int:
        """Intervals of sampling ``duration`` at ``rate_hz``, refused beyond the core's
        ``MAX_REPORT_SAMPLES`` (10⁸: past it the arrays pass 10 GB)."""
        rate = as_float(rate_hz, "rate_hz")
        if not (np.isfinite(rate) and rate > 0):
            raise invalid(f"rate_hz must be a finite number > 0, got {rate_hz!r}")
        n = max(1.0, np.ceil(self.duration * rate))
        if n > _core.MAX_REPORT_SAMPLES:
            gb = n * 8 * (1 + 4 * self.dof) / 1e9
            raise invalid(f"sampling {self.duration:.6g} s at {rate:.6g} Hz would take {n:.3g} samples ({gb:.3g} GB), more than {_core.MAX_REPORT_SAMPLES:.0e}")
        return int(n)

    # --- checks and figures -----------------------------------------------------------------
    def report(self, rate_hz: float = 1000.0) -> dict[str, Any]:
        """The paper's figures (execution time, mean tool acceleration, time above 0.5 and 0.8
        ``a_max``; sampled at ``rate_hz``), the largest ratio of every limit and where it is
        (``limit_ratios``; ``binding``: span, joint, time, and ``method``: ``"exact"`` for the
        joint limits, from the roots of the span polynomials, ``"enclosed"`` for the tool limits,
        an upper bound over each whole span plus ``enclosure_rounding`` of the limit for
        floating-point rounding), the largest deviation of the tool from
        the input polyline, and how the trajectory was obtained (repair rounds, time scale).
        An unpickled trajectory certifies itself on its first report (the certificate is never
        read from a pickle)."""
        self._sample_count(rate_hz)
        return dict(self._core.report(as_float(rate_hz, "rate_hz")))

    def to_joint_trajectory(self, rate_hz: float = 100.0, frame_id: str = "") -> dict[str, Any]:
        """The trajectory as the fields of ROS 2's ``trajectory_msgs/msg/JointTrajectory``, the
        message a joint trajectory controller takes: ``header``, ``joint_names`` (the robot's:
        a URDF's, or ``Robot.from_dh(joint_names=...)``), and ``points`` sampled at ``rate_hz``
        from 0 to ``duration`` (both included), each with ``positions`` (rad), ``velocities``
        (rad/s), ``accelerations`` (rad/s²), ``effort`` (empty) and ``time_from_start``
        (``sec``, ``nanosec``). Plain lists and ints: ``json``, ``yaml`` and
        ``cobotraj.ros.write_bag`` (MCAP) take it as is."""
        from .ros import joint_trajectory

        return joint_trajectory(self, rate_hz, frame_id)

    def verify(self, density_hz: float | None = None) -> dict[str, Any]:
        """Run the certification again on the final trajectory: ``ok``, ``limit_ratios``,
        ``binding`` (as in :meth:`report`), ``enclosure_rounding`` and the number of violations
        (0 for a planned trajectory).

        With ``density_hz`` (Hz) it also samples the tool at that rate, independently of the
        enclosures (forward kinematics and the Jacobian at every sample, the tool jerk as the
        central difference of that acceleration at ±1 µs), and adds ``sampled``: the rate and
        the largest sampled ratio of every tool limit, each at most its certified ratio."""
        out = dict(self._core.verify())
        if density_hz is not None:
            out["sampled"] = self._sampled_tool_ratios(density_hz)
        return out

    def _sampled_tool_ratios(self, rate_hz: Any) -> dict[str, Any]:
        n = self._sample_count(rate_hz)
        v_max, a_max, j_max, tolerance = self._core.tool_limits
        rep = self._core.report(as_float(rate_hz, "rate_hz"))
        ratios = {"tool_speed": rep["peak_tool_speed_mm_s"] / v_max, "tool_acceleration": rep["peak_tool_acceleration_mm_s2"] / a_max}
        if j_max is not None:
            t_end, h, jerk = self.duration, 1e-6, 0.0
            # In chunks of 65,536 samples, so that memory stays small at any rate.
            for k0 in range(0, n + 1, 65536):
                chunk = t_end * np.arange(k0, min(n + 1, k0 + 65536)) / n
                plus, minus = np.minimum(chunk + h, t_end), np.maximum(chunk - h, 0.0)
                d = self._core.tool_states(plus)[2] - self._core.tool_states(minus)[2]
                jerk = max(jerk, float(np.max(np.linalg.norm(d, axis=1) / (plus - minus))))
            ratios["tool_jerk"] = jerk / j_max
        if tolerance is not None:
            ratios["path_deviation"] = rep["max_deviation_mm"] / tolerance
        return {"rate_hz": float(rate_hz), "limit_ratios": ratios}

    def to_scipy(self) -> Any:
        """The trajectory as a ``scipy.interpolate.BSpline`` of degree 5 (scipy extrapolates
        outside ``[0, duration]`` where this class holds the end states)."""
        try:
            from scipy.interpolate import BSpline
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise ImportError("to_scipy() needs scipy: pip install scipy") from exc
        return BSpline(self.knots, self.control_points, 5, extrapolate=False)

    def __reduce__(self) -> tuple[Any, ...]:
        c = self._core
        parts = (
            self.robot,
            c.knots,
            c.control_points,
            c.tool_limits,
            c.joint_j_max,
            c.planned_points,
            c.input_to_planned,
            c.lookahead_speeds.tolist(),
            c.time_scale,
            c.rounds,
            c.joint_bound_segments,
            c.corridor_points,
            c.orientation_limits,
            c.corridor_orientations,
            c.corridor_slack,
        )
        return (_restore, parts)

    def __repr__(self) -> str:
        return f"<cobotraj.Trajectory: {self.dof} joints, {len(self.planned_times)} points, {self.duration:.4f} s>"


def _restore(robot: Robot, knots, cps, tool_limits, jj, pts, i2p, speeds, scale, rounds, jb, corridor, orientation_limits=(None, None, None), orientations=None, corridor_slack=0.0) -> Trajectory:
    core = _core.trajectory_from_parts(robot._core, list(knots), cps, tool_limits, jj, pts, list(i2p), speeds, scale, rounds, jb, corridor, tuple(orientation_limits), orientations, corridor_slack)
    return Trajectory._wrap(core, robot)


def plan(
    points: Any,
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
    q_start: Any = None,
    w_max: float | None = None,
    alpha_max: float | None = None,
    orientation_tolerance: float = _core.DEFAULT_ORIENTATION_TOLERANCE_RAD,
) -> Trajectory:
    """Plan a certified, jerk-continuous trajectory of the tool through ``points``.

    Parameters
    ----------
    points : array_like, shape (N, 3), (N, 7) or (N, 4, 4)
        The tool path: positions (mm), or poses: ``x, y, z, qx, qy, qz, qw`` (mm, then a unit
        quaternion, scalar last as in ROS and scipy; normalised if its norm is within 1e-6 of
        1, refused beyond) or homogeneous 4 x 4 matrices (translation in mm). Between two
        points the orientation turns on the geodesic (slerp) in proportion to the distance
        along the segment; ``q`` and ``-q`` are one orientation, and the nearer sign is taken
        so that the tool never turns the long way. Consecutive points closer than 1e-6 mm are
        merged (with another orientation they are refused: a turn in place has no path to be
        timed along). With positions only, a 6- or 7-joint arm holds point 0's orientation
        (its IK from ``q_start``) along the whole path; the paper's arm holds its pitch, and
        a pose path on it must ask for the orientation it takes.
    robot : Robot
        The arm; its joint limits (range, velocity, acceleration, jerk if given) are certified.
    v_max, a_max : float
        Tool speed (mm/s) and acceleration-norm (mm/s²) limits.
    j_max : float, optional
        Tool jerk-norm limit, mm/s³.
    joint_j_max : float or array_like (p,), optional
        Joint jerk limits, rad/s³ (default: the robot's, if any).
    l_step : float, optional
        Subdivide longer segments into linear points every ``l_step`` mm.
    tolerance : float
        Path tolerance, mm (default 0.1, from 1e-4 to 1e3): the largest distance of the tool
        from the polyline through ``points``, certified like the other limits
        (``report()["limit_ratios"]["path_deviation"]``). Half of it (``SMOOTH_SHARE``)
        smooths the planned points between corners of 60° or more, which stay, so the tool
        passes every other input point within ``SMOOTH_SHARE * tolerance``; the rest is kept
        by short pieces next to the vertices, not by slowing down: a small tolerance makes the
        tool turn tightly at every vertex, and slower there (docs/pages/tolerance.md).
    profile : {"paper", "jerk_limited"}
        The shape of every speed change: ``"paper"`` (default) the paper's cubic ramps
        (Tab. 1-2, average 2/3 ``a_max``); ``"jerk_limited"`` the seven-phase S-curve under
        ``j_max`` (which it requires): trapezoidal acceleration up to the limits
        (docs/pages/timing.md).
    max_repair_rounds : int
        Refits of the local repair before the global time scale (default ``MAX_REPAIR_ROUNDS``, 2).
    allow_singular : bool
        Plan through points near a singularity instead of raising ``SingularityError``.
    q_start : array_like, shape (p,), optional
        The robot's joints at the start (rad), e.g. its current ones. Point 0's IK starts from
        them, so the plan keeps their branch (elbow, wrist) and starts at them when they put the
        tool on point 0 (``points[0] = robot.fk(q_start)``); a point 0 farther than ``tolerance``
        from where they put the tool is :class:`InvalidInput` saying by how much. Default: zeros
        clamped into the ranges. On a pose path point 0's orientation must also be within
        ``orientation_tolerance`` of theirs.
    w_max, alpha_max : float, optional
        Tool angular speed (rad/s) and angular acceleration (rad/s²) limits, norms of the
        angular velocity and its derivative; certified, and timed like a joint's limits.
    orientation_tolerance : float
        Orientation tolerance, rad (default 1e-3, from 1e-6 to 1.6): the largest angle between
        the tool's orientation and the path's (on a pose path) or the held one (a 6- or 7-joint
        arm on positions), certified (``report()["limit_ratios"]["orientation_deviation"]``)
        and met like ``tolerance`` by shorter pieces.

    Raises
    ------
    InvalidInput, UnreachablePoint, JointRangeError, SingularityError, BranchJumpError
        With ``index`` the input point's index.
    """
    pts, quats, rots = as_path(points)
    core, pts, options = plan_arguments(
        robot, v_max, a_max, j_max, joint_j_max, l_step, tolerance, profile, max_repair_rounds, allow_singular,
        points=pts, q_start=q_start, w_max=w_max, alpha_max=alpha_max, orientation_tolerance=orientation_tolerance,
    )
    return Trajectory._wrap(_core.plan(pts, core, options, quats, rots), robot)
