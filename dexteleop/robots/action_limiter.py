"""The last safety step before any command reaches the robot: joint limits and slew limit."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexteleop.errors import ActionError


class ActionLimiter:
    """Clamp joint targets to ``[lower, upper]`` and to ``max_step`` from the previous target.

    Args:
        lower, upper: joint limits [rad], shape (n,).
        max_step: largest change of a target per tick [rad], shape (n,) (``v_max * dt``).
    """

    def __init__(self, lower: ArrayLike, upper: ArrayLike, max_step: ArrayLike) -> None:
        self.lower = np.asarray(lower, dtype=float).copy()
        self.upper = np.asarray(upper, dtype=float).copy()
        self.max_step = np.asarray(max_step, dtype=float).copy()
        if not (self.lower.shape == self.upper.shape == self.max_step.shape):
            raise ValueError("lower, upper and max_step must have the same shape")
        self.previous: NDArray[np.float64] | None = None

    def reset(self, q: ArrayLike) -> None:
        """Start slew limiting from ``q`` (e.g. the measured joints at connect)."""
        self.previous = np.clip(np.asarray(q, dtype=float), self.lower, self.upper)

    def apply(self, target: ArrayLike) -> NDArray[np.float64]:
        """Return the limited target and remember it as the new previous target."""
        q = np.asarray(target, dtype=float)
        if q.shape != self.lower.shape:
            raise ActionError(f"target has shape {q.shape}; expected {self.lower.shape}")
        if not np.all(np.isfinite(q)):
            raise ActionError(
                "target has non-finite entries at indices "
                f"{np.flatnonzero(~np.isfinite(q)).tolist()}"
            )
        q = np.clip(q, self.lower, self.upper)
        if self.previous is not None:
            q = np.clip(q, self.previous - self.max_step, self.previous + self.max_step)
        self.previous = q
        return q.copy()
