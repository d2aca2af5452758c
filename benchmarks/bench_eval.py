"""Replay-evaluation budget: 100 trials x 4 methods x 2 tasks with ``dexteleop-eval`` (<= 10 min).

Runs the command users run (``python -m dexteleop.cli.eval``, local process pool, no
cameras) in a subprocess, timing the whole command (trajectory recording, worker start,
replay, report and plots). Per-trial replay times come from ``results.csv`` (``wall_s``,
one worker's time for one trial). The machine's load average before and after is
recorded, since a shared machine slows every figure.

Usage: ``python benchmarks/bench_eval.py [--out DIR] [--trials 100] [--workers 2]
[-- extra dexteleop-eval args]``; writes ``benchmarks/results/eval.json``.
"""

from __future__ import annotations

import argparse
import csv
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from bench_report import machine, publish

BUDGET_S = 10 * 60  # DESIGN.md


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("outputs/bench_eval"))
    p.add_argument("--trials", type=int, default=100)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--no-write", action="store_true")
    p.add_argument("extra", nargs="*", help="more dexteleop-eval arguments (after --)")
    args = p.parse_args()
    cmd = [
        sys.executable,
        "-m",
        "dexteleop.cli.eval",
        f"--out={args.out}",
        "--tasks=[ball_assembly,stir_in_cup]",
        "--methods=[none,pd,force_tracking,dexteleop]",
        f"--trials={args.trials}",
        f"--workers={args.workers}",
        "--progress=false",
        *args.extra,
    ]
    load_before = os.getloadavg()
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, check=False)
    wall = time.perf_counter() - t0
    load_after = os.getloadavg()
    with (args.out / "results.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    per_task: dict[str, dict[str, float]] = {}
    for task in sorted({r["task"] for r in rows}):
        w = np.array([float(r["wall_s"]) for r in rows if r["task"] == task])
        c = np.array([float(r["cpu_s"]) for r in rows if r["task"] == task])
        per_task[task] = {
            "trials": int(w.size),
            "trial_wall_s_median": float(np.median(w)),
            "trial_wall_s_p99": float(np.percentile(w, 99)),
            "trial_wall_s_sum": float(w.sum()),
            "trial_cpu_s_median": float(np.median(c)),
            "trial_cpu_s_sum": float(c.sum()),
        }
    cpu = sum(v["trial_cpu_s_sum"] for v in per_task.values())
    report = {
        "command": " ".join(["dexteleop-eval", *cmd[3:]]),
        "returncode": proc.returncode,
        "wall_s": wall,
        "budget_s": BUDGET_S,
        "within_budget": wall <= BUDGET_S,
        "trials": len(rows),
        "workers": args.workers,
        "per_task": per_task,
        "replay_cpu_s_sum": cpu,
        # Replay CPU time spread over the workers: the replay's wall time on an idle machine
        # with that many free cores (recording, worker start and report not included).
        "replay_wall_s_idle_projection": cpu / max(1, args.workers),
        # The same for every planned trial (mean CPU per trial of each task), so that an
        # interrupted run still projects the full one.
        "full_run_replay_wall_s_idle_projection": sum(
            v["trial_cpu_s_sum"] / v["trials"] * 4 * args.trials for v in per_task.values()
        )
        / max(1, args.workers),
        "load_average_before": load_before,
        "load_average_after": load_after,
        "machine": machine(),
        "path": "dexteleop-eval as users run it: scripted recording, process pool, no cameras",
    }
    publish(report, "eval.json", write=not args.no_write)


if __name__ == "__main__":
    main()
