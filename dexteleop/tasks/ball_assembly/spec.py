"""Ball Assembly's entry in the task registry."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from dexteleop.sim_operator.operator_script import OperatorScript
from dexteleop.tasks.ball_assembly.operator_script import ball_assembly_script
from dexteleop.tasks.ball_assembly.preset import PRESETS, BallAssemblyPreset
from dexteleop.tasks.ball_assembly.render import render_ball_assembly
from dexteleop.tasks.ball_assembly.scene import BallAssemblyTask
from dexteleop.tasks.ball_assembly.stage_detector import BALL
from dexteleop.tasks.task_spec import Layout, TaskSpec
from dexteleop.tasks.task_state import TaskState


def _operator_script(
    preset: BallAssemblyPreset, layout: Layout, speed: float, hold_s: float
) -> OperatorScript:
    del hold_s  # the release ends the task: nothing to hold
    return ball_assembly_script(
        layout["ball"], preset.ball_radius, layout["holder"], side=preset.side, speed=speed
    )


def _operator_view(
    state: TaskState,
) -> tuple[dict[str, NDArray[np.float64]], dict[str, NDArray[np.float64]]]:
    """Where the ball is."""
    return {BALL: state.objects[BALL].pos}, {}


TASK = TaskSpec(
    name="ball_assembly",
    title="Ball Assembly",
    short_title="Ball Assem.",
    task_class=BallAssemblyTask,
    presets=PRESETS,
    operator_script=_operator_script,
    # Single-arm, right hand (the paper's Fig. 4 thumb).
    reported_thumbs=("right_thumb",),
    # Paper Table I (simulation, IsaacSim replay): stage 1-3 [%], thumb force mean, std [N].
    paper_table_i={
        "none": (99, 10, 4, 31.58, 10.48),
        "pd": (100, 6, 1, 29.96, 9.75),
        "force_tracking": (84, 78, 78, 11.03, 5.01),
        "dexteleop": (100, 98, 97, 11.15, 5.01),
    },
    operator_view=_operator_view,
    render=render_ball_assembly,
)
