"""LeRobot ``Teleoperator``: Quest 3 hand tracking -> 56 joint targets with the tactile residual.

Per tick (``get_action``): newest tracking frame -> robot world -> per arm analytic IK of
the palm pose -> per hand DexPilot-style retargeting = ``q_tele``; engagement ramp; then
the tactile residual on the last feedback (``send_feedback(observation)``) gives
``q_final = q_tele + dq``. ``last_step`` exposes everything the recorder stores.

Safety: lost or stale tracking holds the last command per arm/hand; when tracking returns
(and on engaging) the command ramps from the robot's measured pose over ``ramp_time_s``.
Without feedback (stock ``lerobot-record`` sends none) the residual sees no contact, so
``q_final = q_tele`` within the joint and slew limits.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from lerobot.teleoperators.teleoperator import Teleoperator
from lerobot.utils.errors import DeviceAlreadyConnectedError, DeviceNotConnectedError
from numpy.typing import NDArray

from dexteleop.collector.config_dexteleop_quest import DexTeleopQuestConfig
from dexteleop.collector.engagement_ramp import EngagementRamp
from dexteleop.datasets.teleop_step import TeleopStep
from dexteleop.models.bimanual_constants import (
    ARM_SLICES,
    HAND_SLICES,
    JOINT_KEYS,
    NUM_FINGERTIPS,
    NUM_JOINTS,
)
from dexteleop.models.bimanual_scene import ARM_HOME
from dexteleop.models.sharpa_wave_constants import SIDES
from dexteleop.residual.contact_jacobians import ContactJacobians
from dexteleop.residual.contact_state import readings_from_observation
from dexteleop.residual.tactile_residual import TactileResidual
from dexteleop.retarget.arm_ik import ArmIK
from dexteleop.retarget.hand_frame import R_WRIST_HAND, compute_hand_frame
from dexteleop.retarget.hand_retargeter import HandRetargeter
from dexteleop.retarget.operator_calibration import OperatorCalibration
from dexteleop.robots import DexTeleopBimanual, DexTeleopBimanualConfig
from dexteleop.spatial import quat_to_matrix
from dexteleop.tasks.scripted_task_operator import make_scripted_operator
from dexteleop.tracking.coordinate_frames import OperatorToRobotConfig, xr_to_world
from dexteleop.tracking.tracking_frame import TrackingFrame
from dexteleop.tracking.tracking_quality import TrackingQuality
from dexteleop.tracking.tracking_source import TrackingSource

logger = logging.getLogger(__name__)


def home_configuration() -> NDArray[np.float64]:
    """The scene's home pose (56,) [rad]: arms at ``ARM_HOME``, hands open."""
    q = np.zeros(NUM_JOINTS)
    for side in SIDES:
        q[ARM_SLICES[side]] = ARM_HOME[side]
    return q


class DexTeleopQuest(Teleoperator):
    """Headset (or scripted / replayed) hand tracking to force-aware bimanual joint targets."""

    config_class = DexTeleopQuestConfig
    name = "dexteleop_quest"

    def __str__(self) -> str:
        # LeRobot's default reads "None <Class>" when no --robot.id / --teleop.id is given.
        return self.__class__.__name__ + (f" {self.id!r}" if self.id else "")

    def __init__(self, config: DexTeleopQuestConfig, source: TrackingSource | None = None) -> None:
        """``source`` overrides ``config.source`` with a ready tracking source object."""
        super().__init__(config)
        self.config = config
        self._source_override = source
        self.operator_to_robot = OperatorToRobotConfig(
            tuple(config.operator_translation), config.operator_yaw
        )
        if not hasattr(self, "operator_calibration"):  # no file: _load_calibration not run
            self.operator_calibration = OperatorCalibration()
        self.source: TrackingSource | None = None
        self.layout: dict[str, NDArray[np.float64]] | None = None
        self._seed_offset = 0
        self.ticks = 0
        self.stale_frames = 0
        self.last_step: TeleopStep | None = None
        self._reset_state()

    # ----------------------------------------------------------------- features
    @cached_property
    def action_features(self) -> dict[str, type]:
        return dict.fromkeys(JOINT_KEYS, float)

    @cached_property
    def feedback_features(self) -> dict[str, type]:
        # Measured joints and tactile, i.e. the robot's float observation keys.
        features = DexTeleopBimanual(DexTeleopBimanualConfig(cameras={})).observation_features
        return {k: v for k, v in features.items() if v is float}

    # --------------------------------------------------------------- connection
    @property
    def is_connected(self) -> bool:
        return self.source is not None

    @property
    def is_calibrated(self) -> bool:
        return True  # defaults apply without an operator calibration file

    def _load_calibration(self, fpath: Path | None = None) -> None:
        # LeRobot's base __init__ calls this when <id>.json exists and would read it as motor
        # calibration; the file holds an operator calibration (hand scale, workspace).
        self.operator_calibration = OperatorCalibration.load(fpath or self.calibration_fpath)

    def _save_calibration(self, fpath: Path | None = None) -> None:
        self.operator_calibration.save(fpath or self.calibration_fpath)

    def calibrate(self) -> None:
        """Store the current operator calibration as the teleop's calibration file."""
        self.calibration_fpath.parent.mkdir(parents=True, exist_ok=True)
        self._save_calibration()

    def configure(self) -> None:
        """Nothing to configure beyond the config dataclass."""

    def connect(self, calibrate: bool = True) -> None:
        if self.is_connected:
            raise DeviceAlreadyConnectedError(f"{self} is already connected")
        self._reset_state()
        self.source = self._make_source()
        self.source.connect()
        self.quality.reset(self.source.counters())
        if self.config.source == "quest":
            token = self.source.token  # type: ignore[attr-defined]
            cfg = self.config.quest
            print(
                f"Quest page: https://<this-machine>:{cfg.https_port}/?token={token} "
                f"(or http://localhost:{cfg.http_port}/?token={token} through adb reverse)"
            )

    def disconnect(self) -> None:
        if not self.is_connected:
            raise DeviceNotConnectedError(f"{self} is not connected")
        assert self.source is not None
        self.source.disconnect()
        self.source = None

    # ---------------------------------------------------------------- episodes
    def prepare_episode(
        self, layout: dict[str, NDArray[np.float64]] | None = None, seed_offset: int = 0
    ) -> None:
        """Start an episode: reset the filters and, for the scripted operator, re-plan the
        script from the task's object layout (what a person sees on the table), with seed
        ``scripted.seed + seed_offset``."""
        self.layout = layout
        self._seed_offset = seed_offset
        # Reset first: the scripted operator starts its clock (the tick count) at connect.
        self._reset_state()
        if self.is_connected and self.config.source == "scripted":
            assert self.source is not None
            self.source.disconnect()
            self.source = self._make_source()
            self.source.connect()
        if self.source is not None:
            self.quality.reset(self.source.counters())

    def tracking_quality(self) -> TrackingQuality:
        """The episode's tracking quality counters (reset by :meth:`prepare_episode`)."""
        return self.quality

    def on_episode_start(
        self, index: int, layout: dict[str, NDArray[np.float64]] | None = None
    ) -> None:
        """Record-loop hook: episode ``index`` starts (see :meth:`prepare_episode`).

        The scripted operator's seed advances with the episode index, so a dataset holds
        varied (yet reproducible) demonstrations.
        """
        self.prepare_episode(layout, seed_offset=index)

    @property
    def force_window(self) -> tuple[float, float]:
        """The residual's safe fingertip force window ``(f_min, f_max)`` [N]."""
        return (self.config.residual.f_min, self.config.residual.f_max)

    def engage(self) -> None:
        """Start following the operator (the command ramps from the measured pose)."""
        if not self.engaged:
            self.engaged = True
            self._ramp.start(self._hold_pose(), self._now())

    def disengage(self) -> None:
        """Stop following; the robot holds its last command."""
        self.engaged = False
        self._ramp.cancel()

    # ------------------------------------------------------------------ runtime
    def send_feedback(self, feedback: dict[str, Any]) -> None:
        """Measured joints and fingertip tactile from the robot observation."""
        self._feedback = readings_from_observation(feedback)

    def get_action(self) -> dict[str, float]:
        if not self.is_connected:
            raise DeviceNotConnectedError(f"{self} is not connected. Run `.connect()` first.")
        assert self.source is not None
        self.ticks += 1
        now = self._now()
        frame = self.source.read()
        live = frame is not None and self.config.source == "quest"
        stale = False
        if live and time.monotonic() - frame.t_monotonic > self.config.max_frame_age_s:
            # Late over Wi-Fi: drop it rather than replay a burst of old motion.
            self.stale_frames += 1
            stale = True
            frame = None
        if self.source.stream_epoch != self._epoch:
            # A new page, owner, seek or a gap in seq: ramp from the held command to the
            # new stream's pose instead of jumping (as when tracking returns).
            self._epoch = self.source.stream_epoch
            self._tracked = dict.fromkeys(SIDES, False)
            self._last_hand_t = dict.fromkeys(SIDES, None)  # a new stream: always a gap
        events = [e.kind for e in self.source.poll_events()]
        if self.config.engage == "gesture":
            if "start" in events:
                self.engage()
            if "stop" in events:
                self.disengage()
        world = xr_to_world(frame, self.operator_to_robot) if frame is not None else None
        valid = self._update_tele(world, now)
        if not self.engaged:
            q_tele = self._hold_pose()
        elif not valid.any() and self._q_cmd is not None:
            # Tracking lost: hold the last command exactly. A hand back after a longer gap
            # than ramp_after_gap_s restarts the ramp; after a shorter one, a ramp in
            # progress goes on (_update_tele).
            q_tele = self._q_cmd.copy()
        else:
            q_tele = self._ramp.apply(self._q_tele, now)
        self._q_cmd = q_tele.copy()
        q_meas = self._feedback.q_measured if self._feedback is not None else self._q_final
        if self._feedback is not None:
            fb = self._feedback
            jac = self._jacobians.compute(q_meas, fb.points_world)
            frames = None
            if self.residual.uses_fingertip_frames:
                frames = self._jacobians.fingertip_frames(q_meas)
            out = self.residual.compute(
                q_tele, q_meas, fb.forces_world, fb.points_world, jac, frames
            )
        else:
            zeros = np.zeros((NUM_FINGERTIPS, 3))
            out = self.residual.compute(q_tele, q_meas, zeros, zeros)
        self._q_final = out.q_final
        latency = time.monotonic() - frame.t_monotonic if frame is not None else 0.0
        if valid.any():
            self._last_tracked = now
        self.quality.tick(
            tracked=now - self._last_tracked <= self.config.tracking_lost_s,
            frame_used=frame is not None,
            stale=stale,
            latency_s=self._frame_latency(frame, now),
            source_counters=self.source.counters(),
        )
        self.last_step = TeleopStep(
            q_final=out.q_final.copy(),
            q_tele=q_tele,
            dq=out.dq.copy(),
            activation=np.asarray(out.contact.weights, dtype=float),
            human_joints=self._human_joints.copy(),
            human_valid=valid,
            frame_time=frame.t_monotonic if frame is not None else self._frame_time,
            latency=latency if self.config.source == "quest" else 0.0,
            engaged=self.engaged,
            events=events,
            tracking_frames=[frame] if frame is not None else [],
        )
        if frame is not None:
            self._frame_time = frame.t_monotonic
        return dict(zip(JOINT_KEYS, out.q_final.tolist(), strict=True))

    # ------------------------------------------------------------------ helpers
    def _reset_state(self) -> None:
        cfg = self.config
        self.residual = TactileResidual(cfg.residual)
        self._jacobians = ContactJacobians()
        scale = self.operator_calibration.hand_scale
        self.retargeters = {
            s: HandRetargeter(s, cfg.retarget_preset, hand_scale=scale[s]) for s in SIDES
        }
        self.arm_ik = {s: ArmIK(s, self.operator_calibration.workspace.get(s)) for s in SIDES}
        self._ramp = EngagementRamp(cfg.ramp_time_s)
        self._q_tele = home_configuration()
        self._q_final = self._q_tele.copy()
        self._q_cmd: NDArray[np.float64] | None = None
        self._feedback = None
        self._human_joints = np.zeros((2, 26, 3))
        self._tracked = dict.fromkeys(SIDES, False)
        self._last_hand_t: dict[str, float | None] = dict.fromkeys(SIDES, None)
        self._frame_time = 0.0
        self.engaged = False
        self.ticks = 0
        self._epoch = self.source.stream_epoch if self.source is not None else 0
        self._last_tracked = -float("inf")
        self.quality = TrackingQuality(1.0 / cfg.fps)
        if cfg.engage == "auto":
            self.engage()

    def _frame_latency(self, frame: TrackingFrame | None, now: float) -> float | None:
        """Arrival-to-command time of a used frame [s] (None for replay: recorded times)."""
        if frame is None or self.config.source == "mcap":
            return None
        if self.config.source == "quest":
            return time.monotonic() - frame.t_monotonic
        return max(now - frame.t_monotonic, 0.0)

    def _now(self) -> float:
        # Simulated sources run on the control tick clock so that runs are reproducible.
        if self.config.source == "quest":
            return time.monotonic()
        return self.ticks / self.config.fps

    def _hold_pose(self) -> NDArray[np.float64]:
        if self._feedback is not None:
            return np.asarray(self._feedback.q_measured, dtype=float).copy()
        return self._q_final.copy()

    def _make_source(self) -> TrackingSource:
        cfg = self.config
        if self._source_override is not None:
            return self._source_override
        # Each source's own dependencies (the server's websockets and TLS, the MCAP reader)
        # are imported only when that source is chosen.
        if cfg.source == "quest":
            from dexteleop.tracking.quest.quest_server import QuestServerConfig
            from dexteleop.tracking.quest.quest_source import QuestTrackingSource

            q = cfg.quest
            return QuestTrackingSource(
                QuestServerConfig(q.host, q.https_port, q.http_port, q.token)
            )
        if cfg.source == "mcap":
            from dexteleop.tracking.mcap.mcap_replay_source import McapReplaySource

            return McapReplaySource(cfg.mcap_path, speed=cfg.mcap_speed, clock=self._now)

        scripted = dataclasses.replace(cfg.scripted, seed=cfg.scripted.seed + self._seed_offset)
        return make_scripted_operator(scripted, self.layout, self.operator_to_robot, self._now)

    def _update_tele(self, world: TrackingFrame | None, now: float) -> NDArray[np.bool_]:
        """Update ``_q_tele`` from a world-frame frame; returns which hands were usable."""
        valid = np.zeros(2, dtype=bool)
        q_ref = self._hold_pose()
        for i, side in enumerate(SIDES):
            hand = world.hand(side) if world is not None else None
            if hand is None or not hand.usable:
                self._tracked[side] = False
                continue
            valid[i] = True
            last = self._last_hand_t[side]
            if not self._tracked[side] and (
                last is None or now - last > self.config.ramp_after_gap_s
            ):
                # Back after a real loss (or on a new stream): a pose from before the gap
                # must not blend into the first one after it, and the command ramps from
                # the held one instead of jumping to the new target.
                self.retargeters[side].reset_filter()
                if self.engaged and self._q_cmd is not None:
                    self._ramp.start(self._q_cmd, now)
            self._tracked[side] = True
            self._human_joints[i] = hand.joint_positions
            wrist = hand.wrist_pose
            T_palm = np.eye(4)
            T_palm[:3, :3] = quat_to_matrix(wrist.quat_wxyz) @ R_WRIST_HAND
            T_palm[:3, 3] = wrist.position
            arm = ARM_SLICES[side]
            ik = self.arm_ik[side].solve(T_palm, q_ref[arm])
            self._q_tele[arm] = ik.q
            local = compute_hand_frame(hand.joint_positions, side, hand.joint_quats_wxyz)
            dt = now - self._last_hand_t[side] if self._last_hand_t[side] is not None else 0.0
            self._last_hand_t[side] = now
            rt = self.retargeters[side]
            result = rt.retarget(
                local.to_local(hand.joint_positions), dt=dt or 1.0 / self.config.fps
            )
            self._q_tele[HAND_SLICES[side]] = result.q
        return valid
