"""The training view of a dexteleop dataset that hands the tactile data to the policy.

LeRobot's diffusion policy conditions on ``observation.state``,
``observation.environment_state`` and the cameras only; every other ``observation.*`` key
is ignored. :class:`TactileTrainingView` wraps a ``LeRobotDataset`` (in memory, nothing is
written) and exposes, besides the joints and cameras, up to two derived keys:

- ``observation.environment_state`` (``tactile`` and/or ``object_state``): forces and
  contact activations, then the objects' poses (simulation-only privileged state)
  (:mod:`dexteleop.datasets.tactile_features`);
- ``observation.images.tactile`` (``tactile_images``): the ten fingertip deformation maps
  as one mosaic image (:mod:`dexteleop.policies.tactile_images`).

With ``relative_actions`` the arm actions of the chunk are relative to the current
measured joints (:mod:`dexteleop.policies.relative_actions`), and so are their statistics.

The raw ``observation.tactile.*`` and ``observation.sim.*`` keys are removed from the
view, so the policy's ``input_features`` are exactly what it conditions on. With all off
the view drops the tactile data altogether: the same policy, without tactile input.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import torch

from dexteleop.datasets.dataset_schema import (
    DEFORM_IMAGE_KEYS,
    DEFORM_PREFIX,
    IMAGE_PREFIX,
    OBJECT_POSE,
)
from dexteleop.datasets.tactile_features import (
    ENV_STATE,
    TACTILE_NAMES,
    TACTILE_PREFIX,
    TACTILE_SOURCES,
    environment_sources,
    environment_state_stats,
)
from dexteleop.errors import ConfigError
from dexteleop.policies.relative_actions import ARM_JOINTS, relative_action_stats, relative_mask
from dexteleop.policies.tactile_images import (
    MOSAIC_SIZE,
    TACTILE_IMAGE,
    tactile_image_stats,
    tactile_mosaic,
)

SIM_PREFIX = "observation.sim."
STATE = "observation.state"
ACTION = "action"
_HIDDEN_PREFIXES = (TACTILE_PREFIX, SIM_PREFIX)


class TactileMetadata:
    """A ``LeRobotDatasetMetadata`` seen through the training view: the same object except
    for ``features`` and ``stats`` (tactile keys replaced by ``observation.environment_state``
    and ``observation.images.tactile``, or removed). Everything else is read from the
    wrapped metadata.

    Attributes:
        tactile_image_size: (height, width) [px] of ``observation.images.tactile``: the
            first camera's, else :data:`~dexteleop.policies.tactile_images.MOSAIC_SIZE`;
            None without ``tactile_images``.
    """

    def __init__(
        self,
        meta: Any,
        tactile: bool,
        tactile_images: bool = False,
        object_state: bool = False,
        action_stats: dict[str, Any] | None = None,
    ) -> None:
        features = {k: v for k, v in meta.features.items() if not k.startswith(_HIDDEN_PREFIXES)}
        stats = {k: v for k, v in (meta.stats or {}).items() if not k.startswith(_HIDDEN_PREFIXES)}
        if action_stats is not None:
            stats[ACTION] = action_stats
        if tactile:
            missing = [k for k in TACTILE_SOURCES if k not in meta.features]
            if missing:
                raise ConfigError(
                    f"dataset {meta.repo_id!r} has no {missing}; expected a dexteleop dataset "
                    "(docs/dataset.md) or --tactile=false"
                )
        if object_state and OBJECT_POSE not in meta.features:
            raise ConfigError(
                f"--object_state=true needs {OBJECT_POSE}, which dataset {meta.repo_id!r} "
                "lacks; record simulated demonstrations with --robot.object_state=true "
                "(dexteleop-collect does) or train with --object_state=false"
            )
        self.sources = environment_sources(tactile, object_state)
        self.environment_names: tuple[str, ...] = (TACTILE_NAMES if tactile else ()) + (
            tuple(meta.features[OBJECT_POSE]["names"]) if object_state else ()
        )
        if self.sources:
            features[ENV_STATE] = {
                "dtype": "float32",
                "shape": (len(self.environment_names),),
                "names": list(self.environment_names),
            }
            stats[ENV_STATE] = environment_state_stats(meta.stats or {}, self.sources)
        self.tactile_image_size: tuple[int, int] | None = None
        if tactile_images:
            self.tactile_image_size = _mosaic_size(meta)
            h, w = self.tactile_image_size
            features[TACTILE_IMAGE] = {
                "dtype": "video",
                "shape": (h, w, 3),
                "names": ["height", "width", "channels"],
            }
            stats[TACTILE_IMAGE] = tactile_image_stats(meta.stats or {})
        self._meta = meta
        self.features = features
        self.stats = stats
        self.tactile = tactile
        self.tactile_images = tactile_images
        self.object_state = object_state

    @property
    def camera_keys(self) -> list[str]:
        """The view's image keys: LeRobot's training loop scales these from uint8 to [0, 1]."""
        return [k for k, ft in self.features.items() if ft["dtype"] in ("video", "image")]

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__") or name == "_meta":
            raise AttributeError(name)
        return getattr(self._meta, name)

    def __deepcopy__(self, memo: dict[int, Any]) -> TactileMetadata:
        new = copy.copy(self)
        new.features = copy.deepcopy(self.features, memo)
        new.stats = copy.deepcopy(self.stats, memo)
        return new


def _mosaic_size(meta: Any) -> tuple[int, int]:
    """Size of the mosaic: the first camera's (diffusion needs one image shape), else the
    full-resolution grid. Raises when the dataset has no deformation maps."""
    missing = [k for k in DEFORM_IMAGE_KEYS if k not in meta.features]
    if missing:
        tactile = sorted(k for k in meta.features if k.startswith(TACTILE_PREFIX))
        raise ConfigError(
            f"--tactile_images=true needs the fingertip deformation maps {DEFORM_PREFIX}<tip>, "
            f"but dataset {meta.repo_id!r} lacks {len(missing)} of the {len(DEFORM_IMAGE_KEYS)} "
            f"(its tactile keys: {tactile}); record with --robot.tactile.images=true or "
            "train with --tactile_images=false"
        )
    if TACTILE_IMAGE in meta.features:
        raise ConfigError(
            f"dataset {meta.repo_id!r} has a camera named 'tactile' ({TACTILE_IMAGE}), the key "
            "of the tactile mosaic; rename the camera or train with --tactile_images=false"
        )
    for key, ft in meta.features.items():
        if key.startswith(IMAGE_PREFIX) and ft["dtype"] in ("video", "image"):
            shape, names = tuple(ft["shape"]), ft.get("names") or []
            # (H, W, C) as recorded, or (C, H, W) when names do not end in channels.
            if len(names) == 3 and names[0] in ("channel", "channels"):
                return int(shape[1]), int(shape[2])
            return int(shape[0]), int(shape[1])
    return MOSAIC_SIZE


class TactileTrainingView(torch.utils.data.Dataset):
    """A ``LeRobotDataset`` (or any dataset with the same API) with the tactile training keys.

    Args:
        dataset: the wrapped dataset; its items must hold the tactile source keys (with the
            policy's observation history, e.g. ``(n_obs_steps, 30)``) when ``tactile``.
        tactile: put the forces and activations in ``observation.environment_state``.
        object_state: put the objects' poses (``observation.sim.object_pose``) in it.
        tactile_images: expose the deformation maps as ``observation.images.tactile``
            (items: ``(n_obs_steps, 3, H, W)``, of the decoded maps' dtype: float in
            [0, 1], or uint8 as LeRobot's training decodes them).
        relative_actions: each item's arm actions minus its current ``observation.state``
            (the last observation step; the hands' stay absolute); the action statistics
            are those of these chunks over the whole dataset.
    """

    def __init__(
        self,
        dataset: Any,
        tactile: bool = True,
        tactile_images: bool = False,
        object_state: bool = False,
        relative_actions: bool = False,
    ) -> None:
        self.dataset = dataset
        self.tactile = tactile
        self.tactile_images = tactile_images
        self.object_state = object_state
        self.relative_actions = relative_actions
        self.relative_joints: tuple[str, ...] = ARM_JOINTS if relative_actions else ()
        self._mask = torch.as_tensor(relative_mask(self.relative_joints), dtype=torch.float32)
        stats = _relative_action_stats(dataset, self._mask.numpy()) if relative_actions else None
        self.meta = TactileMetadata(dataset.meta, tactile, tactile_images, object_state, stats)

    def __len__(self) -> int:
        return len(self.dataset)

    def __getitem__(self, index: int) -> dict[str, Any]:
        item = self.dataset[index]
        out = {k: v for k, v in item.items() if not k.startswith(_HIDDEN_PREFIXES)}
        sources = self.meta.sources
        if sources:
            out[ENV_STATE] = torch.cat([item[k] for k in sources], dim=-1)
            # The sources are recorded in the same frames: they share one padding mask.
            pad = item.get(f"{sources[0]}_is_pad")
            if pad is not None:
                out[f"{ENV_STATE}_is_pad"] = pad
        if self.tactile_images:
            maps = [item[k] for k in DEFORM_IMAGE_KEYS]
            out[TACTILE_IMAGE] = tactile_mosaic(maps, self.meta.tactile_image_size)
            # The ten maps are recorded together: they share one padding mask.
            pad = item.get(f"{DEFORM_IMAGE_KEYS[0]}_is_pad")
            if pad is not None:
                out[f"{TACTILE_IMAGE}_is_pad"] = pad
        if self.relative_actions:
            state = item[STATE]
            current = state[-1] if state.ndim == 2 else state
            out[ACTION] = item[ACTION] - self._mask.to(current.dtype) * current
        return out

    def __getattr__(self, name: str) -> Any:
        # Sampler and logging read episodes, num_frames, absolute_to_relative_idx, ... as is.
        if name.startswith("__") or name in (
            "dataset",
            "meta",
            "tactile",
            "tactile_images",
            "object_state",
            "relative_actions",
            "relative_joints",
            "_mask",
        ):
            raise AttributeError(name)
        return getattr(self.dataset, name)

    def __repr__(self) -> str:
        return (
            f"TactileTrainingView(tactile={self.tactile}, tactile_images={self.tactile_images}, "
            f"object_state={self.object_state}, relative_actions={self.relative_actions}, "
            f"dataset={self.dataset!r})"
        )


def _relative_action_stats(dataset: Any, mask: np.ndarray) -> dict[str, Any]:
    """Statistics of the (partly) relative action chunks over every frame of ``dataset``."""
    deltas = getattr(dataset, "delta_indices", None) or getattr(
        getattr(dataset, "reader", None), "delta_indices", None
    )
    offsets = (deltas or {}).get(ACTION)
    if not offsets:
        raise ConfigError(
            "relative actions need the action chunk's frame offsets (LeRobot's "
            f"delta_timestamps for {ACTION!r}); the dataset has {sorted(deltas or {})}"
        )
    columns = getattr(dataset, "columns", None)  # InMemoryFrames holds every column
    if columns is None:
        columns = dataset.hf_dataset.with_format("numpy").select_columns(
            [ACTION, STATE, "episode_index"]
        )[:]
    # Only these: the recorded action's other statistics (quantiles) are of absolute targets.
    return relative_action_stats(
        np.asarray(columns[ACTION]),
        np.asarray(columns[STATE]),
        np.asarray(columns["episode_index"]),
        offsets,
        mask,
    )
