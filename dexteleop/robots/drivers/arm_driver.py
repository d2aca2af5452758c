"""What the robot needs from one arm: joint targets in; measured joints, mode and safety out.

Implemented by the simulator (:class:`~dexteleop.robots.drivers.sim_drivers.SimArmDriver`),
by UR RTDE (:class:`~dexteleop.robots.drivers.ur_rtde_arm_driver.URRtdeArmDriver`) and by
the test fakes, so every backend runs the same robot code.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray


class ArmFault(StrEnum):
    """Why an arm cannot follow targets now (``ok``: it can)."""

    OK = "ok"
    PROTECTIVE_STOP = "protective_stop"
    EMERGENCY_STOP = "emergency_stop"
    LINK_LOST = "link_lost"
    NOT_RUNNING = "not_running"  # powered off, idle, booting, backdrive, ...
    SAFETY_FAULT = "safety_fault"  # violation, fault, safeguard stop, recovery mode


# UR robot modes (RTDE ``robot_mode``); the sim reports RUNNING.
ROBOT_MODE_NAMES: dict[int, str] = {
    -1: "no_controller",
    0: "disconnected",
    1: "confirm_safety",
    2: "booting",
    3: "power_off",
    4: "power_on",
    5: "idle",
    6: "backdrive",
    7: "running",
    8: "updating_firmware",
}
ROBOT_MODE_RUNNING = 7


@dataclass(frozen=True)
class ArmStatus:
    """One status sample of an arm.

    Attributes:
        fault: the most severe reason the arm cannot follow targets (``ArmFault.OK``: none).
        robot_mode: UR robot mode number (see :data:`ROBOT_MODE_NAMES`).
        safety_bits: UR safety status bits (bit 0 normal, 2 protective stop, 7 e-stop, ...).
        connected: the data link is up.
        servoing: the arm follows streamed targets now (False at rest: before the first
            target, after a watchdog stop, during a fault).
        detail: human-readable context for the fault.
    """

    fault: ArmFault = ArmFault.OK
    robot_mode: int = ROBOT_MODE_RUNNING
    safety_bits: int = 1
    connected: bool = True
    servoing: bool = False
    detail: str = ""

    @property
    def ok(self) -> bool:
        return self.fault is ArmFault.OK


@runtime_checkable
class ArmDriver(Protocol):
    """Position control of one 6-joint arm. Angles in rad, canonical UR joint order."""

    name: str

    def connect(self) -> None:
        """Open the links; afterwards :meth:`joint_positions` and :meth:`status` work."""

    def disconnect(self) -> None:
        """Stop the arm (if it moves) and close the links. Idempotent."""

    def send_joint_targets(self, q: ArrayLike) -> None:
        """Command 6 joint targets [rad] for the next control period (non-blocking)."""

    def joint_positions(self) -> NDArray[np.float64]:
        """Measured joints (6,) [rad]."""
        ...

    def status(self) -> ArmStatus:
        """Robot mode, safety status and link state now."""
        ...

    def stop(self) -> None:
        """Decelerate to rest and stop following targets until the next target arrives."""


def as_arm_target(q: ArrayLike) -> NDArray[np.float64]:
    """Check and convert a 6-joint target; raises ``ValueError`` naming what was received."""
    a = np.asarray(q, dtype=float)
    if a.shape != (6,) or not np.all(np.isfinite(a)):
        raise ValueError(f"arm target must be 6 finite angles [rad]; got {a!r}")
    return a
