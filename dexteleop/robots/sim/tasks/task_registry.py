"""The registry of simulated tasks: task name -> class, and :func:`make_task` from a preset name."""

from __future__ import annotations

from dexteleop.configs.tasks import TASK_PRESETS, BallAssemblyPreset, StirInCupPreset, task_preset
from dexteleop.errors import ConfigError
from dexteleop.robots.sim.tasks.ball_assembly import BallAssemblyTask
from dexteleop.robots.sim.tasks.stir_in_cup import StirInCupTask
from dexteleop.robots.sim.tasks.task_base import TaskBase

# Task class per preset type; every preset in TASK_PRESETS builds one of these.
TASKS: dict[str, type[TaskBase]] = {
    "ball_assembly": BallAssemblyTask,
    "stir_in_cup": StirInCupTask,
}
_CLASS_OF_PRESET: dict[type, type[TaskBase]] = {
    BallAssemblyPreset: BallAssemblyTask,
    StirInCupPreset: StirInCupTask,
}


def registered_tasks() -> tuple[str, ...]:
    """Names accepted by :func:`make_task` (the task presets)."""
    return tuple(sorted(TASK_PRESETS))


def make_task(name: str) -> TaskBase:
    """A fresh task built from the preset called ``name`` (e.g. ``"ball_assembly"``).

    Raises:
        ConfigError: ``name`` is not a registered preset (the message lists them).
    """
    if name not in TASK_PRESETS:
        raise ConfigError(f"unknown task {name!r}; registered tasks are {list(registered_tasks())}")
    preset = task_preset(name)
    return _CLASS_OF_PRESET[type(preset)](preset)  # type: ignore[arg-type]
