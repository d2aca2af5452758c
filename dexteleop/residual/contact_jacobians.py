"""Adapter: contact Jacobians from the pinocchio model at the *measured* joints.

The QP code takes Jacobians as arrays so that it runs unchanged on hardware; this is the
thin bridge to :class:`~dexteleop.models.robot_kinematics.RobotKinematics`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexteleop.models.robot_kinematics import RobotKinematics


class ContactJacobians:
    """Computes (10, 3, 56) contact-point Jacobians at measured joint positions.

    Fingertips without a valid contact point (non-finite) use their fingertip site, so
    the Jacobian is always defined.

    Args:
        kinematics: the robot model; ``RobotKinematics.default()`` when omitted.
    """

    def __init__(self, kinematics: RobotKinematics | None = None) -> None:
        if kinematics is None:
            kinematics = RobotKinematics.default()
        self.kinematics = kinematics

    def compute(self, q_measured: ArrayLike, points_world: ArrayLike) -> NDArray[np.float64]:
        """Jacobians [m/rad] of the contact points (world, m) at ``q_measured`` [rad]."""
        points = np.array(points_world, dtype=float)
        bad = ~np.isfinite(points).all(axis=1)
        if bad.any():
            points[bad] = self.kinematics.fingertip_positions(q_measured)[bad]
        return self.kinematics.contact_jacobians(q_measured, points)

    def fingertip_frames(
        self, q_measured: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """World rotations (10, 3, 3) and positions (10, 3) [m] of the fingertip frames at
        ``q_measured`` [rad] (where the pads are, for the friction cones)."""
        return self.kinematics.fingertip_frames(q_measured)
