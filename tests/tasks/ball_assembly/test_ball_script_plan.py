"""The Ball Assembly script plans the robot's pads: fingertip grasp, aimed placement, release."""

from __future__ import annotations

import numpy as np
import pytest

from dexteleop.sim_operator.robot_hand_preview import (
    PAD_RADIUS,
    RobotHandPreview,
)
from dexteleop.spatial import quat_to_matrix
from dexteleop.tasks.ball_assembly import operator_script as ts
from dexteleop.tasks.ball_assembly.operator_script import ball_assembly_script

BALL, R_BALL, HOLDER = np.array([0.32, -0.24, 0.785]), 0.035, np.array([0.34, -0.02, 0.84])


@pytest.fixture(scope="module")
def plan():
    script = ball_assembly_script(BALL, R_BALL, HOLDER)
    frames = {k.label: k for k in script.hands["right"]}
    return frames, RobotHandPreview("right", sphere_thumb=script.sphere_thumb)


def _pads_world(kf, preview):
    """(5, 3) robot pad centres of a keyframe, world [m]."""
    R = quat_to_matrix(np.asarray(kf.quat_wxyz))
    return np.asarray(kf.position) + preview.pads(kf.grasp) @ R.T


def test_close_is_a_fingertip_grasp_of_the_robot_pads(plan) -> None:
    frames, preview = plan
    P = _pads_world(frames["close"], preview)
    fingers = 0.5 * (P[1] + P[2])
    # The robot's thumb and index/middle pads meet the ball just below its equator (a
    # fingertip grasp that cradles it, not a cage 2.5 cm lower), across its diameter.
    seat = np.array([0.0, 0.0, ts._SEAT_DEPTH])
    assert 0.0 < ts._SEAT_DEPTH < 0.3 * R_BALL
    np.testing.assert_allclose(0.5 * (P[0] + fingers), BALL - seat, atol=0.004)
    assert np.linalg.norm(fingers - P[0]) == pytest.approx(2 * (R_BALL + PAD_RADIUS), abs=0.002)


def test_the_ball_is_held_squeezed_past_contact_and_set_down_at_contact(plan) -> None:
    frames, _ = plan
    contact = frames["close"].grasp.closure
    # Closing to contact alone is a grasp without force (the perfect operator lifted
    # nothing); the squeeze comes after the close, so the over-closing operator's close
    # keeps its pace, and eases off as the ball is set into the socket.
    for label in ("hold", "lift", "transport", "align"):
        assert frames[label].grasp.closure == pytest.approx(contact + ts._SQUEEZE)
    assert ts._SQUEEZE > 0.1
    assert frames["place"].grasp.closure == pytest.approx(contact)


def test_the_robot_thumb_is_planned_off_its_joint_stops(plan) -> None:
    frames, preview = plan
    r = preview.retargeter
    # At the contact closure and half-way to a fist, every thumb joint has room both ways,
    # so the residual can open the thumb (the hand model's default thumb puts CMC
    # abduction on its stop at every closure).
    for closure in (frames["close"].grasp.closure, 0.5):
        q = preview.joints(frames["hold"].grasp.with_closure(closure))[:5]
        margin = np.minimum(q - r.lower[:5], r.upper[:5] - q)
        assert margin.min() > 0.05, (closure, margin)


def test_ball_is_planned_into_the_socket_and_watched_there(plan) -> None:
    frames, preview = plan
    P = _pads_world(frames["place"], preview)
    centre = 0.5 * (P[0] + 0.5 * (P[1] + P[2]))
    np.testing.assert_allclose(centre, HOLDER - [0.0, 0.0, ts._SEAT_DEPTH], atol=0.004)
    # No practised offset: the operator lines the seen ball up with the socket.
    aims = {a.labels: a for _, a in ball_assembly_script(BALL, R_BALL, HOLDER).aims}
    assert aims[("align",)].point == "ball" and aims[("place",)].point == "ball"
    np.testing.assert_allclose(aims[("place",)].anchor_planned, HOLDER)


def test_release_clears_the_ball_before_the_hand_lifts(plan) -> None:
    frames, preview = plan
    ball = HOLDER
    release, wait, retreat = frames["release"], frames["wait"], frames["retreat"]
    for kf in (release, wait):
        P = _pads_world(kf, preview)
        gaps = np.linalg.norm(P[:3] - ball, axis=1) - R_BALL - PAD_RADIUS
        # Thumb drawn off and fingers extended: every grasping pad at least 1 cm clear.
        assert gaps.min() > 0.01, gaps
    assert wait.t - release.t >= 0.5  # waits for the ball to settle
    # The wrist is drawn horizontally away from the grasp's thumb pad (backwards, from the
    # fingers) and from the open hand's thumb (sideways) alike.
    draw = np.asarray(release.position) - np.asarray(frames["place"].position)
    assert abs(draw[2]) < 1e-9 and np.linalg.norm(draw) == pytest.approx(ts._RELEASE_DRAW)
    R = quat_to_matrix(np.asarray(release.quat_wxyz))
    close = preview.pads(frames["close"].grasp) @ R.T
    centre = 0.5 * (close[0] + 0.5 * (close[1] + close[2]))
    for away in (
        close[0] - 0.5 * (close[1] + close[2]),
        preview.pads(release.grasp)[0] @ R.T - centre,
    ):
        away[2] = 0.0
        cos = draw @ away / (np.linalg.norm(draw) * np.linalg.norm(away))
        assert cos > 0.5, cos
    assert retreat.position[2] > wait.position[2] + 0.1
