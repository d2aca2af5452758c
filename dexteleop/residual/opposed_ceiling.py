"""The force window's ceiling raised to what the rest of the grasp presses against a contact.

Pure math. The window opens a fingertip whose force is above ``f_max``. In a pinch the
thumb opposes two or three fingers, so while they close, the thumb carries their sum: a
window that opens it then takes away the only support on that side and the object is
pushed out between the opened thumb and the fingers (Ball Assembly development recordings:
the thumb opened from 13.5 to 4.7 N in 0.1 s while the middle pad rose to 24 N, and the
ball left the table top at 0.5 m/s; ``studies/operator_model``, "What touches the ball").

For a held object at rest the contact forces balance, so a contact must carry at least the
part of the others' push that points into it. With ``f_j`` the force the object exerts on
fingertip ``j`` (world) and ``d_i`` the window's unit push direction into fingertip ``i``,
the others press the object into ``i`` with

    demand_i = max(0, -sum_{j != i} f_j . d_i)      (active contacts of i's group)

and the ceiling becomes ``max(upper_i, min(demand_i, f_hard))``: never below the window's
own, never above the hard limit. The others' own ceilings bound them, so the raised one is
bounded too; a contact pressed alone (a push, no opposing contact) keeps its ceiling.
"""

from __future__ import annotations

import numpy as np

from dexteleop.residual.contact_state import ContactEstimate
from dexteleop.residual.friction_cones import ConeWindow


def opposed_ceiling(window: ConeWindow, contact: ContactEstimate, f_hard: float) -> ConeWindow:
    """``window`` with each active contact's ceiling raised to its balance demand [N]."""
    upper = window.upper.copy()
    for group in contact.groups:
        idx = [i for i in group if contact.active[i]]
        if len(idx) < 2:
            continue
        f = contact.forces[idx]
        others = f.sum(axis=0) - f  # (a, 3): the rest of the group's push, per contact
        demand = np.maximum(-np.einsum("ij,ij->i", others, window.directions[idx]), 0.0)
        upper[idx] = np.maximum(upper[idx], np.minimum(demand, f_hard))
    return window._replace(upper=upper)
