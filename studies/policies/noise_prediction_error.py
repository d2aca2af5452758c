"""Per action dimension, a trained diffusion policy's training-target error on training data.

Loads the checkpoint with its saved preprocessor, builds a batch of the training view
(in-memory frames, the policy's windows), noises the action chunks at random timesteps
with the policy's own scheduler and reports the U-Net's squared error per joint against
its training target (the noise, or the clean chunk for ``prediction_type=sample``): which
dimensions hold the training loss up. Then the same at fixed timesteps with the
conditioning shuffled across the batch (does the prediction use the observation?), and
the error of whole sampled chunks against the demonstrated ones.

    python studies/policies/noise_prediction_error.py \\
        --policy outputs/train/lowdim_tactile_true/checkpoints/last/pretrained_model \\
        --dataset outputs/datasets/lowdim_<hash> --samples 256
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch
from checkpoint_view import load_checkpoint_view


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--policy", type=Path, required=True)
    p.add_argument("--dataset", type=Path, required=True, help="a dataset without cameras")
    p.add_argument("--samples", type=int, default=256)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    from dexteleop.models.bimanual_constants import JOINT_KEYS

    policy, pre, _, view = load_checkpoint_view(a.policy, a.dataset)
    cfg = policy.config
    rng = np.random.default_rng(a.seed)
    torch.manual_seed(a.seed)
    items = [view[int(i)] for i in rng.integers(0, len(view), a.samples)]
    batch = pre(torch.utils.data.default_collate(items))
    model = policy.diffusion
    cond = model._prepare_global_conditioning(batch)
    chunk = batch["action"]
    noise = torch.randn_like(chunk)
    steps = torch.randint(0, model.noise_scheduler.config.num_train_timesteps, (len(chunk),))
    target = chunk if cfg.prediction_type == "sample" else noise

    def error(t: torch.Tensor, c: torch.Tensor) -> torch.Tensor:
        with torch.no_grad():
            pred = model.unet(model.noise_scheduler.add_noise(chunk, noise, t), t, c)
        return (pred - target) ** 2

    err = error(steps, cond).mean(dim=(0, 1)).numpy()
    left = [i for i, k in enumerate(JOINT_KEYS) if k.startswith("left")]
    right = [i for i, k in enumerate(JOINT_KEYS) if k.startswith("right")]
    sides = f"left side {err[left].mean():.3f}, right side {err[right].mean():.3f}"
    print(f"mean {err.mean():.3f}; {sides}")
    for i in np.argsort(err)[::-1][:8]:
        print(f"  {JOINT_KEYS[i]}: {err[i]:.3f}")
    shuffled = cond[torch.randperm(len(cond))]
    for t in (0, 20, 50, 99):
        at = torch.full((len(chunk),), t)
        real, shuf = error(at, cond).mean().item(), error(at, shuffled).mean().item()
        print(f"timestep {t}: {real:.3f}, conditioning shuffled {shuf:.3f}")
    with torch.no_grad():
        sampled = model.generate_actions({k: v for k, v in batch.items() if k != "action"})
    start = cfg.n_obs_steps - 1
    shown = chunk[:, start : start + cfg.n_action_steps]
    print(
        f"sampled chunks: squared error {((sampled - shown) ** 2).mean().item():.4f} "
        f"(normalised; the demonstrated chunks' variance {shown.var(0).mean().item():.4f})"
    )


if __name__ == "__main__":
    main()
