"""Bad input gets a PlanningError subclass (a ValueError) naming the index or the argument."""

import numpy as np
import pytest

import cobotraj as ct

GOOD = np.array([[0.0, 0, 0], [100.0, 0, 0], [100.0, 50, 0]])


def test_hierarchy():
    for cls in (ct.InvalidInput, ct.UnreachablePoint, ct.JointRangeError, ct.SingularityError, ct.InternalError):
        assert issubclass(cls, ct.PlanningError)
    assert issubclass(ct.PlanningError, ValueError)


@pytest.mark.parametrize("fn", [ct.lookahead, ct.cartesian_plan])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("row, col", [(0, 0), (2, 1), (1, 2)])
def test_non_finite_coordinates_name_the_point(fn, bad, row, col):
    pts = GOOD.copy()
    pts[row, col] = bad
    with pytest.raises(ct.InvalidInput, match=f"point {row} ") as exc:
        fn(pts, 200.0, 100.0)
    assert exc.value.index == row
    assert "xyz"[col] in str(exc.value)


@pytest.mark.parametrize("fn", [ct.lookahead, ct.cartesian_plan])
@pytest.mark.parametrize(
    "pts, match",
    [
        (np.zeros((0, 3)), "empty"),
        (np.zeros((1, 3)), "fewer than two distinct"),
        (np.zeros((5, 3)), "fewer than two distinct"),
        (np.zeros((4, 2)), "shape"),
        (np.zeros((4, 3, 1)), "shape"),
        (np.zeros(3), "shape"),
        (np.array([["a", "b", "c"], ["d", "e", "f"]]), "dtype"),
        (np.ones((3, 3), dtype=complex), "dtype"),
        (np.ones((3, 3), dtype=bool), "dtype"),
        ([[0, 0, 0], [1, 2]], "array"),
        ("not a path", "dtype"),
    ],
)
def test_bad_shapes_and_dtypes(fn, pts, match):
    with pytest.raises(ct.InvalidInput, match=match):
        fn(pts, 200.0, 100.0)


@pytest.mark.parametrize("fn", [ct.lookahead, ct.cartesian_plan])
@pytest.mark.parametrize("name", ["v_max", "a_max"])
@pytest.mark.parametrize("value", [0.0, -1.0, np.nan, np.inf])
def test_bad_limits_name_the_argument(fn, name, value):
    kwargs = {"v_max": 200.0, "a_max": 100.0, name: value}
    with pytest.raises(ct.InvalidInput, match=name) as exc:
        fn(GOOD, **kwargs)
    assert exc.value.index is None


@pytest.mark.parametrize("fn", [ct.lookahead, ct.cartesian_plan])
def test_bad_options(fn):
    with pytest.raises(ct.InvalidInput, match="l_step"):
        fn(GOOD, 200.0, 100.0, l_step=0.0)
    with pytest.raises(ct.InvalidInput, match="method"):
        fn(GOOD, 200.0, 100.0, method="magic")
    with pytest.raises(ct.InvalidInput, match="v_start"):
        fn(GOOD, 200.0, 100.0, v_start=-1.0)
    with pytest.raises(ct.InvalidInput, match="v_end"):
        fn(GOOD, 200.0, 100.0, v_end=300.0)
    with pytest.raises(ct.InvalidInput, match="v_max"):
        fn(GOOD, "fast", 100.0)
    with pytest.raises(ct.InvalidInput, match="a_max"):
        fn(GOOD, 200.0, True)


def test_profile_errors():
    with pytest.raises(ct.InvalidInput, match="length"):
        ct.Profile(0.0, 0.0, 0.0, 200.0, 100.0)
    with pytest.raises(ct.InvalidInput, match="no ACC/DEC profile"):
        ct.Profile(1.0, 0.0, 150.0, 200.0, 100.0)
    with pytest.raises(ct.InvalidInput, match="v_max"):
        ct.Profile(1.0, 0.0, 0.0, np.nan, 100.0)


def test_int_and_non_contiguous_input_work():
    ints = np.array([[0, 0, 0], [100, 0, 0], [100, 50, 0]])
    np.testing.assert_array_equal(ct.lookahead(ints, 200, 100), ct.lookahead(GOOD, 200.0, 100.0))
    wide = np.zeros((3, 6))
    wide[:, ::2] = GOOD
    view = wide[:, ::2]
    view.setflags(write=False)
    np.testing.assert_array_equal(ct.lookahead(view, 200.0, 100.0), ct.lookahead(GOOD, 200.0, 100.0))
    f32 = GOOD.astype(np.float32)
    np.testing.assert_allclose(ct.lookahead(f32, 200.0, 100.0), ct.lookahead(GOOD, 200.0, 100.0))


ARM = ct.Robot.paper_arm(tool_length=60.0)
ON_ARM = np.array([[300.0, 0, 0], [350.0, 20, 0], [350.0, 60, 10]])


@pytest.mark.parametrize("flag", ["no", "", None, 2, -1, 0.0, 1.0, [True], np.array([True, False])])
def test_flags_are_booleans_not_truthiness(flag):
    """`allow_singular="no"` used to plan as True: a flag is True/False (or numpy's bool, 0, 1)."""
    calls = [
        lambda: ct.plan(ON_ARM, ARM, 200.0, 100.0, allow_singular=flag),
        lambda: ct.plan_batch([ON_ARM], ARM, 200.0, 100.0, allow_singular=flag),
        lambda: ARM.ik(ON_ARM, allow_singular=flag),
        lambda: ARM.joint_velocities(ARM.ik(ON_ARM), np.ones((3, 3)), allow_singular=flag),
        lambda: ct.validate(ON_ARM, ARM, v_max=200.0, a_max=100.0, allow_singular=flag),
        lambda: ct.problems(ON_ARM, ARM, v_max=200.0, a_max=100.0, ik=flag),
    ]
    for call in calls:
        with pytest.raises(ct.InvalidInput, match="must be True or False"):
            call()


@pytest.mark.parametrize("flag", [True, False, np.True_, np.False_, 0, 1])
def test_flags_accept_bools_and_0_1(flag):
    traj = ct.plan(ON_ARM, ARM, 200.0, 100.0, allow_singular=flag)
    assert ct.plan_batch([ON_ARM], ARM, 200.0, 100.0, allow_singular=flag)[0].duration == traj.duration
    assert ct.problems(ON_ARM, ARM, v_max=200.0, a_max=100.0, ik=flag) == []


@pytest.mark.parametrize("threads", [0, 1025, 10**6, 2**63 - 1])
def test_thread_counts_beyond_the_envelope_are_refused(threads):
    """`threads=10**6` used to be accepted (and start one thread per path, up to a million)."""
    with pytest.raises(ct.InvalidInput, match="threads must be" if threads == 0 else "threads must be 1 to 1024"):
        ct.plan_batch([ON_ARM, ON_ARM], ARM, 200.0, 100.0, threads=threads)


def test_infinite_times_hold_the_end_states_and_nan_is_named():
    """Outside [0, duration] a trajectory holds its end states; ±inf too (as `Spline` does)."""
    traj = ct.plan(ON_ARM, ARM, 200.0, 100.0)
    t = np.array([-np.inf, 0.0, traj.duration, np.inf])
    for f in (traj.q, traj.qd, traj.qdd, traj.qddd, traj.tool_position, traj.tool_velocity):
        out = f(t)
        assert np.isfinite(out).all()
        np.testing.assert_array_equal(out[0], out[1])
        np.testing.assert_array_equal(out[3], out[2])
    np.testing.assert_allclose(traj.tool_position(np.inf), ON_ARM[-1], atol=1e-6)
    for f in (traj.q, traj.tool_acceleration):
        with pytest.raises(ct.InvalidInput, match="evaluation time 2 is NaN") as exc:
            f(np.array([0.0, 1.0, np.nan]))
        assert exc.value.index == 2
