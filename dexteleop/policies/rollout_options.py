"""The options of ``dexteleop-rollout`` but the env and the policy, and their checks,
without LeRobot: the command checks them before it imports LeRobot and torch.
:class:`~dexteleop.policies.rollout_config.DexTeleopRolloutConfig` adds the env and the
policy."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from dexteleop.configs.residual import ResidualConfig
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
class RolloutOptions:
    """``dexteleop-rollout`` options.

    Attributes:
        n_trials: randomised trials to run (trial ``first_trial`` .. ``first_trial +
            n_trials - 1``: per-trial physics and start, as the evaluation draws them).
        first_trial: index of the first trial.
        residual: tactile residual applied on top of the policy's actions (safety layer):
            ``--residual.method=dexteleop`` (or ``force_tracking``, ``pd``); ``none``
            (default) sends the policy's actions as they are.
        dataset: recording of the rollouts.
        label: row name in the results table (default: from the policy and residual).
        output_json: also write the summary here.
        threads: CPU threads of the policy's inference (torch). The default 1: a chunk
            is one small batch, and extra threads that share busy cores spin at every
            layer (docs/policies.md, "Rollout cost").
    """

    n_trials: int = 10
    first_trial: int = 0
    residual: ResidualConfig = field(default_factory=_no_residual)
    dataset: RolloutDatasetConfig = field(default_factory=RolloutDatasetConfig)
    label: str = ""
    output_json: Path | None = None
    threads: int = 1

    def __post_init__(self) -> None:
        if self.threads < 1:
            raise ConfigError(f"threads={self.threads}; expected >= 1")
        if self.n_trials < 1:
            raise ConfigError(f"n_trials={self.n_trials}; expected >= 1")
        if self.first_trial < 0:
            raise ConfigError(f"first_trial={self.first_trial}; expected >= 0")
        if "/" not in self.dataset.repo_id:
            raise ConfigError(f"dataset.repo_id={self.dataset.repo_id!r}; expected 'user/name'")
