"""Planning from the robot's joints (issue 14, item 4): ``q_start`` picks the IK branch and the
first configuration, and a path that does not start where it puts the tool is refused."""

from __future__ import annotations

import numpy as np
import pytest

import cobotraj as ct
from urdf_robots import ur5e_urdf

UP = np.array([0.3, -1.6, 1.6, -1.57, -1.57, 0.0])  # UR5e, elbow up (elbow joint > 0)


@pytest.fixture(scope="module")
def ur5e() -> ct.Robot:
    return ct.Robot.from_urdf(ur5e_urdf(), a_max=2.0)


def line_from(p0: np.ndarray, n: int = 30) -> np.ndarray:
    return p0 + np.column_stack([np.linspace(0, -120, n), np.linspace(0, 60, n), np.zeros(n)])


def test_q_start_keeps_its_branch_and_is_the_first_configuration(ur5e):
    p0 = ur5e.fk(UP)
    # The same tool point with the elbow the other way.
    down = ur5e.ik(p0, seed=[0.3, -0.3, -1.6, -2.5, -1.57, 0.0])
    assert np.linalg.norm(ur5e.fk(down) - p0) < 1e-8 and down[2] < 0
    for q_start in (UP, down):
        traj = ct.plan(line_from(p0), ur5e, 200.0, 100.0, q_start=q_start)
        assert np.abs(traj.q(0.0) - q_start).max() < 1e-8
        q = traj.sample(1000.0).q
        assert np.all(np.sign(q[:, 2]) == np.sign(q_start[2])), "the elbow changed branch"


def test_without_q_start_point_0_is_solved_from_zeros(ur5e):
    p0 = ur5e.fk(UP)
    traj = ct.plan(line_from(p0), ur5e, 200.0, 100.0)
    assert np.abs(traj.q(0.0) - ur5e.ik(p0)).max() < 1e-9


def test_a_path_away_from_q_start_says_by_how_much(ur5e):
    p0 = ur5e.fk(UP)
    path = line_from(p0 + [0.0, 0.0, 2.5])
    with pytest.raises(ct.InvalidInput, match=r"point 0 .* is 2\.500000 mm from where q_start puts the tool") as e:
        ct.plan(path, ur5e, 200.0, 100.0, q_start=UP)
    assert e.value.index == 0
    # Within the tolerance it plans, from a configuration next to q_start.
    traj = ct.plan(line_from(p0 + [0.0, 0.0, 0.05]), ur5e, 200.0, 100.0, q_start=UP)
    assert np.abs(traj.q(0.0) - UP).max() < 1e-3
    assert traj.report()["limit_ratios"]["path_deviation"] <= 1.0


@pytest.mark.parametrize(
    "q_start, match, index",
    [
        (np.zeros(5), r"q_start must have shape \(6,\)", None),
        ([0.0, 0.0, np.nan, 0, 0, 0], r"q_start\[2\] = NaN is not finite", 2),
        ([0.0, 0.0, 4.0, 0, 0, 0], r"q_start\[2\] = 4 rad is outside joint 2's range", 2),
        ("up", "q_start", None),
    ],
)
def test_bad_q_start_is_refused_naming_the_joint(ur5e, q_start, match, index):
    path = line_from(ur5e.fk(UP))
    with pytest.raises(ct.InvalidInput, match=match) as e:
        ct.plan(path, ur5e, 200.0, 100.0, q_start=q_start)
    assert e.value.index == index
    problems = ct.problems(path, ur5e, 200.0, 100.0, q_start=q_start)
    assert problems and any(match.split(" ")[0].replace("\\", "") in p.message for p in problems)


def test_validate_and_batch_take_q_start(ur5e):
    p0 = ur5e.fk(UP)
    ct.validate(line_from(p0), ur5e, 200.0, 100.0, q_start=UP)
    with pytest.raises(ct.InvalidInput, match="from where q_start puts the tool"):
        ct.validate(line_from(p0 + 1.0), ur5e, 200.0, 100.0, q_start=UP)
    out = ct.plan_batch([line_from(p0), line_from(p0, 40)], ur5e, 200.0, 100.0, q_start=UP)
    assert all(np.abs(t.q(0.0) - UP).max() < 1e-8 for t in out)


def test_paper_arm_takes_q_start():
    robot = ct.Robot.paper_arm()
    path = np.asarray(ct.reference_path())[:80]
    q0 = robot.ik(path[0])
    traj = ct.plan(path, robot, 200.0, 100.0, q_start=q0)
    assert np.abs(traj.q(0.0) - q0).max() < 1e-9
    with pytest.raises(ct.InvalidInput, match="from where q_start puts the tool"):
        ct.plan(path, robot, 200.0, 100.0, q_start=q0 + [0.1, 0, 0, 0])
