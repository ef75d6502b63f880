"""Controller output (issue 14, item 5): ROS 2 ``trajectory_msgs/msg/JointTrajectory`` as data,
as YAML and as an MCAP bag, read back by tools that are not ours; and the CLI writing them for
a robot from a URDF."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import cobotraj as ct
from cobotraj import ros
from urdf_robots import UR5E_JOINTS, UR5E_LIMITS_YAML, ur5e_urdf

Q_START = np.array([0.3, -1.6, 1.6, -1.57, -1.57, 0.0])


@pytest.fixture(scope="module")
def traj() -> ct.Trajectory:
    robot = ct.Robot.from_urdf(ur5e_urdf(), a_max=2.0)
    th = np.linspace(0.0, 2 * np.pi, 73)
    path = robot.fk(Q_START) + np.column_stack([50 * np.cos(th) - 50, 50 * np.sin(th), np.zeros_like(th)])
    return ct.plan(path, robot, 200.0, 100.0, q_start=Q_START)


def test_joint_trajectory_fields(traj):
    m = traj.to_joint_trajectory(100.0)
    assert m["joint_names"] == UR5E_JOINTS and m["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}
    pts = m["points"]
    t = np.array([p["time_from_start"]["sec"] + 1e-9 * p["time_from_start"]["nanosec"] for p in pts])
    assert t[0] == 0.0 and abs(t[-1] - traj.duration) <= 1e-9 and np.all(np.diff(t) > 0)
    assert np.max(np.diff(t)) <= 0.01 + 1e-9 and len(pts) == int(np.ceil(traj.duration * 100.0)) + 1
    for p in pts:
        assert all(isinstance(p["time_from_start"][k], int) for k in ("sec", "nanosec")) and 0 <= p["time_from_start"]["nanosec"] < 10**9
        assert len(p["positions"]) == len(p["velocities"]) == len(p["accelerations"]) == 6 and p["effort"] == []
    k = len(pts) // 3
    assert np.allclose(pts[k]["positions"], traj.q(t[k]), atol=1e-12)
    assert np.allclose(pts[k]["velocities"], traj.qd(t[k]), atol=1e-9)
    assert np.allclose(pts[k]["accelerations"], traj.qdd(t[k]), atol=1e-9)
    assert np.allclose(pts[0]["positions"], Q_START, atol=1e-9)
    json.dumps(m)  # plain data


def test_yaml_reads_back(traj, tmp_path):
    yaml = pytest.importorskip("yaml")
    m = traj.to_joint_trajectory(50.0)
    back = yaml.safe_load(ros.write_yaml(m, tmp_path / "jt.yaml").read_text())
    assert back == m


def test_mcap_bag_reads_back_with_rosbags_and_mcap(traj, tmp_path):
    pytest.importorskip("rosbags")
    m = traj.to_joint_trajectory(100.0)
    f = ros.write_bag(m, tmp_path / "bag")
    assert f.exists() and (tmp_path / "bag" / "metadata.yaml").exists()
    from rosbags.highlevel import AnyReader

    with AnyReader([tmp_path / "bag"]) as reader:
        (conn,) = reader.connections
        assert (conn.topic, conn.msgtype) == ("/joint_trajectory", ros.MSG_TYPE)
        msg = reader.deserialize(next(reader.messages())[2], conn.msgtype)
    assert list(msg.joint_names) == UR5E_JOINTS and len(msg.points) == len(m["points"])
    p = msg.points[-1]
    assert (p.time_from_start.sec, p.time_from_start.nanosec) == (m["points"][-1]["time_from_start"]["sec"], m["points"][-1]["time_from_start"]["nanosec"])
    assert np.array_equal(p.positions, m["points"][-1]["positions"])
    # The .mcap file alone, decoded by Foxglove's reader from the schema the bag carries.
    mcap_ros2 = pytest.importorskip("mcap_ros2.reader")
    with open(f, "rb") as fh:
        (rec,) = list(mcap_ros2.read_ros2_messages(fh))
    assert rec.channel.topic == "/joint_trajectory" and rec.schema.name == ros.MSG_TYPE
    assert np.allclose(rec.ros_msg.points[7].velocities, m["points"][7]["velocities"], rtol=0, atol=0)


def test_cli_plans_on_a_urdf_and_writes_the_controller_files(tmp_path):
    pytest.importorskip("yaml")
    urdf = tmp_path / "ur5e.urdf"
    urdf.write_text(ur5e_urdf())
    (tmp_path / "joint_limits.yaml").write_text(UR5E_LIMITS_YAML)
    robot = ct.Robot.from_urdf(urdf, joint_limits=tmp_path / "joint_limits.yaml")
    p0 = robot.fk(Q_START)
    path = p0 + np.column_stack([np.linspace(0, -100, 21), np.linspace(0, 50, 21), np.zeros(21)])
    csv = tmp_path / "path.csv"
    np.savetxt(csv, path, delimiter=",", header="x,y,z", comments="")
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "cobotraj", "plan", str(csv), "--robot", str(urdf), "--q-start", ",".join(map(repr, Q_START.tolist())), "--out", str(out), "--json"]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    doc = json.loads(res.stdout)
    assert doc["input"]["robot"].startswith("ur5e.urdf (6 joints, URDF base_link to tool0")
    for name in ("trajectory.csv", "report.json", "joint_trajectory.yaml"):
        assert (out / name).exists(), name
    import yaml

    m = yaml.safe_load((out / "joint_trajectory.yaml").read_text())
    assert m["joint_names"] == UR5E_JOINTS and np.allclose(m["points"][0]["positions"], Q_START, atol=1e-9)
    if pytest.importorskip("rosbags"):
        assert (out / "joint_trajectory_bag" / "joint_trajectory_bag.mcap").exists()
    # Without acceleration limits beside it, a URDF is refused, saying what to give.
    (tmp_path / "joint_limits.yaml").unlink()
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert res.returncode == 2 and "carries no acceleration limits" in res.stderr
    res = subprocess.run(cmd + ["--joint-a-max", "2.0", "--q-start", "0,0,0,0,0,0"], capture_output=True, text=True, timeout=300)
    assert res.returncode == 2 and "from where q_start puts the tool" in res.stderr


def test_batch_writes_the_controller_files_only_when_asked(tmp_path):
    pytest.importorskip("yaml")
    pts = np.asarray(ct.reference_path())[:60]
    (tmp_path / "in").mkdir()
    np.savetxt(tmp_path / "in" / "a.csv", pts, delimiter=",", header="x,y,z", comments="")
    for flag, want in (([], False), (["--ros"], True)):
        out = tmp_path / f"out{len(flag)}"
        res = subprocess.run([sys.executable, "-m", "cobotraj", "batch", str(tmp_path / "in"), "--out", str(out), *flag],
                             capture_output=True, text=True, timeout=300)
        assert res.returncode == 0, res.stderr
        assert (out / "a" / "joint_trajectory.yaml").exists() == want, sorted(p.name for p in out.rglob("*"))
