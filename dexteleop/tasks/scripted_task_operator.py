"""The scripted operator for a registered task, planned from the task's start layout."""

from __future__ import annotations

import inspect
from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from dexteleop.models.bimanual_constants import TACTILE_PAD_SITES
from dexteleop.models.sharpa_wave_constants import SIDES
from dexteleop.sim_operator.operator_imperfections import OperatorImperfections
from dexteleop.sim_operator.operator_script import OperatorScript
from dexteleop.sim_operator.scripted_operator import ScriptedOperator
from dexteleop.sim_operator.scripted_source_config import ScriptedSourceConfig
from dexteleop.tasks.task_registry import find_task_spec, make_task, task_preset, task_spec
from dexteleop.tasks.task_spec import Layout
from dexteleop.tracking.coordinate_frames import OperatorToRobotConfig


def script_for_task(
    task_name: str, layout: Layout, speed: float = 1.0, hold_s: float = 0.0
) -> OperatorScript:
    """The operator script for the preset ``task_name`` given its object keypoints (world, m).

    ``hold_s``: extra time [s] the task's final hold lasts (Stir in Cup: the cup stays
    lifted after the spoon is out); ignored by tasks without one.
    """
    return task_spec(task_name).operator_script(task_preset(task_name), layout, speed, hold_s)


def operator_script_source(task_name: str) -> Path:
    """The source file of the task's operator script (part of a recording's fingerprint)."""
    return Path(inspect.getsourcefile(task_spec(task_name).operator_script) or "")


def robot_hand_view(model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, NDArray[np.float64]]:
    """What the operator sees of the robot's hands: each fingertip pad (``<side>_<finger>_pad``)
    and each hand's grasp centre (``<side>_grasp``: midway between the thumb pad and the
    middle of the index and middle pads), world [m]."""
    points: dict[str, NDArray[np.float64]] = {}
    for site in TACTILE_PAD_SITES:
        points[site] = data.site_xpos[
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
        ].copy()
    for side in SIDES:
        thumb = points[f"{side}_thumb_pad"]
        fingers = 0.5 * (points[f"{side}_index_pad"] + points[f"{side}_middle_pad"])
        points[f"{side}_grasp"] = 0.5 * (thumb + fingers)
    return points


def show_scene(source: object, task: object, model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Operator vision: let a scripted operator see the scene now.

    What a person's eyes give them: what the task shows (its ``operator_view``: the ball,
    the cup and its axis, the spoon's bowl) and the robot's hands
    (:func:`robot_hand_view`); a no-op for sources without ``observe``.
    """
    observe = getattr(source, "observe", None)
    if observe is None:
        return
    spec = find_task_spec(getattr(task, "name", ""))
    points: dict[str, NDArray[np.float64]] = robot_hand_view(model, data)
    directions: dict[str, NDArray[np.float64]] = {}
    if spec is not None and spec.operator_view is not None:
        seen_points, seen_directions = spec.operator_view(task.state(model, data))  # type: ignore[attr-defined]
        points.update(seen_points)
        directions.update(seen_directions)
    observe(points, directions)


def nominal_layout(task_name: str) -> dict[str, NDArray[np.float64]]:
    """Object keypoints of the task's nominal (un-jittered) start, world [m]."""
    return make_task(task_name).initial_keypoints()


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
