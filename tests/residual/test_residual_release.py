"""The residual lets go when the operator opens the hand (ReleaseIntent), and only then."""

import numpy as np

from dexteleop.configs.residual import ResidualConfig
from dexteleop.models.bimanual_constants import NUM_FINGERTIPS, NUM_JOINTS
from dexteleop.residual import TactileResidual
from dexteleop.residual.release_intent import ReleaseIntent
from dexteleop.residual.residual_method import finger_flexion_joints

RIGHT_TIPS = slice(5, 10)


def _open_right_hand(q: np.ndarray, rad_per_finger: float) -> np.ndarray:
    """``q`` with every right finger's flexion reduced by ``rad_per_finger`` (summed)."""
    q = q.copy()
    for idx in finger_flexion_joints()[5:]:
        q[idx] -= rad_per_finger / len(idx)
    return q


def test_release_follows_the_commanded_opening_with_hysteresis() -> None:
    intent = ReleaseIntent(0.8)
    grip = np.full(NUM_JOINTS, 0.5)
    touching = np.zeros(NUM_FINGERTIPS, bool)
    touching[5:8] = True
    assert not intent.update(grip, touching).any()
    # A hold under tracking error: the command wobbles by up to half the threshold.
    assert not intent.update(_open_right_hand(grip, 0.4), touching).any()
    # The operator opens: the right hand's fingertips, and only those, are released.
    released = intent.update(_open_right_hand(grip, 1.0), touching)
    assert released[RIGHT_TIPS].all() and not released[:5].any()
    # Still released between half the threshold and the threshold; closing again holds.
    assert intent.update(_open_right_hand(grip, 0.6), touching)[RIGHT_TIPS].all()
    assert not intent.update(_open_right_hand(grip, 0.2), touching).any()
    # Contact over: the next grasp is measured from its own closure.
    intent.update(_open_right_hand(grip, 1.0), np.zeros(NUM_FINGERTIPS, bool))
    assert not intent.update(_open_right_hand(grip, 1.0), touching).any()
    # inf: the paper's residual, which never lets go.
    never = ReleaseIntent(float("inf"))
    never.update(grip, touching)
    assert not never.update(_open_right_hand(grip, 3.0), touching).any()


def test_a_released_hand_leaves_the_qp() -> None:
    # The residual drops a released hand's contacts (for every method: the gate comes
    # before the method): its weights go to 0, the other hand's stay.
    res = TactileResidual(ResidualConfig(method="none"))
    q = np.full(NUM_JOINTS, 0.5)
    forces = np.zeros((NUM_FINGERTIPS, 3))
    forces[[1, 2, 6, 7]] = [0.0, 0.0, 3.0]
    points = np.zeros((NUM_FINGERTIPS, 3))
    out = res.compute(q, q, forces, points)
    assert out.contact.weights[[1, 2, 6, 7]].min() > 0
    opened = _open_right_hand(q, 1.2)
    out = res.compute(opened, opened, forces, points)
    assert np.all(out.contact.weights[5:] == 0) and out.contact.weights[[1, 2]].min() > 0


def test_a_released_hand_is_not_closed_again_by_the_residual() -> None:
    # The residual had opened the right hand's fingers (an over-closing command held at the
    # force window); once released it keeps that opening instead of giving it back into the
    # object, and drops any closing it had added. The left hand is untouched.
    intent = ReleaseIntent(0.8)
    grip = np.full(NUM_JOINTS, 0.5)
    touching = np.zeros(NUM_FINGERTIPS, bool)
    touching[5:8] = True
    intent.update(grip, touching)
    intent.update(_open_right_hand(grip, 1.0), touching)
    flex = np.concatenate(finger_flexion_joints()[5:])
    left_flex = np.concatenate(finger_flexion_joints()[:5])
    dq_prev = np.zeros(NUM_JOINTS)
    dq_prev[flex[::2]] = -0.6  # opened by the residual
    dq_prev[flex[1::2]] = 0.3  # closed by the residual
    dq_prev[left_flex] = 0.2
    dq_qp = np.zeros(NUM_JOINTS)  # the QP would give everything back
    out = intent.keep_open(dq_qp, dq_prev)
    np.testing.assert_array_equal(out[flex[::2]], -0.6)
    np.testing.assert_array_equal(out[flex[1::2]], 0.0)
    np.testing.assert_array_equal(out[left_flex], 0.0)  # not released: the QP's value
    # Not released: nothing changes.
    fresh = ReleaseIntent(0.8)
    np.testing.assert_array_equal(fresh.keep_open(dq_qp, dq_prev), dq_qp)
