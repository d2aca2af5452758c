"""Viewing a recorded episode in Rerun: a dataset episode or an episode's raw-stream MCAP.

What ``dexteleop-viz`` shows: the robot in 3D from the model geometry, the tracked human
hands, fingertip force arrows at the contact points, ``q_tele`` against ``q_final`` per
joint, force time series with the force window, the cameras and, where the dataset has
them (``observation.tactile.deform.<tip>``), the fingertip deformation maps as one mosaic
(:class:`RerunView`).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from dexteleop.datasets.dataset_schema import DEFORM_IMAGE_KEYS, DatasetSchema, frame_arrays
from dexteleop.datasets.episode_writer import DATASET_JSON
from dexteleop.datasets.raw_stream_logger import (
    COMMAND_TOPIC,
    JOINT_STATE_TOPIC,
    QUALITY_TOPIC,
    TACTILE_TOPIC,
)
from dexteleop.datasets.rerun_view import RerunView
from dexteleop.errors import RecordingError
from dexteleop.tracking.mcap import HAND_TOPICS, McapReadReport, McapStreamReader

# Force window [N] shown when the dataset does not record one.
DEFAULT_FORCE_WINDOW = (1.0, 6.0)


def recorded_force_window(root: Path | None) -> tuple[float, float]:
    """The force window ``(f_min, f_max)`` [N] a dataset was recorded with (its
    ``meta/dexteleop.json``), else :data:`DEFAULT_FORCE_WINDOW`."""
    window = list(DEFAULT_FORCE_WINDOW)
    if root is not None and (root / DATASET_JSON).is_file():
        window = json.loads((root / DATASET_JSON).read_text()).get("force_window", window)
    return float(window[0]), float(window[1])


def log_dataset_episode(view: RerunView, repo_id: str, root: Path, episode: int) -> int:
    """Log one dataset episode; returns the frames logged."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset(repo_id, root=root, episodes=[episode])
    if len(ds) == 0:
        raise RecordingError(f"episode {episode} of {str(root)!r} has no frames")
    schema = DatasetSchema.from_features(ds.meta.features)
    keys = schema.image_keys
    for i in range(len(ds)):
        item = ds[i]
        images = None
        deform = None
        if i % view.image_every == 0:
            # Video frames come back as float (3, H, W) in [0, 1].
            images = {
                name: (item[key].permute(1, 2, 0).numpy() * 255).round().astype(np.uint8)
                for name, key in keys.items()
            }
            if schema.tactile_images:
                # Grey maps: channel 0 carries the level.
                deform = [
                    (item[key][0].numpy() * 255).round().astype(np.uint8)
                    for key in DEFORM_IMAGE_KEYS
                ]
        view.log_frame_arrays(float(item["timestamp"]), i, frame_arrays(item), images, deform)
    return len(ds)


def log_mcap(view: RerunView, path: Path) -> tuple[int, McapReadReport]:
    """Log an episode MCAP's raw streams at their log times.

    Damaged parts are skipped (and logged with their offsets); returns the messages logged
    and the read report. Raises :class:`RecordingError` when nothing could be shown.
    """
    reader = McapStreamReader(path)
    t0: int | None = None
    n = 0
    hands = {topic: side for side, topic in HAND_TOPICS.items()}
    quality: list[dict[str, object]] = []
    bad = 0
    for m in reader.messages():
        t0 = m.log_time_ns if t0 is None else t0
        view.set_time((m.log_time_ns - t0) * 1e-9)
        d = m.data
        try:
            if m.topic == JOINT_STATE_TOPIC:
                view.log_robot(np.asarray(d["position"]))
            elif m.topic == TACTILE_TOPIC:
                view.log_tactile(np.asarray(d["force"]), np.asarray(d["contact_point"]))
            elif m.topic == COMMAND_TOPIC:
                view.log_command(np.asarray(d["q_tele"]), np.asarray(d["q_final"]))
            elif m.topic in hands:
                # Raw tracking is in the source's frame (usually the headset's), so it gets
                # its own space instead of being drawn in the robot world.
                side = hands[m.topic]
                joints = np.zeros((2, 26, 3))
                valid = np.zeros(2, bool)
                k = 0 if side == "left" else 1
                joints[k] = np.asarray(d["positions"]).reshape(26, 3)
                valid[k] = bool(d.get("tracked", True))
                view.log_hands(joints, valid, root=f"tracking_{d.get('frame_id', 'xr')}")
            elif m.topic == QUALITY_TOPIC:
                view.log_quality(d)
                quality.append(d)
            else:
                continue
        except (KeyError, TypeError, ValueError):
            bad += 1  # a message of the wrong shape: skipped, counted
            continue
        n += 1
    rep = reader.report
    if n == 0:
        raise RecordingError(
            f"MCAP file {str(path)!r} holds nothing to show ({rep.describe()}); expected "
            "dexteleop raw streams (/robot/..., /teleop/..., /tracking/...)"
        )
    if rep.damaged:
        print(f"warning: {path}: {rep.describe()}", file=sys.stderr)
    if bad:
        print(f"warning: {path}: {bad} messages of an unexpected shape skipped", file=sys.stderr)
    for q in quality:
        print(f"tracking quality: {json.dumps(q)}")
    return n, rep
