"""Kinematics of the bimanual robot for control code (pinocchio, canonical joint order).

Control code (teleoperator, residual) uses this model at the *measured* joint positions
instead of simulator internals, so the same code runs on hardware.
"""

from __future__ import annotations

from functools import cache

import mujoco
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from dexteleop.errors import ModelError
from dexteleop.models.bimanual_constants import FINGERTIP_SITES, JOINT_NAMES, NUM_JOINTS
from dexteleop.models.pinocchio_model import pinocchio_from_mujoco
from dexteleop.spatial import skew


class RobotKinematics:
    """Forward kinematics and Jacobians of the 56-joint robot in the world frame.

    Joint vectors are in :data:`JOINT_NAMES` order; positions in m, Jacobians map rad to m.
    """

    def __init__(self, model: pin.Model) -> None:
        names = list(model.names)[1:]
        missing = sorted(set(JOINT_NAMES) - set(names))
        if missing or model.nq != NUM_JOINTS:
            raise ModelError(
                f"pinocchio model has nq={model.nq} and lacks joints {missing[:4]}; "
                f"expected the {NUM_JOINTS} canonical joints"
            )
        # Map canonical order -> pinocchio q index (identical for the built-in scene).
        self._to_pin = np.array([model.idx_qs[model.getJointId(n)] for n in JOINT_NAMES])
        self._identity = bool(np.all(self._to_pin == np.arange(NUM_JOINTS)))
        self.model = model
        self.data = model.createData()
        self.lower = np.empty(NUM_JOINTS)
        self.upper = np.empty(NUM_JOINTS)
        self.lower[:] = model.lowerPositionLimit[self._to_pin]
        self.upper[:] = model.upperPositionLimit[self._to_pin]
        self.fingertip_frame_ids = [model.getFrameId(n) for n in FINGERTIP_SITES]
        if any(fid >= model.nframes for fid in self.fingertip_frame_ids):
            raise ModelError(f"model lacks fingertip frames; expected {FINGERTIP_SITES}")
        self._q_last: NDArray[np.float64] | None = None

    @classmethod
    def from_mujoco(cls, mj_model: mujoco.MjModel) -> RobotKinematics:
        """Kinematics of the robot in a compiled MuJoCo scene (task objects are ignored)."""
        return cls(pinocchio_from_mujoco(mj_model))

    @classmethod
    def default(cls) -> RobotKinematics:
        """Kinematics of the built-in bimanual scene (cached model, fresh data)."""
        return cls(_default_model().copy())

    def _update(self, q: ArrayLike) -> None:
        q = np.asarray(q, dtype=float)
        if q.shape != (NUM_JOINTS,):
            raise ValueError(f"q has shape {q.shape}; expected ({NUM_JOINTS},)")
        if self._q_last is not None and np.array_equal(q, self._q_last):
            return
        q_pin = q if self._identity else q[np.argsort(self._to_pin)]
        pin.computeJointJacobians(self.model, self.data, q_pin)
        pin.updateFramePlacements(self.model, self.data)
        self._q_last = q.copy()

    def frame_pose(self, q: ArrayLike, frame: str) -> NDArray[np.float64]:
        """World pose (4x4) of a named frame (any MuJoCo site or body of the robot)."""
        self._update(q)
        return self.data.oMf[self.model.getFrameId(frame)].homogeneous.copy()

    def fingertip_positions(self, q: ArrayLike) -> NDArray[np.float64]:
        """World positions of the 10 fingertip sites, (10, 3) [m]."""
        self._update(q)
        return np.array([self.data.oMf[f].translation for f in self.fingertip_frame_ids])

    def fingertip_frames(self, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """World rotations (10, 3, 3) and positions (10, 3) [m] of the fingertip frames."""
        self._update(q)
        frames = [self.data.oMf[f] for f in self.fingertip_frame_ids]
        return np.array([f.rotation for f in frames]), np.array([f.translation for f in frames])

    def frame_jacobian(self, q: ArrayLike, frame: str) -> NDArray[np.float64]:
        """World-aligned 6xN Jacobian of a frame: rows (linear [m/rad], angular [1])."""
        self._update(q)
        J = pin.getFrameJacobian(
            self.model, self.data, self.model.getFrameId(frame), pin.LOCAL_WORLD_ALIGNED
        )
        return J if self._identity else J[:, self._to_pin]

    def contact_jacobians(self, q: ArrayLike, points_world: ArrayLike) -> NDArray[np.float64]:
        """Translational Jacobians (10, 3, 56) of points rigidly attached to each distal phalanx.

        ``points_world[i]`` (m, world) is the contact point on fingertip i (canonical
        fingertip order); its velocity is ``v_tip + w x (p - p_tip)``.
        """
        points = np.asarray(points_world, dtype=float)
        if points.shape != (len(self.fingertip_frame_ids), 3):
            raise ValueError(f"points_world has shape {points.shape}; expected (10, 3)")
        self._update(q)
        out = np.empty((len(self.fingertip_frame_ids), 3, NUM_JOINTS))
        for i, fid in enumerate(self.fingertip_frame_ids):
            J = pin.getFrameJacobian(self.model, self.data, fid, pin.LOCAL_WORLD_ALIGNED)
            if not self._identity:
                J = J[:, self._to_pin]
            r = points[i] - self.data.oMf[fid].translation
            out[i] = J[:3] - skew(r) @ J[3:]
        return out


@cache
def _default_model() -> pin.Model:
    # Built from the MuJoCo scene spec only when no model is given (once per process).
    from dexteleop.models.bimanual_scene import build_bimanual_spec

    return pinocchio_from_mujoco(build_bimanual_spec().compile())
