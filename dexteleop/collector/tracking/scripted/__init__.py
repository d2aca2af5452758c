"""Scripted operator: human hand model, keyframe scripts, imperfections, task scripts."""

from dexteleop.collector.tracking.scripted.human_hand_model import GraspParams, HumanHandModel
from dexteleop.collector.tracking.scripted.operator_imperfections import OperatorImperfections
from dexteleop.collector.tracking.scripted.operator_script import (
    HandKeyframe,
    OperatorScript,
    wrist_orientation,
)
from dexteleop.collector.tracking.scripted.scripted_operator import ScriptedOperator
from dexteleop.collector.tracking.scripted.task_scripts import (
    ball_assembly_script,
    stir_in_cup_script,
)

__all__ = [
    "GraspParams",
    "HandKeyframe",
    "HumanHandModel",
    "OperatorImperfections",
    "OperatorScript",
    "ScriptedOperator",
    "ball_assembly_script",
    "stir_in_cup_script",
    "wrist_orientation",
]
