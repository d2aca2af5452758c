"""The One-Euro output filter: its math, and what it does to retargeting under noise."""

from __future__ import annotations

import numpy as np
import pytest

from dexteleop.collector.retarget.hand_frame import to_hand_local
from dexteleop.collector.retarget.hand_retargeter import HandRetargeter
from dexteleop.collector.retarget.one_euro_filter import OneEuroFilter, smoothing_factor
from dexteleop.collector.retarget.operator_calibration import OperatorCalibration
from dexteleop.configs.retarget_presets import RetargetFilter, get_retarget_preset
from dexteleop.errors import ConfigError

DT = 1.0 / 30.0


def test_first_sample_passes_and_constant_input_is_kept() -> None:
    f = OneEuroFilter(1.0, 0.1)
    x = np.array([0.3, -1.0])
    np.testing.assert_array_equal(f(x, DT), x)
    for _ in range(5):
        np.testing.assert_allclose(f(x, DT), x)


def test_step_response_is_a_first_order_low_pass_at_min_cutoff() -> None:
    f = OneEuroFilter(min_cutoff=2.0, beta=0.0)
    f(np.zeros(1), DT)
    a = smoothing_factor(2.0, DT)
    y = [f(np.ones(1), DT)[0] for _ in range(10)]
    np.testing.assert_allclose(y, 1.0 - (1.0 - a) ** np.arange(1, 11))


def test_higher_speed_means_less_lag() -> None:
    """beta opens the cutoff with speed: a fast ramp is followed more closely."""
    slow, fast = OneEuroFilter(1.0, 0.0), OneEuroFilter(1.0, 5.0)
    ramp = np.arange(30) * 0.05
    lag = [np.abs(ramp[-1] - [flt(np.array([r]), DT) for r in ramp][-1][0]) for flt in (slow, fast)]
    assert lag[1] < 0.5 * lag[0]


def test_reset_forgets_the_history() -> None:
    f = OneEuroFilter(1.0, 0.0)
    f(np.zeros(3), DT)
    f.reset()
    assert not f.primed
    np.testing.assert_array_equal(f(np.full(3, 2.0), DT), np.full(3, 2.0))


def test_bad_parameters_are_refused() -> None:
    with pytest.raises(ConfigError, match="min_cutoff"):
        OneEuroFilter(0.0)
    with pytest.raises(ConfigError, match="target"):
        RetargetFilter("qpos")


@pytest.fixture(scope="module")
def noisy_run(human_sequence):
    local = np.stack([to_hand_local(f, "right") for f in human_sequence])
    scale = OperatorCalibration().calibrate_hand("right", local[0])
    noisy = local + np.random.default_rng(7).normal(0.0, 0.01, local.shape)
    out = {}
    for name in ("dexpilot_pip_smooth", "dexpilot_pip"):
        rt = HandRetargeter("right", name, hand_scale=scale)
        out[name] = (rt, np.array([rt.retarget(f, DT).q for f in noisy]))
    return out


def test_filter_shrinks_joint_jumps_under_noise_and_stays_in_limits(noisy_run) -> None:
    rt, q_f = noisy_run["dexpilot_pip_smooth"]
    _, q_u = noisy_run["dexpilot_pip"]
    assert rt.filter is not None and rt.preset.filter.target == "joints"
    jump_f = np.abs(np.diff(q_f[10:], axis=0)).max(axis=1)
    jump_u = np.abs(np.diff(q_u[10:], axis=0)).max(axis=1)
    assert jump_f.max() < 0.5 * jump_u.max()
    assert np.percentile(jump_f, 95) < 0.5 * np.percentile(jump_u, 95)
    assert np.all(q_f >= rt.lower - 1e-12) and np.all(q_f <= rt.upper + 1e-12)


def test_tracking_loss_reset_lets_the_next_frame_through(human_sequence) -> None:
    local = to_hand_local(human_sequence[0], "right")
    preset = get_retarget_preset("dexpilot_pip_smooth")
    rt = HandRetargeter("right", preset)
    raw = HandRetargeter("right", "dexpilot_pip")
    for _ in range(3):
        rt.retarget(np.zeros((26, 3)) + local * 0.2, DT)  # a different pose before the gap
    raw.q_last, raw.projected = rt.q_last.copy(), rt.projected.copy()
    rt.reset_filter()
    np.testing.assert_allclose(rt.retarget(local, DT).q, raw.retarget(local, DT).q)
