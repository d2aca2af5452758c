"""Distances between capsules (segment + radius), vectorised over all pairs. Pure math.

Capsule ``i`` is the set of points within ``radius[i]`` of the segment ``a[i]``-``b[i]``;
the distance between two capsules is the segment distance minus both radii (negative:
they overlap).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def _segment_distance(
    p1: NDArray[np.float64],
    q1: NDArray[np.float64],
    p2: NDArray[np.float64],
    q2: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Closest distance of segments p1-q1 and p2-q2, broadcast over leading axes [m]."""
    d1 = q1 - p1
    d2 = q2 - p2
    r = p1 - p2
    a = np.sum(d1 * d1, axis=-1)
    e = np.sum(d2 * d2, axis=-1)
    f = np.sum(d2 * r, axis=-1)
    c = np.sum(d1 * r, axis=-1)
    b = np.sum(d1 * d2, axis=-1)
    shape = np.broadcast_shapes(a.shape, e.shape, f.shape)
    a, e = np.broadcast_to(a, shape), np.broadcast_to(e, shape)
    eps = 1e-12
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        # Closest points of the infinite lines (any point when parallel), clamped to
        # segment 1; then the matching point on segment 2, clamped, and segment 1 again.
        s = np.where(denom > eps, np.clip((b * f - c * e) / denom, 0.0, 1.0), 0.0)
        s = np.where(a > eps, s, 0.0)
        t = np.where(e > eps, (b * s + f) / e, 0.0)
        s_lo = np.where(a > eps, np.clip(-c / a, 0.0, 1.0), 0.0)
        s_hi = np.where(a > eps, np.clip((b - c) / a, 0.0, 1.0), 0.0)
    s = np.where(t < 0.0, s_lo, np.where(t > 1.0, s_hi, s))
    t = np.clip(t, 0.0, 1.0)
    c1 = p1 + s[..., None] * d1
    c2 = p2 + t[..., None] * d2
    return np.linalg.norm(c1 - c2, axis=-1)


def segment_distances(
    a1: ArrayLike, b1: ArrayLike, a2: ArrayLike, b2: ArrayLike
) -> NDArray[np.float64]:
    """Closest distance between every segment of set 1 (N) and of set 2 (M), (N, M) [m].

    Args:
        a1, b1: end points of set 1, (N, 3). a2, b2: end points of set 2, (M, 3).
    """
    p1, q1 = np.asarray(a1, float)[:, None, :], np.asarray(b1, float)[:, None, :]
    p2, q2 = np.asarray(a2, float)[None, :, :], np.asarray(b2, float)[None, :, :]
    return _segment_distance(p1, q1, p2, q2)


def paired_segment_distances(
    a1: ArrayLike, b1: ArrayLike, a2: ArrayLike, b2: ArrayLike
) -> NDArray[np.float64]:
    """Closest distance of segment k of set 1 to segment k of set 2, (K,) [m]."""
    return _segment_distance(*(np.asarray(x, float) for x in (a1, b1, a2, b2)))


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
