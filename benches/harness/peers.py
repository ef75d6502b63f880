"""Adapters: every planner of the harness behind one small interface.

An adapter ``f(path, robot, v_max, a_max, quick) -> list[Entry | Skip]``. An ``Entry`` has
- ``run()``: the work that is timed (plan, fit or parameterise; everything the peer needs to
  give a trajectory one can sample), returning the peer's own object;
- ``view(obj)``: (q, qd, qdd, duration) for the checker, q/qd/qdd callables of an array of times
  (qd/qdd may be None: the checker then differentiates q numerically).
A ``Skip`` says why a peer is absent (package missing, feature not in the open-source version),
so a missing optional dependency never breaks the run.

Same inputs for all: the input path (mm), the robot's joint limits (ranges, v_max, a_max) and the
tool limits v_max (mm/s), a_max (mm/s^2). Joint data for the peers comes from ``robot.ik`` of the
path, the same joint points cobotraj plans through.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

import cobotraj as ct


@dataclass
class Entry:
    planner: str
    variant: str
    run: Callable[[], object]
    view: Callable[[object], tuple]
    note: str = ""
    # Filled by run.py: which planner's "full job" this is comparable to.
    extra: dict = field(default_factory=dict)


@dataclass
class Skip:
    planner: str
    reason: str
    variant: str = ""


# ---------------------------------------------------------------------------- cobotraj
def cobotraj_plan(path, robot, v_max, a_max, quick):
    """ct.plan(): all stages, certification included; the baseline of every time ratio."""

    def view(tr):
        return tr.q, tr.qd, tr.qdd, tr.duration

    return [Entry("cobotraj", "plan()", lambda: ct.plan(path, robot, v_max, a_max), view,
                  "all stages, certified")]


# ---------------------------------------------------------------------------- scipy
def scipy_spline(path, robot, v_max, a_max, quick):
    """make_interp_spline(k=5) on cobotraj's own (t, q) data: the fit alone, a timing peer.

    The timing is the interesting part (it is one stage of cobotraj's pipeline, run by a mature
    library). Its trajectory is also checked: it interpolates the same timed joint points with
    zero end velocity and acceleration, but knows nothing of any limit.
    """
    try:
        from scipy.interpolate import make_interp_spline
    except ImportError as e:
        return [Skip("scipy", f"scipy missing ({e}); pip install scipy")]
    tr = ct.plan(path, robot, v_max, a_max)
    t = np.asarray(tr.planned_times, float)
    q = np.asarray(tr.q(t), float)
    z = np.zeros(q.shape[1])
    bc = ([(1, z), (2, z)], [(1, z), (2, z)])

    def view(sp):
        d1, d2 = sp.derivative(1), sp.derivative(2)
        return sp, d1, d2, float(t[-1])

    return [Entry("scipy", "make_interp_spline(k=5)", lambda: make_interp_spline(t, q, k=5, bc_type=bc),
                  view, "fit alone on cobotraj's (t, q); no limits")]


# ---------------------------------------------------------------------------- TOPP-RA
TOPPRA_GRIDS = (686, 2000, 5000, 11000)


def _path_parameter(path: np.ndarray) -> np.ndarray:
    """Normalised cumulative chord length of the tool path in [0, 1] (TOPP-RA needs s in [0, 1];
    a parameter in mm makes its solver badly scaled)."""
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))]
    return s / s[-1]


def toppra_joint(path, robot, v_max, a_max, quick):
    """TOPP-RA: time-optimal parameterisation of one joint path (a cubic spline through the IK
    joint points over s in [0, 1]) under the joint velocity and acceleration limits only, at
    several gridpoint counts; then the same with the tool speed and acceleration-norm limits
    added (``_tool_constraints``). TOPP-RA enforces its constraints at the gridpoints only; the
    checker shows what happens between them."""
    try:
        import toppra as ta
        import toppra.algorithm as algo
        import toppra.constraint as constraint
    except ImportError as e:
        return [Skip("TOPP-RA", f"toppra missing ({e}); pip install toppra")]
    ta.setup_logging("WARNING")
    q = np.asarray(robot.ik(path), float)
    ss = _path_parameter(path)
    # Points closer than 1e-9 in s would make the spline singular; cobotraj merges them too.
    keep = np.r_[True, np.diff(ss) > 1e-12]
    ss, q = ss[keep], q[keep]
    p = q.shape[1]
    vj = np.broadcast_to(np.asarray(robot.v_max, float), (p,))
    aj = np.broadcast_to(np.asarray(robot.a_max, float), (p,))
    vlim = np.c_[-vj, vj]
    alim = np.c_[-aj, aj]
    grids = TOPPRA_GRIDS[:2] if quick else TOPPRA_GRIDS
    out = []
    for tool in (False, True):
        for n in grids:
            out.append(_toppra_entry(ta, algo, constraint, robot, ss, q, vlim, alim, v_max, a_max, n, tool))
    return out


TOOL_POLYGON = 16  # sides of the polygon that stands in for the tool-acceleration disc


def _tool_constraints(constraint, robot, joint_path, vj, v_max, a_max):
    """The tool limits as TOPP-RA constraints (all exact or conservative):

    - speed: |x'(s)| sd <= v_max is a bound on sd; TOPP-RA only takes velocity bounds per
      joint, so each joint's bound at s is min(vj, |q_i'(s)| v_max / |x'(s)|), whose tightest
      joint gives exactly sd <= min(vj_i / |q_i'|, v_max / |x'|);
    - acceleration norm: x'' = J qdd + Jdot qd is a "second-order constraint" (A qdd + qd^T B qd,
      Jdot qd being quadratic in qd); the disc |a_xy| <= a_max is replaced by the inscribed
      regular polygon n_k . a <= a_max cos(pi/K) (conservative), plus |a_z| <= a_max.
    """

    def vlim_func(s):
        qs = joint_path(s, 1)
        xs = np.linalg.norm(robot.jacobian(joint_path(s)[None])[0, :3] @ qs)
        bound = np.where(np.abs(qs) > 1e-12, np.abs(qs) * v_max / max(xs, 1e-12), np.inf)
        v = np.minimum(vj, bound)
        return np.c_[-v, v]

    def inv_dyn(q, qd, qdd):
        q1 = np.asarray(q, float)[None]
        jac = robot.jacobian(q1)[0, :3]
        return jac @ qdd + robot.jdot_qdot(q1, np.asarray(qd, float)[None])[0, :3]

    k = np.arange(TOOL_POLYGON)
    th = 2 * np.pi * k / TOOL_POLYGON
    F = np.vstack([np.c_[np.cos(th), np.sin(th), np.zeros_like(th)], [[0, 0, 1], [0, 0, -1]]])
    g = np.r_[np.full(TOOL_POLYGON, a_max * np.cos(np.pi / TOOL_POLYGON)), a_max, a_max]
    return [constraint.JointVelocityConstraintVarying(vlim_func),
            constraint.SecondOrderConstraint(inv_dyn, lambda q: F, lambda q: g, dof=len(vj))]


def _toppra_entry(ta, algo, constraint, robot, ss, q, vlim, alim, v_max, a_max, n, tool):
    """One TOPP-RA run (what is timed: spline setup, constraints, solve, trajectory)."""

    def run(n=n):
        joint_path = ta.SplineInterpolator(ss, q)
        cons = [constraint.JointVelocityConstraint(vlim),
                constraint.JointAccelerationConstraint(alim)]
        if tool:
            cons += _tool_constraints(constraint, robot, joint_path, vlim[:, 1], v_max, a_max)
        inst = algo.TOPPRA(cons, joint_path, gridpoints=np.linspace(0.0, 1.0, n),
                           parametrizer="ParametrizeConstAccel")
        jt = inst.compute_trajectory(0.0, 0.0)
        if jt is None:
            raise RuntimeError(f"TOPP-RA found no parameterisation at {n} gridpoints")
        return jt

    def view(jt):
        return jt.eval, jt.evald, jt.evaldd, float(jt.duration)

    what = "joint + tool limits" if tool else "joint limits"
    return Entry("TOPP-RA", f"{what}, {n} gridpoints", run, view,
                 f"{what}; spline setup + solve + trajectory")


# ---------------------------------------------------------------------------- Ruckig
RUCKIG_JERK_FACTOR = 10.0  # joint jerk limit = 10 x joint a_max (1/s): the robot gives none


def ruckig_rest_to_rest(path, robot, v_max, a_max, quick):
    """Ruckig (community version): state-to-state only. It cannot be given the path: intermediate
    waypoints ("intermediate_positions") are a Ruckig Pro / cloud feature. What it can do is
    timed here: a time-optimal, jerk-limited rest-to-rest move from the path's first joint
    configuration to the one farthest from it (in joint space), under the joint v/a limits and a
    jerk limit it requires (RUCKIG_JERK_FACTOR x a_max, since the robot has none). The checker's
    deviation then shows that it does not follow the path."""
    try:
        import ruckig
    except ImportError as e:
        return [Skip("Ruckig", f"ruckig missing ({e}); pip install ruckig")]
    q = np.asarray(robot.ik(path), float)
    p = q.shape[1]
    far = int(np.argmax(np.linalg.norm(q - q[0], axis=1)))
    vj = np.broadcast_to(np.asarray(robot.v_max, float), (p,))
    aj = np.broadcast_to(np.asarray(robot.a_max, float), (p,))
    lo, hi = np.asarray(robot.joint_ranges, float).T

    def make_input(target):
        inp = ruckig.InputParameter(p)
        inp.current_position = q[0].tolist()
        inp.current_velocity = [0.0] * p
        inp.current_acceleration = [0.0] * p
        inp.target_position = target.tolist()
        inp.target_velocity = [0.0] * p
        inp.target_acceleration = [0.0] * p
        inp.max_velocity = vj.tolist()
        inp.max_acceleration = aj.tolist()
        inp.max_jerk = (RUCKIG_JERK_FACTOR * aj).tolist()
        inp.min_position, inp.max_position = lo.tolist(), hi.tolist()
        return inp

    def run():
        otg = ruckig.Ruckig(p)
        traj = ruckig.Trajectory(p)
        res = otg.calculate(make_input(q[far]), traj)
        if res not in (ruckig.Result.Working, ruckig.Result.Finished):
            raise RuntimeError(f"Ruckig: {res}")
        return traj

    def view(traj):
        # at_time is per time point; vectorise by a Python loop (only for the checker, untimed).
        def sampler(k):
            def f(t):
                return np.array([traj.at_time(float(ti))[k] for ti in np.atleast_1d(t)])
            return f

        return sampler(0), sampler(1), sampler(2), float(traj.duration)

    out = [Entry("Ruckig", f"rest-to-rest q[0] -> q[{far}]", run, view,
                 "state-to-state only; does not follow the path")]

    # Waypoints are not tried in the run: in the community build (ruckig 0.19.4 here) a
    # calculate() with intermediate_positions goes to Ruckig's cloud API over the network (it
    # printed "calculate trajectory via cloud API" and, offline, raised "could not reach cloud
    # API server"). A benchmark must not send data out, so this is recorded, not re-run.
    out.append(Skip("Ruckig", "waypoints (intermediate_positions) need Ruckig Pro or its cloud API; "
                    "the community build cannot follow the path offline", "through the path"))
    return out


ADAPTERS = [cobotraj_plan, scipy_spline, toppra_joint, ruckig_rest_to_rest]
