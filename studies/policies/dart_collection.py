"""Demonstrations with execution noise on the right arm (DART, Laskey et al., CoRL 2017).

The scripted operator's demonstrations have no recoveries, so a policy trained on them
meets states it never saw once it drifts (``docs/policies.md``). DART perturbs what the
robot *executes* while the dataset keeps what the demonstrator *commanded*: the robot
visits states off the demonstrated path, and each is labelled with the demonstrator's
target, which leads back to it. Here the perturbation is an Ornstein-Uhlenbeck process
on the six right-arm joint targets (``--sigma`` rad stationary deviation, ``--tau`` s
correlation time), added in the robot's ``send_joint_array`` of each collection worker;
the recorded action is the teleoperator's command, unperturbed. Everything else is
``dexteleop-collect``'s (the same workers, attempts, success filter and merge).

    python studies/policies/dart_collection.py --num 100 --sigma 0.02 --tau 0.5 \\
        --scene_seed 100 --root outputs/demos/dart_100
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import shutil
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

RIGHT_ARM = slice(28, 34)


def _install_noise(sigma: float, tau: float, fps: float, seed: int) -> None:
    """Patch the simulated robot's joint-target path in this worker process."""
    from dexteleop.robots import DexTeleopBimanual

    rng = np.random.default_rng(seed)
    a = float(np.exp(-1.0 / (tau * fps)))
    state = np.zeros(6)
    send = DexTeleopBimanual.send_joint_array

    def noisy(self: DexTeleopBimanual, q: np.ndarray) -> np.ndarray:
        state[:] = a * state + sigma * np.sqrt(1.0 - a * a) * rng.standard_normal(6)
        q = np.array(q, dtype=float)
        q[RIGHT_ARM] += state
        return send(self, q)

    DexTeleopBimanual.send_joint_array = noisy


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--num", type=int, default=100)
    p.add_argument("--sigma", type=float, default=0.02, help="rad")
    p.add_argument("--tau", type=float, default=0.5, help="s")
    p.add_argument("--scene_seed", type=int, default=100)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--root", type=Path, required=True)
    p.add_argument("--repo_id", default="local/dart")
    a = p.parse_args()
    from dexteleop.policies.collect_options import CollectOptions
    from dexteleop.policies.demonstration_collector import (
        COLLECTION_KEY,
        CollectionReport,
        collect_shard,
        merge_shards,
        worker_quotas,
    )

    opts = CollectOptions(
        num_demonstrations=a.num,
        workers=a.workers,
        operator_scale=0.0,
        scene_seed=a.scene_seed,
        cameras={},
        repo_id=a.repo_id,
        root=a.root,
    )
    root = opts.resolved_root()
    shard_dir = root.with_name(root.name + ".shards")
    shutil.rmtree(shard_dir, ignore_errors=True)
    quotas = worker_quotas(a.num, a.workers)
    t0 = time.perf_counter()
    spawn = multiprocessing.get_context("spawn")
    pools = [
        ProcessPoolExecutor(
            1,
            mp_context=spawn,
            initializer=_install_noise,
            initargs=(a.sigma, a.tau, float(opts.fps), 1000 + w),
        )
        for w in range(a.workers)
    ]
    futures = [
        pool.submit(collect_shard, opts, w, a.workers, quotas[w], shard_dir / f"worker_{w}")
        for w, pool in enumerate(pools)
    ]
    shards = [f.result() for f in futures]
    for pool in pools:
        pool.shutdown()
    for s in shards:
        print(f"worker {s.worker}: kept {s.kept}, discarded {s.discarded}")
    merge_shards([s.root for s in shards if s.root is not None], root, opts.repo_id)
    shutil.rmtree(shard_dir, ignore_errors=True)
    report = CollectionReport(
        root=root,
        num_demonstrations=sum(len(s.kept) for s in shards),
        attempts=sum(len(s.kept) + len(s.discarded) for s in shards),
        discarded=sum(len(s.discarded) for s in shards),
        wall_s=time.perf_counter() - t0,
        ticks=sum(s.ticks for s in shards),
        shards=shards,
        requested=a.num,
    )
    info_path = root / "meta" / "dexteleop.json"
    info = json.loads(info_path.read_text())
    summary = report.summary(opts)
    summary["execution_noise"] = {"right_arm_sigma_rad": a.sigma, "tau_s": a.tau}
    info[COLLECTION_KEY] = summary
    info_path.write_text(json.dumps(info, indent=2))
    print(json.dumps({k: v for k, v in summary.items() if k != "options"}, indent=2))


if __name__ == "__main__":
    main()
