"""A gymnasium environment: the simulated bimanual robot doing one task, for policy rollouts.

The environment wraps :class:`~dexteleop.robots.DexTeleopBimanual` (backend ``sim``, the
same robot ``dexteleop-record`` drives, joint and slew limits included) with a task from
the registry. Observations carry the recorded datasets' keys, in the names LeRobot's
``preprocess_observation`` maps to them:

===========================  ======================================  ============
gym key                      policy / dataset key                    shape
===========================  ======================================  ============
``agent_pos``                ``observation.state``                   (56,) [rad]
``environment_state``        ``observation.environment_state``       (40 + 7 n,) training view
``tactile.force``            ``observation.tactile.force``           (30,) [N]
``tactile.contact_point``    ``observation.tactile.contact_point``   (30,) [m]
``tactile.activation``       ``observation.tactile.activation``      (10,) [0, 1]
``sim.object_pose``          ``observation.sim.object_pose``         (7 n,) [m], quat
``pixels/<camera>``          ``observation.images.<camera>``         (H, W, 3) uint8
===========================  ======================================  ============

``environment_state`` is what the training view builds (``dexteleop-train``): the forces
and activations (``tactile_state``), then the task objects' poses (``object_state``,
simulation-only privileged state), each only when on; ``sim.object_pose`` is there with
``object_state`` only.

The activation is the tactile residual's contact activation (hysteresis on the force
magnitude, :class:`~dexteleop.residual.contact_state.ContactState` with the
default residual parameters), as the recorder stores it.

Actions are the 56 joint targets [rad] (``action`` in the datasets). Each step advances
1/fps s. Trials: ``reset(seed=k)`` runs trial ``k`` of the task (per-trial physics and,
with ``vary_start``, the objects' start drawn from ``(trial_seed, k)``: ``task.set_trial``);
``reset()`` without a seed repeats the last trial (nominal physics before any).
``info["is_success"]`` is True once every stage of the task's stage detector passed
(the episode then terminates); ``info["stages"]`` holds the per-stage flags; the reward
is the fraction of stages passed so far.
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from dexteleop.configs.residual import ResidualConfig
from dexteleop.datasets.tactile_features import environment_dim, environment_vector
from dexteleop.errors import ConfigError
from dexteleop.models.bimanual_constants import JOINT_KEYS, NUM_FINGERTIPS, NUM_JOINTS
from dexteleop.residual.contact_state import ContactState, readings_from_observation
from dexteleop.robots import DexTeleopBimanual
from dexteleop.robots.config_dexteleop_bimanual import DexTeleopBimanualConfig, SimCameraConfig
from dexteleop.tasks import make_task

STATE_KEY = "agent_pos"
ENV_STATE_KEY = "environment_state"
FORCE_KEY = "tactile.force"
CONTACT_KEY = "tactile.contact_point"
ACTIVATION_KEY = "tactile.activation"
OBJECT_POSE_KEY = "sim.object_pose"
PIXELS_KEY = "pixels"


class DexTeleopEnv(gym.Env):
    """The simulated robot and one task as a gymnasium environment (see the module docstring).

    Args:
        task: registered task name (``ball_assembly``, ``stir_in_cup``, ...).
        fps: control rate [Hz].
        cameras: camera name -> size, as ``--robot.cameras`` (``head``, ``left_wrist``,
            ``right_wrist``); empty for no images.
        trial_seed: seed of the per-trial physics draw.
        render_camera: camera shown by :meth:`render` (videos of ``lerobot-eval``).
        render_size: (width, height) of :meth:`render` [px].
        residual: parameters of the contact activation (default residual parameters).
        render_mode: only ``"rgb_array"``.
        vary_start: each trial also draws the objects' start poses within the task's start
            ranges (as the demonstrations of ``dexteleop-collect``); off: nominal start.
        tactile_state: forces and activations in ``environment_state``.
        object_state: the objects' poses in ``environment_state`` and ``sim.object_pose``.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(
        self,
        task: str = "ball_assembly",
        fps: int = 30,
        cameras: dict[str, Any] | None = None,
        trial_seed: int = 0,
        render_camera: str = "head",
        render_size: tuple[int, int] = (320, 240),
        residual: ResidualConfig | None = None,
        render_mode: str | None = "rgb_array",
        vary_start: bool = True,
        tactile_state: bool = True,
        object_state: bool = False,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ConfigError(f"render_mode={render_mode!r}; expected 'rgb_array'")
        cams = {name: camera_config(name, c) for name, c in (cameras or {}).items()}
        self.task_name = task
        self.vary_start = bool(vary_start)
        self.tactile_state = bool(tactile_state)
        self.object_state = bool(object_state)
        self.robot_config = DexTeleopBimanualConfig(
            fps=fps, cameras=cams, task=task, object_state=self.object_state
        )
        self.sim_task = make_task(task)
        self.robot = DexTeleopBimanual(self.robot_config, task=self.sim_task)
        self.trial_seed = int(trial_seed)
        self.render_mode = render_mode
        self.render_camera = render_camera
        self.render_size = (int(render_size[0]), int(render_size[1]))
        self.metadata = {**self.metadata, "render_fps": fps}
        self.contact = ContactState(residual or ResidualConfig())
        # LeRobot's rollout reads these two (task text for language-conditioned policies).
        self.task = task
        self.task_description = self.sim_task.instruction
        self.trial: int | None = None
        self.last_robot_observation: dict[str, Any] = {}
        self._renderer: Any = None
        pose_dim = len(self.robot.object_pose_keys)
        env_dim = environment_dim(self.tactile_state, pose_dim)
        obs_spaces: dict[str, gym.Space] = {
            STATE_KEY: _box(NUM_JOINTS),
            FORCE_KEY: _box(3 * NUM_FINGERTIPS),
            CONTACT_KEY: _box(3 * NUM_FINGERTIPS),
            ACTIVATION_KEY: gym.spaces.Box(0.0, 1.0, (NUM_FINGERTIPS,), np.float32),
        }
        if env_dim:
            obs_spaces[ENV_STATE_KEY] = _box(env_dim)
        if pose_dim:
            obs_spaces[OBJECT_POSE_KEY] = _box(pose_dim)
        if cams:
            obs_spaces[PIXELS_KEY] = gym.spaces.Dict(
                {
                    name: gym.spaces.Box(0, 255, (c.height, c.width, 3), np.uint8)
                    for name, c in cams.items()
                }
            )
        self.observation_space = gym.spaces.Dict(obs_spaces)
        self.robot.connect()
        lower, upper = self.robot.sim.joint_limits()
        self.action_space = gym.spaces.Box(
            lower.astype(np.float32), upper.astype(np.float32), dtype=np.float32
        )

    # ------------------------------------------------------------------ gym API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        """Start trial ``seed`` (or ``options["trial"]``); see the module docstring."""
        super().reset(seed=seed)
        trial = (options or {}).get("trial", seed)
        if trial is not None:
            self.trial = int(trial)
        self.sim_task.set_trial(self.trial, self.trial_seed, vary_start=self.vary_start)
        self.robot.reset()
        self.contact.reset()
        obs = self._observe()
        return obs, self._info()

    def step(
        self, action: NDArray[np.floating]
    ) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        """Send 56 joint targets [rad] and advance one control period."""
        q = np.asarray(action, dtype=np.float64).reshape(-1)
        if q.shape != (NUM_JOINTS,):
            raise ConfigError(f"action has shape {np.shape(action)}; expected ({NUM_JOINTS},)")
        self.robot.send_action(dict(zip(JOINT_KEYS, q.tolist(), strict=True)))
        obs = self._observe()
        info = self._info()
        passed = info["stages"]
        reward = float(np.mean(list(passed.values()))) if passed else 0.0
        return obs, reward, bool(info["is_success"]), False, info

    def render(self) -> NDArray[np.uint8]:
        """The render camera as an (H, W, 3) uint8 image."""
        import mujoco

        sim = self.robot.sim
        if self._renderer is None:
            width, height = self.render_size
            self._renderer = mujoco.Renderer(sim.model, height=height, width=width)
        self._renderer.update_scene(sim.data, camera=self.render_camera)
        return self._renderer.render()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self.robot.is_connected:
            self.robot.disconnect()

    # ---------------------------------------------------------------- helpers
    def stage_result(self) -> dict[str, Any]:
        """The stage detector's result so far (``StageResult.as_dict()``)."""
        return dict(self.robot.episode_metadata().get("stages", {}))

    def episode_metadata(self) -> dict[str, Any]:
        """Trial physics, start poses and stages reached, for the rollout dataset."""
        meta = self.robot.episode_metadata()
        meta["trial"] = {
            "index": self.trial,
            "seed": self.trial_seed,
            "vary_start": self.vary_start,
        }
        return meta

    def _observe(self) -> dict[str, Any]:
        raw = self.robot.get_observation()
        self.last_robot_observation = raw
        readings = readings_from_observation(raw)
        activation = self.contact.compute(readings.forces_world, readings.points_world).weights
        force = readings.forces_world.reshape(-1).astype(np.float32)
        keys = self.robot.object_pose_keys
        pose = np.fromiter((raw[k] for k in keys), np.float32, len(keys))
        obs: dict[str, Any] = {
            STATE_KEY: readings.q_measured.astype(np.float32),
            FORCE_KEY: force,
            CONTACT_KEY: readings.points_world.reshape(-1).astype(np.float32),
            ACTIVATION_KEY: np.asarray(activation, dtype=np.float32),
        }
        if ENV_STATE_KEY in self.observation_space.spaces:
            obs[ENV_STATE_KEY] = environment_vector(
                force, activation, pose, self.tactile_state, self.object_state
            )
        if keys:
            obs[OBJECT_POSE_KEY] = pose
        if self.robot_config.cameras:
            obs[PIXELS_KEY] = {name: raw[name] for name in self.robot_config.cameras}
        return obs

    def _info(self) -> dict[str, Any]:
        result = self.stage_result()
        stages = {name: bool(s["passed"]) for name, s in result.get("stages", {}).items()}
        return {
            "is_success": bool(result.get("success", False)),
            "stages": stages,
            "trial": self.trial,
        }


def _box(n: int) -> gym.spaces.Box:
    return gym.spaces.Box(-np.inf, np.inf, (n,), np.float32)


def camera_config(name: str, value: Any) -> SimCameraConfig:
    """A camera size from a ``SimCameraConfig``, a ``{width, height}`` dict or a pair."""
    if isinstance(value, SimCameraConfig):
        return value
    if isinstance(value, dict):
        return SimCameraConfig(**value)
    if isinstance(value, tuple | list) and len(value) == 2:
        return SimCameraConfig(width=int(value[0]), height=int(value[1]))
    raise ConfigError(
        f"camera {name!r} is {value!r}; expected a SimCameraConfig, a dict of width/height "
        "or a (width, height) pair"
    )
