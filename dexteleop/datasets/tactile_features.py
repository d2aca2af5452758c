"""The low-dimensional features a policy sees besides the joints, as one vector.

``observation.environment_state`` = ``observation.tactile.force`` (30, world [N]) and
``observation.tactile.activation`` (10, [0, 1]) when tactile input is on, followed by
``observation.sim.object_pose`` (7 per object, world [m] and quaternion; simulation-only
privileged state) when object state is on: what LeRobot's diffusion policy conditions on
besides the joints and the cameras. Built here (pure numpy) so that the training view
(:mod:`dexteleop.policies.tactile_view`) and the LeRobot environment
(:mod:`dexteleop.envs`) build it the same way, the environment without torch.

Statistics. LeRobot's statistics are per dimension (min, max, mean, std, quantiles,
count), so those of a concatenation are the concatenation of the per-key statistics the
dataset already holds (computed by LeRobot when the episodes were saved, or aggregated
over datasets): :func:`tactile_stats` is exact, not an approximation. One deliberate
change: a dimension whose range is empty (a fingertip that never touched anything in the
training data, so ``min == max``) gets its range widened by the sensor scale
(:data:`FORCE_SCALE_N` for forces, 1 for activations, :data:`OBJECT_POSE_SCALE` for
poses); otherwise LeRobot's MIN_MAX
normalisation divides an unseen contact by ``eps`` (1e-8) and the conditioning explodes.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dexteleop.datasets.dataset_schema import ACTIVATION, ACTIVATION_NAMES, FORCE, OBJECT_POSE
from dexteleop.errors import ConfigError
from dexteleop.models.bimanual_constants import FORCE_KEYS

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
OBJECT_POSE_SCALE = 0.1
"""Range given to an object-pose dimension with no spread in the training data ([m] for
positions; a tenth of the unit quaternion's range)."""
_SOURCE_SCALES = {
    FORCE: FORCE_SCALE_N,
    ACTIVATION: ACTIVATION_SCALE,
    OBJECT_POSE: OBJECT_POSE_SCALE,
}
_MIN_RANGE = 1e-6


def environment_sources(tactile: bool, object_state: bool) -> tuple[str, ...]:
    """Dataset keys concatenated, in this order, into ``observation.environment_state``."""
    return (TACTILE_SOURCES if tactile else ()) + ((OBJECT_POSE,) if object_state else ())


def environment_dim(tactile: bool, object_pose_dim: int) -> int:
    """Length of ``observation.environment_state``: 40 with tactile, plus the poses."""
    return TACTILE_DIM * tactile + object_pose_dim


def environment_vector(
    force: Any, activation: Any, object_pose: Any, tactile: bool, object_state: bool
) -> NDArray[np.float32]:
    """``observation.environment_state`` for the given sources (see the module docstring)."""
    parts = [tactile_vector(force, activation)] if tactile else []
    if object_state:
        parts.append(np.asarray(object_pose, dtype=np.float32).reshape(-1))
    return np.concatenate(parts) if parts else np.zeros(0, np.float32)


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
    """Statistics of the tactile-only ``observation.environment_state``."""
    return environment_state_stats(stats, TACTILE_SOURCES)


def environment_state_stats(
    stats: Mapping[str, Mapping[str, Any]], sources: tuple[str, ...]
) -> dict[str, NDArray[np.float64]]:
    """Per-dimension statistics of ``observation.environment_state`` from the dataset's
    statistics of its source keys (see the module docstring for the widened ranges)."""
    missing = [k for k in sources if k not in stats]
    if missing:
        raise ConfigError(
            f"dataset statistics lack {missing}; expected a dexteleop dataset with "
            f"{list(sources)} (see docs/dataset.md: record object poses with "
            "--robot.object_state=true), or train without them (--tactile=false, "
            "--object_state=false)"
        )
    parts = [stats[k] for k in sources]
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
        scales = np.concatenate(
            [np.full(np.asarray(stats[k]["min"]).size, _SOURCE_SCALES.get(k, 1.0)) for k in sources]
        )
        empty = (out["max"] - out["min"]) < _MIN_RANGE
        out["max"] = np.where(empty, out["min"] + scales, out["max"])
    return out
