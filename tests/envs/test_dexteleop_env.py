"""The dexteleop LeRobot environment: keys, trials, stage success, LeRobot's env factory."""

from __future__ import annotations

import numpy as np
import pytest

from dexteleop.envs import DexTeleopEnv, DexTeleopEnvConfig
from dexteleop.errors import ConfigError


@pytest.fixture(scope="module")
def env() -> DexTeleopEnv:
    e = DexTeleopEnv("ball_assembly", cameras={"head": (32, 24)})
    yield e
    e.close()


def test_observations_carry_the_dataset_keys(env: DexTeleopEnv) -> None:
    from lerobot.envs.utils import preprocess_observation

    from dexteleop.datasets.dataset_schema import DatasetSchema
    from dexteleop.datasets.tactile_features import ENV_STATE, tactile_vector

    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    batch = preprocess_observation({k: _batch(v) for k, v in obs.items()})
    schema = DatasetSchema({"head": (24, 32)}).features
    for key, ft in schema.items():
        if not key.startswith("observation."):
            continue
        assert key in batch, f"{key} missing from the env's observation"
        shape = tuple(ft["shape"])
        expected = (1, shape[2], shape[0], shape[1]) if ft["dtype"] == "video" else (1, *shape)
        assert tuple(batch[key].shape) == expected, key
    np.testing.assert_array_equal(
        batch[ENV_STATE][0].numpy(),
        tactile_vector(obs["tactile.force"], obs["tactile.activation"]),
    )
    raw = env.last_robot_observation
    np.testing.assert_array_equal(
        obs["agent_pos"], np.float32([raw[f"{k}"] for k in _joint_keys()])
    )


def _batch(v):
    return {k: x[None] for k, x in v.items()} if isinstance(v, dict) else np.asarray(v)[None]


def _joint_keys():
    from dexteleop.models.bimanual_constants import JOINT_KEYS

    return JOINT_KEYS


def test_reset_seed_selects_the_trial(env: DexTeleopEnv) -> None:
    env.reset(seed=7)
    physics_7 = env.sim_task.trial_physics().as_dict()
    env.reset(seed=8)
    assert env.sim_task.trial_physics().as_dict() != physics_7
    _, info = env.reset(seed=7)
    assert env.sim_task.trial_physics().as_dict() == physics_7 and info["trial"] == 7
    env.reset()  # no seed: the same trial again
    assert env.sim_task.trial_physics().as_dict() == physics_7
    assert env.episode_metadata()["trial"] == {"index": 7, "seed": 0, "vary_start": True}


def test_bad_action_is_rejected(env: DexTeleopEnv) -> None:
    env.reset(seed=0)
    with pytest.raises(ConfigError, match=r"expected \(56,\)"):
        env.step(np.zeros(55))


def _scripted_episode(env: DexTeleopEnv, seed: int) -> tuple[list[float], dict, bool]:
    from dexteleop.collector import DexTeleopQuest, DexTeleopQuestConfig

    cfg = DexTeleopQuestConfig(source="scripted")
    cfg.residual.method = "dexteleop"
    cfg.scripted.seed = seed
    cfg.scripted.imperfections = False  # a perfect operator: it completes the task
    env.reset()  # nominal physics and start
    rewards, info, terminated = [], {}, False
    with DexTeleopQuest(cfg) as teleop:
        teleop.prepare_episode(env.robot.scene_layout())
        for _ in range(30 * 20):
            teleop.send_feedback(env.last_robot_observation)
            q = np.array(list(teleop.get_action().values()))
            _, reward, terminated, _, info = env.step(q)
            rewards.append(reward)
            if terminated:
                break
    return rewards, info, terminated


@pytest.mark.slow
def test_scripted_operator_episode_through_the_env_reaches_success() -> None:
    """The teleoperation pipeline drives the env's robot to the full-success path: the
    perfect scripted operator (seed 0, dexteleop residual) places the ball, ``is_success``
    turns True with every stage, the episode terminates there, and the reward (fraction of
    stages passed) climbs to 1 without ever falling."""
    env = DexTeleopEnv("ball_assembly", cameras={})
    try:
        rewards, info, terminated = _scripted_episode(env, 0)
    finally:
        env.close()
    assert all(info["stages"].values()), info
    assert terminated and info["is_success"]
    assert rewards == sorted(rewards) and rewards[-1] == 1.0
    assert rewards.count(1.0) == 1  # terminated on the first step with every stage passed


def test_object_state_and_varied_starts() -> None:
    """``object_state`` appends the ball's pose to ``environment_state`` (after the 40
    tactile dimensions, or alone) and exposes it; ``vary_start`` lays out each trial anew."""
    from dexteleop.datasets.tactile_features import TACTILE_DIM

    env = DexTeleopEnv("ball_assembly", cameras={}, object_state=True)
    lone = DexTeleopEnv("ball_assembly", cameras={}, object_state=True, tactile_state=False)
    fixed = DexTeleopEnv("ball_assembly", cameras={}, vary_start=False)
    try:
        obs, _ = env.reset(seed=3)
        pose = obs["sim.object_pose"]
        assert env.observation_space.contains(obs)
        assert obs["environment_state"].shape == (TACTILE_DIM + 7,)
        np.testing.assert_array_equal(obs["environment_state"][TACTILE_DIM:], pose)
        start = env.sim_task.initial_object_poses()["ball"].pos
        np.testing.assert_allclose(pose[:3], start, atol=1e-6)
        lone_obs, _ = lone.reset(seed=3)
        np.testing.assert_array_equal(lone_obs["environment_state"], pose)
        fixed_obs, _ = fixed.reset(seed=3)
        assert "sim.object_pose" not in fixed_obs
        nominal = fixed.sim_task.initial_object_poses()["ball"].pos
        assert np.linalg.norm(start[:2] - nominal[:2]) > 1e-3
        assert env.episode_metadata()["trial"]["vary_start"] is True
    finally:
        for e in (env, lone, fixed):
            e.close()


def test_env_config_and_lerobot_factory() -> None:
    from lerobot.envs.factory import make_env, make_env_config
    from lerobot.envs.utils import env_to_policy_features

    cfg = make_env_config(
        "dexteleop", task="stir_in_cup", cameras={"head": {"width": 32, "height": 24}}
    )
    assert isinstance(cfg, DexTeleopEnvConfig)
    feats = env_to_policy_features(cfg)
    assert feats["action"].shape == (56,)
    assert feats["observation.images.head"].shape == (3, 24, 32)
    assert feats["observation.environment_state"].shape == (40,)
    lowdim = make_env_config("dexteleop", task="stir_in_cup", cameras={}, object_state=True)
    assert env_to_policy_features(lowdim)["observation.environment_state"].shape == (54,)
    cfg.episode_length = 3
    envs = make_env(cfg, n_envs=1, use_async_envs=False)
    vec = envs["dexteleop"][0]
    try:
        obs, _ = vec.reset(seed=[0])
        assert vec.call("_max_episode_steps")[0] == 3
        assert next(iter(vec.call("task_description"))).startswith("Hold the cup")
        for _ in range(3):
            obs, _, _, truncated, _ = vec.step(obs["agent_pos"])
        assert truncated[0]
    finally:
        vec.close()
    with pytest.raises(ConfigError, match=r"env\.task"):
        DexTeleopEnvConfig(task="juggling")
