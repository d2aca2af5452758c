"""Safety checks: arm-arm collisions and workspace exits are rejected, the force hold
lets the hand open only, and a robot already in violation may always move out of it."""

from __future__ import annotations

import numpy as np
import pytest

from dexteleop.errors import ConfigError
from dexteleop.models.bimanual_constants import ARM_SLICES, HAND_SLICES, LEFT_ARM
from dexteleop.models.bimanual_scene import build_bimanual_spec
from dexteleop.models.robot_kinematics import RobotKinematics
from dexteleop.robots.safety.safety_config import SafetyConfig
from dexteleop.robots.safety.safety_monitor import SafetyMonitor

MODEL = build_bimanual_spec().compile()
KIN = RobotKinematics.from_mujoco(MODEL)
HOME = np.array(MODEL.key("home").qpos)


def _monitor(**kw) -> SafetyMonitor:
    return SafetyMonitor(SafetyConfig(**kw), MODEL, KIN.lower, KIN.upper)


def _no_box(**kw) -> SafetyMonitor:
    """A monitor with boxes too large to matter (arm-distance tests)."""
    big = {
        f"{s}_wrist_{b}": (v, v, v)
        for s in ("left", "right")
        for b, v in (("lower", -3.0), ("upper", 3.0))
    }
    return _monitor(**big, **kw)


def _sweep_left_pan_into_right(mon: SafetyMonitor) -> list[np.ndarray]:
    """Left shoulder-pan steps from home towards the right arm (decreasing y of the hand)."""
    steps = []
    for k in range(1, 80):
        q = HOME.copy()
        q[LEFT_ARM.start] += -0.02 * k if _left_pan_sign() < 0 else 0.02 * k
        steps.append(q)
    return steps


def _left_pan_sign() -> float:
    q = HOME.copy()
    q[LEFT_ARM.start] += 0.1
    y_plus = KIN.frame_pose(q, "left_flange")[1, 3]
    return -1.0 if y_plus > KIN.frame_pose(HOME, "left_flange")[1, 3] else 1.0


def test_sweeping_one_arm_into_the_other_is_stopped_before_contact() -> None:
    mon = _no_box(min_distance=0.03)
    prev = HOME.copy()
    rejected = 0
    for q in _sweep_left_pan_into_right(mon):
        sent, events = mon.check(prev, q, None)
        if events:
            assert [e.kind for e in events] == ["arm_distance"] and events[0].side == "both"
            np.testing.assert_array_equal(sent, prev)
            rejected += 1
        assert mon.assess(sent).min_distance >= 0.03 - 1e-9 or np.array_equal(sent, prev)
        prev = sent
    assert rejected > 0  # the sweep does reach the other arm
    assert mon.assess(prev).min_distance >= 0.03 - 1e-9
    # Unchecked, the same sweep ends in overlap (so the rejection was needed).
    assert _monitor(enabled=False).assess(_sweep_left_pan_into_right(mon)[-1]).min_distance < 0


def test_moving_apart_is_allowed_when_already_too_close() -> None:
    mon = _no_box(min_distance=0.03)
    steps = _sweep_left_pan_into_right(mon)
    close = next(q for q in steps if mon.assess(q).min_distance < 0.0)
    back = close + (HOME - close) * 0.1
    sent, events = mon.check(close, back, None)
    assert events == [] and np.array_equal(sent, back)


def test_workspace_exit_holds_that_arm_only() -> None:
    wrist = KIN.frame_pose(HOME, "left_flange")[:3, 3]
    # A box whose top is 2 cm above the left wrist at home.
    mon = _monitor(left_wrist_upper=(0.75, 0.85, float(wrist[2]) + 0.02))
    up = HOME.copy()
    up[LEFT_ARM.start + 1] -= 0.15  # shoulder lift: raises the wrist
    assert KIN.frame_pose(up, "left_flange")[2, 3] > wrist[2] + 0.02
    up[ARM_SLICES["right"].start] += 0.01  # the right arm moves too
    up[HAND_SLICES["left"].start + 2] += 0.05  # and the left hand
    sent, events = mon.check(HOME, up, None)
    assert [(e.kind, e.side) for e in events] == [("workspace", "left")]
    assert "outside its box" in events[0].detail
    np.testing.assert_array_equal(sent[LEFT_ARM], HOME[LEFT_ARM])
    np.testing.assert_array_equal(sent[ARM_SLICES["right"]], up[ARM_SLICES["right"]])
    np.testing.assert_array_equal(sent[HAND_SLICES["left"]], up[HAND_SLICES["left"]])
    # Back down towards the box from outside is allowed.
    half = HOME + (up - HOME) * 0.5
    sent2, events2 = mon.check(up, half, None)
    assert events2 == [] and np.array_equal(sent2, half)


def test_force_hold_freezes_the_arm_and_lets_the_hand_only_open() -> None:
    mon = _monitor(max_fingertip_force=10.0)
    prev = HOME.copy()
    hand = HAND_SLICES["right"]
    prev[hand] = np.clip(0.5, KIN.lower[hand], KIN.upper[hand])  # a closed-ish grasp
    new = prev.copy()
    new[ARM_SLICES["right"]] += 0.01
    new[hand.start] = mon.open_pose[hand.start]  # opens
    new[hand.start + 1] = prev[hand.start + 1] + 0.05 * np.sign(
        prev[hand.start + 1] - mon.open_pose[hand.start + 1]
    )  # closes further
    new[ARM_SLICES["left"]] += 0.01
    forces = np.zeros((10, 3))
    forces[7] = [0.0, 0.0, 12.0]  # right middle fingertip
    sent, events = mon.check(prev, new, forces)
    assert [(e.kind, e.side) for e in events] == [("force_hold", "right")]
    np.testing.assert_array_equal(sent[ARM_SLICES["right"]], prev[ARM_SLICES["right"]])
    assert sent[hand.start] == new[hand.start]
    assert sent[hand.start + 1] == prev[hand.start + 1]
    np.testing.assert_array_equal(sent[ARM_SLICES["left"]], new[ARM_SLICES["left"]])
    # Below the threshold nothing is held.
    forces[7] = [0.0, 0.0, 9.0]
    sent, events = mon.check(prev, new, forces)
    assert events == [] and np.array_equal(sent, new)


def _pad_shift(q0: np.ndarray, q1: np.ndarray, tip: int) -> np.ndarray:
    """World displacement [m] of fingertip pad ``tip`` from ``q0`` to ``q1``."""
    mon = _monitor()
    mon.poser.pose(q0)
    p0 = mon.poser.site_positions()[2 + tip]
    mon.poser.pose(q1)
    return mon.poser.site_positions()[2 + tip] - p0


def test_force_hold_lets_the_arm_back_off_from_what_presses_the_pad() -> None:
    mon = _monitor(max_fingertip_force=40.0)
    thumb = 5  # right thumb
    prev = HOME.copy()
    new = prev.copy()
    new[ARM_SLICES["right"].start + 1] += 0.01  # shoulder lift: the pad moves
    shift = _pad_shift(prev, new, thumb)
    assert np.linalg.norm(shift) > 1e-3
    forces = np.zeros((10, 3))
    # The force on the pad points along the arm's move: the move takes the pad away from
    # what presses it, so the arm follows the command.
    forces[thumb] = 60.0 * shift / np.linalg.norm(shift)
    sent, events = mon.check(prev, new, forces)
    assert [(e.kind, e.side) for e in events] == [("force_hold", "right")]
    assert "backing off" in events[0].detail
    np.testing.assert_array_equal(sent[ARM_SLICES["right"]], new[ARM_SLICES["right"]])
    # Pressed from the other side, the same move pushes the pad further in: held.
    forces[thumb] *= -1.0
    sent, events = mon.check(prev, new, forces)
    assert "held" in events[0].detail
    np.testing.assert_array_equal(sent[ARM_SLICES["right"]], prev[ARM_SLICES["right"]])
    # A second overloaded pad that the move presses further in holds the arm too.
    forces[thumb] *= -1.0
    forces[6] = -50.0 * shift / np.linalg.norm(shift)  # right index
    sent, _ = mon.check(prev, new, forces)
    np.testing.assert_array_equal(sent[ARM_SLICES["right"]], prev[ARM_SLICES["right"]])


def test_bad_safety_config_is_rejected() -> None:
    with pytest.raises(ConfigError, match="left_wrist_lower"):
        SafetyConfig(left_wrist_lower=(0, 0, 2.0)).validate()
    with pytest.raises(ConfigError, match="max_fingertip_force"):
        SafetyConfig(max_fingertip_force=0.0).validate()
