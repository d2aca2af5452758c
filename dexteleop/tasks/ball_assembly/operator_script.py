"""The scripted operator's Ball Assembly: reach, pinch the ball below its equator, carry, place.

Like a person looking at the table, the script uses only where the ball starts and where
it should go; it never reads the simulator. Positions in the robot world (Z up, X forward,
Y left), m; times in s.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from dexteleop.errors import ConfigError
from dexteleop.models.sharpa_wave_constants import Side
from dexteleop.retarget.hand_retargeter import DEFAULT_HAND_SCALE
from dexteleop.sim_operator.grasp_planning import (
    OPEN,
    idle_keyframes,
    keyframe,
    rest_position,
    robot_sphere_grasp,
    world_point,
)
from dexteleop.sim_operator.human_hand_model import GraspParams
from dexteleop.sim_operator.operator_script import (
    GraspCheck,
    OperatorScript,
    Settle,
    wrist_orientation,
)
from dexteleop.sim_operator.robot_hand_preview import RobotHandPreview
from dexteleop.sim_operator.wrist_correction import Aim
from dexteleop.spatial import quat_to_matrix

# Ball grasp: wrist pitch [rad], how much lower the hand goes than the robot's pad
# midpoint on the ball centre [m], and the closure added past first contact while the ball
# is held [closure units].
# A fingertip (precision) grasp, as the paper's residual assumes (it senses and corrects the
# fingertip pads only): the robot's pads meet the ball 1 cm below its equator, so the
# squeeze cradles it (development seeds 1000-1009, dexteleop in the loop, settling before
# the close: lifted in 8 of 10 with the pads at the equator, 10 of 10 at 1 cm below). The former
# hand-model plan lowered the hand 2.5 cm so that the fingers wrapped past the equator; the
# over-closing operator then caged the ball in phalanges and palm, which no pad senses
# (about half of the grip force, none method), and the planned grasp centre missed the
# robot's pads by 2-4 cm, so the ball was carried off-centre and placed beside the socket.
_BALL_GRASP_PITCH = 0.5
_SEAT_DEPTH = 0.01
# The squeeze: the hand closes to first contact, then holds the ball squeezed from the
# hold to the alignment over the socket and eases back to contact as it sets the ball
# down. Closing only to contact is a grasp without force: with the thumb planned off its
# stop (below) the perfect operator's robot hand touched the ball with the thumb alone
# (3-4 N) and lifted nothing (operator seed 0, traced). Squeezing during the close instead
# of after it made the over-closing operator close several times faster (the over-closure
# ramps in with the closure) and lost lifts (development seeds 1000-1019: 16 of 20 against
# 19); squeezed after the close, that operator's command is unchanged (its over-closure
# already takes the hand to a fist; seed 1003 recorded both ways: bit-identical).
_SQUEEZE = 0.3
# Where the operator's thumb tip goes for this grasp (wrist frame, m): 12 mm less palmar
# and 10 mm further along the hand than the hand model's default fingertip-sphere thumb
# (the model's thumb reaches it 19 mm less palmar than the default's tip), planned on the
# robot hand. With the default the retargeted Sharpa thumb sits at its CMC
# abduction stop (-0.349 rad) at every closure, which is also the joint the residual
# needs to take the thumb off the ball: with the thumb pressing first and hard, the force
# window stopped the fingers and the ball was squeezed out (studies/operator_model,
# "Why the residual loses lifts"). Here every thumb joint stays at least 0.08 rad inside
# its limits at the contact closure (tests/tasks/ball_assembly/test_ball_script_plan.py).
# Chosen among placements 8-16 mm less palmar on development seeds only (1000-1019 and
# 8400-8419, dexteleop in the loop): lifted 19 and 20 of 20, against 14 and 16 with the
# default; studies/operator_model/README.md, "A thumb off its stop".
BALL_SPHERE_THUMB = (-0.012, -0.048, -0.075)
# Release over the socket: the hand opens flat while the wrist moves _RELEASE_DRAW [m]
# horizontally away from both places the thumb touches the ball on its way open: where the
# grasp's thumb pad holds it (backwards, from the fingers) and where the open robot
# hand's thumb lies (sideways); then the operator waits _RELEASE_WAIT [s] before lifting.
# How the ball sits in the hand decides which of the two the thumb stays on. The
# over-closing operator pulls the carried ball up against the palm, and the flat hand's
# thumb rested on the ball's side (13 N, development seed 1003): drawn only backwards it
# stayed there and rolled the ball off the ring as the hand rose. The perfect operator
# carries it lower, in the pads: drawn only sideways, the opening thumb pushed it out of
# the socket at 17 N (collection scene 11, attempts 0-7: 1 placed of 8, against 8 of 8
# drawn both ways). Development seeds 1000-1019 and 8400-8419, over-closing operator:
# placed 10 and 12 of 20 drawn backwards, 13 and 12 sideways, 13 and 12 both ways.
# Before the thumb was planned off its stop, the ball rode on the thumb and index pads,
# 3-4 cm under its centre, and the thumb pad had to come out from under it. The sphere
# grasp's own open shape (pre-shape 0.5, closure 0) does not do that: the retargeted thumb
# swings under the palm into the ball and throws it out of the socket (collection
# development attempts 0-39 of scene 101: 8 placed of 28 carried to the socket, against 13
# opening flat; studies/operator_model/README.md). Lifting at once carried the ball, stuck
# to the thumb pad, out again.
_RELEASE_SHAPE = OPEN
_RELEASE_DRAW = 0.018
_RELEASE_WAIT = 0.6
# The open hand waits at the ball this long [s] before closing, while the operator sees the
# arm, which trails the tracked hand, arrive and lines its grasp centre up with the ball
# (closing on the way down puts the pads on the ball's upper half and squeezes it out).
_SETTLE_S = 0.5
# The hand pauses over the socket this long [s] while the operator lines the seen ball up
# with it (steering during the fast transport itself only chases the hand's lag).
_ALIGN_S = 0.6
# Height of the retreat over the socket [m], so the fingers clear the placed ball.
_RETREAT_HEIGHT = 0.15
# The ball counts as lost once its seen distance from the grasp centre grew this much [m].
_LOST_GAP = 0.03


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
    operator watching the robot learns) meet the ball 1 cm below its equator, a fingertip grasp,
    and the hand closes to the closure at which they touch it, then holds the ball squeezed
    past it (the operator's over-closure adds more). At the socket the fingers extend, the
    wrist is drawn away from the thumb's contacts, and the hand waits before it retreats.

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
    ball = world_point(ball_position, "ball_position")
    holder = world_point(holder_position, "holder_position")
    if side not in ("left", "right"):
        raise ConfigError(f"side is {side!r}; expected 'left' or 'right'")
    if not speed > 0:
        raise ConfigError(f"speed is {speed!r}; expected > 0")
    # Plan the robot's hand, not the operator's: the retargeter reproduces the human
    # hand's wrist-to-tip vectors scaled by the robot / operator size ratio, so the
    # robot hand is the hand model at that scale, rooted at the same wrist pose.
    pre = GraspParams(1.0, 0.0, 0.0, 1.0)  # open aperture: ~1 cm clearance per side
    preview = RobotHandPreview(
        side, robot_hand_scale=robot_hand_scale, sphere_thumb=BALL_SPHERE_THUMB
    )
    contact, centre = robot_sphere_grasp(preview, ball_radius, pre)
    grasp = GraspParams(1.0, contact, 0.0, 1.0)
    held = grasp.with_closure(contact + _SQUEEZE)
    # Fingers tipped down so the forearm clears the table with the ball under the fingers.
    q = wrist_orientation(pitch=_BALL_GRASP_PITCH)
    R = quat_to_matrix(q)
    # Away from the grasp's thumb pad and from the open hand's thumb alike (the mean of the
    # two horizontal directions): the thumb leaves the ball, the extended fingers (~3 cm
    # clear) come no nearer than ~1 cm.
    pads = preview.pads(grasp)
    away = (
        R @ (pads[0] - 0.5 * (pads[1] + pads[2])),
        R @ (preview.pads(_RELEASE_SHAPE)[0] - centre),
    )
    draw = sum(np.array([d[0], d[1], 0.0]) / float(np.hypot(d[0], d[1])) for d in away)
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
    aim = holder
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
        (4.1 + _SETTLE_S, at(ball, pre), q, pre, "settle"),
    ]
    t0 = 4.1 + _SETTLE_S
    steps += [
        (t0 + t, p, qq, g, lab)
        for t, p, qq, g, lab in (
            (0.7, at(ball, grasp), q, grasp, "close"),
            (1.0, at(ball, held), q, held, "hold"),
            (2.0, at(lift, held), q, held, "lift"),
            (3.7, at(over_holder, held), q, held, "transport"),
            (3.7 + _ALIGN_S, at(over_holder, held), q, held, "align"),
            (4.7 + _ALIGN_S, at(aim, grasp), q, grasp, "place"),
            (5.4 + _ALIGN_S, at(aim + draw, wide), q, wide, "release"),
            (5.4 + _ALIGN_S + _RELEASE_WAIT, at(aim + draw, wide), q, wide, "wait"),
            (6.3 + _ALIGN_S + _RELEASE_WAIT, at(retreat + draw, wide), q, wide, "retreat"),
            (7.7 + _ALIGN_S + _RELEASE_WAIT, rest_position(side), rest_q, OPEN, "rest"),
        )
    ]
    kfs = [keyframe(t * d, p, qq, g, lab) for t, p, qq, g, lab in steps]
    other: Side = "left" if side == "right" else "right"
    # The operator watches: before closing they bring the robot's grasp centre (open hand)
    # onto the seen ball; over the socket they line the seen ball up with it, and keep it
    # lined up while setting it down (the ball sits in the robot hand off the planned
    # grasp centre).
    open_centre = _pad_centre(preview.pads(pre))
    # (Not while reaching: the hand changes shape then, so its grasp centre is not yet
    # the one planned.)
    reach = Aim(
        ("pre-shape", "descend", "settle"),
        f"{side}_grasp",
        _tuple(open_centre),
        "ball",
        _tuple(ball),
    )
    carry = Aim(("align",), "ball", _tuple(centre), None, _tuple(holder))
    # Setting it down: over the socket, not into it.
    place = Aim(("place",), "ball", _tuple(centre), None, _tuple(holder), horizontal=True)
    check = GraspCheck(
        side,
        "ball",
        f"{side}_grasp",
        lift="lift",
        min_rise_m=0.25 * lift_height,  # the arm trails: the hand is not fully up yet
        holding=("transport", "align", "place"),
        max_gap_m=_LOST_GAP,
        restart="reach",
        planned=_tuple(ball),
    )
    return OperatorScript(
        {side: kfs, other: idle_keyframes(other, kfs[-1].t)},
        "ball_assembly",
        aims=((side, reach), (side, carry), (side, place)),
        checks=(check,),
        # Move and wait: the hand closes once the robot hand has reached the ball, and
        # lines the ball up over the socket once the carried ball has stopped swinging.
        settles=(Settle(side, "close", f"{side}_grasp"), Settle(side, "align", "ball")),
        sphere_thumb=BALL_SPHERE_THUMB,
    )


def _pad_centre(pads: NDArray) -> NDArray[np.float64]:
    """Midway between the thumb pad and the middle of the index and middle pads [m]."""
    return 0.5 * (pads[0] + 0.5 * (pads[1] + pads[2]))


def _tuple(v: NDArray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))
