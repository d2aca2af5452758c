"""The Sharpa Wave SDK as this project uses it: facts, the call surface, and the loader.

Written against SharpaWaveSDK **4.6.5** (``SHARPA_SDK_VERSION`` in the public header
``linux/include/SharpaWaveSDK.h`` of github.com/sharpa-robotics/sharpa-wave-sdk). The
Python module is ``sharpa`` (``linux/python/python3XX/sharpa.so``, Python 3.10-3.13,
x86-64 Linux; it needs ``linux/lib`` on ``LD_LIBRARY_PATH``). Facts used here, with where
they come from:

- ``SharpaWaveManager.get_instance()`` discovers hands from their heartbeats;
  ``get_all_devices()`` lists ``DeviceInfo`` (``sn``, ``hand_side``, ``device_type``,
  ``firmware_version``, ``has_fingertip_tactile()``); ``connect(device_sn)`` returns the
  ``SharpaWave`` of one hand; ``disconnect(device_sn)`` invalidates it (header).
- Before ``start()``: ``set_control_mode(ControlMode.POSITION)`` (13),
  ``set_speed_coeff``, ``set_current_coeff``, ``set_control_source(ControlSource.SDK)``
  (4) (header; order and the coefficients 0.3 / 0.6 from ``sharpa_wave_example.py``).
  ``start()`` and ``stop()`` return bool; ``destroy()`` releases the hand (header).
- Calls that talk to the hand return ``Error`` (``code``, ``message``; code 0 = success,
  codes in ``ErrorCode``); getters return ``(Error, value)`` pairs in Python
  (``error, angles = hand.get_joint_position_degree()`` in the sample).
- Joints: 22 angles [rad] in the order of :data:`SDK_JOINT_ORDER`
  (``set_joint_position(angles_rad, interpolate=False)``; the sample's joint table and the
  vendor URDF's ``controller_joint_names``, where the SDK's ``thumb_DIP`` is the URDF's
  ``thumb_IP``).
- Tactile: channels 0-4 are the right hand's thumb..pinky, 5-9 the left's (header
  ``fetch_tactile_frame``: "RIGHT channel(0,5) LEFT channel(5,10)"; the ROS sample's
  channel-to-finger table). A frame is a dict ``{"frame_id", "channel", "ts", "content"}``;
  ``ts`` is host wall-clock seconds (the samples compute ``time.time() - ts`` as latency);
  ``content`` holds ``RAW`` (240 x 320 uint8 camera image), ``DEFORM`` (240 x 240 uint8),
  ``F6`` (fx, fy, fz, tx, ty, tz) and ``CONTACT_POINT`` (rows of x, y [deform-image px],
  confidence) (fetch sample; ROS sample for the F6 order). ``deform_map_uv(channel, row,
  col)`` gives the 3D point and normal (x y z nx ny nz) "in finger coordinate system" for
  a deform pixel; the SDK's own map (``config/static/*_map_point.txt``) puts the fingertip
  at y = -26 mm, i.e. millimetres in the URDF's ``*_elastomer`` frame (whose fingertip
  frame is 26.0 mm along -Y). ``deform_map_value(value_ui8)`` gives a level in mm.
  Frames arrive at 30 Hz computed on the hand (180 Hz with the SDK's CUDA build) (README).
- Tactile frames by callback: ``set_tactile_callback(callback)``, called on an SDK thread
  with each frame (the ROS sample registers it before ``start()``).

Not stated anywhere public, so assumed and marked in the driver: the F6 force's sign
(taken as the force the object exerts on the pad, as the simulator reports it) and frame
(taken as the elastomer frame, like the contact map).
"""

from __future__ import annotations

import importlib
import os
import sys
from pathlib import Path
from typing import Any

from dexteleop.errors import HardwareError
from dexteleop.models.sharpa_wave_constants import FINGERS, HAND_JOINT_NAMES, Side

SDK_VERSION = "4.6.5"
SDK_DIR_ENV = "SHARPA_WAVE_SDK_DIR"
MODULE_NAME = "sharpa"

# SDK joint names (vendor ROS sample order) and the project's names for them.
SDK_JOINT_ORDER: tuple[str, ...] = (
    "thumb_CMC_FE",
    "thumb_CMC_AA",
    "thumb_MCP_FE",
    "thumb_MCP_AA",
    "thumb_DIP",
    "index_MCP_FE",
    "index_MCP_AA",
    "index_PIP",
    "index_DIP",
    "middle_MCP_FE",
    "middle_MCP_AA",
    "middle_PIP",
    "middle_DIP",
    "ring_MCP_FE",
    "ring_MCP_AA",
    "ring_PIP",
    "ring_DIP",
    "pinky_CMC_FE",
    "pinky_MCP_FE",
    "pinky_MCP_AA",
    "pinky_PIP",
    "pinky_DIP",
)
SDK_TO_MODEL_JOINT: dict[str, str] = {
    "thumb_DIP": "thumb_IP",
    "pinky_CMC_FE": "pinky_CMC",
}
_MODEL_TO_SDK = {v: k for k, v in SDK_TO_MODEL_JOINT.items()}
SDK_JOINT_INDEX: tuple[int, ...] = tuple(
    SDK_JOINT_ORDER.index(_MODEL_TO_SDK.get(n, n)) for n in HAND_JOINT_NAMES
)
"""For each model joint (``HAND_JOINT_NAMES`` order), its index in the SDK's vector."""

TACTILE_CHANNELS: dict[Side, tuple[int, ...]] = {"right": (0, 1, 2, 3, 4), "left": (5, 6, 7, 8, 9)}
"""Tactile channel of each finger (thumb..pinky) per hand."""
assert len(FINGERS) == 5

CONTROL_MODE_POSITION = 13
CONTROL_SOURCE_SDK = 4
SPEED_COEFF = 0.3
CURRENT_COEFF = 0.6

# The part of the SDK this project calls or mirrors: class -> member -> parameter names
# (as in the header; Python bindings keep the C++ names). The fake SDK implements exactly
# these, and tests check the driver touches nothing else.
SDK_SURFACE: dict[str, dict[str, tuple[str, ...]]] = {
    "SharpaWaveManager": {
        "get_instance": (),
        "get_all_devices": (),
        "get_all_device_sn": (),
        "connect": ("device_sn", "skip_tactile"),
        "is_connected": ("device_sn",),
        "disconnect": ("device_sn",),
        "disconnect_all": (),
    },
    "SharpaWave": {
        "start": (),
        "stop": (),
        "destroy": (),
        "is_hand_ready": (),
        "is_tactile_ready": (),
        "get_sw_fault_code": (),
        "get_device_info": (),
        "get_states": (),
        "set_joint_position": ("angles_rad", "interpolate"),
        "get_joint_position_rad": (),
        "set_enable_state": ("enable",),
        "set_control_mode": ("control_mode",),
        "set_control_source": ("control_source",),
        "set_speed_coeff": ("coeff",),
        "set_current_coeff": ("coeff",),
        "has_tactile_support": (),
        "fetch_tactile_frame": ("channel", "timeout"),
        "set_tactile_callback": ("callback",),
        "calib_tactile": ("num_frames", "max_retry"),
        "deform_map_uv": ("channel", "row", "col"),
        "deform_map_value": ("value_ui8",),
        "get_fault_code": (),
    },
    "DeviceInfo": {
        "sn": (),
        "firmware_version": (),
        "hand_side": (),
        "device_type": (),
        "has_fingertip_tactile": (),
    },
    "Error": {"code": (), "message": ()},
    "State": {"timestamp": (), "sequence": (), "angles": (), "velocities": (), "torques": ()},
}
SDK_ENUMS: dict[str, dict[str, int]] = {
    "ControlMode": {"FLOATING": 10, "POSITION": 13, "ADMITTANCE": 14, "MIT": 15},
    "ControlSource": {"APP": 0, "GLOVE": 1, "SDK": 4, "IDLE": 7},
    "HandSide": {"LEFT": 0, "RIGHT": 1},
    "DeviceType": {"HAND": 0, "GLOVE": 1, "UNKNOWN": 0xFF},
}
FRAME_KEYS = ("frame_id", "channel", "ts", "content")
CONTENT_KEYS = ("RAW", "DEFORM", "F6", "CONTACT_POINT")

INSTALL_HINT = (
    "the real Sharpa Wave backend needs the vendor SDK (github.com/sharpa-robotics/"
    f"sharpa-wave-sdk, written against {SDK_VERSION}): clone it, set {SDK_DIR_ENV} to its "
    "linux/ folder (or robot.real.<side>_hand.sdk_dir) and put <that>/lib on LD_LIBRARY_PATH"
)


def sdk_python_dir(sdk_dir: str | os.PathLike[str]) -> Path:
    """The folder holding ``sharpa.so`` for this interpreter under an SDK's ``linux/``."""
    return Path(sdk_dir) / "python" / f"python{sys.version_info.major}{sys.version_info.minor}"


def load_sdk(sdk_dir: str | os.PathLike[str] | None = None) -> Any:
    """Import the vendor's ``sharpa`` module (from ``sdk_dir`` or ``$SHARPA_WAVE_SDK_DIR``
    when given, else wherever it is importable); raises :class:`HardwareError` with the
    install steps when it cannot."""
    root = sdk_dir or os.environ.get(SDK_DIR_ENV)
    if root:
        folder = sdk_python_dir(root)
        if not folder.is_dir():
            raise HardwareError(
                f"{INSTALL_HINT}; {folder} does not exist (got SDK folder {str(root)!r}, "
                "expected the linux/ folder of the SDK checkout)"
            )
        if str(folder) not in sys.path:
            sys.path.insert(0, str(folder))
    try:
        return importlib.import_module(MODULE_NAME)
    except ImportError as exc:
        raise HardwareError(f"{INSTALL_HINT} ({exc})") from None


def check(call: str, result: Any) -> Any:
    """The value of an SDK call's result, raising :class:`HardwareError` on an ``Error``.

    ``result`` is an ``Error``, an ``(Error, value)`` pair, or a plain value (returned).
    """
    err, value = (result[0], result[1]) if _is_error_pair(result) else (result, None)
    code = getattr(err, "code", None)
    if code is None:
        return result
    if int(code) != 0:
        raise HardwareError(f"Sharpa SDK {call} failed: error {int(code)}: {err.message}")
    return value


def _is_error_pair(result: Any) -> bool:
    return isinstance(result, tuple) and len(result) == 2 and hasattr(result[0], "code")
