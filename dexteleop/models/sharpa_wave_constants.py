"""Sharpa Wave 22-DoF hand: published kinematic and actuator figures.

Figures (joint origins, axes, limits, efforts, masses, position gains, joint friction)
are the vendor's published values for the Sharpa Wave (wave_01). Every joint rotates
about the +Z axis of its child body; the child body frame is placed at ``pos`` with
URDF-style fixed-axis roll-pitch-yaw ``rpy`` relative to the parent body frame.
Body and joint names carry a ``left_``/``right_`` prefix in the models.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

Side = Literal["left", "right"]
SIDES: tuple[Side, Side] = ("left", "right")

FINGERS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "pinky")
PALM_BODY = "hand_C_MC"
DISTAL_BODIES: dict[str, str] = {f: f"{f}_DP" for f in FINGERS}

# Distance from the distal-phalanx frame to the vendor ``*_fingertip`` frame along the
# pad (elastomer) frame's -Y axis, m.
FINGERTIP_OFFSET: dict[str, float] = {
    "thumb": 0.0276109346321216,
    "index": 0.0260092574262507,
    "middle": 0.0260092574262507,
    "ring": 0.0260092574262507,
    "pinky": 0.0260092574262507,
}
# Pad (elastomer) frame orientation in the distal-phalanx frame, URDF rpy [rad].
ELASTOMER_RPY: tuple[float, float, float] = (1.5707963267949, -1.5707963267949, 0.0)
# Fingertip frame orientation in the pad frame, URDF rpy [rad].
FINGERTIP_RPY: tuple[float, float, float] = (1.5707963267949, 1.5707963267949, 0.0)

# Wrist adapter: flange -> wrist (0.5 mm) -> palm (29 mm) along the flange +Z, m.
FLANGE_TO_PALM_Z = 0.0295

# Joint-class dynamics: armature [kg m^2], frictionloss [N m], damping [N m s/rad].
JOINT_CLASS_DYNAMICS: dict[str, tuple[float, float, float]] = {
    "CMC_joint": (0.0032, 0.132, 4.20e-05),
    "PCMC_joint": (0.00012, 0.012, 4.20e-05),
    "MCP_joint": (0.00265, 0.07456, 2.38e-05),
    "PIP_joint": (0.0006, 0.01276, 4.06e-06),
    "DIP_joint": (0.00042, 0.00378738, 1.21e-06),
}


@dataclass(frozen=True)
class HandJoint:
    """One revolute joint of the hand (rotation about the child body's +Z)."""

    name: str
    parent: str
    child: str
    pos: tuple[float, float, float]
    rpy: tuple[float, float, float]
    lower: float
    upper: float
    effort: float
    velocity: float
    kp: float
    joint_class: str


@dataclass(frozen=True)
class BodyInertial:
    """Mass [kg], centre of mass in the body frame [m], principal inertia [kg m^2]."""

    mass: float
    com: tuple[float, float, float]
    inertia: tuple[float, float, float]


# One row per joint; both hands share everything but the joint origin, listed per side
# (the left hand mirrors the right, but the vendor re-chose each mirrored child frame, so
# no single reflection turns one origin into the other):
# (joint, parent body, child body, lower, upper [rad], effort [N m], velocity [rad/s],
#  position gain kp [N m/rad], joint class, right origin, left origin), an origin being
#  (xyz [m], URDF rpy [rad]) of the child frame in the parent frame.
# fmt: off
_JOINTS = (
    ("thumb_CMC_FE", "hand_C_MC", "thumb_CMC_VL", -0.1745, 1.9199, 3.3, 11.84076833, 6.95, "CMC_joint", ((0.01, 0.026, 0.0214), (3.1416, 0.0, 1.5708)), ((0.01, -0.026, 0.0214), (0.0, 0.0, -1.5708))),
    ("thumb_CMC_AA", "thumb_CMC_VL", "thumb_MC", -0.3491, 0.3491, 3.3, 11.84076833, 13.2, "CMC_joint", ((0.0, -0.005, 0.0), (-1.5708, 0.7854, 0.0)), ((0.0, -0.005, 0.0), (1.5708, -0.7854, 0.0))),
    ("thumb_MCP_FE", "thumb_MC", "thumb_MCP_VL", -0.5236, 1.3963, 1.864, 16.07692878, 4.76, "MCP_joint", ((0.065, -0.006, 0.010392), (0.5236, 0.0, 0.0)), ((0.065, -0.006, -0.010392), (-0.5236, 0.0, 0.0))),
    ("thumb_MCP_AA", "thumb_MCP_VL", "thumb_PP", -0.3491, 0.3491, 1.864, 16.07692878, 6.62, "MCP_joint", ((0.0, 0.0, 0.0), (-1.5708, 0.0, 0.0)), ((0.0, 0.0, 0.0), (1.5708, 0.0, 0.0))),
    ("thumb_IP", "thumb_PP", "thumb_DP", 0.0, 1.7453, 0.638, 11.61831603, 0.9, "PIP_joint", ((0.039, 0.0, 0.0), (1.5708, 0.0, 0.0)), ((0.039, 0.0, 0.0), (-1.5708, 0.0, 0.0))),
    ("index_MCP_FE", "hand_C_MC", "index_MCP_VL", -0.17453293, 1.5708, 1.864, 16.07692878, 4.76, "MCP_joint", ((0.001, 0.0303, 0.0959), (0.0, -1.5708, -1.5708)), ((0.001, -0.0303, 0.0959), (0.0, -1.5708, -1.5708))),
    ("index_MCP_AA", "index_MCP_VL", "index_PP", -0.3491, 0.3491, 1.864, 16.07692878, 6.62, "MCP_joint", ((0.0, 0.0, 0.0), (-1.5708, 0.0, 0.0)), ((0.0, 0.0, 0.0), (1.5708, 0.0, 0.0))),
    ("index_PIP", "index_PP", "index_MP", 0.0, 1.7453, 0.638, 11.61831603, 0.9, "PIP_joint", ((0.047, 0.0, 0.0), (1.5708, 0.0, 0.0)), ((0.047, 0.0, 0.0), (-1.5708, 0.0, 0.0))),
    ("index_DIP", "index_MP", "index_DP", 0.0, 1.3963, 0.189369, 14.66594768, 0.9, "DIP_joint", ((0.0315, 0.0, 0.0), (0.0, 0.0, 0.0)), ((0.0315, 0.0, 0.0), (0.0, 0.0, 0.0))),
    ("middle_MCP_FE", "hand_C_MC", "middle_MCP_VL", -0.17453293, 1.5708, 1.864, 16.07692878, 4.76, "MCP_joint", ((0.0, 0.01, 0.0989), (0.0, -1.5708, -1.5708)), ((0.0, -0.01, 0.0989), (0.0, -1.5708, -1.5708))),
    ("middle_MCP_AA", "middle_MCP_VL", "middle_PP", -0.3491, 0.3491, 1.864, 16.07692878, 6.62, "MCP_joint", ((0.0, 0.0, 0.0), (-1.5708, 0.0, 0.0)), ((0.0, 0.0, 0.0), (1.5708, 0.0, 0.0))),
    ("middle_PIP", "middle_PP", "middle_MP", 0.0, 1.7453, 0.638, 11.61831603, 0.9, "PIP_joint", ((0.047, 0.0, 0.0), (1.5708, 0.0, 0.0)), ((0.047, 0.0, 0.0), (-1.5708, 0.0, 0.0))),
    ("middle_DIP", "middle_MP", "middle_DP", 0.0, 1.3963, 0.189369, 14.66594768, 0.9, "DIP_joint", ((0.0315, 0.0, 0.0), (0.0, 0.0, 0.0)), ((0.0315, 0.0, 0.0), (0.0, 0.0, 0.0))),
    ("ring_MCP_FE", "hand_C_MC", "ring_MCP_VL", -0.17453293, 1.5708, 1.864, 16.07692878, 4.76, "MCP_joint", ((0.0015, -0.0103, 0.0929), (0.0, -1.5708, -1.5708)), ((0.0015, 0.0103, 0.0929), (0.0, -1.5708, -1.5708))),
    ("ring_MCP_AA", "ring_MCP_VL", "ring_PP", -0.3491, 0.3491, 1.864, 16.07692878, 6.62, "MCP_joint", ((0.0, 0.0, 0.0), (-1.5708, 0.0, 0.0)), ((0.0, 0.0, 0.0), (1.5708, 0.0, 0.0))),
    ("ring_PIP", "ring_PP", "ring_MP", 0.0, 1.7453, 0.638, 11.61831603, 0.9, "PIP_joint", ((0.047, 0.0, 0.0), (1.5708, 0.0, 0.0)), ((0.047, 0.0, 0.0), (-1.5708, 0.0, 0.0))),
    ("ring_DIP", "ring_MP", "ring_DP", 0.0, 1.3963, 0.189369, 14.66594768, 0.9, "DIP_joint", ((0.0315, 0.0, 0.0), (0.0, 0.0, 0.0)), ((0.0315, 0.0, 0.0), (0.0, 0.0, 0.0))),
    ("pinky_CMC", "hand_C_MC", "pinky_MC", 0.0, 0.2618, 0.5285, 35.07416159, 1.38, "PCMC_joint", ((0.01136, -0.0263, 0.0869), (0.0, 0.0, 3.1416)), ((0.01136, 0.0263, 0.0869), (-3.1416, 0.0, 3.1416))),
    ("pinky_MCP_FE", "pinky_MC", "pinky_MCP_VL", -0.17453293, 1.5708, 1.864, 16.07692878, 4.76, "MCP_joint", ((0.00836, 0.0048, 0.0), (1.5708, -1.5708, 0.0)), ((0.00836, 0.0048, 0.0), (-1.5708, 1.5708, 0.0))),
    ("pinky_MCP_AA", "pinky_MCP_VL", "pinky_PP", -0.3491, 0.3491, 1.864, 16.07692878, 6.62, "MCP_joint", ((0.0, 0.0, 0.0), (-1.5708, 0.0, 0.0)), ((0.0, 0.0, 0.0), (1.5708, 0.0, 0.0))),
    ("pinky_PIP", "pinky_PP", "pinky_MP", 0.0, 1.7453, 0.638, 11.61831603, 0.9, "PIP_joint", ((0.047, 0.0, 0.0), (1.5708, 0.0, 0.0)), ((0.047, 0.0, 0.0), (-1.5708, 0.0, 0.0))),
    ("pinky_DIP", "pinky_MP", "pinky_DP", 0.0, 1.3963, 0.189369, 14.66594768, 0.9, "DIP_joint", ((0.0315, 0.0, 0.0), (0.0, 0.0, 0.0)), ((0.0315, 0.0, 0.0), (0.0, 0.0, 0.0))),
)
# One row per body: (mass [kg], principal inertia [kg m^2], right centre of mass, left
# centre of mass [m]); the centres of mass mirror with the body frames.
_INERTIALS = {
    "hand_C_MC": (0.6506, (0.000674254, 0.000793354, 0.000294753), (-0.00216, 0.00536, 0.04011), (-0.00216, -0.00536, 0.04011)),
    "thumb_CMC_VL": (0.0025, (2.08e-07, 1.39e-07, 2.6e-07), (-0.00065, 0.0002, 0.0), (-0.00065, -0.0002, 0.0)),
    "thumb_MC": (0.13587, (1.922e-05, 4.3621e-05, 4.6191e-05), (0.03643, -0.01024, 0.00517), (0.03643, -0.01024, -0.00517)),
    "thumb_MCP_VL": (8e-05, (6.4e-08, 3.8e-08, 7.9e-08), (-1.29e-09, -1.1e-10, 0.0), (-1.29e-09, 1.1e-10, 0.0)),
    "thumb_PP": (0.03078, (1.255e-06, 6.047e-06, 5.915e-06), (0.021256, -0.00095, -0.00092), (0.021256, -0.00095, 0.00092)),
    "thumb_DP": (0.00788, (3.1462e-07, 1.038e-06, 1.05884e-06), (0.00832, -0.0018, -0.00101), (0.00832, -0.0018, -0.00101)),
    "index_MCP_VL": (0.00221, (1.77e-07, 1.104e-07, 2.23e-07), (-0.0092, 0.0013, 0.0), (-0.0092, -0.0013, 0.0)),
    "index_PP": (0.04741, (2.168e-06, 1.1394e-05, 1.1045e-05), (0.027, 0.00055, 0.00068), (0.027, -0.00055, -0.00068)),
    "index_MP": (0.01824, (5.77e-07, 1.923e-06, 1.9986e-06), (0.01212, -0.00116, 0.00058), (0.01212, -0.00116, 0.00058)),
    "index_DP": (0.00455, (1.343e-07, 2.9365e-07, 2.981e-07), (0.01276, -0.00263, -0.00011), (0.01276, -0.00263, -0.00011)),
    "middle_MCP_VL": (0.00221, (1.77e-07, 1.104e-07, 2.23e-07), (-0.0092, 0.0013, 0.0), (-0.0092, -0.0013, 0.0)),
    "middle_PP": (0.04741, (2.168e-06, 1.1394e-05, 1.1045e-05), (0.027, 0.00055, 0.00068), (0.027, -0.00055, -0.00068)),
    "middle_MP": (0.01824, (5.77e-07, 1.923e-06, 1.9986e-06), (0.01212, -0.00116, 0.00058), (0.01212, -0.00116, 0.00058)),
    "middle_DP": (0.00455, (1.343e-07, 2.9365e-07, 2.981e-07), (0.01276, -0.00263, -0.00011), (0.01276, -0.00263, -0.00011)),
    "ring_MCP_VL": (0.00221, (1.77e-07, 1.104e-07, 2.23e-07), (-0.0092, 0.0013, 0.0), (-0.0092, -0.0013, 0.0)),
    "ring_PP": (0.04741, (2.168e-06, 1.1394e-05, 1.1045e-05), (0.027, 0.00055, 0.00068), (0.027, -0.00055, -0.00068)),
    "ring_MP": (0.01824, (5.77e-07, 1.923e-06, 1.9986e-06), (0.01212, -0.00116, 0.00058), (0.01212, -0.00116, 0.00058)),
    "ring_DP": (0.00455, (1.343e-07, 2.9365e-07, 2.981e-07), (0.01276, -0.00263, -0.00011), (0.01276, -0.00263, -0.00011)),
    "pinky_MC": (0.12541, (3.7226e-05, 4.4739e-05, 1.7056e-05), (0.0107985, 0.00598801, -0.0335125), (0.0107985, 0.00598801, -0.0335125)),
    "pinky_MCP_VL": (0.00221, (1.77e-07, 1.104e-07, 2.23e-07), (-0.0092, 0.0013, 0.0), (-0.0092, -0.0013, 0.0)),
    "pinky_PP": (0.04741, (2.168e-06, 1.1394e-05, 1.1045e-05), (0.027, 0.00055, 0.00068), (0.027, -0.00055, -0.00068)),
    "pinky_MP": (0.01824, (5.77e-07, 1.923e-06, 1.9986e-06), (0.01212, -0.00116, 0.00058), (0.01212, -0.00116, 0.00058)),
    "pinky_DP": (0.00455, (1.343e-07, 2.9365e-07, 2.981e-07), (0.01276, -0.00263, -0.00011), (0.01276, -0.00263, -0.00011)),
}
# Where the vendor's left-hand model differs from the right one beyond the mirror, as
# published (kept, since they are the vendor's figures): body -> (mass [kg], inertia).
_LEFT_DEVIATIONS = {
    "hand_C_MC": (0.6506, (0.000674245, 0.000793354, 0.000294753)),
    "thumb_DP": (0.00988, (3.1462e-07, 1.038e-06, 1.05884e-06)),
}
# fmt: on


def _hand_joints(side: Side) -> tuple[HandJoint, ...]:
    k = 9 if side == "right" else 10
    return tuple(HandJoint(*row[:3], *row[k], *row[3:9]) for row in _JOINTS)


def _hand_inertials(side: Side) -> dict[str, BodyInertial]:
    out = {}
    for body, (mass, inertia, com_right, com_left) in _INERTIALS.items():
        if side == "left":
            mass, inertia = _LEFT_DEVIATIONS.get(body, (mass, inertia))
        out[body] = BodyInertial(mass, com_right if side == "right" else com_left, inertia)
    return out


HAND_JOINTS: dict[Side, tuple[HandJoint, ...]] = {s: _hand_joints(s) for s in SIDES}
HAND_INERTIALS: dict[Side, dict[str, BodyInertial]] = {s: _hand_inertials(s) for s in SIDES}
# Unprefixed joint names in the vendor controller order (same for both sides).
HAND_JOINT_NAMES: tuple[str, ...] = tuple(j.name for j in HAND_JOINTS["right"])
NUM_HAND_JOINTS = 22
assert len(HAND_JOINT_NAMES) == NUM_HAND_JOINTS
assert tuple(j.name for j in HAND_JOINTS["left"]) == HAND_JOINT_NAMES


def hand_joint_names(side: Side) -> tuple[str, ...]:
    """The 22 prefixed joint names of one hand, e.g. ``right_thumb_CMC_FE``."""
    return tuple(f"{side}_{n}" for n in HAND_JOINT_NAMES)


# Fingertip tactile images as the vendor SDK (SharpaWaveSDK 4.6.5) delivers them per
# channel: ``DEFORM`` a deformation map, ``RAW`` the sensor's camera image, both uint8.
DEFORM_SHAPE: tuple[int, int] = (240, 240)
RAW_SHAPE: tuple[int, int] = (240, 320)
DEFORM_RANGE_MM = 3.0
"""Indentation [mm] that a deformation level of 255 stands for in this project's maps (the
vendor's ROS bridge clips its deformation images to 0-3 mm)."""
