"""The generated reference path equals the shared CSV (when it is present)."""

import numpy as np
import pytest

import cobotraj as ct
from helpers import SHARED_REFERENCE


def test_shape_and_closure():
    p = ct.reference_path()
    assert p.shape == (686, 3) and p.dtype == np.float64
    np.testing.assert_array_equal(p[0], p[-1])
    assert np.all(p[:, 2] == 0.0)
    # Anticlockwise: positive signed area (shoelace).
    x, y = p[:, 0], p[:, 1]
    assert 0.5 * np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]) > 0


@pytest.mark.skipif(not SHARED_REFERENCE.exists(), reason="shared/paths/closed_path_686.csv not present")
def test_equals_shared_csv():
    ref = np.loadtxt(SHARED_REFERENCE, delimiter=",", skiprows=1)
    np.testing.assert_allclose(ct.reference_path(), ref, atol=5e-7, rtol=0)
