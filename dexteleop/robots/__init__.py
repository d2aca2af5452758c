"""Robots: the bimanual UR7e + Sharpa Wave robot behind the LeRobot ``Robot`` API.

Names are imported on first use, so that importing a submodule (the render worker, the
models) does not pull in LeRobot and torch.
"""

from __future__ import annotations

from dexteleop.lazy_exports import lazy_attributes

_EXPORTS = {
    "DexTeleopBimanualConfig": "dexteleop.robots.config_dexteleop_bimanual",
    "SimCameraConfig": "dexteleop.robots.config_dexteleop_bimanual",
    "TactileSensorConfig": "dexteleop.robots.config_dexteleop_bimanual",
    "DexTeleopBimanual": "dexteleop.robots.dexteleop_bimanual",
}

__all__ = ["DexTeleopBimanual", "DexTeleopBimanualConfig", "SimCameraConfig", "TactileSensorConfig"]

__getattr__ = lazy_attributes(__name__, _EXPORTS)
