"""Settings of ``backend=real`` (``--robot.real.*``): arm hosts, hand SDK, cameras, start-up."""

from __future__ import annotations

from dataclasses import dataclass, field

from lerobot.cameras.configs import CameraConfig

# Register the camera types ``--robot.real.cameras`` may name (``opencv``, ``intelrealsense``);
# the configuration modules import no camera driver.
from lerobot.cameras.opencv.configuration_opencv import OpenCVCameraConfig  # noqa: F401
from lerobot.cameras.realsense.configuration_realsense import RealSenseCameraConfig  # noqa: F401

from dexteleop.robots.drivers.sharpa_hand_driver import SharpaHandConfig
from dexteleop.robots.drivers.ur_rtde_arm_driver import URRtdeArmConfig


@dataclass
class RealBackendConfig:
    """The lab hardware.

    Attributes:
        left_arm, right_arm: UR7e controllers on RTDE (``host`` is required).
        left_hand, right_hand: Sharpa Wave hands on the vendor SDK.
        cameras: LeRobot camera configs (``type: opencv`` or ``type: intelrealsense``) under
            the sim's camera names; each must have the size given in ``robot.cameras``.
        move_home: at connect, move slowly to the home pose (after confirmation).
        confirm_home: ask on the terminal before moving home (False: move without asking).
        home_speed: largest joint speed of the move home [rad/s].
    """

    left_arm: URRtdeArmConfig = field(default_factory=URRtdeArmConfig)
    right_arm: URRtdeArmConfig = field(default_factory=URRtdeArmConfig)
    left_hand: SharpaHandConfig = field(default_factory=SharpaHandConfig)
    right_hand: SharpaHandConfig = field(default_factory=SharpaHandConfig)
    cameras: dict[str, CameraConfig] = field(default_factory=dict)
    move_home: bool = True
    confirm_home: bool = True
    home_speed: float = 0.25
