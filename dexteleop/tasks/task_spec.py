"""What one task tells the rest of the project: presets, scene, operator script, report layout.

Each task folder (``dexteleop/tasks/<task>/``) defines one :class:`TaskSpec` as ``TASK`` in
its ``spec.py``; the registry (:mod:`.task_registry`) finds it there. Everything outside
the folder (the robot's scene, the scripted operator, the evaluation's table and plots,
``dexteleop-render-tasks``) asks the spec instead of naming the task.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dexteleop.errors import ConfigError
from dexteleop.sim_operator.operator_script import OperatorScript
from dexteleop.tasks.task_base import TaskBase
from dexteleop.tasks.task_state import TaskState

# Object keypoints of a start layout, world [m] (``TaskBase.initial_keypoints``).
Layout = Mapping[str, NDArray[np.float64]]
# The scripted operator's plan: ``(preset, layout, speed, hold_s) -> script``; ``speed`` > 1
# plays faster, ``hold_s`` [s] extends the task's final hold (0 where it has none).
OperatorScriptFactory = Callable[[Any, Layout, float, float], OperatorScript]
# What the scripted operator sees of a task each tick: named points [m] and unit directions
# (the ``ScriptedOperator.observe`` arguments; the robot's hands are added to them).
OperatorView = Callable[
    [TaskState], tuple[Mapping[str, NDArray[np.float64]], Mapping[str, NDArray[np.float64]]]
]
# ``render(out_dir, width, height, video)``: PNGs (and an MP4) of the task's key stages.
StageRenderer = Callable[[Path, int, int, bool], None]


@dataclass(frozen=True)
class TaskSpec:
    """One registered task.

    Attributes:
        name: the default preset's name, the same as the task's folder.
        title: the task's name in plots and docs (``"Ball Assembly"``).
        short_title: its label in the paper's Table I (``"Ball Assem."``).
        task_class: builds the scene from a preset (``task_class(preset)``).
        presets: named presets, the default under ``name``; every name is a ``--robot.task``.
        operator_script: the scripted operator's plan for a preset and a start layout.
        reported_thumbs: fingertips whose force the evaluation reports (their samples are
            pooled), e.g. ``("right_thumb",)`` for a right-hand task.
        paper_table_i: the paper's Table I row per residual method: stage 1-3 success [%],
            thumb force mean and std [N] (for the table beside the measured one).
        operator_view: what the scripted operator sees of the task's objects each tick
            (the robot's hands are always seen), or None.
        render: renders the task's key stages (``dexteleop-render-tasks``), or None.
    """

    name: str
    title: str
    short_title: str
    task_class: type[TaskBase]
    presets: Mapping[str, Any]
    operator_script: OperatorScriptFactory
    reported_thumbs: tuple[str, ...]
    paper_table_i: Mapping[str, tuple[float, float, float, float, float]]
    operator_view: OperatorView | None = None
    render: StageRenderer | None = None

    def __post_init__(self) -> None:
        if self.name not in self.presets:
            raise ConfigError(
                f"task {self.name!r}: its presets {sorted(self.presets)} lack the default "
                f"preset {self.name!r}"
            )
        for key, preset in self.presets.items():
            if getattr(preset, "name", None) != key:
                raise ConfigError(
                    f"task {self.name!r}: preset {key!r} is named "
                    f"{getattr(preset, 'name', None)!r}; expected its key"
                )

    def make(self, preset_name: str | None = None) -> TaskBase:
        """A fresh task from the preset ``preset_name`` (the default preset when None)."""
        return self.task_class(self.presets[preset_name or self.name])
