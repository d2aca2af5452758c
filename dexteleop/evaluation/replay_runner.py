"""One replay trial: a recorded ``q_tele`` through one residual method under one trial's physics.

Per tick, as the teleoperator does it (``DexTeleopQuest.get_action``), minus tracking and
retargeting, which the recording already did: measured joints and tactile forces from the
robot -> contact Jacobians -> ``TactileResidual`` -> ``q_final`` -> ``Robot.send_action``
(joint and slew limits). No cameras. The trial's physics comes from
``task.set_trial(index, seed)`` only, so every method sees the same object at a given index.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dexteleop.configs.residual import ResidualConfig
from dexteleop.evaluation.aggregation import score_stages
from dexteleop.evaluation.contact_wrench_probe import ContactWrenchProbe
from dexteleop.evaluation.nominal_trajectory import NominalTrajectory, evaluation_robot_config
from dexteleop.evaluation.trial_metrics import (
    ForceWindow,
    TrialTicks,
    normal_tangential,
    trial_metrics,
)
from dexteleop.models.bimanual_constants import FINGERTIPS, JOINT_NAMES
from dexteleop.models.sharpa_wave_constants import PALM_BODY, SIDES
from dexteleop.residual.contact_jacobians import ContactJacobians
from dexteleop.residual.tactile_residual import TactileResidual
from dexteleop.robots import DexTeleopBimanual
from dexteleop.tasks import find_task_spec


def task_thumbs(task: str) -> tuple[str, ...]:
    """The fingertips whose force the table reports for ``task`` (its spec's
    ``reported_thumbs``; both thumbs for an unregistered task)."""
    spec = find_task_spec(task)
    return spec.reported_thumbs if spec is not None else ("left_thumb", "right_thumb")


DEFAULT_WINDOW = ForceWindow(0.2, 2.5, 8.0)

# MuJoCo's constraint Jacobian layout of the replay: dense, the same equations as the
# sparse layout that ``auto`` picks for this 62-68 DoF scene, in a different floating-point
# order, and about 10 % less CPU per step (benchmarks/bench_replay_cpu.py). The recording
# keeps ``auto``.
REPLAY_JACOBIAN = "dense"


@dataclass(frozen=True)
class TrialSpec:
    """What one trial runs; the key ``(task, method, operator, trajectory, trial)`` is unique.

    Attributes:
        task: registered task name.
        method: method label (as given on the command line).
        residual: frozen residual config of the method.
        trajectory: trajectory index (operator seed offset) within the task.
        trajectory_path: the ``.npz`` to replay.
        trial: trial index (physics draw).
        physics_seed: seed shared by every trial of the run.
        operator: operator setting label (``"default"`` or a sweep point such as
            ``"scale=0.5"``).
        window: force window for the mechanism metrics (identical for every method).
        trace: also return per-tick traces (for the Fig. 4 plot).
    """

    task: str
    method: str
    residual: ResidualConfig
    trajectory: int
    trajectory_path: str
    trial: int
    physics_seed: int
    operator: str = "default"
    window: ForceWindow = DEFAULT_WINDOW
    trace: bool = False

    @property
    def key(self) -> tuple[str, str, str, int, int]:
        return (self.task, self.method, self.operator, self.trajectory, self.trial)


@dataclass
class TrialOutcome:
    """A ``results.csv`` row and, if asked, the per-tick traces."""

    row: dict[str, Any]
    trace: dict[str, NDArray[np.float64]] | None = field(default=None)


class ReplayRunner:
    """Holds one connected simulated robot per task (reused across trials in a worker)."""

    def __init__(self) -> None:
        self._robots: dict[str, Any] = {}
        self._trajectories: dict[str, NominalTrajectory] = {}

    def close(self) -> None:
        """Disconnect every robot."""
        for robot in self._robots.values():
            robot.disconnect()
        self._robots.clear()

    def _robot(self, task: str, fps: int) -> Any:
        robot = self._robots.get(task)
        if robot is None or robot.config.fps != fps:
            robot = DexTeleopBimanual(evaluation_robot_config(task, fps, REPLAY_JACOBIAN))
            robot.connect()
            self._robots[task] = robot
        return robot

    def _trajectory(self, path: str) -> NominalTrajectory:
        traj = self._trajectories.get(path)
        if traj is None:
            traj = NominalTrajectory.load_npz(path)
            self._trajectories[path] = traj
        return traj

    def run(self, spec: TrialSpec) -> TrialOutcome:
        """Replay ``spec``; returns its metrics row (and traces when ``spec.trace``)."""
        t0, c0 = time.perf_counter(), time.process_time()
        traj = self._trajectory(spec.trajectory_path)
        fps = round(traj.fps)
        robot = self._robot(spec.task, fps)
        task = robot.sim.task
        task.set_trial(spec.trial, spec.physics_seed)
        robot.reset()
        physics = task.trial_physics()
        cfg = spec.residual
        if cfg.control_rate_hz != float(fps):
            cfg = replace(cfg, control_rate_hz=float(fps))
        ticks = _replay_ticks(robot, traj, TactileResidual(cfg), physics, fps)
        thumbs = [FINGERTIPS.index(t) for t in task_thumbs(spec.task)]
        result = robot.stage_result()
        row = _trial_row(spec, physics, result)
        row.update(trial_metrics(ticks, thumbs, spec.window))
        row["stage_names"] = "|".join(result.names)
        row["physics"] = json.dumps({"mass_kg": physics.mass, "friction": physics.friction})
        row["wall_s"] = time.perf_counter() - t0
        # CPU time of this trial: unlike wall time, barely changed by other load.
        row["cpu_s"] = time.process_time() - c0
        trace = _thumb_trace(ticks, thumbs[0], fps) if spec.trace else None
        return TrialOutcome(row, trace)


def _replay_ticks(
    robot: Any, traj: NominalTrajectory, residual: TactileResidual, physics: Any, fps: int
) -> TrialTicks:
    """Every tick of ``traj`` through ``residual`` on ``robot``; what each tick measured."""
    sim = robot.sim
    task = sim.task
    objects = list(task.object_bodies())
    body_ids = [sim.model.body(task.object_bodies()[n]).id for n in objects]
    palm_ids = [sim.model.body(f"{s}_{PALM_BODY}").id for s in SIDES]
    probe = ContactWrenchProbe(sim.model, task.object_bodies())
    # Methods without contact Jacobians (none, pd) skip their kinematics.
    jacobians = ContactJacobians() if residual.method.needs_jacobians else None
    T, K = traj.ticks, len(objects)
    forces = np.zeros((T, len(FINGERTIPS), 3))
    normals = np.zeros((T, len(FINGERTIPS), 3))
    dq = np.zeros((T, len(JOINT_NAMES)))
    hold = np.full((T, K), -1, dtype=np.int64)
    free = np.zeros((T, K), dtype=bool)
    hand_force = np.zeros((T, K, 3))
    hand_torque = np.zeros((T, K, 3))
    part_force = np.zeros((T, K, 3))
    in_palm = np.full((T, K, 3), np.nan)
    q_meas = sim.joint_positions()
    f, p = robot.read_tactile(q_meas)
    for k in range(T):
        J, frames = None, None
        if jacobians is not None:
            J = jacobians.compute(q_meas, p)
            if residual.uses_fingertip_frames:
                frames = jacobians.fingertip_frames(q_meas)
        out = residual.compute(traj.q_tele[k], q_meas, f, p, J, frames)
        # The array form of send_action: the same limits and safety checks.
        robot.send_joint_array(out.q_final)
        # Measured after the step: what the tick's command produced (the robot's own
        # stage tracking read it; the stages come from there too).
        state = robot.task_state
        gt = probe.read(sim.data)
        # This tick's reading is also the next tick's feedback (one read per tick).
        q_meas = sim.joint_positions()
        f, p = robot.read_tactile(q_meas)
        forces[k] = f
        normals[k] = gt.pad_normal
        dq[k] = out.dq
        for j, name in enumerate(objects):
            obj = state.objects[name]
            for s, side in enumerate(SIDES):
                if obj.held_by(side):
                    hold[k, j] = s
                    R = sim.data.xmat[palm_ids[s]].reshape(3, 3)
                    in_palm[k, j] = R.T @ (sim.data.xipos[body_ids[j]] - sim.data.xpos[palm_ids[s]])
                    break
            free[k, j] = not obj.touching
            hand_force[k, j] = gt.force[name]
            hand_torque[k, j] = gt.torque[name]
            part_force[k, j] = gt.part_force[name]
    return TrialTicks(
        1.0 / fps,
        forces,
        normals,
        dq,
        hold,
        free,
        hand_force,
        hand_torque,
        in_palm,
        np.array([physics.mass[n] for n in objects]),
        np.array(sim.model.opt.gravity),
        part_force,
    )


def _trial_row(spec: TrialSpec, physics: Any, result: Any) -> dict[str, Any]:
    """The row's key, physics and stage columns (the metrics are added by the caller)."""
    scored = score_stages(result.passed, result.independent)
    primary = sorted(physics.mass)[0]
    row: dict[str, Any] = {
        "task": spec.task,
        "method": spec.method,
        "operator": spec.operator,
        "trajectory": spec.trajectory,
        "trial": spec.trial,
        "physics_seed": spec.physics_seed,
        "mass": physics.mass[primary],
        "friction": physics.friction[primary],
    }
    for i in range(3):
        row[f"stage_{i + 1}"] = int(scored[i]) if i < len(scored) else ""
    return row


def _thumb_trace(ticks: TrialTicks, thumb: int, fps: int) -> dict[str, NDArray[np.float64]]:
    """Per-tick traces of one thumb (Fig. 4): force, its normal and tangential parts, dq."""
    forces, normals, dq = ticks.forces, ticks.pad_normal, ticks.dq
    T = forces.shape[0]
    fn, ft = normal_tangential(forces[:, thumb], normals[:, thumb])
    side = FINGERTIPS[thumb].split("_")[0]
    joints = [i for i, n in enumerate(JOINT_NAMES) if n.startswith(f"{side}_thumb_")]
    return {
        "t": np.arange(1, T + 1) / fps,
        "thumb_force": np.linalg.norm(forces[:, thumb], axis=1),
        "thumb_normal": fn,
        "thumb_tangential": ft,
        "thumb_dq": dq[:, joints],
        "thumb_joint_names": np.array([JOINT_NAMES[i] for i in joints]),
        "thumb_name": np.array(FINGERTIPS[thumb]),
    }
