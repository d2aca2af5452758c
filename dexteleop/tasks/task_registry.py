"""The task registry: every ``dexteleop/tasks/<task>/spec.py`` that defines ``TASK``.

Adding a task means adding a folder with a ``spec.py``; nothing outside the folder lists
tasks. Preset names are global: a ``--robot.task`` names a preset of one task
(``ball_assembly``, ``ball_assembly_nominal``, ...), and :func:`task_spec` finds its task.
"""

from __future__ import annotations

import importlib
import pkgutil
from functools import cache
from pathlib import Path
from typing import Any

from dexteleop.errors import ConfigError
from dexteleop.tasks.task_base import TaskBase
from dexteleop.tasks.task_spec import TaskSpec

_TASKS_DIR = Path(__file__).resolve().parent


@cache
def task_specs() -> dict[str, TaskSpec]:
    """Every registered task by name, in folder order."""
    specs: dict[str, TaskSpec] = {}
    owners: dict[str, str] = {}
    for info in sorted(pkgutil.iter_modules([str(_TASKS_DIR)]), key=lambda i: i.name):
        if not info.ispkg or not (_TASKS_DIR / info.name / "spec.py").is_file():
            continue
        spec = getattr(importlib.import_module(f"dexteleop.tasks.{info.name}.spec"), "TASK", None)
        if not isinstance(spec, TaskSpec):
            raise ConfigError(
                f"dexteleop/tasks/{info.name}/spec.py defines no TASK = TaskSpec(...)"
            )
        for preset in spec.presets:
            if preset in owners:
                raise ConfigError(
                    f"preset {preset!r} is defined by {owners[preset]} and {spec.name}"
                )
            owners[preset] = spec.name
        specs[spec.name] = spec
    return specs


@cache
def _owners() -> dict[str, TaskSpec]:
    return {preset: spec for spec in task_specs().values() for preset in spec.presets}


def registered_tasks() -> tuple[str, ...]:
    """Every preset name accepted by :func:`make_task` (and ``--robot.task``), sorted."""
    return tuple(sorted(_owners()))


def find_task_spec(name: str) -> TaskSpec | None:
    """The task that owns the preset ``name``, or None for an unregistered name."""
    return _owners().get(name)


def task_spec(name: str) -> TaskSpec:
    """The task that owns the preset ``name``.

    Raises:
        ConfigError: ``name`` is not a registered preset (the message lists them).
    """
    spec = find_task_spec(name)
    if spec is None:
        raise ConfigError(f"unknown task {name!r}; registered tasks are {list(registered_tasks())}")
    return spec


def task_preset(name: str) -> Any:
    """The preset called ``name``; raises :class:`ConfigError` listing the valid names."""
    return task_spec(name).presets[name]


def make_task(name: str) -> TaskBase:
    """A fresh task built from the preset called ``name`` (e.g. ``"ball_assembly"``)."""
    return task_spec(name).make(name)


POSE_COMPONENTS: tuple[str, ...] = (
    "pos_x",
    "pos_y",
    "pos_z",
    "quat_w",
    "quat_x",
    "quat_y",
    "quat_z",
)
"""Per object, the components of its pose in ``observation.sim.object_pose`` (world: [m],
then the unit quaternion)."""


def object_pose_names(name: str) -> tuple[str, ...]:
    """Names of the task's object-pose dimensions (``ball.pos_x`` ... ``ball.quat_z``), in
    the order of :meth:`TaskBase.object_pose_vector`."""
    return tuple(f"{obj}.{c}" for obj in make_task(name).object_bodies() for c in POSE_COMPONENTS)
