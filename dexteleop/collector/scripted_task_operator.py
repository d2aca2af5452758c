"""The scripted operator for a built-in simulated task, from the task's initial layout."""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
from numpy.typing import NDArray

from dexteleop.collector.config_dexteleop_quest import ScriptedSourceConfig
from dexteleop.collector.tracking.coordinate_frames import OperatorToRobotConfig
from dexteleop.collector.tracking.scripted.operator_imperfections import OperatorImperfections
from dexteleop.collector.tracking.scripted.operator_script import OperatorScript
from dexteleop.collector.tracking.scripted.scripted_operator import ScriptedOperator
from dexteleop.collector.tracking.scripted.task_scripts import (
    ball_assembly_script,
    stir_in_cup_script,
)
from dexteleop.errors import ConfigError

Layout = Mapping[str, NDArray[np.float64]]


def script_for_task(
    task_name: str, layout: Layout, speed: float = 1.0, hold_s: float = 0.0
) -> OperatorScript:
    """The operator script for ``task_name`` given its object keypoints (world, m).

    ``hold_s``: Stir in Cup only, extra time [s] the cup stays lifted after the spoon is out.
    """
    from dexteleop.robots.sim.tasks import make_task

    task = make_task(task_name)
    preset = task.preset
    if task_name.startswith("ball_assembly"):
        return ball_assembly_script(
            layout["ball"], preset.ball_radius, layout["holder"], side="right", speed=speed
        )
    if task_name.startswith("stir_in_cup"):
        return stir_in_cup_script(
            layout["cup"],
            layout["spoon_grasp"],
            layout["spoon_tip"],
            cup_radius=preset.cup_radius,
            cup_height=preset.cup_height,
            spoon_handle_radius=preset.spoon_handle_radius,
            # One spare turn: the detector counts the tip's angle, which lags the hand.
            loops=preset.loops + 1,
            speed=speed,
            hold_s=hold_s,
        )
    raise ConfigError(
        f"no operator script for task {task_name!r}; scripted tasks: ball_assembly*, stir_in_cup*"
    )


def show_scene(source: object, task: object, model: object, data: object) -> None:
    """Operator vision: let a scripted operator see the cup and the spoon tip now.

    What a person's eyes give them (where the cup sits in the other hand, where the bowl
    is); a no-op for sources without ``observe`` or tasks without a cup and spoon tip.
    """
    observe = getattr(source, "observe", None)
    if observe is None or not getattr(task, "name", "").startswith("stir_in_cup"):
        return
    state = task.state(model, data)  # type: ignore[attr-defined]
    cup = state.objects["cup"]
    observe(cup.pos, cup.rotation()[:, 2], state.points["spoon_tip"])


def nominal_layout(task_name: str) -> dict[str, NDArray[np.float64]]:
    """Object keypoints of the task's nominal (un-jittered) start, world [m]."""
    from dexteleop.robots.sim.tasks import make_task

    task = make_task(task_name)
    return task.initial_keypoints()


def make_scripted_operator(
    cfg: ScriptedSourceConfig,
    layout: Layout | None,
    operator_to_robot: OperatorToRobotConfig,
    clock: Callable[[], float],
    rate_hz: float = 30.0,
) -> ScriptedOperator:
    """A seeded scripted operator for ``cfg.task`` laid out as ``layout`` (nominal if None)."""
    layout = layout if layout is not None else nominal_layout(cfg.task)
    imperfections = OperatorImperfections() if cfg.imperfections else OperatorImperfections.none()
    return ScriptedOperator(
        script_for_task(cfg.task, layout, cfg.speed),
        imperfections,
        seed=cfg.seed,
        rate_hz=rate_hz,
        operator_to_robot=operator_to_robot,
        clock=clock,
    )
