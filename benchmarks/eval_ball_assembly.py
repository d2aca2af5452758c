"""Ball Assembly evaluation: every residual method on scripted-operator episodes (paper sec. 4).

Per method and operator seed, one closed-loop episode in MuJoCo: the scripted operator
(with its imperfections: fingertip tracking noise, jitter, dropouts, latency,
over-closure) drives ``DexTeleopQuest`` -> ``DexTeleopBimanual`` at 30 Hz, task
``ball_assembly`` at nominal physics (0.1 kg ball, friction 0.5). Reported per episode:
the stages passed (grasped_lifted, transported, placed) and the right-thumb tactile force
magnitude [N]: mean and std over the ticks where the thumb touches something
(``|f| > contact_threshold_n``, the paper's "tactile force mean +- std" during
manipulation), its peak, and the largest residual on arm and hand joints [rad].

Usage: ``python benchmarks/eval_ball_assembly.py [--methods none,pd,force_tracking,dexteleop]
[--seeds 0,1,2,3,4] [--set f_min=2.0 --set ...] [--no-write]``; prints JSON and writes
``benchmarks/results/eval_ball_assembly.json``. Runtime: ~3-5 s of wall time per episode
on the 2-core CPU (20 episodes: 65 s measured).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import time
from pathlib import Path

import numpy as np

from dexteleop.collector import DexTeleopQuest, DexTeleopQuestConfig
from dexteleop.robots import DexTeleopBimanual, DexTeleopBimanualConfig
from dexteleop.robots.models.bimanual_constants import ARM_SLICES, HAND_SLICES

RESULTS = Path(__file__).resolve().parent / "results"
TASK = "ball_assembly"
RIGHT_THUMB = 5  # canonical fingertip order: left thumb..pinky, right thumb..pinky
METHODS = ("none", "pd", "force_tracking", "dexteleop")
CONTACT_THRESHOLD_N = 0.2  # the residual's default f_release [N]


def _parse_value(text: str) -> object:
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text


def run_episode(
    method: str, seed: int, overrides: dict[str, object] | None = None, extra_s: float = 2.0
) -> dict[str, object]:
    """One scripted episode; returns stages, thumb-force statistics [N] and residual sizes [rad]."""
    robot_cfg = DexTeleopBimanualConfig(cameras={}, task=TASK)
    teleop_cfg = DexTeleopQuestConfig(source="scripted")
    teleop_cfg.residual = dataclasses.replace(
        teleop_cfg.residual, method=method, **(overrides or {})
    )
    teleop_cfg.scripted.seed = seed
    teleop_cfg.scripted.task = TASK
    teleop_cfg.scripted.imperfections = True
    t0 = time.perf_counter()
    with DexTeleopBimanual(robot_cfg) as robot, DexTeleopQuest(teleop_cfg) as teleop:
        task = robot.sim.task
        task.set_trial(None)  # nominal physics and start: identical across methods
        robot.reset()
        teleop.prepare_episode(task.initial_keypoints())
        ticks = round(robot_cfg.fps * (teleop.source.script.duration + extra_s))
        states, thumb = [], np.empty(ticks)
        dq_arm = dq_hand = 0.0
        for tick in range(ticks):
            obs = robot.get_observation()
            teleop.send_feedback(obs)
            robot.send_action(teleop.get_action())
            states.append(task.state(robot.sim.model, robot.sim.data))
            forces, _ = robot.read_tactile()
            thumb[tick] = float(np.linalg.norm(forces[RIGHT_THUMB]))
            dq = teleop.last_step.dq
            dq_arm = max(dq_arm, float(np.abs(dq[ARM_SLICES["right"]]).max()))
            dq_hand = max(dq_hand, float(np.abs(dq[HAND_SLICES["right"]]).max()))
        result = task.stages(states)
    touching = thumb[thumb > CONTACT_THRESHOLD_N]
    return {
        "method": method,
        "seed": seed,
        "stages": dict(zip(result.names, result.passed, strict=True)),
        "stages_passed": "".join("1" if p else "0" for p in result.passed),
        "dropped_at_s": result.details.get("dropped_at"),
        "thumb_force_mean_n": float(touching.mean()) if touching.size else 0.0,
        "thumb_force_std_n": float(touching.std()) if touching.size else 0.0,
        "thumb_force_peak_n": float(thumb.max()),
        "thumb_contact_s": float(touching.size / robot_cfg.fps),
        "max_residual_right_arm_rad": dq_arm,
        "max_residual_right_hand_rad": dq_hand,
        "wall_s": time.perf_counter() - t0,
    }


def summarize(episodes: list[dict[str, object]], method: str) -> dict[str, object]:
    """Per-method stage success rates and thumb force pooled over seeds (mean of means)."""
    rows = [e for e in episodes if e["method"] == method]
    passed = np.array([[c == "1" for c in str(e["stages_passed"])] for e in rows])
    return {
        "stage_success": passed.mean(axis=0).round(3).tolist(),
        "thumb_force_mean_n": float(np.mean([e["thumb_force_mean_n"] for e in rows])),
        "thumb_force_std_n": float(np.mean([e["thumb_force_std_n"] for e in rows])),
        "thumb_force_peak_n": float(np.max([e["thumb_force_peak_n"] for e in rows])),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--methods", default=",".join(METHODS))
    parser.add_argument("--seeds", default="0,1,2,3,4")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="ResidualConfig override for every method, e.g. --set f_min=2.0",
    )
    parser.add_argument("--no-write", action="store_true", help="print only")
    args = parser.parse_args()
    overrides = {k: _parse_value(v) for k, v in (kv.split("=", 1) for kv in args.set)}
    methods = args.methods.split(",")
    seeds = [int(s) for s in args.seeds.split(",")]
    t0 = time.perf_counter()
    episodes = []
    for method in methods:
        for seed in seeds:
            ep = run_episode(method, seed, overrides)
            episodes.append(ep)
            print(
                f"# {method:15s} seed {seed}: {ep['stages_passed']} thumb "
                f"{ep['thumb_force_mean_n']:.1f}+-{ep['thumb_force_std_n']:.1f} N "
                f"peak {ep['thumb_force_peak_n']:.1f} N dq arm "
                f"{ep['max_residual_right_arm_rad']:.3f} hand "
                f"{ep['max_residual_right_hand_rad']:.3f} rad",
                flush=True,
            )
    report = {
        "task": TASK,
        "physics": "nominal (trial None)",
        "operator": "scripted, imperfections on",
        "thumb_force": f"right thumb |f| over ticks with |f| > {CONTACT_THRESHOLD_N} N",
        "overrides": overrides,
        "methods": {m: summarize(episodes, m) for m in methods},
        "episodes": episodes,
        "runtime_s": time.perf_counter() - t0,
        "machine": {"python": platform.python_version(), "cpu": platform.processor()},
    }
    print(json.dumps(report, indent=2))
    if not args.no_write:
        RESULTS.mkdir(exist_ok=True)
        (RESULTS / "eval_ball_assembly.json").write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
