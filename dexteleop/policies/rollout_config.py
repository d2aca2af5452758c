"""Configuration of ``dexteleop-rollout`` (draccus, LeRobot's flag style).

Example::

    dexteleop-rollout --policy.path=outputs/train/balls/checkpoints/last/pretrained_model \
        --env.task=ball_assembly --env.cameras='{head: {width: 64, height: 48}}' \
        --n_trials=10 --residual.method=dexteleop --dataset.root=outputs/rollouts/balls
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from lerobot import policies  # noqa: F401  (registers the policy types: --policy.path=...)
from lerobot.configs import parser
from lerobot.configs.policies import PreTrainedConfig

from dexteleop.envs.config_dexteleop_env import DexTeleopEnvConfig
from dexteleop.errors import ConfigError
from dexteleop.policies.rollout_options import RolloutDatasetConfig, RolloutOptions

__all__ = ["DexTeleopRolloutConfig", "RolloutDatasetConfig"]


@dataclass
class DexTeleopRolloutConfig(RolloutOptions):
    # RolloutOptions plus the env and the policy; ``--help`` shows this docstring.
    __doc__ = (RolloutOptions.__doc__ or "") + (
        "    env: the simulated task (``--env.task``, ``--env.cameras``, "
        "``--env.episode_length``,\n"
        "            ``--env.trial_seed``); cameras must match the policy's training data.\n"
        "        policy: the trained policy, ``--policy.path=<pretrained_model folder>``; "
        "further\n"
        "            ``--policy.*`` flags override its config (``--policy.device=cpu``).\n    "
    )

    env: DexTeleopEnvConfig = field(default_factory=DexTeleopEnvConfig)
    policy: PreTrainedConfig | None = None

    def __post_init__(self) -> None:
        # As lerobot-eval: --policy.path loads the checkpoint's config, --policy.* override it.
        policy_path = parser.get_path_arg("policy")
        if policy_path:
            overrides = parser.get_cli_overrides("policy") or []
            self.policy = PreTrainedConfig.from_pretrained(policy_path, cli_overrides=overrides)
            self.policy.pretrained_path = Path(policy_path)
        super().__post_init__()
        if self.residual.control_rate_hz != self.env.fps:
            raise ConfigError(
                f"residual.control_rate_hz={self.residual.control_rate_hz} but env.fps="
                f"{self.env.fps}; they must be equal (the residual's slew limit is per tick)"
            )

    @classmethod
    def __get_path_fields__(cls) -> list[str]:
        """Lets LeRobot's parser load ``--policy.path=...``."""
        return ["policy"]
