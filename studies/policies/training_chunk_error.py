"""Joint error of action chunks a trained diffusion policy samples from training observations.

For every 8th frame of the first demonstrations, the checkpoint (with its saved
preprocessor) samples a chunk from the recorded observation history (teacher forcing: no
closed loop) and the executed part is compared with the demonstrated actions, in joint
units through the checkpoint's action statistics. Separates how well a policy fits its
data from how it fares in closed loop.

    python studies/policies/training_chunk_error.py \\
        --policy outputs/train/lowdim_tactile_true/checkpoints/last/pretrained_model \\
        --dataset outputs/datasets/lowdim_<hash> --episodes 3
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
    p.add_argument("--episodes", type=int, default=3)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    from safetensors.torch import load_file

    from dexteleop.models.bimanual_constants import RIGHT_ARM

    policy, pre, frames, view = load_checkpoint_view(a.policy, a.dataset)
    cfg = policy.config
    # The unnormaliser's min-max span turns normalised errors into joint units [rad].
    (stats_file,) = a.policy.glob("policy_preprocessor_step_*_normalizer_processor.safetensors")
    stats = load_file(str(stats_file))
    half_span = ((stats["action.max"] - stats["action.min"]) / 2).numpy()
    episode = frames.columns["episode_index"].numpy()
    start = cfg.n_obs_steps - 1
    for ep in range(a.episodes):
        rows = np.flatnonzero(episode == ep)[::8]
        batch = pre(torch.utils.data.default_collate([view[int(i)] for i in rows]))
        torch.manual_seed(a.seed)
        with torch.no_grad():
            sampled = policy.diffusion.generate_actions(
                {k: v for k, v in batch.items() if k != "action"}
            )
        shown = batch["action"][:, start : start + cfg.n_action_steps]
        err = (sampled - shown).abs().numpy() * half_span  # (chunks, steps, 56) [rad]
        per_chunk = err[..., RIGHT_ARM].mean(axis=(1, 2))
        print(
            f"episode {ep}: right arm {1e3 * err[..., RIGHT_ARM].mean():.1f} mrad, all right "
            f"joints {1e3 * err[..., 28:].mean():.1f} mrad, largest {1e3 * err.max():.0f} mrad; "
            f"first chunks (mrad) {[round(1e3 * float(x), 1) for x in per_chunk[:6]]}"
        )


if __name__ == "__main__":
    main()
