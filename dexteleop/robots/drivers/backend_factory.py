"""Build the :class:`DriverBackend` a robot config asks for: simulated or real drivers."""

from __future__ import annotations

import logging
from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dexteleop.models.bimanual_constants import TACTILE_PAD_SITES
from dexteleop.models.bimanual_scene import build_bimanual_spec
from dexteleop.models.robot_kinematics import RobotKinematics
from dexteleop.models.sharpa_wave_constants import SIDES
from dexteleop.robots.drivers.driver_backend import DriverBackend
from dexteleop.robots.drivers.dry_run import DryRunArmDriver, DryRunHandDriver, HardwareCommandLog
from dexteleop.robots.drivers.sharpa_hand_driver import (
    SharpaHandDriver,
    elastomer_in_distal,
    elastomer_to_pad,
    pad_frames_in_distal,
)
from dexteleop.robots.drivers.sim_drivers import (
    SimArmDriver,
    SimCommands,
    SimHandDriver,
    sim_pad_poses,
)
from dexteleop.robots.drivers.ur_rtde_arm_driver import URRtdeArmDriver, default_rtde_interfaces
from dexteleop.sim.bimanual_sim import BimanualSim

logger = logging.getLogger(__name__)


def make_sim_backend(sim: BimanualSim, dry_run: bool = False) -> DriverBackend:
    """The simulation behind sim drivers (dry run: commands logged, the sim holds still)."""
    commands = SimCommands(sim)
    log = HardwareCommandLog() if dry_run else None
    arms: dict[Any, Any] = {s: SimArmDriver(sim, commands, s) for s in SIDES}
    hands: dict[Any, Any] = {s: SimHandDriver(sim, commands, s) for s in SIDES}
    if log is not None:
        arms = {s: DryRunArmDriver(d, log) for s, d in arms.items()}
        hands = {s: DryRunHandDriver(d, log) for s, d in hands.items()}

    def reset() -> None:
        sim.reset()
        commands.reload()

    return DriverBackend(
        arms,
        hands,
        {name: partial(sim.render, name) for name in sim.camera_sizes},
        sim.joint_limits(),
        lambda q: sim_pad_poses(sim),
        advance=commands.advance,
        on_reset=reset,
        on_close=sim.close,
        clock=lambda: sim.time,
        command_log=log,
        kind="sim",
    )


def kinematic_pad_poses(
    kin: RobotKinematics,
) -> Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """Pad poses by forward kinematics at the measured joints (hardware)."""

    def poses(q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        T = np.array([kin.frame_pose(q, s) for s in TACTILE_PAD_SITES])
        return T[:, :3, :3], T[:, :3, 3]

    return poses


def make_real_backend(
    config: Any,
    *,
    arm_interfaces: Callable[..., Any] = default_rtde_interfaces,
    sharpa_sdk: Any | None = None,
    make_cameras: Callable[[dict[str, Any]], dict[str, Any]] | None = None,
) -> tuple[DriverBackend, Any]:
    """UR RTDE arms, Sharpa hands and LeRobot cameras for a ``DexTeleopBimanualConfig``.

    Returns the backend and the compiled MuJoCo model of the robot (home pose, and the
    collision geometry of the safety checks). ``arm_interfaces``,
    ``sharpa_sdk`` (the vendor's ``sharpa`` module, loaded at connect when None) and
    ``make_cameras`` replace the hardware boundary (tests).
    """
    real = config.real
    model = build_bimanual_spec().compile()
    kin = RobotKinematics.from_mujoco(model)
    period = 1.0 / config.fps
    dry = config.dry_run
    log = HardwareCommandLog() if dry else None
    el_frames = elastomer_in_distal()
    arms: dict[Any, Any] = {}
    hands: dict[Any, Any] = {}
    for s in SIDES:
        arm = URRtdeArmDriver(
            f"{s}_arm",
            getattr(real, f"{s}_arm"),
            period,
            interfaces=arm_interfaces,
            read_only=dry,
        )
        pad_tf = elastomer_to_pad(pad_frames_in_distal(model, s), el_frames)
        hand = SharpaHandDriver(
            f"{s}_hand", s, getattr(real, f"{s}_hand"), pad_tf, sdk=sharpa_sdk, read_only=dry
        )
        arms[s] = DryRunArmDriver(arm, log) if log is not None else arm
        hands[s] = DryRunHandDriver(hand, log) if log is not None else hand
    if make_cameras is None:
        from lerobot.cameras.utils import make_cameras_from_configs

        make_cameras = make_cameras_from_configs
    cams = make_cameras(dict(real.cameras))

    def connect_cameras() -> None:
        for cam in cams.values():
            if not cam.is_connected:
                cam.connect()

    def close_cameras() -> None:
        for cam in cams.values():
            if cam.is_connected:
                cam.disconnect()

    backend = DriverBackend(
        arms,
        hands,
        {name: cam.async_read for name, cam in cams.items()},
        (kin.lower, kin.upper),
        kinematic_pad_poses(kin),
        on_connect=connect_cameras,
        on_close=close_cameras,
        command_log=log,
        kind="real",
    )
    return backend, model
