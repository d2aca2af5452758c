"""A :class:`RobotBackend` made of drivers: two arms, two hands, cameras, pad poses.

The one backend class of both ``backend=sim`` and ``backend=real``: only the drivers
differ. Tactile samples arrive in pad frames from the hand drivers and leave in the world
frame, posed by ``pad_poses`` (the simulator's site frames in sim, forward kinematics at
the measured joints on hardware).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexteleop.models.bimanual_constants import ARM_SLICES, HAND_SLICES, NUM_JOINTS
from dexteleop.models.sharpa_wave_constants import SIDES, Side
from dexteleop.robots.drivers.arm_driver import ArmDriver, ArmStatus
from dexteleop.robots.drivers.dry_run import HardwareCommandLog
from dexteleop.robots.drivers.hand_driver import HandDriver

logger = logging.getLogger(__name__)

PadPoses = Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]]


class DriverBackend:
    """Joint-space control of the 56 joints through per-device drivers.

    Args:
        arms, hands: drivers by side.
        cameras: camera name -> function returning an (H, W, 3) uint8 RGB image.
        limits: lower and upper joint limits (56,) [rad].
        pad_poses: measured joints (56,) -> pad rotations (10, 3, 3) and positions (10, 3),
            world frame.
        advance: called once per :meth:`step` after the commands went out (the sim steps
            its physics here; hardware runs on its own: None).
        on_connect: called by :meth:`connect` after the drivers (cameras connect here).
        on_reset: called by :meth:`reset` (the sim resets its scene; hardware: None).
        on_close: called by :meth:`close` after the drivers are disconnected.
        clock: backend clock [s] when there is no simulated time.
        command_log: the dry-run log of commands not sent, or None.
        kind: ``sim`` or ``real`` (reporting only).
    """

    def __init__(
        self,
        arms: dict[Side, ArmDriver],
        hands: dict[Side, HandDriver],
        cameras: dict[str, Callable[[], NDArray[np.uint8]]],
        limits: tuple[NDArray[np.float64], NDArray[np.float64]],
        pad_poses: PadPoses,
        *,
        advance: Callable[[], None] | None = None,
        on_connect: Callable[[], None] | None = None,
        on_reset: Callable[[], None] | None = None,
        on_close: Callable[[], None] | None = None,
        clock: Callable[[], float] = time.monotonic,
        command_log: HardwareCommandLog | None = None,
        kind: str = "real",
    ) -> None:
        self.arms = arms
        self.hands = hands
        self.cameras = cameras
        self._limits = (np.asarray(limits[0], float).copy(), np.asarray(limits[1], float).copy())
        self._pad_poses = pad_poses
        self._advance = advance
        self._on_connect = on_connect
        self._on_reset = on_reset
        self._on_close = on_close
        self._clock = clock
        self.command_log = command_log
        self.kind = kind
        self.connected = False

    @property
    def dry_run(self) -> bool:
        return self.command_log is not None

    @property
    def time(self) -> float:
        """Backend clock [s]."""
        return self._clock()

    def connect(self) -> None:
        """Connect every driver; on a failure disconnect those already connected."""
        done: list[Any] = []
        try:
            for side in SIDES:
                for drv in (self.arms[side], self.hands[side]):
                    drv.connect()
                    done.append(drv)
            if self._on_connect is not None:
                self._on_connect()
        except BaseException:
            for drv in reversed(done):
                try:
                    drv.disconnect()
                except Exception as exc:
                    logger.error("%s: disconnect after a failed connect: %s", drv.name, exc)
            raise
        self.connected = True

    def reset(self) -> None:
        if self._on_reset is not None:
            self._on_reset()

    def step(self, q_target: ArrayLike) -> None:
        """Send each driver its part of the 56 targets [rad], then advance (sim)."""
        q = np.asarray(q_target, dtype=float)
        if q.shape != (NUM_JOINTS,):
            raise ValueError(f"q_target has shape {q.shape}; expected ({NUM_JOINTS},)")
        for side in SIDES:
            self.arms[side].send_joint_targets(q[ARM_SLICES[side]])
            self.hands[side].send_joint_targets(q[HAND_SLICES[side]])
        if self._advance is not None:
            self._advance()

    def joint_positions(self) -> NDArray[np.float64]:
        q = np.empty(NUM_JOINTS)
        for side in SIDES:
            q[ARM_SLICES[side]] = self.arms[side].joint_positions()
            q[HAND_SLICES[side]] = self.hands[side].joint_positions()
        return q

    def joint_limits(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return self._limits[0].copy(), self._limits[1].copy()

    def tactile(
        self, q: NDArray[np.float64] | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
        """Fingertip forces (10, 3) [N], contact points (10, 3) [m], world; in contact (10,).

        ``q``: the measured joints to pose the pads with (read now when None).
        """
        samples = [self.hands[s].tactile() for s in SIDES]
        f_pad = np.concatenate([t.force for t in samples])
        p_pad = np.concatenate([t.point for t in samples])
        contact = np.concatenate([t.contact for t in samples])
        R, x = self._pad_poses(self.joint_positions() if q is None else q)
        forces = np.einsum("nij,nj->ni", R, f_pad)
        points = np.einsum("nij,nj->ni", R, p_pad) + x
        return forces, points, contact

    def deformation_maps(self) -> NDArray[np.uint8]:
        """Fingertip deformation maps (10, 240, 240) uint8 in ``FINGERTIPS`` order."""
        return np.concatenate([self.hands[s].deformation_maps() for s in SIDES])

    def render(self, camera: str) -> NDArray[np.uint8]:
        return self.cameras[camera]()

    def arm_status(self) -> dict[Side, ArmStatus]:
        return {s: self.arms[s].status() for s in SIDES}

    def fault(self) -> str | None:
        """A readable description of the arms' faults, or None when both can move."""
        bad = [
            f"{self.arms[s].name}: {st.fault.value} ({st.detail})"
            for s, st in self.arm_status().items()
            if not st.ok
        ]
        hands_down = [self.hands[s].name for s in SIDES if not self.hands[s].is_connected()]
        if hands_down:
            bad.append(f"{', '.join(hands_down)}: link lost")
        return "; ".join(bad) if bad else None

    def drain_commands(self) -> list[dict[str, Any]]:
        """Dry run: the commands logged (not sent) since the last call; else []."""
        return self.command_log.drain() if self.command_log is not None else []

    def close(self) -> None:
        """Stop the arms and disconnect every driver (each attempted even if one fails)."""
        errors = []
        for side in SIDES:
            for drv in (self.arms[side], self.hands[side]):
                try:
                    drv.disconnect()
                except Exception as exc:
                    errors.append(f"{drv.name}: {exc}")
        self.connected = False
        if self._on_close is not None:
            self._on_close()
        if errors:
            logger.error("disconnect errors: %s", "; ".join(errors))
