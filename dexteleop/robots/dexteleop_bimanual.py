"""LeRobot ``Robot``: two UR7e arms with 22-DoF Sharpa Wave hands (56 joints).

Features (flat dotted keys, as LeRobot robots use):

- observation: ``<joint>.pos`` [rad] for the 56 joints; per fingertip ``<tip>.force_{x,y,z}``
  (contact force on the fingertip, world frame, N) and ``<tip>.contact_{x,y,z}`` (contact
  point, world frame, m; the pad centre when not in contact); one ``(H, W, 3)`` image per
  configured camera.
- action: ``<joint>.pos`` targets [rad]. ``send_action`` enforces joint limits and a
  per-tick slew limit and returns what was actually sent.
"""

from __future__ import annotations

import logging
import time
from functools import cached_property
from typing import Any

import numpy as np
from lerobot.robots.robot import Robot
from lerobot.utils.errors import DeviceAlreadyConnectedError, DeviceNotConnectedError
from numpy.typing import NDArray

from dexteleop.errors import ActionError, ConfigError
from dexteleop.robots.action_limiter import ActionLimiter
from dexteleop.robots.config_dexteleop_bimanual import DexTeleopBimanualConfig
from dexteleop.robots.models.bimanual_constants import (
    ARM_SLICES,
    FINGERTIPS,
    HAND_SLICES,
    JOINT_NAMES,
    NUM_JOINTS,
)
from dexteleop.robots.models.sharpa_wave_constants import HAND_JOINTS, SIDES
from dexteleop.robots.models.ur7e_constants import JOINT_VELOCITY
from dexteleop.robots.robot_backend import RobotBackend
from dexteleop.robots.sim.sim_task import SimTask

logger = logging.getLogger(__name__)

JOINT_KEYS: tuple[str, ...] = tuple(f"{n}.pos" for n in JOINT_NAMES)
FORCE_KEYS: tuple[tuple[str, str, str], ...] = tuple(
    (f"{t}.force_x", f"{t}.force_y", f"{t}.force_z") for t in FINGERTIPS
)
CONTACT_KEYS: tuple[tuple[str, str, str], ...] = tuple(
    (f"{t}.contact_x", f"{t}.contact_y", f"{t}.contact_z") for t in FINGERTIPS
)


def rated_joint_velocity() -> NDArray[np.float64]:
    """Rated speed of each of the 56 joints [rad/s] (UR arm and Sharpa hand figures)."""
    v = np.empty(NUM_JOINTS)
    for side in SIDES:
        v[ARM_SLICES[side]] = JOINT_VELOCITY
        v[HAND_SLICES[side]] = [j.velocity for j in HAND_JOINTS[side]]
    return v


class DexTeleopBimanual(Robot):
    """The bimanual UR7e + Sharpa Wave robot, simulated in MuJoCo or (later) real."""

    config_class = DexTeleopBimanualConfig
    name = "dexteleop_bimanual"

    def __init__(self, config: DexTeleopBimanualConfig, task: SimTask | None = None) -> None:
        """``task`` overrides ``config.task`` with a task object (e.g. one outside the registry)."""
        super().__init__(config)
        self.config = config
        self._task = task
        self.cameras: dict[str, Any] = dict(config.cameras)
        # The backend while connected (the MuJoCo ``BimanualSim`` for backend="sim").
        self.sim: RobotBackend | Any = None
        self.limiter: ActionLimiter | None = None
        self._tactile_rng = np.random.default_rng(config.tactile.seed)
        self._last_tick_wall: float | None = None
        self._stages: Any = None  # incremental stage detector of the simulated task

    # ----------------------------------------------------------------- features
    @cached_property
    def observation_features(self) -> dict[str, type | tuple[int, int, int]]:
        features: dict[str, type | tuple[int, int, int]] = dict.fromkeys(JOINT_KEYS, float)
        for force_keys, contact_keys in zip(FORCE_KEYS, CONTACT_KEYS, strict=True):
            features.update(dict.fromkeys(force_keys, float))
            features.update(dict.fromkeys(contact_keys, float))
        for name, cam in self.config.cameras.items():
            features[name] = (cam.height, cam.width, 3)
        return features

    @cached_property
    def action_features(self) -> dict[str, type]:
        return dict.fromkeys(JOINT_KEYS, float)

    # --------------------------------------------------------------- connection
    @property
    def is_connected(self) -> bool:
        return self.sim is not None

    @property
    def is_calibrated(self) -> bool:
        # Joint encoders are absolute on both the UR arms and the Sharpa hands.
        return True

    def calibrate(self) -> None:
        """Nothing to calibrate: absolute encoders (operator calibration lives in the teleop)."""

    def configure(self) -> None:
        """No runtime configuration beyond the config dataclass."""

    def connect(self, calibrate: bool = True) -> None:
        if self.is_connected:
            raise DeviceAlreadyConnectedError(f"{self} is already connected")
        if self.config.backend != "sim":
            raise ConfigError(
                f"robot.backend={self.config.backend!r} is not available in this release: the "
                "real backend needs the UR RTDE and Sharpa SDK drivers; use backend='sim'"
            )
        from dexteleop.robots.sim.sim_factory import make_bimanual_sim

        self.sim = make_bimanual_sim(self.config, task=self._task)
        self.sim.reset()
        q = self.sim.joint_positions()
        lower, upper = self.sim.joint_limits()
        max_step = rated_joint_velocity() * self.config.max_joint_velocity_scale / self.config.fps
        self.limiter = ActionLimiter(lower, upper, max_step)
        self.limiter.reset(q)
        self._start_stage_tracking()
        self._last_tick_wall = None
        logger.info(
            "%s connected (sim, %d Hz, cameras %s)", self, self.config.fps, list(self.cameras)
        )

    def disconnect(self) -> None:
        if not self.is_connected:
            raise DeviceNotConnectedError(f"{self} is not connected")
        self.sim.close()
        self.sim = None
        self.limiter = None

    def reset(self) -> None:
        """Put the robot (and the task objects) back to the start of an episode."""
        self._require_connected()
        self.sim.reset()
        assert self.limiter is not None
        self.limiter.reset(self.sim.joint_positions())
        self._start_stage_tracking()

    def scene_layout(self) -> dict[str, NDArray[np.float64]] | None:
        """Where the simulated task's objects start (world, m), or None without a task.

        This is what an operator sees on the table; control code gets it only through
        the operator (the scripted operator plans from it), never from the simulator.
        """
        self._require_connected()
        task = self.sim.task
        return task.initial_keypoints() if hasattr(task, "initial_keypoints") else None

    # ------------------------------------------------------------------ runtime
    def get_observation(self) -> dict[str, Any]:
        self._require_connected()
        obs: dict[str, Any] = dict(
            zip(JOINT_KEYS, self.sim.joint_positions().tolist(), strict=True)
        )
        forces, points = self.read_tactile()
        for i in range(len(FINGERTIPS)):
            obs.update(zip(FORCE_KEYS[i], forces[i].tolist(), strict=True))
            obs.update(zip(CONTACT_KEYS[i], points[i].tolist(), strict=True))
        for name in self.cameras:
            obs[name] = self.sim.render(name)
        return obs

    def read_tactile(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Fingertip forces (10, 3) [N] and contact points (10, 3) [m], world frame.

        Forces pass through the optional sensor model (noise, saturation).
        """
        self._require_connected()
        forces, points, _ = self.sim.tactile()
        cfg = self.config.tactile
        if cfg.noise_std > 0.0:
            forces = forces + self._tactile_rng.normal(0.0, cfg.noise_std, forces.shape)
        if cfg.saturation > 0.0:
            norm = np.linalg.norm(forces, axis=1, keepdims=True)
            forces = forces * np.minimum(1.0, cfg.saturation / np.maximum(norm, 1e-12))
        return forces, points

    def send_action(self, action: dict[str, Any]) -> dict[str, float]:
        """Validate, limit and apply 56 joint targets; returns the targets actually sent."""
        self._require_connected()
        q = self.action_to_array(action)
        assert self.limiter is not None
        sent = self.limiter.apply(q)
        self._pace()
        self.sim.step(sent)
        if self._stages is not None:
            self._stages.update(self.sim.task.state(self.sim.model, self.sim.data))
        return dict(zip(JOINT_KEYS, sent.tolist(), strict=True))

    def episode_metadata(self) -> dict[str, Any]:
        """Simulated task facts for the episode metadata: the trial's physics, the start
        poses and the stages reached so far (ground truth for evaluation, never for control)."""
        self._require_connected()
        task = self.sim.task
        if task is None or not hasattr(task, "metadata"):
            return {}
        meta: dict[str, Any] = {"sim_task": task.metadata()}
        if self._stages is not None:
            meta["stages"] = self._stages.result().as_dict()
        return meta

    def _start_stage_tracking(self) -> None:
        task = self.sim.task if self.sim is not None else None
        self._stages = task.stage_detector() if hasattr(task, "stage_detector") else None

    @staticmethod
    def action_to_array(action: dict[str, Any]) -> NDArray[np.float64]:
        """The 56-vector of an action dict; raises :class:`ActionError` naming bad keys."""
        if not isinstance(action, dict):
            raise ActionError(
                f"action must be a dict of {NUM_JOINTS} '<joint>.pos' floats; "
                f"got {type(action).__name__}"
            )
        missing = [k for k in JOINT_KEYS if k not in action]
        unknown = sorted(k for k in action if k not in _JOINT_KEY_SET)
        if missing or unknown:
            raise ActionError(
                f"action keys do not match: missing {missing[:5]}"
                f"{'...' if len(missing) > 5 else ''} "
                f"({len(missing)} in all), unknown {unknown[:5]}; expected the {NUM_JOINTS} keys "
                f"'<joint>.pos' such as {JOINT_KEYS[0]!r}"
            )
        try:
            q = np.array([float(action[k]) for k in JOINT_KEYS])
        except (TypeError, ValueError) as exc:
            raise ActionError(f"action values must be numbers: {exc}") from None
        bad = [JOINT_KEYS[i] for i in np.flatnonzero(~np.isfinite(q))]
        if bad:
            raise ActionError(f"action has non-finite values for {bad}; nothing was sent")
        return q

    def _pace(self) -> None:
        if not self.config.realtime:
            return
        now = time.perf_counter()
        if self._last_tick_wall is not None:
            wait = self._last_tick_wall + 1.0 / self.config.fps - now
            if wait > 0:
                time.sleep(wait)
        self._last_tick_wall = time.perf_counter()

    def _require_connected(self) -> None:
        if not self.is_connected:
            raise DeviceNotConnectedError(f"{self} is not connected. Run `.connect()` first.")


_JOINT_KEY_SET = frozenset(JOINT_KEYS)
