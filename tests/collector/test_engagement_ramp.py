"""The engagement ramp: bounded-time blend from the measured pose to the command."""

from __future__ import annotations

import numpy as np
import pytest

from dexteleop.collector.engagement_ramp import EngagementRamp
from dexteleop.errors import ConfigError


def test_ramp_blends_linearly_and_ends() -> None:
    ramp = EngagementRamp(duration_s=1.0)
    target = np.array([1.0, -2.0])
    np.testing.assert_array_equal(ramp.apply(target, 0.0), target)  # no ramp: pass through
    ramp.start([0.0, 0.0], t=10.0)
    np.testing.assert_allclose(ramp.apply(target, 10.0), [0.0, 0.0])
    np.testing.assert_allclose(ramp.apply(target, 10.25), [0.25, -0.5])
    assert ramp.active
    np.testing.assert_allclose(ramp.apply(target, 11.0), target)
    assert not ramp.active
    np.testing.assert_allclose(ramp.apply(2 * target, 11.1), 2 * target)


def test_ramp_bounds_the_step_per_tick() -> None:
    ramp = EngagementRamp(duration_s=0.5)
    ramp.start(np.zeros(3), t=0.0)
    target = np.array([3.0, -3.0, 0.3])
    prev = np.zeros(3)
    for k in range(1, 31):
        q = ramp.apply(target, k / 30)
        assert np.all(np.abs(q - prev) <= np.abs(target) / (0.5 * 30) + 1e-12)
        prev = q
    np.testing.assert_allclose(prev, target)


def test_bad_duration() -> None:
    with pytest.raises(ConfigError, match="ramp duration"):
        EngagementRamp(-1.0)


def test_late_tick_lands_on_the_target_without_overshoot() -> None:
    """A tick that arrives 40 % after the ramp should have ended gives the target, not more."""
    ramp = EngagementRamp(duration_s=0.5)
    ramp.start([1.0, 1.0], t=2.0)
    assert ramp.blend_factor(2.7) == 1.0
    assert ramp.blend_factor(1.5) == 0.0  # a clock read before the start: no reverse blend
    np.testing.assert_allclose(ramp.apply([3.0, -1.0], 2.1), [1.4, 0.6])  # 20 % of the way
    np.testing.assert_array_equal(ramp.apply([3.0, -1.0], 2.7), [3.0, -1.0])
    assert not ramp.active


def test_cancel_and_zero_duration_pass_the_target_through() -> None:
    ramp = EngagementRamp(duration_s=1.0)
    ramp.start([0.0], t=0.0)
    ramp.cancel()
    assert not ramp.active
    np.testing.assert_array_equal(ramp.apply([2.0], 0.1), [2.0])
    instant = EngagementRamp(duration_s=0.0)
    instant.start([0.0], t=0.0)
    np.testing.assert_array_equal(instant.apply([2.0], 0.0), [2.0])
    with pytest.raises(ConfigError, match="nan"):
        EngagementRamp(float("nan"))


def test_default_ramp_takes_one_second_and_commands_are_floats() -> None:
    ramp = EngagementRamp()
    ramp.start([0, 0], t=0.0)  # integer joints in, float commands out
    half = ramp.apply([1, 2], 0.5)
    np.testing.assert_allclose(half, [0.5, 1.0])
    passthrough = EngagementRamp().apply([1, 2], 0.0)
    assert half.dtype == passthrough.dtype == np.float64
