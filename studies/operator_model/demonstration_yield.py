"""Demonstration yield: how often the scripted operator's recording passes every stage.

Records one closed-loop episode per operator seed (the evaluation's recording, with a
residual in the loop) and writes per seed the stages passed, the retries and the stage
details, plus the yield with its Wilson interval, as JSON.

    python studies/operator_model/demonstration_yield.py --task ball_assembly \\
        --seeds 2000:2020 --method dexteleop --out outputs/yield_ball.json

Optional operator settings as ``--operator own_finger_share=0.2`` (``method_spec`` keys),
and residual fields over the preset as ``--residual slip_speed=0.01``.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")


def _one(job: tuple[str, int, str, dict, dict]) -> dict:
    from dexteleop.configs.residual import residual_preset
    from dexteleop.evaluation.method_spec import operator_imperfections
    from dexteleop.evaluation.nominal_trajectory import record_scripted

    task, seed, method, settings, residual = job
    t0 = time.perf_counter()
    traj = record_scripted(
        task,
        seed,
        operator_imperfections(settings, enabled=True),
        residual=residual_preset(method, control_rate_hz=30.0, **residual),
    )
    rec = traj.meta["recording_stages"]
    return {
        "seed": seed,
        "stages": {k: v["passed"] for k, v in rec["stages"].items()},
        "passed": all(v["passed"] for v in rec["stages"].values()),
        "retries": traj.meta["retries"],
        "details": rec.get("details", {}),
        "wall_s": time.perf_counter() - t0,
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--task", required=True)
    p.add_argument("--seeds", required=True, help="FIRST:STOP (stop excluded)")
    p.add_argument("--method", default="dexteleop")
    p.add_argument("--operator", action="append", default=[], help="KEY=VALUE")
    p.add_argument("--residual", action="append", default=[], help="FIELD=NUMBER")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", type=Path, required=True)
    a = p.parse_args()
    from dexteleop.evaluation.aggregation import wilson_interval
    from dexteleop.evaluation.method_spec import parse_assignments

    first, stop = (int(v) for v in a.seeds.split(":"))
    settings = parse_assignments(a.operator)
    residual = {k: float(v) for k, v in (kv.split("=", 1) for kv in a.residual)}
    jobs = [(a.task, s, a.method, settings, residual) for s in range(first, stop)]
    with ProcessPoolExecutor(a.workers) as pool:
        rows = list(pool.map(_one, jobs))
    passes = sum(r["passed"] for r in rows)
    y = wilson_interval(passes, len(rows))
    stage_names = list(rows[0]["stages"])
    doc = {
        "task": a.task,
        "method": a.method,
        "operator": {k: repr(v) for k, v in settings.items()},
        "residual": residual,
        "seeds": [first, stop],
        "yield": {"value": y.value, "low": y.low, "high": y.high, "passes": passes},
        "stage_rates": {n: sum(r["stages"][n] for r in rows) / len(rows) for n in stage_names},
        "per_seed": rows,
    }
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(doc, indent=2, default=float) + "\n")
    print(
        f"{a.task} {a.method} {a.operator} {a.residual}: yield {passes}/{len(rows)} = "
        f"{100 * y.value:.0f}% "
        f"[{100 * y.low:.0f}-{100 * y.high:.0f}], stages "
        + ", ".join(f"{n} {100 * v:.0f}%" for n, v in doc["stage_rates"].items())
    )


if __name__ == "__main__":
    main()
