"""Operator vision for holding a cup: the operator keeps the cup they hold upright.

A person holding a cup for someone to stir in it watches it: when it leans in the hand
(pads slip, a squeeze turns it, the spoon pushes it) they turn their wrist until it
stands upright again. :class:`UprightServo` models that loop (pure math): the hand's
scripted pose is turned about the held grasp centre by a rotation that integrates the
seen tilt of the cup's axis at a human correction rate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dexteleop.errors import ConfigError
from dexteleop.models.sharpa_wave_constants import Side
from dexteleop.spatial import axis_angle_matrix

_UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class UprightServo:
    """Which hand keeps the cup upright, when, about which point, and how fast.

    Attributes:
        side: the hand holding the cup.
        labels: script phases during which the operator corrects (the correction is kept,
            frozen, in later phases so the hand does not jump back).
        centre_from_wrist: the grasp centre in the wrist frame [m]: the point the hand
            turns about, so the held cup turns in place instead of swinging.
        axis: the view direction of the held object's up axis.
        gain: correction rate [1/s] when the operator gives none (the scripted operator
            uses its correction bandwidth, 2 pi x 0.5 Hz).
        max_angle: largest correction [rad].
    """

    side: Side
    labels: tuple[str, ...]
    centre_from_wrist: tuple[float, float, float]
    axis: str = "cup_up"
    gain: float = 3.14
    max_angle: float = 0.6

    def __post_init__(self) -> None:
        if not self.gain > 0:
            raise ConfigError(f"UprightServo.gain is {self.gain!r} 1/s; expected > 0")
        if not 0 < self.max_angle <= np.pi / 2:
            raise ConfigError(
                f"UprightServo.max_angle is {self.max_angle!r} rad; expected in (0, pi/2]"
            )

    @staticmethod
    def tilt(cup_up: NDArray) -> NDArray:
        """Rotation vector [rad] that turns the seen cup axis ``cup_up`` back to vertical."""
        u = np.asarray(cup_up, float)
        u = u / np.linalg.norm(u)
        axis = np.cross(u, _UP)
        s = float(np.linalg.norm(axis))
        if s < 1e-12:
            return np.zeros(3)
        return axis / s * float(np.arctan2(s, u @ _UP))

    def step(
        self, correction: NDArray, cup_up: NDArray, dt: float, gain: float | None = None
    ) -> NDArray:
        """The next correction (rotation vector, world, rad) after seeing ``cup_up`` for
        ``dt`` s, at ``gain`` [1/s] (the servo's own when None)."""
        k = self.gain if gain is None else gain
        new = np.asarray(correction, float) + k * dt * self.tilt(cup_up)
        n = float(np.linalg.norm(new))
        return new * (self.max_angle / n) if n > self.max_angle else new

    def apply(
        self, correction: NDArray, position: NDArray, R_wrist: NDArray
    ) -> tuple[NDArray, NDArray]:
        """The wrist (position [m], rotation matrix) turned by ``correction`` about the
        grasp centre of the scripted wrist ``position``, ``R_wrist``."""
        c = np.asarray(correction, float)
        ang = float(np.linalg.norm(c))
        if ang < 1e-12:
            return np.asarray(position, float), np.asarray(R_wrist, float)
        Rc = axis_angle_matrix(c, ang)
        pivot = position + R_wrist @ np.asarray(self.centre_from_wrist)
        return pivot + Rc @ (position - pivot), Rc @ R_wrist
