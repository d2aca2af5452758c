"""The scripted demonstrator's own success on the policies' held-out trials.

Runs the collection's demonstrator (same operator, residual and robot as
``dexteleop-collect``) on trials ``FIRST..STOP`` of ``--scene_seed`` without recording, so
its rate sits beside a policy's rolled out on the same trials (``dexteleop-rollout
--env.trial_seed=<scene_seed>``: the same layout and physics per trial index).

    python studies/policies/demonstrator_rate.py --scene_seed 9100 --trials 0:50 \\
        --out studies/policies/results/demonstrator_9100.json
"""

from __future__ import annotations

import argparse
import json
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")


def _run(job: tuple[int, int, int, float, list[int]]) -> list[dict]:
    from dexteleop.policies.collect_options import CollectOptions
    from dexteleop.policies.demonstration_collector import make_demonstrator, run_attempt

    scene_seed, operator_seed, _, scale, trials = job
    opts = CollectOptions(
        scene_seed=scene_seed, operator_seed=operator_seed, operator_scale=scale, cameras={}
    )
    robot, teleop, imperfections = make_demonstrator(opts)
    rows = []
    with robot, teleop:
        for k in trials:
            t0 = time.perf_counter()
            passed, ticks, _ = run_attempt(opts, robot, teleop, None, imperfections, k)
            rows.append(
                {"trial": k, "stages": passed, "ticks": ticks, "wall_s": time.perf_counter() - t0}
            )
    return rows


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scene_seed", type=int, required=True)
    p.add_argument("--operator_seed", type=int, default=0)
    p.add_argument("--operator_scale", type=float, default=0.0)
    p.add_argument("--trials", required=True, help="FIRST:STOP (stop excluded)")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", type=Path, required=True)
    a = p.parse_args()
    from dexteleop.evaluation.aggregation import wilson_interval

    first, stop = (int(x) for x in a.trials.split(":"))
    trials = list(range(first, stop))
    jobs = [
        (a.scene_seed, a.operator_seed, w, a.operator_scale, trials[w :: a.workers])
        for w in range(a.workers)
    ]
    with ProcessPoolExecutor(a.workers) as pool:
        rows = sorted((r for part in pool.map(_run, jobs) for r in part), key=lambda r: r["trial"])
    names = list(rows[0]["stages"])
    rates = {}
    for i, name in enumerate(names):
        # Stage k counts a trial that passed it and every stage before it.
        n = sum(all(r["stages"][s] for s in names[: i + 1]) for r in rows)
        _, lo, hi = wilson_interval(n, len(rows))
        rates[name] = {"passes": n, "rate": n / len(rows), "low": lo, "high": hi}
    out = {
        "scene_seed": a.scene_seed,
        "operator_seed": a.operator_seed,
        "operator_scale": a.operator_scale,
        "trials": [first, stop],
        "stages": rates,
        "per_trial": rows,
    }
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(out, indent=2) + "\n")
    print(
        {
            k: f"{100 * v['rate']:.0f}% [{100 * v['low']:.0f}-{100 * v['high']:.0f}]"
            for k, v in rates.items()
        }
    )


if __name__ == "__main__":
    main()
