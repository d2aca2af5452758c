"""Training sets derived with LeRobot's own dataset tools: several datasets merged into one,
and a dataset without its cameras.

LeRobot 0.6.1's training accepts one dataset (its ``MultiLeRobotDataset`` is disabled in
``make_dataset``), so ``dexteleop-train --dataset.repo_id=[a,b]`` merges the datasets once
with ``lerobot.datasets.aggregate.aggregate_datasets`` (the code behind
``lerobot-edit-dataset``'s merge: data and videos copied, statistics combined with
``aggregate_stats``) and trains on the merge. The merge is cached: its folder is named
after a hash of the sources, and reused while the sources are unchanged.

The low-dimensional route (``--cameras=false``) trains on a copy without the video
features, made once with ``lerobot.datasets.dataset_tools.remove_feature`` (cached the
same way): LeRobot's dataset decodes every video feature of every sample, used by the
policy or not, and decoding would dominate a CPU training step.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import shutil
import time
from collections.abc import Sequence
from pathlib import Path

from dexteleop.errors import ConfigError

logger = logging.getLogger(__name__)

MERGED_REPO_PREFIX = "local/merged_"
_DONE = "dexteleop_merge.json"


def parse_list_flag(value: str) -> list[str]:
    """``"[a, b]"`` -> ``["a", "b"]``; a plain value -> ``[value]``."""
    text = value.strip()
    if text.startswith("[") and text.endswith("]"):
        items = [s.strip().strip("'\"") for s in text[1:-1].split(",")]
        return [s for s in items if s]
    return [text]


def _fingerprint(repo_ids: Sequence[str], roots: Sequence[Path | None]) -> str:
    parts = []
    for repo_id, root in zip(repo_ids, roots, strict=True):
        info = Path(root) / "meta/info.json" if root is not None else None
        stamp = info.stat().st_mtime_ns if info is not None and info.is_file() else 0
        parts.append(f"{repo_id}|{Path(root).resolve() if root else ''}|{stamp}")
    return hashlib.sha1("\n".join(parts).encode()).hexdigest()[:12]


def merge_datasets(
    repo_ids: Sequence[str],
    roots: Sequence[str | Path | None] | None = None,
    out_dir: str | Path = "outputs/datasets",
    wait_s: float = 3600.0,
) -> tuple[str, Path]:
    """Merge datasets into one (cached); returns ``(repo_id, root)`` of the merge.

    Args:
        repo_ids: the datasets' ids.
        roots: their local folders (None: LeRobot's cache / the Hub).
        out_dir: where merged datasets are kept.
        wait_s: non-main processes of a multi-GPU run wait this long [s] for the main
            process's merge.
    """
    if len(repo_ids) < 2:
        raise ConfigError(f"merge_datasets needs two datasets or more; got {list(repo_ids)}")
    root_list: list[Path | None] = (
        [Path(r) if r else None for r in roots] if roots else [None] * len(repo_ids)
    )
    if len(root_list) != len(repo_ids):
        raise ConfigError(
            f"--dataset.root lists {len(root_list)} folders for {len(repo_ids)} datasets "
            f"({list(repo_ids)}); give one root per repo_id, in the same order"
        )
    key = _fingerprint(repo_ids, root_list)
    repo_id = MERGED_REPO_PREFIX + key
    root = Path(out_dir) / f"merged_{key}"
    if (root / "meta" / _DONE).is_file():
        logger.info("reusing merged dataset %s", root)
        return repo_id, root
    if os.environ.get("LOCAL_RANK", "0") != "0":
        deadline = time.monotonic() + wait_s
        while not (root / "meta" / _DONE).is_file():
            if time.monotonic() > deadline:
                raise ConfigError(f"timed out waiting for the main process to merge into {root}")
            time.sleep(2.0)
        return repo_id, root
    from lerobot.datasets.aggregate import aggregate_datasets

    tmp = root.with_name(root.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        aggregate_datasets(
            list(repo_ids),
            repo_id,
            roots=root_list if any(r is not None for r in root_list) else None,  # type: ignore[arg-type]
            aggr_root=tmp,
        )
    except Exception as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        raise ConfigError(
            f"cannot merge datasets {list(repo_ids)} (LeRobot's aggregate_datasets: {exc}); "
            "datasets must share fps, robot type and features"
        ) from exc
    sources = [
        {"repo_id": r, "root": str(p) if p is not None else None}
        for r, p in zip(repo_ids, root_list, strict=True)
    ]
    (tmp / "meta" / _DONE).write_text(json.dumps({"sources": sources}, indent=2))
    shutil.rmtree(root, ignore_errors=True)
    os.replace(tmp, root)
    logger.info("merged %d datasets into %s", len(repo_ids), root)
    return repo_id, root


def without_cameras(
    repo_id: str, root: str | Path | None, out_dir: str | Path = "outputs/datasets"
) -> tuple[str, Path]:
    """A copy of the dataset without its cameras (cached); returns its ``(repo_id, root)``,
    or the dataset itself when it has none."""
    from lerobot.datasets.dataset_tools import remove_feature
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    source = LeRobotDataset(repo_id, root=root, video_backend="pyav")
    # The cameras only: fingertip deformation maps stay for --tactile_images.
    videos = [k for k in source.meta.video_keys if k.startswith("observation.images.")]
    if not videos:
        return repo_id, Path(source.root)
    key = _fingerprint([repo_id], [Path(source.root)])
    new_id = f"local/lowdim_{key}"
    new_root = Path(out_dir) / f"lowdim_{key}"
    if (new_root / "meta" / _DONE).is_file():
        logger.info("reusing the camera-less copy %s", new_root)
        return new_id, new_root
    tmp = new_root.with_name(new_root.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    remove_feature(source, videos, output_dir=tmp, repo_id=new_id)
    source_info = {"repo_id": repo_id, "root": str(source.root), "removed": videos}
    (tmp / "meta" / _DONE).write_text(json.dumps({"sources": [source_info]}, indent=2))
    shutil.rmtree(new_root, ignore_errors=True)
    os.replace(tmp, new_root)
    logger.info("copied %s without its cameras %s into %s", repo_id, videos, new_root)
    return new_id, new_root
