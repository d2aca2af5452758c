"""Policies: diffusion-policy training with tactile input, closed-loop rollouts in the sim.

Names are imported on first use: ``dexteleop-train`` and ``dexteleop-rollout`` check their
flags (:mod:`.train_options`, :mod:`.rollout_options`) before they load LeRobot and torch.
"""

from __future__ import annotations

from dexteleop.lazy_exports import lazy_attributes

_EXPORTS = {
    "TactileMetadata": "dexteleop.policies.tactile_view",
    "TactileTrainingView": "dexteleop.policies.tactile_view",
}

__all__ = sorted(_EXPORTS)

__getattr__ = lazy_attributes(__name__, _EXPORTS)
