"""Test robots as URDFs, written from the manufacturers' published kinematic parameters, and an
FK that is not ours (Pinocchio's) to judge them.

- UR5e: Universal Robots, "DH parameters for calculations of kinematics and dynamics"
  (universal-robots.com/articles/ur/application-installation/dh-parameters-for-calculations-of-kinematics-and-dynamics/):
  d1 = 0.1625, a2 = -0.425, a3 = -0.3922, d4 = 0.1333, d5 = 0.0997, d6 = 0.0996 m,
  alpha = (pi/2, 0, 0, pi/2, -pi/2, 0). The URDF is laid out as Universal Robots' ROS package
  ``ur_description`` lays it out (base_link, base_link_inertia turned by pi about z, the joints'
  origins from the D-H rows, tool0 as frame 6); ranges +-2 pi, 3.14 rad/s (its
  ``joint_limits.yaml``).
- Franka Emika Panda: Franka, "Robot and interface specifications" (frankaemika.github.io/docs/control_parameters.html):
  modified (Craig) D-H a = (0, 0, 0, 0.0825, -0.0825, 0, 0.088), d = (0.333, 0, 0.316, 0, 0.384, 0, 0),
  alpha = (0, -pi/2, pi/2, pi/2, -pi/2, pi/2, pi/2), flange d = 0.107 m; the joint limits of the same page
  (position, velocity, acceleration, jerk).
"""

from __future__ import annotations

import math

import numpy as np

PI = math.pi

UR5E_DH = np.array([  # standard D-H, mm: d, a, alpha, offset
    [162.5, 0.0, PI / 2, 0.0],
    [0.0, -425.0, 0.0, 0.0],
    [0.0, -392.2, 0.0, 0.0],
    [133.3, 0.0, PI / 2, 0.0],
    [99.7, 0.0, -PI / 2, 0.0],
    [99.6, 0.0, 0.0, 0.0],
])
UR5E_JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]


def _joint(name, parent, child, xyz, rpy, kind="revolute", lo=-2 * PI, hi=2 * PI, vel=3.14, axis="0 0 1"):
    limit = "" if kind in ("fixed", "continuous") else f'<limit lower="{lo!r}" upper="{hi!r}" velocity="{vel!r}" effort="150"/>'
    ax = "" if kind == "fixed" else f'<axis xyz="{axis}"/>'
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz[0]!r} {xyz[1]!r} {xyz[2]!r}" rpy="{rpy[0]!r} {rpy[1]!r} {rpy[2]!r}"/>{ax}{limit}</joint>')


def ur5e_urdf() -> str:
    d1, a2, a3, d4, d5, d6 = 0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996
    links = ["base_link", "base_link_inertia", "shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link",
             "wrist_2_link", "wrist_3_link", "flange", "tool0", "base"]
    out = ['<?xml version="1.0"?>', '<robot name="ur5e">'] + [f'<link name="{n}"/>' for n in links]
    out += [
        _joint("base_link-base_link_inertia", "base_link", "base_link_inertia", (0, 0, 0), (0, 0, PI), "fixed"),
        _joint("base_link-base_fixed_joint", "base_link", "base", (0, 0, 0), (0, 0, PI), "fixed"),
        _joint("shoulder_pan_joint", "base_link_inertia", "shoulder_link", (0, 0, d1), (0, 0, 0)),
        _joint("shoulder_lift_joint", "shoulder_link", "upper_arm_link", (0, 0, 0), (PI / 2, 0, 0)),
        _joint("elbow_joint", "upper_arm_link", "forearm_link", (a2, 0, 0), (0, 0, 0), lo=-PI, hi=PI),
        _joint("wrist_1_joint", "forearm_link", "wrist_1_link", (a3, 0, d4), (0, 0, 0)),
        _joint("wrist_2_joint", "wrist_1_link", "wrist_2_link", (0, -d5, d5 * math.cos(PI / 2)), (PI / 2, 0, 0)),
        _joint("wrist_3_joint", "wrist_2_link", "wrist_3_link", (0, d6, -d6 * math.cos(PI / 2)), (PI / 2, PI, PI)),
        _joint("wrist_3-flange", "wrist_3_link", "flange", (0, 0, 0), (0, -PI / 2, -PI / 2), "fixed"),
        _joint("flange-tool0", "flange", "tool0", (0, 0, 0), (PI / 2, 0, PI / 2), "fixed"),
    ]
    return "\n".join(out + ["</robot>"])


# UR5e: a MoveIt joint_limits.yaml (ur_moveit_config gives velocities; the accelerations here
# are the test's choice, as MoveIt users set them).
UR5E_LIMITS_YAML = "joint_limits:\n" + "".join(
    f"  {n}:\n    has_velocity_limits: true\n    max_velocity: 3.14\n    has_acceleration_limits: true\n    max_acceleration: {a}\n"
    for n, a in zip(UR5E_JOINTS, (2.0, 2.0, 3.0, 4.0, 4.0, 4.0)))

PANDA_A = (0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088)
PANDA_D = (0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0)
PANDA_ALPHA = (0.0, -PI / 2, PI / 2, PI / 2, -PI / 2, PI / 2, PI / 2)
PANDA_FLANGE_D = 0.107
PANDA_Q_LO = (-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973)
PANDA_Q_HI = (2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973)
PANDA_V = (2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100)
PANDA_A_MAX = (15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0)
PANDA_J_MAX = (7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0)
PANDA_JOINTS = [f"panda_joint{i}" for i in range(1, 8)]


def panda_urdf() -> str:
    """Modified D-H row i as a URDF joint: ``RotX(alpha) TransX(a) RotZ(q) TransZ(d)`` =
    origin ``xyz = (a, -d sin alpha, d cos alpha)``, ``rpy = (alpha, 0, 0)``, axis z (as Franka's
    ``franka_description`` writes it); the flange and a hand TCP fixed after joint 7, and the two
    fingers as prismatic joints, so that the chain to the hand needs tip_link."""
    links = ["panda_link0"] + [f"panda_link{i}" for i in range(1, 9)] + ["panda_hand", "panda_hand_tcp", "panda_leftfinger", "panda_rightfinger"]
    out = ['<?xml version="1.0"?>', '<robot name="panda">'] + [f'<link name="{n}"/>' for n in links]
    for i in range(7):
        a, d, al = PANDA_A[i], PANDA_D[i], PANDA_ALPHA[i]
        out.append(_joint(PANDA_JOINTS[i], f"panda_link{i}", f"panda_link{i + 1}", (a, -d * math.sin(al), d * math.cos(al)), (al, 0, 0),
                          lo=PANDA_Q_LO[i], hi=PANDA_Q_HI[i], vel=PANDA_V[i]))
    out += [
        _joint("panda_joint8", "panda_link7", "panda_link8", (0, 0, PANDA_FLANGE_D), (0, 0, 0), "fixed"),
        _joint("panda_hand_joint", "panda_link8", "panda_hand", (0, 0, 0), (0, 0, -PI / 4), "fixed"),
        _joint("panda_hand_tcp_joint", "panda_hand", "panda_hand_tcp", (0, 0, 0.1034), (0, 0, 0), "fixed"),
        _joint("panda_finger_joint1", "panda_hand", "panda_leftfinger", (0, 0, 0.0584), (0, 0, 0), "prismatic", 0.0, 0.04, 0.2, "0 1 0"),
        _joint("panda_finger_joint2", "panda_hand", "panda_rightfinger", (0, 0, 0.0584), (0, 0, 0), "prismatic", 0.0, 0.04, 0.2, "0 -1 0"),
    ]
    return "\n".join(out + ["</robot>"])


PANDA_LIMITS = {"joint_limits": {n: {"has_acceleration_limits": True, "max_acceleration": a, "has_jerk_limits": True, "max_jerk": j}
                                 for n, a, j in zip(PANDA_JOINTS, PANDA_A_MAX, PANDA_J_MAX)}}


class PinocchioFk:
    """Forward kinematics of a URDF by Pinocchio (not ours): the pose of ``tip`` times ``tool``
    (mm) for configurations ``(N, p)`` of the chain's joints ``joints`` (others held at 0)."""

    def __init__(self, xml: str, joints: list[str], tip: str, tool: np.ndarray | None = None):
        import pinocchio as pin

        self.pin = pin
        self.model = pin.buildModelFromXML(xml)
        self.data = self.model.createData()
        self.frame = self.model.getFrameId(tip)
        self.slots = [self.model.joints[self.model.getJointId(n)].idx_q for n in joints]
        self.tool = np.eye(4) if tool is None else np.asarray(tool, float)

    def poses(self, q: np.ndarray) -> np.ndarray:
        q = np.atleast_2d(q)
        out = np.empty((len(q), 4, 4))
        full = np.zeros(self.model.nq)
        for i, row in enumerate(q):
            full[self.slots] = row
            self.pin.framesForwardKinematics(self.model, self.data, full)
            m = self.data.oMf[self.frame].homogeneous.copy()
            m[:3, 3] *= 1000.0
            out[i] = m @ self.tool
        return out

    def fk(self, q: np.ndarray) -> np.ndarray:
        return self.poses(q)[:, :3, 3]
