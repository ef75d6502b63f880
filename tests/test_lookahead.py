"""Stage 1: property tests of the look-ahead over random paths and limits, checked against
independent numpy re-derivations of Eq. 4 and Eq. 8 (not against the core's own numbers)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import cobotraj as ct
from helpers import limits, merge_duplicates, polylines


def corner_caps(pts: np.ndarray, v_max: float, a_max: float, l_step: float | None) -> np.ndarray:
    """Eq. 4 squared, written out independently, for distinct points."""
    seg = np.diff(pts, axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    units = seg / lengths[:, None]
    caps = np.full(len(pts), v_max**2)
    k = np.linalg.norm(units[1:] - units[:-1], axis=1)
    dl = lengths[:-1] if l_step is None else np.minimum(l_step, lengths[:-1])
    with np.errstate(divide="ignore"):
        caps[1:-1] = np.where(k > 1e-12, np.minimum(v_max**2, a_max * dl / k), v_max**2)
    caps[0] = caps[-1] = 0.0
    return caps


@given(polylines(), limits, st.one_of(st.none(), st.floats(0.01, 100.0)))
def test_speeds_are_feasible_maximal_and_methods_agree(pts, lim, l_step):
    v_max, a_max = lim
    v = ct.lookahead(pts, v_max, a_max, l_step=l_step)
    v_it = ct.lookahead(pts, v_max, a_max, method="iterative", l_step=l_step)
    assert v.shape == (len(pts),)
    assert np.all(np.isfinite(v))
    np.testing.assert_allclose(v_it, v, rtol=1e-9, atol=1e-12 * v_max)
    assert np.all(v >= 0) and np.all(v <= v_max * (1 + 1e-12))
    assert v[0] == 0.0 and v[-1] == 0.0

    distinct, mapping = merge_duplicates(pts)
    vd = v[np.unique(mapping, return_index=True)[1]]
    np.testing.assert_array_equal(v, vd[mapping])  # merged twins share their speed
    lengths = np.linalg.norm(np.diff(distinct, axis=0), axis=1)
    a_avg = 2.0 / 3.0 * a_max
    v2 = vd**2
    slack = 1e-9 * v_max**2
    # Eq. 8 with A_a = 2/3 a_m between every pair of neighbours.
    assert np.all(np.abs(np.diff(v2)) <= 2 * a_avg * lengths * (1 + 1e-9) + slack)
    caps = corner_caps(distinct, v_max, a_max, l_step)
    assert np.all(v2 <= caps * (1 + 1e-9) + slack)
    # Largest feasible: raising any speed breaks its cap or Eq. 8 with a neighbour.
    for i in range(1, len(vd) - 1):
        at_cap = v2[i] >= caps[i] * (1 - 1e-9) - slack
        tight_back = v2[i] >= v2[i - 1] + 2 * a_avg * lengths[i - 1] - 1e-9 * (v2[i] + slack)
        tight_fwd = v2[i] >= v2[i + 1] + 2 * a_avg * lengths[i] - 1e-9 * (v2[i] + slack)
        assert at_cap or tight_back or tight_fwd, i


def test_end_speeds():
    pts = np.array([[0.0, 0, 0], [1000.0, 0, 0], [2000.0, 0, 0]])
    v = ct.lookahead(pts, 200.0, 100.0, v_start=50.0, v_end=100.0)
    assert v[0] == pytest.approx(50.0) and v[-1] == pytest.approx(100.0) and v[1] == 200.0


def test_l_step_lowers_corner_speed():
    pts = np.array([[0.0, 0, 0], [100.0, 0, 0], [100.0, 100, 0], [0.0, 100, 0]])
    full = ct.lookahead(pts, 200.0, 100.0)
    stepped = ct.lookahead(pts, 200.0, 100.0, l_step=1.0)
    assert stepped[1] == pytest.approx(np.sqrt(100.0 * 1.0 / np.sqrt(2)))
    assert stepped[1] < full[1]


def test_arc_speed_is_centripetal_limit():
    r, n = 40.0, 2000
    th = np.linspace(0, np.pi, n)
    pts = np.c_[r * np.cos(th), r * np.sin(th), np.zeros(n)]
    v = ct.lookahead(pts, 200.0, 100.0)
    # Mid-arc, far from the ends: v^2 / R = a_m.
    assert v[n // 2] == pytest.approx(np.sqrt(100.0 * r), rel=1e-4)
