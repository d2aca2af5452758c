"""The operator's visually guided corrections of the hand's position.

Pure math. A person teleoperating a robot does not replay a memorised hand path: they
watch the robot hand and the object and move their own hand until what they see is where
they want it. :class:`Aim` says, for some phases of a script, which seen point should keep
its planned place relative to which seen anchor (the robot's grasp centre relative to the
ball while reaching, the carried ball relative to the socket, the spoon's bowl relative to
the cup's axis). :class:`WristCorrection` is the loop that moves the hand: an offset on the
scripted wrist position that integrates the seen error at the operator's correction rate.

What is seen is old (the visual delay and the tracking latency), so the operator compares
it with what they expect to see then: the error seen, less the part of the correction
they made since (a forward model of their own movement, as people compensate their
feedback delays: Saunders and Knill, J Neurosci 24:3223-3234, 2004). Without it the
delayed loop overshoots.

A correction starts only when the seen error exceeds the operator's visual threshold
(:class:`~dexteleop.sim_operator.operator_view.OperatorEyes`) and, once started, runs until
the seen error is gone (it changes sign along the direction it started in): a corrective
movement aims at the target, not at the threshold. The rate is the closed loop's bandwidth,
0.5 Hz (visual feedback shapes manual tracking between 0.5 and 1.8 Hz, Miall, Weir and
Stein, J Motor Behavior 25:53-63, 1993; with the visual, tracking and robot delays, about
0.3 s in all, a faster integrator oscillates).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dexteleop.errors import ConfigError
from dexteleop.sim_operator.operator_view import SceneView

# Offsets remembered for the forward model: 1 s at 30 Hz covers any visual delay.
_HISTORY = 30


@dataclass(frozen=True)
class Aim:
    """While moving towards a keyframe labelled in ``labels``, keep seen ``point`` at its
    planned place relative to seen ``anchor``.

    Attributes:
        labels: the script phases (keyframe labels) the aim holds in.
        point: the view point that is moved with the hand (``"right_grasp"``, ``"ball"``).
        point_in_wrist: where the script plans that point, wrist frame [m].
        anchor: the view point it is aimed at (``"ball"``, ``"cup"``); None: a fixed place
            in the world, so the point follows its planned path.
        anchor_planned: the anchor's position the script was planned about, world [m].
        anchor_up: a view direction giving the anchor's up axis (heights above the anchor
            are taken along it: a tilted cup), or None for the world's vertical.
        horizontal: correct in the horizontal plane only (setting an object down: once it
            rests, pressing on would only push it into its support).
    """

    labels: tuple[str, ...]
    point: str
    point_in_wrist: tuple[float, float, float]
    anchor: str | None
    anchor_planned: tuple[float, float, float]
    anchor_up: str | None = None
    horizontal: bool = False

    def planned_point(self, wrist: NDArray, R_wrist: NDArray) -> NDArray[np.float64]:
        """Where the script puts ``point`` when the wrist is at ``wrist``, ``R_wrist`` [m]."""
        return np.asarray(wrist, float) + np.asarray(R_wrist) @ np.asarray(self.point_in_wrist)

    def target(self, view: SceneView, wrist: NDArray, R_wrist: NDArray) -> NDArray[np.float64]:
        """Where ``point`` should be now [m]: its planned place relative to the planned
        anchor, carried onto the seen anchor."""
        planned = self.planned_point(wrist, R_wrist)
        if self.anchor is None:
            return planned
        rel = planned - np.asarray(self.anchor_planned)
        anchor = view.point(self.anchor)
        if self.anchor_up is None:
            return anchor + rel
        up = view.direction(self.anchor_up)
        return anchor + np.array([rel[0], rel[1], 0.0]) + up * rel[2]

    def error(self, view: SceneView, wrist: NDArray, R_wrist: NDArray) -> NDArray[np.float64]:
        """Target minus the seen point [m] (its vertical part dropped if ``horizontal``)."""
        e = self.target(view, wrist, R_wrist) - view.point(self.point)
        if self.horizontal:
            e[2] = 0.0
        return e


class WristCorrection:
    """The operator's position offset on one hand's scripted wrist.

    Args:
        rate_hz: closed-loop bandwidth of the correction [Hz] (module docstring).
        max_offset_m: largest correction [m]: how far the operator reaches off the plan.
    """

    def __init__(self, rate_hz: float = 0.5, max_offset_m: float = 0.10) -> None:
        if not 0.0 < rate_hz <= 2.0:
            raise ConfigError(f"correction rate is {rate_hz!r} Hz; expected in (0, 2]")
        if not max_offset_m > 0.0:
            raise ConfigError(f"max_offset_m is {max_offset_m!r}; expected > 0 m")
        self.gain = 2.0 * np.pi * float(rate_hz)
        self.max_offset_m = float(max_offset_m)
        self.reset()

    def reset(self) -> None:
        """No correction; no movement under way."""
        self.offset = np.zeros(3)
        self._started: NDArray[np.float64] | None = None
        self._history: deque[tuple[float, NDArray[np.float64]]] = deque()

    @property
    def correcting(self) -> bool:
        """A corrective movement is under way."""
        return self._started is not None

    def offset_at(self, t: float) -> NDArray[np.float64]:
        """The offset that was applied at time ``t`` [s] (the oldest kept before that)."""
        past = self.offset
        for t_k, off in reversed(self._history):
            past = off
            if t_k <= t:
                break
        return past

    def step(
        self,
        error: NDArray,
        threshold_m: float,
        dt: float,
        t: float = 0.0,
        t_seen: float | None = None,
    ) -> NDArray[np.float64]:
        """Update at time ``t`` with the ``error`` [m] seen as of ``t_seen`` for ``dt`` s;
        returns the offset [m].

        The error is first brought forward by the correction made since ``t_seen`` (none
        when it is None). A movement starts when it exceeds ``threshold_m`` and stops once
        it is cancelled (its component along the starting error is no longer positive).
        """
        e = np.asarray(error, dtype=float)
        if t_seen is not None:
            e = e - (self.offset - self.offset_at(t_seen))
        if self._started is None:
            if float(np.linalg.norm(e)) <= threshold_m:
                self._remember(t)
                return self.offset
            self._started = e / float(np.linalg.norm(e))
        elif float(e @ self._started) <= 0.0:
            self._started = None
            self._remember(t)
            return self.offset
        new = self.offset + self.gain * dt * e
        n = float(np.linalg.norm(new))
        self.offset = new * (self.max_offset_m / n) if n > self.max_offset_m else new
        self._remember(t)
        return self.offset

    def _remember(self, t: float) -> None:
        self._history.append((t, self.offset.copy()))
        while len(self._history) > _HISTORY:
            self._history.popleft()

    def stop(self) -> None:
        """End any movement under way (the phase changed); the offset is kept."""
        self._started = None
