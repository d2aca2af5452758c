"""Registers the robot and the teleoperator with LeRobot's config registries.

``--robot.type=dexteleop_bimanual`` and ``--teleop.type=dexteleop_quest``. Stock LeRobot
imports this module with ``--*.discover_packages_path=dexteleop`` (it imports every direct
submodule of the package) and through the ``lerobot_robot_dexteleop`` /
``lerobot_teleoperator_dexteleop`` plugin packages. The subpackages themselves import
lazily, so that the headset server and the render worker load neither LeRobot nor torch.
"""

from dexteleop.collector.config_dexteleop_quest import DexTeleopQuestConfig
from dexteleop.robots.config_dexteleop_bimanual import DexTeleopBimanualConfig

__all__ = ["DexTeleopBimanualConfig", "DexTeleopQuestConfig"]
