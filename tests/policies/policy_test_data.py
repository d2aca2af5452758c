"""Shared constants and helpers of the policy tests (test modules do not import conftest)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

CAMERAS = "{head: {width: 32, height: 24, fps: 30}}"
"""Recorded camera set: one tiny head camera."""
ENV_CAMERAS = "{head: {width: 32, height: 24}}"
"""The same cameras for ``--env.cameras``."""
REPO_ID = "local/policy_test"


IMAGE_CAMERA = (24, 32)
"""(height, width) [px] of the head camera of ``write_tactile_dataset(images=True)``."""


def deform_map(value: float, centre: tuple[int, int] = (120, 120)) -> np.ndarray:
    """A 240x240x3 uint8 deformation map: a disc of grey ``value`` in [0, 1] at ``centre``."""
    yy, xx = np.mgrid[:240, :240]
    disc = (yy - centre[0]) ** 2 + (xx - centre[1]) ** 2 < 60**2
    grey = np.where(disc, round(255 * value), 0).astype(np.uint8)
    return np.repeat(grey[..., None], 3, axis=-1)


def write_tactile_dataset(root: Path, repo_id: str, images: bool = False) -> Path:
    """Two 8-frame episodes; only the left index tip presses (2..9 N), activation ramps.

    ``images``: also a 24x32 head camera and the ten deformation maps, the left index's
    brightening every frame, the others blank."""
    from dexteleop.datasets.dataset_schema import DatasetSchema
    from dexteleop.datasets.episode_writer import EpisodeWriter
    from dexteleop.datasets.teleop_step import TeleopStep
    from dexteleop.models.bimanual_constants import (
        CONTACT_KEYS,
        DEFORM_KEYS,
        FORCE_KEYS,
        JOINT_KEYS,
    )

    rng = np.random.default_rng(0)
    blank = deform_map(0.0)
    if images:
        schema = DatasetSchema({"head": IMAGE_CAMERA}, tactile_images=True)
        robot_type: str | None = "dexteleop_bimanual"
    else:
        schema, robot_type = DatasetSchema({}), None
    with EpisodeWriter(repo_id, root, schema, 30, robot_type) as w:
        for _ in range(2):
            for i in range(8):
                q = 0.1 * rng.normal(size=56)
                obs = dict(zip(JOINT_KEYS, q.tolist(), strict=True))
                force = np.zeros(30)
                force[3:6] = [0.0, 0.0, 2.0 + i]
                obs |= dict(zip(FORCE_KEYS, force.tolist(), strict=True))
                obs |= dict.fromkeys(CONTACT_KEYS, 0.5)
                if images:
                    obs["head"] = np.full((*IMAGE_CAMERA, 3), 10 * i, dtype=np.uint8)
                    obs |= dict.fromkeys(DEFORM_KEYS, blank)
                    obs[DEFORM_KEYS[1]] = deform_map(0.1 + 0.1 * i)  # left index
                activation = np.zeros(10)
                activation[1] = i / 7
                w.add_frame(obs, TeleopStep.passthrough(q, activation=activation), "press")
            w.save_episode()
    return root
