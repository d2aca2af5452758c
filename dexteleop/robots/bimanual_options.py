"""The options of the bimanual robot (``--robot.type=dexteleop_bimanual``) and their checks,
without LeRobot: the commands check them before they import LeRobot and torch.
:class:`~dexteleop.robots.config_dexteleop_bimanual.DexTeleopBimanualConfig` is this plus
LeRobot's ``RobotConfig`` and the hardware of ``backend=real`` (LeRobot camera configs)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from dexteleop.errors import ConfigError
from dexteleop.models.bimanual_constants import CAMERA_NAMES
from dexteleop.robots.safety.safety_config import SafetyConfig

# Largest camera side the offscreen renderer is sized for (EGL and OSMesa handle it).
MAX_CAMERA_SIZE = 4096

BACKENDS = ("sim", "real")
HAND_MODELS = ("builtin", "vendor")
# MuJoCo's constraint Jacobian layout (``auto``: sparse from 60 DoF on). The same physics
# either way, only the floating-point order differs; dense is faster at this robot's size.
PHYSICS_JACOBIANS = ("auto", "dense", "sparse")


@dataclass
class SimCameraConfig:
    """A camera rendered from the MuJoCo scene. ``fps`` is informational (LeRobot requires it)."""

    width: int = 640
    height: int = 480
    fps: int = 30


@dataclass
class TactileSensorConfig:
    """Optional fingertip sensor model applied to the simulated contact forces.

    Attributes:
        noise_std: standard deviation of additive Gaussian noise per force axis [N] (0 = off).
        saturation: magnitude at which the measured force saturates [N] (0 = off).
        seed: noise seed, so that a run is reproducible.
        images: add each fingertip's deformation map to the observation (``<tip>.deform``,
            240 x 240 x 3 uint8, the grey level in all three channels): the Sharpa SDK's
            ``DEFORM`` frames on hardware, synthetic maps from the pad contacts in
            simulation (``dexteleop.sim.deformation_map``).
    """

    noise_std: float = 0.0
    saturation: float = 0.0
    seed: int = 0
    images: bool = False


def _default_cameras() -> dict[str, SimCameraConfig]:
    return {name: SimCameraConfig() for name in CAMERA_NAMES}


@dataclass
class DexTeleopBimanualOptions:
    """Two UR7e arms with 22-DoF Sharpa Wave hands (56 joints).

    Attributes:
        backend: ``sim`` (MuJoCo) or ``real`` (UR RTDE + Sharpa SDK; same features).
        fps: control rate [Hz]; each ``send_action`` advances the simulation by 1/fps s.
        cameras: cameras to render, by scene camera name (``head``, ``left_wrist``,
            ``right_wrist``), with their image sizes.
        max_joint_velocity_scale: fraction of each joint's rated speed allowed per tick by the
            slew limit in ``send_action`` (1 = rated speed).
        task: simulated task to load into the scene (see ``dexteleop.tasks``);
            ``None`` is the empty cell.
        hand_model: ``builtin`` (the project's generated hand) or ``vendor`` (the vendor MJCF
            and meshes loaded from ``assets_dir``).
        assets_dir: folder holding ``sharpa_wave/`` vendor files; defaults to the
            ``DEXTELEOP_ASSETS_DIR`` environment variable.
        physics_timestep: MuJoCo step [s].
        physics_jacobian: MuJoCo's constraint Jacobian layout, one of ``auto``, ``dense``,
            ``sparse`` (the same equations; rounding and speed differ: dense is about 10 %
            faster per step than auto's sparse choice for this 62-68 DoF scene).
        realtime: sleep so that simulated time tracks wall time (off: as fast as possible;
            the record loop paces ticks itself).
        safety: workspace, arm-arm distance and fingertip-force checks of every command.
        dry_run: run the whole pipeline but log the hardware commands (to the episode
            MCAP) instead of sending them; the arms and hands are only read.
        object_state: simulation only: add the task objects' poses (``<object>.pos_x`` ..
            ``<object>.quat_z``, world [m] and quaternion) to the observation, recorded as
            ``observation.sim.object_pose``: privileged ground truth for policies trained
            on low-dimensional state (the real robot has cameras instead).
    """

    backend: str = "sim"
    fps: int = 30
    cameras: dict[str, SimCameraConfig] = field(default_factory=_default_cameras)
    max_joint_velocity_scale: float = 1.0
    tactile: TactileSensorConfig = field(default_factory=TactileSensorConfig)
    task: str | None = None
    hand_model: str = "builtin"
    assets_dir: Path | None = None
    physics_timestep: float = 0.002
    physics_jacobian: str = "auto"
    realtime: bool = False
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    dry_run: bool = False
    object_state: bool = False

    def __post_init__(self) -> None:
        if self.backend not in BACKENDS:
            raise ConfigError(f"robot.backend={self.backend!r}; expected one of {BACKENDS}")
        if self.hand_model not in HAND_MODELS:
            raise ConfigError(
                f"robot.hand_model={self.hand_model!r}; expected one of {HAND_MODELS}"
            )
        if not 1 <= self.fps <= 1000:
            raise ConfigError(f"robot.fps={self.fps}; expected an integer rate in [1, 1000] Hz")
        if not 0.0 < self.max_joint_velocity_scale <= 1.0:
            raise ConfigError(
                f"robot.max_joint_velocity_scale={self.max_joint_velocity_scale}; expected (0, 1]"
            )
        if not 0.0 < self.physics_timestep <= 0.01:
            raise ConfigError(
                f"robot.physics_timestep={self.physics_timestep}; expected (0, 0.01] s"
            )
        if self.physics_jacobian not in PHYSICS_JACOBIANS:
            raise ConfigError(
                f"robot.physics_jacobian={self.physics_jacobian!r}; expected one of "
                f"{PHYSICS_JACOBIANS}"
            )
        unknown = sorted(set(self.cameras) - set(CAMERA_NAMES))
        if unknown:
            raise ConfigError(
                f"robot.cameras has unknown camera(s) {unknown}; expected names from {CAMERA_NAMES}"
            )
        for name, cam in self.cameras.items():
            w, h = cam.width, cam.height
            if not (
                isinstance(w, int)
                and isinstance(h, int)
                and 0 < w <= MAX_CAMERA_SIZE
                and 0 < h <= MAX_CAMERA_SIZE
            ):
                raise ConfigError(
                    f"robot.cameras.{name} has size {w}x{h}; expected width and height in "
                    f"1..{MAX_CAMERA_SIZE} px"
                )
        if self.object_state and (self.backend != "sim" or self.task is None):
            raise ConfigError(
                f"robot.object_state=true needs the simulated task's objects; got "
                f"robot.backend={self.backend!r}, robot.task={self.task!r} (use backend 'sim' "
                "with a task, or object_state=false)"
            )
        self.safety.validate()
