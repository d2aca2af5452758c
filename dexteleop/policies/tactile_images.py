"""The fingertip deformation maps as one policy image: a mosaic, and its statistics.

LeRobot's diffusion policy requires every image feature to have one shape, and the ten
240 x 240 maps ``observation.tactile.deform.<tip>`` rarely match the cameras. The training
view (:mod:`dexteleop.policies.tactile_view`) therefore exposes them as one image,
``observation.images.tactile``: the ten maps tiled in a grid of 2 rows (left hand, right
hand) by 5 columns (thumb, index, middle, ring, pinky), resized to the cameras' size, or
kept at the full 480 x 1200 px when the dataset has no camera.

Statistics. LeRobot keeps per-channel statistics of every video key (shape (3, 1, 1),
pixel values in [0, 1]). Those of the mosaic are the pooled statistics of the ten maps
(:func:`pooled_image_stats`): exact for mean, std, min and max of the un-resized mosaic
(resizing averages neighbouring pixels, which keeps the mean and bounds and slightly
narrows the spread); quantiles are count-weighted averages of the per-map quantiles, the
approximation LeRobot itself makes when it aggregates datasets. One deliberate change, as
for the tactile state (:mod:`dexteleop.datasets.tactile_features`): when the maps never
changed in the training data (no contact at all, so ``std == 0``), ``std`` and the range
are widened to the pixel range 1, since LeRobot's MEAN_STD normalisation would otherwise
divide an unseen contact by ``eps`` (1e-8).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray
from torch.nn import functional

from dexteleop.datasets.dataset_schema import DEFORM_IMAGE_KEYS, IMAGE_PREFIX
from dexteleop.errors import ConfigError
from dexteleop.models.bimanual_constants import FINGERS, SIDES
from dexteleop.models.sharpa_wave_constants import DEFORM_SHAPE

TACTILE_IMAGE = IMAGE_PREFIX + "tactile"
"""The derived policy image key of the mosaic."""
MOSAIC_GRID: tuple[int, int] = (len(SIDES), len(FINGERS))
"""(rows, columns) of the mosaic: one row per hand (left, right), one column per finger."""
_MIN_STD = 1e-6  # below this a channel never changed in the training data

MOSAIC_SIZE: tuple[int, int] = (MOSAIC_GRID[0] * DEFORM_SHAPE[0], MOSAIC_GRID[1] * DEFORM_SHAPE[1])
"""(height, width) [px] of the mosaic when the dataset has no camera: 480 x 1200."""


def tactile_mosaic(
    maps: Sequence[torch.Tensor], size: tuple[int, int] | None = None
) -> torch.Tensor:
    """Tile the ten fingertip maps into one image.

    Args:
        maps: ten images ``(..., C, h, w)``, float in [0, 1] or uint8 (as LeRobot's
            training decodes video), in ``FINGERTIPS`` order (left thumb..pinky, then
            right thumb..pinky); leading dimensions (batch, observation history) are kept.
        size: output (height, width) [px]; None keeps ``(2 h, 5 w)``. Shrinking averages
            the pixels each output pixel covers (area), so a tile does not bleed into its
            neighbours beyond one boundary pixel; enlarging is bilinear.

    Returns:
        ``(..., C, H, W)`` of the maps' dtype (uint8 rounded after resizing): row 0 the
        left hand, row 1 the right hand, columns thumb..pinky.
    """
    rows, cols = MOSAIC_GRID
    if len(maps) != rows * cols:
        raise ConfigError(f"tactile mosaic needs {rows * cols} fingertip maps, got {len(maps)}")
    mosaic = torch.cat(
        [torch.cat(list(maps[r * cols : (r + 1) * cols]), dim=-1) for r in range(rows)], dim=-2
    )
    if size is None or tuple(mosaic.shape[-2:]) == tuple(size):
        return mosaic
    lead = mosaic.shape[:-3]
    # interpolate wants float (N, C, H, W)
    flat = mosaic.reshape(-1, *mosaic.shape[-3:]).to(torch.float32)
    shrink = size[0] <= mosaic.shape[-2] and size[1] <= mosaic.shape[-1]
    if shrink:
        out = functional.interpolate(flat, size=tuple(size), mode="area")
    else:
        out = functional.interpolate(flat, size=tuple(size), mode="bilinear", align_corners=False)
    if not mosaic.is_floating_point():
        # Kept uint8 so the dataloader ships a quarter of the bytes; LeRobot's training
        # loop scales it to [0, 1] as it does the cameras.
        out = out.round().clamp(0, 255)
    return out.to(mosaic.dtype).reshape(*lead, *out.shape[-3:])


def pooled_image_stats(stats: Sequence[Mapping[str, Any]]) -> dict[str, NDArray[np.float64]]:
    """Per-channel statistics of the pixels of several images taken together.

    Args:
        stats: per image, LeRobot's statistics (``mean``, ``std``, ``min``, ``max``,
            optionally ``count`` and quantiles ``qNN``), each per channel, e.g. (3, 1, 1),
            pixel values in [0, 1].

    Returns:
        ``mean`` and ``std`` of the union (count-weighted: ``mean = sum w_i m_i``,
        ``var = sum w_i (s_i^2 + m_i^2) - mean^2``, ``w_i`` the count fractions, equal
        when no counts are given), ``min``/``max`` the extremes, ``count`` the total, and
        each quantile present in every input as its count-weighted average.
    """
    if not stats:
        raise ConfigError("pooled image statistics need at least one image's statistics")
    for name in ("mean", "std", "min", "max"):
        if not all(name in s for s in stats):
            raise ConfigError(f"image statistics lack {name!r}; got {sorted(stats[0])}")

    def stack(name: str) -> NDArray[np.float64]:
        return np.stack([np.asarray(s[name], dtype=np.float64) for s in stats])

    mean, std = stack("mean"), stack("std")
    if all("count" in s for s in stats):
        counts = np.array([float(np.asarray(s["count"]).sum()) for s in stats])
    else:
        counts = np.ones(len(stats))
    w = (counts / counts.sum()).reshape(-1, *([1] * (mean.ndim - 1)))
    pooled_mean = (w * mean).sum(axis=0)
    second_moment = (w * (std**2 + mean**2)).sum(axis=0)
    out: dict[str, NDArray[np.float64]] = {
        "mean": pooled_mean,
        # Clipped: rounding can leave a tiny negative variance for constant images.
        "std": np.sqrt(np.maximum(second_moment - pooled_mean**2, 0.0)),
        "min": stack("min").min(axis=0),
        "max": stack("max").max(axis=0),
        "count": np.array([counts.sum()]),
    }
    for name in stats[0]:
        if name[:1] == "q" and name[1:].isdigit() and all(name in s for s in stats):
            out[name] = (w * stack(name)).sum(axis=0)
    return out


def tactile_image_stats(stats: Mapping[str, Mapping[str, Any]]) -> dict[str, NDArray[np.float64]]:
    """Statistics of ``observation.images.tactile`` from a dataset's per-key statistics
    (pooled, with a constant channel widened to the pixel range, see the module docstring)."""
    missing = [k for k in DEFORM_IMAGE_KEYS if k not in stats]
    if missing:
        raise ConfigError(
            f"dataset statistics lack {missing}; recompute them or train without --tactile_images"
        )
    out = pooled_image_stats([stats[k] for k in DEFORM_IMAGE_KEYS])
    constant = out["std"] < _MIN_STD
    out["std"] = np.where(constant, 1.0, out["std"])
    out["max"] = np.where(constant, out["min"] + 1.0, out["max"])
    return out
