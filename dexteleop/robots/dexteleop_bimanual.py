"""LeRobot ``Robot``: two UR7e arms with 22-DoF Sharpa Wave hands (56 joints).

Features (flat dotted keys, as LeRobot robots use):

- observation: ``<joint>.pos`` [rad] for the 56 joints; per fingertip ``<tip>.force_{x,y,z}``
  (contact force on the fingertip, world frame, N) and ``<tip>.contact_{x,y,z}`` (contact
  point, world frame, m; the pad centre when not in contact); with ``tactile.images``, per
  fingertip ``<tip>.deform`` (240, 240, 3) uint8 deformation map; one ``(H, W, 3)`` image
  per configured camera.
- action: ``<joint>.pos`` targets [rad]. ``send_action`` enforces joint limits and a
  per-tick slew limit, then the safety checks (wrist workspace, arm-arm distance,
  fingertip-force hold), and returns what was actually sent.

Both backends run the same code: a :class:`DriverBackend` of two arm and two hand drivers
(MuJoCo drivers for ``backend=sim``; UR RTDE and the Sharpa SDK for ``backend=real``).
"""

from __future__ import annotations

import logging
import math
import numbers
import time
from collections.abc import Callable
from functools import cached_property
from typing import Any

import numpy as np
from lerobot.robots.robot import Robot
from lerobot.utils.errors import DeviceAlreadyConnectedError, DeviceNotConnectedError
from numpy.typing import NDArray

from dexteleop.errors import ActionError, HardwareError
from dexteleop.models.bimanual_constants import (
    ARM_SLICES,
    CONTACT_KEYS,
    DEFORM_KEYS,
    FINGERTIPS,
    FORCE_KEYS,
    HAND_SLICES,
    JOINT_KEYS,
    JOINT_NAMES,
    NUM_FINGERTIPS,
    NUM_JOINTS,
)
from dexteleop.models.sharpa_wave_constants import DEFORM_SHAPE, HAND_JOINTS, SIDES
from dexteleop.models.ur7e_constants import JOINT_VELOCITY
from dexteleop.realtime_priority import HELPER_NICE
from dexteleop.robots.action_limiter import ActionLimiter
from dexteleop.robots.config_dexteleop_bimanual import DexTeleopBimanualConfig
from dexteleop.robots.drivers.driver_backend import DriverBackend
from dexteleop.robots.safety.safety_monitor import SafetyMonitor
from dexteleop.sim.sim_task import SimTask
from dexteleop.tasks.task_registry import object_pose_names

logger = logging.getLogger(__name__)


def rated_joint_velocity() -> NDArray[np.float64]:
    """Rated speed of each of the 56 joints [rad/s] (UR arm and Sharpa hand figures)."""
    v = np.empty(NUM_JOINTS)
    for side in SIDES:
        v[ARM_SLICES[side]] = JOINT_VELOCITY
        v[HAND_SLICES[side]] = [j.velocity for j in HAND_JOINTS[side]]
    return v


class DexTeleopBimanual(Robot):
    """The bimanual UR7e + Sharpa Wave robot, simulated in MuJoCo or real.

    Args:
        config: robot settings.
        task: overrides ``config.task`` with a task object (e.g. one outside the registry).
        real_backend: builds the real backend (default
            :func:`~dexteleop.robots.drivers.backend_factory.make_real_backend`); tests pass
            one with the hardware boundary faked.
        confirm: asks the operator a yes/no question at start-up (default: the terminal).
    """

    config_class = DexTeleopBimanualConfig
    name = "dexteleop_bimanual"

    def __str__(self) -> str:
        # LeRobot's default reads "None <Class>" when no --robot.id / --teleop.id is given.
        return self.__class__.__name__ + (f" {self.id!r}" if self.id else "")

    def __init__(
        self,
        config: DexTeleopBimanualConfig,
        task: SimTask | None = None,
        *,
        real_backend: Callable[[DexTeleopBimanualConfig], Any] | None = None,
        confirm: Callable[[str], bool] | None = None,
    ) -> None:
        super().__init__(config)
        self.config = config
        self._task = task
        self._real_backend = real_backend
        self._confirm = confirm or _ask_terminal
        self.cameras: dict[str, Any] = dict(config.cameras)
        # The MuJoCo ``BimanualSim`` while connected with backend="sim" (None on hardware).
        self.sim: Any = None
        # The drivers behind both backends while connected.
        self.backend: DriverBackend | None = None
        self.limiter: ActionLimiter | None = None
        self.safety: SafetyMonitor | None = None
        self._tactile_rng = np.random.default_rng(config.tactile.seed)
        self._last_tick_wall: float | None = None
        self._stages: Any = None  # incremental stage detector of the simulated task
        self._task_state: Any = None  # the task state it saw last
        self._last_forces: NDArray[np.float64] | None = None
        self._forces_fresh = False  # a tactile reading was taken since the last command
        self._fault: str | None = None
        self._safety_log: list[dict[str, Any]] = []
        # Safety events under way: (kind, side) -> commands they have lasted. A hold lasts
        # many ticks; the log says when it starts and ends, the MCAP log has every tick.
        self._ongoing: dict[tuple[str, str], int] = {}
        self._home = np.zeros(NUM_JOINTS)

    # ----------------------------------------------------------------- features
    @cached_property
    def observation_features(self) -> dict[str, type | tuple[int, int, int]]:
        features: dict[str, type | tuple[int, int, int]] = dict.fromkeys(JOINT_KEYS, float)
        for i in range(NUM_FINGERTIPS):
            force_keys, contact_keys = (
                FORCE_KEYS[3 * i : 3 * i + 3],
                CONTACT_KEYS[3 * i : 3 * i + 3],
            )
            features.update(dict.fromkeys(force_keys, float))
            features.update(dict.fromkeys(contact_keys, float))
        if self.config.tactile.images:
            features.update(dict.fromkeys(DEFORM_KEYS, (*DEFORM_SHAPE, 3)))
        for name, cam in self.config.cameras.items():
            features[name] = (cam.height, cam.width, 3)
        features.update(dict.fromkeys(self.object_pose_keys, float))
        return features

    @cached_property
    def object_pose_keys(self) -> tuple[str, ...]:
        """Observation keys of the task objects' poses (``robot.object_state``; else empty)."""
        if not self.config.object_state or self.config.task is None:
            return ()
        return object_pose_names(self.config.task)

    @cached_property
    def action_features(self) -> dict[str, type]:
        return dict.fromkeys(JOINT_KEYS, float)

    # --------------------------------------------------------------- connection
    @property
    def is_connected(self) -> bool:
        return self.backend is not None

    @property
    def is_calibrated(self) -> bool:
        # Joint encoders are absolute on both the UR arms and the Sharpa hands.
        return True

    def calibrate(self) -> None:
        """Nothing to calibrate: absolute encoders (operator calibration lives in the teleop)."""

    def configure(self) -> None:
        """No runtime configuration beyond the config dataclass."""

    def connect(self, calibrate: bool = True) -> None:
        """Connect the backend. On hardware this is the start-up sequence: connect, check
        robot mode and safety status, move home slowly after confirmation (the operator
        then engages the teleoperator)."""
        if self.is_connected:
            raise DeviceAlreadyConnectedError(f"{self} is already connected")
        # A real robot imports no simulator, a simulated one no hardware driver.
        if self.config.backend == "sim":
            from dexteleop.robots.drivers.backend_factory import make_sim_backend
            from dexteleop.robots.sim_factory import make_bimanual_sim

            sim = make_bimanual_sim(self.config, task=self._task)
            backend = make_sim_backend(sim, dry_run=self.config.dry_run)
            model = sim.model
        else:
            from dexteleop.robots.drivers.backend_factory import make_real_backend

            factory = self._real_backend or make_real_backend
            backend, model = factory(self.config)
            sim = None
        backend.connect()
        try:
            if sim is not None:
                backend.reset()
            else:
                self._check_hardware(backend)
            lower, upper = backend.joint_limits()
            max_step = (
                rated_joint_velocity() * self.config.max_joint_velocity_scale / self.config.fps
            )
            self.limiter = ActionLimiter(lower, upper, max_step)
            self.limiter.reset(backend.joint_positions())
            self.safety = SafetyMonitor(self.config.safety, model, lower, upper)
        except BaseException:
            backend.close()
            raise
        self.sim, self.backend = sim, backend
        adr = model.jnt_qposadr[[model.joint(n).id for n in JOINT_NAMES]]
        self._home = np.asarray(model.key("home").qpos, dtype=float)[adr].copy()
        self._fault = None
        self._start_stage_tracking()
        self._last_tick_wall = None
        if sim is None and self.config.real.move_home:
            try:
                self.move_home()
            except BaseException:
                self.disconnect()
                raise
        logger.info(
            "%s connected (%s%s, %d Hz, cameras %s)",
            self,
            self.config.backend,
            ", dry run" if self.config.dry_run else "",
            self.config.fps,
            list(self.cameras),
        )

    def _check_hardware(self, backend: DriverBackend) -> None:
        """Start-up check: both arms running with normal safety status, hands answering."""
        fault = backend.fault()
        if fault is not None:
            raise HardwareError(
                f"robot not ready: {fault}. Power the arms on and release the brakes, clear "
                "any protective or emergency stop on the teach pendant, put the controllers "
                "in remote control, then connect again"
            )

    def move_home(self, speed: float | None = None) -> bool:
        """Move slowly to the home pose through the normal (limited, safety-checked) path.

        Asks for confirmation first on hardware (``robot.real.confirm_home``); returns
        whether the robot moved. Joint speed at most ``speed`` [rad/s] (default
        ``robot.real.home_speed``), also after a tick the safety layer held; gives up with
        a warning if it is held for 3 s beyond the ramp's own duration.
        """
        self._require_connected()
        assert self.backend is not None and self.limiter is not None
        speed = self.config.real.home_speed if speed is None else speed
        q0 = self.backend.joint_positions()
        dist = float(np.max(np.abs(self._home - q0)))
        if dist < 1e-3:
            return False
        if self.sim is None and self.config.real.confirm_home:
            question = (
                f"Move both arms and hands to the home pose (largest joint move "
                f"{math.degrees(dist):.0f} deg at <= {math.degrees(speed):.0f} deg/s)? "
                "Clear the workspace first. [y/N] "
            )
            if not self._confirm(question):
                logger.warning("move to home declined: the robot stays where it is")
                return False
        step = speed / self.config.fps
        # Room for ticks a safety hold or fault keeps in place (3 s), then give up.
        max_ticks = math.ceil(dist / step) + math.ceil(3.0 * self.config.fps)
        self.limiter.reset(q0)
        q = q0
        for _ in range(max_ticks):
            # Each target is one step from what was actually sent, straight towards home:
            # a tick the safety layer held is not made up later at more than ``speed``.
            left = self._home - q
            far = float(np.max(np.abs(left)))
            if far == 0.0:
                break
            q = self._send(self._home if far <= step * (1 + 1e-9) else q + left * (step / far))
            if self.sim is None:
                time.sleep(1.0 / self.config.fps)
        else:
            logger.warning(
                "move to home stopped %.3f rad short after %d ticks: the safety layer held "
                "the robot (drain_hardware_log() says why)",
                float(np.max(np.abs(self._home - q))),
                max_ticks,
            )
        if self.sim is None and not self.config.dry_run:
            # Keep the target alive until the arms arrive (the servo watchdog would brake
            # them where they are otherwise).
            deadline = time.monotonic() + 3.0
            while time.monotonic() < deadline:
                if np.max(np.abs(self.backend.joint_positions() - self._home)) < 1e-3:
                    break
                self._send(self._home)
                time.sleep(1.0 / self.config.fps)
        return True

    def disconnect(self) -> None:
        if not self.is_connected:
            raise DeviceNotConnectedError(f"{self} is not connected")
        assert self.backend is not None
        self.backend.close()
        self.backend = None
        self.sim = None
        self.limiter = None
        self.safety = None

    def reset(self) -> None:
        """Start an episode: the sim puts the robot and task objects back; on hardware
        nothing moves (the operator resets the scene) and limits restart from the
        measured joints."""
        self._require_connected()
        assert self.backend is not None and self.limiter is not None
        self.backend.reset()
        self.limiter.reset(self.backend.joint_positions())
        self._last_forces = None
        self._ongoing.clear()
        self._start_stage_tracking()

    def scene_layout(self) -> dict[str, NDArray[np.float64]] | None:
        """Where the simulated task's objects start (world, m), or None without a task.

        This is what an operator sees on the table; control code gets it only through
        the operator (the scripted operator plans from it), never from the simulator.
        """
        self._require_connected()
        task = self.sim.task if self.sim is not None else None
        return task.initial_keypoints() if hasattr(task, "initial_keypoints") else None

    # ------------------------------------------------------------------ runtime
    def get_observation(self) -> dict[str, Any]:
        obs = self.get_state_observation()
        for name in self.cameras:
            obs[name] = self.backend.render(name)
        return obs

    def get_state_observation(self) -> dict[str, Any]:
        """The observation without camera images: joints and tactile (what control needs)."""
        self._require_connected()
        assert self.backend is not None
        q = self.backend.joint_positions()
        obs: dict[str, Any] = dict(zip(JOINT_KEYS, q.tolist(), strict=True))
        forces, points = self.read_tactile(q)
        for i in range(len(FINGERTIPS)):
            obs.update(zip(FORCE_KEYS[3 * i : 3 * i + 3], forces[i].tolist(), strict=True))
            obs.update(zip(CONTACT_KEYS[3 * i : 3 * i + 3], points[i].tolist(), strict=True))
        if self.config.tactile.images:
            maps = self.backend.deformation_maps()
            for key, m in zip(DEFORM_KEYS, maps, strict=True):
                # Grey level in three channels, what LeRobot's video encoding takes, as a
                # read-only view: the copy (if any) happens off the control thread.
                obs[key] = np.broadcast_to(m[:, :, None], (*DEFORM_SHAPE, 3))
        if self.object_pose_keys:
            poses = self.sim.task.object_pose_vector(self.sim.model, self.sim.data)
            obs.update(zip(self.object_pose_keys, poses.tolist(), strict=True))
        return obs

    @property
    def supports_async_images(self) -> bool:
        """Whether :meth:`request_images` can render the cameras off the control path."""
        return bool(self.cameras) and hasattr(self.sim, "render_async")

    def request_images(self, frame_index: int, jpeg_quality: int | None = None) -> Any:
        """Queue the camera images of the current state (call before ``send_action``);
        returns a ticket whose ``result()`` holds them (simulation: a render worker process
        with its own MuJoCo context renders them while the control loop steps on)."""
        self._require_connected()
        return self.sim.render_async(frame_index, jpeg_quality=jpeg_quality)

    def start_image_worker(self, nice: int = HELPER_NICE) -> float:
        """Start the render worker (``nice``: its nice increment over this process) and
        probe it; returns its render time per frame [s]."""
        self._require_connected()
        worker = self.sim.start_render_worker(nice=nice)
        times = []
        for k in range(5):
            times.append(worker.submit(-1 - k, self.sim.data).result().render_s)
        return float(np.median(times))

    def read_tactile(
        self, q: NDArray[np.float64] | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Fingertip forces (10, 3) [N] and contact points (10, 3) [m], world frame.

        Forces pass through the optional sensor model (noise, saturation). ``q``: the
        measured joints if the caller has them (pads are posed with them on hardware).
        """
        self._require_connected()
        assert self.backend is not None
        forces, points, _ = self.backend.tactile(q)
        cfg = self.config.tactile
        if cfg.noise_std > 0.0:
            forces = forces + self._tactile_rng.normal(0.0, cfg.noise_std, forces.shape)
        if cfg.saturation > 0.0:
            norm = np.linalg.norm(forces, axis=1, keepdims=True)
            forces = forces * np.minimum(1.0, cfg.saturation / np.maximum(norm, 1e-12))
        self._last_forces = forces
        self._forces_fresh = True
        return forces, points

    def send_action(self, action: dict[str, Any]) -> dict[str, float]:
        """Validate, limit, safety-check and apply 56 joint targets; returns those sent.

        While an arm reports a fault (protective or emergency stop, lost link, not
        running) nothing is commanded and the previous targets are returned; when the
        fault clears, limits restart from the measured joints.
        """
        self._require_connected()
        sent = self.send_joint_array(self.action_to_array(action))
        return dict(zip(JOINT_KEYS, sent.tolist(), strict=True))

    def send_joint_array(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """:meth:`send_action` for a (56,) target array [rad] in canonical joint order.

        The same limits and safety checks without the per-key dict round trip (the replay
        evaluation sends every tick this way); returns the targets sent (56,).
        """
        self._require_connected()
        q = np.asarray(q, dtype=float)
        if q.shape != (NUM_JOINTS,):
            raise ActionError(f"joint targets have shape {q.shape}; expected ({NUM_JOINTS},)")
        if not np.isfinite(q).all():
            bad = [JOINT_KEYS[i] for i in np.flatnonzero(~np.isfinite(q))]
            raise ActionError(f"action has non-finite values for {bad}; nothing was sent")
        sent = self._send(q)
        if self._stages is not None:
            self._task_state = self.sim.task.state(self.sim.model, self.sim.data)
            self._stages.update(self._task_state)
        return sent

    @property
    def task_state(self) -> Any:
        """Simulated task ground truth after the last command (what the stage tracking saw),
        or None before the first command, on hardware and without a task. Evaluation only."""
        return self._task_state

    def stage_result(self) -> Any:
        """Stages the simulated task passed since :meth:`reset` (None without a task)."""
        return self._stages.result() if self._stages is not None else None

    def _send(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """Limiter, fault gate, safety checks, backend step; returns the targets sent."""
        assert self.backend is not None and self.limiter is not None and self.safety is not None
        fault = self.backend.fault() if self.sim is None else None
        if fault != self._fault:
            self._log_safety(
                "fault" if fault is not None else "fault_cleared", "both", 0.0, fault or ""
            )
            if fault is None:
                # Restart from where the arms stopped, not from the last target.
                self.limiter.reset(self.backend.joint_positions())
            self._fault = fault
        if fault is not None:
            prev = self.limiter.previous
            return prev.copy() if prev is not None else self.backend.joint_positions()
        prev = self.limiter.previous
        prev = prev.copy() if prev is not None else self.backend.joint_positions()
        limited = self.limiter.apply(q)
        if self._last_forces is None or not self._forces_fresh:
            # No tactile reading since the last command (a replay sends actions without
            # observing): read one, or the fingertip-force hold would act on stale forces.
            self.read_tactile()
        self._forces_fresh = False
        safe, events = self.safety.check(prev, limited, self._last_forces)
        for e in events:
            self._log_safety(e.kind, e.side, e.value, e.detail)
        self._track_ongoing({(e.kind, e.side) for e in events})
        if events:
            self.limiter.previous = safe.copy()
        self._pace()
        self.backend.step(safe)
        return safe

    def _log_safety(self, kind: str, side: str, value: float, detail: str) -> None:
        if (kind, side) in self._ongoing:
            logger.debug("%s: %s", kind, detail)  # said when it started
        elif kind in ("fault", "force_hold", "workspace", "arm_distance"):
            logger.warning("%s: %s", kind, detail)
        else:
            logger.info("%s: %s", kind, detail)
        self._safety_log.append(
            {
                "t_monotonic": time.monotonic(),
                "kind": kind,
                "side": side,
                "value": float(value),
                "detail": detail,
            }
        )

    def _track_ongoing(self, now: set[tuple[str, str]]) -> None:
        """Count the commands each event has lasted; say when one ends."""
        for key in list(self._ongoing):
            if key not in now:
                kind, side = key
                n = self._ongoing.pop(key)
                logger.info("%s on the %s side ended after %d commands", kind, side, n)
        for key in now:
            self._ongoing[key] = self._ongoing.get(key, 0) + 1

    def hardware_fault(self) -> str | None:
        """The arms' current fault (protective/emergency stop, lost link...), or None.

        The record loop pauses recording while this is not None and marks the episode.
        """
        self._require_connected()
        assert self.backend is not None
        return self.backend.fault() if self.sim is None else None

    def drain_hardware_log(self) -> list[dict[str, Any]]:
        """Records since the last call, for the episode MCAP: safety events and faults
        (``kind`` force_hold, workspace, arm_distance, fault, fault_cleared) and, in a dry
        run, the commands not sent (``kind`` command)."""
        self._require_connected()
        assert self.backend is not None
        out, self._safety_log = self._safety_log, []
        for rec in self.backend.drain_commands():
            out.append({"kind": "command", **rec})
        return out

    def episode_metadata(self) -> dict[str, Any]:
        """Simulated task facts for the episode metadata: the trial's physics, the start
        poses and the stages reached so far (ground truth for evaluation, never for control)."""
        self._require_connected()
        task = self.sim.task if self.sim is not None else None
        if task is None or not hasattr(task, "metadata"):
            return {}
        meta: dict[str, Any] = {"sim_task": task.metadata()}
        if self._stages is not None:
            meta["stages"] = self._stages.result().as_dict()
        return meta

    def _start_stage_tracking(self) -> None:
        task = self.sim.task if self.sim is not None else None
        self._task_state = None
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
        values = [_real_number(action[k]) for k in JOINT_KEYS]
        wrong = [(k, action[k]) for k, v in zip(JOINT_KEYS, values, strict=True) if v is None]
        if wrong:
            shown = ", ".join(f"{k}={v!r:.40} ({type(v).__name__})" for k, v in wrong[:5])
            raise ActionError(
                f"action values must be real numbers (int or float, not str or bool); got "
                f"{shown}{' ...' if len(wrong) > 5 else ''} ({len(wrong)} in all); nothing was sent"
            )
        q = np.array(values, dtype=float)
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


def _ask_terminal(question: str) -> bool:
    """Ask a yes/no question on the terminal; anything but y/yes is no."""
    try:
        return input(question).strip().lower() in ("y", "yes")
    except EOFError:
        return False


def _real_number(v: Any) -> float | None:
    """``v`` as a float when it is a real number (numpy and 0-d tensors too), else None.

    Strings (``"0.5"``) and bools are refused: ``float()`` would accept both silently."""
    if isinstance(v, (bool, np.bool_)):
        return None
    if isinstance(v, numbers.Real):
        return float(v)
    item, shape = getattr(v, "item", None), getattr(v, "shape", None)
    if callable(item) and shape is not None and len(shape) == 0:
        x = item()
        if isinstance(x, (int, float)) and not isinstance(x, bool):
            return float(x)
    return None
