"""LeRobot ``EnvConfig`` of the simulated tasks: ``--env.type=dexteleop --env.task=ball_assembly``.

Registered with ``EnvConfig.register_subclass("dexteleop")`` when this module is imported;
stock LeRobot finds it with ``--env.discover_packages_path=dexteleop`` (LeRobot imports the
package and its sub-packages, ``dexteleop.envs`` included), for example::

    lerobot-eval --env.discover_packages_path=dexteleop --env.type=dexteleop \
        --env.task=ball_assembly --env.cameras='{head: {width: 64, height: 48}}' \
        --policy.path=outputs/train/x/checkpoints/last/pretrained_model --eval.n_episodes=10

The gym ids are ``gym_dexteleop/<task>`` (one per registered task), registered on import.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
from lerobot.configs import FeatureType, PolicyFeature
from lerobot.envs.configs import EnvConfig
from lerobot.utils.constants import ACTION, OBS_ENV_STATE, OBS_IMAGES, OBS_STATE, OBS_STR

from dexteleop.datasets.tactile_features import environment_dim
from dexteleop.envs.dexteleop_env import (
    ACTIVATION_KEY,
    CONTACT_KEY,
    ENV_STATE_KEY,
    FORCE_KEY,
    OBJECT_POSE_KEY,
    PIXELS_KEY,
    STATE_KEY,
    camera_config,
)
from dexteleop.errors import ConfigError
from dexteleop.models.bimanual_constants import CAMERA_NAMES, NUM_FINGERTIPS, NUM_JOINTS
from dexteleop.robots.config_dexteleop_bimanual import SimCameraConfig
from dexteleop.tasks import object_pose_names, registered_tasks

GYM_NAMESPACE = "gym_dexteleop"
ENTRY_POINT = "dexteleop.envs.dexteleop_env:DexTeleopEnv"


def _default_cameras() -> dict[str, SimCameraConfig]:
    # The recorder's default: all three cameras at 640x480.
    return {name: SimCameraConfig() for name in CAMERA_NAMES}


def register_gym_envs() -> None:
    """Register ``gym_dexteleop/<task>`` for every registered task (idempotent)."""
    for task in registered_tasks():
        env_id = f"{GYM_NAMESPACE}/{task}"
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=ENTRY_POINT, kwargs={"task": task})


@EnvConfig.register_subclass("dexteleop")
@dataclass
class DexTeleopEnvConfig(EnvConfig):
    """The simulated robot and a task as a LeRobot environment.

    Attributes:
        task: registered task (``ball_assembly``, ``stir_in_cup``, ...).
        fps: control rate [Hz] (the datasets' fps).
        episode_length: steps before the episode is truncated.
        cameras: cameras and sizes; must match the training data's (the policy's image
            keys and shapes). Default: the recorder's three 640x480 cameras.
        trial_seed: seed of the per-trial physics draw (rollout ``k`` runs trial
            ``k``; ``lerobot-eval`` seeds rollouts ``--seed``, ``--seed`` + 1, ...).
        render_camera: camera of the evaluation videos.
        render_width, render_height: size of the evaluation videos [px].
        vary_start: each trial draws the objects' start poses too (``dexteleop-collect``'s
            demonstrations are laid out so); false: the nominal start.
        tactile_state: the tactile vector (40) in ``observation.environment_state``.
        object_state: the objects' poses (7 each) after it, and as
            ``observation.sim.object_pose``: simulation-only privileged state, for policies
            trained with ``dexteleop-train --object_state=true``.
    """

    task: str | None = "ball_assembly"
    fps: int = 30
    episode_length: int = 600
    cameras: dict[str, SimCameraConfig] = field(default_factory=_default_cameras)
    trial_seed: int = 0
    render_camera: str = "head"
    render_width: int = 320
    render_height: int = 240
    vary_start: bool = True
    tactile_state: bool = True
    object_state: bool = False
    features: dict[str, PolicyFeature] = field(default_factory=dict)
    features_map: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.task not in registered_tasks():
            raise ConfigError(f"env.task={self.task!r}; expected one of {list(registered_tasks())}")
        if self.episode_length < 1:
            raise ConfigError(f"env.episode_length={self.episode_length}; expected >= 1")
        self.cameras = {n: camera_config(n, c) for n, c in self.cameras.items()}
        unknown = sorted(set(self.cameras) - set(CAMERA_NAMES))
        if unknown or self.render_camera not in CAMERA_NAMES:
            raise ConfigError(
                f"env cameras {unknown or [self.render_camera]} unknown; expected names "
                f"from {CAMERA_NAMES}"
            )
        pose_dim = len(object_pose_names(self.task)) if self.object_state else 0
        env_dim = environment_dim(self.tactile_state, pose_dim)
        self.features = {
            ACTION: PolicyFeature(type=FeatureType.ACTION, shape=(NUM_JOINTS,)),
            STATE_KEY: PolicyFeature(type=FeatureType.STATE, shape=(NUM_JOINTS,)),
            FORCE_KEY: PolicyFeature(type=FeatureType.STATE, shape=(3 * NUM_FINGERTIPS,)),
            CONTACT_KEY: PolicyFeature(type=FeatureType.STATE, shape=(3 * NUM_FINGERTIPS,)),
            ACTIVATION_KEY: PolicyFeature(type=FeatureType.STATE, shape=(NUM_FINGERTIPS,)),
        }
        self.features_map = {
            ACTION: ACTION,
            STATE_KEY: OBS_STATE,
            FORCE_KEY: f"{OBS_STR}.{FORCE_KEY}",
            CONTACT_KEY: f"{OBS_STR}.{CONTACT_KEY}",
            ACTIVATION_KEY: f"{OBS_STR}.{ACTIVATION_KEY}",
        }
        if env_dim:
            self.features[ENV_STATE_KEY] = PolicyFeature(type=FeatureType.ENV, shape=(env_dim,))
            self.features_map[ENV_STATE_KEY] = OBS_ENV_STATE
        if pose_dim:
            self.features[OBJECT_POSE_KEY] = PolicyFeature(
                type=FeatureType.STATE, shape=(pose_dim,)
            )
            self.features_map[OBJECT_POSE_KEY] = f"{OBS_STR}.{OBJECT_POSE_KEY}"
        for name, cam in self.cameras.items():
            key = f"{PIXELS_KEY}/{name}"
            self.features[key] = PolicyFeature(
                type=FeatureType.VISUAL, shape=(cam.height, cam.width, 3)
            )
            self.features_map[key] = f"{OBS_IMAGES}.{name}"

    @property
    def package_name(self) -> str:
        # Imported by EnvConfig.create_envs when the gym id is not registered yet.
        return "dexteleop.envs"

    @property
    def gym_id(self) -> str:
        return f"{GYM_NAMESPACE}/{self.task}"

    @property
    def gym_kwargs(self) -> dict[str, Any]:
        return {
            "fps": self.fps,
            "cameras": {n: {"width": c.width, "height": c.height} for n, c in self.cameras.items()},
            "trial_seed": self.trial_seed,
            "render_camera": self.render_camera,
            "render_size": (self.render_width, self.render_height),
            "max_episode_steps": self.episode_length,
            "vary_start": self.vary_start,
            "tactile_state": self.tactile_state,
            "object_state": self.object_state,
        }
