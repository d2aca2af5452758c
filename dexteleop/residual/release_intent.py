"""Whether the operator is letting go: a hand's contacts leave the residual when it opens.

Pure math with a little state. A residual that holds every contact at ``f_min`` also holds
an object the operator is putting down: the operator opens the hand, and the residual
closes the fingers again to keep the force in its window (measured on Ball Assembly: up to
1 rad of extra flexion per joint while the operator released the ball in its socket, which
the hand then carried away). People let go by opening the hand, so the operator's
command says when: per hand, the commanded flexion of each finger (the sum of its
flexion joints, :func:`finger_flexion_joints`) is remembered at its largest while the hand
touches something, and once the hand's average opening from there exceeds
``opening_rad`` the hand is released: its fingertips leave the residual (weight 0) until
the contacts end or the operator closes again to within half that opening.

A released hand's residual does not close it again: where the residual had opened a finger
(an over-closing operator's command pulled back to the force window), giving that opening
back would drive the finger into the object the operator is letting go of (measured: the
thumb, whose command opens least in a release, pressed the ball into the palm at 37 N).
So on a released hand's flexion joints the residual may only stay or open further.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from dexteleop.models.bimanual_constants import HAND_TIPS, NUM_FINGERTIPS
from dexteleop.residual.contact_state import ContactEstimate, object_centers
from dexteleop.residual.residual_method import finger_flexion_joints, hand_flexion_joints


class ReleaseIntent:
    """Per hand, whether the operator's command is letting go of what the hand touches.

    Args:
        opening_rad: average opening per finger of the commanded flexion from its grasp
            value that means "let go" [rad]; larger than any hand's travel (or ``inf``)
            never lets go.
    """

    def __init__(self, opening_rad: float) -> None:
        self.opening_rad = float(opening_rad)
        self._flexion = finger_flexion_joints()
        self._hand_flexion = hand_flexion_joints()
        self._grip = np.full(NUM_FINGERTIPS, np.nan)
        self.released = np.zeros(len(HAND_TIPS), dtype=bool)

    def reset(self) -> None:
        """Forget every grasp (a new episode)."""
        self._grip[:] = np.nan
        self.released[:] = False

    def closure(self, q_tele: NDArray[np.float64]) -> NDArray[np.float64]:
        """(10,) commanded flexion per finger: the sum of its flexion joints [rad]."""
        return np.array([q_tele[idx].sum() for idx in self._flexion])

    def update(
        self, q_tele: NDArray[np.float64], in_contact: NDArray[np.bool_]
    ) -> NDArray[np.bool_]:
        """Advance one tick; ``(10,)`` True for the fingertips of a released hand."""
        c = self.closure(q_tele)
        out = np.zeros(NUM_FINGERTIPS, dtype=bool)
        if not np.isfinite(self.opening_rad):
            return out
        for h, tips in enumerate(HAND_TIPS):
            if not in_contact[tips].any():
                # Nothing held: the next contact starts a new grasp.
                self._grip[tips] = c[tips]
                self.released[h] = False
                continue
            grip = self._grip[tips]
            grip = np.where(np.isnan(grip), c[tips], grip)
            if not self.released[h]:
                grip = np.maximum(grip, c[tips])
            self._grip[tips] = grip
            opening = float(np.mean(grip - c[tips]))
            if opening > self.opening_rad:
                self.released[h] = True
            elif opening < 0.5 * self.opening_rad:
                self.released[h] = False
            out[tips] = self.released[h]
        return out

    def keep_open(
        self, dq: NDArray[np.float64], dq_prev: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """``dq`` [rad] with a released hand's flexion joints no more closed than ``dq_prev``
        nor than the operator's command (``min(dq, dq_prev, 0)``)."""
        if not self.released.any():
            return dq
        out = dq.copy()
        for h, idx in enumerate(self._hand_flexion):
            if self.released[h]:
                out[idx] = np.minimum(out[idx], np.minimum(dq_prev[idx], 0.0))
        return out

    def apply(self, q_tele: NDArray[np.float64], contact: ContactEstimate) -> ContactEstimate:
        """``contact`` with a released hand's fingertips inactive (weight 0)."""
        released = self.update(q_tele, contact.in_contact)
        if not released.any():
            return contact
        weights = np.where(released, 0.0, contact.weights)
        active = weights > 0.0
        centers, lever_arms = object_centers(contact.points, active, contact.groups)
        return contact._replace(
            weights=weights, active=active, centers=centers, lever_arms=lever_arms
        )
