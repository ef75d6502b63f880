"""Stage 2: the ACC/DEC profile through the Python API."""

import pickle

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import cobotraj as ct

VM, AM = 200.0, 100.0
AA = 2.0 / 3.0 * AM


@pytest.mark.parametrize(
    "args, case",
    [
        ((50.0, 20.0, 20.0), 1),
        ((100.0, 10.0, np.sqrt(100 + 2 * AA * 100)), 2),
        ((80.0, np.sqrt(2 * AA * 80), 0.0), 3),
        ((1000.0, 50.0, VM), 4),
        ((1000.0, VM, 30.0), 5),
        ((100.0, 0.0, 40.0), 6),
        ((2000.0, 0.0, 0.0), 7),
    ],
)
def test_seven_cases(args, case):
    p = ct.Profile(*args, VM, AM)
    assert p.case == case
    t = np.linspace(0, p.duration, 20001)
    s, v, a = p.position(t), p.velocity(t), p.acceleration(t)
    assert s[0] == 0.0 and s[-1] == pytest.approx(args[0], rel=1e-12)
    assert v[0] == pytest.approx(args[1]) and v[-1] == pytest.approx(args[2], abs=1e-9)
    assert np.all(np.diff(s) >= -1e-12)
    assert np.max(np.abs(a)) <= AM * (1 + 1e-12)
    assert np.max(v) <= VM * (1 + 1e-12)
    # Independent: finite differences of the position match the velocity.
    np.testing.assert_allclose(np.gradient(s, t)[1:-1], v[1:-1], atol=1e-3 * VM)


def test_scalar_and_array_times():
    p = ct.Profile(100.0, 0.0, 40.0, VM, AM)
    assert isinstance(p.velocity(0.5), float)
    assert p.velocity(np.zeros((2, 3))).shape == (2, 3)
    assert p.position([0.0, p.duration]).tolist() == [0.0, pytest.approx(100.0)]
    with pytest.raises(ct.InvalidInput, match="t\\[1\\]"):
        p.velocity([0.0, np.nan])


def test_pickle_round_trip():
    p = ct.Profile(100.0, 0.0, 40.0, VM, AM)
    q = pickle.loads(pickle.dumps(p))
    assert (q.case, q.duration, q.phases) == (p.case, p.duration, p.phases)


@given(
    st.floats(1e-3, 1e4),
    st.floats(0, 1),
    st.floats(0, 1),
    st.floats(1, 1e4),
    st.floats(1, 1e5),
)
def test_random_feasible_profiles_keep_limits(length, fs, fe, v_max, a_max):
    a_avg = 2 / 3 * a_max
    vs = fs * v_max
    # An end speed that Eq. 8 allows from vs within length.
    ve = min(v_max, fe * np.sqrt(vs**2 + 2 * a_avg * length))
    if vs**2 - ve**2 > 2 * a_avg * length:
        ve = np.sqrt(vs**2 - 2 * a_avg * length * (1 - 1e-6))
    p = ct.Profile(length, vs, ve, v_max, a_max)
    t = np.linspace(0, p.duration, 5001)
    assert np.max(p.velocity(t)) <= v_max * (1 + 1e-12)
    assert np.max(np.abs(p.acceleration(t))) <= a_max * (1 + 1e-9)
    assert p.position(p.duration) == pytest.approx(length, rel=1e-9)
