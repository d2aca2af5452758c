"""Residual presets: every preset runs a tick; ``paper`` is the paper's formulation literally."""

import dataclasses
import json

import numpy as np
import pytest

from dexteleop.configs.residual import RESIDUAL_PRESETS, ResidualConfig, residual_preset
from dexteleop.errors import ConfigError
from dexteleop.residual import TactileResidual, default_joint_limits

Q = 0.5 * (default_joint_limits().lower + default_joint_limits().upper)


@pytest.mark.parametrize("name", sorted(RESIDUAL_PRESETS))
def test_every_preset_runs_a_tick(name):
    res = TactileResidual(residual_preset(name))
    rng = np.random.default_rng(0)
    J = 0.05 * rng.standard_normal((10, 3, 56))
    f = np.zeros((10, 3))
    f[5], f[6] = [0.0, 0.0, 10.0], [0.0, 0.0, -4.0]
    points = rng.uniform(-0.05, 0.05, (10, 3))
    frames = (np.broadcast_to(np.eye(3), (10, 3, 3)), points + [0.0, 0.0, 0.01])
    for _ in range(3):  # with the fingertip frames, so the friction cones run too
        out = res.compute(Q, Q, f, points, J, frames)
        assert np.isfinite(out.q_final).all()
        assert (out.cones is not None) == res.config.friction_cones


def test_paper_preset_is_the_literal_formulation():
    p = residual_preset("paper")
    assert p.method == "dexteleop" and p.residual_joints == "arm_hand"
    assert p.stiffness_model == "constant" and p.force_gain == 1.0
    assert not p.window_relax and p.hold_margin >= 1.0 and not p.balance_guard
    assert p.release_opening_rad >= 10.0  # the paper's residual never lets go
    assert not p.friction_cones  # the paper's window is on ||f_i||
    json.dumps(dataclasses.asdict(p), allow_nan=False)  # reports serialise presets
    default = ResidualConfig()
    assert default.residual_joints == "hand" and default.balance_guard and default.window_relax
    assert not default.friction_cones  # opt-in: preset dexteleop_cones (docs/method.md)
    cones = residual_preset("dexteleop_cones")
    assert cones.friction_cones and cones.friction_estimate and cones.cone_pass_through
    # Overrides keep the signature the evaluation relies on.
    assert residual_preset("paper", f_max=6.0).f_max == 6.0
    with pytest.raises(ConfigError, match=r"valid: .*paper"):
        residual_preset("nope")


@pytest.mark.parametrize("name", ["none", "pd", "force_tracking", "dexteleop"])
def test_needs_jacobians_says_whether_the_method_reads_them(name):
    """Methods that declare no Jacobian need give the same residual without them (the
    replay then skips their kinematics); the QP methods refuse to run without them."""
    rng = np.random.default_rng(1)
    J = 0.05 * rng.standard_normal((10, 3, 56))
    f = np.zeros((10, 3))
    f[5], f[6] = [0.0, 0.0, 12.0], [0.0, 0.0, -9.0]  # in contact, above f_max
    p = rng.uniform(-0.05, 0.05, (10, 3))
    with_j = TactileResidual(residual_preset(name))
    without_j = TactileResidual(residual_preset(name))
    expected = name in ("force_tracking", "dexteleop")
    assert with_j.method.needs_jacobians is expected
    a = with_j.compute(Q, Q, f, p, J)
    if expected:
        with pytest.raises(ConfigError, match="needs contact Jacobians"):
            without_j.compute(Q, Q, f, p, None)
        assert np.abs(a.dq).max() > 0.0
    else:
        b = without_j.compute(Q, Q, f, p, None)
        np.testing.assert_array_equal(a.q_final, b.q_final)
