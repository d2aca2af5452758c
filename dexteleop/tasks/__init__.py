"""Simulated tasks: one folder per task (preset, scene, stage detector, operator script).

A task folder holds ``preset.py`` (every size, pose, physics range and stage threshold),
``scene.py`` (the objects added to the robot cell), ``stage_detector.py`` (stages from
ground truth), ``operator_script.py`` (what the scripted operator does), ``render.py``
(its key stages as images) and ``spec.py`` (its :class:`TaskSpec`, found by the registry).
"""

from dexteleop.tasks.physics_randomization import (
    TrialPhysics,
    draw_trial_physics,
    nominal_physics,
)
from dexteleop.tasks.stage_detector import StageDetector
from dexteleop.tasks.stage_result import StageResult
from dexteleop.tasks.task_base import ObjectPose, TaskBase
from dexteleop.tasks.task_registry import (
    find_task_spec,
    make_task,
    object_pose_names,
    registered_tasks,
    task_preset,
    task_spec,
    task_specs,
)
from dexteleop.tasks.task_spec import Layout, TaskSpec
from dexteleop.tasks.task_state import ObjectState, TaskState, TaskStateReader

__all__ = [
    "Layout",
    "ObjectPose",
    "ObjectState",
    "StageDetector",
    "StageResult",
    "TaskBase",
    "TaskSpec",
    "TaskState",
    "TaskStateReader",
    "TrialPhysics",
    "draw_trial_physics",
    "find_task_spec",
    "make_task",
    "nominal_physics",
    "object_pose_names",
    "registered_tasks",
    "task_preset",
    "task_spec",
    "task_specs",
]
