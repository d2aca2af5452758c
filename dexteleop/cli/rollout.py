"""``dexteleop-rollout``: run a trained policy on the simulated robot over randomised trials.

Flags: :class:`~dexteleop.policies.rollout_config.DexTeleopRolloutConfig` (``--policy.path``,
``--env.*``, ``--n_trials``, ``--residual.*``, ``--dataset.*``); the rollout is
:func:`~dexteleop.policies.policy_rollout.rollout`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from dexteleop.cli.cli_main import LightFlags, configure_logging, run_cli
from dexteleop.policies.rollout_options import RolloutOptions

if TYPE_CHECKING:
    from dexteleop.policies.rollout_config import DexTeleopRolloutConfig

LIGHT_FLAGS = LightFlags(RolloutOptions, left_out=("env", "policy"))
"""Checked before LeRobot is imported: all but ``--env.*`` and ``--policy.*``."""


def _rollout(cfg: DexTeleopRolloutConfig) -> None:
    from dexteleop.policies.policy_rollout import ROLLOUT_JSON, rollout
    from dexteleop.policies.stage_table import format_stage_table

    report = rollout(cfg)
    print(format_stage_table([report.summary]))
    if report.dataset_root is not None:
        print(f"rollouts: {report.dataset_root.resolve()} (summary in {ROLLOUT_JSON})")


def main(argv: Sequence[str] | None = None) -> None:
    """Entry point of ``dexteleop-rollout``."""
    configure_logging()
    run_cli(
        "dexteleop-rollout",
        "dexteleop.policies.rollout_config:DexTeleopRolloutConfig",
        _rollout,
        argv,
        lerobot_parser=True,
        light=LIGHT_FLAGS,
    )


if __name__ == "__main__":
    main()
