"""An in-memory Sharpa Wave SDK that mirrors the vendor's ``sharpa`` module name for name.

For tests and dry runs without hardware. It implements exactly the members listed in
:data:`~dexteleop.robots.drivers.sharpa_sdk.SDK_SURFACE`, with the header's parameter
names, the SDK's enum values, ``Error`` objects (code 0 = success, message ``"[code] ..."``),
``(Error, value)`` pairs for getters, and tactile frames as the Python samples receive
them (``{"frame_id", "channel", "ts", "content": {"RAW", "DEFORM", "F6",
"CONTACT_POINT"}}``). Joints follow commands at once; tactile frames are whatever a test
emits (:meth:`FakeSharpaWave.emit`). Nothing here talks to a hand.
"""

from __future__ import annotations

import enum
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from dexteleop.models.sharpa_wave_constants import DEFORM_SHAPE, RAW_SHAPE, Side
from dexteleop.robots.drivers.sharpa_sdk import SDK_ENUMS, TACTILE_CHANNELS

ControlMode = enum.IntEnum("ControlMode", SDK_ENUMS["ControlMode"])
ControlSource = enum.IntEnum("ControlSource", SDK_ENUMS["ControlSource"])
HandSide = enum.IntEnum("HandSide", SDK_ENUMS["HandSide"])
DeviceType = enum.IntEnum("DeviceType", SDK_ENUMS["DeviceType"])


class ErrorCode(enum.IntEnum):
    """A few of the SDK's error codes (the header has the full list)."""

    SUCCESS = 0x00
    INVALID_INPUT_PARAMETER = 0x01
    FAILURE_TO_CONNECT_TO_SERVER = 0x02
    OPERATION_NOT_ALLOWED = 0x0D
    TCP_SEND_FAILED = 0x10


class Error:
    """The SDK's ``Error``: ``code`` (0 = success) and ``message`` (``"[code] text"``)."""

    def __init__(self, code: int = 0, msg: str = "") -> None:
        self.code = int(code)
        self.message = f"[{self.code}] {msg or 'Unknown error'}" if self.code else msg

    def __bool__(self) -> bool:
        return self.code == 0


@dataclass
class DeviceInfo:
    """The SDK's ``DeviceInfo`` (the fields this project reads)."""

    sn: str
    hand_side: HandSide
    device_type: DeviceType = DeviceType.HAND
    firmware_version: str = "fake"
    feature_config: int = 1  # bit 0: fingertip tactile

    def has_fingertip_tactile(self) -> bool:
        return bool(self.feature_config & 1)


@dataclass
class State:
    """The SDK's joint ``State``."""

    timestamp: int = 0
    sequence: int = 0
    angles: list[float] = field(default_factory=lambda: [0.0] * 22)
    velocities: list[float] = field(default_factory=lambda: [0.0] * 22)
    torques: list[float] = field(default_factory=lambda: [0.0] * 22)


def fake_deform_map_uv(row: int, col: int) -> tuple[float, ...]:
    """The fake sensor's pixel-to-surface map: (x y z nx ny nz), elastomer frame [mm].

    A flat patch: column -> x at 0.05 mm/px about the centre, row -> y from the tip
    (-26 mm) towards the base at 0.1 mm/px, z = 5 mm, normal +z.
    """
    return (0.05 * (col - DEFORM_SHAPE[1] / 2), -26.0 + 0.1 * row, 5.0, 0.0, 0.0, 1.0)


class FakeSharpaWave:
    """Fake ``SharpaWave``. ``calls`` lists (method, args) in order; ``fail`` maps a method
    name to the ``Error`` its next call returns."""

    def __init__(self, info: DeviceInfo) -> None:
        self.info = info
        self.q = np.zeros(22)  # SDK joint order [rad]
        self.calls: list[tuple[str, tuple[Any, ...]]] = []
        self.fail: dict[str, Error] = {}
        self.started = False
        self.destroyed = False
        self.ready = True
        self.start_ok = True
        self.callback: Callable[[dict[str, Any]], None] | None = None
        # Re-send each channel's last frame, freshly stamped, at 30 Hz whenever the joints
        # are read: a hand streams tactile on its own (False: only what a test emits).
        self.streaming = True
        self._frame_id: dict[int, int] = {}
        self._last: dict[int, tuple[dict[str, Any], float]] = {}

    def _result(self, name: str, *args: Any) -> Error:
        self.calls.append((name, args))
        return self.fail.pop(name, Error())

    # lifecycle
    def start(self) -> bool:
        self.calls.append(("start", ()))
        self.started = self.start_ok
        if self.started:
            for ch in TACTILE_CHANNELS[_side(self.info.hand_side)]:
                self.emit(ch)
        return self.started

    def stop(self) -> bool:
        self.calls.append(("stop", ()))
        self.started = False
        return True

    def destroy(self) -> None:
        self.calls.append(("destroy", ()))
        self.destroyed = True

    def is_hand_ready(self) -> bool:
        return self.started and self.ready

    def is_tactile_ready(self) -> bool:
        return self.started

    def get_sw_fault_code(self) -> list[int]:
        return [] if self.start_ok else [0x0818]  # SW_TOUCH_HOST_PORT_OCCUPIED

    def get_fault_code(self) -> dict[int, list[int]]:
        return {}

    def get_device_info(self) -> DeviceInfo:
        return self.info

    # joints
    def get_states(self) -> State:
        return State(angles=self.q.tolist())

    def set_joint_position(self, angles_rad: Sequence[float], interpolate: bool = False) -> Error:
        err = self._result("set_joint_position", list(angles_rad), interpolate)
        if err:
            self.q = np.asarray(angles_rad, dtype=float).copy()
        return err

    def get_joint_position_rad(self) -> tuple[Error, list[float]]:
        if self.streaming and self.started:
            now = time.time()
            for ch, (frame, ts) in list(self._last.items()):
                if now - ts >= 1.0 / 30.0:
                    self._send(ch, frame["content"], now, None)
        return self.fail.pop("get_joint_position_rad", Error()), self.q.tolist()

    # motor settings
    def set_enable_state(self, enable: bool) -> Error:
        return self._result("set_enable_state", enable)

    def set_control_mode(self, control_mode: ControlMode) -> Error:
        return self._result("set_control_mode", control_mode)

    def set_control_source(self, control_source: ControlSource) -> Error:
        return self._result("set_control_source", control_source)

    def set_speed_coeff(self, coeff: float) -> Error:
        return self._result("set_speed_coeff", coeff)

    def set_current_coeff(self, coeff: float) -> Error:
        return self._result("set_current_coeff", coeff)

    # tactile
    def has_tactile_support(self) -> bool:
        return self.info.has_fingertip_tactile()

    def fetch_tactile_frame(self, channel: int, timeout: float = -1) -> dict[str, Any] | None:
        return None  # the driver uses the callback; frames are emitted to it

    def set_tactile_callback(self, callback: Callable[[dict[str, Any]], None]) -> None:
        self.calls.append(("set_tactile_callback", ()))
        self.callback = callback

    def calib_tactile(self, num_frames: int = 20, max_retry: int = 10) -> bool:
        return True

    def deform_map_uv(self, channel: int, row: int, col: int) -> tuple[float, ...] | None:
        if not (0 <= row < DEFORM_SHAPE[0] and 0 <= col < DEFORM_SHAPE[1]):
            return None
        return fake_deform_map_uv(row, col)

    def deform_map_value(self, value_ui8: int) -> float:
        return 3.0 * value_ui8 / 255.0

    # test side
    def emit(
        self,
        channel: int,
        f6: ArrayLike = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        contact_px: tuple[float, float, float] | None = None,
        deform: Any = None,
        ts: float | None = None,
        frame_id: int | None = None,
    ) -> dict[str, Any]:
        """Send one tactile frame to the callback: ``f6`` (fx fy fz [N], tx ty tz),
        ``contact_px`` (x, y [px], confidence), ``deform`` (240, 240) uint8."""
        content = {
            "RAW": np.zeros((1, *RAW_SHAPE), dtype=np.uint8),
            "DEFORM": np.zeros(DEFORM_SHAPE, dtype=np.uint8)
            if deform is None
            else np.asarray(deform, dtype=np.uint8),
            "F6": np.asarray(f6, dtype=np.float32),
            "CONTACT_POINT": np.zeros((0, 3), dtype=np.float32)
            if contact_px is None
            else np.asarray([contact_px], dtype=np.float32),
        }
        return self._send(channel, content, time.time() if ts is None else ts, frame_id)

    def _send(
        self, channel: int, content: dict[str, Any], ts: float, frame_id: int | None
    ) -> dict[str, Any]:
        fid = self._frame_id.get(channel, -1) + 1 if frame_id is None else frame_id
        self._frame_id[channel] = fid
        frame = {"frame_id": fid, "channel": channel, "ts": ts, "content": content}
        self._last[channel] = (frame, ts)
        if self.callback is not None:
            self.callback(frame)
        return frame


class FakeSharpaWaveManager:
    """Fake ``SharpaWaveManager`` singleton: the hands in :attr:`devices` are discovered."""

    def __init__(self) -> None:
        self.devices: dict[str, FakeSharpaWave] = {}
        self.connected: set[str] = set()
        self.calls: list[tuple[str, tuple[Any, ...]]] = []

    def get_instance(self) -> FakeSharpaWaveManager:
        return self

    def get_all_devices(self) -> list[DeviceInfo]:
        return [w.info for w in self.devices.values()]

    def get_all_device_sn(self) -> list[str]:
        return list(self.devices)

    def connect(self, device_sn: str, skip_tactile: bool = False) -> FakeSharpaWave:
        self.calls.append(("connect", (device_sn,)))
        if device_sn not in self.devices:
            raise RuntimeError(f"device {device_sn} not found")
        self.connected.add(device_sn)
        return self.devices[device_sn]

    def is_connected(self, device_sn: str) -> bool:
        return device_sn in self.connected

    def disconnect(self, device_sn: str) -> None:
        self.calls.append(("disconnect", (device_sn,)))
        self.connected.discard(device_sn)

    def disconnect_all(self) -> None:
        self.connected.clear()


class FakeSharpaSdk:
    """A stand-in for the ``sharpa`` module: pass as ``sdk=`` to the driver.

    Args:
        hands: side -> serial number of the hands it "discovers" (default one per side).
    """

    ControlMode = ControlMode
    ControlSource = ControlSource
    HandSide = HandSide
    DeviceType = DeviceType
    ErrorCode = ErrorCode
    Error = Error

    def __init__(self, hands: dict[Side, str] | None = None) -> None:
        self.SharpaWaveManager = FakeSharpaWaveManager()
        for side, sn in (hands or {"left": "FAKE-L-0001", "right": "FAKE-R-0001"}).items():
            self.add_hand(sn, side)

    def add_hand(self, sn: str, side: Side, tactile: bool = True) -> FakeSharpaWave:
        info = DeviceInfo(sn, HandSide.LEFT if side == "left" else HandSide.RIGHT)
        info.feature_config = 1 if tactile else 0
        wave = FakeSharpaWave(info)
        self.SharpaWaveManager.devices[sn] = wave
        return wave

    def hand(self, side: Side) -> FakeSharpaWave:
        """The (first) fake hand of a side."""
        want = HandSide.LEFT if side == "left" else HandSide.RIGHT
        return next(w for w in self.SharpaWaveManager.devices.values() if w.info.hand_side == want)


def _side(hand_side: HandSide) -> Side:
    return "left" if hand_side == HandSide.LEFT else "right"
