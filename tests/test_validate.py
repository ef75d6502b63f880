"""ct.validate / ct.problems: the checks plan() runs first, raising the first problem or listing
every one; the conversion layer in front of them (dtypes, memory layouts)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import cobotraj as ct

ARM = ct.Robot.paper_arm()
GOOD = ct.reference_path()[:40].copy()


def kinds(found: list[ct.Problem]) -> list[tuple[str, int | None]]:
    return [(p.kind, p.index) for p in found]


def test_a_good_request_has_no_problem():
    assert ct.problems(GOOD, ARM, 200.0, 100.0) == []
    assert ct.validate(GOOD, ARM, 200.0, 100.0) is None


def test_every_bad_point_is_listed_and_validate_raises_the_first():
    pts = GOOD.copy()
    pts[3, 1] = np.nan
    pts[5, 2] = -np.inf
    pts[7, 0] = 2e5
    pts[9] = [2000.0, 0.0, 0.0]
    pts[30] = [0.0, 0.0, 3000.0]
    found = ct.problems(pts, ARM, 200.0, 100.0)
    assert kinds(found) == [("non_finite", 3), ("non_finite", 5), ("envelope", 7), ("unreachable", 9), ("unreachable", 30)]
    assert "point 3 " in found[0].message and "y = nan" in found[0].message.lower()
    with pytest.raises(ct.InvalidInput) as exc:
        ct.validate(pts, ARM, 200.0, 100.0)
    assert exc.value.index == 3 and str(exc.value) == found[0].message
    # plan() runs the same checks first: the same error.
    with pytest.raises(ct.InvalidInput) as exc:
        ct.plan(pts, ARM, 200.0, 100.0)
    assert exc.value.index == 3 and str(exc.value) == found[0].message
    pts[3, 1], pts[5, 2], pts[7, 0] = 0.0, 0.0, 300.0
    with pytest.raises(ct.UnreachablePoint) as exc:
        ct.validate(pts, ARM, 200.0, 100.0)
    assert exc.value.index == 9


BAD_LIMITS = [(0.0, "limit"), (-0.0, "limit"), (-5.0, "limit"), (np.nan, "non_finite"), (np.inf, "non_finite"), (1e300, "envelope"), (5e-324, "envelope"), (1e7, "envelope")]


# l_step has no upper bound (one piece per segment) and a lower one of 1e-3 mm.
@pytest.mark.parametrize(
    "name, value, kind",
    [(n, v, k) for n in ("v_max", "a_max", "j_max", "l_step") for v, k in BAD_LIMITS if not (n == "l_step" and v > 1.0)],
)
def test_limits(name, value, kind):
    kwargs = {"v_max": 200.0, "a_max": 100.0, name: value}
    found = ct.problems(GOOD, ARM, **kwargs)
    assert kinds(found) == [(kind, None)] and name in found[0].message, found
    with pytest.raises(ct.InvalidInput, match=name):
        ct.validate(GOOD, ARM, **kwargs)


def test_envelope_ends_are_valid():
    short = GOOD[:3]
    for v in (1e-3, 1e6):
        assert ct.problems(short, ARM, v, v, j_max=v, joint_j_max=v) == []


def test_joint_jerk_limits():
    found = ct.problems(GOOD, ARM, 200.0, 100.0, joint_j_max=[1.0, 0.0, np.nan, 1e9])
    assert kinds(found) == [("limit", 1), ("non_finite", 2), ("envelope", 3)]
    assert kinds(ct.problems(GOOD, ARM, 200.0, 100.0, joint_j_max=[1.0, 2.0])) == [("argument", None)]
    # Not a number at all: an argument problem here, InvalidInput from plan (not numpy's error).
    assert kinds(ct.problems(GOOD, ARM, 200.0, 100.0, joint_j_max="fast")) == [("argument", None)]
    with pytest.raises(ct.InvalidInput, match="joint_j_max"):
        ct.plan(GOOD, ARM, 200.0, 100.0, joint_j_max="fast")


@pytest.mark.parametrize(
    "pts, message",
    [
        (np.zeros((0, 3)), "empty"),
        (np.array([[300.0, 0, 0]]), "1 point"),
        (np.tile([300.0, 0, 0], (5, 1)), "fewer than two distinct"),
        (np.array([[300.0, 0, 0], [300.0, 5e-7, 0], [300.0, 5e-7, 5e-7]]), "fewer than two distinct"),
    ],
)
def test_too_few_distinct_points(pts, message):
    found = ct.problems(pts, ARM, 200.0, 100.0)
    assert kinds(found) == [("too_few_points", None)] and message in found[0].message
    with pytest.raises(ct.InvalidInput, match=message):
        ct.plan(pts, ARM, 200.0, 100.0)


def test_close_points_are_merged_not_divided_by():
    pts = GOOD.copy()
    pts = np.insert(pts, 5, pts[5] + [4e-7, 0, 0], axis=0)
    assert ct.problems(pts, ARM, 200.0, 100.0) == []
    traj = ct.plan(pts, ARM, 200.0, 100.0)
    assert traj.times[5] == traj.times[6]


def test_envelope_of_the_path_as_a_whole():
    long = np.array([[300.0, -100, 0], [300.0, 100, 0]] * 3)
    found = ct.problems(long, ARM, 1e-3, 1e-3)
    assert kinds(found) == [("envelope", None)] and "takes at least" in found[0].message
    found = ct.problems(np.array([[-1e5, 0, 0], [1e5, 0, 0]] * 30), ARM, 200.0, 100.0, l_step=1e-3, ik=False)
    assert any("planned through about" in p.message for p in found), found


def test_ik_lists_every_point_it_cannot_solve():
    pts = GOOD.copy()
    pts[10] = [100.0, 0.0, 0.0]  # on the table next to the base: the elbow leaves its range
    pts[20] = [100.0, 0.0, 0.0]
    assert ct.problems(pts, ARM, 200.0, 100.0, ik=False) == []
    found = ct.problems(pts, ARM, 200.0, 100.0)
    assert kinds(found) == [("joint_range", 10), ("joint_range", 20)]
    with pytest.raises(ct.JointRangeError) as exc:
        ct.validate(pts, ARM, 200.0, 100.0)
    assert exc.value.index == 10 and exc.value.joint == 2
    ct.validate(pts, ARM, 200.0, 100.0, ik=False)


def test_a_generic_chain_uses_the_reach_bound_then_its_ik():
    # Elbow bent at q = 0 (offset -1 rad), so that the IK does not start at full stretch.
    dh = np.array([[200.0, 0.0, np.pi / 2, 0.0], [0.0, 300.0, 0.0, 0.0], [0.0, 250.0, 0.0, -1.0]])
    robot = ct.Robot.from_dh(dh, joint_ranges=np.tile([-3.0, 3.0], (3, 1)), v_max=2.0, a_max=4.0)
    near = robot.fk(np.array([[0.0, 0.0, 0.0], [0.2, 0.1, 0.1]]))
    # 900 mm from the base: beyond 200 + 300 + 250 mm. 700 mm: inside the bound, but the arm
    # (shoulder 200 mm up) reaches only 550 mm from the shoulder.
    pts = np.array([near[0], [900.0, 0, 0], near[1], [700.0, 0, 0]])
    assert kinds(ct.problems(pts, robot, 200.0, 100.0, ik=False)) == [("unreachable", 1)]
    assert kinds(ct.problems(pts, robot, 200.0, 100.0)) == [("unreachable", 1), ("unreachable", 3)]


@pytest.mark.parametrize(
    "convert",
    [
        lambda a: a.astype(np.float32),
        lambda a: np.round(a).astype(np.int64),
        lambda a: np.round(a).astype(np.uint16) if (a >= 0).all() else np.round(a).astype(np.int32),
        lambda a: np.asfortranarray(a),
        lambda a: np.repeat(a, 2, axis=0)[::2],  # not contiguous
        lambda a: a.tolist(),
    ],
    ids=["float32", "int64", "small ints", "fortran", "strided", "list"],
)
def test_real_dtypes_and_layouts_are_converted(convert):
    pts = convert(GOOD)
    assert ct.problems(pts, ARM, 200.0, 100.0) == []
    expected = np.asarray(pts, dtype=np.float64)
    traj = ct.plan(pts, ARM, 200.0, 100.0)
    np.testing.assert_array_equal(traj.tool_position(traj.times[[0, -1]]).round(6), expected[[0, -1]].round(6))


def test_read_only_arrays_work():
    pts = GOOD.copy()
    pts.setflags(write=False)
    assert ct.problems(pts, ARM, 200.0, 100.0) == []
    assert ct.plan(pts, ARM, np.float32(200.0), np.int64(100)).duration > 0


@pytest.mark.parametrize(
    "pts",
    [GOOD.astype(bool), GOOD.astype(complex), GOOD.astype(object), GOOD.astype(str), np.zeros((3, 3), dtype="datetime64[s]")],
    ids=["bool", "complex", "object", "str", "datetime"],
)
def test_other_dtypes_are_rejected_with_the_dtype(pts):
    found = ct.problems(pts, ARM, 200.0, 100.0)
    assert kinds(found) == [("argument", None)] and "dtype" in found[0].message
    with pytest.raises(ct.InvalidInput, match="dtype"):
        ct.validate(pts, ARM, 200.0, 100.0)
    with pytest.raises(ct.InvalidInput, match="dtype"):
        ct.plan(pts, ARM, 200.0, 100.0)


def test_argument_problems_are_listed_not_raised():
    found = ct.problems(np.zeros((4, 2)), "arm", "fast", True, l_step=[1.0])
    assert [p.kind for p in found] == ["argument"] * 5
    for word in ("robot", "shape", "v_max", "a_max", "l_step"):
        assert any(word in p.message for p in found), (word, found)
    with pytest.raises(ct.InvalidInput, match="robot"):
        ct.validate(GOOD, "arm", 200.0, 100.0)


SPECIAL = st.sampled_from([np.nan, np.inf, -np.inf, 0.0, -0.0, 1e300, -1e300, 5e-324, 1e-308, 1e5, 1e-6])
COORD = st.one_of(st.floats(-700.0, 700.0), SPECIAL)
LIMIT = st.one_of(st.floats(1e-4, 1e7), SPECIAL)


@given(
    pts=st.lists(st.tuples(COORD, COORD, COORD), min_size=0, max_size=6),
    v_max=LIMIT,
    a_max=LIMIT,
    j_max=st.one_of(st.none(), LIMIT),
    l_step=st.one_of(st.none(), LIMIT),
)
def test_problems_never_raise_and_validate_raises_the_first(pts, v_max, a_max, j_max, l_step):
    arr = np.array(pts, dtype=np.float64).reshape(-1, 3)
    found = ct.problems(arr, ARM, v_max, a_max, j_max=j_max, l_step=l_step)
    assert all(isinstance(p, ct.Problem) and p.message for p in found)
    if not found:
        ct.validate(arr, ARM, v_max, a_max, j_max=j_max, l_step=l_step)
        return
    with pytest.raises(ct.PlanningError) as exc:
        ct.validate(arr, ARM, v_max, a_max, j_max=j_max, l_step=l_step)
    assert str(exc.value) == found[0].message and exc.value.index == found[0].index
