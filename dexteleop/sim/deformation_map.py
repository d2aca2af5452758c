"""Synthetic fingertip deformation maps from simulated pad contacts (pure numpy).

The real Sharpa Wave's fingertip sensor is a camera under an elastomer skin; its SDK
delivers, per fingertip and frame, a ``DEFORM`` map (240 x 240, uint8). The simulator has
no skin, only one resultant contact per pad, so this module draws what such a map could
look like: **synthetic**, made for running and testing the whole image path (recording,
viewing, training) without hardware, not a model of the vendor's sensor.

Geometry. The map unrolls the pad capsule (radius ``PAD_RADIUS``): rows run along the
pad's axis from the tip pole (row 0) towards the finger base, ``ROW_MM`` per row; columns
run around the axis over the full turn, column 120 on the pad frame's reference direction.
A contact at pad-frame point ``p`` sits at ``(s, theta)`` = (axial position, azimuth).

Depth. Hertz contact of an elastic sphere (the pad, radius R) on a rigid flat: contact
radius ``a = (3 F R / (4 E*))^(1/3)``, central indentation ``delta0 = a^2 / R``, the
indentation inside the contact ``delta0 - r^2 / (2R)`` and outside it the half-space
solution ``(a^2 / (pi R)) ((2 - r^2/a^2) asin(a/r) + sqrt(r^2/a^2 - 1))`` (Johnson,
*Contact Mechanics*, 1985, section 3.4), with ``r`` the surface distance on the unrolled
pad and ``F`` the normal force. ``E*`` is an assumption of a soft silicone skin (Young's
modulus of order 0.1-1 MPa). Levels are ``255 * depth / DEFORM_RANGE_MM``, clipped.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexteleop.models.sharpa_wave import PAD_RADIUS
from dexteleop.models.sharpa_wave_constants import DEFORM_RANGE_MM, DEFORM_SHAPE

ROW_MM = 0.1
"""Axial length per map row [mm]: 240 rows cover the last 24 mm of the fingertip."""
CONTACT_MODULUS_PA = 0.4e6
"""Effective modulus ``E*`` of the pad skin [Pa] (silicone elastomer, an assumption)."""
CELL_PX = 4
"""Map pixels per depth cell along each axis (240 / 4 = 60 cells)."""
# The map is drawn out to this many contact radii: the half-space indentation decays as
# 1/r, to 7 % of the central one at 6 contact radii.
_FOOTPRINT = 6.0


class DeformationMapModel:
    """Synthetic ``DEFORM`` maps of one hand's five pads.

    Args:
        axes: (5, 3) unit vector of each pad's axis, base to tip, pad frame.
        references: (5, 3) unit vector perpendicular to the axis, the map's column 120.
        radius: pad radius [m].
        modulus: effective contact modulus ``E*`` [Pa].
    """

    def __init__(
        self,
        axes: ArrayLike,
        references: ArrayLike,
        radius: float = PAD_RADIUS,
        modulus: float = CONTACT_MODULUS_PA,
    ) -> None:
        a = np.asarray(axes, dtype=float)
        e1 = np.asarray(references, dtype=float)
        if a.shape != (5, 3) or e1.shape != (5, 3):
            raise ValueError(f"axes and references must be (5, 3); got {a.shape} and {e1.shape}")
        a = a / np.linalg.norm(a, axis=1, keepdims=True)
        e1 = e1 - np.sum(e1 * a, axis=1, keepdims=True) * a
        norm = np.linalg.norm(e1, axis=1, keepdims=True)
        if np.any(norm < 1e-6):
            raise ValueError("each reference direction must not be parallel to its pad axis")
        self.axes = a
        self.e1 = e1 / norm
        self.e2 = np.cross(self.axes, self.e1)
        self.radius = float(radius)
        self.modulus = float(modulus)
        h, w = DEFORM_SHAPE
        self.shape = (h, w)
        self.col_rad = 2.0 * math.pi / w
        self.row_m = ROW_MM * 1e-3
        self._cell_rows = np.arange(h // CELL_PX) * CELL_PX + (CELL_PX - 1) / 2
        self._cell_cols = np.arange(w // CELL_PX) * CELL_PX + (CELL_PX - 1) / 2

    def locate(self, point: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(row, column) [px, fractional] of pad-frame points (5, 3) on the maps."""
        p = np.asarray(point, dtype=float)
        s = np.sum(p * self.axes, axis=1)
        theta = np.arctan2(np.sum(p * self.e2, axis=1), np.sum(p * self.e1, axis=1))
        row = (self.radius - s) / self.row_m
        col = theta / self.col_rad + self.shape[1] / 2
        return row, col

    def normal_force(self, force: ArrayLike, point: ArrayLike) -> NDArray[np.float64]:
        """Force pressing into each pad along its surface normal [N] (0 when pulling)."""
        f = np.asarray(force, dtype=float)
        p = np.asarray(point, dtype=float)
        s = np.sum(p * self.axes, axis=1, keepdims=True)
        # Outward normal: radial on the cylinder, from the centre on the tip's hemisphere.
        n = np.where(s > 0.0, p, p - s * self.axes)
        length = np.linalg.norm(n, axis=1, keepdims=True)
        ok = length[:, 0] > 1e-9
        n = np.where(ok[:, None], n / np.maximum(length, 1e-12), 0.0)
        return np.where(ok, np.maximum(-np.sum(f * n, axis=1), 0.0), np.linalg.norm(f, axis=1))

    def render(self, force: ArrayLike, point: ArrayLike, contact: ArrayLike) -> NDArray[np.uint8]:
        """Deformation maps (5, 240, 240) uint8 from pad-frame forces [N], points [m] and
        contact flags; pads without contact are blank.

        Depth is evaluated on cells of ``CELL_PX`` x ``CELL_PX`` pixels (the maps are
        synthetic; full resolution would cost ~2 ms per contact on a CPU)."""
        out = np.zeros((5, *self.shape), dtype=np.uint8)
        c = np.asarray(contact, dtype=bool)
        if not c.any():
            return out
        fn = self.normal_force(force, point)
        rows, cols = self.locate(point)
        w = self.shape[1]
        for i in np.flatnonzero(c & (fn > 0.0)):
            a = (3.0 * fn[i] * self.radius / (4.0 * self.modulus)) ** (1.0 / 3.0)
            ds = (self._cell_rows - rows[i])[:, None] * self.row_m
            # Azimuth wraps around the pad: the shorter way round.
            dc = (self._cell_cols - cols[i] + w / 2) % w - w / 2
            arc = dc[None, :] * self.col_rad * self.radius
            r = np.hypot(ds, arc)
            depth = np.where(r <= _FOOTPRINT * a, hertz_depth(r, a, self.radius), 0.0)
            level = np.clip(np.rint(depth * (1e3 * 255.0 / DEFORM_RANGE_MM)), 0, 255)
            out[i] = np.repeat(np.repeat(level.astype(np.uint8), CELL_PX, 0), CELL_PX, 1)
        return out


def hertz_depth(r: ArrayLike, a: float, radius: float) -> NDArray[np.float64]:
    """Surface indentation [m] at distance ``r`` [m] from the centre of a Hertz contact of
    radius ``a`` [m] made by a sphere of radius ``radius`` [m] (Johnson 1985, 3.4)."""
    r = np.asarray(r, dtype=float)
    if a <= 0.0:
        return np.zeros_like(r)
    inside = a * a / radius - r * r / (2.0 * radius)
    ratio = np.minimum(a / np.maximum(r, a), 1.0)
    rr = np.maximum(r, a) / a
    outside = (a * a / (math.pi * radius)) * (
        (2.0 - rr * rr) * np.arcsin(ratio) + np.sqrt(np.maximum(rr * rr - 1.0, 0.0))
    )
    return np.where(r <= a, inside, outside)
