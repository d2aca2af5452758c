"""Robots: the bimanual UR7e + Sharpa Wave robot behind the LeRobot ``Robot`` API."""

from dexteleop.robots.config_dexteleop_bimanual import (
    DexTeleopBimanualConfig,
    SimCameraConfig,
    TactileSensorConfig,
)
from dexteleop.robots.dexteleop_bimanual import DexTeleopBimanual

__all__ = ["DexTeleopBimanual", "DexTeleopBimanualConfig", "SimCameraConfig", "TactileSensorConfig"]
