"""Configuration of the Quest 3 teleoperator (``--teleop.type=dexteleop_quest``)."""

from __future__ import annotations

from dataclasses import dataclass

from lerobot.teleoperators.config import TeleoperatorConfig

from dexteleop.collector.quest_options import (
    ENGAGE_MODES,
    HEADSET_RAMP_AFTER_GAP_S,
    SOURCES,
    DexTeleopQuestOptions,
    QuestSourceConfig,
)

__all__ = [
    "ENGAGE_MODES",
    "HEADSET_RAMP_AFTER_GAP_S",
    "SOURCES",
    "DexTeleopQuestConfig",
    "QuestSourceConfig",
]


@TeleoperatorConfig.register_subclass("dexteleop_quest")
@dataclass
class DexTeleopQuestConfig(DexTeleopQuestOptions, TeleoperatorConfig):
    # The options and checks of DexTeleopQuestOptions plus LeRobot's ``id`` and
    # ``calibration_dir``; their docstring is what ``--help`` shows.
    __doc__ = DexTeleopQuestOptions.__doc__
