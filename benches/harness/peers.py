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

    tr = ct.plan(path, robot, v_max, a_max)
    e = Entry("cobotraj", "plan()", lambda: ct.plan(path, robot, v_max, a_max), view, "all stages, certified")
    # What made this shape's plan slow or fast: refits of the local repair, the global time scale.
    e.extra = {"repair_rounds": len(tr.repair_rounds) - 1, "time_scale": tr.time_scale}
    return [e]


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


def _toppra_problem(path, robot):
    """TOPP-RA's modules and its joint path data, or a Skip when toppra is missing: the IK joint
    points of the path over the normalised chord-length parameter s in [0, 1]."""
    try:
        import toppra as ta
        import toppra.algorithm as algo
        import toppra.constraint as constraint
    except ImportError as e:
        return Skip("TOPP-RA", f"toppra missing ({e}); pip install toppra")
    ta.setup_logging("WARNING")
    q = np.asarray(robot.ik(path), float)
    ss = _path_parameter(path)
    # Points closer than 1e-12 in s would make the spline singular; cobotraj merges them too.
    keep = np.r_[True, np.diff(ss) > 1e-12]
    return (ta, algo, constraint), ss[keep], q[keep]


def toppra_joint(path, robot, v_max, a_max, quick):
    """TOPP-RA: time-optimal parameterisation of one joint path (a cubic spline through the IK
    joint points over s in [0, 1]) under the joint velocity and acceleration limits only, at
    several gridpoint counts; then the same with the tool speed and acceleration-norm limits
    added (``_tool_constraints``). TOPP-RA enforces its constraints at the gridpoints only; the
    checker shows what happens between them."""
    prob = _toppra_problem(path, robot)
    if isinstance(prob, Skip):
        return [prob]
    grids = TOPPRA_GRIDS[:2] if quick else TOPPRA_GRIDS
    return [_toppra_entry(*prob, robot, v_max, a_max, n, tool) for tool in (False, True) for n in grids]


def toppra_at(path, robot, v_max, a_max, n, scale=1.0):
    """One joint + tool limit TOPP-RA entry at n gridpoints, every limit it is given multiplied
    by `scale` (< 1: a safety margin against the excursions between gridpoints); for the
    gridpoint search. A Skip when toppra is missing."""
    prob = _toppra_problem(path, robot)
    if isinstance(prob, Skip):
        return prob
    return _toppra_entry(*prob, robot, v_max, a_max, n, True, scale)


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


def _toppra_entry(mods, ss, q, robot, v_max, a_max, n, tool, scale=1.0):
    """One TOPP-RA run (what is timed: spline setup, constraints, solve, trajectory)."""
    ta, algo, constraint = mods
    p = q.shape[1]
    vj = scale * np.broadcast_to(np.asarray(robot.v_max, float), (p,))
    aj = scale * np.broadcast_to(np.asarray(robot.a_max, float), (p,))
    vlim, alim = np.c_[-vj, vj], np.c_[-aj, aj]

    def run():
        joint_path = ta.SplineInterpolator(ss, q)
        cons = [constraint.JointVelocityConstraint(vlim),
                constraint.JointAccelerationConstraint(alim)]
        if tool:
            cons += _tool_constraints(constraint, robot, joint_path, vj, scale * v_max, scale * a_max)
        inst = algo.TOPPRA(cons, joint_path, gridpoints=np.linspace(0.0, 1.0, n),
                           parametrizer="ParametrizeConstAccel")
        jt = inst.compute_trajectory(0.0, 0.0)
        if jt is None:
            raise RuntimeError(f"TOPP-RA found no parameterisation at {n} gridpoints")
        return jt

    def view(jt):
        return jt.eval, jt.evald, jt.evaldd, float(jt.duration)

    what = "joint + tool limits" if tool else "joint limits"
    if scale != 1.0:
        what += f" x{scale:g}"
    e = Entry("TOPP-RA", f"{what}, {n} gridpoints", run, view, f"{what}; spline setup + solve + trajectory")
    e.extra = {"gridpoints": n, "tool_limits": tool, "scale": scale}
    return e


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
        # at_time gives (q, qd, qdd) of one time point: a Python loop (only for the checker,
        # untimed), run once per array of times the checker asks all three for.
        last = {"t": None}

        def states(t):
            if last["t"] is not t:
                last["t"], last["s"] = t, np.array([traj.at_time(float(ti)) for ti in np.atleast_1d(t)])
            return last["s"]

        return (lambda t: states(t)[:, 0], lambda t: states(t)[:, 1], lambda t: states(t)[:, 2],
                float(traj.duration))

    out = [Entry("Ruckig", f"rest-to-rest q[0] -> q[{far}]", run, view,
                 "state-to-state only; does not follow the path")]

    # Waypoints are not tried in the run: in the community build (ruckig 0.19.4 here) a
    # calculate() with intermediate_positions goes to Ruckig's cloud API over the network (it
    # printed "calculate trajectory via cloud API" and, offline, raised "could not reach cloud
    # API server"). A benchmark must not send data out, so this is recorded, not re-run.
    out.append(Skip("Ruckig", "waypoints (intermediate_positions) need Ruckig Pro or its cloud API; "
                    "the community build cannot follow the path offline", "through the path"))
    return out


# ---------------------------------------------------------------------------- Robotics Toolbox
MSTRAJ_DT = 1e-3  # s: mstraj samples at a 1 kHz controller rate
# Peak accelerations of RTB's jtraj quintic blends (zero end accelerations), v = segment velocity:
# a blend between segments, position-consistent as mstraj makes it, peaks at 1.5 dv / T; the
# half-length first and last blends, which start or end at rest but cover v T, at 3.94 v / T
# (the maximum of y'' for y = 3s^5 - 8s^4 + 6s^3 on [0, 1]).
BLEND_PEAK, END_BLEND_PEAK = 1.5, 3.94


def mstraj_tacc(qv: np.ndarray, aj: np.ndarray, dt: float = MSTRAJ_DT) -> float:
    """The smallest blend time whose blends keep every joint within its acceleration limit.

    mstraj takes joint speed limits but no acceleration limit; each segment lasts at least
    2 tacc, which on a dense path (segments of 1.6 mm, a few ms at the speed limits) is always
    the binding term. With every segment at 2 tacc, segment k moves at dq_k / (2 tacc); a blend
    (time tacc) changes that by ddq / (2 tacc), peaking at 0.75 |ddq| / tacc^2, and the end
    blends (time tacc / 2) peak at 3.94 |dq| / tacc^2. Rounded up to the sample step as mstraj
    does."""
    dq = np.diff(qv, axis=0)
    need = np.maximum(BLEND_PEAK / 2 * np.abs(np.diff(dq, axis=0)).max(axis=0),
                      END_BLEND_PEAK * np.maximum(np.abs(dq[0]), np.abs(dq[-1])))
    tacc = float(np.sqrt((need / aj).max()))
    return float(np.ceil(tacc / dt) * dt)


def quintic_hermite(t: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray):
    """(q, qd, qdd) callables of time from samples of position, velocity and acceleration on a
    uniform grid t: on each step the quintic matching both ends' q, qd, qdd. mstraj's motion is
    piecewise linear and quintic (its blends are RTB's jtraj) with every piece joining at a
    sample, so this reproduces it exactly between the samples, not only at them."""
    h = float(t[1] - t[0])

    def evaluate(x, r):
        x = np.clip(np.asarray(x, float), t[0], t[-1])
        i = np.minimum(((x - t[0]) / h).astype(np.int64), len(t) - 2)
        s = ((x - t[i]) / h)[:, None]
        y0, y1 = q[i], q[i + 1]
        v0, v1 = qd[i] * h, qd[i + 1] * h
        a0, a1 = qdd[i] * h * h, qdd[i + 1] * h * h
        dy = y1 - y0
        c = [y0, v0, 0.5 * a0,
             10 * dy - 6 * v0 - 4 * v1 - 1.5 * a0 + 0.5 * a1,
             -15 * dy + 8 * v0 + 7 * v1 + 1.5 * a0 - a1,
             6 * dy - 3 * v0 - 3 * v1 - 0.5 * a0 + 0.5 * a1]
        out = np.zeros_like(y0)
        for k in range(5, r - 1, -1):  # Horner on the r-th derivative of sum c_k s^k
            falling = np.prod(np.arange(k - r + 1, k + 1)) if r else 1
            out = out * s + falling * c[k]
        return out / h**r

    return (lambda x: evaluate(x, 0)), (lambda x: evaluate(x, 1)), (lambda x: evaluate(x, 2))


def rtb_mstraj(path, robot, v_max, a_max, quick):
    """Robotics Toolbox ``mstraj`` through cobotraj's joint points (``robot.ik`` of the planned
    polyline), joint speed limits as qdmax, sampled at 1 kHz; two blend times: the smallest that
    keeps the blends within the joint accelerations (``mstraj_tacc``) and the one that gives
    cobotraj's duration (every segment at its 2 tacc minimum). It is a joint-space planner: it
    knows no tool limit and no acceleration limit, and its blends cut the via points."""
    try:
        from roboticstoolbox.tools.trajectory import mstraj
    except ImportError as e:
        return [Skip("RTB", f"roboticstoolbox-python missing ({e}); pip install roboticstoolbox-python",
                     "mstraj")]
    tr = ct.plan(path, robot, v_max, a_max)
    qv = np.asarray(robot.ik(tr.planned_points), float)
    vj = np.broadcast_to(np.asarray(robot.v_max, float), (qv.shape[1],))
    aj = np.broadcast_to(np.asarray(robot.a_max, float), (qv.shape[1],))
    tacc_a = mstraj_tacc(qv, aj)
    tacc_t = float(np.ceil(tr.duration / (2 * (len(qv) - 1)) / MSTRAJ_DT) * MSTRAJ_DT)

    def entry(tacc, why):
        def run():
            return mstraj(qv, MSTRAJ_DT, tacc, qdmax=vj)

        def view(tj):
            t = np.asarray(tj.t, float)
            return (*quintic_hermite(t, np.asarray(tj.q), np.asarray(tj.qd), np.asarray(tj.qdd)), float(t[-1]))

        e = Entry("RTB", f"mstraj, tacc {tacc * 1e3:.0f} ms ({why})", run, view,
                  "joint points of cobotraj's polyline; joint speed limits; 1 kHz samples")
        e.extra = {"tacc_s": tacc, "dt_s": MSTRAJ_DT, "via_points": len(qv)}
        return e

    same = entry(tacc_t, "cobotraj's duration")
    # --quick keeps the short one: the other lasts minutes, a long check for a smoke run.
    return [same] if quick else [entry(tacc_a, "blends within joint a_max"), same]


ADAPTERS = [cobotraj_plan, scipy_spline, toppra_joint, ruckig_rest_to_rest, rtb_mstraj]
