"""``dexteleop-train``: LeRobot's ``lerobot-train`` with the tactile data reaching the policy.

Every ``lerobot-train`` flag works as is (``--dataset.*``, ``--policy.*``, ``--env.*``,
``--steps``, ``--batch_size``, ``--output_dir``, ``--resume``, ...), plus ``--tactile``,
``--tactile_images``, ``--preset`` and ``--merged_dir``
(:class:`~dexteleop.policies.tactile_training.DexTeleopTrainConfig`).

Multi-GPU: ``accelerate launch --multi_gpu --num_processes=N -m dexteleop.cli.train ...``
(LeRobot's training is accelerate-native).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from dexteleop.cli.cli_main import LightFlags, run_cli
from dexteleop.policies.train_options import TrainOptions

if TYPE_CHECKING:
    from dexteleop.policies.tactile_training import DexTeleopTrainConfig

LIGHT_FLAGS = LightFlags(TrainOptions, left_out=None)
"""Checked before LeRobot is imported: ``--tactile``, ``--tactile_images``, ``--preset``,
``--merged_dir``."""


def _train_args(args: list[str]) -> list[str]:
    from dexteleop.policies.tactile_training import train_args

    return train_args(args)


def _train(cfg: DexTeleopTrainConfig) -> Path:
    from dexteleop.policies.tactile_training import train

    return train(cfg)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``dexteleop-train``; 0 on success (the console script's exit status:
    errors exit with 2)."""
    out = run_cli(
        "dexteleop-train",
        "dexteleop.policies.tactile_training:DexTeleopTrainConfig",
        _train,
        list(sys.argv[1:] if argv is None else argv),
        lerobot_parser=True,
        light=LIGHT_FLAGS,
        prepare=_train_args,
    )
    print(f"dexteleop-train: checkpoints in {out / 'checkpoints'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
