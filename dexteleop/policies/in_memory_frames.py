"""A low-dimensional LeRobot dataset held in memory: LeRobot's own items, without the
per-item Hugging Face ``datasets`` queries.

LeRobot's ``LeRobotDataset.__getitem__`` reads the frame's row and then, per key with a
time window (``delta_timestamps``: the observation history and the action chunk), selects
the window's rows from the Arrow table: about 10 ms an item for a dexteleop dataset, so a
batch of 64 costs 0.6 s of a CPU training step whose network needs less. Without video
features the whole dataset is a few hundred MB of numbers (200 demonstrations: 110k
frames): :class:`InMemoryFrames` loads every column once as a tensor and builds the same
items by index arithmetic (windows clamped to the episode, ``<key>_is_pad`` masks, the task
text), exactly as LeRobot's reader does (tested item for item against it).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from dexteleop.errors import ConfigError


class InMemoryFrames(torch.utils.data.Dataset):
    """The items of ``dataset`` (a ``LeRobotDataset`` without video features), from memory.

    Args:
        dataset: the loaded dataset, with the training's ``delta_timestamps``.

    Raises:
        ConfigError: when the dataset has video features (they are decoded per item) or
            image transforms.
    """

    def __init__(self, dataset: Any) -> None:
        meta = dataset.meta
        if meta.video_keys:
            raise ConfigError(
                f"InMemoryFrames holds low-dimensional datasets only; {meta.repo_id!r} has "
                f"video features {list(meta.video_keys)}"
            )
        if getattr(dataset, "image_transforms", None) is not None:
            raise ConfigError("InMemoryFrames does not apply image transforms")
        self.dataset = dataset
        self.meta = meta
        rows = dataset.hf_dataset.with_format("numpy")[:]  # every column, all rows
        self.columns: dict[str, torch.Tensor] = {
            name: torch.from_numpy(np.ascontiguousarray(np.stack(values)))
            for name, values in rows.items()
        }
        index = self.columns["index"].numpy()
        # Absolute frame index -> row (a dataset may hold a subset of the episodes).
        self._row_of = np.full(int(index.max()) + 1, -1, dtype=np.int64)
        self._row_of[index] = np.arange(len(index))
        episodes = meta.episodes
        self._ep_start = {
            int(e): int(s)
            for e, s in zip(episodes["episode_index"], episodes["dataset_from_index"], strict=True)
        }
        self._ep_end = {
            int(e): int(s)
            for e, s in zip(episodes["episode_index"], episodes["dataset_to_index"], strict=True)
        }
        self.delta_indices: dict[str, list[int]] = dict(dataset.reader.delta_indices or {})
        self._tasks = list(meta.tasks.index)

    def __len__(self) -> int:
        return len(self.columns["index"])

    def __getitem__(self, idx: int) -> dict[str, Any]:
        item = {name: col[idx] for name, col in self.columns.items()}
        ep = int(item["episode_index"])
        abs_idx = int(item["index"])
        start, end = self._ep_start[ep], self._ep_end[ep]
        for key, deltas in self.delta_indices.items():
            wanted = np.asarray(deltas) + abs_idx
            rows = self._row_of[np.clip(wanted, start, end - 1)]
            item[key] = self.columns[key][rows]
            item[f"{key}_is_pad"] = torch.from_numpy((wanted < start) | (wanted >= end))
        item["task"] = self._tasks[int(item["task_index"])]
        return item

    def __getattr__(self, name: str) -> Any:
        # The training loop reads episodes, num_frames, ... from the dataset as is.
        if name.startswith("__") or name in ("dataset", "meta", "columns"):
            raise AttributeError(name)
        return getattr(self.dataset, name)
