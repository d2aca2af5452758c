"""Keyframe scripts of what the operator does: wrist poses (robot world) and hand shape.

Pure math. Between keyframes the wrist follows a minimum-jerk profile (how people move
between targets) and the orientation a slerp on the same profile; the grasp parameters
use the same profile. Before the first keyframe and after the last, the hand holds.

A script also says what the operator watches while following it: where they aim the hand
(:class:`~dexteleop.sim_operator.wrist_correction.Aim`), how they keep a held cup upright
(:class:`UprightServo`), how they notice a failed grasp and try again (:class:`GraspCheck`)
and when one hand waits for the other (:class:`Wait`).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from dexteleop.errors import ConfigError
from dexteleop.models.sharpa_wave_constants import SIDES, Side
from dexteleop.sim_operator.human_hand_model import GraspParams
from dexteleop.sim_operator.upright_servo import UprightServo
from dexteleop.sim_operator.wrist_correction import Aim
from dexteleop.spatial import matrix_to_quat, quat_slerp
from dexteleop.tracking.tracking_frame import Pose

# Wrist orientation in the robot world with the palm down and the fingers pointing
# forward (+X): wrist -Z = world +X, wrist +Y (back of hand) = world +Z.
R_WORLD_WRIST_PALM_DOWN = np.array([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def wrist_orientation(pitch: float = 0.0, yaw: float = 0.0, roll: float = 0.0) -> NDArray:
    """World quaternion (w, x, y, z) of the wrist from palm-down, fingers-forward.

    ``pitch`` > 0 tips the fingers down, ``yaw`` > 0 turns them to the left (+Y),
    ``roll`` > 0 turns the palm towards +Y (rotation about the forearm), rad.
    """
    cy, sy = np.cos(yaw), np.sin(yaw)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cr, sr = np.cos(roll), np.sin(roll)
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1.0]])
    Ry = np.array([[cp, 0, sp], [0, 1.0, 0], [-sp, 0, cp]])
    Rx = np.array([[1.0, 0, 0], [0, cr, -sr], [0, sr, cr]])  # about world X (the forearm)
    return matrix_to_quat(Rz @ Ry @ Rx @ R_WORLD_WRIST_PALM_DOWN)


@dataclass(frozen=True)
class HandKeyframe:
    """Where one hand is at time ``t`` (s from the script start)."""

    t: float
    position: tuple[float, float, float]  # wrist, robot world, m
    quat_wxyz: tuple[float, float, float, float]  # wrist, robot world
    grasp: GraspParams = field(default_factory=GraspParams)
    label: str = ""


def min_jerk(s: float) -> float:
    """Minimum-jerk time scaling of ``s`` in [0, 1]."""
    s = min(max(s, 0.0), 1.0)
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


def sample_keyframes(kfs: Sequence[HandKeyframe], t: float) -> tuple[Pose, GraspParams]:
    """Wrist pose (world) and grasp at ``t`` s along ``kfs`` (held before and after)."""
    if t <= kfs[0].t:
        k = kfs[0]
        return Pose(np.asarray(k.position, float), np.asarray(k.quat_wxyz, float)), k.grasp
    for a, b in itertools.pairwise(kfs):
        if t <= b.t:
            s = min_jerk((t - a.t) / (b.t - a.t))
            pa, pb = np.asarray(a.position, float), np.asarray(b.position, float)
            q = quat_slerp(np.asarray(a.quat_wxyz, float), np.asarray(b.quat_wxyz, float), s)
            return Pose(pa + s * (pb - pa), q), GraspParams.lerp(a.grasp, b.grasp, s)
    k = kfs[-1]
    return Pose(np.asarray(k.position, float), np.asarray(k.quat_wxyz, float)), k.grasp


@dataclass(frozen=True)
class GraspCheck:
    """How the operator sees that a grasp failed, and where they start again.

    Over the phase ``lift`` the held object must rise at least half as far as the hand's
    seen grasp centre does, once that has risen ``min_rise_m`` (the object did not come
    up with the hand); while moving towards a ``holding`` phase it must stay with the hand (its
    seen distance from the hand's grasp centre grows by less than ``max_gap_m``). If not,
    the operator opens the hand, moves it ``retreat_m`` up, and goes back to the keyframe
    labelled ``restart``, at most the operator's ``max_retries`` times, and only while the
    object is still within ``reach_m`` of where it was planned to be grasped (a ball that
    rolled off the table is not chased).

    Attributes:
        side: the hand.
        point: the object's view point.
        grasp: the hand's grasp-centre view point.
        lift: the phase in which the object should rise with the hand.
        min_rise_m: how far the hand must have risen over that phase to judge [m].
        holding: phases in which it must stay in the hand.
        max_gap_m: growth of the seen object-to-grasp distance that counts as lost [m].
        restart: the keyframe label a retry returns to.
        planned: where the script planned to grasp the object, world [m].
        reach_m: farthest seen distance from ``planned`` worth a retry [m].
        retreat_m: how far the opened hand first moves up [m].
    """

    side: Side
    point: str
    grasp: str
    lift: str
    min_rise_m: float
    holding: tuple[str, ...]
    max_gap_m: float
    restart: str
    planned: tuple[float, float, float]
    reach_m: float = 0.08
    retreat_m: float = 0.06

    def __post_init__(self) -> None:
        if not (self.min_rise_m > 0 and self.max_gap_m > 0 and self.retreat_m >= 0):
            raise ConfigError(
                f"GraspCheck min_rise_m={self.min_rise_m!r}, max_gap_m={self.max_gap_m!r}, "
                f"retreat_m={self.retreat_m!r}; expected > 0, > 0 and >= 0 m"
            )


@dataclass(frozen=True)
class Wait:
    """Hand ``side`` does not start towards its keyframe ``before`` until hand ``other``
    has completed its keyframe ``until`` (a retry of one hand delays the other)."""

    side: Side
    before: str
    other: Side
    until: str


@dataclass(frozen=True)
class Settle:
    """Hand ``side`` does not start towards its keyframe ``before`` until the seen
    ``point`` of its robot hand has come to rest, at most ``max_wait_s``.

    Move and wait: with a delayed remote hand, operators make a move, wait until they see
    it finished, then make the next (Ferrell, "Remote manipulation with transmission
    delay", IEEE Trans. Human Factors in Electronics HFE-6:24-32, 1965). The robot arm
    trails the operator's hand by a few tenths of a second on a fast move; starting the
    next phase (or a correction) while it still moves aims at where it was.

    Attributes:
        side: the hand.
        before: the phase that waits.
        point: the view point watched (the hand's grasp centre, the carried spoon's tip).
        max_wait_s: longest wait [s].
    """

    side: Side
    before: str
    point: str
    max_wait_s: float = 2.0


@dataclass(frozen=True)
class OperatorScript:
    """Keyframes per hand (a hand without keyframes is not tracked) and what is watched.

    Attributes:
        hands: keyframes per side, strictly increasing in time.
        name: a label for logs.
        over_closure_scale: factor on the operator's ``over_closure`` for this task: how
            hard people squeeze without feedback depends on the task (the paper's
            no-residual thumb force is 31.6 N on Ball Assembly, 15.6 N on Stir in Cup);
            ``over_closure`` is calibrated on Ball Assembly (scale 1).
        aims: where the operator aims each hand in which phases (operator vision).
        upright_servo: optional: the operator keeps a held cup upright from its seen tilt.
        checks: how a failed grasp is seen and retried.
        waits: when one hand waits for the other.
        settles: where a hand waits for its robot hand to come to rest.
        sphere_thumb: where this task's fingertip-sphere grasp puts the operator's thumb
            tip (:class:`~dexteleop.sim_operator.human_hand_model.HumanHandModel`), m: a hand
            shape the operator learns by watching the robot hand; the model's default if
            ``None``.
    """

    hands: dict[Side, Sequence[HandKeyframe]]
    name: str = "script"
    over_closure_scale: float = 1.0
    aims: tuple[tuple[Side, Aim], ...] = ()
    upright_servo: UprightServo | None = None
    checks: tuple[GraspCheck, ...] = ()
    waits: tuple[Wait, ...] = ()
    settles: tuple[Settle, ...] = ()
    sphere_thumb: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        for side, kfs in self.hands.items():
            if side not in SIDES:
                raise ConfigError(f"script hand {side!r}; expected 'left' or 'right'")
            ts = [k.t for k in kfs]
            if any(b <= a for a, b in itertools.pairwise(ts)):
                raise ConfigError(f"{side} keyframe times {ts} are not strictly increasing")
        for rule in (*self.checks, *self.waits, *self.settles):
            labels = {k.label for k in self.hands.get(rule.side, ())}
            wanted = (
                (rule.lift, rule.restart, *rule.holding)
                if isinstance(rule, GraspCheck)
                else (rule.before,)
            )
            missing = [w for w in wanted if w not in labels]
            if missing:
                raise ConfigError(
                    f"{type(rule).__name__} names {rule.side} phases {missing} that the "
                    f"script does not have; it has {sorted(labels)}"
                )

    @property
    def duration(self) -> float:
        """Time of the last keyframe of any hand, s (without retries or waits)."""
        return max((k[-1].t for k in self.hands.values() if k), default=0.0)

    def sample(self, side: Side, t: float) -> tuple[Pose, GraspParams] | None:
        """Wrist pose (world) and grasp of ``side`` at ``t`` s; ``None`` if not scripted."""
        kfs = self.hands.get(side)
        if not kfs:
            return None
        return sample_keyframes(kfs, t)

    def label_at(self, side: Side, t: float) -> str:
        """The label of the keyframe being moved towards at ``t`` (phase name)."""
        for k in self.hands.get(side, ()):
            if t <= k.t:
                return k.label
        return "done"
