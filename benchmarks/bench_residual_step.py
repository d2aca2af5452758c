"""Tactile residual step per control tick, with and without the friction cones and the slip
gate.

The inputs are those of a real episode: one Ball Assembly replay trial (the evaluation's
``ReplayRunner``, preset ``dexteleop_cones``) is run once and every tick's residual inputs
(command, measured joints, tactile forces and points, contact Jacobians, fingertip frames)
are kept.
Each preset then replays those inputs through a fresh ``TactileResidual.compute``, the call
the teleoperator and the evaluation make, and the time of each call is recorded (the
Jacobians and frames come from the robot model, outside the residual, as in the
teleoperator). Usage: ``python benchmarks/bench_residual_step.py [--trajectory NPZ]``;
writes ``benchmarks/results/residual_step.json``. Budget: the teleop step's (DESIGN.md,
p50 <= 1.0 ms for the whole step), of which the residual is a part.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from bench_report import machine, publish  # type: ignore[import-not-found]

import dexteleop.evaluation.replay_runner as replay_runner
from dexteleop.configs.residual import residual_preset
from dexteleop.evaluation.replay_runner import ReplayRunner, TrialSpec
from dexteleop.residual.tactile_residual import TactileResidual

REPO = Path(__file__).resolve().parents[1]
PRESETS = (
    "dexteleop",
    "dexteleop_cones",
    "dexteleop_cones_sliding",
    "dexteleop_cones_tangential",
    "dexteleop_slip",
    "force_tracking",
    "force_tracking_cones",
)


class _Recording(TactileResidual):
    """The evaluation's residual, keeping every tick's arguments."""

    inputs: ClassVar[list[tuple[Any, ...]]] = []

    def compute(self, *args: Any, **kwargs: Any):  # type: ignore[no-untyped-def]
        _Recording.inputs.append(tuple(_copy(a) for a in args))
        return super().compute(*args, **kwargs)


def _copy(value: Any) -> Any:
    if isinstance(value, tuple):
        return tuple(_copy(v) for v in value)
    return None if value is None else np.array(value, copy=True)


def record_inputs(trajectory: str) -> list[tuple[Any, ...]]:
    """Every tick's residual inputs of one replay trial of ``trajectory``."""
    replay_runner.TactileResidual = _Recording  # type: ignore[misc]
    try:
        runner = ReplayRunner()
        spec = TrialSpec(
            task="ball_assembly",
            # With the cones on, so that the fingertip frames are among the inputs.
            method="dexteleop_cones",
            residual=residual_preset("dexteleop_cones"),
            trajectory=0,
            trajectory_path=trajectory,
            trial=0,
            physics_seed=0,
        )
        runner.run(spec)
        runner.close()
    finally:
        replay_runner.TactileResidual = TactileResidual  # type: ignore[misc]
    return list(_Recording.inputs)


def time_preset(name: str, inputs: list[tuple[Any, ...]], repeats: int) -> dict[str, float]:
    """p50/p99/mean [ms] of ``TactileResidual.compute`` over the recorded ticks."""
    times = []
    for _ in range(repeats):
        residual = TactileResidual(residual_preset(name))
        for args in inputs:
            t0 = time.perf_counter()
            residual.compute(*args)
            times.append(time.perf_counter() - t0)
    ms = 1e3 * np.asarray(times)
    return {
        "p50_ms": round(float(np.percentile(ms, 50)), 4),
        "p99_ms": round(float(np.percentile(ms, 99)), 4),
        "mean_ms": round(float(ms.mean()), 4),
        "ticks": int(ms.size),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--trajectory",
        default=str(REPO / "docs/evaluation/trajectories/ball_assembly__default__0.npz"),
        help="Ball Assembly trajectory (.npz) whose replay provides the inputs",
    )
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    inputs = record_inputs(args.trajectory)
    result = {
        "benchmark": "residual_step",
        "what": "TactileResidual.compute on one Ball Assembly replay's recorded inputs",
        "machine": machine(),
        "trajectory": Path(args.trajectory).name,
        "presets": {name: time_preset(name, inputs, args.repeats) for name in PRESETS},
        "budget": {"teleop_step_p50_ms": 2.5},
    }
    publish(result, "residual_step.json")


if __name__ == "__main__":
    main()
