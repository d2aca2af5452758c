"""Methods resolve through the residual preset registry; operator settings and sweeps parse."""

from __future__ import annotations

import pytest

from dexteleop.configs.residual import residual_preset
from dexteleop.errors import ConfigError
from dexteleop.evaluation.method_spec import MethodSpec, operator_imperfections, parse_sweep
from dexteleop.sim_operator.operator_imperfections import OperatorImperfections


def test_a_method_is_a_preset_with_overrides() -> None:
    spec = MethodSpec.parse("dexteleop:lambda_tb=0,force_target=(0.0, 0.0, 1.0)")
    cfg = spec.config()
    assert spec.label == "dexteleop:lambda_tb=0,force_target=(0.0, 0.0, 1.0)"
    assert cfg.method == "dexteleop" and cfg.lambda_tb == 0
    assert tuple(cfg.force_target) == (0.0, 0.0, 1.0)
    assert MethodSpec.parse("pd").config() == residual_preset("pd")


def test_global_overrides_apply_under_the_methods_own() -> None:
    spec = MethodSpec.parse("pd:f_min=3.0")
    cfg = spec.config({"f_min": 2.0, "f_max": 9.0})
    assert (cfg.f_min, cfg.f_max) == (3.0, 9.0)
    assert MethodSpec.parse("dexteleop:residual.lambda_fb=0").config().lambda_fb == 0


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("nonesuch", "unknown; valid: .*dexteleop"),
        ("dexteleop:not_a_field=1", "unknown residual field"),
        ("dexteleop:f_min=100", "force window"),
        ("dexteleop:lambda_tb", "KEY=VALUE"),
    ],
)
def test_bad_methods_are_rejected_with_the_valid_options(text: str, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        MethodSpec.parse(text)


def test_operator_settings_and_scale() -> None:
    base = OperatorImperfections()
    imp = operator_imperfections({"overclosure": 0.3, "latency": 0.1})
    assert imp.over_closure == 0.3 and imp.latency_s == 0.1
    assert imp.fingertip_error_m == base.fingertip_error_m
    assert operator_imperfections({"share": 0.2}).own_finger_share == 0.2
    twice = operator_imperfections({"scale": 2})
    assert twice.fingertip_error_m == pytest.approx(2 * base.fingertip_error_m)
    assert twice.joint_angle_error_rad == pytest.approx(2 * base.joint_angle_error_rad)
    assert twice.over_closure == pytest.approx(2 * base.over_closure)
    # Shapes are not sizes: the time constant and the share stay.
    assert twice.error_time_constant_s == base.error_time_constant_s
    assert twice.own_finger_share == base.own_finger_share
    assert operator_imperfections({"scale": 0}).over_closure == 0.0
    with pytest.raises(ConfigError, match="unknown"):
        operator_imperfections({"wobble": 1.0})


def test_sweep_parsing() -> None:
    assert parse_sweep("overclosure=0,0.5,1") == ("overclosure", (0.0, 0.5, 1.0))
    with pytest.raises(ConfigError):
        parse_sweep("overclosure")
    with pytest.raises(ConfigError):
        parse_sweep("nonsense=1,2")
