"""Distances between capsules (segment + radius), vectorised over all pairs. Pure math.

Capsule ``i`` is the set of points within ``radius[i]`` of the segment ``a[i]``-``b[i]``;
the distance between two capsules is the segment distance minus both radii (negative:
they overlap).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def segment_distances(
    a1: ArrayLike, b1: ArrayLike, a2: ArrayLike, b2: ArrayLike
) -> NDArray[np.float64]:
    """Closest distance between every segment of set 1 (N) and of set 2 (M), (N, M) [m].

    Args:
        a1, b1: end points of set 1, (N, 3). a2, b2: end points of set 2, (M, 3).
    """
    p1, q1 = np.asarray(a1, float)[:, None, :], np.asarray(b1, float)[:, None, :]
    p2, q2 = np.asarray(a2, float)[None, :, :], np.asarray(b2, float)[None, :, :]
    d1 = q1 - p1  # (N, 1, 3)
    d2 = q2 - p2  # (1, M, 3)
    r = p1 - p2  # (N, M, 3)
    a = np.sum(d1 * d1, axis=-1)  # (N, 1)
    e = np.sum(d2 * d2, axis=-1)  # (1, M)
    f = np.sum(d2 * r, axis=-1)  # (N, M)
    c = np.sum(d1 * r, axis=-1)
    b = np.sum(d1 * d2, axis=-1)
    eps = 1e-12
    a_b = np.broadcast_to(a, f.shape)
    e_b = np.broadcast_to(e, f.shape)
    denom = a_b * e_b - b * b
    # Parameter on segment 1 of the closest points of the infinite lines (any value when
    # the segments are parallel), clamped to the segment.
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denom > eps, np.clip((b * f - c * e_b) / denom, 0.0, 1.0), 0.0)
        s = np.where(a_b > eps, s, 0.0)
        t = np.where(e_b > eps, (b * s + f) / e_b, 0.0)
    # Clamp t and recompute s for the clamped t.
    t_lo, t_hi = t < 0.0, t > 1.0
    t = np.clip(t, 0.0, 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        s_lo = np.where(a_b > eps, np.clip(-c / a_b, 0.0, 1.0), 0.0)
        s_hi = np.where(a_b > eps, np.clip((b - c) / a_b, 0.0, 1.0), 0.0)
    s = np.where(t_lo, s_lo, np.where(t_hi, s_hi, s))
    c1 = p1 + s[..., None] * d1
    c2 = p2 + t[..., None] * d2
    return np.linalg.norm(c1 - c2, axis=-1)


def capsule_distances(
    a1: ArrayLike,
    b1: ArrayLike,
    r1: ArrayLike,
    a2: ArrayLike,
    b2: ArrayLike,
    r2: ArrayLike,
) -> NDArray[np.float64]:
    """Surface distance between every capsule of set 1 and of set 2, (N, M) [m]."""
    d = segment_distances(a1, b1, a2, b2)
    return d - np.asarray(r1, float)[:, None] - np.asarray(r2, float)[None, :]


def box_excess(p: ArrayLike, lower: ArrayLike, upper: ArrayLike) -> float:
    """How far a point lies outside an axis-aligned box [m] (0 inside)."""
    p = np.asarray(p, float)
    out = np.maximum(np.asarray(lower, float) - p, 0.0) + np.maximum(
        p - np.asarray(upper, float), 0.0
    )
    return float(np.linalg.norm(out))
