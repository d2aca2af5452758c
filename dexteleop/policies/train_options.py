"""The options ``dexteleop-train`` adds to ``lerobot-train``, and their checks, without
LeRobot: the command checks them before it imports LeRobot and torch.
:class:`~dexteleop.policies.tactile_training.DexTeleopTrainConfig` is LeRobot's
``TrainPipelineConfig`` plus these."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from dexteleop.configs.train_presets import train_preset


@dataclass
class TrainOptions:
    """The dexteleop options of ``dexteleop-train``.

    Attributes:
        tactile: train with the tactile state as ``observation.environment_state``.
        tactile_images: also train on the ten fingertip deformation maps, as one mosaic
            image ``observation.images.tactile`` (2 rows: left, right hand; 5 columns:
            thumb..pinky) at the cameras' size, or 480x1200 px without cameras; the dataset
            needs ``observation.tactile.deform.*`` (recorded with
            ``--robot.tactile.images=true``).
        object_state: also put the task objects' poses in ``observation.environment_state``
            (after the tactile state): simulation-only privileged state for the
            low-dimensional route; the dataset needs ``observation.sim.object_pose``
            (recorded with ``--robot.object_state=true``, as ``dexteleop-collect`` does).
        relative_actions: train on action chunks relative to the current measured joints
            (``dexteleop.policies.relative_actions``; diffusion only, evaluated with
            ``dexteleop-rollout``, which adds the state back).
        cameras: train on the recorded cameras; ``false`` is the low-dimensional route
            (joints and ``observation.environment_state`` only), trained on a copy of the
            dataset without its videos (made once, kept in ``merged_dir``).
        preset: training flags for a known scale (``dexteleop.configs.train_presets``);
            applied by :func:`~dexteleop.policies.tactile_training.train_args` before
            parsing, command-line flags win.
        merged_dir: where several ``--dataset.repo_id=[...]`` datasets are merged.
    """

    tactile: bool = True
    tactile_images: bool = False
    object_state: bool = False
    relative_actions: bool = False
    cameras: bool = True
    preset: str | None = None
    merged_dir: Path = Path("outputs/datasets")

    def __post_init__(self) -> None:
        # Cooperative: in DexTeleopTrainConfig, LeRobot's TrainPipelineConfig comes next.
        parent = getattr(super(), "__post_init__", None)
        if parent is not None:
            parent()
        if self.preset is not None:
            train_preset(self.preset)  # raises ConfigError naming the presets
