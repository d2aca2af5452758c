"""Whole teleop step: 2 arm IK + 2 hand retargets + tactile residual, per control tick.

The scripted operator's frames are generated up front (they stand for the headset), so
only the teleoperator's own work is timed: ``send_feedback`` + ``get_action`` on a
ball-assembly episode in the simulator (contacts included). Usage:
``python benchmarks/bench_teleop_step.py``; writes ``benchmarks/results/teleop_step.json``.
Budget (DESIGN.md): p50 <= 1.0 ms.
"""

from __future__ import annotations

import json
import os
import time
from collections import deque
from pathlib import Path

import numpy as np

from dexteleop.collector import DexTeleopQuest, DexTeleopQuestConfig
from dexteleop.robots import DexTeleopBimanual, DexTeleopBimanualConfig
from dexteleop.tasks.scripted_task_operator import make_scripted_operator
from dexteleop.tracking.tracking_frame import TrackingFrame
from dexteleop.tracking.tracking_source import TrackingSource

RESULTS = Path(__file__).resolve().parent / "results"
# DESIGN.md, "Performance budgets": the whole teleop step, p50 [ms].
BUDGET_P50_MS = 1.0


class PregeneratedSource(TrackingSource):
    """Frames made before the timed loop; one per read."""

    def __init__(self, frames: list[TrackingFrame]) -> None:
        super().__init__()
        self.queue = deque(frames)

    def read(self, timeout_s: float = 0.0) -> TrackingFrame | None:
        return self.queue.popleft() if self.queue else None


def main() -> None:
    seconds = 12.0
    cfg = DexTeleopQuestConfig()
    rcfg = DexTeleopBimanualConfig(cameras={}, task="ball_assembly")
    per_tick = []
    with DexTeleopBimanual(rcfg) as robot:
        layout = robot.sim.task.initial_keypoints()
        op = make_scripted_operator(cfg.scripted, layout, cfg_operator(cfg), clock=lambda: 0.0)
        frames = list(op.frames(seconds))
        teleop = DexTeleopQuest(cfg, source=PregeneratedSource(frames))
        teleop.connect()
        for _ in range(len(frames)):
            obs = robot.get_observation()
            t0 = time.perf_counter()
            teleop.send_feedback(obs)
            action = teleop.get_action()
            per_tick.append(time.perf_counter() - t0)
            robot.send_action(action)
        teleop.disconnect()
    ms = np.array(per_tick[10:]) * 1e3
    result = {
        "benchmark": "teleop_step",
        "what": "send_feedback + get_action: 2 arm IK + 2 hand retargets + residual (dexteleop)",
        "machine": {"cpu_count": os.cpu_count()},
        "ticks": int(ms.size),
        "p50_ms": float(np.median(ms)),
        "p99_ms": float(np.percentile(ms, 99)),
        "mean_ms": float(ms.mean()),
        "budget": {"p50_ms": BUDGET_P50_MS},
        "meets_budget": bool(np.median(ms) <= BUDGET_P50_MS),
    }
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "teleop_step.json").write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))


def cfg_operator(cfg: DexTeleopQuestConfig):
    from dexteleop.tracking.coordinate_frames import OperatorToRobotConfig

    return OperatorToRobotConfig(tuple(cfg.operator_translation), cfg.operator_yaw)


if __name__ == "__main__":
    main()
