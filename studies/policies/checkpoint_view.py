"""A trained low-dimensional checkpoint with its training view, for the study scripts.

Loads the diffusion policy and its saved preprocessor, and builds the training view of a
video-free dataset exactly as the checkpoint was trained on it (``dexteleop_training.json``:
tactile, object state, relative actions; the policy's observation and action windows).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any


def load_checkpoint_view(policy_path: Path, dataset: Path, fps: float = 30.0) -> Any:
    """``(policy, preprocessor, frames, view)`` for ``policy_path`` on ``dataset``."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset
    from lerobot.policies import make_pre_post_processors
    from lerobot.policies.diffusion.modeling_diffusion import DiffusionPolicy

    from dexteleop.policies.in_memory_frames import InMemoryFrames
    from dexteleop.policies.tactile_view import TactileTrainingView

    policy = DiffusionPolicy.from_pretrained(policy_path)
    policy.eval()
    pre, _ = make_pre_post_processors(policy.config, pretrained_path=str(policy_path))
    info = json.loads((policy_path / "dexteleop_training.json").read_text())
    cfg = policy.config
    history = [i / fps for i in cfg.observation_delta_indices]
    sources = ["observation.state", *(info["environment_state"] or {}).get("sources", [])]
    windows = {key: history for key in sources}
    windows["action"] = [i / fps for i in cfg.action_delta_indices]
    ds = LeRobotDataset("local/study", root=dataset, delta_timestamps=windows)
    frames = InMemoryFrames(ds)
    view = TactileTrainingView(
        frames,
        info["tactile"],
        False,
        info.get("object_state", False),
        info.get("relative_actions", False),
    )
    return policy, pre, frames, view
