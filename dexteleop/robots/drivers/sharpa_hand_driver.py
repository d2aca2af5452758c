"""Sharpa Wave hand over the vendor SDK (``sharpa``, 4.6.5), as a :class:`HandDriver`.

The SDK facts this driver relies on, and where each comes from, are in
:mod:`dexteleop.robots.drivers.sharpa_sdk`; every SDK call goes through that module's
surface (:data:`~dexteleop.robots.drivers.sharpa_sdk.SDK_SURFACE`), and every SDK error
becomes a :class:`HardwareError` naming the call and the SDK's message.

Start-up, as the vendor samples do it: discover the hand (by serial number, or the only
hand of this side), connect, check its side and fingertip tactile, set position control,
speed and current coefficients and the SDK control source, register the tactile callback,
``start()``, wait until the hand is ready and every fingertip channel has sent a frame.
Shutdown: hold where the hand is, ``stop()``, ``destroy()``, disconnect the serial.

Frames. The SDK reports tactile per fingertip channel: the ``F6`` wrench and a
``CONTACT_POINT`` on the deformation image, which ``deform_map_uv`` turns into a point in
the fingertip's elastomer frame [mm]. The driver maps force and point into the robot
model's pad frame ``<side>_<finger>_pad`` with the fixed ``T_pad_el = T_DP_pad^-1 T_DP_el``
(elastomer frame in the distal phalanx from the project's hand figures, checked against
the vendor URDF in the tests); the robot maps pad frames to the world with its forward
kinematics, exactly as for the simulated pads. **Assumed, not documented by the vendor:**
``F6`` is the force on the pad in the elastomer frame (the map's frame).
"""

from __future__ import annotations

import logging
import math
import threading
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexteleop.errors import ConfigError, HardwareError
from dexteleop.models.sharpa_wave_constants import (
    DEFORM_SHAPE,
    ELASTOMER_RPY,
    FINGERS,
    HAND_JOINT_NAMES,
    Side,
)
from dexteleop.robots.drivers import sharpa_sdk
from dexteleop.robots.drivers.hand_driver import NUM_HAND_JOINTS, HandTactile, as_hand_target
from dexteleop.robots.drivers.sharpa_sdk import SDK_JOINT_INDEX, TACTILE_CHANNELS, check
from dexteleop.spatial import quat_to_matrix, rpy_to_matrix

logger = logging.getLogger(__name__)

_SDK_INDEX = np.array(SDK_JOINT_INDEX)


@dataclass
class SharpaHandConfig:
    """One Sharpa Wave hand on the vendor SDK.

    Attributes:
        serial: the hand's serial number (``DeviceInfo.sn``); empty: the only hand of this
            side that the SDK discovers.
        sdk_dir: the SDK checkout's ``linux/`` folder; empty: ``$SHARPA_WAVE_SDK_DIR``, else
            ``sharpa`` must be importable.
        discovery_timeout_s: how long start-up waits for the hand's heartbeat, readiness and
            first tactile frames [s].
        speed_coeff: joint speed coefficient (0-1) set at start-up (vendor sample: 0.3).
        current_coeff: motor current coefficient (0-1) set at start-up (vendor sample: 0.6).
        interpolate: let the hand interpolate between targets (``set_joint_position``'s
            flag); off: each 30 Hz target is tracked directly, as the sim does.
        contact_force_n: a fingertip counts as in contact above this force [N].
        max_tactile_age_s: a fingertip channel whose last frame is older than this [s]
            counts as a lost link (the robot pauses; frames come at 30 Hz).
    """

    serial: str = ""
    sdk_dir: str = ""
    discovery_timeout_s: float = 5.0
    speed_coeff: float = sharpa_sdk.SPEED_COEFF
    current_coeff: float = sharpa_sdk.CURRENT_COEFF
    interpolate: bool = False
    contact_force_n: float = 0.3
    max_tactile_age_s: float = 0.2

    def __post_init__(self) -> None:
        for name in ("speed_coeff", "current_coeff"):
            v = getattr(self, name)
            if not 0.0 < v <= 1.0:
                raise ConfigError(f"Sharpa hand {name}={v}; expected (0, 1]")
        for name in ("discovery_timeout_s", "max_tactile_age_s"):
            if not getattr(self, name) > 0.0:
                raise ConfigError(f"Sharpa hand {name}={getattr(self, name)}; expected > 0 s")
        if self.contact_force_n < 0.0:
            raise ConfigError(
                f"Sharpa hand contact_force_n={self.contact_force_n}; expected >= 0 N"
            )


def elastomer_in_distal() -> dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """Per finger, (R, t) of the elastomer frame in the distal-phalanx frame (hand figures:
    at the phalanx origin, rotated by ``ELASTOMER_RPY``)."""
    R = rpy_to_matrix(ELASTOMER_RPY)
    return {f: (R, np.zeros(3)) for f in FINGERS}


@dataclass
class _Latest:
    """The newest frame of one tactile channel (written by the SDK thread)."""

    ts: float
    frame_id: int
    force: NDArray[np.float64]
    pixel: tuple[int, int] | None
    deform: NDArray[np.uint8] | None
    received: int = 1
    missed: int = 0


def elastomer_frames_from_urdf(
    urdf: Path, side: Side
) -> dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """Per finger, (R, t) of the elastomer frame in the distal-phalanx frame from the URDF."""
    root = ET.parse(urdf).getroot()
    out: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
    for joint in root.iter("joint"):
        child = joint.find("child")
        parent = joint.find("parent")
        if child is None or parent is None:
            continue
        for finger in FINGERS:
            if child.get("link") == f"{side}_{finger}_elastomer" and parent.get("link") == (
                f"{side}_{finger}_DP"
            ):
                origin = joint.find("origin")
                xyz = [
                    float(v)
                    for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()
                ]
                rpy = [
                    float(v)
                    for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()
                ]
                out[finger] = (rpy_to_matrix(rpy), np.array(xyz))
    missing = [f for f in FINGERS if f not in out]
    if missing:
        raise ConfigError(f"{urdf} lacks elastomer frames for fingers {missing}")
    return out


def pad_frames_in_distal(
    model: mujoco.MjModel, side: Side
) -> dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """Per finger, (R, t) of the robot model's pad site in its distal-phalanx body frame."""
    out = {}
    for finger in FINGERS:
        site = model.site(f"{side}_{finger}_pad")
        body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, int(site.bodyid[0]))
        if body != f"{side}_{finger}_DP":
            raise ConfigError(f"pad site of {side} {finger} is on {body!r}; expected the DP body")
        out[finger] = (quat_to_matrix(site.quat), np.asarray(site.pos, dtype=float).copy())
    return out


def elastomer_to_pad(
    pad_in_dp: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]],
    el_in_dp: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]] | None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Stacked (5, 3, 3) rotations and (5, 3) translations of T_pad_el = T_DP_pad^-1 T_DP_el."""
    R = np.empty((5, 3, 3))
    t = np.empty((5, 3))
    for i, finger in enumerate(FINGERS):
        R_p, t_p = pad_in_dp[finger]
        R_e, t_e = el_in_dp[finger] if el_in_dp is not None else (np.eye(3), np.zeros(3))
        R[i] = R_p.T @ R_e
        t[i] = R_p.T @ (t_e - t_p)
    return R, t


class SharpaHandDriver:
    """:class:`HandDriver` for one Sharpa Wave hand over the vendor SDK.

    Args:
        name: e.g. ``left_hand``.
        side: which hand.
        config: serial number, SDK folder and start-up settings.
        pad_from_elastomer: (R (5, 3, 3), t (5, 3)) mapping elastomer-frame vectors and
            points into pad frames (see :func:`elastomer_to_pad`).
        sdk: the ``sharpa`` module (tests pass :class:`~.fake_sharpa.FakeSharpaSdk`);
            default: :func:`~.sharpa_sdk.load_sdk` at connect.
        read_only: never command the hand (dry run): no control mode or source is set.
        clock: wall clock [s] that the SDK's tactile ``ts`` is compared with.
    """

    def __init__(
        self,
        name: str,
        side: Side,
        config: SharpaHandConfig,
        pad_from_elastomer: tuple[NDArray[np.float64], NDArray[np.float64]],
        *,
        sdk: Any | None = None,
        read_only: bool = False,
        clock: Callable[[], float] = time.time,
    ) -> None:
        self.name = name
        self.side = side
        self.config = config
        self.read_only = read_only
        self._sdk = sdk
        self._clock = clock
        self._R, self._t = (np.asarray(a, dtype=float) for a in pad_from_elastomer)
        if self._R.shape != (5, 3, 3) or self._t.shape != (5, 3):
            raise ValueError("pad_from_elastomer must be (5, 3, 3) rotations and (5, 3) offsets")
        self.channels = TACTILE_CHANNELS[side]
        self.wave: Any = None
        self.serial: str | None = None
        self._manager: Any = None
        self._lock = threading.Lock()
        self._latest: dict[int, _Latest] = {}
        self._bad_frames = 0
        self._uv_cache: dict[tuple[int, int, int], NDArray[np.float64] | None] = {}

    # ---------------------------------------------------------------- lifecycle
    def connect(self) -> None:
        if self.wave is not None:
            raise HardwareError(f"{self.name} is already connected")
        sdk = self._sdk if self._sdk is not None else sharpa_sdk.load_sdk(self.config.sdk_dir)
        self._sdk = sdk
        manager = sdk.SharpaWaveManager.get_instance()
        serial = self._discover(sdk, manager)
        try:
            wave = manager.connect(serial)
        except Exception as exc:  # the C++ SDK throws, the binding re-raises
            raise HardwareError(
                f"{self.name}: Sharpa SDK connect({serial!r}) failed: {exc}"
            ) from exc
        self._manager, self.wave, self.serial = manager, wave, serial
        try:
            self._start(sdk, wave)
        except BaseException:
            self._release()
            raise
        q = self.joint_positions()
        logger.info("%s connected (serial %s), joints %s", self.name, serial, np.round(q, 3))

    def _discover(self, sdk: Any, manager: Any) -> str:
        """Serial of this driver's hand, waiting up to ``discovery_timeout_s`` for it."""
        want = self.config.serial
        side = _hand_side(sdk, self.side)
        deadline = time.monotonic() + self.config.discovery_timeout_s
        while True:
            hands = [d for d in manager.get_all_devices() if d.device_type == sdk.DeviceType.HAND]
            if want:
                match = [d for d in hands if d.sn == want]
            else:
                match = [d for d in hands if d.hand_side == side]
                if len(match) > 1:
                    raise HardwareError(
                        f"{self.name}: {len(match)} {self.side} hands found "
                        f"({[d.sn for d in match]}); set robot.real.{self.name}.serial"
                    )
            if match:
                return str(match[0].sn)
            if time.monotonic() >= deadline:
                seen = [(d.sn, _side_name(sdk, d.hand_side)) for d in hands]
                raise HardwareError(
                    f"{self.name}: no Sharpa hand "
                    f"{'with serial ' + repr(want) if want else 'of side ' + self.side} within "
                    f"{self.config.discovery_timeout_s:.0f} s; the SDK sees hands {seen} "
                    "(power the hand, check its network link and robot.real.<side>_hand.serial)"
                )
            time.sleep(0.1)

    def _start(self, sdk: Any, wave: Any) -> None:
        info = wave.get_device_info()
        if info.hand_side != _hand_side(sdk, self.side):
            raise HardwareError(
                f"{self.name}: hand {info.sn} is a {_side_name(sdk, info.hand_side)} hand; "
                f"expected a {self.side} hand (swap the serials of robot.real.*_hand)"
            )
        if not info.has_fingertip_tactile():
            raise HardwareError(
                f"{self.name}: hand {info.sn} (firmware {info.firmware_version}) reports no "
                "fingertip tactile; this robot needs the tactile fingertips"
            )
        if not self.read_only:
            check("set_control_mode", wave.set_control_mode(sdk.ControlMode.POSITION))
            check("set_speed_coeff", wave.set_speed_coeff(self.config.speed_coeff))
            check("set_current_coeff", wave.set_current_coeff(self.config.current_coeff))
            check("set_control_source", wave.set_control_source(sdk.ControlSource.SDK))
        wave.set_tactile_callback(self._on_frame)
        if not wave.start():
            raise HardwareError(
                f"{self.name}: start() of hand {info.sn} failed; software faults "
                f"{list(wave.get_sw_fault_code())} (a busy tactile port is a common cause)"
            )
        deadline = time.monotonic() + self.config.discovery_timeout_s
        while not (wave.is_hand_ready() and self._all_channels_seen()):
            if time.monotonic() >= deadline:
                missing = [c for c in self.channels if c not in self._latest]
                raise HardwareError(
                    f"{self.name}: hand {info.sn} not ready within "
                    f"{self.config.discovery_timeout_s:.0f} s (hand ready "
                    f"{bool(wave.is_hand_ready())}, tactile ready {bool(wave.is_tactile_ready())}, "
                    f"no frame yet from channels {missing})"
                )
            time.sleep(0.01)

    def disconnect(self) -> None:
        if self.wave is None:
            return
        try:
            if not self.read_only:
                # Hold where the hand is rather than keep the last streamed target.
                self.send_joint_targets(self.joint_positions())
        finally:
            self._log_tactile_summary()
            self._release()

    def _release(self) -> None:
        """stop, destroy and disconnect, each attempted; the first error is raised."""
        wave, manager, serial = self.wave, self._manager, self.serial
        self.wave = self._manager = self.serial = None
        errors = []
        for call, fn in (
            ("stop", lambda: wave.stop()),
            ("destroy", lambda: wave.destroy()),
            ("disconnect", lambda: manager.disconnect(serial)),
        ):
            try:
                fn()
            except Exception as exc:
                errors.append(f"{call}: {exc}")
        with self._lock:
            self._latest.clear()
        if errors:
            raise HardwareError(f"{self.name}: shutdown errors: {'; '.join(errors)}")

    def is_connected(self) -> bool:
        if self.wave is None or not self.wave.is_hand_ready():
            return False
        return all(x is not None for x in self._frames())

    # ------------------------------------------------------------------ joints
    def send_joint_targets(self, q: ArrayLike) -> None:
        target = as_hand_target(q)
        if self.read_only:
            return
        sdk_q = np.empty(NUM_HAND_JOINTS)
        sdk_q[_SDK_INDEX] = target
        check(
            "set_joint_position",
            self._require().set_joint_position(sdk_q.tolist(), self.config.interpolate),
        )

    def joint_positions(self) -> NDArray[np.float64]:
        raw = check("get_joint_position_rad", self._require().get_joint_position_rad())
        q = np.asarray(raw, dtype=float)
        if q.shape != (NUM_HAND_JOINTS,) or not np.all(np.isfinite(q)):
            raise HardwareError(
                f"{self.name}: SDK returned {q.shape} joint positions; expected "
                f"{NUM_HAND_JOINTS} finite angles [rad] in the order {HAND_JOINT_NAMES[:3]}..."
            )
        return q[_SDK_INDEX]

    # ----------------------------------------------------------------- tactile
    def _on_frame(self, frame: Any) -> None:
        """SDK thread: keep the newest frame of each of this hand's channels."""
        try:
            channel = int(frame["channel"])
            ts = float(frame["ts"])
            frame_id = int(frame.get("frame_id", -1))
            content = frame["content"]
            f6 = np.asarray(content["F6"], dtype=float).reshape(-1)
            if f6.shape != (6,) or not np.all(np.isfinite(f6)) or not math.isfinite(ts):
                raise ValueError(f"F6 {f6.shape}, ts {ts}")
            pixel = _best_contact_pixel(content.get("CONTACT_POINT"))
            deform = content.get("DEFORM")
            if deform is not None:
                deform = np.asarray(deform, dtype=np.uint8).reshape(DEFORM_SHAPE)
        except (KeyError, TypeError, ValueError) as exc:
            self._bad_frames += 1
            if self._bad_frames == 1:
                logger.warning("%s: malformed tactile frame dropped (%s)", self.name, exc)
            return
        if channel not in self.channels:
            return
        with self._lock:
            old = self._latest.get(channel)
            entry = _Latest(ts, frame_id, f6[:3].copy(), pixel, deform)
            if old is not None:
                entry.received = old.received + 1
                gap = frame_id - old.frame_id - 1 if frame_id >= 0 and old.frame_id >= 0 else 0
                entry.missed = old.missed + max(gap, 0)
            self._latest[channel] = entry

    def _all_channels_seen(self) -> bool:
        with self._lock:
            return all(c in self._latest for c in self.channels)

    def _frames(self) -> list[_Latest | None]:
        """This hand's newest frames, thumb..pinky; None where stale or missing."""
        now = self._clock()
        with self._lock:
            latest = [self._latest.get(c) for c in self.channels]
        return [
            x if x is not None and now - x.ts <= self.config.max_tactile_age_s else None
            for x in latest
        ]

    def tactile(self) -> HandTactile:
        wave = self._require()
        f_el = np.zeros((5, 3))
        p_el = np.zeros((5, 3))
        contact = np.zeros(5, dtype=bool)
        for i, (channel, x) in enumerate(zip(self.channels, self._frames(), strict=True)):
            if x is None:
                continue  # stale: is_connected() reports the lost link, the robot pauses
            f_el[i] = x.force
            contact[i] = float(np.linalg.norm(x.force)) >= self.config.contact_force_n
            if contact[i]:
                point = None if x.pixel is None else self._map_point(wave, channel, x.pixel)
                # No mapped point: the contact is put at the pad centre.
                p_el[i] = point if point is not None else self._pad_origin_in_elastomer(i)
        force = np.einsum("fij,fj->fi", self._R, f_el)
        point = np.einsum("fij,fj->fi", self._R, p_el) + self._t
        # Same convention as the sim: no contact -> zero force, point at the pad centre.
        force = np.where(contact[:, None], force, 0.0)
        point = np.where(contact[:, None], point, 0.0)
        return HandTactile(force, point, contact)

    def _map_point(self, wave: Any, channel: int, pixel: tuple[int, int]) -> Any:
        """The elastomer-frame point [m] of a deform pixel (row, col), cached (the map is
        fixed per sensor)."""
        key = (channel, *pixel)
        if key not in self._uv_cache:
            uv = wave.deform_map_uv(channel, pixel[0], pixel[1])
            self._uv_cache[key] = None if uv is None else np.asarray(uv[:3], dtype=float) * 1e-3
        return self._uv_cache[key]

    def _pad_origin_in_elastomer(self, i: int) -> NDArray[np.float64]:
        """The pad centre in elastomer coordinates (where a point-less contact is put)."""
        return -self._R[i].T @ self._t[i]

    def deformation_maps(self) -> NDArray[np.uint8]:
        """The newest ``DEFORM`` frame per fingertip (5, 240, 240) uint8 in the SDK's levels
        (``deform_map_value`` converts a level to mm); blank where stale or missing."""
        out = np.zeros((5, *DEFORM_SHAPE), dtype=np.uint8)
        for i, x in enumerate(self._frames()):
            if x is not None and x.deform is not None:
                out[i] = x.deform
        return out

    def tactile_latency_s(self) -> NDArray[np.float64]:
        """Age of each fingertip's newest frame [s] now (host clock minus the SDK's ``ts``);
        NaN where no frame arrived."""
        now = self._clock()
        with self._lock:
            return np.array(
                [
                    now - x.ts if (x := self._latest.get(c)) is not None else math.nan
                    for c in self.channels
                ]
            )

    def tactile_counts(self) -> dict[str, tuple[int, int]]:
        """Per finger, (frames received, frames missed by ``frame_id`` gaps)."""
        with self._lock:
            return {
                f: (x.received, x.missed) if (x := self._latest.get(c)) is not None else (0, 0)
                for f, c in zip(FINGERS, self.channels, strict=True)
            }

    def _log_tactile_summary(self) -> None:
        counts = self.tactile_counts()
        if any(r for r, _ in counts.values()):
            logger.info(
                "%s tactile frames (received, missed): %s; malformed %d",
                self.name,
                counts,
                self._bad_frames,
            )

    def _require(self) -> Any:
        if self.wave is None:
            raise HardwareError(f"{self.name} is not connected")
        return self.wave


def _best_contact_pixel(points: Any) -> tuple[int, int] | None:
    """(row, col) of the most confident ``CONTACT_POINT`` row (x, y, confidence), or None."""
    if points is None:
        return None
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    p = p[np.isfinite(p).all(axis=1) & (p[:, 2] > 0.0)]
    if len(p) == 0:
        return None
    x, y, _ = p[int(np.argmax(p[:, 2]))]
    h, w = DEFORM_SHAPE
    return int(np.clip(round(y), 0, h - 1)), int(np.clip(round(x), 0, w - 1))


def _hand_side(sdk: Any, side: Side) -> Any:
    return sdk.HandSide.LEFT if side == "left" else sdk.HandSide.RIGHT


def _side_name(sdk: Any, hand_side: Any) -> str:
    return "left" if hand_side == sdk.HandSide.LEFT else "right"
