"""Controller output: a trajectory as ROS 2's ``trajectory_msgs/msg/JointTrajectory``.

:func:`joint_trajectory` gives the message's fields as plain Python data (what
``Trajectory.to_joint_trajectory`` returns); :func:`write_yaml` writes them as YAML (PyYAML) and
:func:`write_bag` as a rosbag2 bag in MCAP storage (``rosbags``: its own ROS 2 message
definitions and CDR serializer), which ``ros2 bag play``, Foxglove and any MCAP reader open.
Both writers need the ``ros`` extra: ``pip install 'cobotraj[ros]'``. Units: rad, rad/s,
rad/s², and ``time_from_start`` as ``sec`` + ``nanosec``.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from .trajectory import Trajectory

__all__ = ["joint_trajectory", "write_yaml", "write_bag", "ROS_HINT", "MSG_TYPE"]

ROS_HINT = "pip install 'cobotraj[ros]'"
MSG_TYPE = "trajectory_msgs/msg/JointTrajectory"
TOPIC = "/joint_trajectory"


def _duration(t: float) -> dict[str, int]:
    """``builtin_interfaces/Duration`` of ``t`` s, to the nanosecond."""
    sec, nanosec = divmod(int(round(t * 1e9)), 1_000_000_000)
    return {"sec": int(sec), "nanosec": int(nanosec)}


def joint_trajectory(traj: Trajectory, rate_hz: float, frame_id: str = "") -> dict[str, Any]:
    """The fields of a ``JointTrajectory``: ``header`` (stamp 0: "start on receipt"),
    ``joint_names`` (the robot's), and ``points`` sampled at ``rate_hz`` from 0 to the duration,
    both included, each with ``positions``, ``velocities``, ``accelerations``, ``effort`` (empty)
    and ``time_from_start``."""
    s = traj.sample(rate_hz)
    points = [
        {"positions": q.tolist(), "velocities": qd.tolist(), "accelerations": qdd.tolist(), "effort": [], "time_from_start": _duration(float(t))}
        for t, q, qd, qdd in zip(s.t, s.q, s.qd, s.qdd)
    ]
    return {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": frame_id}, "joint_names": list(traj.robot.joint_names), "points": points}


def write_yaml(msg: dict[str, Any], path: str | os.PathLike[str]) -> Path:
    """``msg`` (from :func:`joint_trajectory`) as YAML, the form ``ros2 topic pub`` takes."""
    try:
        import yaml
    except ModuleNotFoundError:
        raise ModuleNotFoundError(f"writing the JointTrajectory as YAML needs PyYAML: {ROS_HINT}") from None
    p = Path(path)
    with open(p, "w", encoding="utf-8") as fh:
        yaml.safe_dump(msg, fh, sort_keys=False, default_flow_style=None, width=120)
    return p


def write_bag(msg: dict[str, Any], path: str | os.PathLike[str], topic: str = TOPIC) -> Path:
    """``msg`` as one message on ``topic`` of a new rosbag2 bag (MCAP storage) in directory
    ``path`` (which must not exist). Returns the ``.mcap`` file's path."""
    try:
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore
    except ModuleNotFoundError:
        raise ModuleNotFoundError(f"writing the JointTrajectory as MCAP needs rosbags: {ROS_HINT}") from None
    ts = get_typestore(Stores.ROS2_HUMBLE)
    t = ts.types
    jt, point = t[MSG_TYPE], t["trajectory_msgs/msg/JointTrajectoryPoint"]
    header, time, duration = t["std_msgs/msg/Header"], t["builtin_interfaces/msg/Time"], t["builtin_interfaces/msg/Duration"]
    f64 = lambda v: np.asarray(v, dtype=np.float64)  # noqa: E731 - the CDR arrays
    obj = jt(
        header=header(stamp=time(**msg["header"]["stamp"]), frame_id=msg["header"]["frame_id"]),
        joint_names=list(msg["joint_names"]),
        points=[
            point(positions=f64(p["positions"]), velocities=f64(p["velocities"]), accelerations=f64(p["accelerations"]), effort=f64(p["effort"]),
                  time_from_start=duration(**p["time_from_start"]))
            for p in msg["points"]
        ],
    )
    out = Path(path)
    with Writer(out, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conn = w.add_connection(topic, MSG_TYPE, typestore=ts)
        w.write(conn, 0, ts.serialize_cdr(obj, MSG_TYPE))
    return out / f"{out.name}.mcap"
