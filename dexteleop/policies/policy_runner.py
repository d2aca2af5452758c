"""Run a trained LeRobot policy on observations of the dexteleop environment.

Loads a checkpoint's ``pretrained_model`` folder the way ``lerobot-eval`` does (the
policy class from its config, ``from_pretrained``, the saved pre- and post-processors)
and turns one gym observation into one 56-joint action, through LeRobot's
``preprocess_observation``: the same path ``lerobot-eval`` takes.
"""

from __future__ import annotations

import json
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray

from dexteleop.errors import ConfigError


class PolicyRunner:
    """A trained policy with its processors, one action per call.

    Build it with :meth:`load` from a checkpoint folder, or from a loaded policy config.
    """

    def __init__(self, config: Any) -> None:
        """``config``: a policy config whose ``pretrained_path`` names the checkpoint."""
        from lerobot.policies import make_pre_post_processors
        from lerobot.policies.factory import get_policy_class

        if getattr(config, "pretrained_path", None) is None:
            raise ConfigError("the policy config has no pretrained_path; pass --policy.path=...")
        path = str(config.pretrained_path)
        self.path = Path(path)
        self.config = config
        self.policy = get_policy_class(config.type).from_pretrained(path, config=config)
        self.policy.eval()
        self.preprocessor, self.postprocessor = make_pre_post_processors(
            config,
            pretrained_path=path,
            preprocessor_overrides={"device_processor": {"device": str(config.device)}},
        )

    @classmethod
    def load(
        cls, path: str | Path, device: str | None = None, overrides: dict[str, Any] | None = None
    ) -> PolicyRunner:
        """Load ``path`` (a ``pretrained_model`` folder or Hub id), changing config fields
        for inference (``device``, ``overrides`` such as ``num_inference_steps``)."""
        import lerobot.policies  # noqa: F401  (registers the policy types)
        from lerobot.configs.policies import PreTrainedConfig

        try:
            cfg = PreTrainedConfig.from_pretrained(str(path))
        except (FileNotFoundError, OSError) as exc:
            raise ConfigError(
                f"no policy checkpoint at {str(path)!r} ({exc}); expected a folder such as "
                "outputs/train/RUN/checkpoints/last/pretrained_model"
            ) from None
        for name, value in (overrides or {}).items():
            if not hasattr(cfg, name):
                raise ConfigError(f"policy config has no field {name!r} (type {cfg.type})")
            setattr(cfg, name, value)
        if device is not None:
            cfg.device = device
        cfg.pretrained_path = Path(path)
        return cls(cfg)

    @cached_property
    def training_info(self) -> dict[str, Any]:
        """The checkpoint's ``dexteleop_training.json`` (how its inputs were built); empty
        for a checkpoint ``dexteleop-train`` did not write."""
        path = self.path / "dexteleop_training.json"
        return json.loads(path.read_text()) if path.is_file() else {}

    @property
    def uses_tactile(self) -> bool:
        """Whether the policy conditions on the tactile environment state."""
        if self.config.env_state_feature is None:
            return False
        return bool(self.training_info.get("tactile", True))

    @property
    def uses_object_state(self) -> bool:
        """Whether the policy conditions on the simulated objects' poses."""
        return bool(self.training_info.get("object_state", False))

    def reset(self) -> None:
        """Start an episode (clears the policy's observation and action queues)."""
        self.policy.reset()

    def act(self, observation: dict[str, Any], task: str = "") -> NDArray[np.float64]:
        """The action (56,) [rad] for one (unbatched) gym observation of the environment."""
        from lerobot.envs.utils import preprocess_observation

        batch = preprocess_observation(_batched(observation))
        batch["task"] = [task]
        batch = self.preprocessor(batch)
        with torch.inference_mode():
            action = self.policy.select_action(batch)
        action = self.postprocessor(action)
        return action[0].to("cpu").numpy().astype(np.float64)


def _batched(observation: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in observation.items():
        if isinstance(value, dict):
            out[key] = _batched(value)
        else:
            out[key] = np.asarray(value)[None]
    return out
