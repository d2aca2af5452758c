"""Command safety checks between the action limiter and the backend (sim and hardware).

Given the previously sent targets, the new (already limited) targets and the measured
fingertip forces, :meth:`SafetyMonitor.check` returns the targets that may be sent:

1. **Fingertip force hold**: a fingertip of a side above ``max_fingertip_force`` holds that
   side's arm unless the arm's move takes every such fingertip away from what presses it
   (its pad moves along the force acting on it), so the operator can back off; its hand
   joints may only move towards the open pose (so the operator can let go), never further
   closed.
2. **Wrist workspace**: a side's wrist (``<side>_flange``) leaving its box holds that
   side's arm joints.
3. **Arm-arm distance**: a command bringing any left capsule (arm and hand) closer than
   ``min_distance`` to any right capsule holds both sides.

A command is rejected only when it makes things worse (further outside the box, closer
than allowed and closer than now), so a robot that starts in a violation (e.g. arms
touching after a power cycle) can always be moved out of it.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexteleop.models.bimanual_constants import (
    ARM_SLICES,
    BRANCH_SLICES,
    FLANGE_SITES,
    HAND_SLICES,
    HAND_TIPS,
    NUM_FINGERTIPS,
    TACTILE_PAD_SITES,
)
from dexteleop.models.sharpa_wave_constants import SIDES, Side
from dexteleop.robots.safety.capsule_distance import box_excess, paired_segment_distances
from dexteleop.robots.safety.robot_capsules import CapsulePoser
from dexteleop.robots.safety.safety_config import SafetyConfig

_TOL = 1e-9
# Pairs whose bounding spheres are farther apart than the margin plus this [m] are not
# measured exactly: Assessment.min_distance is exact below the margin + NEAR_WINDOW and a
# lower bound above it.
NEAR_WINDOW = 0.05


@dataclass(frozen=True)
class SafetyEvent:
    """One rejected (part of a) command.

    Attributes:
        kind: ``force_hold``, ``workspace`` or ``arm_distance``.
        side: the side held (``both`` for the arm distance).
        value: the offending figure (N, m outside the box, or m of distance).
        detail: readable description.
    """

    kind: str
    side: str
    value: float
    detail: str


@dataclass(frozen=True)
class Assessment:
    """Geometry of one joint vector: wrist excess per side [m], arm-arm distance [m]
    (exact below ``min_distance + NEAR_WINDOW``, a lower bound above)."""

    wrist_excess: dict[Side, float]
    wrist_position: dict[Side, NDArray[np.float64]]
    min_distance: float
    closest_pair: tuple[str, str]


class SafetyMonitor:
    """Workspace, arm-arm distance and fingertip-force checks of 56-joint commands.

    Args:
        config: limits.
        model: a compiled MuJoCo scene holding the robot (collision geometry, kinematics).
        lower, upper: joint limits (56,) [rad] (the hand's open pose is clipped to them).
    """

    def __init__(
        self,
        config: SafetyConfig,
        model: mujoco.MjModel,
        lower: ArrayLike,
        upper: ArrayLike,
    ) -> None:
        config.validate()
        self.config = config
        # Flange sites first (the wrist box), then the ten pads (the force hold's back-off).
        self.poser = CapsulePoser(
            model, sites=tuple(FLANGE_SITES[s] for s in SIDES) + TACTILE_PAD_SITES
        )
        self._box = {
            s: (
                np.asarray(getattr(config, f"{s}_wrist_lower"), float),
                np.asarray(getattr(config, f"{s}_wrist_upper"), float),
            )
            for s in SIDES
        }
        self.open_pose = np.clip(0.0, np.asarray(lower, float), np.asarray(upper, float))
        self._cache: tuple[NDArray[np.float64], Assessment] | None = None
        self.events_total = 0

    def assess(self, q: ArrayLike) -> Assessment:
        """Wrist box excess and the smallest left-right capsule distance at ``q``."""
        q = np.asarray(q, dtype=float)
        if self._cache is not None and np.array_equal(self._cache[0], q):
            return self._cache[1]
        caps = self.poser.pose(q)
        flanges = self.poser.site_positions()
        excess = {}
        wrist = {}
        for i, s in enumerate(SIDES):
            wrist[s] = flanges[i]
            excess[s] = box_excess(flanges[i], *self._box[s])
        (la, lb, lr), (ra, rb, rr) = caps["left"], caps["right"]
        # Broad phase: bounding spheres give a lower bound per pair; exact capsule
        # distances only for pairs that may be within the margin plus NEAR_WINDOW.
        lc, rc = 0.5 * (la + lb), 0.5 * (ra + rb)
        lR = 0.5 * np.linalg.norm(lb - la, axis=1) + lr
        rR = 0.5 * np.linalg.norm(rb - ra, axis=1) + rr
        bound = np.linalg.norm(lc[:, None] - rc[None], axis=-1) - lR[:, None] - rR[None]
        near_i, near_j = np.nonzero(bound < self.config.min_distance + NEAR_WINDOW)
        if near_i.size:
            d = paired_segment_distances(la[near_i], lb[near_i], ra[near_j], rb[near_j])
            d = d - lr[near_i] - rr[near_j]
            k = int(np.argmin(d))
            i, j, dmin = int(near_i[k]), int(near_j[k]), float(d[k])
        else:
            i, j = np.unravel_index(int(np.argmin(bound)), bound.shape)
            dmin = float(bound[i, j])
        sets = self.poser.sets
        result = Assessment(excess, wrist, dmin, (sets["left"].names[i], sets["right"].names[j]))
        self._cache = (q.copy(), result)
        return result

    def _arm_backs_off(
        self,
        q_prev: NDArray[np.float64],
        q: NDArray[np.float64],
        arm: slice,
        forces: NDArray[np.float64],
        tips: NDArray[np.int_],
    ) -> bool:
        """Whether ``q``'s arm move (from ``q_prev``'s, hand as in ``q``) takes every
        overloaded pad ``tips`` away from what presses it: a non-negative displacement
        along the force acting on it (``forces`` (T, 3) [N]). A still arm does not back off.
        """
        if np.array_equal(q[arm], q_prev[arm]):
            return False
        start = q.copy()
        start[arm] = q_prev[arm]
        self.poser.pose(start)
        p0 = self.poser.site_positions()[len(SIDES) + tips]
        self.poser.pose(q)
        p1 = self.poser.site_positions()[len(SIDES) + tips]
        along = np.einsum("ij,ij->i", p1 - p0, forces) / np.linalg.norm(forces, axis=1)
        return bool(np.all(along >= 0.0))

    def check(
        self, q_prev: ArrayLike, q_new: ArrayLike, forces: ArrayLike | None
    ) -> tuple[NDArray[np.float64], list[SafetyEvent]]:
        """The targets that may be sent instead of ``q_new`` (56,) and what was rejected.

        Args:
            q_prev: the targets sent last (56,) [rad] (assumed safe to hold).
            q_new: the new targets (56,) [rad], already joint- and slew-limited.
            forces: measured fingertip forces (10, 3) [N], world frame, or None.
        """
        q_prev = np.asarray(q_prev, dtype=float)
        q = np.asarray(q_new, dtype=float).copy()
        events: list[SafetyEvent] = []
        if not self.config.enabled:
            return q, events
        if forces is not None:
            fv = np.asarray(forces, float).reshape(NUM_FINGERTIPS, 3)
            f = np.linalg.norm(fv, axis=1)
            for k, s in enumerate(SIDES):
                tips = np.arange(NUM_FINGERTIPS)[HAND_TIPS[k]]
                over = tips[f[tips] > self.config.max_fingertip_force]
                if over.size == 0:
                    continue
                peak = float(f[tips].max())
                arm, hand = ARM_SLICES[s], HAND_SLICES[s]
                # Hand joints may open (move towards the open pose), not close further.
                opening = np.abs(q[hand] - self.open_pose[hand]) <= np.abs(
                    q_prev[hand] - self.open_pose[hand]
                )
                q[hand] = np.where(opening, q[hand], q_prev[hand])
                backs_off = self._arm_backs_off(q_prev, q, arm, fv[over], over)
                if not backs_off:
                    q[arm] = q_prev[arm]
                events.append(
                    SafetyEvent(
                        "force_hold",
                        s,
                        peak,
                        f"{s} fingertip force {peak:.1f} N > "
                        f"{self.config.max_fingertip_force:.1f} N: {s} arm "
                        f"{'backing off' if backs_off else 'held'}, hand may only open",
                    )
                )
        before = self.assess(q_prev)
        now = self.assess(q)
        for s in SIDES:
            if now.wrist_excess[s] > _TOL and now.wrist_excess[s] > before.wrist_excess[s] + _TOL:
                arm = ARM_SLICES[s]
                q[arm] = q_prev[arm]
                lo, hi = self._box[s]
                events.append(
                    SafetyEvent(
                        "workspace",
                        s,
                        now.wrist_excess[s],
                        f"{s} wrist would be at {np.round(now.wrist_position[s], 3).tolist()} m, "
                        f"{now.wrist_excess[s] * 1e3:.0f} mm outside its box "
                        f"{lo.tolist()}..{hi.tolist()}: {s} arm held",
                    )
                )
        if events and any(e.kind == "workspace" for e in events):
            now = self.assess(q)
        limit = self.config.min_distance
        if now.min_distance < limit and now.min_distance < before.min_distance - _TOL:
            for s in SIDES:
                q[BRANCH_SLICES[s]] = q_prev[BRANCH_SLICES[s]]
            a, b = now.closest_pair
            events.append(
                SafetyEvent(
                    "arm_distance",
                    "both",
                    now.min_distance,
                    f"{a} and {b} would be {now.min_distance * 1e3:.0f} mm apart "
                    f"(< {limit * 1e3:.0f} mm): both sides held",
                )
            )
        self.events_total += len(events)
        return q, events
