"""What the operator sees: one view of the scene per tick, reaching them after a delay.

Pure data. A task names what a person watching it would look at (an object's centre, a
cup's axis, a spoon's bowl) and the robot adds its own hands (the fingertip pads and the
grasp centre between them); the scripted operator receives each :class:`SceneView` through
:class:`OperatorEyes`, which hands back the newest view at least the visual delay old. The
operator never reads the simulator's state in any other way.

The limit of what is seen is the operator's visual threshold: errors under about 0.8 deg of
visual angle go uncorrected in visually guided tracking (Miall, Weir and Stein, "Intermittency
in human manual tracking tasks", J Motor Behavior 25:53-63, 1993), i.e. about 1 cm at the
0.8 m from the operator's eyes to the table. :meth:`OperatorEyes.threshold_m` gives it for a
point.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from dexteleop.errors import ConfigError, TrackingError


@dataclass(frozen=True)
class SceneView:
    """The scene as it is at time ``t`` (robot world).

    Attributes:
        t: when [s], on the operator's clock (script time).
        points: named positions [m] (``"ball"``, ``"right_grasp"``, ...).
        directions: named unit vectors (``"cup_up"``, ...).
    """

    t: float
    points: Mapping[str, NDArray[np.float64]] = field(default_factory=dict)
    directions: Mapping[str, NDArray[np.float64]] = field(default_factory=dict)

    def point(self, name: str) -> NDArray[np.float64]:
        """The point ``name`` [m]; a clear error lists what is in view."""
        try:
            return self.points[name]
        except KeyError:
            raise TrackingError(
                f"the operator's view has no point {name!r}; it has {sorted(self.points)}"
            ) from None

    def direction(self, name: str) -> NDArray[np.float64]:
        """The unit vector ``name``; a clear error lists what is in view."""
        try:
            return self.directions[name]
        except KeyError:
            raise TrackingError(
                f"the operator's view has no direction {name!r}; it has {sorted(self.directions)}"
            ) from None


def checked_view(
    t: float,
    points: Mapping[str, object],
    directions: Mapping[str, object] | None = None,
) -> SceneView:
    """A :class:`SceneView` from array-likes; non-finite or misshapen entries are refused."""
    pts: dict[str, NDArray[np.float64]] = {}
    for name, p in points.items():
        a = np.asarray(p, dtype=float)
        if a.shape != (3,) or not np.isfinite(a).all():
            raise TrackingError(f"view point {name!r} is {p!r}; expected 3 finite numbers (m)")
        pts[name] = a.copy()
    dirs: dict[str, NDArray[np.float64]] = {}
    for name, d in (directions or {}).items():
        a = np.asarray(d, dtype=float)
        n = float(np.linalg.norm(a)) if a.shape == (3,) else 0.0
        if not (np.isfinite(n) and n > 0.0):
            raise TrackingError(f"view direction {name!r} is {d!r}; expected a non-zero 3-vector")
        dirs[name] = a / n
    return SceneView(float(t), pts, dirs)


class OperatorEyes:
    """Delays views by the operator's visual delay and knows their visual threshold.

    Args:
        delay_s: from an event in the scene to the first correction it causes [s]
            (0.15: visually guided corrections start 117 ms after a direction error and
            130-200 ms after a distance error, Saunders and Knill, Exp Brain Res 162:458-473,
            2005).
        threshold_rad: smallest visual angle the operator corrects [rad] (module docstring).
        eye: the operator's eyes, robot world [m].
        keep_s: how much history is kept [s].
    """

    def __init__(
        self,
        delay_s: float,
        threshold_rad: float,
        eye: NDArray[np.float64],
        keep_s: float = 2.0,
    ) -> None:
        if not (0.0 <= delay_s < keep_s):
            raise ConfigError(f"visual delay is {delay_s!r} s; expected in [0, {keep_s})")
        if not 0.0 <= threshold_rad < 0.5:
            raise ConfigError(f"visual threshold is {threshold_rad!r} rad; expected [0, 0.5)")
        self.delay_s = float(delay_s)
        self.threshold_rad = float(threshold_rad)
        self.eye = np.asarray(eye, dtype=float)
        self._keep_s = float(keep_s)
        self._views: deque[SceneView] = deque()

    def reset(self) -> None:
        """Forget everything seen."""
        self._views.clear()

    def see(self, view: SceneView) -> None:
        """The scene now (views must arrive in time order)."""
        if self._views and view.t < self._views[-1].t:
            raise TrackingError(
                f"view at t={view.t} s arrived after one at t={self._views[-1].t} s; expected "
                "views in time order"
            )
        self._views.append(view)
        while len(self._views) > 1 and self._views[1].t <= view.t - self._keep_s:
            self._views.popleft()

    def view(self, t: float) -> SceneView | None:
        """The newest view at least ``delay_s`` older than ``t`` (None before the first)."""
        seen = None
        for v in self._views:
            if v.t > t - self.delay_s + 1e-9:
                break
            seen = v
        return seen

    def threshold_m(self, point: NDArray[np.float64]) -> float:
        """The smallest error [m] the operator corrects at ``point`` (world, m)."""
        return float(np.tan(self.threshold_rad) * np.linalg.norm(np.asarray(point) - self.eye))
