"""Robots: the bimanual UR7e + Sharpa Wave robot behind the LeRobot ``Robot`` API.

Names are imported on first use, so that importing a submodule (the render worker, the
models) does not pull in LeRobot and torch.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "DexTeleopBimanualConfig": "dexteleop.robots.config_dexteleop_bimanual",
    "SimCameraConfig": "dexteleop.robots.config_dexteleop_bimanual",
    "TactileSensorConfig": "dexteleop.robots.config_dexteleop_bimanual",
    "DexTeleopBimanual": "dexteleop.robots.dexteleop_bimanual",
}

__all__ = ["DexTeleopBimanual", "DexTeleopBimanualConfig", "SimCameraConfig", "TactileSensorConfig"]


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
