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


def test_hold_is_a_fingertip_grasp_of_the_robot_pads(plan) -> None:
    frames, preview = plan
    P = _pads_world(frames["hold"], preview)
    fingers = 0.5 * (P[1] + P[2])
    # The robot's thumb and index/middle pads meet the ball just below its equator (a
    # fingertip grasp that cradles it, not a cage 2.5 cm lower), across its diameter.
    seat = np.array([0.0, 0.0, ts._SEAT_DEPTH])
    assert 0.0 < ts._SEAT_DEPTH < 0.3 * R_BALL
    np.testing.assert_allclose(0.5 * (P[0] + fingers), BALL - seat, atol=0.004)
    assert np.linalg.norm(fingers - P[0]) == pytest.approx(2 * (R_BALL + PAD_RADIUS), abs=0.002)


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
    assert retreat.position[2] > wait.position[2] + 0.1
