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

from dexteleop.configs.residual import ResidualConfig
from dexteleop.envs.config_dexteleop_env import DexTeleopEnvConfig
from dexteleop.errors import ConfigError


def _no_residual() -> ResidualConfig:
    return ResidualConfig(method="none")


@dataclass
class RolloutDatasetConfig:
    """Where the rollouts are recorded (a dexteleop dataset, ``docs/dataset.md``).

    Attributes:
        record: write the rollouts as a dataset.
        repo_id: dataset id ``user/name``.
        root: dataset folder (must not exist); default ``outputs/rollouts/<name>``.
        vcodec: video codec.
    """

    record: bool = True
    repo_id: str = "local/dexteleop_rollouts"
    root: Path | None = None
    vcodec: str = "h264"

    def resolved_root(self) -> Path:
        if self.root is not None:
            return Path(self.root)
        return Path("outputs/rollouts") / self.repo_id.split("/", 1)[-1]


@dataclass
class DexTeleopRolloutConfig:
    """``dexteleop-rollout`` options.

    Attributes:
        env: the simulated task (``--env.task``, ``--env.cameras``, ``--env.episode_length``,
            ``--env.trial_seed``); cameras must match the policy's training data.
        policy: the trained policy, ``--policy.path=<pretrained_model folder>``; further
            ``--policy.*`` flags override its config (``--policy.device=cpu``).
        n_trials: randomised trials to run (trial ``first_trial`` .. ``first_trial +
            n_trials - 1``: per-trial physics and start, as the evaluation draws them).
        first_trial: index of the first trial.
        residual: tactile residual applied on top of the policy's actions (safety layer):
            ``--residual.method=dexteleop`` (or ``force_tracking``, ``pd``); ``none``
            (default) sends the policy's actions as they are.
        dataset: recording of the rollouts.
        label: row name in the results table (default: from the policy and residual).
        output_json: also write the summary here.
    """

    env: DexTeleopEnvConfig = field(default_factory=DexTeleopEnvConfig)
    policy: PreTrainedConfig | None = None
    n_trials: int = 10
    first_trial: int = 0
    residual: ResidualConfig = field(default_factory=_no_residual)
    dataset: RolloutDatasetConfig = field(default_factory=RolloutDatasetConfig)
    label: str = ""
    output_json: Path | None = None

    def __post_init__(self) -> None:
        # As lerobot-eval: --policy.path loads the checkpoint's config, --policy.* override it.
        policy_path = parser.get_path_arg("policy")
        if policy_path:
            overrides = parser.get_cli_overrides("policy") or []
            self.policy = PreTrainedConfig.from_pretrained(policy_path, cli_overrides=overrides)
            self.policy.pretrained_path = Path(policy_path)
        if self.n_trials < 1:
            raise ConfigError(f"n_trials={self.n_trials}; expected >= 1")
        if self.first_trial < 0:
            raise ConfigError(f"first_trial={self.first_trial}; expected >= 0")
        if self.residual.control_rate_hz != self.env.fps:
            raise ConfigError(
                f"residual.control_rate_hz={self.residual.control_rate_hz} but env.fps="
                f"{self.env.fps}; they must be equal (the residual's slew limit is per tick)"
            )
        if "/" not in self.dataset.repo_id:
            raise ConfigError(f"dataset.repo_id={self.dataset.repo_id!r}; expected 'user/name'")

    @classmethod
    def __get_path_fields__(cls) -> list[str]:
        """Lets LeRobot's parser load ``--policy.path=...``."""
        return ["policy"]
