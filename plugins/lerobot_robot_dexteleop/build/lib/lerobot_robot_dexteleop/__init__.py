"""LeRobot plugin: registers ``--robot.type=dexteleop_bimanual`` (the dexteleop robot).

Stock LeRobot imports this package by its distribution name at start-up; importing the
config module registers the robot type, and LeRobot finds the robot class next to it.
"""

from dexteleop.robots.config_dexteleop_bimanual import DexTeleopBimanualConfig
from dexteleop.robots.dexteleop_bimanual import DexTeleopBimanual

__all__ = ["DexTeleopBimanual", "DexTeleopBimanualConfig"]

# lerobot-record: --dataset.single_task defaults to the simulated task's instruction.
from dexteleop.robots.record_task_default import install_single_task_default

install_single_task_default()
