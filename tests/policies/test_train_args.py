"""``dexteleop-train`` argument handling: defaults, presets, own flags, several datasets."""

from __future__ import annotations

import pytest

from dexteleop.configs.train_presets import TRAIN_PRESETS
from dexteleop.errors import ConfigError
from dexteleop.policies.train_cli import build_train_args, flag_key


def _keys(args: list[str]) -> dict[str, str]:
    return {flag_key(a): a.split("=", 1)[1] for a in args if "=" in a}


def test_defaults_diffusion_device_and_no_push() -> None:
    args, opts = build_train_args(["--dataset.repo_id=local/x"], cuda_available=True)
    k = _keys(args)
    assert k["policy.type"] == "diffusion"
    assert k["policy.device"] == "cuda"
    assert k["policy.push_to_hub"] == "false"
    assert '"ENV": "MIN_MAX"' in k["policy.normalization_mapping"]
    assert opts["tactile"] is True and opts["datasets"] is None
    args, _ = build_train_args(["--dataset.repo_id=local/x"], cuda_available=False)
    assert _keys(args)["policy.device"] == "cpu"


def test_user_flags_win_over_preset_and_own_flags_are_removed() -> None:
    args, opts = build_train_args(
        ["--preset=cpu_tiny", "--steps=7", "--tactile=false", "--policy.type=act"],
        cuda_available=False,
    )
    k = _keys(args)
    assert k["steps"] == "7" and k["policy.type"] == "act"
    assert list(k).count("steps") == 1
    assert "tactile" not in k and "preset" not in k
    assert opts["tactile"] is False
    assert k["policy.resize_shape"] == "[32,32]"  # from the preset
    assert set(TRAIN_PRESETS) == {"gpu", "cpu_small", "cpu_tiny"}


def test_checkpoint_runs_keep_their_policy_type() -> None:
    args, _ = build_train_args(["--policy.path=some/ckpt"], cuda_available=False)
    assert "policy.type" not in _keys(args)


def test_several_datasets_are_listed() -> None:
    _, opts = build_train_args(
        ["--dataset.repo_id=[local/a, local/b]", "--dataset.root=[/d/a,/d/b]"], cuda_available=False
    )
    assert opts["datasets"] == [("local/a", "/d/a"), ("local/b", "/d/b")]
    with pytest.raises(ConfigError, match="one root per repo_id"):
        build_train_args(["--dataset.repo_id=[a/a,b/b]", "--dataset.root=[/x]"], False)


def test_bad_values_fail_clearly() -> None:
    with pytest.raises(ConfigError, match="expected true or false"):
        build_train_args(["--tactile=maybe"], cuda_available=False)
    with pytest.raises(ConfigError, match="cpu_tiny"):
        build_train_args(["--preset=huge"], cuda_available=False)
