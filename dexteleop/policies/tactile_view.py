"""The training view of a dexteleop dataset that hands the tactile data to the policy.

LeRobot's diffusion policy conditions on ``observation.state``,
``observation.environment_state`` and the cameras only; every other ``observation.*`` key
is ignored. :class:`TactileTrainingView` wraps a ``LeRobotDataset`` (in memory, nothing is
written) and exposes, besides the joints and cameras, one derived key:

``observation.environment_state`` (40,) = ``observation.tactile.force`` (30, world [N])
followed by ``observation.tactile.activation`` (10, [0, 1]).

The raw ``observation.tactile.*`` keys are removed from the view, so the policy's
``input_features`` are exactly what it conditions on. With ``tactile=False`` the view
drops the tactile data altogether: the same policy, without tactile input.

Statistics. LeRobot's statistics are per dimension (min, max, mean, std, quantiles,
count), so those of a concatenation are the concatenation of the per-key statistics the
dataset already holds (computed by LeRobot when the episodes were saved, or aggregated
over datasets): :func:`tactile_stats` is exact, not an approximation. One deliberate
change: a dimension whose range is empty (a fingertip that never touched anything in the
training data, so ``min == max``) gets its range widened by the sensor scale
(:data:`FORCE_SCALE_N` for forces, 1 for activations); otherwise LeRobot's MIN_MAX
normalisation divides an unseen contact by ``eps`` (1e-8) and the conditioning explodes.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray

from dexteleop.datasets.dataset_schema import ACTIVATION, ACTIVATION_NAMES, FORCE, FORCE_KEYS
from dexteleop.errors import ConfigError

ENV_STATE = "observation.environment_state"
TACTILE_PREFIX = "observation.tactile."
TACTILE_SOURCES: tuple[str, ...] = (FORCE, ACTIVATION)
"""Dataset keys concatenated, in this order, into ``observation.environment_state``."""
TACTILE_NAMES: tuple[str, ...] = FORCE_KEYS + ACTIVATION_NAMES
TACTILE_DIM = len(TACTILE_NAMES)  # 30 force components + 10 activations

FORCE_SCALE_N = 20.0
"""Range [N] given to a force dimension with no spread in the training data (the scale of
the residual's default safe window, ``f_max``)."""
ACTIVATION_SCALE = 1.0
_SCALES = np.concatenate([np.full(len(FORCE_KEYS), FORCE_SCALE_N), np.ones(len(ACTIVATION_NAMES))])
_MIN_RANGE = 1e-6


def tactile_vector(force: Any, activation: Any) -> NDArray[np.float32]:
    """``observation.environment_state`` from fingertip forces (30,) [N] and activations (10,)."""
    f = np.asarray(force, dtype=np.float32).reshape(-1)
    a = np.asarray(activation, dtype=np.float32).reshape(-1)
    if f.shape != (len(FORCE_KEYS),) or a.shape != (len(ACTIVATION_NAMES),):
        raise ConfigError(
            f"tactile input has force shape {f.shape} and activation shape {a.shape}; "
            f"expected ({len(FORCE_KEYS)},) and ({len(ACTIVATION_NAMES)},)"
        )
    return np.concatenate([f, a])


def tactile_stats(stats: Mapping[str, Mapping[str, Any]]) -> dict[str, NDArray[np.float64]]:
    """Per-dimension statistics of ``observation.environment_state`` from the dataset's
    statistics of its source keys (see the module docstring for the widened ranges)."""
    missing = [k for k in TACTILE_SOURCES if k not in stats]
    if missing:
        raise ConfigError(
            f"dataset statistics lack {missing}; expected a dexteleop dataset with "
            f"{list(TACTILE_SOURCES)} (see docs/dataset.md), or train with --tactile=false"
        )
    parts = [stats[k] for k in TACTILE_SOURCES]
    out: dict[str, NDArray[np.float64]] = {}
    for name in parts[0]:
        if not all(name in p for p in parts):
            continue
        values = [np.asarray(p[name], dtype=np.float64).reshape(-1) for p in parts]
        if name == "count":
            out[name] = values[0]  # frames counted, the same for every key
        else:
            out[name] = np.concatenate(values)
    if "min" in out and "max" in out:
        empty = (out["max"] - out["min"]) < _MIN_RANGE
        out["max"] = np.where(empty, out["min"] + _SCALES, out["max"])
    return out


class TactileMetadata:
    """A ``LeRobotDatasetMetadata`` seen through the training view: the same object except
    for ``features`` and ``stats`` (tactile keys replaced by ``observation.environment_state``
    or removed). Everything else is read from the wrapped metadata."""

    def __init__(self, meta: Any, tactile: bool) -> None:
        features = {k: v for k, v in meta.features.items() if not k.startswith(TACTILE_PREFIX)}
        stats = {k: v for k, v in (meta.stats or {}).items() if not k.startswith(TACTILE_PREFIX)}
        if tactile:
            missing = [k for k in TACTILE_SOURCES if k not in meta.features]
            if missing:
                raise ConfigError(
                    f"dataset {meta.repo_id!r} has no {missing}; expected a dexteleop dataset "
                    "(docs/dataset.md) or --tactile=false"
                )
            features[ENV_STATE] = {
                "dtype": "float32",
                "shape": (TACTILE_DIM,),
                "names": list(TACTILE_NAMES),
            }
            stats[ENV_STATE] = tactile_stats(meta.stats)
        self._meta = meta
        self.features = features
        self.stats = stats
        self.tactile = tactile

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__") or name == "_meta":
            raise AttributeError(name)
        return getattr(self._meta, name)

    def __deepcopy__(self, memo: dict[int, Any]) -> TactileMetadata:
        new = copy.copy(self)
        new.features = copy.deepcopy(self.features, memo)
        new.stats = copy.deepcopy(self.stats, memo)
        return new


class TactileTrainingView(torch.utils.data.Dataset):
    """A ``LeRobotDataset`` (or any dataset with the same API) with the tactile training keys.

    Args:
        dataset: the wrapped dataset; its items must hold the tactile source keys (with the
            policy's observation history, e.g. ``(n_obs_steps, 30)``) when ``tactile``.
        tactile: expose ``observation.environment_state``; ``False`` removes tactile input.
    """

    def __init__(self, dataset: Any, tactile: bool = True) -> None:
        self.dataset = dataset
        self.tactile = tactile
        self.meta = TactileMetadata(dataset.meta, tactile)

    def __len__(self) -> int:
        return len(self.dataset)

    def __getitem__(self, index: int) -> dict[str, Any]:
        item = self.dataset[index]
        out = {k: v for k, v in item.items() if not k.startswith(TACTILE_PREFIX)}
        if self.tactile:
            out[ENV_STATE] = torch.cat([item[k] for k in TACTILE_SOURCES], dim=-1)
            pad = item.get(f"{FORCE}_is_pad")
            if pad is not None:
                out[f"{ENV_STATE}_is_pad"] = pad
        return out

    def __getattr__(self, name: str) -> Any:
        # Sampler and logging read episodes, num_frames, absolute_to_relative_idx, ... as is.
        if name.startswith("__") or name in ("dataset", "meta", "tactile"):
            raise AttributeError(name)
        return getattr(self.dataset, name)

    def __repr__(self) -> str:
        return f"TactileTrainingView(tactile={self.tactile}, dataset={self.dataset!r})"
