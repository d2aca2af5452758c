"""The flags of ``dexteleop-eval`` (a draccus config, LeRobot's ``--key=value`` style).

Seeds of the reported run: development used operator seeds 0-4, 100-104 and 1000-1049
(the over-closure calibration and the operator's scripts), the held-out demonstration
yield operator seeds 2000-2019, all at nominal physics; the tests use physics seed 0 and
earlier reports physics seed 1. The reported run draws its demonstrations from operator
seed 3000 on and its physics from seed 2, none of them used before (docs/evaluation.md,
"Honesty").
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from dexteleop.configs.residual import RESIDUAL_PRESETS
from dexteleop.errors import ConfigError

DEFAULT_TASKS = ("ball_assembly", "stir_in_cup")
DEFAULT_METHODS = ("none", "pd", "force_tracking", "dexteleop")
REPORT_OPERATOR_SEED = 3000
REPORT_PHYSICS_SEED = 2
# Where trials run (``dexteleop.evaluation.trial_executors``).
EXECUTORS: tuple[str, ...] = ("process", "serial", "ray")


@dataclass
class EvalConfig:
    """``dexteleop-eval`` options.

    Attributes:
        out: output directory (``results.csv``, ``summary.json``, ``table.md``,
            ``run.json``, ``trajectories/``, ``traces/``, plots).
        tasks: registered tasks to evaluate.
        methods: residual presets, optionally ``name:key=value,key=value``.
        overrides: ``KEY=VALUE`` ``ResidualConfig`` overrides applied to every method
            (``residual.`` prefix optional).
        trials: trial indices per trajectory.
        first_trial: first trial index.
        physics_seed: seed of every trial's physics draw.
        trajectories: scripted demonstrations (operators) per task.
        trajectory: recorded trajectories to replay instead, ``[TASK=]PATH`` (.npz,
            headset or episode .mcap, or a dexteleop dataset).
        episode: dataset episode for ``trajectory``.
        operator_seed: first scripted operator seed.
        choose: record successive operator seeds and keep those that pass every stage, as
            an operator records a failed demonstration again (false: trajectory k is
            operator seed + k as recorded).
        choose_tries: recordings per demonstration before the best failed one is kept.
        record_method: the residual in the loop while demonstrations are recorded.
        operator: scripted operator imperfections, ``KEY=VALUE`` (e.g. ``over_closure=0.3``,
            ``latency=0.08``, ``scale=2``).
        imperfections: the scripted operator's imperfections on (false: a perfect operator).
        sweep: an operator imperfection sweep, ``KEY=V1,V2,...`` (e.g. ``scale=0,0.5,1,2``).
        sweep_trials: trials per sweep level.
        tail_s: recorded beyond the script's end [s].
        max_ticks: truncate trajectories (smoke tests only).
        fps: control rate [Hz].
        executor: ``process`` (local pool), ``serial`` or ``ray``.
        workers: worker processes of the process executor.
        ray_address: Ray cluster address (default: a local Ray).
        resume: continue an interrupted run in ``out`` (same parameters).
        report_only: rebuild summary, table and plots from ``results.csv`` for the trials
            given (``trials`` may be fewer than were run); run no trial.
        plots: write the PNG plots.
        progress: show a progress bar.
    """

    out: Path | None = None
    tasks: list[str] = field(default_factory=lambda: list(DEFAULT_TASKS))
    methods: list[str] = field(default_factory=lambda: list(DEFAULT_METHODS))
    overrides: list[str] = field(default_factory=list)
    trials: int = 20
    first_trial: int = 0
    physics_seed: int = REPORT_PHYSICS_SEED
    trajectories: int = 5
    trajectory: list[str] = field(default_factory=list)
    episode: int = 0
    operator_seed: int = REPORT_OPERATOR_SEED
    choose: bool = True
    choose_tries: int = 8
    record_method: str = "dexteleop"
    operator: list[str] = field(default_factory=list)
    imperfections: bool = True
    sweep: str | None = None
    sweep_trials: int = 20
    tail_s: float = 1.0
    max_ticks: int | None = None
    fps: int = 30
    executor: str = "process"
    workers: int = 2
    ray_address: str | None = None
    resume: bool = False
    report_only: bool = False
    plots: bool = True
    progress: bool = True

    def __post_init__(self) -> None:
        if self.out is None:
            raise ConfigError("--out is required: the evaluation's output directory")
        if self.trials < 0 or self.first_trial < 0 or self.trajectories < 1:
            raise ConfigError(
                f"--trials={self.trials}, --first_trial={self.first_trial}, "
                f"--trajectories={self.trajectories}; expected >= 0, >= 0, >= 1"
            )
        if self.executor not in EXECUTORS:
            raise ConfigError(f"--executor={self.executor!r}; expected one of {EXECUTORS}")
        if self.workers < 1 or self.sweep_trials < 0 or not 1 <= self.fps <= 1000:
            raise ConfigError(
                f"--workers={self.workers}, --sweep_trials={self.sweep_trials}, "
                f"--fps={self.fps}; expected >= 1, >= 0 and 1..1000 Hz"
            )
        if self.choose_tries < 1:
            raise ConfigError(f"--choose_tries={self.choose_tries}; expected >= 1")
        if self.record_method not in RESIDUAL_PRESETS:
            raise ConfigError(
                f"--record_method={self.record_method!r}; expected one of "
                f"{', '.join(RESIDUAL_PRESETS)}"
            )
        if not self.tasks or not self.methods:
            raise ConfigError(
                f"--tasks={self.tasks} --methods={self.methods}; expected one or more"
            )
