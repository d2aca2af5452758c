"""How fast a bad flag is answered: wall time from start to exit of the commands.

Runs each bad command line of ``tests/cli/bad_flags.py`` (the value errors of the
recorder's, the evaluation's, training's, the rollout's and the viewer's error tests, plus
unknown flags) as a child process, the console script users run, ``--repeats`` times;
checks each answer (exit status 2, one line ``dexteleop-<cmd>: ...``) and reports per case
the median and p99 wall time, and the overall max. The goal is under 2 s: flags are
checked before LeRobot and torch are imported. The machine's load average before and after
is recorded, since a shared machine slows every figure.

Usage: ``python benchmarks/bench_config_errors.py [--repeats 7] [--no-write]``; writes
``benchmarks/results/config_errors.json``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from bench_report import machine, publish

REPO = Path(__file__).resolve().parents[1]
GOAL_S = 2.0

sys.path.insert(0, str(REPO / "tests" / "cli"))
from bad_flags import BAD_FLAGS, BadFlag  # noqa: E402


def _command(case: BadFlag) -> list[str]:
    """The console script next to this interpreter (as installed), else ``python -m``."""
    script = Path(sys.executable).parent / case.command
    if script.is_file():
        return [str(script)]
    found = shutil.which(case.command)
    return [found] if found else [sys.executable, "-m", case.module]


def _time_case(case: BadFlag, repeats: int, env: dict[str, str]) -> dict[str, object]:
    walls: list[float] = []
    answers: set[str] = set()
    ok = True
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "out"
        cmd = [*_command(case), *case.argv(root)]
        for _ in range(repeats):
            t0 = time.perf_counter()
            proc = subprocess.run(cmd, capture_output=True, text=True, env=env, check=False)
            walls.append(time.perf_counter() - t0)
            lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
            answers.add(lines[-1] if lines else "")
            ok &= (
                proc.returncode == 2
                and len(lines) == 1
                and lines[0].startswith(f"{case.command}: ")
                and case.expected in lines[0]
                and not root.exists()
            )
    w = np.array(walls)
    return {
        "command": case.command,
        "flag": case.flags[-1],
        "answer": sorted(answers),
        "answered_as_expected": ok,
        "wall_s_median": float(np.median(w)),
        "wall_s_p99": float(np.percentile(w, 99)),
        "wall_s_max": float(w.max()),
        "wall_s": [round(float(x), 4) for x in w],
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=7)
    p.add_argument("--no-write", action="store_true")
    args = p.parse_args()
    env = {**os.environ, "HF_HUB_OFFLINE": "1"}
    load_before = os.getloadavg()
    cases = [_time_case(case, args.repeats, env) for case in BAD_FLAGS]
    load_after = os.getloadavg()
    per_command: dict[str, dict[str, float]] = {}
    for name in dict.fromkeys(c["command"] for c in cases):
        w = np.concatenate([c["wall_s"] for c in cases if c["command"] == name])
        per_command[str(name)] = {
            "wall_s_median": float(np.median(w)),
            "wall_s_p99": float(np.percentile(w, 99)),
            "wall_s_max": float(w.max()),
        }
    wall_max = max(float(c["wall_s_max"]) for c in cases)  # type: ignore[arg-type]
    report = {
        "repeats": args.repeats,
        "goal_s": GOAL_S,
        "wall_s_max": wall_max,
        "within_goal": wall_max < GOAL_S,
        "all_answered_as_expected": all(c["answered_as_expected"] for c in cases),
        "per_command": per_command,
        "cases": cases,
        "load_average_before": load_before,
        "load_average_after": load_after,
        "machine": machine(),
        "path": "console script start to exit, one bad flag each (tests/cli/bad_flags.py)",
    }
    publish(report, "config_errors.json", write=not args.no_write)


if __name__ == "__main__":
    main()
