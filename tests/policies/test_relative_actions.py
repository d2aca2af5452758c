"""Relative arm actions: their statistics, the training view's items, the runner adding
the chunk's arm joints back, and the training paths that would misuse them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from policy_test_data import REPO_ID

from dexteleop.errors import ConfigError
from dexteleop.models.bimanual_constants import LEFT_HAND, RIGHT_ARM, RIGHT_HAND
from dexteleop.policies.relative_actions import ARM_JOINTS, relative_action_stats, relative_mask
from dexteleop.policies.tactile_view import TactileTrainingView

pytestmark = pytest.mark.timeout(900)


def test_stats_cover_every_frame_and_offset_clamped_to_its_episode() -> None:
    rng = np.random.default_rng(3)
    episodes = np.array([0] * 5 + [1] * 4)
    actions, states = rng.normal(size=(9, 3)), rng.normal(size=(9, 3))
    offsets = [-1, 0, 1, 2]
    mask = np.array([1.0, 0.0, 1.0])  # the middle dimension stays absolute
    rel = []
    for t in range(9):
        rows = np.flatnonzero(episodes == episodes[t])
        for h in offsets:
            rel.append(actions[np.clip(t + h, rows[0], rows[-1])] - mask * states[t])
    rel = np.array(rel)
    out = relative_action_stats(actions, states, episodes, offsets, mask)
    np.testing.assert_allclose(out["min"], rel.min(0), rtol=1e-6)
    np.testing.assert_allclose(out["max"], rel.max(0), rtol=1e-6)
    np.testing.assert_allclose(out["mean"], rel.mean(0), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(out["std"], rel.std(0), rtol=1e-5, atol=1e-6)
    assert out["count"][0] == len(rel)
    with pytest.raises(ValueError, match=r"actions \(9, 3\), states \(9, 2\)"):
        relative_action_stats(actions, states[:, :2], episodes, offsets)


def test_the_arm_joints_are_relative_and_the_hands_absolute() -> None:
    mask = relative_mask()
    assert mask.sum() == 12 and len(ARM_JOINTS) == 12
    assert mask[RIGHT_ARM].all() and not mask[LEFT_HAND].any() and not mask[RIGHT_HAND].any()
    with pytest.raises(ValueError, match="right_nose"):
        relative_mask(["right_nose.pos"])


def test_view_items_and_stats_are_relative_to_the_current_joints(recorded_dataset: Path) -> None:
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    windows = {"observation.state": [-1 / 30, 0.0], "action": [i / 30 for i in range(-1, 7)]}
    ds = LeRobotDataset(REPO_ID, root=recorded_dataset, delta_timestamps=windows)
    plain = TactileTrainingView(ds, tactile=False)
    view = TactileTrainingView(ds, tactile=False, relative_actions=True)
    lo = torch.as_tensor(view.meta.stats["action"]["min"])
    hi = torch.as_tensor(view.meta.stats["action"]["max"])
    arm = torch.as_tensor(relative_mask(), dtype=torch.float32)
    for i in (0, 17, len(ds) - 1):
        item, absolute = view[i], plain[i]
        current = absolute["observation.state"][-1]
        torch.testing.assert_close(item["action"], absolute["action"] - arm * current)
        assert (item["action"] >= lo - 1e-6).all() and (item["action"] <= hi + 1e-6).all()
    # The absolute statistics are left on the plain view and replaced on the relative one:
    # narrower for the arms, the recorded ones for the hands.
    span = view.meta.stats["action"]["max"] - view.meta.stats["action"]["min"]
    absolute_span = plain.meta.stats["action"]["max"] - plain.meta.stats["action"]["min"]
    assert span[RIGHT_ARM].sum() < absolute_span[RIGHT_ARM].sum()
    np.testing.assert_allclose(span[RIGHT_HAND], absolute_span[RIGHT_HAND], rtol=1e-5)
    assert "q01" not in view.meta.stats["action"]


@pytest.fixture(scope="module")
def relative_policy(recorded_dataset: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    from dexteleop.cli.train import main as train_main

    out = tmp_path_factory.mktemp("train") / "relative"
    code = train_main(
        [
            "--preset=cpu_tiny",
            f"--dataset.repo_id={REPO_ID}",
            f"--dataset.root={recorded_dataset}",
            f"--output_dir={out}",
            "--tactile=false",
            "--relative_actions=true",
            "--save_freq=2",  # a checkpoint during training as well as the last
        ]
    )
    assert code == 0
    return out / "checkpoints" / "last" / "pretrained_model"


def test_runner_adds_the_joints_of_the_chunks_first_observation(relative_policy: Path) -> None:
    import json

    from dexteleop.envs import DexTeleopEnv
    from dexteleop.policies.policy_runner import PolicyRunner

    info = json.loads((relative_policy / "dexteleop_training.json").read_text())
    assert info["relative_actions"] is True and tuple(info["relative_joints"]) == ARM_JOINTS
    # A checkpoint saved during training says the same (it rolls out as it was trained).
    during = relative_policy.parents[1] / "000002" / "pretrained_model"
    assert json.loads((during / "dexteleop_training.json").read_text()) == info
    runner = PolicyRunner.load(relative_policy, device="cpu")
    raw = PolicyRunner.load(relative_policy, device="cpu")  # the same policy, unshifted
    raw.training_info["relative_actions"] = False
    assert runner.uses_relative_actions and not raw.uses_relative_actions
    env = DexTeleopEnv("ball_assembly", cameras={"head": (32, 24)})
    try:
        obs, _ = env.reset(seed=0)
        q0 = obs["agent_pos"].astype(np.float64)
        runner.reset()
        raw.reset()
        chunk = runner.config.n_action_steps
        for k in range(chunk + 1):
            if k == chunk:  # a new chunk: relative to the joints observed now
                q0 = obs["agent_pos"].astype(np.float64)
            elif k > 0:  # within the chunk the arms have moved off the chunk's joints
                assert np.abs((obs["agent_pos"] - q0)[relative_mask() > 0]).max() > 1e-4
            torch.manual_seed(k)  # the same noise for both when a chunk is sampled
            a = runner.act(obs)
            torch.manual_seed(k)
            b = raw.act(obs)
            np.testing.assert_allclose(a, b + relative_mask() * q0, atol=1e-5)
            obs, *_ = env.step(a)
    finally:
        env.close()


def test_relative_actions_refuse_paths_that_would_send_them_as_targets() -> None:
    import draccus

    from dexteleop.policies.tactile_training import DexTeleopTrainConfig, train, train_args

    def parse(extra: list[str]) -> DexTeleopTrainConfig:
        argv = ["--dataset.repo_id=local/x", "--relative_actions=true", *extra]
        return draccus.parse(DexTeleopTrainConfig, args=train_args(argv, cuda_available=False))

    with pytest.raises(ConfigError, match=r"--env\.type"):
        train(parse(["--env.type=dexteleop"]))
    with pytest.raises(ConfigError, match=r"--policy\.type=act"):
        train(parse(["--policy.type=act"]))
