"""The slip gate: an object moving on the pads of a forming grasp keeps the fingers from
opening; a pad carried rigidly with its contact, a slow contact and a settled grasp do not.

Closed loop: Ball Assembly development recordings (operator seeds 1000, 1016, 1018, the
gated residual ``dexteleop_slip`` in the loop) whose ball the residual without the gate
squeezed out of the closing hand (studies/residual_slip/README.md).
"""

from __future__ import annotations

import numpy as np
import pytest

from dexteleop.configs.residual import residual_preset
from dexteleop.residual.pad_slip import PadSlip
from dexteleop.residual.residual_method import finger_flexion_joints
from dexteleop.residual.tactile_residual import TactileResidual

RATE = 30.0
FLEX = finger_flexion_joints()
RIGHT_TIPS = (5, 6)  # right thumb and index


def _gate() -> PadSlip:
    return PadSlip(0.02, RATE, settle_s=0.3)


def _active(*tips: int) -> np.ndarray:
    a = np.zeros(10, dtype=bool)
    a[list(tips)] = True
    return a


def test_a_contact_moving_on_its_pad_holds_that_hands_fingers_closed() -> None:
    gate = _gate()
    pts = np.zeros((10, 3))
    gate.update(pts, _active(*RIGHT_TIPS))
    pts[5, 1] += 0.03 / RATE  # the thumb's contact point rolls 3 cm/s along its pad
    assert gate.update(pts, _active(*RIGHT_TIPS)).tolist() == [False, True]
    assert gate.speeds[5] == pytest.approx(0.03)
    dq_prev = np.zeros(56)
    dq = np.full(56, -0.1)  # the residual would open every joint by 0.1 rad
    out = gate.hold_closed(dq, dq_prev)
    right_flex = np.concatenate(FLEX[5:])
    left_flex = np.concatenate(FLEX[:5])
    assert (out[right_flex] == 0.0).all()  # the right hand's fingers do not open
    assert (out[left_flex] == -0.1).all()  # the left hand is not slipping
    others = np.setdiff1d(np.arange(56), right_flex)
    assert (out[others] == -0.1).all()  # nor are the arm and ab/adduction joints held
    # Closing corrections pass.
    assert (gate.hold_closed(np.full(56, 0.1), dq_prev)[right_flex] == 0.1).all()
    # Only the residual's opening is held: one that had closed a finger may give it back
    # to the operator's command, not below it (no ratchet on closing), and an opening
    # already applied is kept.
    give_back = gate.hold_closed(np.full(56, 0.2), np.full(56, 0.5))
    assert (give_back[right_flex] == 0.2).all()
    assert (gate.hold_closed(np.full(56, -0.2), np.full(56, 0.5))[right_flex] == 0.0).all()
    assert (gate.hold_closed(np.full(56, -0.5), np.full(56, -0.3))[right_flex] == -0.3).all()


def test_slow_contacts_and_newly_touching_pads_are_not_slips() -> None:
    gate = _gate()
    pts = np.zeros((10, 3))
    gate.update(pts, _active(*RIGHT_TIPS))
    pts[5, 1] += 0.01 / RATE  # 1 cm/s: under the threshold
    assert not gate.update(pts, _active(*RIGHT_TIPS)).any()
    pts[7] = [0.01, 0.0, 0.0]  # the middle finger touches: no previous point to compare
    assert not gate.update(pts, _active(5, 6, 7)).any()


def test_the_gate_reads_the_contact_in_the_pad_frame() -> None:
    """The residual gives the gate pad-frame points: a pad that carries its contact along
    (the whole hand moving) is no slip, while the same world motion on a still pad is."""
    moves = []
    for rigid in (True, False):
        res = TactileResidual(residual_preset("dexteleop_slip", control_rate_hz=RATE))
        R = np.tile(np.eye(3), (10, 1, 1))
        p = np.zeros((10, 3))
        f = np.zeros((10, 3))
        f[[5, 6]] = [[0.0, 0.0, -5.0], [0.0, 0.0, 5.0]]
        x = np.zeros((10, 3))
        q = np.zeros(56)
        J = np.zeros((10, 3, 56))
        for k in range(3):
            shift = np.array([0.0, 0.002 * k, 0.0])  # 6 cm/s at 30 Hz
            pts = x + shift
            pads = p + shift if rigid else p
            res.compute(q, q, f, pts, J, (R, pads))
        moves.append(bool(res.slip.slipping[1]))
    assert moves == [False, True]


def test_a_settled_grasp_is_not_gated() -> None:
    gate = _gate()
    pts = np.zeros((10, 3))
    for _ in range(round(0.3 * RATE) + 1):
        gate.update(pts, _active(*RIGHT_TIPS))
    pts[5, 1] += 0.05 / RATE
    assert not gate.update(pts, _active(*RIGHT_TIPS)).any()
    # A changed contact set is a grasp forming again.
    pts[5, 1] += 0.05 / RATE
    gate.update(pts, _active(5, 6, 7))
    pts[5, 1] += 0.05 / RATE
    assert gate.update(pts, _active(5, 6, 7)).tolist() == [False, True]


def test_the_slip_presets_gate_and_the_default_and_the_paper_do_not() -> None:
    assert TactileResidual(residual_preset("dexteleop_slip")).slip.enabled
    assert TactileResidual(residual_preset("force_tracking_slip")).slip.enabled
    assert not TactileResidual(residual_preset("dexteleop")).slip.enabled
    assert not TactileResidual(residual_preset("paper")).slip.enabled
    with pytest.raises(Exception, match="slip_speed"):
        residual_preset("dexteleop_slip", slip_speed=0.0).validate()


def test_the_closing_hand_keeps_the_ball() -> None:
    from dexteleop.evaluation.method_spec import operator_imperfections
    from dexteleop.evaluation.nominal_trajectory import record_scripted

    lifted = []
    for seed in (1000, 1016, 1018):
        traj = record_scripted(
            "ball_assembly",
            seed,
            operator_imperfections({}, enabled=True),
            residual=residual_preset("dexteleop_slip", control_rate_hz=RATE),
        )
        lifted.append(traj.meta["recording_stages"]["stages"]["grasped_lifted"]["passed"])
    # Without the gate none of the three lifts the ball.
    assert sum(lifted) >= 2, lifted
