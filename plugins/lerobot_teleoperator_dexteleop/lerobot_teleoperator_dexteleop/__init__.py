"""LeRobot plugin: registers ``--teleop.type=dexteleop_quest`` (the dexteleop teleoperator).

Stock LeRobot imports this package by its distribution name at start-up; importing the
config module registers the teleoperator type, and LeRobot finds the class next to it.
"""

from dexteleop.collector.config_dexteleop_quest import DexTeleopQuestConfig
from dexteleop.collector.dexteleop_quest import DexTeleopQuest

__all__ = ["DexTeleopQuest", "DexTeleopQuestConfig"]
