"""Operator scripts for the simulated tasks, built from object poses in the robot world.

Like a person looking at the table, the scripts only use where the objects start (and
where they should go); they never read the simulator. Positions are in the robot world
(Z up, X forward, Y left), m; times in s.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from dexteleop.collector.retarget.hand_retargeter import DEFAULT_HAND_SCALE
from dexteleop.collector.tracking.scripted.human_hand_model import GraspParams, HumanHandModel
from dexteleop.collector.tracking.scripted.operator_script import (
    HandKeyframe,
    OperatorScript,
    wrist_orientation,
)
from dexteleop.collector.tracking.scripted.robot_hand_preview import (
    PAD_RADIUS,
    RobotHandPreview,
)
from dexteleop.errors import ConfigError
from dexteleop.robots.models.sharpa_wave_constants import Side
from dexteleop.spatial import matrix_to_quat, quat_to_matrix

# Ball grasp: wrist pitch [rad], how much lower the hand goes than the robot's pad
# midpoint on the ball centre [m], and the closure added past first contact [closure units].
# A fingertip (precision) grasp, as the paper's residual assumes (it senses and corrects the
# fingertip pads only): the robot's pads meet the ball at its equator. The former
# hand-model plan lowered the hand 2.5 cm so that the fingers wrapped past the equator; the
# over-closing operator then caged the ball in phalanges and palm, which no pad senses
# (about half of the grip force, none method), and the planned grasp centre missed the
# robot's pads by 2-4 cm, so the ball was carried off-centre and placed beside the socket.
_BALL_GRASP_PITCH = 0.5
_SEAT_DEPTH = 0.0
_SQUEEZE = 0.0
# Release over the socket: the fingers extend (pre-shape 0.5, closure 0: ~3 cm clear of the
# ball) while the thumb, which cannot open wider than its grasp pose in this hand shape,
# is drawn off the ball by moving the wrist _RELEASE_DRAW [m] horizontally from the fingers
# towards the thumb's side; then the operator waits _RELEASE_WAIT [s] before lifting. Opening
# to the flat hand instead swings the thumb into the ball and jams it against the
# phalanges, and lifting at once carried the ball, stuck to the thumb pad, out again.
_RELEASE_SHAPE = GraspParams(0.5, 0.0, 0.0, 1.0)
_RELEASE_DRAW = 0.018
_RELEASE_WAIT = 0.6
# Where the operator aims the hand over the socket, relative to the plan, world [m]: the
# robot carries the ball off its planned grasp centre (the thumb, the strongest pad, pushes
# it towards the fingers while closing, and the arm sags under way), about 5 cm towards -x
# and 3.6 cm towards +y at the place keyframe (operator seed 100 at the calibrated
# over-closure, nominal physics, the same with force_tracking and dexteleop), more than the
# socket's 2.4 cm radius. An operator who watches the ball (not the wrist) aims the ball at
# the socket; this constant is that practised correction, measured on a development seed
# and frozen.
_PLACE_CORRECTION = (0.05, -0.036, 0.0)
# Height of the retreat over the socket [m], so the fingers clear the placed ball.
_RETREAT_HEIGHT = 0.15
OPEN = GraspParams(0.0, 0.0, 0.0)
# Stir in Cup. Left hand: wrist pitch [rad] (fingers tipped a little down so the forearm
# clears the table), pre-shape [0-1], closure added past the robot pads' first touch of the
# cup [closure units] (the servos then press into the wall), the grasp centre's height
# on the cup [share of the cup height] (below the rim, above the table for the little
# finger), and how high above the rim the open hand comes in [m]. Right hand: how far the
# spoon is pulled up its axis to clear the stand [m], the tip's height over the cup's
# base while stirring [m], and how far on the palm side of the pinch the handle is when
# the open hand arrives [m].
_CUP_GRASP_PITCH = 0.25
_CUP_PRESHAPE = 0.3
_CUP_SQUEEZE = 0.1
_CUP_GRIP_HEIGHT = 0.6
_CUP_ABOVE_RIM = 0.05
_SPOON_PULL = 0.12
_STIR_TIP_HEIGHT = 0.04
_PINCH_APPROACH = 0.04
# How far the handle is turned from the hand's lateral axis towards the wrist [rad].
_PINCH_TILT = 0.6
# Pinch keyframes while closing: the wrist keeps the handle between the thumb and index
# pads at each, as an operator watching the robot hand would.
_PINCH_STEPS = 4
# Closure of the middle, ring and little fingers in the pinch [closure units] (the pinch
# thumb and index do not depend on it) and the ring/little share of it: curled, the middle
# finger props the handle against the swing about the pads (0.3 keeps the spoon within
# ~0.05 rad of vertical through the transport; >= 0.5 knocks it in its stand).
_PINCH_CURL = 0.0
_PINCH_RING_LITTLE = 1.0
# World offset of the left grasp centre from the cup axis [m]: +0.01 in Y (away from the
# palm) cuts the cup's drift on closing from ~3 cm to ~0.5 cm (seed 0), but with the
# 0.03 m lift the cup then sits on the table too often for stage 1.
_CUP_GRIP_SHIFT = (0.0, 0.0, 0.0)
# The operator's over-closure on Stir in Cup relative to Ball Assembly's (where
# ``OperatorImperfections.over_closure`` is calibrated); see ``OperatorScript``. Calibrated
# like Ball Assembly's (``benchmarks/calibrate_operator.py --task stir_in_cup``, method
# ``none``, operator seeds 100-102): the cup hand's thumb gave 5.6, 3.6, 6.6 and
# 17.6 +- 8.3 N at 0, 0.15, 0.4 and 0.8 closure units against the paper's 15.6 +- 6.6 N,
# so 0.8 would match (the spoon hand's pinch, 3.0 N, does not depend on it). Not adopted:
# this script's cup grasp is not yet one a competent operator would make, and under 0.8 it
# loses the cup with every method (seed 0, ``dexteleop``: stage 1 fails, the cup drops),
# so the previous 0.15 closure units are kept until the grasp is fixed.
# (Kept at 0.15 closure units absolute when Ball Assembly's calibrated default moved
# from 1.5 to 4.0.)
STIR_OVER_CLOSURE_SCALE = 0.15 / 4.0


def rest_position(side: Side) -> tuple[float, float, float]:
    """Wrist rest position of an idle hand: low, in front of its own shoulder, m."""
    return (0.05, 0.28 if side == "left" else -0.28, 0.95)


def _vec(p: object, name: str) -> NDArray[np.float64]:
    a = np.asarray(p, dtype=float)
    if a.shape != (3,) or not np.isfinite(a).all():
        raise ConfigError(f"{name} is {p!r}; expected 3 finite numbers (robot world, m)")
    return a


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


def robot_sphere_grasp(
    preview: RobotHandPreview, radius: float, shape: GraspParams, steps: int = 12
) -> tuple[float, NDArray[np.float64]]:
    """Closure at which the *robot* thumb pad and the index/middle pad midpoint are a ball
    of ``radius`` m apart (pad capsules' radius on each side), and their midpoint (the ball
    centre) in the wrist frame, m.

    Uses the pads the retargeter produces (:class:`RobotHandPreview`); their separation
    shrinks with the closure, so the closure is found by bisection (``steps`` halvings).
    """

    def gap(c: float) -> tuple[float, NDArray[np.float64]]:
        P = preview.pads(shape.with_closure(c))
        fingers = 0.5 * (P[1] + P[2])
        return float(np.linalg.norm(fingers - P[0])), 0.5 * (P[0] + fingers)

    target = 2.0 * (radius + PAD_RADIUS)
    if gap(0.0)[0] < target:
        raise ConfigError(f"a ball of radius {radius!r} m does not fit the open robot hand")
    if gap(1.0)[0] > target:
        raise ConfigError(f"a ball of radius {radius!r} m is too small for a fingertip grasp")
    lo, hi = 0.0, 1.0
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if gap(mid)[0] > target else (lo, mid)
    return hi, gap(hi)[1]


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
    The wrist is planned so that the *robot* hand's pads (:class:`RobotHandPreview`, as an
    operator watching the robot learns) meet the ball at its equator, a fingertip grasp,
    and the closure is the one at which they touch it (the operator's over-closure adds
    more). At the socket the fingers extend, the thumb is drawn off the ball, and the hand
    waits before it retreats.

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
    pre = GraspParams(1.0, 0.0, 0.0, 1.0)  # open aperture: ~1 cm clearance per side
    preview = RobotHandPreview(side, robot_hand_scale=robot_hand_scale)
    contact, centre = robot_sphere_grasp(preview, ball_radius, pre)
    grasp = GraspParams(1.0, contact + _SQUEEZE, 0.0, 1.0)
    # Fingers tipped down so the forearm clears the table with the ball under the fingers.
    q = wrist_orientation(pitch=_BALL_GRASP_PITCH)
    R = quat_to_matrix(q)
    pads = preview.pads(grasp)
    # Away from the thumb's side: the thumb pad leaves the ball, the extended fingers
    # (~3 cm clear) come no nearer than ~1 cm.
    draw = R @ (pads[0] - 0.5 * (pads[1] + pads[2]))
    draw[2] = 0.0
    draw *= _RELEASE_DRAW / np.linalg.norm(draw)
    wide = _RELEASE_SHAPE

    def at(c: NDArray, g: GraspParams) -> tuple[float, float, float]:
        """Wrist position putting the robot grasp centre at ``c`` (world, m), the hand
        lowered by the seat depth: the pads lie proximal of the tip frames, so this way
        the fingers wrap past the ball's equator instead of pressing on its top."""
        w = c - R @ centre - np.array([0.0, 0.0, _SEAT_DEPTH])
        return (float(w[0]), float(w[1]), float(w[2]))

    up = np.array([0.0, 0.0, lift_height])
    lift = ball + up
    aim = holder + np.asarray(_PLACE_CORRECTION)
    over_holder = aim + np.array([0.0, 0.0, max(lift[2] - holder[2], 0.05)])
    retreat = aim + np.array([0.0, 0.0, _RETREAT_HEIGHT])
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
        (8.8, at(aim, grasp), q, grasp, "place"),
        (9.5, at(aim + draw, wide), q, wide, "release"),
        (9.5 + _RELEASE_WAIT, at(aim + draw, wide), q, wide, "wait"),
        (10.4 + _RELEASE_WAIT, at(retreat + draw, wide), q, wide, "retreat"),
        (11.8 + _RELEASE_WAIT, rest_position(side), rest_q, OPEN, "rest"),
    ]
    kfs = [_kf(t * d, p, qq, g, lab) for t, p, qq, g, lab in steps]
    other: Side = "left" if side == "right" else "right"
    return OperatorScript({side: kfs, other: _idle(other, kfs[-1].t)}, "ball_assembly")


def robot_cylinder_grasp(
    preview: RobotHandPreview,
    R_world_wrist: NDArray,
    radius: float,
    shape: GraspParams,
) -> tuple[float, NDArray[np.float64]]:
    """Closure at which the *robot* thumb pad and index/middle pads, opposed across an
    upright cylinder (a cup), first touch a wall of ``radius`` m, and the axis point
    midway between them in the wrist frame, m.

    Uses the robot pads the retargeter produces (:class:`RobotHandPreview`), since the
    robot's pads sit elsewhere than the human fingertips; only their separation across
    the world vertical counts, with the pad capsules' radius on each side.
    """
    z = np.array([0.0, 0.0, 1.0])
    for c in np.linspace(0.0, 1.0, 101):
        P = preview.pads(shape.with_closure(float(c)))
        fingers = 0.5 * (P[1] + P[2])
        gap = R_world_wrist @ (fingers - P[0])
        if np.linalg.norm(gap - z * (gap @ z)) <= 2.0 * (radius + PAD_RADIUS):
            return float(c), 0.5 * (P[0] + fingers)
    raise ConfigError(f"a cylinder of radius {radius!r} m is too thin for a fingertip grasp")


def frame_from_axes(
    a_local: NDArray, b_local: NDArray, a_world: NDArray, b_world: NDArray
) -> NDArray:
    """Rotation taking ``a_local`` to ``a_world`` and ``b_local`` (made orthogonal to
    ``a_local``) towards ``b_world`` (made orthogonal to ``a_world``)."""

    def triad(a: NDArray, b: NDArray) -> NDArray:
        a = np.asarray(a, float) / np.linalg.norm(a)
        b = np.asarray(b, float) - a * (np.asarray(b, float) @ a)
        if np.linalg.norm(b) < 1e-6:
            raise ConfigError(f"directions {a!r} and {b!r} are parallel")
        b = b / np.linalg.norm(b)
        return np.column_stack([a, b, np.cross(a, b)])

    return triad(a_world, b_world) @ triad(a_local, b_local).T


def robot_pinch(preview: RobotHandPreview, grasp: GraspParams) -> tuple[NDArray, NDArray]:
    """Midpoint of the robot thumb and index pads at ``grasp`` (reached by closing from the
    open hand) and the unit thumb-to-index direction, wrist frame."""
    P = preview.pads(grasp)
    d = P[1] - P[0]
    return 0.5 * (P[0] + P[1]), d / np.linalg.norm(d)


def stir_in_cup_script(
    cup_position: NDArray | tuple[float, float, float],
    spoon_grasp_position: NDArray | tuple[float, float, float],
    spoon_tip_position: NDArray | tuple[float, float, float],
    cup_radius: float = 0.04,
    cup_height: float = 0.12,
    loops: int = 4,
    loop_radius: float = 0.015,
    robot_hand_scale: float = DEFAULT_HAND_SCALE,
    lift_height: float = 0.03,
    speed: float = 1.0,
) -> OperatorScript:
    """Bimanual stirring: the left hand lifts and holds the cup, the right hand stirs.

    Left hand: palm facing the cup from its left (+Y), fingers forward; a fingertip grasp
    with the thumb behind the cup and the index/middle tips in front of it, at the height
    that keeps the little finger clear of the table and the index below the rim; then the
    cup is lifted ``lift_height`` and held there while the right hand stirs.

    Right hand: a thumb-index pinch of the spoon handle with the fingers pointing down the
    handle and the palm facing forward (+X); the spoon is pulled up out of its stand,
    carried over the cup, dipped until its tip is near the cup's floor and circled
    ``loops`` times about the cup's axis, then lifted out and put back.

    Like :func:`ball_assembly_script` this plans the *robot* hand (the hand model at the
    retargeter's ``robot_hand_scale``) rooted at the commanded wrist pose.

    Args:
        cup_position: centre of the cup's base on the table, m.
        spoon_grasp_position: the handle's pinch point (near its top), m.
        spoon_tip_position: the spoon's bowl centre, m; with the pinch point it gives the
            spoon's axis, which the spoon keeps in the hand.
        cup_radius, cup_height: cup size, m.
        loops: stirring circles (one more than a detector asks for absorbs the tip lag).
        loop_radius: radius of the tip's circle about the cup axis, m.
        robot_hand_scale: robot hand size relative to the operator's hand.
        lift_height: how far the cup is lifted off the table, m.
        speed: >1 moves faster (all phase durations divided by it).
    """
    cup = _vec(cup_position, "cup_position")
    spoon = _vec(spoon_grasp_position, "spoon_grasp_position")
    tip = _vec(spoon_tip_position, "spoon_tip_position")
    if not (isinstance(loops, int) and loops >= 1):
        raise ConfigError(f"loops is {loops!r}; expected an integer >= 1")
    if not speed > 0:
        raise ConfigError(f"speed is {speed!r}; expected > 0")
    if not 0.0 < loop_radius < cup_radius:
        raise ConfigError(f"loop_radius is {loop_radius!r} m; expected in (0, {cup_radius})")
    d = 1.0 / speed
    rest_q = wrist_orientation(pitch=0.3)

    # -- left hand: cup ------------------------------------------------------------------
    # Palm towards -Y, thumb up, fingers forward and tipped a little down: the thumb pad
    # presses the cup's back (-X), the index and middle pads its front (+X), the ring and
    # little fingers stay straight (curled, they would dig into the cup's near side and
    # push it away with nothing opposing them).
    ql = wrist_orientation(pitch=_CUP_GRASP_PITCH, roll=-np.pi / 2)
    Rl = quat_to_matrix(ql)
    left = RobotHandPreview("left", robot_hand_scale=robot_hand_scale)
    cup_open = GraspParams(_CUP_PRESHAPE, 0.0, 0.0, 1.0, ring_little=0.0)
    contact, centre = robot_cylinder_grasp(left, Rl, cup_radius, cup_open)
    cup_grip = cup_open.with_closure(contact + _CUP_SQUEEZE)
    grip = cup + np.array([0.0, 0.0, _CUP_GRIP_HEIGHT * cup_height])

    def L(c: NDArray) -> tuple[float, float, float]:
        """Wrist putting the robot grasp centre on the cup axis point ``c`` (world, m)."""
        w = c + np.asarray(_CUP_GRIP_SHIFT) - Rl @ centre
        return (float(w[0]), float(w[1]), float(w[2]))

    # The open hand comes down over the cup (its pads clear the wall all round), then
    # closes where it is.
    above = grip + np.array([0.0, 0.0, cup_height * (1 - _CUP_GRIP_HEIGHT) + _CUP_ABOVE_RIM])
    side_off = np.array([0.0, 0.10, 0.0])
    lifted = grip + np.array([0.0, 0.0, lift_height])

    # -- right hand: spoon ---------------------------------------------------------------
    axis = spoon - tip
    tip_to_grasp = float(np.linalg.norm(axis))
    if tip_to_grasp < 0.03:
        raise ConfigError("spoon grasp and tip positions coincide; expected the handle top")
    axis = axis / tip_to_grasp
    # Handshake posture: fingers forward, thumb up, the handle upright in front of the
    # palm across the hand (along the wrist's -X, index side up), so the thumb and index
    # pads squeeze it from its two sides while the other fingers, straight, stay clear.
    right = RobotHandPreview("right", robot_hand_scale=robot_hand_scale)
    pre_pinch = GraspParams(0.3, 0.0, 0.3)
    pinch = GraspParams(0.3, _PINCH_CURL, 1.0, ring_little=_PINCH_RING_LITTLE)
    mid, u = robot_pinch(right, pinch)
    # The handle runs across the thumb-index line, turned from the hand's lateral axis
    # towards the wrist so the fingers tip down and the wrist and forearm stay clear of
    # the table and the stand.
    lateral = np.array([-1.0, 0.0, 0.0])
    lateral = lateral - u * (lateral @ u)
    lateral /= np.linalg.norm(lateral)
    n = np.cross(lateral, u)
    n = n if n[2] > 0 else -n
    a_local = np.cos(_PINCH_TILT) * lateral + np.sin(_PINCH_TILT) * n
    Rr = frame_from_axes(a_local, np.array([0.0, 0.0, -1.0]), axis, np.array([1.0, 0.0, 0.0]))
    qr = matrix_to_quat(Rr)
    # While closing, each keyframe keeps the handle on the midpoint of the current pads.
    closing = [
        GraspParams.lerp(pre_pinch, pinch, k / _PINCH_STEPS) for k in range(_PINCH_STEPS + 1)
    ]
    mids = [right.pads(g)[:2].mean(axis=0) for g in closing[:-1]] + [mid]
    # The open hand arrives with the handle on the palm side of the pads, out of the
    # thumb-index gap's mouth, then slides onto it.
    mouth = np.cross(a_local / np.linalg.norm(a_local), u)
    mouth = mouth if mouth[1] < 0 else -mouth  # palmar (-Y)

    def R(g: NDArray, m: NDArray = mid) -> tuple[float, float, float]:
        """Wrist putting the pinch point ``m`` (wrist frame) at spoon point ``g`` (world, m)."""
        w = g - Rr @ m
        return (float(w[0]), float(w[1]), float(w[2]))

    out = axis * _SPOON_PULL  # clears the stand with the bowl
    # Grasp point positions that put the tip at a height over the (lifted) cup's floor.
    cup_axis = cup + np.array([0.0, 0.0, lift_height])
    tip_at = lambda p: p + axis * tip_to_grasp  # noqa: E731
    over_cup = tip_at(cup_axis + np.array([0.0, 0.0, cup_height + 0.03]))
    stir_c = cup_axis + np.array([0.0, 0.0, _STIR_TIP_HEIGHT])
    outside = mids[0] + _PINCH_APPROACH * mouth

    left_steps = [
        (0.0, rest_position("left"), rest_q, OPEN, "start"),
        (0.8, rest_position("left"), rest_q, OPEN, "start"),
        (2.2, L(above + side_off), ql, cup_open, "reach cup"),
        (3.0, L(above), ql, cup_open, "approach"),
        (3.7, L(grip), ql, cup_open, "descend"),
        (4.4, L(grip), ql, cup_grip, "close"),
        (4.7, L(grip), ql, cup_grip, "grip"),
        (5.5, L(lifted), ql, cup_grip, "lift"),
    ]
    right_steps = [
        (0.0, rest_position("right"), rest_q, OPEN, "start"),
        (0.8, rest_position("right"), rest_q, OPEN, "start"),
        (3.3, R(spoon + [-0.05, 0.0, 0.03], outside), qr, pre_pinch, "reach spoon"),
        (3.9, R(spoon, outside), qr, pre_pinch, "approach"),
        (4.4, R(spoon, mids[0]), qr, pre_pinch, "slide in"),
    ]
    for k in range(1, _PINCH_STEPS + 1):
        right_steps.append((4.4 + 0.15 * k, R(spoon, mids[k]), qr, closing[k], "pinch"))
    right_steps += [
        (5.3, R(spoon), qr, pinch, "hold"),
        (6.5, R(spoon + out), qr, pinch, "pull out"),
        (8.5, R(over_cup), qr, pinch, "transport"),
        (9.5, R(tip_at(stir_c + [loop_radius, 0.0, 0.0])), qr, pinch, "dip"),
    ]
    t = 9.5
    per_loop, n_pts = 1.2, 8
    for _ in range(loops):
        for j in range(1, n_pts + 1):
            a = 2 * np.pi * j / n_pts
            p = stir_c + loop_radius * np.array([np.cos(a), np.sin(a), 0.0])
            t += per_loop / n_pts
            right_steps.append((t, R(tip_at(p)), qr, pinch, "stir"))
    right_steps += [
        (t + 1.0, R(over_cup), qr, pinch, "lift out"),
        (t + 2.5, R(spoon + out), qr, pinch, "return"),
        (t + 3.3, R(spoon + 0.1 * out), qr, pinch, "place"),
        (t + 3.8, R(spoon + 0.1 * out, mids[0]), qr, pre_pinch, "release"),
        (t + 4.5, R(spoon + 0.1 * out, outside), qr, OPEN, "retreat"),
        (t + 5.7, rest_position("right"), rest_q, OPEN, "rest"),
    ]
    t_end = t + 5.7
    left_steps += [
        (t + 1.0, L(lifted), ql, cup_grip, "hold"),
        (t + 2.0, L(grip), ql, cup_grip, "put down"),
        (t + 2.6, L(grip), ql, cup_open, "release"),
        (t + 3.4, L(above), ql, cup_open, "retreat"),
        (t_end, rest_position("left"), rest_q, OPEN, "rest"),
    ]
    hands: dict[Side, list[HandKeyframe]] = {
        "left": [_kf(tt * d, p, qq, g, lab) for tt, p, qq, g, lab in left_steps],
        "right": [_kf(tt * d, p, qq, g, lab) for tt, p, qq, g, lab in right_steps],
    }
    return OperatorScript(hands, "stir_in_cup", over_closure_scale=STIR_OVER_CLOSURE_SCALE)
