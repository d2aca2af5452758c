"""Policies: diffusion-policy training with tactile input, closed-loop rollouts in the sim."""

from dexteleop.policies.tactile_view import (
    ENV_STATE,
    TACTILE_NAMES,
    TactileMetadata,
    TactileTrainingView,
    tactile_stats,
    tactile_vector,
)

__all__ = [
    "ENV_STATE",
    "TACTILE_NAMES",
    "TactileMetadata",
    "TactileTrainingView",
    "tactile_stats",
    "tactile_vector",
]
