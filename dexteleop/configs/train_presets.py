"""Named presets of ``dexteleop-train``: LeRobot training flags for a known scale.

A preset is a list of ``lerobot-train`` flags. ``dexteleop-train --preset=NAME`` applies
them first; any flag given on the command line replaces the preset's value for that key.

- ``gpu``: the full-scale run (LeRobot's diffusion defaults for the network, images
  resized to 240x320, batch 64, 100k steps), for one GPU or several through
  ``accelerate launch``.
- ``cpu_small``: the reduced-scale recipe of ``docs/policies.md`` (a small U-Net, 32x32
  images, 60 steps: minutes on a free CPU core).
- ``cpu_tiny``: the test scale (a few steps, seconds on one CPU core).
- ``cpu_lowdim``: the low-dimensional route on a CPU (with ``--cameras=false
  --object_state=true``): a (64, 128, 256) U-Net (about 4 M parameters) that predicts the
  action chunk, batch 64, 5000 steps, DDIM sampling in 10
  steps; about 0.19 s a step on two cores (15 minutes), 0.35 s on one.

Every preset uses MIN_MAX normalisation for the tactile environment state (LeRobot's
diffusion defaults leave ``ENV`` features unnormalised, and forces are in newtons).
"""

from __future__ import annotations

from dexteleop.errors import ConfigError

NORMALIZATION = (
    '--policy.normalization_mapping={"VISUAL": "MEAN_STD", "STATE": "MIN_MAX", '
    '"ENV": "MIN_MAX", "ACTION": "MIN_MAX"}'
)
"""Applied by every preset (and by ``dexteleop-train`` without a preset)."""

TRAIN_PRESETS: dict[str, tuple[str, ...]] = {
    "gpu": (
        "--policy.resize_shape=[240,320]",
        "--batch_size=64",
        "--steps=100000",
        "--save_freq=20000",
        "--log_freq=200",
        "--num_workers=8",
    ),
    "cpu_small": (
        "--policy.device=cpu",
        "--policy.pretrained_backbone_weights=null",
        "--policy.use_group_norm=true",
        "--policy.horizon=16",
        "--policy.n_action_steps=8",
        "--policy.drop_n_last_frames=7",
        "--policy.down_dims=[32,64,128]",
        "--policy.diffusion_step_embed_dim=32",
        "--policy.spatial_softmax_num_keypoints=16",
        "--policy.resize_shape=[32,32]",
        "--policy.num_inference_steps=10",
        # A short schedule: a larger learning rate and a short warm-up (LeRobot's diffusion
        # defaults, 1e-4 after 500 warm-up steps, would barely move the weights here).
        "--policy.optimizer_lr=5e-4",
        "--policy.scheduler_warmup_steps=10",
        "--batch_size=8",
        "--steps=60",
        "--save_freq=60",
        "--log_freq=5",
        "--num_workers=0",
    ),
    "cpu_lowdim": (
        "--policy.device=cpu",
        "--policy.n_obs_steps=2",
        "--policy.horizon=16",
        "--policy.n_action_steps=8",
        "--policy.drop_n_last_frames=7",
        "--policy.down_dims=[64,128,256]",
        "--policy.diffusion_step_embed_dim=64",
        "--policy.num_train_timesteps=100",
        "--policy.noise_scheduler_type=DDIM",
        "--policy.num_inference_steps=10",
        # The U-Net predicts the action chunk, not the noise: at this width (64 channels
        # for 56 action dimensions) noise prediction did not learn. Measured on the
        # 200-demonstration set (studies/policies/README.md): after 400 steps, sampled
        # chunks off by 1.31 (normalised squared error; the chunks' own variance is 0.21)
        # with noise prediction, 0.004 with sample prediction.
        "--policy.prediction_type=sample",
        "--policy.optimizer_lr=3e-4",
        "--policy.scheduler_warmup_steps=200",
        "--batch_size=64",
        "--steps=5000",
        "--save_freq=5000",
        "--log_freq=250",
        "--num_workers=0",
    ),
    "cpu_tiny": (
        "--policy.device=cpu",
        "--policy.pretrained_backbone_weights=null",
        "--policy.use_group_norm=true",
        "--policy.horizon=8",
        "--policy.n_action_steps=4",
        "--policy.drop_n_last_frames=3",
        "--policy.down_dims=[16,32]",
        "--policy.diffusion_step_embed_dim=16",
        "--policy.spatial_softmax_num_keypoints=4",
        "--policy.resize_shape=[32,32]",
        "--policy.num_train_timesteps=10",
        "--policy.num_inference_steps=4",
        "--batch_size=4",
        "--steps=4",
        "--save_freq=4",
        "--log_freq=1",
        "--num_workers=0",
    ),
}


def train_preset(name: str) -> tuple[str, ...]:
    """The flags of preset ``name``; raises :class:`ConfigError` listing the valid names."""
    try:
        return TRAIN_PRESETS[name]
    except KeyError:
        raise ConfigError(
            f"unknown training preset {name!r}; expected one of {sorted(TRAIN_PRESETS)}"
        ) from None
