"""``dexteleop-train`` arguments: defaults, presets, own flags as config fields, datasets."""

from __future__ import annotations

import draccus
import pytest

from dexteleop.cli.cli_main import check_flags
from dexteleop.configs.train_presets import TRAIN_PRESETS
from dexteleop.errors import ConfigError
from dexteleop.policies.tactile_training import (
    DexTeleopTrainConfig,
    flag_key,
    listed_datasets,
    train_args,
)


def _keys(args: list[str]) -> dict[str, str]:
    return {flag_key(a): a.split("=", 1)[1] for a in args if "=" in a}


def _parse(argv: list[str]) -> DexTeleopTrainConfig:
    return draccus.parse(DexTeleopTrainConfig, args=train_args(argv, cuda_available=False))


def test_defaults_diffusion_device_and_no_push() -> None:
    k = _keys(train_args(["--dataset.repo_id=local/x"], cuda_available=True))
    assert k["policy.type"] == "diffusion"
    assert k["policy.device"] == "cuda"
    assert k["policy.push_to_hub"] == "false"
    assert '"ENV": "MIN_MAX"' in k["policy.normalization_mapping"]
    assert (
        _keys(train_args(["--dataset.repo_id=local/x"], cuda_available=False))["policy.device"]
        == "cpu"
    )
    cfg = _parse(["--dataset.repo_id=local/x"])
    assert cfg.tactile is True and cfg.preset is None and listed_datasets(cfg) is None
    assert cfg.tactile_images is False
    assert _parse(["--dataset.repo_id=local/x", "--tactile_images=true"]).tactile_images is True
    assert cfg.policy.type == "diffusion" and cfg.policy.device == "cpu"


def test_user_flags_win_over_the_preset_and_own_flags_are_config_fields() -> None:
    argv = ["--preset=cpu_tiny", "--steps=7", "--tactile=false", "--policy.type=act"]
    args = train_args(argv, cuda_available=False)
    k = _keys(args)
    assert k["steps"] == "7" and k["policy.type"] == "act"
    assert [flag_key(a) for a in args].count("steps") == 1
    assert k["policy.resize_shape"] == "[32,32]"  # from the preset
    assert set(TRAIN_PRESETS) == {"gpu", "cpu_small", "cpu_lowdim", "cpu_tiny"}
    cfg = _parse(["--dataset.repo_id=local/x", "--preset=cpu_tiny", "--tactile=false"])
    assert cfg.tactile is False and cfg.preset == "cpu_tiny" and cfg.steps == 4


def test_low_dimensional_preset_parses_into_a_ddim_policy_without_cameras() -> None:
    cfg = _parse(
        [
            "--dataset.repo_id=local/x",
            "--preset=cpu_lowdim",
            "--cameras=false",
            "--object_state=true",
        ]
    )
    assert cfg.cameras is False and cfg.object_state is True and cfg.tactile is True
    p = cfg.policy
    assert p.noise_scheduler_type == "DDIM" and p.num_inference_steps == 10
    assert tuple(p.down_dims) == (64, 128, 256) and cfg.batch_size == 64
    assert p.prediction_type == "sample"  # noise prediction did not learn at this width
    # LeRobot's own check: the last frames dropped leave a full action chunk.
    assert p.drop_n_last_frames == p.horizon - p.n_action_steps - p.n_obs_steps + 1


def test_checkpoint_runs_keep_their_policy_type() -> None:
    assert "policy.type" not in _keys(train_args(["--policy.path=some/ckpt"], False))


def test_several_datasets_are_listed() -> None:
    cfg = _parse(["--dataset.repo_id=[local/a, local/b]", "--dataset.root=[/d/a,/d/b]"])
    assert listed_datasets(cfg) == [("local/a", "/d/a"), ("local/b", "/d/b")]
    bad = _parse(["--dataset.repo_id=[a/a,b/b]", "--dataset.root=[/x]"])
    with pytest.raises(ConfigError, match="one root per repo_id"):
        listed_datasets(bad)


def test_bad_values_fail_clearly(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:
        check_flags("dexteleop-train", DexTeleopTrainConfig, ["--tactile=maybe"])
    assert e.value.code == 2
    assert capsys.readouterr().err.startswith("dexteleop-train: ")
    with pytest.raises(ConfigError, match="cpu_tiny"):
        train_args(["--preset=huge"], cuda_available=False)
