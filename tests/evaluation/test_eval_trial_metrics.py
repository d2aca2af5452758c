"""Per-trial metrics on hand-made tick arrays: thumb statistics, window time, imbalance, slip."""

from __future__ import annotations

import numpy as np
import pytest

from dexteleop.evaluation.trial_metrics import (
    ForceWindow,
    TrialTicks,
    normal_tangential,
    trial_metrics,
)

WINDOW = ForceWindow(f_release=0.2, f_min=2.5, f_max=8.0)
G = np.array([0.0, 0.0, -9.81])
RIGHT_THUMB = 5


def _ticks(T: int = 4, K: int = 1) -> TrialTicks:
    return TrialTicks(
        dt=0.1,
        forces=np.zeros((T, 10, 3)),
        pad_normal=np.zeros((T, 10, 3)),
        dq=np.zeros((T, 56)),
        hold=np.full((T, K), -1),
        free=np.zeros((T, K), bool),
        hand_force=np.zeros((T, K, 3)),
        hand_torque=np.zeros((T, K, 3)),
        obj_in_palm=np.full((T, K, 3), np.nan),
        masses=np.full(K, 0.1),
        gravity=G,
        part_force=np.zeros((T, K, 3)),
    )


def test_thumb_force_over_all_ticks_and_in_contact_only() -> None:
    t = _ticks()
    t.forces[:, RIGHT_THUMB, 2] = [0.0, 4.0, 10.0, 0.1]
    m = trial_metrics(t, [RIGHT_THUMB], WINDOW)
    assert m["thumb_force_n"] == 4
    assert m["thumb_force_mean"] == pytest.approx(14.1 / 4)
    assert m["thumb_force_std"] == pytest.approx(np.std([0.0, 4.0, 10.0, 0.1]))
    assert m["thumb_contact_n"] == 2  # only |f| > f_release
    assert m["thumb_contact_force_mean"] == pytest.approx(7.0)
    assert m["thumb_force_peak"] == pytest.approx(10.0)
    # Tick 1 (4 N) inside the window, tick 2 above, tick 3 (0.1 N) not in contact.
    assert m["time_above_fmax_s"] == pytest.approx(0.1)
    assert m["time_below_fmin_s"] == pytest.approx(0.0)
    assert m["time_outside_window_s"] == pytest.approx(0.1)


def test_window_counts_a_tick_once_when_several_tips_are_out() -> None:
    t = _ticks()
    t.forces[1, 0, 0] = 1.0  # left thumb in contact, below f_min
    t.forces[1, 7, 0] = 9.0  # right middle above f_max, same tick
    t.forces[2, 3, 1] = 1.0
    m = trial_metrics(t, [RIGHT_THUMB], WINDOW)
    assert m["time_outside_window_s"] == pytest.approx(0.2)
    assert m["time_above_fmax_s"] == pytest.approx(0.1)
    assert m["time_below_fmin_s"] == pytest.approx(0.2)
    assert m["peak_force"] == pytest.approx(9.0)


def test_imbalance_is_what_is_left_after_gravity_on_free_holds() -> None:
    t = _ticks()
    t.hold[:, 0] = [-1, 1, 1, 1]
    t.free[:, 0] = [True, True, True, False]  # last tick touches something: not a free hold
    t.hand_force[:, 0] = [[0, 0, 5.0], [0, 0, 0.981], [0.3, 0, 0.981 + 0.4], [9, 9, 9]]
    t.hand_torque[:, 0] = [[1, 0, 0], [0, 0.02, 0], [0, 0, 0], [5, 5, 5]]
    m = trial_metrics(t, [RIGHT_THUMB], WINDOW)
    assert m["net_force_imbalance"] == pytest.approx((0.0 + 0.5) / 2)
    assert m["net_torque_imbalance"] == pytest.approx(0.01)
    assert m["held_s"] == pytest.approx(0.3)
    assert m["free_hold_s"] == pytest.approx(0.2)


def test_slip_is_motion_in_the_palm_frame_while_held_by_the_same_hand() -> None:
    t = _ticks(T=6)
    t.hold[:, 0] = [1, 1, 1, -1, 0, 0]
    t.obj_in_palm[:, 0] = [
        [0, 0, 0],
        [0.001, 0, 0],
        [0.001, 0.002, 0],
        [np.nan] * 3,
        [0, 0, 0],
        [0, 0, 0.004],
    ]
    m = trial_metrics(t, [RIGHT_THUMB], WINDOW)
    assert m["slip_mm"] == pytest.approx(1.0 + 2.0 + 4.0)
    assert m["slip_drift_mm"] == pytest.approx(4.0)


def test_residual_size_is_split_between_arm_and_hand() -> None:
    t = _ticks()
    t.dq[2, 30] = -0.05  # right arm joint
    t.dq[1, 40] = 0.2  # right hand joint
    m = trial_metrics(t, [RIGHT_THUMB], WINDOW)
    assert m["max_dq_arm"] == pytest.approx(0.05)
    assert m["max_dq_hand"] == pytest.approx(0.2)


def test_normal_tangential_split() -> None:
    f = np.array([[3.0, 4.0, 0.0], [0.0, 0.0, 2.0]])
    n = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    fn, ft = normal_tangential(f, n)
    np.testing.assert_allclose(fn, [3.0, 2.0])
    np.testing.assert_allclose(ft, [4.0, 0.0])


def test_a_hand_over_is_not_slip() -> None:
    t = _ticks(T=3)
    t.hold[:, 0] = [1, 0, 0]  # right hand passes the object to the left one
    t.obj_in_palm[:, 0] = [[0.05, 0, 0], [0, 0.07, 0], [0, 0.07, 0.001]]
    m = trial_metrics(t, [RIGHT_THUMB], WINDOW)
    assert m["slip_mm"] == pytest.approx(1.0)
    assert m["slip_drift_mm"] == pytest.approx(1.0)


def test_unsensed_share_counts_phalanx_and_palm_force_on_held_ticks_only() -> None:
    t = _ticks()
    t.hold[1:3, 0] = 1
    t.part_force[1, 0] = [6.0, 3.0, 1.0]  # pads, phalanges, palm [N]
    t.part_force[2, 0] = [10.0, 0.0, 0.0]
    t.part_force[3, 0] = [0.0, 50.0, 0.0]  # not held: ignored
    m = trial_metrics(t, [RIGHT_THUMB], WINDOW)
    assert m["unsensed_force_share"] == pytest.approx(4.0 / 20.0)
    assert np.isnan(trial_metrics(_ticks(), [RIGHT_THUMB], WINDOW)["unsensed_force_share"])
