"""Shared machinery of the simulated tasks: trials, reset, ground-truth state, stages.

A concrete task (one module per task) says which objects it adds to the scene, where
they start and how its stages are detected; this base turns that into the
:class:`~dexteleop.sim.sim_task.SimTask` protocol plus the ground-truth API used
by detectors, the scripted operator and the evaluation:

- ``set_trial(index, seed)`` before ``reset``: per-trial physics (same index and seed ->
  same physics for every method); ``set_trial(None)`` returns to nominal physics.
  ``vary_start=True`` also draws the objects' start poses from the task's start ranges
  (as a person lays out the table anew for each demonstration); trajectory replay keeps
  the nominal start.
- ``reset(model, data, rng)``: applies the trial physics, places the objects and lets
  them settle under gravity (robot excluded) so the start is at rest.
- ``initial_object_poses()`` / ``initial_keypoints()``: where the objects start.
- ``state(model, data)``: a :class:`TaskState`; ``stages(history)``: a :class:`StageResult`.
- ``metadata()``: task name, instruction, trial physics and initial poses for datasets.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from typing import NamedTuple

import mujoco
import numpy as np
from numpy.typing import NDArray

from dexteleop.errors import ModelError
from dexteleop.tasks.object_physics import ObjectPhysics
from dexteleop.tasks.physics_randomization import (
    ObjectPhysicsApplier,
    TrialPhysics,
    draw_trial_physics,
    nominal_physics,
    trial_rng,
)
from dexteleop.tasks.stage_detector import StageDetector
from dexteleop.tasks.stage_result import StageResult
from dexteleop.tasks.task_state import TaskState, TaskStateReader

# Objects are let settle this long at reset [s] (on a scratch copy of the state, robot
# frozen), so that soft-contact penetration and leaning are resolved before tick 0.
SETTLE_TIME = 0.3


class ObjectPose(NamedTuple):
    """A world pose: position [m] and orientation quaternion (w, x, y, z)."""

    pos: NDArray[np.float64]
    quat: NDArray[np.float64]


class TaskBase(ABC):
    """Base of the registered tasks; see the module docstring for the API."""

    name: str
    instruction: str

    def __init__(self) -> None:
        self._trial: tuple[int, int] | None = None
        self._vary_start = False
        # The trial the last reset applied, for the metadata (None: nominal).
        self._applied_trial: dict[str, object] | None = None
        self._physics: TrialPhysics = nominal_physics(self.object_physics())
        self._poses: dict[str, ObjectPose] = self.nominal_object_poses()
        self._readers: dict[int, TaskStateReader] = {}
        self._appliers: dict[int, ObjectPhysicsApplier] = {}
        self._body_ids: dict[int, list[int]] = {}

    # ------------------------------------------------------------ per-task hooks
    @abstractmethod
    def add_to_spec(self, spec: mujoco.MjSpec) -> None:
        """Add the task's bodies, geoms and sites to the (uncompiled) bimanual spec."""

    @abstractmethod
    def object_physics(self) -> Mapping[str, ObjectPhysics]:
        """Object name -> its mass and friction ranges."""

    @abstractmethod
    def object_bodies(self) -> Mapping[str, str]:
        """Object name -> body name (each body has a free joint)."""

    @abstractmethod
    def object_geoms(self) -> Mapping[str, Sequence[str]]:
        """Object name -> the geoms carrying its friction."""

    def fixture_geoms(self) -> Mapping[str, Sequence[str]]:
        """Static fixture name -> its geoms (reported in ``ObjectState.touching``)."""
        return {}

    def keypoint_sites(self) -> Mapping[str, str]:
        """Keypoint name -> site name (reported in ``TaskState.points``)."""
        return {}

    @abstractmethod
    def nominal_object_poses(self) -> dict[str, ObjectPose]:
        """Where each object is placed before settling, without jitter."""

    def jittered_object_poses(self, rng: np.random.Generator) -> dict[str, ObjectPose]:
        """Start poses drawn from the task's start ranges (default: the nominal ones)."""
        return self.nominal_object_poses()

    @abstractmethod
    def stage_detector(self) -> StageDetector:
        """A fresh detector for one episode."""

    # ----------------------------------------------------------------- trials
    def set_trial(self, index: int | None, seed: int = 0, vary_start: bool = False) -> None:
        """Use trial ``index`` (physics drawn from ``(seed, index)``) at the next reset.

        ``vary_start``: also draw the start poses from ``(seed, index)`` within the task's
        start ranges; otherwise the objects start at the nominal poses. ``None`` selects
        nominal physics and the nominal start.
        """
        if index is None:
            self._trial = None
            self._vary_start = False
            return
        trial_rng(index, seed)  # validates
        self._trial = (int(index), int(seed))
        self._vary_start = bool(vary_start)

    @property
    def trial(self) -> tuple[int, int] | None:
        """The (index, seed) set for the next reset, or ``None`` for nominal."""
        return self._trial

    def trial_physics(self) -> TrialPhysics:
        """The physics the last reset applied (nominal before any reset)."""
        return self._physics

    # ------------------------------------------------------------------ reset
    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        """Apply the trial's physics, place the objects and let them settle.

        ``rng`` (the simulator's generator) is deliberately unused: a trial's physics and
        start depend on its index and seed only, whatever ran before.
        """
        del rng
        if self._trial is None:
            physics = nominal_physics(self.object_physics())
            poses = self.nominal_object_poses()
        else:
            index, seed = self._trial
            physics = draw_trial_physics(self.object_physics(), index, seed)
            # A separate stream for poses, so varying the start never changes the physics.
            poses = (
                self.jittered_object_poses(
                    np.random.default_rng(np.random.SeedSequence([seed, index, 1]))
                )
                if self._vary_start
                else self.nominal_object_poses()
            )
        self._applier(model).apply(physics, data)
        for name, pose in poses.items():
            self._set_free_pose(model, data, name, pose)
        self._settle(model, data)
        self._physics = physics
        self._applied_trial = (
            None
            if self._trial is None
            else {"index": self._trial[0], "seed": self._trial[1], "vary_start": self._vary_start}
        )
        self._poses = {name: self._read_pose(model, data, name) for name in self.object_bodies()}

    def initial_object_poses(self) -> dict[str, ObjectPose]:
        """Object poses at the start of the episode (after the last reset; nominal before)."""
        return {n: ObjectPose(p.pos.copy(), p.quat.copy()) for n, p in self._poses.items()}

    def initial_keypoints(self) -> dict[str, NDArray[np.float64]]:
        """Task keypoints at the start of the episode, world [m] (e.g. a grasp point)."""
        return {}

    def object_pose_vector(self, model: mujoco.MjModel, data: mujoco.MjData) -> NDArray[np.float64]:
        """Every object's pose now, in :meth:`object_bodies` order: position [m] then
        quaternion (w, x, y, z), world; shape (7 x objects,). Simulation ground truth, the
        privileged ``observation.sim.object_pose`` of low-dimensional policies."""
        ids = self._body_ids.get(id(model))
        if ids is None:
            ids = [model.body(b).id for b in self.object_bodies().values()]
            self._body_ids[id(model)] = ids
        return np.concatenate([np.concatenate([data.xpos[i], data.xquat[i]]) for i in ids])

    # ------------------------------------------------------------- ground truth
    def state(self, model: mujoco.MjModel, data: mujoco.MjData) -> TaskState:
        """Ground-truth object state (poses, velocities, contacts); never for control code."""
        return self._reader(model).read(data)

    def stages(self, history: TaskState | Sequence[TaskState]) -> StageResult:
        """Stages passed over a state history (or a single state)."""
        return self.stage_detector().run(history)

    def metadata(self) -> dict[str, object]:
        """Task name, instruction, trial physics and start poses, for the episode metadata."""
        return {
            "task": self.name,
            "instruction": self.instruction,
            "physics": self._physics.as_dict(),
            "trial": self._applied_trial,
            "initial_object_poses": {
                n: {"pos": p.pos.tolist(), "quat": p.quat.tolist()} for n, p in self._poses.items()
            },
        }

    # --------------------------------------------------------------- internals
    def _reader(self, model: mujoco.MjModel) -> TaskStateReader:
        reader = self._readers.get(id(model))
        if reader is None:
            reader = TaskStateReader(
                model, self.object_bodies(), self.fixture_geoms(), self.keypoint_sites()
            )
            self._readers[id(model)] = reader
        return reader

    def _applier(self, model: mujoco.MjModel) -> ObjectPhysicsApplier:
        applier = self._appliers.get(id(model))
        if applier is None:
            applier = ObjectPhysicsApplier(model, self.object_bodies(), self.object_geoms())
            self._appliers[id(model)] = applier
        return applier

    def _free_adr(self, model: mujoco.MjModel, name: str) -> tuple[int, int]:
        body = model.body(self.object_bodies()[name])
        jnt = int(body.jntadr[0])
        if jnt < 0 or model.jnt_type[jnt] != mujoco.mjtJoint.mjJNT_FREE:
            raise ModelError(f"object {name!r} (body {body.name!r}) has no free joint")
        return int(model.jnt_qposadr[jnt]), int(model.jnt_dofadr[jnt])

    def _set_free_pose(
        self, model: mujoco.MjModel, data: mujoco.MjData, name: str, pose: ObjectPose
    ) -> None:
        qadr, vadr = self._free_adr(model, name)
        data.qpos[qadr : qadr + 3] = pose.pos
        data.qpos[qadr + 3 : qadr + 7] = pose.quat
        data.qvel[vadr : vadr + 6] = 0.0

    def _read_pose(self, model: mujoco.MjModel, data: mujoco.MjData, name: str) -> ObjectPose:
        qadr, _ = self._free_adr(model, name)
        return ObjectPose(data.qpos[qadr : qadr + 3].copy(), data.qpos[qadr + 3 : qadr + 7].copy())

    def _settle(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Let the objects come to rest on a scratch copy, then copy only their state back."""
        scratch = mujoco.MjData(model)
        scratch.qpos[:] = data.qpos
        scratch.ctrl[:] = data.ctrl
        adrs = [self._free_adr(model, n) for n in self.object_bodies()]
        robot_q = data.qpos.copy()
        robot_q_mask = np.ones(model.nq, bool)
        for qadr, _ in adrs:
            robot_q_mask[qadr : qadr + 7] = False
        robot_v_mask = ~self._object_dof_mask(model, adrs)
        mujoco.mj_forward(model, scratch)
        for _ in range(round(SETTLE_TIME / model.opt.timestep)):
            mujoco.mj_step(model, scratch)
            # Freeze the robot: only the objects move while settling.
            scratch.qpos[robot_q_mask] = robot_q[robot_q_mask]
            scratch.qvel[robot_v_mask] = 0.0
        for qadr, vadr in adrs:
            data.qpos[qadr : qadr + 7] = scratch.qpos[qadr : qadr + 7]
            data.qvel[vadr : vadr + 6] = 0.0

    @staticmethod
    def _object_dof_mask(model: mujoco.MjModel, adrs: list[tuple[int, int]]) -> NDArray[np.bool_]:
        mask = np.zeros(model.nv, bool)
        for _, vadr in adrs:
            mask[vadr : vadr + 6] = True
        return mask
