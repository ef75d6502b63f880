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
DURATION_HEX = "0x1.178a4428e854ep+4"  # 17.471256408495996 s
TIME_SCALE_HEX = "0x1.ff14295a1525fp-1"
KNOTS_SHA256 = "7653cb5e48aa6933a7951848f15f2e76051667db18c0a735fa7ac8cb5b4aea8e"  # (696,)
CONTROL_POINTS_SHA256 = "f5882cea206ee3843314e76b93ce6a614180921c5531444d8ce8708ea3c75e23"  # (690, 4)


def digest(a: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(a, dtype=np.float64).tobytes()).hexdigest()


def test_reference_trajectory_is_bitwise_pinned():
    traj = ct.plan(ct.reference_path(), ct.Robot.paper_arm(tool_length=60.0), v_max=200.0, a_max=100.0)
    assert traj.duration.hex() == DURATION_HEX
    assert traj.time_scale.hex() == TIME_SCALE_HEX
    assert traj.knots.shape == (696,) and digest(traj.knots) == KNOTS_SHA256
    assert traj.control_points.shape == (690, 4) and digest(traj.control_points) == CONTROL_POINTS_SHA256
