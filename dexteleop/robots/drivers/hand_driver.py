"""What the robot needs from one hand: 22 joint targets in; joints and fingertip tactile out.

Tactile output is per fingertip (thumb, index, middle, ring, pinky) in that fingertip's
**pad frame**: the ``<side>_<finger>_pad`` site of the robot model (origin at the pad centre,
axes of the site). The robot converts it to the world frame with the pad poses of its
kinematics, so the sim and the real hands yield the same world-frame features.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

NUM_HAND_JOINTS = 22
NUM_HAND_FINGERS = 5


@dataclass(frozen=True)
class HandTactile:
    """Fingertip tactile sample of one hand, pad frames.

    Attributes:
        force: force acting on each fingertip pad (5, 3) [N], pad frame; zero without contact.
        point: contact point (5, 3) [m], pad frame; the origin (pad centre) without contact.
        contact: whether each pad touches something (5,).
    """

    force: NDArray[np.float64]
    point: NDArray[np.float64]
    contact: NDArray[np.bool_]

    def __post_init__(self) -> None:
        for name, shape in (("force", (5, 3)), ("point", (5, 3)), ("contact", (5,))):
            arr = getattr(self, name)
            if np.shape(arr) != shape:
                raise ValueError(f"HandTactile.{name} has shape {np.shape(arr)}; expected {shape}")
        if not (np.all(np.isfinite(self.force)) and np.all(np.isfinite(self.point))):
            raise ValueError("HandTactile force and point must be finite")

    @classmethod
    def none(cls) -> HandTactile:
        """No contact on any pad."""
        return cls(np.zeros((5, 3)), np.zeros((5, 3)), np.zeros(5, dtype=bool))


@runtime_checkable
class HandDriver(Protocol):
    """Position control of one 22-joint hand with fingertip tactile sensing."""

    name: str

    def connect(self) -> None:
        """Open the device; afterwards reads work."""

    def disconnect(self) -> None:
        """Hold the current pose and close the device. Idempotent."""

    def send_joint_targets(self, q: ArrayLike) -> None:
        """Command 22 joint targets [rad], canonical hand joint order (non-blocking)."""

    def joint_positions(self) -> NDArray[np.float64]:
        """Measured joints (22,) [rad], canonical hand joint order."""
        ...

    def tactile(self) -> HandTactile:
        """The latest fingertip tactile sample (pad frames)."""
        ...

    def is_connected(self) -> bool:
        """The device answers."""
        ...

    def deformation_maps(self) -> NDArray[np.uint8]:
        """The latest fingertip deformation maps (5, 240, 240) uint8, thumb..pinky
        (``DEFORM_SHAPE``; level 255 = ``DEFORM_RANGE_MM``); blank where none arrived."""
        ...


def as_hand_target(q: ArrayLike) -> NDArray[np.float64]:
    """Check and convert a 22-joint target; raises ``ValueError`` naming what was received."""
    a = np.asarray(q, dtype=float)
    if a.shape != (NUM_HAND_JOINTS,) or not np.all(np.isfinite(a)):
        raise ValueError(
            f"hand target must be {NUM_HAND_JOINTS} finite angles [rad]; got shape {a.shape}"
        )
    return a
