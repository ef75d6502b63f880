"""Stage 5: the quintic B-spline fit (`ct.fit_quintic`, `ct.Spline`) against scipy.

scipy's ``make_interp_spline(t, q, k=5, bc_type=([(1, v0), (2, a0)], [(1, v1), (2, a1)]))`` is
the reference: the same knots (exactly) and the same control points (to 1e-9 of max|c|), and
evaluation of every derivative 0..5 equal to scipy's ``BSpline`` (to 1e-9 of the derivative's
magnitude, per column) inside ``[t0, tn]``. Outside, cobotraj clamps where scipy extrapolates.
"""

from __future__ import annotations

import copy
import pickle
import sys

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import cobotraj as ct

interpolate = pytest.importorskip("scipy.interpolate")

RTOL = 1e-9


# --- helpers --------------------------------------------------------------------------------
def scipy_fit(t, q, v0=0.0, a0=0.0, v1=0.0, a1=0.0):
    """scipy's quintic interpolant with the same end conditions (scalars broadcast per column)."""
    q = np.asarray(q, dtype=float)
    tail = q.shape[1:]

    def bc(x):
        return np.broadcast_to(np.asarray(x, dtype=float), tail)

    return interpolate.make_interp_spline(
        t, q, k=5, bc_type=([(1, bc(v0)), (2, bc(a0))], [(1, bc(v1)), (2, bc(a1))])
    )


def assert_same_fit(ours: ct.Spline, ref) -> None:
    assert ours.degree == ref.k == 5
    np.testing.assert_array_equal(ours.knots, ref.t)
    assert ours.control_points.shape == ref.c.shape
    scale = max(np.abs(ref.c).max(), 1e-300)
    err = np.abs(ours.control_points - ref.c).max()
    assert err <= RTOL * scale, f"control points differ by {err:.3e}, max|c| = {scale:.3e}"


def close(ours, ref, what: str, rtol: float = RTOL, floor: float = 1e-300) -> None:
    """|ours - ref| <= rtol * (the magnitude of ref, per column, at least `floor`) everywhere."""
    ours, ref = np.asarray(ours), np.asarray(ref)
    assert ours.shape == ref.shape, what
    r = ref.reshape(ref.shape[0], -1) if ref.ndim else ref.reshape(1, 1)
    o = ours.reshape(r.shape)
    scale = np.maximum(np.abs(r).max(axis=0), floor)
    err = (np.abs(o - r) / scale).max()
    assert err <= rtol, f"{what}: relative error {err:.3e}"


def eval_times(t: np.ndarray, m: int = 2000, seed: int = 0) -> np.ndarray:
    """Times inside [t0, tn]: a uniform grid, random times, the breakpoints and the ends."""
    rng = np.random.default_rng(seed)
    return np.concatenate([np.linspace(t[0], t[-1], m), rng.uniform(t[0], t[-1], m // 4), t])


def assert_same_eval(ours: ct.Spline, ref, t: np.ndarray) -> None:
    x = eval_times(t)
    for nu in range(6):
        close(ours(x, nu), ref(x, nu), f"derivative {nu}")
    for nu, d in enumerate(ours.derivatives(x, max_nu=5)):
        close(d, ref(x, nu), f"derivatives()[{nu}]")


def random_data(seed: int, n: int, p: int | None):
    """Uneven time steps (0.01 .. 1 s, log-uniform), values and end conditions of O(1)..O(100)."""
    rng = np.random.default_rng(seed)
    t = rng.uniform(-5, 5) + np.concatenate([[0.0], np.cumsum(10 ** rng.uniform(-2, 0, n - 1))])
    shape = (n,) if p is None else (n, p)
    q = rng.normal(size=shape) * 10 ** rng.uniform(0, 2)
    tail = () if p is None else (p,)
    ends = [rng.normal(size=tail) * 10 for _ in range(4)]
    return t, q, ends


@pytest.fixture(scope="module")
def reference_data():
    """The paper arm's joint angles along the reference path, timed by the Cartesian plan."""
    path = ct.reference_path()
    q = ct.Robot.paper_arm().ik(path)
    t = ct.cartesian_plan(path, 200.0, 100.0).times
    assert q.shape == (686, 4) and t.shape == (686,)
    return t, q


# --- equality with scipy ----------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("n", [2, 3, 4, 5, 6, 7, 11, 50, 300])
@pytest.mark.parametrize("p", [None, 1, 4, 6])
def test_fit_equals_scipy_on_uneven_steps(seed, n, p):
    t, q, (v0, a0, v1, a1) = random_data(seed, n, p)
    ours = ct.fit_quintic(t, q, v0, a0, v1, a1)
    ref = scipy_fit(t, q, v0, a0, v1, a1)
    assert_same_fit(ours, ref)
    assert_same_eval(ours, ref, t)
    assert ours.n_spans == n - 1
    np.testing.assert_array_equal(ours.breakpoints, t)
    assert ours.knots.shape == (n + 10,)
    assert ours.control_points.shape == ((n + 4,) if p is None else (n + 4, p))


@st.composite
def fit_data(draw: st.DrawFn):
    n = draw(st.integers(2, 30))
    p = draw(st.sampled_from([None, 1, 2, 4]))
    width = 1 if p is None else p
    t0 = draw(st.floats(-100, 100))
    # Steps log-uniform over two decades (0.01 .. 1 s), in any order.
    logs = draw(st.lists(st.floats(-2, 0), min_size=n - 1, max_size=n - 1))
    steps = 10 ** np.asarray(logs, dtype=float)
    t = t0 + np.concatenate([[0.0], np.cumsum(steps)])
    vals = st.floats(-1e3, 1e3, allow_nan=False)
    q = np.array(draw(st.lists(st.lists(vals, min_size=width, max_size=width), min_size=n, max_size=n)))
    if p is None:
        q = q[:, 0]
    ends = [draw(st.floats(-100, 100)) if draw(st.booleans()) else np.array(draw(st.lists(vals, min_size=width, max_size=width))) for _ in range(4)]
    if p is None:
        ends = [e if np.ndim(e) == 0 else float(e[0]) for e in ends]
    return t, q, ends


@given(fit_data())
def test_fit_equals_scipy_hypothesis(data):
    t, q, (v0, a0, v1, a1) = data
    if np.abs(q).max() == 0 and all(np.all(np.asarray(e) == 0) for e in (v0, a0, v1, a1)):
        ours = ct.fit_quintic(t, q, v0, a0, v1, a1)
        assert np.all(ours.control_points == 0)
        return
    ours = ct.fit_quintic(t, q, v0, a0, v1, a1)
    ref = scipy_fit(t, q, v0, a0, v1, a1)
    assert_same_fit(ours, ref)
    x = eval_times(t, m=200)
    # Hypothesis finds data whose derivative vanishes (constant or linear columns): scipy's is
    # then rounding noise and ours may be an exact 0. The magnitude a derivative is compared to
    # is at least 1e-3 of its natural scale max|c| / min(dt)^nu (so 1e-12 of that scale).
    natural = np.abs(ref.c).max() / np.diff(t).min() ** np.arange(6)
    for nu in range(6):
        close(ours(x, nu), ref(x, nu), f"derivative {nu}", floor=1e-3 * natural[nu])


def test_reference_data_equals_scipy(reference_data):
    t, q = reference_data
    ours = ct.fit_quintic(t, q)
    ref = scipy_fit(t, q)
    assert_same_fit(ours, ref)
    assert_same_eval(ours, ref, t)
    # Every joint on its own (1-D q) is the same column of the 2-D fit.
    for j in range(4):
        one = ct.fit_quintic(t, q[:, j])
        assert one.control_points.shape == (690,)
        np.testing.assert_array_equal(one.control_points, ours.control_points[:, j])


def test_reference_data_with_end_conditions(reference_data):
    t, q = reference_data
    v0, a0, v1, a1 = [0.1, -0.2, 0.3, 0.0], 0.5, [0.0, 1.0, -1.0, 2.0], -0.25
    ours = ct.fit_quintic(t, q, v0, a0, v1, a1)
    ref = scipy_fit(t, q, v0, a0, v1, a1)
    assert_same_fit(ours, ref)
    assert_same_eval(ours, ref, t)


# --- what the spline satisfies ----------------------------------------------------------------
@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("p", [None, 3])
def test_interpolation_and_end_conditions(seed, p):
    t, q, (v0, a0, v1, a1) = random_data(seed, 40, p)
    s = ct.fit_quintic(t, q, v0, a0, v1, a1)
    close(s(t), q, "interpolation residual")
    for x, nu, want in ((t[0], 1, v0), (t[0], 2, a0), (t[-1], 1, v1), (t[-1], 2, a1)):
        got = s(x, nu)
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * np.abs(want).max())


def test_nonzero_end_conditions_scalar_and_per_column():
    t, q, _ = random_data(7, 25, 3)
    scalar = ct.fit_quintic(t, q, v0=2.0, a0=-3.0, v1=4.0, a1=5.0)
    columns = ct.fit_quintic(t, q, v0=[2.0] * 3, a0=np.full(3, -3.0), v1=(4, 4, 4), a1=[5.0, 5.0, 5.0])
    np.testing.assert_array_equal(scalar.control_points, columns.control_points)
    assert_same_fit(scalar, scipy_fit(t, q, 2.0, -3.0, 4.0, 5.0))
    # The end conditions change the fit (the default is at rest).
    rest = ct.fit_quintic(t, q)
    assert not np.allclose(rest.control_points, scalar.control_points)
    x = eval_times(t)
    for nu in (1, 2):  # at rest at both ends, to 1e-9 of the derivative's magnitude
        np.testing.assert_allclose(rest([t[0], t[-1]], nu), 0.0, atol=RTOL * np.abs(rest(x, nu)).max())
    np.testing.assert_allclose(scalar(t[-1], 2), [5.0] * 3, rtol=1e-9)


def test_two_points_is_one_quintic():
    # n = 2: one span, the quintic with the given end states (the rest-to-rest one is 10-15-6).
    s = ct.fit_quintic([0.0, 2.0], [1.0, 3.0])
    x = np.linspace(0.0, 2.0, 11)
    tau = x / 2.0
    np.testing.assert_allclose(s(x), 1.0 + 2.0 * (10 * tau**3 - 15 * tau**4 + 6 * tau**5), rtol=1e-13)
    assert s.n_spans == 1 and s.knots.shape == (12,) and s.control_points.shape == (6,)


def test_clamped_outside(reference_data):
    t, q = reference_data
    s = ct.fit_quintic(t, q, v0=0.1, a0=0.2, v1=-0.1, a1=0.3)
    before = np.array([t[0] - 1e3, t[0] - 1.0, t[0] - 1e-9, -np.inf])
    after = np.array([t[-1] + 1e-9, t[-1] + 1.0, t[-1] + 1e3, np.inf])
    for nu in range(6):
        np.testing.assert_array_equal(s(before, nu), np.broadcast_to(s(t[0], nu), (4, 4)))
        np.testing.assert_array_equal(s(after, nu), np.broadcast_to(s(t[-1], nu), (4, 4)))
    for d, nu in zip(s.derivatives(after, max_nu=5), range(6)):
        np.testing.assert_array_equal(d, np.broadcast_to(s(t[-1], nu), (4, 4)))
    # scipy's BSpline extrapolates the end piece instead: the same inside, different outside.
    sp = s.to_scipy()
    assert not np.allclose(sp(t[-1] + 1.0), s(t[-1] + 1.0))
    np.testing.assert_allclose(sp(t[-1]), s(t[-1]), rtol=1e-12)


# --- evaluation shapes --------------------------------------------------------------------------
def test_evaluation_shapes():
    t, q, _ = random_data(3, 10, 3)
    s2 = ct.fit_quintic(t, q)
    s1 = ct.fit_quintic(t, q[:, 0])
    x = np.linspace(t[0], t[-1], 6).reshape(2, 3)
    assert s2(x).shape == (2, 3, 3) and s1(x).shape == (2, 3)
    assert s2(x[0]).shape == (3, 3) and s1(x[0]).shape == (3,)
    assert s2(float(t[1])).shape == (3,)
    assert isinstance(s1(float(t[1])), float)
    assert s2(np.array([])).shape == (0, 3) and s1([]).shape == (0,)
    np.testing.assert_array_equal(s1(x), s2(x)[..., 0])
    # scipy's shape conventions.
    ref1, ref2 = scipy_fit(t, q[:, 0]), scipy_fit(t, q)
    assert s1(x, 2).shape == ref1(x, 2).shape and s2(x, 2).shape == ref2(x, 2).shape
    # ints and lists of times are accepted; nu by keyword.
    np.testing.assert_array_equal(s2([1, 2]), s2(np.array([1.0, 2.0])))
    np.testing.assert_array_equal(s2(t[:3], nu=3), s2(t[:3], 3))
    d = s2.derivatives(x)
    assert isinstance(d, tuple) and len(d) == 4 and all(a.shape == (2, 3, 3) for a in d)
    for nu, a in enumerate(d):
        np.testing.assert_array_equal(a, s2(x, nu))
    d0 = s1.derivatives(float(t[2]), max_nu=0)
    assert len(d0) == 1 and isinstance(d0[0], float) and d0[0] == s1(float(t[2]))
    assert len(s1.derivatives(t, 5)) == 6


def test_attributes_and_aliases():
    t, q, _ = random_data(4, 12, 2)
    s = ct.fit_quintic(t, q)
    np.testing.assert_array_equal(s.t, s.knots)
    np.testing.assert_array_equal(s.c, s.control_points)
    np.testing.assert_array_equal(s.knots[:6], np.full(6, t[0]))
    np.testing.assert_array_equal(s.knots[-6:], np.full(6, t[-1]))
    np.testing.assert_array_equal(s.knots[6:-6], t[1:-1])
    assert s.degree == 5 and s.n_spans == 11
    assert s.knots.dtype == np.float64 and s.control_points.dtype == np.float64
    r = repr(s)
    assert r.startswith("Spline(") and "12 points" in r and "2 columns" in r and "clamped" in r
    with pytest.raises(AttributeError):
        s.degree = 3  # frozen
    assert type(s) is ct.Spline and type(s).__module__ == "cobotraj"


# --- pickling, reconstruction, scipy --------------------------------------------------------------
@pytest.mark.parametrize("p", [None, 4])
@pytest.mark.parametrize("protocol", range(pickle.HIGHEST_PROTOCOL + 1))
def test_pickle_round_trip(p, protocol):
    t, q, (v0, a0, v1, a1) = random_data(5, 30, p)
    s = ct.fit_quintic(t, q, v0, a0, v1, a1)
    back = pickle.loads(pickle.dumps(s, protocol=protocol))
    assert type(back) is ct.Spline
    np.testing.assert_array_equal(back.knots, s.knots)
    np.testing.assert_array_equal(back.control_points, s.control_points)
    assert back.control_points.shape == s.control_points.shape  # 1-D stays 1-D
    x = eval_times(t, 100)
    for nu in range(6):
        np.testing.assert_array_equal(back(x, nu), s(x, nu))
    assert repr(back) == repr(s)
    for c in (copy.copy(s), copy.deepcopy(s)):
        np.testing.assert_array_equal(c(x), s(x))


def test_constructor_from_parts():
    t, q, _ = random_data(6, 15, 3)
    s = ct.fit_quintic(t, q)
    again = ct.Spline(s.knots, s.control_points)
    np.testing.assert_array_equal(again(t), s(t))
    ref = scipy_fit(t, q)
    from_scipy = ct.Spline(ref.t, ref.c)
    close(from_scipy(t, 3), ref(t, 3), "Spline(scipy's t, c)")
    bad_parts = [
        (s.knots[:-1], s.control_points),  # end knot not six-fold
        (s.knots, s.control_points[:-1]),  # one control point short
        (s.knots[:11], np.zeros(5)),  # too few knots
        (np.where(np.arange(25) == 8, np.nan, s.knots), s.control_points),
        (s.knots, np.where(np.ones_like(s.control_points, dtype=bool), np.inf, 0.0)),
        (s.knots, s.control_points[:, :0]),  # no columns
        (s.knots, s.control_points[None]),  # 3-D
    ]
    for knots, c in bad_parts:
        with pytest.raises(ct.InvalidInput):
            ct.Spline(knots, c)
    unsorted = s.knots.copy()
    unsorted[7], unsorted[8] = unsorted[8], unsorted[7]
    with pytest.raises(ct.InvalidInput, match="strictly increasing") as exc:
        ct.Spline(unsorted, s.control_points)
    assert exc.value.index == 8


@pytest.mark.parametrize("p", [None, 2])
def test_to_scipy(p):
    t, q, (v0, a0, v1, a1) = random_data(8, 40, p)
    s = ct.fit_quintic(t, q, v0, a0, v1, a1)
    sp = s.to_scipy()
    assert isinstance(sp, interpolate.BSpline) and sp.k == 5
    np.testing.assert_array_equal(sp.t, s.knots)
    np.testing.assert_array_equal(sp.c, s.control_points)
    x = eval_times(t, 500)
    for nu in range(6):
        close(sp(x, nu), s(x, nu), f"to_scipy derivative {nu}")


def test_to_scipy_without_scipy(monkeypatch):
    s = ct.fit_quintic([0.0, 1.0, 2.0], [0.0, 1.0, 0.0])
    monkeypatch.setitem(sys.modules, "scipy.interpolate", None)
    with pytest.raises(ImportError, match="pip install scipy"):
        s.to_scipy()


# --- bad input ----------------------------------------------------------------------------------
T = np.array([0.0, 0.5, 1.2, 2.0, 2.1])
Q = np.array([[0.0, 1.0], [0.2, 0.9], [0.1, 0.5], [0.4, 0.3], [0.5, 0.2]])


def test_errors_are_value_errors():
    assert issubclass(ct.InvalidInput, ValueError)
    with pytest.raises(ValueError):
        ct.fit_quintic([0.0, 0.0], [1.0, 2.0])


@pytest.mark.parametrize("i", [1, 2, 4])
@pytest.mark.parametrize("kind", ["equal", "decreasing"])
def test_non_increasing_times_name_the_index(i, kind):
    t = T.copy()
    t[i] = t[i - 1] if kind == "equal" else t[i - 1] - 0.1
    with pytest.raises(ct.InvalidInput, match=rf"strictly increasing.*t\[{i}\]") as exc:
        ct.fit_quintic(t, Q)
    assert exc.value.index == i


@pytest.mark.parametrize("i", [0, 2, 4])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_times_name_the_index(i, bad):
    t = T.copy()
    t[i] = bad
    with pytest.raises(ct.InvalidInput, match=rf"t\[{i}\]") as exc:
        ct.fit_quintic(t, Q)
    assert exc.value.index == i


@pytest.mark.parametrize("row, col", [(0, 0), (3, 1), (4, 0)])
def test_nan_in_q_names_the_row(row, col):
    q = Q.copy()
    q[row, col] = np.nan
    with pytest.raises(ct.InvalidInput, match=rf"q\[{row}\]\[{col}\]") as exc:
        ct.fit_quintic(T, q)
    assert exc.value.index == row
    with pytest.raises(ct.InvalidInput, match=rf"q\[{row}\]") as exc:
        ct.fit_quintic(T, q[:, col])
    assert exc.value.index == row


@pytest.mark.parametrize("name", ["v0", "a0", "v1", "a1"])
def test_non_finite_end_condition_names_it(name):
    with pytest.raises(ct.InvalidInput, match=name):
        ct.fit_quintic(T, Q, **{name: np.nan})
    with pytest.raises(ct.InvalidInput, match=rf"{name}\[1\]") as exc:
        ct.fit_quintic(T, Q, **{name: [0.0, np.inf]})
    assert exc.value.index == 1


@pytest.mark.parametrize(
    "t, q, kwargs, match",
    [
        (T, Q[:4], {}, "one row per time"),
        (T[:4], Q, {}, "one row per time"),
        (T, Q[:, 0][:3], {}, "one row per time"),
        (T, Q, {"v0": [1.0, 2.0, 3.0]}, r"v0 must be a scalar or have shape \(2,\)"),
        (T, Q, {"a1": np.zeros((2, 1))}, "a1 must be a scalar or have shape"),
        (T, Q[:, 0], {"v1": [1.0, 2.0]}, r"shape \(1,\)"),
        (T[None], Q, {}, r"t must have shape \(n,\)"),
        (5.0, Q, {}, r"t must have shape \(n,\)"),
        (T, Q[:, :, None], {}, r"q must have shape \(n,\) or \(n, p\)"),
        (T, 1.0, {}, r"q must have shape"),
        (T, Q[:, :0], {}, "at least one column"),
        ([0.0], [1.0], {}, "at least 2 points, got 1"),
        ([], np.zeros((0, 2)), {}, "at least 2 points, got 0"),
        (T.astype(bool), Q, {}, "t must hold real numbers.*bool"),
        (T, Q.astype(complex), {}, "q must hold real numbers.*complex"),
        (T, Q.astype(str), {}, "q must hold real numbers"),
        ("01234", Q, {}, "t must hold real numbers"),
        (T, [[0.0, 1.0], [1.0]] * 2 + [[0.0, 0.0]], {}, "q must be an array of real numbers"),
        (T, Q, {"v0": True}, "v0 must hold real numbers"),
        (T, Q, {"a0": "fast"}, "a0 must hold real numbers"),
        (T, Q, {"v1": None}, "v1 must hold real numbers"),
        (np.array([0.0, 1.0, None, 3.0, 4.0], dtype=object), Q, {}, "t must hold real numbers.*object"),
    ],
)
def test_bad_shapes_and_dtypes(t, q, kwargs, match):
    with pytest.raises(ct.InvalidInput, match=match):
        ct.fit_quintic(t, q, **kwargs)


def test_ints_and_lists_are_converted():
    a = ct.fit_quintic([0, 1, 2, 4], [[0, 1], [2, 3], [1, 1], [0, 0]], v0=1, a1=np.int32(2))
    b = ct.fit_quintic(np.array([0.0, 1, 2, 4]), np.array([[0.0, 1], [2, 3], [1, 1], [0, 0]]), v0=1.0, a1=2.0)
    np.testing.assert_array_equal(a.control_points, b.control_points)
    # Non-contiguous and float32 input.
    q = np.asfortranarray(np.array([[0, 1], [2, 3], [1, 1], [0, 0]], dtype=np.float32))
    c = ct.fit_quintic(np.array([0.0, 9, 1, 9, 2, 9, 4])[::2], q, v0=1.0, a1=2.0)
    np.testing.assert_array_equal(c.control_points, b.control_points)


def test_bad_evaluation():
    s = ct.fit_quintic(T, Q)
    for nu in (-1, 6):
        with pytest.raises(ct.InvalidInput, match="nu must be a derivative order in 0..=5") as exc:
            s(1.0, nu)
        assert exc.value.index is None
        with pytest.raises(ct.InvalidInput, match="max_nu"):
            s.derivatives(1.0, nu)
    with pytest.raises(ct.InvalidInput, match="evaluation time 2 is NaN") as exc:
        s([0.0, 1.0, np.nan])
    assert exc.value.index == 2
    with pytest.raises(ct.InvalidInput, match="NaN"):
        s.derivatives(np.nan)
