"""Capsules enclosing the robot's collision geometry, per side, posed by forward kinematics.

Read once from the compiled MuJoCo model (the same geometry the simulator collides with):
capsules as they are, boxes, cylinders and spheres as the smallest capsule along their
longest axis that encloses them, meshes as their bounding sphere. Posed at any joint
vector with the pinocchio model, so the same check runs on hardware.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from dexteleop.errors import ModelError
from dexteleop.robots.models.robot_kinematics import RobotKinematics
from dexteleop.robots.models.sharpa_wave_constants import SIDES, Side
from dexteleop.spatial import quat_to_matrix

_G = mujoco.mjtGeom


@dataclass(frozen=True)
class CapsuleSet:
    """Capsules of one side in their bodies' frames.

    Attributes:
        names: geom names (N,). frames: pinocchio frame id of each geom's body (N,).
        a, b: segment end points in the body frame (N, 3) [m]. radius: (N,) [m].
    """

    names: tuple[str, ...]
    frames: tuple[int, ...]
    a: NDArray[np.float64]
    b: NDArray[np.float64]
    radius: NDArray[np.float64]


def _enclosing_segment(
    gtype: int, size: NDArray[np.float64], rbound: float
) -> tuple[NDArray[np.float64], float]:
    """Half segment (along the geom frame) and radius of a capsule enclosing a geom."""
    if gtype == _G.mjGEOM_CAPSULE:
        return np.array([0.0, 0.0, size[1]]), float(size[0])
    if gtype == _G.mjGEOM_CYLINDER:
        return np.array([0.0, 0.0, size[1]]), float(size[0])
    if gtype == _G.mjGEOM_SPHERE:
        return np.zeros(3), float(size[0])
    if gtype == _G.mjGEOM_BOX:
        k = int(np.argmax(size))
        others = np.delete(size, k)
        half = np.zeros(3)
        half[k] = size[k]
        return half, float(np.hypot(*others))
    return np.zeros(3), float(rbound)  # mesh, ellipsoid: bounding sphere


def robot_capsules(model: mujoco.MjModel, kin: RobotKinematics) -> dict[Side, CapsuleSet]:
    """The collision capsules of each side's arm and hand (bodies named ``<side>_*``)."""
    out: dict[Side, CapsuleSet] = {}
    for side in SIDES:
        names, frames, a, b, radius = [], [], [], [], []
        for g in range(model.ngeom):
            if model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0:
                continue  # visual only (or the fixed base)
            body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, int(model.geom_bodyid[g]))
            if not body or not body.startswith(f"{side}_"):
                continue
            fid = kin.model.getFrameId(body)
            if fid >= kin.model.nframes:
                raise ModelError(f"kinematic model has no frame for body {body!r}")
            half, r = _enclosing_segment(
                int(model.geom_type[g]), model.geom_size[g], float(model.geom_rbound[g])
            )
            R = quat_to_matrix(model.geom_quat[g])
            c = np.asarray(model.geom_pos[g], dtype=float)
            names.append(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}")
            frames.append(fid)
            a.append(c - R @ half)
            b.append(c + R @ half)
            radius.append(r)
        if not names:
            raise ModelError(f"model has no collision geometry on {side}_* bodies")
        out[side] = CapsuleSet(
            tuple(names), tuple(int(f) for f in frames), np.array(a), np.array(b), np.array(radius)
        )
    return out


class CapsulePoser:
    """World end points of each side's capsules at a joint vector (pinocchio FK)."""

    def __init__(self, model: mujoco.MjModel, kin: RobotKinematics) -> None:
        self.kin = kin
        self.sets = robot_capsules(model, kin)
        self._data = kin.model.createData()

    def pose(
        self, q: ArrayLike
    ) -> dict[Side, tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]]:
        """Per side: (a (N, 3), b (N, 3), radius (N,)) in the world frame at ``q`` (56,)."""
        q = np.asarray(q, dtype=float)
        pin.framesForwardKinematics(self.kin.model, self._data, self.kin.to_pinocchio(q))
        out = {}
        for side, s in self.sets.items():
            R = np.array([self._data.oMf[f].rotation for f in s.frames])
            p = np.array([self._data.oMf[f].translation for f in s.frames])
            a = np.einsum("nij,nj->ni", R, s.a) + p
            b = np.einsum("nij,nj->ni", R, s.b) + p
            out[side] = (a, b, s.radius)
        return out

    def frame_positions(self, frames: list[int] | tuple[int, ...]) -> NDArray[np.float64]:
        """World positions of pinocchio frames at the ``q`` of the last :meth:`pose` call."""
        return np.array([self._data.oMf[f].translation for f in frames])

    def frame_rotations(self, frames: list[int] | tuple[int, ...]) -> NDArray[np.float64]:
        """World rotations of pinocchio frames at the ``q`` of the last :meth:`pose` call."""
        return np.array([self._data.oMf[f].rotation for f in frames])
