"""Collector: tracking sources, retargeting, tactile residual and the Teleoperator.

Names are imported on first use: the headset server and the tracking path import
``dexteleop.tracking`` without loading LeRobot and torch.
"""

from __future__ import annotations

from dexteleop.lazy_exports import lazy_attributes

_EXPORTS = {
    "DexTeleopQuestConfig": "dexteleop.collector.config_dexteleop_quest",
    "DexTeleopQuest": "dexteleop.collector.dexteleop_quest",
}

__all__ = ["DexTeleopQuest", "DexTeleopQuestConfig"]

__getattr__ = lazy_attributes(__name__, _EXPORTS)
