"""Policies: diffusion-policy training with tactile input, closed-loop rollouts in the sim.

Names are imported on first use: ``dexteleop-train`` and ``dexteleop-rollout`` check their
flags (:mod:`.train_options`, :mod:`.rollout_options`) before they load LeRobot and torch.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "TactileMetadata": "dexteleop.policies.tactile_view",
    "TactileTrainingView": "dexteleop.policies.tactile_view",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
