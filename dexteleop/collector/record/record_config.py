"""Configuration of ``dexteleop-record`` (draccus, LeRobot's flag style).

Example::

    dexteleop-record --robot.type=dexteleop_bimanual --robot.task=ball_assembly \
        --teleop.type=dexteleop_quest --dataset.repo_id=local/balls \
        --dataset.root=outputs/balls --dataset.num_episodes=2 --rrd_path=outputs/balls.rrd
"""

from __future__ import annotations

from dataclasses import dataclass, field

from lerobot.robots.config import RobotConfig
from lerobot.teleoperators.config import TeleoperatorConfig

# Importing the config modules registers --robot.type=dexteleop_bimanual and
# --teleop.type=dexteleop_quest with LeRobot's config registries.
import dexteleop.collector.config_dexteleop_quest  # noqa: F401
from dexteleop.collector.record.record_options import (
    DISPLAY_MODES,
    RecordDatasetConfig,
    RecordOptions,
)
from dexteleop.robots.config_dexteleop_bimanual import DexTeleopBimanualConfig

__all__ = ["DISPLAY_MODES", "DexTeleopRecordConfig", "RecordDatasetConfig"]


@dataclass
class DexTeleopRecordConfig(RecordOptions):
    # RecordOptions plus the robot and the teleoperator; ``--help`` shows this docstring.
    __doc__ = (RecordOptions.__doc__ or "") + (
        "    robot: robot config (``--robot.type=dexteleop_bimanual`` and its fields).\n"
        "        teleop: teleoperator config (``--teleop.type=dexteleop_quest`` once "
        "registered).\n    "
    )

    robot: RobotConfig = field(default_factory=DexTeleopBimanualConfig)
    teleop: TeleoperatorConfig | None = None
