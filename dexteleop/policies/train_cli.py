"""``dexteleop-train``: LeRobot's ``lerobot-train`` with the tactile data reaching the policy.

Every ``lerobot-train`` flag works as is (``--dataset.*``, ``--policy.*``, ``--env.*``,
``--steps``, ``--batch_size``, ``--output_dir``, ``--resume``, ...); the training loop,
checkpoints and logging are LeRobot's own (``lerobot.scripts.lerobot_train.train``).
What this layer adds:

- ``--tactile=true|false`` (default true): the dataset is seen through
  :class:`~dexteleop.policies.tactile_view.TactileTrainingView`, which exposes the
  fingertip forces and contact activations as ``observation.environment_state`` (what
  the diffusion policy conditions on besides the joints and the cameras); ``false``
  trains the same policy without tactile input.
- ``--preset=NAME``: training flags for a known scale (``dexteleop.configs.train_presets``);
  flags on the command line win over the preset's.
- defaults: ``--policy.type=diffusion``; ``--policy.device=cuda`` where a GPU exists,
  else ``cpu``; ``--policy.push_to_hub=false`` unless ``--policy.repo_id`` is given;
  MIN_MAX normalisation of the tactile state.
- several datasets: ``--dataset.repo_id=[a,b] --dataset.root=[path_a,path_b]`` merges
  them once with LeRobot's ``aggregate_datasets`` (``dexteleop.policies.dataset_merge``).

Multi-GPU: ``accelerate launch --multi_gpu --num_processes=N -m
dexteleop.policies.train_cli ...`` (LeRobot's training is accelerate-native).
"""

from __future__ import annotations

import json
import logging
import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from dexteleop.configs.train_presets import NORMALIZATION, train_preset
from dexteleop.errors import ConfigError, DexTeleopError
from dexteleop.policies.tactile_view import (
    ENV_STATE,
    TACTILE_NAMES,
    TACTILE_SOURCES,
    TactileTrainingView,
)

logger = logging.getLogger(__name__)

TRAINING_INFO = "dexteleop_training.json"
"""Written next to each saved ``pretrained_model``: how its inputs were built."""

_TRUE = ("true", "1", "yes")
_FALSE = ("false", "0", "no")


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


def _drop_flag(args: list[str], key: str) -> list[str]:
    out: list[str] = []
    skip = False
    for i, arg in enumerate(args):
        if skip:
            skip = False
            continue
        if arg == f"--{key}":
            skip = i + 1 < len(args) and not args[i + 1].startswith("--")
            continue
        if arg.startswith(f"--{key}="):
            continue
        out.append(arg)
    return out


def _parse_bool(name: str, value: str) -> bool:
    v = value.strip().lower()
    if v in _TRUE:
        return True
    if v in _FALSE:
        return False
    raise ConfigError(f"--{name}={value!r}; expected true or false")


def build_train_args(
    argv: Sequence[str], cuda_available: bool | None = None
) -> tuple[list[str], dict[str, Any]]:
    """Split ``dexteleop-train`` arguments into ``lerobot-train`` arguments and own options.

    Returns ``(lerobot_args, options)``; options: ``tactile`` (bool), ``preset`` (str or
    None), ``datasets`` (list of ``(repo_id, root)`` when several were given).
    """
    args = list(argv)
    tactile_text = _flag_value(args, "tactile")
    args = _drop_flag(args, "tactile")
    preset = _flag_value(args, "preset")
    args = _drop_flag(args, "preset")
    merged_dir = _flag_value(args, "merged_dir")
    args = _drop_flag(args, "merged_dir")
    options: dict[str, Any] = {
        "tactile": _parse_bool("tactile", tactile_text) if tactile_text is not None else True,
        "preset": preset,
        "datasets": None,
        "merged_dir": merged_dir or "outputs/datasets",
    }
    given = {k for k in (flag_key(a) for a in args) if k is not None}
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
    args = prefix + args
    repo = _flag_value(args, "dataset.repo_id")
    if repo is not None and repo.strip().startswith("["):
        from dexteleop.policies.dataset_merge import parse_list_flag

        repo_ids = parse_list_flag(repo)
        root_text = _flag_value(args, "dataset.root")
        roots = parse_list_flag(root_text) if root_text is not None else [None] * len(repo_ids)
        if len(roots) != len(repo_ids):
            raise ConfigError(
                f"--dataset.root lists {len(roots)} folders for {len(repo_ids)} datasets; "
                "give one root per repo_id, in the same order"
            )
        options["datasets"] = list(zip(repo_ids, roots, strict=True))
    return args, options


@contextmanager
def tactile_training_datasets(tactile: bool) -> Iterator[None]:
    """While active, LeRobot's training builds its datasets through the tactile view."""
    from lerobot.scripts import lerobot_train

    original = lerobot_train.make_train_eval_datasets

    def make(cfg: Any) -> tuple[Any, Any]:
        if cfg.dataset.streaming:
            raise ConfigError(
                "dexteleop-train reads tactile data from map-style datasets; "
                "got --dataset.streaming=true (use a local or downloaded dataset)"
            )
        train, evaluation = original(cfg)
        view = TactileTrainingView(train, tactile)
        logger.info(
            "dexteleop training view: tactile=%s, policy inputs %s",
            tactile,
            [k for k in view.meta.features if k.startswith("observation.")],
        )
        return view, (TactileTrainingView(evaluation, tactile) if evaluation is not None else None)

    lerobot_train.make_train_eval_datasets = make
    try:
        yield
    finally:
        lerobot_train.make_train_eval_datasets = original


def write_training_info(output_dir: Path, tactile: bool, datasets: Any) -> list[Path]:
    """Write :data:`TRAINING_INFO` into every checkpoint's ``pretrained_model`` folder."""
    info = {
        "tactile": tactile,
        "environment_state": (
            {"key": ENV_STATE, "sources": list(TACTILE_SOURCES), "names": list(TACTILE_NAMES)}
            if tactile
            else None
        ),
        "datasets": datasets,
    }
    written = []
    for model_dir in sorted(Path(output_dir).glob("checkpoints/*/pretrained_model")):
        path = model_dir / TRAINING_INFO
        path.write_text(json.dumps(info, indent=2) + "\n")
        written.append(path)
    return written


def run_training(argv: Sequence[str]) -> Path:
    """Train as ``dexteleop-train argv...`` would; returns the run's output folder."""
    from lerobot.configs import parser
    from lerobot.configs.train import TrainPipelineConfig
    from lerobot.scripts import lerobot_train

    import dexteleop.envs  # noqa: F401  (registers --env.type=dexteleop)

    args, options = build_train_args(argv)
    datasets = None
    if options["datasets"] is not None:
        from dexteleop.policies.dataset_merge import merge_datasets

        repo_ids = [r for r, _ in options["datasets"]]
        roots = [p for _, p in options["datasets"]]
        repo_id, root = merge_datasets(repo_ids, roots, options["merged_dir"])
        args = _drop_flag(_drop_flag(args, "dataset.repo_id"), "dataset.root")
        args += [f"--dataset.repo_id={repo_id}", f"--dataset.root={root}"]
        datasets = [{"repo_id": r, "root": p} for r, p in options["datasets"]]
    else:
        repo_id, root = _flag_value(args, "dataset.repo_id"), _flag_value(args, "dataset.root")
        datasets = [{"repo_id": repo_id, "root": root}]
    result: dict[str, Path] = {}

    def _train(cfg: TrainPipelineConfig) -> None:
        with tactile_training_datasets(options["tactile"]):
            lerobot_train.train(cfg)
        result["output_dir"] = Path(cfg.output_dir)

    # parser.wrap reads the config class from the annotation and the flags from sys.argv.
    _train.__annotations__["cfg"] = TrainPipelineConfig
    wrapped = parser.wrap()(_train)
    saved_argv = sys.argv
    sys.argv = [saved_argv[0] if saved_argv else "dexteleop-train", *args]
    try:
        wrapped()
    finally:
        sys.argv = saved_argv
    out = result["output_dir"]
    for path in write_training_info(out, options["tactile"], datasets):
        logger.info("wrote %s", path)
    return out


def main(argv: Sequence[str] | None = None) -> None:
    """Entry point of ``dexteleop-train``."""
    from lerobot.utils.import_utils import register_third_party_plugins

    register_third_party_plugins()
    try:
        out = run_training(sys.argv[1:] if argv is None else argv)
    except DexTeleopError as e:
        print(f"dexteleop-train: {e}", file=sys.stderr)
        raise SystemExit(2) from None
    print(f"dexteleop-train: checkpoints in {out / 'checkpoints'}")


if __name__ == "__main__":
    main()
