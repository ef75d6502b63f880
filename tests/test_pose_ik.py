"""Pose IK a user can trust (issue 14, item 3): the UR family's closed form (8 solutions, the
one nearest the previous joints), damped least squares with null-space motion towards the
previous joints on a 7-joint arm, every step on one branch (a point reached only by a jump is
refused with its index), tolerance 1e-9 mm / 1e-9 rad. Judged by Pinocchio's FK of the same
URDF, not ours."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import cobotraj as ct
from urdf_robots import PANDA_JOINTS, UR5E_DH, UR5E_JOINTS, PinocchioFk, panda_urdf, ur5e_urdf

pytest.importorskip("pinocchio")
Rotation = pytest.importorskip("scipy.spatial.transform").Rotation

UR5E = ct.Robot.from_urdf(ur5e_urdf(), a_max=2.0)
UR5E_REF = PinocchioFk(ur5e_urdf(), UR5E_JOINTS, "tool0")
UR5E_START = np.array([0.3, -1.6, 1.6, -1.57, -1.57, 0.0])
PANDA = ct.Robot.from_urdf(panda_urdf(), tip_link="panda_hand_tcp", a_max=2.0)
PANDA_REF = PinocchioFk(panda_urdf(), PANDA_JOINTS, "panda_hand_tcp")
PANDA_READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


def misses(ref: PinocchioFk, q: np.ndarray, poses: np.ndarray) -> tuple[float, float]:
    """Largest position (mm) and orientation (rad) error of ``q`` against ``poses`` (N, 4, 4)."""
    got = ref.poses(q)
    mm = np.linalg.norm(got[:, :3, 3] - poses[:, :3, 3], axis=1).max()
    rad = Rotation.from_matrix(np.einsum("nji,njk->nik", poses[:, :3, :3], got[:, :3, :3])).magnitude().max()
    return float(mm), float(rad)


def test_which_robots_have_a_closed_form():
    assert UR5E.closed_form_ik == "ur"
    ranges = np.tile([-2 * np.pi, 2 * np.pi], (6, 1))
    assert ct.Robot.from_dh(UR5E_DH, joint_ranges=ranges, a_max=2.0, v_max=3.0).closed_form_ik == "ur"
    assert ct.Robot.paper_arm().closed_form_ik == "paper_arm"
    assert PANDA.closed_form_ik is None


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.floats(-3.0, 3.0), min_size=6, max_size=6), st.integers(0, 2**32 - 1))
def test_the_ur_closed_form_reaches_any_pose_on_the_nearest_branch(q, seed):
    q = np.array(q)
    q[2] = np.clip(q[2], -3.0, 3.0)  # the elbow's range is [-pi, pi]
    jac = UR5E.jacobian(q) * np.array([1.0] * 3 + [1000.0] * 3)[:, None]  # rad -> mm at 1 m
    if np.linalg.cond(jac) > 100.0:
        return  # near a singularity the nearest branch is not unique
    target = UR5E_REF.poses(q)
    near = q + np.random.default_rng(seed).uniform(-0.05, 0.05, 6)
    got = UR5E.ik(target[0], seed=near)
    mm, rad = misses(UR5E_REF, got[None], target)
    assert mm <= 1e-9 and rad <= 1e-9
    # The branch nearest the seed: the configuration the pose came from.
    assert np.abs(got - q).max() < 1e-6
    numerical = UR5E.ik(target[0], seed=near, method="numerical")
    assert np.abs(numerical - got).max() < 1e-6


def spin_path(turn: float, n: int) -> np.ndarray:
    """(n, 4, 4): a 100 mm line in y from the UR5e's start pose, the tool turning by ``turn``
    (rad) about its own z axis on the way."""
    t0 = UR5E_REF.poses(UR5E_START)[0]
    u = np.linspace(0.0, 1.0, n)
    out = np.repeat(t0[None], n, axis=0)
    out[:, :3, :3] = t0[:3, :3] @ Rotation.from_rotvec(np.outer(u * turn, [0.0, 0.0, 1.0])).as_matrix()
    out[:, 1, 3] += 100.0 * u
    return out


def test_a_pose_path_along_one_branch_is_solved_exactly():
    poses = spin_path(3.0, 31)
    q = UR5E.ik(poses, seed=UR5E_START)
    mm, rad = misses(UR5E_REF, q, poses)
    assert mm <= 1e-9 and rad <= 1e-9
    assert np.abs(np.diff(q, axis=0)).max() < 0.2  # no jumps
    assert np.abs(q - UR5E.ik(poses, seed=UR5E_START, method="numerical")).max() < 1e-7


def test_a_path_past_a_joint_range_is_refused_where_the_branch_ends():
    # Wrist 3 turns with the tool, from 0, 7 rad in all: its range [-2 pi, 2 pi] ends on the
    # way. Another solution exists there (a turn back, or the shoulder and wrist flipped) but
    # is a jump. Where the branch leaves the range: by the same arm's D-H twin with wider
    # ranges, through the numerical IK.
    poses = spin_path(7.0, 71)
    two_pi = f'lower="{-2 * np.pi!r}" upper="{2 * np.pi!r}"'
    assert two_pi in ur5e_urdf()
    wide = ct.Robot.from_urdf(ur5e_urdf().replace(two_pi, 'lower="-9.5" upper="9.5"'), a_max=2.0)
    free = wide.ik(poses, seed=UR5E_START, method="numerical")
    first_out = int(np.argmax(np.abs(free[:, 5]) > 2 * np.pi))
    assert 50 < first_out < 70
    with pytest.raises(ct.BranchJumpError, match=f"point {first_out} .*joint 5 reaches its range bound, 6.283185 rad") as e:
        UR5E.ik(poses, seed=UR5E_START)
    assert e.value.index == first_out
    with pytest.raises((ct.BranchJumpError, ct.JointRangeError)) as e:
        UR5E.ik(poses, seed=UR5E_START, method="numerical")
    assert e.value.index == first_out
    # The planner says the same about the input point, and ct.problems lists it.
    with pytest.raises(ct.BranchJumpError) as e:
        ct.plan(poses, UR5E, 200.0, 100.0, q_start=UR5E_START)
    assert e.value.index == first_out
    found = ct.problems(poses, UR5E, 200.0, 100.0, q_start=UR5E_START)
    assert [(p.kind, p.index) for p in found] == [("branch_jump", first_out)]


def test_the_panda_takes_the_pose_nearest_the_previous_joints():
    # On each pose's self-motion manifold the solution is where the distance to the previous
    # point's joints is stationary: the step has no null-space component (Jacobian by
    # Pinocchio).
    import pinocchio as pin

    t0 = PANDA_REF.poses(PANDA_READY)[0]
    n = 41
    u = np.linspace(0.0, 1.0, n)
    poses = np.repeat(t0[None], n, axis=0)
    poses[:, :3, 3] += np.outer(u, [80.0, -120.0, -60.0])
    poses[:, :3, :3] = Rotation.from_rotvec(np.outer(u, [0.3, -0.2, 0.5])).as_matrix() @ t0[:3, :3]
    q = PANDA.ik(poses, seed=PANDA_READY)
    mm, rad = misses(PANDA_REF, q, poses)
    assert mm <= 1e-9 and rad <= 1e-9
    ref = PANDA_REF
    full = np.zeros(ref.model.nq)
    worst = 0.0
    for k in range(1, n):
        full[ref.slots] = q[k]
        jac = pin.computeFrameJacobian(ref.model, ref.data, full, ref.frame, pin.LOCAL_WORLD_ALIGNED)[:, ref.slots]
        step = q[k] - q[k - 1]
        null = step - np.linalg.pinv(jac) @ (jac @ step)
        worst = max(worst, np.abs(null).max() / np.abs(step).max())
    assert worst < 1e-6
