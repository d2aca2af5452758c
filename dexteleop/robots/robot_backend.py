"""What ``DexTeleopBimanual`` needs from a backend, in sim and on hardware.

:class:`~dexteleop.robots.drivers.driver_backend.DriverBackend` implements it for both:
MuJoCo drivers for the sim; UR RTDE for the arms, the Sharpa SDK for the hands and tactile
pads and LeRobot cameras for the real robot. Same methods, units and frames, so the
robot's features, limits and safety checks stay identical across backends.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray


class RobotBackend(Protocol):
    """Joint-space position control of the 56 canonical joints, tactile and cameras."""

    @property
    def time(self) -> float:
        """Backend clock [s] (simulated time in sim)."""
        ...

    def reset(self) -> None:
        """Bring the robot to its start pose (sim: keyframe and task objects)."""

    def step(self, q_target: ArrayLike) -> None:
        """Apply 56 position targets [rad] for one control period."""

    def joint_positions(self) -> NDArray[np.float64]:
        """Measured joints (56,) [rad], canonical order."""
        ...

    def joint_limits(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Lower and upper joint limits (56,) [rad]."""
        ...

    def tactile(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
        """Fingertip forces (10, 3) [N], contact points (10, 3) [m] (world), in contact (10,)."""
        ...

    def render(self, camera: str) -> NDArray[np.uint8]:
        """One camera image (H, W, 3) uint8 RGB."""
        ...

    def close(self) -> None:
        """Release devices and contexts."""
