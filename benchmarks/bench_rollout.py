"""Rollout benchmark: ``dexteleop-rollout`` as users run it, the policy's inference timed.

Runs ``dexteleop-rollout`` (in process, recording on) on a trained checkpoint for
``--trials`` Ball Assembly trials at each ``--threads`` setting and times every call of
the policy (``PolicyRunner.act``: observation processing, a DDIM chunk every
``n_action_steps`` calls, the queue pop otherwise) and of the environment's step
(simulation, stage detection, observation). Reports medians and p99 per setting: the
inference cost of a rollout, and what torch's thread count does to it. ``--busy N`` runs
N busy processes beside it, as when two rollouts or a training share the machine.

Usage::

    python benchmarks/bench_rollout.py --policy <train>/checkpoints/last/pretrained_model
        [--trials 3] [--threads 1 2] [--trial_seed 4800] [--busy 0]
        [--output benchmarks/results/rollout.json]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import platform
import shutil
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("HF_HUB_OFFLINE", "1")

from dexteleop.cli.rollout import main as rollout_main
from dexteleop.envs.dexteleop_env import DexTeleopEnv
from dexteleop.policies.policy_runner import PolicyRunner


def _timed(fn: Callable[..., Any], into: list[float]) -> Callable[..., Any]:
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        t0 = time.perf_counter()
        out = fn(*args, **kwargs)
        into.append(time.perf_counter() - t0)
        return out

    return wrapper


def _timed_act(chunk: list[float], pop: list[float]) -> Callable[..., Any]:
    """``PolicyRunner.act`` timed, each call filed as a chunk sample or a queue pop."""
    act = PolicyRunner.act

    def wrapper(self: PolicyRunner, *args: Any, **kwargs: Any) -> Any:
        samples = self._starts_chunk()  # the action queue is empty: a DDIM chunk now
        t0 = time.perf_counter()
        out = act(self, *args, **kwargs)
        (chunk if samples else pop).append(time.perf_counter() - t0)
        return out

    return wrapper


def _spin() -> None:
    while True:
        pass


def _stats_ms(samples: list[float]) -> dict[str, float]:
    a = 1e3 * np.asarray(samples)
    return {
        "median": float(np.median(a)),
        "p99": float(np.percentile(a, 99)),
        "max": float(a.max()),
        "n": int(a.size),
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--policy", type=Path, required=True, help="pretrained_model folder")
    p.add_argument("--trials", type=int, default=3)
    p.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    p.add_argument("--trial_seed", type=int, default=4800)
    p.add_argument("--episode_length", type=int, default=750)
    p.add_argument("--busy", type=int, default=0, help="busy processes beside the rollout")
    p.add_argument("--output", type=Path, default=Path("benchmarks/results/rollout.json"))
    a = p.parse_args()
    n_action_steps = json.loads((a.policy / "config.json").read_text())["n_action_steps"]
    chunk_s: list[float] = []
    pop_s: list[float] = []
    step_s: list[float] = []
    PolicyRunner.act = _timed_act(chunk_s, pop_s)  # type: ignore[method-assign]
    DexTeleopEnv.step = _timed(DexTeleopEnv.step, step_s)  # type: ignore[method-assign]
    tmp = Path(tempfile.mkdtemp(prefix="bench_rollout_"))
    rows = []
    spinners = [multiprocessing.Process(target=_spin, daemon=True) for _ in range(a.busy)]
    for proc in spinners:
        proc.start()
    try:
        for threads in a.threads:
            for samples in (chunk_s, pop_s, step_s):
                samples.clear()
            t0 = time.perf_counter()
            rollout_main(
                [
                    f"--policy.path={a.policy}",
                    "--env.cameras={}",
                    f"--env.trial_seed={a.trial_seed}",
                    f"--env.episode_length={a.episode_length}",
                    f"--n_trials={a.trials}",
                    f"--threads={threads}",
                    "--dataset.repo_id=local/bench_rollout",
                    f"--dataset.root={tmp / f'threads_{threads}'}",
                ]
            )
            wall = time.perf_counter() - t0
            rows.append(
                {
                    "threads": threads,
                    "wall_s": wall,
                    "steps": len(step_s),
                    "steps_per_s": len(step_s) / wall,
                    "policy_act_ms": _stats_ms(chunk_s + pop_s),
                    "policy_chunk_ms": _stats_ms(chunk_s),
                    "policy_pop_ms": _stats_ms(pop_s),
                    "env_step_ms": _stats_ms(step_s),
                }
            )
    finally:
        for proc in spinners:
            proc.terminate()
        shutil.rmtree(tmp, ignore_errors=True)
    result = {
        "benchmark": "rollout",
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform()},
        "load_average_after": os.getloadavg(),
        "policy": str(a.policy),
        "n_action_steps": n_action_steps,
        "trials": a.trials,
        "busy_processes": a.busy,
        "episode_length": a.episode_length,
        "rows": rows,
    }
    a.output.parent.mkdir(parents=True, exist_ok=True)
    a.output.write_text(json.dumps(result, indent=2) + "\n")
    for r in rows:
        print(
            f"threads {r['threads']}: {r['steps_per_s']:.1f} steps/s, chunk "
            f"{r['policy_chunk_ms']['median']:.1f} ms (p99 {r['policy_chunk_ms']['p99']:.1f}), "
            f"env step {r['env_step_ms']['median']:.1f} ms"
        )


if __name__ == "__main__":
    main()
