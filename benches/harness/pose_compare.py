"""The UR5e pose plan against the Robotics Toolbox's Cartesian route, judged by one checker.

    python benches/harness/pose_compare.py [--repeat 7] [--out benches/results/pose_compare.md]

The robot is the UR5e of ``tests/urdf_robots.py`` (a URDF laid out as Universal Robots'
``ur_description``, from UR's published D-H table): cobotraj loads the URDF, the Robotics
Toolbox gets the same D-H table as a ``DHRobot`` (its base turned by pi about z, as
``base_link`` is in the URDF; the script checks that both FKs agree to 1e-9 mm first).

Paths (poses as (N, 7): x, y, z, qx, qy, qz, qw), from ``q_start = [0.3, -1.6, 1.6, -1.57,
-1.57, 0]``:
- ``line+turn``: 150 mm along y while the tool turns 90 degrees about its own axis (21 poses);
- ``circle``: the issue's 100 mm circle (73 poses), the start orientation held;
- ``arc+tilt``: a half circle of 60 mm radius, the tool tilting 0.4 rad about its x axis (25 poses).

Planners:
- cobotraj: ``ct.plan(poses, robot, 200, 100, q_start=..., w_max=1, alpha_max=4)``;
- RTB: per pair of consecutive poses ``ctraj(T_i, T_i+1, s=s(t))`` with ``s`` a rest-to-rest
  trapezoid at the same tool limits (v_max 200 mm/s, a_max 100 mm/s^2 along the segment; the
  Toolbox's Cartesian route stops at every pose), sampled at 1 kHz, and ``ikine_LM`` of every
  sample seeded with the previous solution, to a tolerance of 1e-10 (``IK_TOL``).

The checker (the same for both): joint and tool limits by ``checker.check`` at 1 kHz (RTB's
samples; cobotraj's trajectory sampled at the same rate), and the orientation: the angle of the
tool (cobotraj's FK of the sampled joints) from the path's orientation (scipy's Slerp between
the two poses of the segment the sample is on in time, at the projection on it).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parents[1] / "tests"))  # the test robots' URDFs

import cobotraj as ct  # noqa: E402
import checker  # noqa: E402
from timing import stats  # noqa: E402
from urdf_robots import UR5E_DH, ur5e_urdf  # noqa: E402

V_MAX, A_MAX, W_MAX, ALPHA_MAX = 200.0, 100.0, 1.0, 4.0
Q_START = np.array([0.3, -1.6, 1.6, -1.57, -1.57, 0.0])
RATE_HZ = 1000.0
# ikine_LM's tolerance: its default, 1e-6, leaves the joints jittering between samples (on
# line+turn a 2.8 rad/s step, 2800 rad/s^2 by differences); 1e-10 is its best here.
IK_TOL = 1e-10


def paths(robot) -> dict[str, np.ndarray]:
    from scipy.spatial.transform import Rotation

    t0 = robot.fk_pose(Q_START)
    p0, r0 = t0[:3, 3], Rotation.from_matrix(t0[:3, :3])

    def poses(offsets, turns):
        return np.column_stack([p0 + offsets, (r0 * Rotation.from_rotvec(turns)).as_quat()])

    s = np.linspace(0.0, 1.0, 21)[:, None]
    th = np.linspace(0.0, 2 * np.pi, 73)
    circle = np.column_stack([50.0 * (np.cos(th) - 1), 50.0 * np.sin(th), np.zeros_like(th)])
    ph = np.linspace(0.0, np.pi, 25)
    arc = np.column_stack([60.0 * (1 - np.cos(ph)), 60.0 * np.sin(ph), np.zeros_like(ph)])
    return {
        "line+turn": poses(s * [0.0, 150.0, 0.0], s * [0.0, 0.0, np.pi / 2]),
        "circle": poses(circle, np.zeros((73, 3))),
        "arc+tilt": poses(arc, np.linspace(0.0, 1.0, 25)[:, None] * [0.4, 0.0, 0.0]),
    }


def rtb_robot():
    import roboticstoolbox as rtb
    from spatialmath import SE3

    links = [rtb.RevoluteDH(d=d / 1000.0, a=a / 1000.0, alpha=al, offset=off) for d, a, al, off in UR5E_DH]
    return rtb.DHRobot(links, base=SE3.Rz(np.pi), name="UR5e")


def trapezoid(length: float, t: np.ndarray) -> np.ndarray:
    """The fraction of a rest-to-rest move of ``length`` mm done at times ``t`` (s) at V_MAX,
    A_MAX."""
    v = min(V_MAX, np.sqrt(length * A_MAX))
    ta = v / A_MAX
    T = length / v + ta
    d = np.where(t < ta, 0.5 * A_MAX * t**2, np.where(t < T - ta, 0.5 * A_MAX * ta**2 + v * (t - ta), length - 0.5 * A_MAX * (T - t) ** 2))
    return np.clip(d / length, 0.0, 1.0)


def rtb_route(bot, poses: np.ndarray):
    """ctraj per segment + ikine_LM of every 1 kHz sample: (t, q, segment start times)."""
    from roboticstoolbox.tools.trajectory import ctraj
    from scipy.spatial.transform import Rotation
    from spatialmath import SE3

    def se3(p):
        m = np.eye(4)
        m[:3, :3] = Rotation.from_quat(p[3:]).as_matrix()
        m[:3, 3] = p[:3] / 1000.0
        return SE3(m, check=False)

    qs, ts, starts, t_now = [], [], [], 0.0
    q_prev = Q_START.copy()
    for i in range(len(poses) - 1):
        length = float(np.linalg.norm(poses[i + 1, :3] - poses[i, :3]))
        v = min(V_MAX, np.sqrt(length * A_MAX))
        T = length / v + v / A_MAX
        t = np.arange(1 if i else 0, int(np.ceil(T * RATE_HZ)) + 1) / RATE_HZ
        traj = ctraj(se3(poses[i]), se3(poses[i + 1]), s=trapezoid(length, np.minimum(t, T)))
        sol = bot.ikine_LM(traj, q0=q_prev, tol=IK_TOL)
        q = np.asarray(sol.q, float).reshape(-1, 6)
        starts.append(t_now)
        qs.append(q)
        ts.append(t_now + t)
        t_now += float(t[-1])
        q_prev = q[-1]
    starts.append(t_now)
    return np.concatenate(ts), np.vstack(qs), np.array(starts)


def orientation_error(robot, q: np.ndarray, t: np.ndarray, poses: np.ndarray, seg_times: np.ndarray) -> float:
    from scipy.spatial.transform import Rotation, Slerp

    tf = robot.fk_pose(q)
    x, r = tf[:, :3, 3], Rotation.from_matrix(tf[:, :3, :3])
    at = np.clip(np.searchsorted(seg_times, t, side="right") - 1, 0, len(poses) - 2)
    quats = Rotation.from_quat(poses[:, 3:])
    worst = 0.0
    for i in np.unique(at):
        m = at == i
        a, b = poses[i, :3], poses[i + 1, :3]
        d = b - a
        u = np.clip((x[m] - a) @ d / (d @ d), 0.0, 1.0)
        g = Slerp([0.0, 1.0], quats[[i, i + 1]])(u)
        worst = max(worst, float((g.inv() * r[m]).magnitude().max()))
    return worst


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--out", default=str(HERE.parent / "results" / "pose_compare.md"))
    args = ap.parse_args()
    robot = ct.Robot.from_urdf(ur5e_urdf(), a_max=2.0)
    bot = rtb_robot()
    for q in np.random.default_rng(0).uniform(-3, 3, (5, 6)):
        gap = np.abs(bot.fkine(q).A[:3, 3] * 1000.0 - robot.fk(q)).max()
        assert gap < 1e-9, f"the two UR5e models disagree by {gap} mm"
    rows = []
    for name, poses in paths(robot).items():
        plan = lambda: ct.plan(poses, robot, V_MAX, A_MAX, q_start=Q_START, w_max=W_MAX, alpha_max=ALPHA_MAX)  # noqa: E731
        plan()
        ours = stats([_timed(plan) for _ in range(args.repeat)])
        traj = plan()
        s = traj.sample(RATE_HZ)
        ck = checker.check(lambda tt: traj.q(tt), traj.duration, robot, V_MAX, A_MAX, poses[:, :3], rate_hz=RATE_HZ)
        ours_orient = orientation_error(robot, s.q, s.t, poses, traj.times)
        rtb_times = [_timed(lambda: rtb_route(bot, poses)) for _ in range(max(1, args.repeat // 3))]
        t_r, q_r, seg = rtb_route(bot, poses)
        duration_r = float(t_r[-1])
        interp = lambda tt: np.column_stack([np.interp(tt, t_r, q_r[:, j]) for j in range(6)])  # noqa: E731
        ck_r = checker.check(interp, duration_r, robot, V_MAX, A_MAX, poses[:, :3], rate_hz=RATE_HZ)
        rtb_orient = orientation_error(robot, q_r, t_r, poses, seg)
        rows.append((name, len(poses), traj, ours, ck, ours_orient, stats(rtb_times), duration_r, ck_r, rtb_orient))
    lines = [
        "# UR5e pose paths: cobotraj against the Robotics Toolbox's ctraj + ikine_LM",
        "",
        f"`python benches/harness/pose_compare.py --repeat {args.repeat}`; tool limits {V_MAX:g} mm/s, {A_MAX:g} mm/s², "
        f"cobotraj also w_max {W_MAX:g} rad/s, alpha_max {ALPHA_MAX:g} rad/s²; joints: the URDF's 3.14 rad/s, 2 rad/s². "
        "Both judged by `checker.check` at 1 kHz (the ratios; > 1 is a violation) and the orientation check of the module docs. "
        "Compute times are medians in one run on this machine; the ratio is RTB's over cobotraj's.",
        "",
        "| path | poses | planner | compute (median) | duration (s) | worst limit (ratio) | joint acc. | tool acc. | max deviation (mm) | max orientation error (rad) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, n, traj, ours, ck, oo, rtb_t, dur_r, ck_r, ro in rows:
        lr, lr_r = ck["limit_ratios"], ck_r["limit_ratios"]
        lines.append(f"| {name} | {n} | cobotraj | {ours['median_s'] * 1e3:.2f} ms | {traj.duration:.3f} | {ck['worst_limit']} {ck['worst_ratio']:.4f} | "
                     f"{lr['joint_acceleration']:.4f} | {lr['tool_acceleration']:.4f} | {ck['max_deviation_mm']:.2e} | {oo:.2e} |")
        lines.append(f"| | | RTB ctraj + ikine_LM | {rtb_t['median_s'] * 1e3:.1f} ms ({rtb_t['median_s'] / ours['median_s']:.0f}x) | {dur_r:.3f} "
                     f"({dur_r / traj.duration:.2f}x) | {ck_r['worst_limit']} {ck_r['worst_ratio']:.4f} | {lr_r['joint_acceleration']:.4f} | "
                     f"{lr_r['tool_acceleration']:.4f} | {ck_r['max_deviation_mm']:.2e} | {ro:.2e} |")
    text = "\n".join(lines) + "\n"
    Path(args.out).write_text(text)
    print(text)
    return 0


def _timed(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


if __name__ == "__main__":
    raise SystemExit(main())
