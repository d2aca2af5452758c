"""Operator scripts for the simulated tasks, built from object poses in the robot world.

Like a person looking at the table, the scripts only use where the objects start (and
where they should go); they never read the simulator. Positions are in the robot world
(Z up, X forward, Y left), m; times in s.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from dexteleop.collector.retarget.hand_retargeter import DEFAULT_HAND_SCALE
from dexteleop.collector.tracking.hand_joints import PALM
from dexteleop.collector.tracking.scripted.human_hand_model import GraspParams, HumanHandModel
from dexteleop.collector.tracking.scripted.operator_script import (
    HandKeyframe,
    OperatorScript,
    wrist_orientation,
)
from dexteleop.errors import ConfigError
from dexteleop.robots.models.sharpa_wave_constants import Side
from dexteleop.spatial import quat_to_matrix

# Ball grasp: wrist pitch [rad], how much lower the hand goes than the robot's tip-frame
# midpoint on the ball centre [m], and the closure added past first contact [closure units].
_BALL_GRASP_PITCH = 0.5
_SEAT_DEPTH = 0.025
_SQUEEZE = 0.0
OPEN = GraspParams(0.0, 0.0, 0.0)
PRESHAPE = GraspParams(1.0, 0.0, 0.0)
# A finger pad's half thickness: the palm surface lies this far below the palm joint, m.
_PAD = 0.012


def rest_position(side: Side) -> tuple[float, float, float]:
    """Wrist rest position of an idle hand: low, in front of its own shoulder, m."""
    return (0.05, 0.28 if side == "left" else -0.28, 0.95)


def _vec(p: object, name: str) -> NDArray[np.float64]:
    a = np.asarray(p, dtype=float)
    if a.shape != (3,) or not np.isfinite(a).all():
        raise ConfigError(f"{name} is {p!r}; expected 3 finite numbers (robot world, m)")
    return a


def _wrist_for(
    model: HumanHandModel,
    side: Side,
    grasp: GraspParams,
    point_local: str,
    target: NDArray,
    quat: NDArray,
) -> tuple[float, float, float]:
    """Wrist position that puts a hand point (``"palm"`` or ``"pinch"``) at ``target``."""
    P, _, _ = model.compute_joints(grasp, side)
    local = P[PALM] if point_local == "palm" else 0.5 * (P[5] + P[10])
    w = target - quat_to_matrix(quat) @ local
    return (float(w[0]), float(w[1]), float(w[2]))


def sphere_grasp(
    model: HumanHandModel, side: Side, radius: float, pad: float = 0.005
) -> tuple[float, NDArray[np.float64]]:
    """Closure at which a fingertip-sphere grasp first touches a ball of ``radius`` m, and
    the ball centre at that closure in the wrist frame, m.

    The ball touches when the thumb tip to index/middle tip midpoint distance equals the
    ball's diameter plus a pad thickness ``pad`` m on each side; the centre is the
    midpoint of the two.
    """
    for c in np.linspace(0.0, 1.0, 201):
        tips = model.fingertips(GraspParams(1.0, float(c), 0.0, 1.0), side)
        fingers = 0.5 * (tips[1] + tips[2])
        if np.linalg.norm(tips[0] - fingers) <= 2.0 * (radius + pad):
            return float(c), 0.5 * (tips[0] + fingers)
    raise ConfigError(f"a ball of radius {radius!r} m is too small for a fingertip grasp")


def _kf(t: float, pos, quat, grasp: GraspParams, label: str) -> HandKeyframe:
    return HandKeyframe(
        t, tuple(float(x) for x in pos), tuple(float(x) for x in quat), grasp, label
    )


def _idle(side: Side, t_end: float) -> list[HandKeyframe]:
    q = wrist_orientation(pitch=0.3)
    return [
        _kf(0.0, rest_position(side), q, OPEN, "idle"),
        _kf(max(t_end, 0.1), rest_position(side), q, OPEN, "idle"),
    ]


def ball_assembly_script(
    ball_position: NDArray | tuple[float, float, float],
    ball_radius: float,
    holder_position: NDArray | tuple[float, float, float],
    side: Side = "right",
    robot_hand_scale: float = DEFAULT_HAND_SCALE,
    lift_height: float = 0.10,
    speed: float = 1.0,
) -> OperatorScript:
    """Pick a ball from the table and place it on a holder with one hand.

    Phases: reach, pre-shape, close, lift, transport, place, release (then retreat).
    The hand approaches from above, palm down with the fingers tipped down, its
    fingertip-sphere grasp opened around the ball, and closes thumb against fingers.
    The wrist is planned so that the *robot* hand's grasp centre lands on the ball, and
    the closure is the one at which the robot's fingertips touch it (plus a small
    squeeze; the operator's over-closure adds more).

    Args:
        ball_position: ball centre at start, m.
        ball_radius: m.
        holder_position: where the ball's centre rests once placed, m.
        side: the hand that does the task; the other one idles.
        robot_hand_scale: robot hand size relative to the operator's hand (the
            retargeter's hand scale).
        lift_height: how far the ball is raised above its start, m.
        speed: >1 moves faster (all phase durations divided by it).
    """
    ball = _vec(ball_position, "ball_position")
    holder = _vec(holder_position, "holder_position")
    if side not in ("left", "right"):
        raise ConfigError(f"side is {side!r}; expected 'left' or 'right'")
    if not speed > 0:
        raise ConfigError(f"speed is {speed!r}; expected > 0")
    # Plan the robot's hand, not the operator's: the retargeter reproduces the human
    # hand's wrist-to-tip vectors scaled by the robot / operator size ratio, so the
    # robot hand is the hand model at that scale, rooted at the same wrist pose.
    robot = HumanHandModel(robot_hand_scale)
    contact, centre = sphere_grasp(robot, side, ball_radius)
    grasp = GraspParams(1.0, contact + _SQUEEZE, 0.0, 1.0)
    pre = GraspParams(1.0, 0.0, 0.0, 1.0)  # open aperture: ~1 cm clearance per side
    # Fingers tipped down so the forearm clears the table with the ball under the fingers.
    q = wrist_orientation(pitch=_BALL_GRASP_PITCH)
    R = quat_to_matrix(q)

    def at(c: NDArray, g: GraspParams) -> tuple[float, float, float]:
        """Wrist position putting the robot grasp centre at ``c`` (world, m), the hand
        lowered by the seat depth: the pads lie proximal of the tip frames, so this way
        the fingers wrap past the ball's equator instead of pressing on its top."""
        w = c - R @ centre - np.array([0.0, 0.0, _SEAT_DEPTH])
        return (float(w[0]), float(w[1]), float(w[2]))

    up = np.array([0.0, 0.0, lift_height])
    lift = ball + up
    over_holder = holder + np.array([0.0, 0.0, max(lift[2] - holder[2], 0.05)])
    d = 1.0 / speed
    rest_q = wrist_orientation(pitch=0.3)
    steps = [
        (0.0, rest_position(side), rest_q, OPEN, "start"),
        (1.0, rest_position(side), rest_q, OPEN, "start"),
        (2.5, at(ball + up, pre), q, pre, "reach"),
        (3.3, at(ball + 0.4 * up, pre), q, pre, "pre-shape"),
        (4.1, at(ball, pre), q, pre, "descend"),
        (4.8, at(ball, grasp), q, grasp, "close"),
        (5.1, at(ball, grasp), q, grasp, "hold"),
        (6.1, at(lift, grasp), q, grasp, "lift"),
        (7.8, at(over_holder, grasp), q, grasp, "transport"),
        (8.8, at(holder, grasp), q, grasp, "place"),
        (9.5, at(holder, pre), q, pre, "release"),
        (10.4, at(holder + up, pre), q, pre, "retreat"),
        (11.8, rest_position(side), rest_q, OPEN, "rest"),
    ]
    kfs = [_kf(t * d, p, qq, g, lab) for t, p, qq, g, lab in steps]
    other: Side = "left" if side == "right" else "right"
    return OperatorScript({side: kfs, other: _idle(other, kfs[-1].t)}, "ball_assembly")


def stir_in_cup_script(
    cup_position: NDArray | tuple[float, float, float],
    spoon_position: NDArray | tuple[float, float, float],
    cup_radius: float = 0.04,
    cup_height: float = 0.10,
    loops: int = 3,
    loop_radius: float = 0.02,
    hand_scale: float = 1.0,
    speed: float = 1.0,
) -> OperatorScript:
    """Bimanual stirring: the left hand holds the cup, the right hand stirs with a spoon.

    Args:
        cup_position: centre of the cup's base on the table, m.
        spoon_position: the spoon handle's grasp point (where thumb and index pinch), m.
        cup_radius, cup_height: cup size, m.
        loops: number of stirring circles.
        loop_radius: radius of the stirring circle at the grasp point, m.
    """
    cup = _vec(cup_position, "cup_position")
    spoon = _vec(spoon_position, "spoon_position")
    if not (isinstance(loops, int) and loops >= 1):
        raise ConfigError(f"loops is {loops!r}; expected an integer >= 1")
    if not speed > 0:
        raise ConfigError(f"speed is {speed!r}; expected > 0")
    model = HumanHandModel(hand_scale)
    d = 1.0 / speed

    # Left hand: side grasp of the cup from its left (+Y), palm turned towards -Y.
    ql = wrist_orientation(roll=-np.pi / 2)
    cup_grip = GraspParams(1.0, model.closure_for_ball(min(max(cup_radius, 0.02), 0.08)), 0.0)
    side_pt = cup + np.array([0.0, cup_radius + _PAD, 0.5 * cup_height])
    away = np.array([0.0, 0.08, 0.05])
    L = lambda pt, g: _wrist_for(model, "left", g, "palm", pt, ql)  # noqa: E731
    rest_q = wrist_orientation(pitch=0.3)

    # Right hand: precision pinch of the spoon handle from above.
    qr = wrist_orientation(pitch=0.5)
    pinch = GraspParams(0.3, 0.2, 1.0)
    pre_pinch = GraspParams(0.3, 0.0, 0.3)
    R = lambda pt, g: _wrist_for(model, "right", g, "pinch", pt, qr)  # noqa: E731
    up = np.array([0.0, 0.0, 0.12])
    # Grasp point height over the cup while stirring: spoon bowl inside the cup.
    stir_c = cup + np.array([0.0, 0.0, cup_height + 0.06])

    left = [
        _kf(0.0, rest_position("left"), rest_q, OPEN, "start"),
        _kf(0.8 * d, rest_position("left"), rest_q, OPEN, "start"),
        _kf(2.2 * d, L(side_pt + away, PRESHAPE), ql, PRESHAPE, "reach cup"),
        _kf(3.0 * d, L(side_pt, PRESHAPE), ql, PRESHAPE, "pre-shape"),
        _kf(3.7 * d, L(side_pt, cup_grip), ql, cup_grip, "close"),
    ]
    right = [
        _kf(0.0, rest_position("right"), rest_q, OPEN, "start"),
        _kf(2.0 * d, rest_position("right"), rest_q, OPEN, "start"),
        _kf(3.5 * d, R(spoon + up, pre_pinch), qr, pre_pinch, "reach spoon"),
        _kf(4.3 * d, R(spoon, pre_pinch), qr, pre_pinch, "pre-shape"),
        _kf(4.9 * d, R(spoon, pinch), qr, pinch, "pinch"),
        _kf(5.8 * d, R(spoon + up, pinch), qr, pinch, "lift"),
        _kf(7.3 * d, R(stir_c + np.array([0, 0, 0.06]), pinch), qr, pinch, "transport"),
        _kf(8.1 * d, R(stir_c + np.array([loop_radius, 0, 0]), pinch), qr, pinch, "dip"),
    ]
    t = 8.1 * d
    per_loop, n_pts = 1.2 * d, 8
    for _ in range(loops):
        for j in range(1, n_pts + 1):
            a = 2 * np.pi * j / n_pts
            pt = stir_c + loop_radius * np.array([np.cos(a), np.sin(a), 0.0])
            t += per_loop / n_pts
            right.append(_kf(t, R(pt, pinch), qr, pinch, "stir"))
    right += [
        _kf(t + 0.8 * d, R(stir_c + np.array([0, 0, 0.08]), pinch), qr, pinch, "lift out"),
        _kf(t + 2.3 * d, R(spoon + up, pinch), qr, pinch, "return"),
        _kf(t + 3.1 * d, R(spoon, pinch), qr, pinch, "place"),
        _kf(t + 3.6 * d, R(spoon, pre_pinch), qr, pre_pinch, "release"),
        _kf(t + 4.3 * d, R(spoon + up, OPEN), qr, OPEN, "retreat"),
        _kf(t + 5.5 * d, rest_position("right"), rest_q, OPEN, "rest"),
    ]
    t_end = right[-1].t
    left += [
        _kf(t + 3.6 * d, L(side_pt, cup_grip), ql, cup_grip, "hold"),
        _kf(t + 4.2 * d, L(side_pt, PRESHAPE), ql, PRESHAPE, "release"),
        _kf(t + 5.0 * d, L(side_pt + away, OPEN), ql, OPEN, "retreat"),
        _kf(t_end, rest_position("left"), rest_q, OPEN, "rest"),
    ]
    return OperatorScript({"left": left, "right": right}, "stir_in_cup")
