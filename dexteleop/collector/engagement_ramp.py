"""Bounded-time blend from the robot's measured pose to the operator's command.

When the operator engages, and again when tracking returns after a loss, the command
must not jump to a stale or far-away target (the classic start-up failure of headset
teleoperation: arms leaping to odd poses). The ramp blends linearly over ``duration_s``
from the pose the robot held at that moment to the live command. Pure: time is passed in.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexteleop.errors import ConfigError


class EngagementRamp:
    """Blend ``q_start -> q_target`` over ``duration_s`` seconds after :meth:`start`."""

    def __init__(self, duration_s: float = 1.0) -> None:
        if not (np.isfinite(duration_s) and duration_s >= 0.0):
            raise ConfigError(f"ramp duration is {duration_s!r} s; expected a number >= 0")
        self.duration_s = float(duration_s)
        self._q_start: NDArray[np.float64] | None = None
        self._t_start = 0.0

    @property
    def active(self) -> bool:
        """Whether a ramp is in progress (its blend factor is still below 1)."""
        return self._q_start is not None

    def start(self, q_start: ArrayLike, t: float) -> None:
        """Begin a ramp from ``q_start`` [rad] at time ``t`` [s]."""
        self._q_start = np.asarray(q_start, dtype=float).copy()
        self._t_start = float(t)

    def cancel(self) -> None:
        """Drop any ramp in progress."""
        self._q_start = None

    def blend_factor(self, t: float) -> float:
        """0 at the ramp start, 1 after ``duration_s`` (and whenever no ramp runs)."""
        if self._q_start is None or self.duration_s == 0.0:
            return 1.0
        return float(np.clip((t - self._t_start) / self.duration_s, 0.0, 1.0))

    def apply(self, q_target: ArrayLike, t: float) -> NDArray[np.float64]:
        """The blended command at time ``t``; ends the ramp once it reaches the target."""
        q_target = np.asarray(q_target, dtype=float)
        alpha = self.blend_factor(t)
        if self._q_start is None:
            return q_target.copy()
        q = self._q_start + alpha * (q_target - self._q_start)
        if alpha >= 1.0:
            self._q_start = None
        return q
