"""Hypothesis over the whole Python API with hostile arguments: NaN, ±inf, 1e300, subnormals,
-0.0, huge and tiny segments, wrong dtypes (int, bool, object, complex, str), wrong shapes,
non-contiguous, Fortran-ordered and read-only arrays, huge ints, non-numbers.

The contract: a call either returns only finite numbers or raises a PlanningError (never an
InternalError, which is a caught panic) whose message is not empty; no TypeError,
OverflowError, ValueError of numpy's, no crash. The findings F1-F11 of the first runs (huge
coordinates, subnormal limits, unbounded l_step / report / spiral sizes, overflowing kinematics
and fits, the native classes' conversions, a huge v_max) are fixed; each keeps its regression
test below, and the strategies were widened to the inputs that found them.
"""

from __future__ import annotations

import math
import os
import resource
import subprocess
import sys
import warnings
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import cobotraj as ct

ARM = ct.Robot.paper_arm(60.0)
PATH = np.array([[300.0, 0.0, 0.0], [320.0, 0.0, 0.0], [320.0, 20.0, 0.0]])
TRAJ = ct.plan(PATH, ARM, 200.0, 100.0)
SPLINE = ct.fit_quintic(np.arange(6.0), np.arange(6.0) ** 2)
CART = ct.cartesian_plan(PATH, 200.0, 100.0)

# A third of the profile's examples per test (ci: 66; thorough: 1666): there are eight of them.
FUZZ = settings(deadline=None, max_examples=max(20, settings().max_examples // 3),
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])  # fmt: skip

SPECIALS = [math.nan, math.inf, -math.inf, 0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308, 1e300, -1e300, 1e-300]


def finite_or_planning_error(fn, *args, **kwargs) -> Any:
    """Call fn; the result (or the PlanningError raised) must keep the contract. Other
    exceptions propagate and fail the test."""
    try:
        out = fn(*args, **kwargs)
    except ct.InternalError as exc:  # a caught panic is a bug, not an answer
        pytest.fail(f"InternalError from {getattr(fn, '__name__', fn)}: {exc}")
    except ct.PlanningError as exc:
        assert str(exc).strip(), f"{type(exc).__name__} without a message"
        return exc
    assert_finite(out)
    return out


def assert_finite(x: Any, where: str = "result") -> None:
    if isinstance(x, np.ndarray):
        if x.dtype.kind in "fc":
            assert np.all(np.isfinite(x)), f"non-finite values in {where}"
    elif isinstance(x, (float, np.floating)):
        assert math.isfinite(x), f"non-finite {where}: {x}"
    elif isinstance(x, dict):
        for k, v in x.items():
            assert_finite(v, f"{where}[{k!r}]")
    elif isinstance(x, (tuple, list)):
        for k, v in enumerate(x):
            assert_finite(v, f"{where}[{k}]")
    elif isinstance(x, ct.Trajectory):
        for name in ("duration", "knots", "control_points", "times", "planned_times", "planned_points", "lookahead_speeds"):
            assert_finite(getattr(x, name), f"trajectory.{name}")
        assert_finite(x.report(100.0), "trajectory.report()")
    elif isinstance(x, ct.CartesianPlan):
        for name in ("duration", "speeds", "times", "distances"):
            assert_finite(getattr(x, name), f"plan.{name}")
    elif isinstance(x, ct.Spline):
        assert_finite(x.knots, "spline.knots")
        assert_finite(x.control_points, "spline.control_points")


# --- strategies ---------------------------------------------------------------------------
# Each argument is valid most of the time and hostile otherwise, so that calls get past the
# first check often enough to exercise the maths and check what it returns.
def floats(max_abs: float = math.inf) -> st.SearchStrategy[float]:
    """Any float64 up to max_abs in magnitude (NaN and ±inf always possible), the awkward ones
    (-0.0, subnormals, 1e300) often."""
    specials = [x for x in SPECIALS if not math.isfinite(x) or abs(x) <= max_abs]
    finite = st.floats(-max_abs, max_abs, allow_subnormal=True) if math.isfinite(max_abs) else st.floats()
    return st.one_of(st.sampled_from(specials), finite)


def positive(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(math.log10(lo), math.log10(hi)).map(lambda e: 10.0**e)


def mostly(valid: st.SearchStrategy[Any], hostile: st.SearchStrategy[Any], percent_valid: int = 90) -> st.SearchStrategy[Any]:
    return st.integers(0, 99).flatmap(lambda k: valid if k < percent_valid else hostile)


def scalars(valid: st.SearchStrategy[Any]) -> st.SearchStrategy[Any]:
    """A scalar argument: mostly `valid`, else something wrong (non-finite, zero, negative,
    a huge int, bool, None, str, complex, an array) or a valid value as another type."""
    hostile = st.one_of(
        st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, -1.0, -5e-324, 10**400, -(10**400), True, None,
                         "200", 1 + 2j, b"1", [200.0], object()]),  # fmt: skip
        valid.filter(lambda v: abs(v) < 3e38).map(np.float32),
        st.builds(np.array, valid),
        st.integers(-(2**70), 2**70),
    )
    return mostly(valid, hostile)


def at_most(limit: float):
    """A filter: keep values that are not numbers above limit (huge ints included)."""

    def keep(x: Any) -> bool:
        try:
            return not float(np.asarray(x, dtype=np.float64)) > limit
        except (TypeError, ValueError, OverflowError):
            return True

    return keep


def counts(lo: int) -> st.SearchStrategy[Any]:
    return mostly(st.integers(lo, lo + 5), st.sampled_from([lo - 1, -1, 2**64, 10**30, 2.0, 2.5, "3", None, True, np.int8(lo)]))


# Same values, other memory layout or integer/float width: must work.
HARMLESS = ["float32", "int64", "noncontig", "fortran", "readonly", "list"]
# Wrong dtype or shape: must be refused.
WRONG = ["bool", "complex", "object", "str", "ragged", "transpose", "extra_axis", "drop_column", "empty"]


def relayout(arr: np.ndarray, how: str) -> Any:
    """The same data as another dtype, memory layout or (wrong) shape."""
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        if how == "float32":
            return arr.astype(np.float32)
        if how == "int64":
            return np.nan_to_num(arr, posinf=0, neginf=0).clip(-1e18, 1e18).astype(np.int64)
        if how in ("bool", "complex", "object", "str"):
            return arr.astype({"bool": bool, "complex": complex, "object": object, "str": str}[how])
        if how == "noncontig":
            return np.repeat(arr, 2, axis=-1)[..., ::2]
        if how == "fortran":
            return np.asfortranarray(arr)
        if how == "readonly":
            out = arr.copy()
            out.setflags(write=False)
            return out
        if how == "list":
            return arr.tolist()
        if how == "ragged" and arr.ndim == 2 and len(arr) > 1:
            return [list(r) for r in arr[:-1]] + [list(arr[-1][:-1])]
        if how == "transpose":
            return arr.T
        if how == "extra_axis":
            return arr[..., None]
        if how == "drop_column" and arr.ndim == 2:
            return arr[:, :-1]
        if how == "empty":
            return arr[:0]
    return arr


@st.composite
def spoil(draw: st.DrawFn, arr: np.ndarray, max_abs: float) -> Any:
    """arr, often with 1-3 entries replaced by awkward floats up to max_abs, often relaid out
    harmlessly, at times relaid out wrongly."""
    arr = np.array(arr, dtype=np.float64)
    if arr.size and draw(st.integers(0, 99)) < 20:
        flat = arr.reshape(-1)
        for _ in range(draw(st.integers(1, 3))):
            flat[draw(st.integers(0, arr.size - 1))] = draw(floats(max_abs))
    k = draw(st.integers(0, 99))
    return relayout(arr, draw(st.sampled_from(HARMLESS if k < 20 else WRONG)) if k < 28 else "as_is")


def arrays(shape: tuple[int, ...], typical: float = 10.0, max_abs: float = math.inf, lo: float | None = None) -> st.SearchStrategy[Any]:
    """An array of `shape` with finite entries in [lo, typical] (lo default -typical), spoiled."""
    elems = st.floats(-typical, typical, allow_subnormal=True) if lo is None else st.floats(lo, typical)
    n = math.prod(shape)
    return st.lists(elems, min_size=n, max_size=n).flatmap(lambda v: spoil(np.array(v, dtype=np.float64).reshape(shape), max_abs))


@st.composite
def paths(draw: st.DrawFn, max_abs: float = 1e4) -> Any:
    """A tool path (mm) in front of the arm: 0-12 points, steps from 1e-9 mm to 100 mm, repeats
    and 180° reversals, then spoiled (awkward floats up to max_abs, layouts, shapes)."""
    n = draw(mostly(st.integers(2, 12), st.integers(0, 1)))
    pts = [np.array([330.0, 0.0, draw(st.sampled_from([0.0, -0.0, 50.0]))])]
    for _ in range(max(0, n - 1)):
        kind = draw(st.sampled_from(["step", "step", "repeat", "reverse"]))
        if kind == "repeat":
            pts.append(pts[-1].copy())
        elif kind == "reverse" and len(pts) > 1:
            pts.append(pts[-2].copy())
        else:
            d = np.array(draw(st.lists(st.floats(-1, 1), min_size=3, max_size=3)))
            d = d / np.linalg.norm(d) if np.linalg.norm(d) > 1e-6 else np.array([1.0, 0.0, 0.0])
            pts.append(pts[-1] + 10 ** draw(st.floats(-9, 2)) * d)
    return draw(spoil(np.array(pts[:n]).reshape(n, 3), max_abs))


@st.composite
def rigid_transforms(draw: st.DrawFn) -> np.ndarray:
    a, b, c = (draw(st.floats(-np.pi, np.pi)) for _ in range(3))
    rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    rx = np.array([[1, 0, 0], [0, np.cos(c), -np.sin(c)], [0, np.sin(c), np.cos(c)]])
    out = np.eye(4)
    out[:3, :3], out[:3, 3] = rz @ ry @ rx, draw(st.lists(st.floats(-100, 100), min_size=3, max_size=3))
    return out


# Limits the planner takes without trouble; tiny positive limits are F2.
TOOL_LIMIT = scalars(positive(1.0, 1e12))


def no_tiny_positive(x: Any) -> bool:
    """No entry in (0, 1e-3): such limits are F2."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # complex -> float
            a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        return True
    return not np.any((a > 0) & (a < 1e-3))


JOINT_JERK = arrays((4,), 1e6, 1e6, lo=1.0).filter(no_tiny_positive)


# --- the pipeline ---------------------------------------------------------------------------
@FUZZ
@given(paths(), TOOL_LIMIT, TOOL_LIMIT, st.one_of(st.none(), TOOL_LIMIT),
       st.one_of(st.none(), scalars(positive(1.0, 1e6)), JOINT_JERK),
       st.one_of(st.none(), scalars(positive(0.5, 1e3))), counts(0), st.sampled_from([False, True, "no", 0]))  # fmt: skip
def test_plan(points, v_max, a_max, j_max, joint_j_max, l_step, rounds, allow_singular):
    out = finite_or_planning_error(ct.plan, points, ARM, v_max, a_max, j_max=j_max, joint_j_max=joint_j_max,
                                   l_step=l_step, max_repair_rounds=rounds, allow_singular=allow_singular)  # fmt: skip
    if isinstance(out, ct.Trajectory):
        assert out.verify()["ok"]


@FUZZ
@given(st.lists(paths(), max_size=4), TOOL_LIMIT, st.one_of(st.none(), counts(1)))
def test_plan_batch(batch, v_max, threads):
    out = finite_or_planning_error(ct.plan_batch, batch, ARM, v_max, 100.0, threads=threads, errors="return")
    if isinstance(out, list):
        assert len(out) == len(batch)
        for r in out:
            assert isinstance(r, (ct.Trajectory, ct.PlanningError)) and not isinstance(r, ct.InternalError), r
            if isinstance(r, ct.PlanningError):
                assert str(r) and isinstance(r.path_index, int)
            else:
                assert_finite(r)


@FUZZ
# v_max / a_max up to 1e14 s (F11, fixed: past about 1e9 s the ACC/DEC profile's duration was inf).
@given(paths(max_abs=1e300), scalars(positive(1e-3, 1e12)), scalars(positive(1e-2, 1e12)),
       st.one_of(st.none(), scalars(positive(0.5, 1e3))), mostly(st.sampled_from(["two_pass", "iterative"]), st.sampled_from(["fast", 1, None])),
       st.one_of(st.just(0.0), scalars(positive(1e-3, 1e3))), st.just(0.0))  # fmt: skip
def test_lookahead_and_cartesian_plan(points, v_max, a_max, l_step, method, v_start, v_end):
    kw = dict(method=method, l_step=l_step, v_start=v_start, v_end=v_end)
    finite_or_planning_error(ct.lookahead, points, v_max, a_max, **kw)
    plan = finite_or_planning_error(ct.cartesian_plan, points, v_max, a_max, **kw)
    if isinstance(plan, ct.CartesianPlan):
        t = np.linspace(-1.0, plan.duration + 1.0, 7)
        for f in (plan.position, plan.speed, plan.acceleration, plan.jerk, plan.distance):
            finite_or_planning_error(f, t)
        finite_or_planning_error(plan.profile, 0)


REAL_LAYOUTS = ["as_is", *HARMLESS]


@FUZZ
@given(st.integers(0, 10), st.integers(1, 3), st.data())
def test_fit_quintic_and_spline_evaluation(n, p, data):
    steps = np.array(data.draw(st.lists(positive(1e-9, 1e3), min_size=n, max_size=n)))
    # Increasing times mostly, or the fit is rarely reached.
    t = data.draw(mostly(st.just(np.cumsum(steps)).flatmap(lambda v: spoil(v, 1e300)), arrays((n,), 1e3, 1e300)))
    # Values and end conditions up to 1e300 (F10, fixed: a fit whose derivatives overflow is refused).
    q = data.draw(arrays((n, p), 1e3, 1e300))
    ends = {k: data.draw(st.one_of(scalars(st.floats(-10, 10)), arrays((p,), 10.0, 1e300))) for k in ("v0", "a0", "v1", "a1")}
    spline = finite_or_planning_error(ct.fit_quintic, t, q, **ends)
    if isinstance(spline, ct.Spline):
        # Real-valued times here; other types are test_native_classes_reject_wrong_types_with_planning_error's.
        ts = relayout(np.array(data.draw(st.lists(floats(1e300), max_size=5))), data.draw(st.sampled_from(REAL_LAYOUTS)))
        for nu in range(6):
            finite_or_planning_error(spline, ts, nu)
        finite_or_planning_error(spline.derivatives, ts, data.draw(st.integers(-1, 7)))


# --- the robot ----------------------------------------------------------------------------
@FUZZ
@given(st.data())
def test_robot_kinematics(data):
    q = data.draw(arrays((3, 4), 4.0, math.inf))
    finite_or_planning_error(ARM.fk, q)
    finite_or_planning_error(ARM.fk_pose, q)
    finite_or_planning_error(ARM.jacobian, q)
    finite_or_planning_error(ARM.condition_number, q)
    # Joint rates up to 1e300 rad/s (F7, fixed: an overflowing product is InvalidInput).
    qd, qdd = data.draw(arrays((3, 4), 10.0, 1e300)), data.draw(arrays((3, 4), 10.0, 1e300))
    finite_or_planning_error(ARM.jdot_qdot, q, qd)
    finite_or_planning_error(ARM.tool_velocity, q, qd)
    finite_or_planning_error(ARM.tool_acceleration, q, qd, qdd)
    finite_or_planning_error(ARM.joint_velocities, q, data.draw(arrays((3, 3), 1e3, 1e100)), allow_singular=data.draw(st.booleans()))


@FUZZ
@given(paths(max_abs=1e300), st.one_of(st.none(), arrays((4,), 3.0)), mostly(st.sampled_from(["auto", "numerical"]), st.sampled_from(["closed", 3])),
       scalars(positive(1e-12, 1.0)), counts(1))  # fmt: skip
def test_robot_ik(points, seed, method, tol, iterations):
    finite_or_planning_error(ARM.ik, points, seed=seed, method=method, tol=tol, max_iterations=iterations)


@FUZZ
@given(scalars(positive(1e-3, 1e300)), scalars(st.floats(-10, 10)), st.integers(1, 4), st.data())
def test_robot_constructors(tool_length, pitch, p, data):
    arm = finite_or_planning_error(ct.Robot.paper_arm, tool_length, pitch)
    if isinstance(arm, ct.Robot):
        finite_or_planning_error(arm.fk, np.zeros(4))
    dh = data.draw(arrays((p, 4), 300.0, 1e6))
    ranges = data.draw(mostly(st.just(np.tile([-2.0, 2.0], (p, 1))).flatmap(lambda r: spoil(r, 1e300)), arrays((p, 2), 10.0)))
    kw = dict(joint_ranges=ranges, v_max=data.draw(scalars(positive(0.1, 10.0))), a_max=data.draw(arrays((p,), 1e3, lo=1e-3)),
              j_max=data.draw(st.one_of(st.none(), scalars(positive(1.0, 1e3)))),
              convention=data.draw(mostly(st.sampled_from(["standard", "modified"]), st.sampled_from(["dh", 0]), 90)),
              tool=data.draw(st.one_of(st.none(), rigid_transforms(), rigid_transforms().flatmap(lambda m: spoil(m, 1e300)))))  # fmt: skip
    robot = finite_or_planning_error(ct.Robot.from_dh, dh, **kw)
    if isinstance(robot, ct.Robot):
        finite_or_planning_error(robot.fk, np.zeros(robot.dof))
        finite_or_planning_error(robot.ik, robot.fk(np.full(robot.dof, 0.1)), method="numerical")


# --- trajectory evaluation --------------------------------------------------------------------
@FUZZ
@given(st.data())
def test_trajectory_evaluation(data):
    t = data.draw(st.one_of(arrays((5,), 3.0), floats(), st.sampled_from([None, "1.0", 1j, True, [0.5, "x"]])))
    for f in (TRAJ.q, TRAJ.qd, TRAJ.qdd, TRAJ.qddd, TRAJ.tool_position, TRAJ.tool_velocity, TRAJ.tool_acceleration):
        finite_or_planning_error(f, t)
    # Rates past 1e6 Hz make the report sample without bound: F5.
    finite_or_planning_error(TRAJ.report, data.draw(scalars(positive(1e-3, 1e6)).filter(at_most(1e6))))
    # sample() refuses more than 1e8 samples; between 1e5 Hz and that it would take gigabytes.
    finite_or_planning_error(TRAJ.sample, data.draw(scalars(st.one_of(positive(1e-3, 1e5), positive(1e9, 1e300)))))


# --- known failures of the core (see the note); each pinned by its reproducer ------------------
@pytest.mark.parametrize("scale", [1e20, 1e300])
def test_huge_coordinates_are_invalid_input_not_a_panic(scale):
    with pytest.raises(ct.PlanningError) as info:
        ct.plan(PATH * scale, ARM, 200.0, 100.0)
    assert not isinstance(info.value, ct.InternalError), info.value


@pytest.mark.parametrize(
    "kw",
    [
        dict(v_max=5e-324, a_max=100.0),
        dict(v_max=200.0, a_max=5e-324),
        dict(v_max=1e-300, a_max=1e-300),
        dict(v_max=200.0, a_max=100.0, j_max=5e-324),
        dict(v_max=1.0, a_max=1.0, joint_j_max=[1.0, 5e-324, 1.0, 1.0]),
    ],
)
def test_tiny_positive_limits_are_invalid_input_not_internal(kw):
    with pytest.raises(ct.PlanningError) as info:
        ct.plan(PATH, ARM, **kw)
    assert not isinstance(info.value, ct.InternalError), info.value


def run_guarded(code: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    """Run code in a child with its address space capped at 2 GB, so that an unbounded
    allocation fails there fast instead of exhausting the machine."""

    def cap():
        resource.setrlimit(resource.RLIMIT_AS, (2 * 2**30, 2 * 2**30))

    prog = "import numpy as np, cobotraj as ct\nARM = ct.Robot.paper_arm(60.0)\nP = np.array([[300.0, 0, 0], [320, 0, 0], [320, 20, 0]])\n"
    prog += f"try:\n    {code}\nexcept ct.PlanningError as e:\n    assert not isinstance(e, ct.InternalError), e\n    print('PlanningError:', e)\n"
    env = {**os.environ, "RUST_BACKTRACE": "0"}
    try:
        return subprocess.run([sys.executable, "-c", prog], capture_output=True, text=True, timeout=timeout, preexec_fn=cap, env=env)
    except subprocess.TimeoutExpired:
        pytest.fail(f"{code} still running after {timeout} s")


@pytest.mark.parametrize(
    "code",
    [
        "ct.plan(P, ARM, 200.0, 100.0, l_step=1e-6)",  # F3, fixed: l_step >= 1e-3 mm
        "ct.plan(P * 1e9, ARM, 200.0, 100.0)",  # F1/F4, fixed: the envelope is checked before any maths
        "ct.plan(np.vstack([P, [1e12, 0, 0]]), ARM, 200.0, 100.0)",  # F4, fixed
        "ct.plan(P, ARM, 200.0, 100.0).report(1e9)",  # F5, fixed: the report's sampling is bounded
        "ct.spiral_path(10**12)",  # F6, fixed: 24 TB refused
        "ct.cartesian_plan(P, 200.0, 100.0, l_step=1e-6).linear_points()",  # F3, fixed
    ],
)
def test_unbounded_work_is_refused_not_a_crash(code):
    out = run_guarded(code, timeout=5.0)
    assert out.returncode == 0, f"exit {out.returncode}: {out.stderr[-500:]}"


def test_huge_joint_rates_do_not_give_inf():
    # F7, fixed: an overflowing result is InvalidInput naming the state.
    for f, args in ((ARM.tool_acceleration, (np.full(4, 1e300), np.zeros(4))), (ARM.jdot_qdot, (np.full(4, 1e300),)), (ARM.tool_velocity, (np.full(4, 1e308),))):
        with pytest.raises(ct.InvalidInput, match="overflows") as info:
            f(np.zeros((2, 4)), *(np.vstack([np.zeros(4), a]) for a in args))
        assert info.value.index == 1


@pytest.mark.parametrize("limits", [(5e-324, 5e-324)])
def test_cartesian_plan_tiny_limits_finite_or_refused(limits):
    finite_or_planning_error(ct.cartesian_plan, PATH, *limits)


def test_fit_whose_derivatives_overflow_is_refused():
    t = np.array([1, 2, 3, 4, 5, 6, 7, 8, 8.001])
    spline = finite_or_planning_error(ct.fit_quintic, t, np.zeros((9, 3)), a1=np.array([1e300, 0.0, 0.0]))
    if isinstance(spline, ct.Spline):
        finite_or_planning_error(spline, np.array([8.0005]), 5)


@pytest.mark.parametrize("v_max", [1e10, 1e12])
def test_profile_with_a_huge_speed_limit_is_finite(v_max):
    profile = ct.Profile(1.0, 0.0, 0.0, v_max, 1.0)
    assert math.isfinite(profile.duration) and min(profile.phases) >= 0.0, profile.phases
    # Beyond the planner's numeric envelope (v_max <= 1e6 mm/s): refused, or finite times.
    finite_or_planning_error(ct.cartesian_plan, PATH, v_max, 1.0)


NATIVE_WRONG_TYPES = {
    "Spline('a')": lambda: SPLINE("a"),
    "Spline(1j)": lambda: SPLINE(1j),
    "Spline(t, nu=10**30)": lambda: SPLINE(1.0, 10**30),
    "Spline(t, nu=1.5)": lambda: SPLINE(1.0, 1.5),
    "Spline.derivatives(t, 10**30)": lambda: SPLINE.derivatives(np.zeros(2), 10**30),
    "Spline('abc', c)": lambda: ct.Spline("abc", SPLINE.control_points),
    "Spline(None, None)": lambda: ct.Spline(None, None),
    "CartesianPlan.speed('a')": lambda: CART.speed("a"),
    "CartesianPlan.speed(1j)": lambda: CART.speed(1j),
    "CartesianPlan.profile(-1)": lambda: CART.profile(-1),
    "CartesianPlan.profile(10**30)": lambda: CART.profile(10**30),
    "CartesianPlan.profile(1.5)": lambda: CART.profile(1.5),
    "Profile('a', ...)": lambda: ct.Profile("a", 0, 0, 1, 1),
    "Profile(10**400, ...)": lambda: ct.Profile(10**400, 0, 0, 1, 1),
    "Profile.position('a')": lambda: ct.Profile(1.0, 0, 0, 1, 1).position("a"),
}


@pytest.mark.parametrize("call", NATIVE_WRONG_TYPES.values(), ids=NATIVE_WRONG_TYPES.keys())
def test_native_classes_reject_wrong_types_with_planning_error(call):
    with pytest.raises(ct.PlanningError):
        call()


# --- what the Python layer fixed (regressions) --------------------------------------------------
@pytest.mark.parametrize(
    "call",
    [
        lambda: ct.plan(PATH, ARM, 10**400, 100.0),
        lambda: ct.plan(PATH, ARM, 200.0, 100.0, joint_j_max="a"),
        lambda: ct.plan(PATH, ARM, 200.0, 100.0, joint_j_max=[[1.0, 2.0, 3.0, 4.0]]),
        lambda: ct.plan(PATH, ARM, 200.0, 100.0, joint_j_max=1j),
        lambda: ct.plan(PATH, ARM, 200.0, 100.0, max_repair_rounds=10**30),
        lambda: ct.plan_batch([PATH], ARM, 200.0, 100.0, threads=10**30),
        lambda: ct.plan_batch([PATH], ARM, 200.0, 100.0, joint_j_max=[1.0, "x"]),
        lambda: ARM.ik(PATH, max_iterations=-1),
        lambda: ARM.ik(PATH, max_iterations=2.5),
        lambda: ARM.ik(PATH, max_iterations="a"),
        lambda: ct.spiral_path(10**30),
        lambda: TRAJ.sample(1e300),
        lambda: TRAJ.sample(1e9),
    ],
)
def test_python_layer_raises_invalid_input(call):
    with pytest.raises(ct.InvalidInput) as info:
        call()
    assert str(info.value)
