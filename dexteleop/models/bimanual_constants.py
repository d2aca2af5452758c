"""The one canonical joint, site and camera naming of the bimanual robot.

Every module that orders joints (models, robot, teleoperator, dataset schema, viewers)
uses :data:`JOINT_NAMES`: left arm (6), left hand (22), right arm (6), right hand (22).
"""

from __future__ import annotations

from dexteleop.models.sharpa_wave_constants import (
    FINGERS,
    SIDES,
    Side,
    hand_joint_names,
)
from dexteleop.models.ur7e_constants import ARM_JOINT_NAMES


def arm_joint_names(side: Side) -> tuple[str, ...]:
    """The 6 prefixed arm joint names, e.g. ``left_shoulder_pan``."""
    return tuple(f"{side}_{n}" for n in ARM_JOINT_NAMES)


JOINT_NAMES: tuple[str, ...] = (
    *arm_joint_names("left"),
    *hand_joint_names("left"),
    *arm_joint_names("right"),
    *hand_joint_names("right"),
)
NUM_JOINTS = 56
assert len(JOINT_NAMES) == NUM_JOINTS

# Index ranges into the 56-vector.
LEFT_ARM = slice(0, 6)
LEFT_HAND = slice(6, 28)
RIGHT_ARM = slice(28, 34)
RIGHT_HAND = slice(34, 56)
ARM_SLICES: dict[Side, slice] = {"left": LEFT_ARM, "right": RIGHT_ARM}
HAND_SLICES: dict[Side, slice] = {"left": LEFT_HAND, "right": RIGHT_HAND}
BRANCH_SLICES: dict[Side, slice] = {"left": slice(0, 28), "right": slice(28, 56)}

# Fingertips in canonical order: left thumb..pinky, right thumb..pinky.
FINGERTIPS: tuple[str, ...] = tuple(f"{s}_{f}" for s in SIDES for f in FINGERS)
NUM_FINGERTIPS = 10
# Fingertips of each hand (left, right): their rows in FINGERTIPS order.
HAND_TIPS: tuple[slice, slice] = (slice(0, 5), slice(5, 10))
FINGERTIP_SITES: tuple[str, ...] = tuple(f"{t}_fingertip" for t in FINGERTIPS)
# Robot observation keys of the fingertip deformation maps (robot.tactile.images).
DEFORM_KEYS: tuple[str, ...] = tuple(f"{t}.deform" for t in FINGERTIPS)

# The robot's LeRobot feature keys, canonical order: joint positions [rad] (observation and
# action), and per fingertip its tactile force [N] and contact point [m] in the world frame
# (x, y, z of one fingertip, then the next).
JOINT_KEYS: tuple[str, ...] = tuple(f"{n}.pos" for n in JOINT_NAMES)
FORCE_KEYS: tuple[str, ...] = tuple(f"{t}.force_{a}" for t in FINGERTIPS for a in "xyz")
CONTACT_KEYS: tuple[str, ...] = tuple(f"{t}.contact_{a}" for t in FINGERTIPS for a in "xyz")
TACTILE_PAD_SITES: tuple[str, ...] = tuple(f"{t}_pad" for t in FINGERTIPS)
TACTILE_PAD_GEOMS: tuple[str, ...] = tuple(f"{t}_pad_geom" for t in FINGERTIPS)
FLANGE_SITES: dict[Side, str] = {s: f"{s}_flange" for s in SIDES}
PALM_SITES: dict[Side, str] = {s: f"{s}_palm" for s in SIDES}
ARM_BASE_BODIES: dict[Side, str] = {s: f"{s}_base" for s in SIDES}

# Cameras in the scene: one head (egocentric) camera and one wrist camera per arm.
HEAD_CAMERA = "head"
WRIST_CAMERAS: dict[Side, str] = {s: f"{s}_wrist" for s in SIDES}
CAMERA_NAMES: tuple[str, ...] = (HEAD_CAMERA, WRIST_CAMERAS["left"], WRIST_CAMERAS["right"])


def joint_index(name: str) -> int:
    """Position of a joint in :data:`JOINT_NAMES`; raises ``KeyError`` naming valid forms."""
    try:
        return _JOINT_INDEX[name]
    except KeyError:
        raise KeyError(
            f"unknown joint {name!r}; expected one of the 56 names such as "
            f"{JOINT_NAMES[0]!r} or {JOINT_NAMES[6]!r}"
        ) from None


_JOINT_INDEX = {n: i for i, n in enumerate(JOINT_NAMES)}

# Robot world: Z up, X forward from the robot towards the table, Y to the robot's left.
# Arm bases (pos [m], quat wxyz): both arms on a bench behind the table, bases tilted
# inwards so that the shoulders reach over the table without self-collision.
TABLE_TOP_Z = 0.75
ARM_BASE_POS: dict[Side, tuple[float, float, float]] = {
    "left": (-0.45, 0.32, 0.80),
    "right": (-0.45, -0.32, 0.80),
}
ARM_BASE_QUAT: dict[Side, tuple[float, float, float, float]] = {
    "left": (1.0, 0.0, 0.0, 0.0),
    "right": (1.0, 0.0, 0.0, 0.0),
}
# Hand mount: the palm frame (``<side>_hand_C_MC``) relative to the arm flange (DH frame 6):
# a pure offset along the flange +Z through the Sharpa wrist adapter, m.
FLANGE_TO_PALM_POS: tuple[float, float, float] = (0.0, 0.0, 0.0295)
FLANGE_TO_PALM_QUAT: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
