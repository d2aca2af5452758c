"""End to end on a freshly recorded dataset: train, save, reload, roll out, evaluate.

Everything is real: the dataset is recorded through the teleoperation pipeline, training
is LeRobot's (through ``dexteleop-train``), the policy is reloaded with LeRobot's
``from_pretrained``, rollouts run the MuJoCo simulation, ``lerobot-eval`` is the stock
command. Only the scale is tiny (a few training steps, 32x24 images).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from policy_test_data import ENV_CAMERAS

from dexteleop.datasets.tactile_features import ENV_STATE, TACTILE_NAMES, tactile_vector
from dexteleop.envs import DexTeleopEnv
from dexteleop.policies.policy_runner import PolicyRunner

pytestmark = pytest.mark.timeout(900)


@pytest.fixture(scope="module")
def env() -> DexTeleopEnv:
    e = DexTeleopEnv("ball_assembly", cameras={"head": (32, 24)})
    yield e
    e.close()


def _act(runner: PolicyRunner, obs: dict) -> np.ndarray:
    # Diffusion sampling draws noise: the same seed makes two calls comparable.
    runner.reset()
    torch.manual_seed(0)
    return runner.act(obs)


def _with_tactile(obs: dict, force: np.ndarray, activation: np.ndarray) -> dict:
    out = dict(obs)
    out["tactile.force"] = force.astype(np.float32)
    out["tactile.activation"] = activation.astype(np.float32)
    out["environment_state"] = tactile_vector(force, activation)
    return out


@pytest.mark.slow
def test_checkpoint_inputs_and_training_info(tactile_policy: Path, plain_policy: Path) -> None:
    tactile_cfg = json.loads((tactile_policy / "config.json").read_text())
    plain_cfg = json.loads((plain_policy / "config.json").read_text())
    assert tactile_cfg["type"] == plain_cfg["type"] == "diffusion"
    assert set(tactile_cfg["input_features"]) == {
        "observation.state",
        "observation.images.head",
        ENV_STATE,
    }
    assert tactile_cfg["input_features"][ENV_STATE]["shape"] == [len(TACTILE_NAMES)]
    assert set(plain_cfg["input_features"]) == {"observation.state", "observation.images.head"}
    assert tactile_cfg["normalization_mapping"]["ENV"] == "MIN_MAX"
    info = json.loads((tactile_policy / "dexteleop_training.json").read_text())
    assert info["tactile"] is True
    assert info["environment_state"]["names"] == list(TACTILE_NAMES)
    # Normalisation statistics of the derived key were saved with the preprocessor.
    from safetensors.torch import load_file

    (stats_file,) = tactile_policy.glob(
        "policy_preprocessor_step_*_normalizer_processor.safetensors"
    )
    stats = load_file(stats_file)
    assert stats[f"{ENV_STATE}.min"].shape == (len(TACTILE_NAMES),)
    assert torch.all(stats[f"{ENV_STATE}.max"] > stats[f"{ENV_STATE}.min"])


def test_training_evaluated_in_the_env(tactile_policy: Path) -> None:
    run_dir = tactile_policy.parents[2]
    videos = list((run_dir / "eval").rglob("*.mp4"))
    assert videos, f"lerobot-train's env evaluation wrote no video under {run_dir / 'eval'}"


def test_reload_and_roll_out_one_episode(tactile_policy: Path, env: DexTeleopEnv) -> None:
    from lerobot.policies.diffusion.modeling_diffusion import DiffusionPolicy

    policy = DiffusionPolicy.from_pretrained(tactile_policy)
    assert policy.config.env_state_feature is not None
    runner = PolicyRunner.load(tactile_policy, device="cpu")
    obs, info = env.reset(seed=1)
    assert info["trial"] == 1
    runner.reset()
    low, high = env.action_space.low, env.action_space.high
    q0 = obs["agent_pos"].copy()
    for _ in range(6):
        action = runner.act(obs, env.task_description)
        assert action.shape == (56,) and np.isfinite(action).all()
        # Min-max unnormalised actions stay inside the span the dataset's actions cover.
        assert np.all(action >= low - 1e-3) and np.all(action <= high + 1e-3)
        obs, _, _, _, info = env.step(action)
        assert set(info["stages"]) == {"grasped_lifted", "transported", "placed"}
    assert not np.allclose(obs["agent_pos"], q0)


def test_action_depends_on_tactile_only_when_trained_with_it(
    tactile_policy: Path, plain_policy: Path, env: DexTeleopEnv
) -> None:
    obs, _ = env.reset(seed=0)
    force = np.zeros(30)
    force[15:18] = [0.0, 3.0, 4.0]  # right thumb pressed with 5 N
    activation = np.zeros(10)
    activation[5] = 1.0
    touched = _with_tactile(obs, force, activation)
    np.testing.assert_array_equal(touched["agent_pos"], obs["agent_pos"])

    tactile = PolicyRunner.load(tactile_policy, device="cpu")
    assert tactile.uses_tactile
    a, b = _act(tactile, obs), _act(tactile, touched)
    np.testing.assert_array_equal(a, _act(tactile, obs))  # deterministic given the seed
    assert np.abs(a - b).max() > 1e-5, "tactile input did not change the tactile policy's action"

    plain = PolicyRunner.load(plain_policy, device="cpu")
    assert not plain.uses_tactile
    np.testing.assert_array_equal(_act(plain, obs), _act(plain, touched))


@pytest.mark.slow
def test_stock_lerobot_eval_runs_the_checkpoint(
    tactile_policy: Path, run_lerobot_cli, tmp_path: Path
) -> None:
    out = tmp_path / "eval"
    proc = run_lerobot_cli(
        "lerobot-eval",
        [
            "--env.type=dexteleop",
            "--env.task=ball_assembly",
            f"--env.cameras={ENV_CAMERAS}",
            "--env.episode_length=5",
            f"--policy.path={tactile_policy}",
            "--policy.device=cpu",
            "--eval.n_episodes=1",
            "--eval.batch_size=1",
            f"--output_dir={out}",
        ],
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    info = json.loads((out / "eval_info.json").read_text())
    assert info["overall"]["n_episodes"] == 1
    assert "pc_success" in info["overall"]


def test_each_checkpoint_gets_its_training_info_when_saved(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Not only at the end of the run: a checkpoint rolled out while training goes on must
    know its inputs (without the file, the runner would build the wrong state)."""
    from lerobot.scripts import lerobot_train

    from dexteleop.policies.tactile_training import training_info_with_every_checkpoint

    def lerobot_save(checkpoint_dir: Path, **_: object) -> None:
        (checkpoint_dir / "pretrained_model").mkdir(parents=True)

    monkeypatch.setattr(lerobot_train, "save_checkpoint", lerobot_save)
    datasets = [{"repo_id": "local/x", "root": "x"}]
    with training_info_with_every_checkpoint(True, datasets, []):
        lerobot_train.save_checkpoint(checkpoint_dir=tmp_path / "000100", step=100)
        info = json.loads(
            (tmp_path / "000100/pretrained_model/dexteleop_training.json").read_text()
        )
    assert info["tactile"] is True and info["datasets"] == datasets
    assert lerobot_train.save_checkpoint is lerobot_save  # restored on exit
