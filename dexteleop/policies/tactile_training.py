"""Training a LeRobot policy on dexteleop datasets with the tactile data reaching it.

What ``dexteleop-train`` adds to ``lerobot-train`` (whose loop, checkpoints and logging
are used as they are, ``lerobot.scripts.lerobot_train.train``):

- :class:`DexTeleopTrainConfig`: LeRobot's ``TrainPipelineConfig`` plus ``--tactile``
  (the dataset is seen through :class:`~dexteleop.policies.tactile_view.TactileTrainingView`,
  which exposes the fingertip forces and contact activations as
  ``observation.environment_state``; ``false`` trains the same policy without them),
  ``--tactile_images`` (the fingertip deformation maps as one mosaic image,
  ``observation.images.tactile``, :mod:`dexteleop.policies.tactile_images`),
  ``--object_state`` (the simulated objects' poses appended to the environment state:
  the low-dimensional route), ``--relative_actions`` (action chunks relative to the
  measured joints, :mod:`dexteleop.policies.relative_actions`), ``--preset``
  (training flags for a known scale, ``dexteleop.configs.train_presets``) and
  ``--merged_dir``;
- :func:`train_args`: the defaults (``--policy.type=diffusion``; ``--policy.device=cuda``
  where a GPU exists, else ``cpu``; ``--policy.push_to_hub=false`` unless
  ``--policy.repo_id`` is given; MIN_MAX normalisation of the tactile state) and the
  preset's flags, each unless the command line gives that flag;
- several datasets: ``--dataset.repo_id=[a,b] --dataset.root=[path_a,path_b]`` are merged
  once with LeRobot's ``aggregate_datasets`` (``dexteleop.policies.dataset_merge``).
"""

from __future__ import annotations

import json
import logging
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lerobot import policies  # noqa: F401  (registers the policy types: --policy.type=...)
from lerobot.configs.train import TrainPipelineConfig
from lerobot.utils.constants import PRETRAINED_MODEL_DIR

import dexteleop.envs  # noqa: F401  (registers --env.type=dexteleop)
from dexteleop.configs.train_presets import NORMALIZATION, train_preset
from dexteleop.datasets.dataset_schema import DEFORM_IMAGE_KEYS, OBJECT_POSE
from dexteleop.datasets.tactile_features import ENV_STATE, TACTILE_NAMES, environment_sources
from dexteleop.errors import ConfigError
from dexteleop.policies.dataset_merge import merge_datasets, parse_list_flag, without_cameras
from dexteleop.policies.in_memory_frames import InMemoryFrames
from dexteleop.policies.relative_actions import RELATIVE_ACTIONS, RELATIVE_JOINTS
from dexteleop.policies.tactile_images import MOSAIC_GRID, TACTILE_IMAGE
from dexteleop.policies.tactile_view import TactileTrainingView
from dexteleop.policies.train_options import TrainOptions

logger = logging.getLogger(__name__)

TRAINING_INFO = "dexteleop_training.json"
"""Written next to each saved ``pretrained_model``: how its inputs were built."""


@dataclass
class DexTeleopTrainConfig(TrainOptions, TrainPipelineConfig):
    # LeRobot's config plus TrainOptions; ``--help`` shows this docstring.
    __doc__ = (
        "``lerobot-train``'s config plus the dexteleop options.\n"
        + (TrainOptions.__doc__ or "").split("\n", 1)[1]
    )


def flag_key(arg: str) -> str | None:
    """``"--policy.device=cpu"`` -> ``"policy.device"``; None for a non-flag token."""
    if not arg.startswith("--"):
        return None
    return arg[2:].split("=", 1)[0]


def _flag_value(args: Sequence[str], key: str) -> str | None:
    for i, arg in enumerate(args):
        if arg.startswith(f"--{key}="):
            return arg.split("=", 1)[1]
        if arg == f"--{key}" and i + 1 < len(args) and not args[i + 1].startswith("--"):
            return args[i + 1]
    return None


def train_args(argv: Sequence[str], cuda_available: bool | None = None) -> list[str]:
    """``argv`` with the defaults and the ``--preset``'s flags put before it, each unless
    ``argv`` gives that flag (so the command line always wins)."""
    args = list(argv)
    given = {k for k in (flag_key(a) for a in args) if k is not None}
    preset = _flag_value(args, "preset")
    from_checkpoint = bool(given & {"policy.path", "config_path"})
    defaults: list[str] = list(train_preset(preset)) if preset else []
    if not from_checkpoint:
        defaults.insert(0, "--policy.type=diffusion")
        defaults.append(NORMALIZATION)
    if cuda_available is None:
        import torch

        cuda_available = torch.cuda.is_available()
    defaults.append(f"--policy.device={'cuda' if cuda_available else 'cpu'}")
    if "policy.repo_id" not in given:
        defaults.append("--policy.push_to_hub=false")
    seen: set[str] = set()
    prefix = []
    for flag in defaults:
        key = flag_key(flag)
        if key is None or key in given or key in seen:
            continue
        seen.add(key)
        prefix.append(flag)
    return prefix + args


def listed_datasets(cfg: DexTeleopTrainConfig) -> list[tuple[str, str | None]] | None:
    """``[(repo_id, root), ...]`` when ``--dataset.repo_id`` lists several datasets, else None."""
    repo = cfg.dataset.repo_id
    if not (isinstance(repo, str) and repo.strip().startswith("[")):
        return None

    repo_ids = parse_list_flag(repo)
    root = cfg.dataset.root
    roots = parse_list_flag(str(root)) if root is not None else [None] * len(repo_ids)
    if len(roots) != len(repo_ids):
        raise ConfigError(
            f"--dataset.root lists {len(roots)} folders for {len(repo_ids)} datasets; "
            "give one root per repo_id, in the same order"
        )
    return list(zip(repo_ids, roots, strict=True))


@contextmanager
def tactile_training_datasets(
    tactile: bool,
    tactile_images: bool = False,
    object_state: bool = False,
    relative_actions: bool = False,
) -> Iterator[list[TactileTrainingView]]:
    """While active, LeRobot's training builds its datasets through the tactile view;
    yields the list of the training views built."""
    from lerobot.scripts import lerobot_train

    original = lerobot_train.make_train_eval_datasets
    built: list[TactileTrainingView] = []

    def make(cfg: Any) -> tuple[Any, Any]:
        if cfg.dataset.streaming:
            raise ConfigError(
                "dexteleop-train reads tactile data from map-style datasets; "
                "got --dataset.streaming=true (use a local or downloaded dataset)"
            )
        train, evaluation = original(cfg)
        # Without videos the whole dataset fits in memory: LeRobot's items, ~30x faster.
        if not train.meta.video_keys:
            train = InMemoryFrames(train)
        view = TactileTrainingView(train, tactile, tactile_images, object_state, relative_actions)
        built.append(view)
        logger.info(
            "dexteleop training view: tactile=%s, tactile_images=%s, object_state=%s, "
            "relative_actions=%s, policy inputs %s",
            tactile,
            tactile_images,
            object_state,
            relative_actions,
            [k for k in view.meta.features if k.startswith("observation.")],
        )
        if evaluation is None:
            return view, None
        return view, TactileTrainingView(
            evaluation, tactile, tactile_images, object_state, relative_actions
        )

    lerobot_train.make_train_eval_datasets = make
    try:
        yield built
    finally:
        lerobot_train.make_train_eval_datasets = original


def training_info(
    tactile: bool,
    datasets: Any,
    tactile_image_size: tuple[int, int] | None = None,
    view: TactileTrainingView | None = None,
) -> dict[str, Any]:
    """The content of :data:`TRAINING_INFO`: how the checkpoint's inputs were built.

    ``tactile_image_size`` (height, width) [px] of the tactile mosaic, None without it;
    ``view``: the training view (its environment-state sources and names)."""
    meta = view.meta if view is not None else None
    sources = meta.sources if meta is not None else environment_sources(tactile, False)
    names = meta.environment_names if meta is not None else (TACTILE_NAMES if tactile else ())
    return {
        "tactile": tactile,
        "object_state": OBJECT_POSE in sources,
        RELATIVE_ACTIONS: bool(view.relative_actions) if view is not None else False,
        RELATIVE_JOINTS: list(view.relative_joints) if view is not None else [],
        "environment_state": (
            {"key": ENV_STATE, "sources": list(sources), "names": list(names)} if sources else None
        ),
        "tactile_images": (
            {
                "key": TACTILE_IMAGE,
                "sources": list(DEFORM_IMAGE_KEYS),
                "grid": list(MOSAIC_GRID),  # rows (left, right hand) x columns (thumb..pinky)
                "size": list(tactile_image_size),
            }
            if tactile_image_size is not None
            else None
        ),
        "datasets": datasets,
    }


@contextmanager
def training_info_with_every_checkpoint(
    tactile: bool, datasets: Any, views: list[TactileTrainingView]
) -> Iterator[None]:
    """While active, every checkpoint LeRobot's training saves gets :data:`TRAINING_INFO`
    in its ``pretrained_model`` folder as it is written, so a checkpoint taken during
    training rolls out with the inputs it was trained on (``views``: the training views,
    filled once LeRobot builds its datasets)."""
    from lerobot.scripts import lerobot_train

    original = lerobot_train.save_checkpoint

    def save(*args: Any, **kwargs: Any) -> None:
        original(*args, **kwargs)
        checkpoint_dir = Path(kwargs["checkpoint_dir"] if "checkpoint_dir" in kwargs else args[0])
        view = views[0] if views else None
        size = view.meta.tactile_image_size if view is not None else None
        path = checkpoint_dir / PRETRAINED_MODEL_DIR / TRAINING_INFO
        path.write_text(json.dumps(training_info(tactile, datasets, size, view), indent=2) + "\n")
        logger.info("wrote %s", path)

    lerobot_train.save_checkpoint = save
    try:
        yield
    finally:
        lerobot_train.save_checkpoint = original


def train(cfg: DexTeleopTrainConfig) -> Path:
    """Train as ``dexteleop-train`` does; returns the run's output folder."""
    from lerobot.scripts import lerobot_train

    if cfg.relative_actions:
        _check_relative_actions(cfg)
    listed = listed_datasets(cfg)
    if listed is not None:
        repo_id, root = merge_datasets(
            [r for r, _ in listed], [p for _, p in listed], cfg.merged_dir
        )
        cfg.dataset.repo_id, cfg.dataset.root = repo_id, str(root)
        datasets = [{"repo_id": r, "root": p} for r, p in listed]
    else:
        root = None if cfg.dataset.root is None else str(cfg.dataset.root)
        datasets = [{"repo_id": cfg.dataset.repo_id, "root": root}]
    if not cfg.cameras:
        repo_id, lowdim_root = without_cameras(
            cfg.dataset.repo_id, cfg.dataset.root, cfg.merged_dir
        )
        cfg.dataset.repo_id, cfg.dataset.root = repo_id, str(lowdim_root)
    # lerobot_train.train is wrapped by LeRobot's CLI parser, which parses sys.argv again
    # unless it is given a TrainPipelineConfig exactly (not a subclass): call it unwrapped.
    run = getattr(lerobot_train.train, "__wrapped__", lerobot_train.train)
    with (
        tactile_training_datasets(
            cfg.tactile, cfg.tactile_images, cfg.object_state, cfg.relative_actions
        ) as views,
        training_info_with_every_checkpoint(cfg.tactile, datasets, views),
    ):
        run(cfg)
    return Path(cfg.output_dir)


def _check_relative_actions(cfg: DexTeleopTrainConfig) -> None:
    """Relative chunks need dexteleop's runner to add the state back: refuse the paths
    that would send them as absolute joint targets."""
    if cfg.policy is not None and cfg.policy.type != "diffusion":
        raise ConfigError(
            f"--relative_actions=true with --policy.type={cfg.policy.type}; expected "
            "diffusion (dexteleop's policy runner adds the state back per diffusion chunk)"
        )
    if cfg.env is not None:
        raise ConfigError(
            "--relative_actions=true with --env.type=...: LeRobot's evaluation during "
            "training would send the relative actions as joint targets; train without "
            "--env and evaluate the checkpoint with dexteleop-rollout"
        )
