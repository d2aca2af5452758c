"""Whether what a hand holds moves on its pads: the residual then opens none of its fingers.

Pure math with a little state. The force window opens a finger whose force is above
``f_max``. While a grasp forms, the first finger to touch the object is pressed by the
others closing behind it; opening it lets the object roll across the pads and out of the
hand (measured on Ball Assembly development recordings: the ball left the closing hand at
0.5 m/s on both traced operators, which lift it without a residual; see
``studies/residual_slip``). People answer a slip by raising the grip within about 75 ms
(Johansson and Westling, Exp Brain Res 1984 and 1987), never by loosening it.

Per fingertip the contact point is taken in its fingertip frame (the tactile sensor's own
frame: the Sharpa Wave reports the contact point on each pad). A hand slips on a tick on
which any of its active pads' contact points moved faster than ``speed_m_s`` since the
tick before (both ticks in contact) while its grasp is still forming: until the same two or
more of its fingertips have been active for ``settle_s`` (the load estimator's test of a
steady grasp). The residual may not open a slipping hand's flexion joints further than on
the tick before, so the operator's closing passes through and the residual waits for the
grasp to settle before it lowers the force (a closing residual may still be given back).
A settled grasp is not gated: a ball set down in its socket moves on the pads too, and
holding the fingers closed then jams them against it (measured: the thumb at 70-100 N over
the socket).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from dexteleop.configs.residual import NEVER_SLIP_SPEED
from dexteleop.models.bimanual_constants import HAND_TIPS, NUM_FINGERTIPS
from dexteleop.residual.residual_method import hand_flexion_joints


class PadSlip:
    """Per hand, whether a contact point moves on its pad faster than a threshold.

    Args:
        speed_m_s: contact-point speed on the pad that counts as a slip [m/s];
            :data:`NEVER_SLIP_SPEED` or more never (the gate off).
        control_rate_hz: ticks per second.
        settle_s: how long the same two or more fingertips of a hand must be active for
            its grasp to count as formed [s].
    """

    def __init__(self, speed_m_s: float, control_rate_hz: float, settle_s: float) -> None:
        self.speed_m_s = float(speed_m_s)
        self.dt = 1.0 / float(control_rate_hz)
        self._settle = max(round(float(settle_s) / self.dt), 1)
        self._hand_flexion = hand_flexion_joints()
        self._prev = np.full((NUM_FINGERTIPS, 3), np.nan)
        self._set = np.zeros((len(HAND_TIPS), 5), dtype=bool)
        self._ticks = np.zeros(len(HAND_TIPS), dtype=int)
        self.speeds = np.zeros(NUM_FINGERTIPS)
        self.slipping = np.zeros(len(HAND_TIPS), dtype=bool)

    @property
    def enabled(self) -> bool:
        return self.speed_m_s < NEVER_SLIP_SPEED

    def reset(self) -> None:
        """Forget every contact (a new episode)."""
        self._prev[:] = np.nan
        self._set[:] = False
        self._ticks[:] = 0
        self.speeds[:] = 0.0
        self.slipping[:] = False

    def update(
        self, local_points: NDArray[np.float64], active: NDArray[np.bool_]
    ) -> NDArray[np.bool_]:
        """Advance one tick; ``(2,)`` whether each hand (left, right) slips while its grasp
        forms.

        Args:
            local_points: (10, 3) contact points in their fingertip frames [m].
            active: (10,) the fingertip takes part in the residual this tick.
        """
        pts = np.where(active[:, None], local_points, np.nan)
        moved = np.linalg.norm(pts - self._prev, axis=1) / self.dt
        self.speeds = np.where(np.isfinite(moved), moved, 0.0)
        self._prev = pts
        for h, tips in enumerate(HAND_TIPS):
            now = active[tips]
            same = bool(np.array_equal(now, self._set[h]) and now.sum() >= 2)
            self._ticks[h] = self._ticks[h] + 1 if same else 0
            self._set[h] = now
            forming = self._ticks[h] < self._settle
            self.slipping[h] = forming and bool((self.speeds[tips] > self.speed_m_s).any())
        return self.slipping.copy()

    def hold_closed(
        self, dq: NDArray[np.float64], dq_prev: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """``dq`` [rad] with a slipping hand's flexion joints opened by the residual no
        further than on the previous tick (flexion closes towards positive angles).

        Only the residual's own opening (negative ``dq``) is held: a closing residual may
        still be given back down to the operator's command. Holding ``dq_prev`` itself
        made the gate a ratchet on closing: on Stir in Cup the window closed the ring and
        little fingers of a cup grasp that was still forming tick by tick, up to 1.2 rad
        (``studies/residual_slip``), and the cup fell out of the hand."""
        if not self.slipping.any():
            return dq
        out = dq.copy()
        for h, idx in enumerate(self._hand_flexion):
            if self.slipping[h]:
                out[idx] = np.maximum(out[idx], np.minimum(dq_prev[idx], 0.0))
        return out
