"""Dry run: drivers that read the hardware but log their commands instead of sending them.

The log (:class:`HardwareCommandLog`) is drained by the robot every tick and written to the
episode's MCAP (``/robot/hardware_command``), so a dry run records exactly what would
have been commanded.
"""

from __future__ import annotations

import threading
import time
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexteleop.robots.drivers.arm_driver import ArmDriver, ArmStatus, as_arm_target
from dexteleop.robots.drivers.hand_driver import HandDriver, HandTactile, as_hand_target


class HardwareCommandLog:
    """Thread-safe list of command records ``{t_monotonic, driver, command, q}``."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._records: list[dict[str, Any]] = []
        self.total = 0

    def add(self, driver: str, command: str, q: NDArray[np.float64] | None = None) -> None:
        rec: dict[str, Any] = {
            "t_monotonic": time.monotonic(),
            "driver": driver,
            "command": command,
        }
        rec["q"] = [] if q is None else np.asarray(q, float).tolist()
        with self._lock:
            self._records.append(rec)
            self.total += 1

    def drain(self) -> list[dict[str, Any]]:
        """The records since the last drain, oldest first."""
        with self._lock:
            out, self._records = self._records, []
        return out


class _DryRunDriver:
    """Shared part of the dry-run wrappers: connection calls go to ``inner``."""

    def __init__(self, inner: ArmDriver | HandDriver, log: HardwareCommandLog) -> None:
        self.inner = inner
        self.log = log
        self.name = inner.name

    def connect(self) -> None:
        self.inner.connect()

    def disconnect(self) -> None:
        self.inner.disconnect()


class DryRunArmDriver(_DryRunDriver):
    """Forwards reads to ``inner``; logs ``send_joint_targets`` and ``stop`` without sending."""

    inner: ArmDriver

    def send_joint_targets(self, q: ArrayLike) -> None:
        self.log.add(self.name, "joint_targets", as_arm_target(q))

    def joint_positions(self) -> NDArray[np.float64]:
        return self.inner.joint_positions()

    def status(self) -> ArmStatus:
        return self.inner.status()

    def stop(self) -> None:
        self.log.add(self.name, "stop")


class DryRunHandDriver(_DryRunDriver):
    """Forwards reads to ``inner``; logs ``send_joint_targets`` without sending."""

    inner: HandDriver

    def is_connected(self) -> bool:
        return self.inner.is_connected()

    def send_joint_targets(self, q: ArrayLike) -> None:
        self.log.add(self.name, "joint_targets", as_hand_target(q))

    def joint_positions(self) -> NDArray[np.float64]:
        return self.inner.joint_positions()

    def tactile(self) -> HandTactile:
        return self.inner.tactile()

    def deformation_maps(self) -> NDArray[np.uint8]:
        return self.inner.deformation_maps()
