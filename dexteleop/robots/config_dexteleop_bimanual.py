"""Configuration of the bimanual UR7e + Sharpa Wave robot (``--robot.type=dexteleop_bimanual``)."""

from __future__ import annotations

from dataclasses import dataclass, field

from lerobot.robots.config import RobotConfig

from dexteleop.errors import ConfigError
from dexteleop.robots.bimanual_options import (
    BACKENDS,
    HAND_MODELS,
    MAX_CAMERA_SIZE,
    PHYSICS_JACOBIANS,
    DexTeleopBimanualOptions,
    SimCameraConfig,
    TactileSensorConfig,
)
from dexteleop.robots.drivers.real_backend_config import RealBackendConfig

__all__ = [
    "BACKENDS",
    "HAND_MODELS",
    "MAX_CAMERA_SIZE",
    "PHYSICS_JACOBIANS",
    "DexTeleopBimanualConfig",
    "SimCameraConfig",
    "TactileSensorConfig",
]


@RobotConfig.register_subclass("dexteleop_bimanual")
@dataclass
class DexTeleopBimanualConfig(DexTeleopBimanualOptions, RobotConfig):
    # The options and checks of DexTeleopBimanualOptions, LeRobot's ``id`` and
    # ``calibration_dir``, and the hardware (LeRobot camera configs); ``--help`` shows this.
    __doc__ = (DexTeleopBimanualOptions.__doc__ or "") + (
        "    real: the hardware of ``backend=real`` (arm hosts, hand SDK, cameras, start-up).\n    "
    )

    real: RealBackendConfig = field(default_factory=RealBackendConfig)

    def __post_init__(self) -> None:
        RobotConfig.__post_init__(self)
        DexTeleopBimanualOptions.__post_init__(self)
        if self.backend == "real":
            self._validate_real()

    def _validate_real(self) -> None:
        real = self.real
        for side in ("left", "right"):
            arm = getattr(real, f"{side}_arm")
            if not arm.host:
                raise ConfigError(
                    f"robot.real.{side}_arm.host is empty; expected the {side} UR controller's "
                    "IP address (backend=real)"
                )
            arm.validate(f"robot.real.{side}_arm")
        if real.left_arm.host == real.right_arm.host:
            raise ConfigError(
                f"robot.real.left_arm.host and right_arm.host are both {real.left_arm.host!r}; "
                "expected two controllers"
            )
        if set(real.cameras) != set(self.cameras):
            raise ConfigError(
                f"robot.real.cameras has {sorted(real.cameras)}; expected a LeRobot camera "
                f"config for each of robot.cameras {sorted(self.cameras)} (same names as the sim)"
            )
        for name, cam in real.cameras.items():
            want = (self.cameras[name].width, self.cameras[name].height)
            if (cam.width, cam.height) != want:
                raise ConfigError(
                    f"robot.real.cameras.{name} is {cam.width}x{cam.height}; expected "
                    f"{want[0]}x{want[1]} as in robot.cameras, so that the features match the sim"
                )
        if not 0.0 < real.home_speed <= 1.0:
            raise ConfigError(f"robot.real.home_speed={real.home_speed}; expected (0, 1] rad/s")
