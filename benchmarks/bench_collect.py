"""Demonstration-collection benchmark: ``dexteleop-collect`` as users run it.

Collects ``--demonstrations`` successful Ball Assembly demonstrations (varied layouts and
physics, the scripted operator through the whole teleoperation pipeline, the residual in
the loop, the head camera at 96x72 px, h264, MCAP) over ``--workers`` processes, merges
the shards with LeRobot's ``aggregate_datasets``, and reports the wall time, the yield and
the per-attempt wall time (median, p99). The budget (issue text): 200 demonstrations in
at most 30 minutes on a 2-core machine.

Usage::

    python benchmarks/bench_collect.py [--demonstrations 200] [--workers 2]
        [--operator_scale 0] [--scene_seed 100] [--output benchmarks/results/collect.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("HF_HUB_OFFLINE", "1")

from dexteleop.policies.collect_options import CollectOptions
from dexteleop.policies.demonstration_collector import DemonstrationCollector


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--demonstrations", type=int, default=200)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--operator_scale", type=float, default=0.0)
    p.add_argument("--scene_seed", type=int, default=100)
    p.add_argument("--keep", type=Path, default=None, help="keep the dataset here")
    p.add_argument("--output", type=Path, default=Path("benchmarks/results/collect.json"))
    a = p.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench_collect_"))
    root = a.keep if a.keep is not None else tmp / "demos"
    opts = CollectOptions(
        num_demonstrations=a.demonstrations,
        workers=a.workers,
        operator_scale=a.operator_scale,
        scene_seed=a.scene_seed,
        repo_id="local/bench_collect",
        root=root,
    )
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    report = DemonstrationCollector(opts).run()
    wall = time.perf_counter() - t0
    attempts = np.array([t for s in report.shards for t in s.attempt_s])
    size = sum(f.stat().st_size for f in root.rglob("*") if f.is_file())
    result = {
        "benchmark": "collect",
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform()},
        "load_average_before": load0,
        "load_average_after": os.getloadavg(),
        "options": report.summary(opts)["options"],
        "demonstrations": report.num_demonstrations,
        "attempts": report.attempts,
        "yield": report.yield_rate,
        "wall_s": wall,
        "wall_min": wall / 60.0,
        "simulated_s": report.ticks / opts.fps,
        "realtime_factor": report.ticks / opts.fps / wall,
        "attempt_s": {
            "median": float(np.median(attempts)),
            "p99": float(np.percentile(attempts, 99)),
            "n": int(attempts.size),
        },
        "dataset_mb": size / 1e6,
        "budget": {"demonstrations": 200, "minutes": 30},
    }
    a.output.parent.mkdir(parents=True, exist_ok=True)
    a.output.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps({k: result[k] for k in ("demonstrations", "attempts", "yield", "wall_min")}))
    shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
