"""The reference path's trajectory, pinned bit for bit: duration, knots and control points.

A change of structure (moving code between modules, sharing a piece that stood twice) must not
change a single bit of the planned trajectory. A change that is meant to change the planner
changes these digests in the same commit, and says why in its message.
"""

from __future__ import annotations

import hashlib

import numpy as np

import cobotraj as ct

# Planned on the paper arm (60 mm pen), v_max 200 mm/s, a_max 100 mm/s².
DURATION_HEX = "0x1.178e2a4870015p+4"  # 17.47220829292208 s
TIME_SCALE_HEX = "0x1.ff184bc2f417ep-1"
KNOTS_SHA256 = "23f1d8af9d9a4822eaccfff3d37cab2c11b1002899eae4d595a76e5bf20b2e13"  # (696,)
CONTROL_POINTS_SHA256 = "1765b52fd962bff2a8dc76fda27863b167fee01d26a011518d1481441f03ba77"  # (690, 4)


def digest(a: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(a, dtype=np.float64).tobytes()).hexdigest()


def test_reference_trajectory_is_bitwise_pinned():
    traj = ct.plan(ct.reference_path(), ct.Robot.paper_arm(tool_length=60.0), v_max=200.0, a_max=100.0)
    assert traj.duration.hex() == DURATION_HEX
    assert traj.time_scale.hex() == TIME_SCALE_HEX
    assert traj.knots.shape == (696,) and digest(traj.knots) == KNOTS_SHA256
    assert traj.control_points.shape == (690, 4) and digest(traj.control_points) == CONTROL_POINTS_SHA256
