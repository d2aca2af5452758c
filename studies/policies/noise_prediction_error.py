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
import json
from pathlib import Path

import numpy as np
import torch


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--policy", type=Path, required=True)
    p.add_argument("--dataset", type=Path, required=True, help="a dataset without cameras")
    p.add_argument("--samples", type=int, default=256)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    from lerobot.datasets.lerobot_dataset import LeRobotDataset
    from lerobot.policies import make_pre_post_processors
    from lerobot.policies.diffusion.modeling_diffusion import DiffusionPolicy

    from dexteleop.models.bimanual_constants import JOINT_KEYS
    from dexteleop.policies.in_memory_frames import InMemoryFrames
    from dexteleop.policies.tactile_view import TactileTrainingView

    policy = DiffusionPolicy.from_pretrained(a.policy)
    policy.eval()
    pre, _ = make_pre_post_processors(policy.config, pretrained_path=str(a.policy))
    info = json.loads((a.policy / "dexteleop_training.json").read_text())
    cfg = policy.config
    fps = 30.0
    history = [i / fps for i in cfg.observation_delta_indices]
    sources = ["observation.state", *(info["environment_state"] or {}).get("sources", [])]
    windows = {key: history for key in sources}
    windows["action"] = [i / fps for i in cfg.action_delta_indices]
    ds = LeRobotDataset("local/noise_error", root=a.dataset, delta_timestamps=windows)
    view = TactileTrainingView(
        InMemoryFrames(ds),
        info["tactile"],
        False,
        info.get("object_state", False),
        info.get("relative_actions", False),
    )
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
