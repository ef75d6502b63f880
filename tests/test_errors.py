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
