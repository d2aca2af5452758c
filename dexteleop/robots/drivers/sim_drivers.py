"""The MuJoCo simulation as two :class:`ArmDriver` and two :class:`HandDriver` objects.

All four write into one :class:`SimCommands` buffer of 56 targets; the backend advances
the physics once per control tick after every driver got its command (``advance``), so
the simulated robot runs through exactly the code path of the real one.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexteleop.models.bimanual_constants import (
    ARM_SLICES,
    HAND_SLICES,
    HAND_TIPS,
    TACTILE_PAD_SITES,
)
from dexteleop.models.sharpa_wave_constants import SIDES, Side
from dexteleop.robots.drivers.arm_driver import ArmStatus, as_arm_target
from dexteleop.robots.drivers.hand_driver import HandTactile, as_hand_target
from dexteleop.sim.bimanual_sim import BimanualSim
from dexteleop.sim.deformation_map import DeformationMapModel


class SimCommands:
    """The 56 position targets the next physics step applies (canonical order)."""

    def __init__(self, sim: BimanualSim) -> None:
        self.sim = sim
        self.q = sim.joint_targets()

    def reload(self) -> None:
        """Take the simulation's current targets (after a reset)."""
        self.q = self.sim.joint_targets()

    def advance(self) -> None:
        """Apply the buffered targets for one control period."""
        self.sim.step(self.q)


class SimArmDriver:
    """One simulated UR7e arm."""

    def __init__(self, sim: BimanualSim, commands: SimCommands, side: Side) -> None:
        self.name = f"{side}_arm"
        self.sim = sim
        self.commands = commands
        self._slice = ARM_SLICES[side]
        self._connected = False

    def connect(self) -> None:
        self._connected = True

    def disconnect(self) -> None:
        self._connected = False

    def send_joint_targets(self, q: ArrayLike) -> None:
        self.commands.q[self._slice] = as_arm_target(q)

    def joint_positions(self) -> NDArray[np.float64]:
        return self.sim.joint_positions()[self._slice]

    def status(self) -> ArmStatus:
        # The simulated controller is always running and never safety-stopped.
        return ArmStatus(connected=self._connected, servoing=self._connected)

    def stop(self) -> None:
        """Hold where the arm is now."""
        self.commands.q[self._slice] = self.joint_positions()


class SimHandDriver:
    """One simulated Sharpa Wave hand; tactile from the MuJoCo pad contact sensors."""

    def __init__(self, sim: BimanualSim, commands: SimCommands, side: Side) -> None:
        self.name = f"{side}_hand"
        self.sim = sim
        self.commands = commands
        self._slice = HAND_SLICES[side]
        self._tips = HAND_TIPS[SIDES.index(side)]
        self._pad_ids = np.array([sim.model.site(s).id for s in TACTILE_PAD_SITES[self._tips]])
        self._connected = False
        self._last = HandTactile.none()
        self._maps: DeformationMapModel | None = None

    def connect(self) -> None:
        self._connected = True

    def disconnect(self) -> None:
        self._connected = False

    def is_connected(self) -> bool:
        return self._connected

    def send_joint_targets(self, q: ArrayLike) -> None:
        self.commands.q[self._slice] = as_hand_target(q)

    def joint_positions(self) -> NDArray[np.float64]:
        return self.sim.joint_positions()[self._slice]

    def tactile(self) -> HandTactile:
        """The simulated pads' forces and contact points in the pad frames."""
        forces, points, found = self.sim.tactile(self._tips)
        R = self.sim.data.site_xmat[self._pad_ids].reshape(-1, 3, 3)
        x = self.sim.data.site_xpos[self._pad_ids]
        f_pad = np.einsum("nji,nj->ni", R, forces)
        p_pad = np.einsum("nji,nj->ni", R, points - x)
        self._last = HandTactile(f_pad, p_pad, found)
        return self._last

    def deformation_maps(self) -> NDArray[np.uint8]:
        """**Synthetic** deformation maps (5, 240, 240) of the last :meth:`tactile` sample
        (:mod:`dexteleop.sim.deformation_map`; the simulator has no sensor skin)."""
        if self._maps is None:
            self._maps = pad_deformation_model(self.sim.model, self._pad_ids)
        t = self._last
        return self._maps.render(t.force, t.point, t.contact)


def pad_deformation_model(model: Any, pad_ids: NDArray[np.int_]) -> DeformationMapModel:
    """The synthetic map model of five pads: axis from the distal body to the pad centre
    (the pad capsule's axis), column 120 on the distal body's x axis made perpendicular."""
    pos = np.asarray(model.site_pos[pad_ids], dtype=float)
    axes = pos / np.linalg.norm(pos, axis=1, keepdims=True)
    ref = np.tile([1.0, 0.0, 0.0], (len(pad_ids), 1))
    ref[np.abs(axes[:, 0]) > 0.9] = (0.0, 1.0, 0.0)
    return DeformationMapModel(axes, ref)


def sim_pad_poses(sim: BimanualSim) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """World rotations (10, 3, 3) and positions (10, 3) of the pads, as the simulator has them."""
    # Fancy indexing already copies.
    return sim.pad_poses()
