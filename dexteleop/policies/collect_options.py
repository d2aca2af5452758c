"""The options of ``dexteleop-collect`` and their checks, without LeRobot, torch or MuJoCo
(the command checks them before its heavy imports)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from dexteleop.configs.residual import RESIDUAL_PRESETS
from dexteleop.errors import ConfigError
from dexteleop.models.bimanual_constants import CAMERA_NAMES
from dexteleop.robots.bimanual_options import SimCameraConfig


def _small_cameras() -> dict[str, SimCameraConfig]:
    # Small enough to render and encode at many times real time on a CPU, large enough to
    # see the ball and the hand (the image route trains at 64-96 px).
    return {"head": SimCameraConfig(width=96, height=72)}


@dataclass
class CollectOptions:
    """``dexteleop-collect``: scripted demonstrations for policy learning, successes kept.

    Attempt ``k`` lays the table out as trial ``k`` of ``scene_seed`` (the objects' start
    poses within the task's start ranges and the trial's physics), the scripted operator
    (seed ``operator_seed + k``) plans from what it sees and teleoperates it through the
    whole pipeline with the residual in the loop; the episode is kept when every stage
    passed, as an operator records a failed demonstration again.

    Attributes:
        task: registered task.
        num_demonstrations: successful episodes to keep.
        max_attempts: give up after this many attempts in all (default: 4 per
            demonstration).
        scene_seed: seed of the layouts and physics (trial ``k`` of it per attempt).
        operator_seed: seed of the scripted operator of attempt 0 (attempt ``k``: + ``k``).
        operator_scale: size of the operator's imperfections (tracking error, jitter,
            dropouts, latency, over-closure), 1 = the measured human-and-headset model
            (docs/evaluation.md), 0 = a perfect operator.
        residual: residual method in the loop (``dexteleop``, ``none``, ...).
        cameras: cameras rendered and recorded, with their sizes (default: the head camera
            at 96x72 px; ``{}`` for none).
        fps: control rate [Hz].
        tail_s: recorded after the operator is done, so a placed object settles [s].
        workers: processes collecting in parallel (each writes a shard; the shards are
            merged with LeRobot's ``aggregate_datasets``).
        repo_id: dataset id ``user/name``.
        root: dataset folder (must not exist); default ``outputs/demos/<name>``.
        vcodec: video codec.
    """

    task: str = "ball_assembly"
    num_demonstrations: int = 20
    max_attempts: int | None = None
    scene_seed: int = 0
    operator_seed: int = 0
    operator_scale: float = 1.0
    residual: str = "dexteleop"
    cameras: dict[str, SimCameraConfig] = field(default_factory=_small_cameras)
    fps: int = 30
    tail_s: float = 1.0
    workers: int = 2
    repo_id: str = "local/dexteleop_demos"
    root: Path | None = None
    vcodec: str = "h264"

    def __post_init__(self) -> None:
        if self.num_demonstrations < 1:
            raise ConfigError(f"num_demonstrations={self.num_demonstrations}; expected >= 1")
        if self.max_attempts is not None and self.max_attempts < self.num_demonstrations:
            raise ConfigError(
                f"max_attempts={self.max_attempts}; expected >= num_demonstrations "
                f"({self.num_demonstrations})"
            )
        if self.scene_seed < 0 or self.operator_seed < 0:
            raise ConfigError(
                f"scene_seed={self.scene_seed}, operator_seed={self.operator_seed}; "
                "expected seeds >= 0"
            )
        if not 0.0 <= self.operator_scale <= 10.0:
            raise ConfigError(f"operator_scale={self.operator_scale}; expected in [0, 10]")
        if self.residual not in RESIDUAL_PRESETS:
            raise ConfigError(
                f"residual={self.residual!r}; expected one of {sorted(RESIDUAL_PRESETS)}"
            )
        unknown = sorted(set(self.cameras) - set(CAMERA_NAMES))
        if unknown:
            raise ConfigError(f"cameras {unknown} unknown; expected names from {CAMERA_NAMES}")
        if not 1 <= self.fps <= 1000:
            raise ConfigError(f"fps={self.fps}; expected an integer rate in [1, 1000] Hz")
        if self.tail_s < 0.0:
            raise ConfigError(f"tail_s={self.tail_s}; expected >= 0 s")
        if self.workers < 1:
            raise ConfigError(f"workers={self.workers}; expected >= 1")
        if "/" not in self.repo_id:
            raise ConfigError(f"repo_id={self.repo_id!r}; expected 'user/name'")

    @property
    def attempt_limit(self) -> int:
        """The attempts allowed in all."""
        return self.max_attempts if self.max_attempts is not None else 4 * self.num_demonstrations

    def resolved_root(self) -> Path:
        """Where the dataset is written."""
        if self.root is not None:
            return Path(self.root)
        return Path("outputs/demos") / self.repo_id.split("/", 1)[-1]
