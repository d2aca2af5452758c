"""Demonstrations with execution noise on the right arm (DART, Laskey et al., CoRL 2017).

The scripted operator's demonstrations have no recoveries, so a policy trained on them
meets states it never saw once it drifts (``docs/policies.md``). DART perturbs what the
robot *executes* while the dataset keeps what the demonstrator *commanded*: the robot
visits states off the demonstrated path, and each is labelled with the demonstrator's
target, which leads back to it. Here the perturbation is an Ornstein-Uhlenbeck process
on the six right-arm joint targets (``--sigma`` rad stationary deviation, ``--tau`` s
correlation time), added in the robot's ``send_joint_array`` of each collection worker;
the recorded action is the teleoperator's command, unperturbed. Everything else is
``dexteleop-collect``'s (``DemonstrationCollector.run`` with a per-worker setup: the same
workers, attempts, success filter and merge).

    python studies/policies/dart_collection.py --num 100 --sigma 0.004 --tau 0.5 \\
        --scene_seed 100 --root outputs/demos/dart_100
"""

from __future__ import annotations

import argparse
import functools
import json
from pathlib import Path

import numpy as np

from dexteleop.models.bimanual_constants import ARM_SLICES

RIGHT_ARM = ARM_SLICES["right"]


def _install_noise(sigma: float, tau: float, fps: float, worker: int) -> None:
    """Patch the simulated robot's joint-target path in this worker process (seed 1000 +
    the worker index, so that a collection is reproducible)."""
    from dexteleop.robots import DexTeleopBimanual

    rng = np.random.default_rng(1000 + worker)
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
    p.add_argument("--sigma", type=float, default=0.004, help="rad (0.004: the level measured)")
    p.add_argument("--tau", type=float, default=0.5, help="s")
    p.add_argument("--scene_seed", type=int, default=100)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--root", type=Path, required=True)
    p.add_argument("--repo_id", default="local/dart")
    a = p.parse_args()
    from dexteleop.policies.collect_options import CollectOptions
    from dexteleop.policies.demonstration_collector import COLLECTION_KEY, DemonstrationCollector

    opts = CollectOptions(
        num_demonstrations=a.num,
        workers=a.workers,
        operator_scale=0.0,
        scene_seed=a.scene_seed,
        cameras={},
        repo_id=a.repo_id,
        root=a.root,
    )
    setup = functools.partial(_install_noise, a.sigma, a.tau, float(opts.fps))
    report = DemonstrationCollector(opts).run(worker_setup=setup)
    for s in report.shards:
        print(f"worker {s.worker}: kept {s.kept}, discarded {s.discarded}")
    info_path = report.root / "meta" / "dexteleop.json"
    info = json.loads(info_path.read_text())
    info[COLLECTION_KEY]["execution_noise"] = {"right_arm_sigma_rad": a.sigma, "tau_s": a.tau}
    info_path.write_text(json.dumps(info, indent=2))
    summary = info[COLLECTION_KEY]
    print(json.dumps({k: v for k, v in summary.items() if k != "options"}, indent=2))


if __name__ == "__main__":
    main()
