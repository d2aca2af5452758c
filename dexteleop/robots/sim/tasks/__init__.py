"""Simulated tasks (Ball Assembly, Stir in Cup): scenes, ground truth, stage detectors."""

from dexteleop.robots.sim.tasks.ball_assembly import BallAssemblyTask
from dexteleop.robots.sim.tasks.ball_assembly_stage_detector import BallAssemblyStageDetector
from dexteleop.robots.sim.tasks.physics_randomization import (
    TrialPhysics,
    draw_trial_physics,
    nominal_physics,
)
from dexteleop.robots.sim.tasks.stage_detector import StageDetector
from dexteleop.robots.sim.tasks.stage_result import StageResult
from dexteleop.robots.sim.tasks.stir_in_cup import StirInCupTask
from dexteleop.robots.sim.tasks.stir_in_cup_stage_detector import StirInCupStageDetector
from dexteleop.robots.sim.tasks.task_base import ObjectPose, TaskBase
from dexteleop.robots.sim.tasks.task_registry import TASKS, make_task, registered_tasks
from dexteleop.robots.sim.tasks.task_state import ObjectState, TaskState, TaskStateReader

__all__ = [
    "TASKS",
    "BallAssemblyStageDetector",
    "BallAssemblyTask",
    "ObjectPose",
    "ObjectState",
    "StageDetector",
    "StageResult",
    "StirInCupStageDetector",
    "StirInCupTask",
    "TaskBase",
    "TaskState",
    "TaskStateReader",
    "TrialPhysics",
    "draw_trial_physics",
    "make_task",
    "nominal_physics",
    "registered_tasks",
]
