"""Collector: tracking sources, retargeting, tactile residual and the Teleoperator."""

from dexteleop.collector.config_dexteleop_quest import DexTeleopQuestConfig
from dexteleop.collector.dexteleop_quest import DexTeleopQuest

__all__ = ["DexTeleopQuest", "DexTeleopQuestConfig"]
