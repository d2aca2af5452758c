"""Run a trained LeRobot policy on observations of the dexteleop environment.

Loads a checkpoint's ``pretrained_model`` folder the way ``lerobot-eval`` does (the
policy class from its config, ``from_pretrained``, the saved pre- and post-processors)
and turns one gym observation into one 56-joint action, through LeRobot's
``preprocess_observation``: the same path ``lerobot-eval`` takes. A checkpoint trained on
relative arm actions (``--relative_actions=true``) gets the arm joints measured at each
chunk's first observation added back to every action of that chunk.
"""

from __future__ import annotations

import json
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray

from dexteleop.envs.dexteleop_env import STATE_KEY
from dexteleop.errors import ConfigError
from dexteleop.models.bimanual_constants import NUM_JOINTS
from dexteleop.policies.relative_actions import RELATIVE_ACTIONS, RELATIVE_JOINTS, relative_mask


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
        self._reference: NDArray[np.float64] | None = None  # joints the chunk is relative to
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

    @property
    def uses_relative_actions(self) -> bool:
        """Whether some of the policy's actions are relative to the measured joints."""
        return bool(self.training_info.get(RELATIVE_ACTIONS, False))

    @cached_property
    def relative_mask(self) -> NDArray[np.float64]:
        """(56,) 1.0 for the joints whose actions are relative, else 0."""
        if not self.uses_relative_actions:
            return np.zeros(NUM_JOINTS)
        return relative_mask(self.training_info.get(RELATIVE_JOINTS))

    def reset(self) -> None:
        """Start an episode (clears the policy's observation and action queues)."""
        self.policy.reset()
        self._reference = None

    def act(self, observation: dict[str, Any], task: str = "") -> NDArray[np.float64]:
        """The action (56,) [rad] for one (unbatched) gym observation of the environment."""
        from lerobot.envs.utils import preprocess_observation

        relative = self.uses_relative_actions
        if relative and self._starts_chunk():
            self._reference = np.asarray(observation[STATE_KEY], dtype=np.float64).reshape(-1)
        batch = preprocess_observation(_batched(observation))
        batch["task"] = [task]
        batch = self.preprocessor(batch)
        with torch.inference_mode():
            action = self.policy.select_action(batch)
        action = self.postprocessor(action)
        out = action[0].to("cpu").numpy().astype(np.float64)
        if relative:
            assert self._reference is not None  # set by the chunk's first call
            out = out + self.relative_mask * self._reference
        return out

    def _starts_chunk(self) -> bool:
        """Whether the next ``select_action`` samples a new chunk (its action queue is
        empty): the chunk is relative to the joints observed now."""
        queues = getattr(self.policy, "_queues", None)
        if not isinstance(queues, dict) or "action" not in queues:
            raise ConfigError(
                f"a relative-action checkpoint needs a policy with an action queue "
                f"(diffusion); got {type(self.policy).__name__}"
            )
        return len(queues["action"]) == 0


def _batched(observation: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in observation.items():
        if isinstance(value, dict):
            out[key] = _batched(value)
        else:
            out[key] = np.asarray(value)[None]
    return out
