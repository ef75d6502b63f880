"""The IK step alone: cobotraj's ``robot.ik`` against the Robotics Toolbox's ``ikine_LM``
(Python) and ``ik_LM`` (C++) on an RTB model of the same arm, every answer checked with FK.

The RTB model is a ``DHRobot`` built from ``robot.dh`` (standard D-H, mm), the joint ranges, and
``robot.tool`` / ``robot.base``; its FK agrees with cobotraj's (``rtb_arm`` asserts it). Both
solvers get full poses (the paper arm's 4 joints reach a 4-parameter family of poses, so the
pose of the pen held straight down is reachable exactly; see ``pen_poses``), default tolerances,
one point after the other, each seeded with the previous answer (the first with zeros, as
cobotraj), which is how cobotraj's IK walks a path too. What is timed is the loop over the
points, targets built beforehand.

FK errors are measured with cobotraj's FK and with RTB's own ``fkine``: in roboticstoolbox
1.5.0 ``DHRobot.ik_LM`` removes the tool from the target (``Tep * tool.inv()``) and then solves
with a chain that already ends in the tool, so its answers put the tool point off by the tool
(60 mm here) while reporting success.
"""

from __future__ import annotations

import numpy as np

from timing import stats, time_runs


def rtb_arm(robot):
    """The arm as an RTB DHRobot (standard D-H only), FK checked against cobotraj's."""
    import roboticstoolbox as rtb
    from spatialmath import SE3

    if robot.convention != "standard":
        raise ValueError("rtb_arm builds standard D-H chains only")
    links = [rtb.RevoluteDH(d=d, a=a, alpha=al, offset=off, qlim=lim)
             for (d, a, al, off), lim in zip(np.asarray(robot.dh), np.asarray(robot.joint_ranges))]
    arm = rtb.DHRobot(links, tool=SE3(np.asarray(robot.tool)), base=SE3(np.asarray(robot.base)), name="paper_arm")
    q = np.random.default_rng(0).uniform(*np.asarray(robot.joint_ranges).T, size=(8, robot.dof))
    err = max(np.abs(arm.fkine(qi).A - robot.fk_pose(qi)).max() for qi in q)
    if err > 1e-9:
        raise AssertionError(f"RTB model disagrees with cobotraj's FK by {err:g}")
    return arm


def pen_poses(path: np.ndarray) -> np.ndarray:
    """(N, 4, 4) poses of the paper arm at pitch 0 with the tool point on the path: the pen (the
    tool frame's x axis) straight down, its z axis the horizontal joint axis of joints 2-4. The
    D-H table has no lateral offset, so joint 1 is atan2(y, x) of the point."""
    th = np.arctan2(path[:, 1], path[:, 0])
    c, s = np.cos(th), np.sin(th)
    T = np.zeros((len(path), 4, 4))
    T[:, 3, 3] = 1.0
    T[:, 2, 0] = -1.0
    T[:, 0, 1], T[:, 1, 1] = c, s
    T[:, 0, 2], T[:, 1, 2] = s, -c
    T[:, :3, 3] = path
    return T


def run(path, robot, repeat: int, budget_s: float) -> dict:
    """Rows for cobotraj's IK and RTB's two solvers on one path; a 'skipped' reason when RTB is
    missing or the arm is not the paper arm (the poses are the paper arm's)."""
    t_ct = time_runs(lambda: robot.ik(path), max(repeat, 10), budget_s)[0]
    q_ct = np.asarray(robot.ik(path), float)
    rows = [_row("cobotraj", "robot.ik (closed form)", t_ct, t_ct, robot, path, q_ct, q_ct, len(path), None)]
    try:
        import roboticstoolbox  # noqa: F401
    except ImportError as e:
        return {"rows": rows, "skipped": f"roboticstoolbox-python missing ({e}); pip install roboticstoolbox-python"}
    if not robot.is_paper_arm:
        return {"rows": rows, "skipped": "pen_poses are the paper arm's"}
    arm = rtb_arm(robot)
    targets = pen_poses(np.asarray(path, float))
    if np.abs(targets - robot.fk_pose(q_ct)).max() > 1e-9:
        raise AssertionError("pen_poses disagree with the pose of cobotraj's IK")
    q_seed = np.clip(np.zeros(robot.dof), *np.asarray(robot.joint_ranges).T)

    for name, solve in (("ikine_LM", arm.ikine_LM), ("ik_LM", arm.ik_LM)):
        def walk(solve=solve):
            q, out, ok = q_seed, np.empty((len(targets), robot.dof)), 0
            for k, T in enumerate(targets):
                sol = solve(T, q0=q)
                q = np.asarray(sol.q, float)
                out[k] = q
                ok += bool(sol.success)
            return out, ok

        ts, (q_rtb, ok) = time_runs(walk, repeat, budget_s)
        x_rtb = np.array([arm.fkine(qi).t for qi in q_rtb])
        rows.append(_row("RTB", f"DHRobot.{name}", ts, t_ct, robot, path, q_rtb, q_ct, ok, x_rtb))
    return {"rows": rows, "skipped": None}


def _row(planner, variant, ts, t_ct, robot, path, q, q_ct, ok, x_own):
    st = stats(ts)
    err = np.linalg.norm(np.asarray(robot.fk(q)) - path, axis=1)
    return {
        "planner": planner, "variant": variant, "time": st,
        "ratio_to_cobotraj_ik": st["median_s"] / stats(t_ct)["median_s"],
        "points": len(path), "success": int(ok),
        "fk_error_mm": float(err.max()),
        "fk_error_own_mm": None if x_own is None else float(np.linalg.norm(x_own - path, axis=1).max()),
        "joint_diff_rad": float(np.abs(q - q_ct).max()),
        "in_range": bool(np.all((q >= robot.joint_ranges[:, 0] - 1e-9) & (q <= robot.joint_ranges[:, 1] + 1e-9))),
    }
