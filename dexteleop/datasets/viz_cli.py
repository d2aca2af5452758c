"""``dexteleop-viz``: view a recorded dataset episode or an episode MCAP in Rerun.

Examples::

    dexteleop-viz --repo_id=local/balls --root=outputs/balls --episode=0 --save=ep0.rrd
    dexteleop-viz --mcap=outputs/balls/raw/episode_000000.mcap --save=ep0_raw.rrd
    dexteleop-viz --repo_id=local/balls --root=outputs/balls --mode=serve   # remote viewer

Headless it never waits for a display: ``--save`` writes an ``.rrd``; ``--mode=serve``
serves gRPC (the viewer connects to the printed URL) and keeps serving until Ctrl-C.
"""

from __future__ import annotations

import json
import logging
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import draccus
import numpy as np

from dexteleop.datasets.dataset_schema import DatasetSchema, frame_arrays
from dexteleop.datasets.episode_writer import DATASET_JSON
from dexteleop.datasets.mcap import HAND_TOPICS, McapStreamReader
from dexteleop.datasets.mcap.mcap_read_report import McapReadReport
from dexteleop.datasets.raw_stream_logger import (
    COMMAND_TOPIC,
    JOINT_STATE_TOPIC,
    QUALITY_TOPIC,
    TACTILE_TOPIC,
)
from dexteleop.datasets.rerun_view import RerunView, make_blueprint, open_recording
from dexteleop.errors import ConfigError, DexTeleopError, RecordingError

logger = logging.getLogger(__name__)


@dataclass
class VizConfig:
    """``dexteleop-viz`` options.

    Attributes:
        repo_id: dataset id (with ``root``) to view.
        root: dataset folder.
        episode: episode index in the dataset.
        mcap: an episode MCAP file to view instead of a dataset.
        save: write an ``.rrd`` here.
        mode: ``none`` (file only), ``auto``, ``spawn``, ``serve`` or ``connect``.
        url: viewer URL for ``connect``.
        image_every: log every n-th camera frame.
        f_min, f_max: force window [N] (default: from the dataset's ``meta/dexteleop.json``).
    """

    repo_id: str | None = None
    root: Path | None = None
    episode: int = 0
    mcap: Path | None = None
    save: Path | None = None
    mode: str = "none"
    url: str | None = None
    image_every: int = 1
    f_min: float | None = None
    f_max: float | None = None


def _force_window(cfg: VizConfig, root: Path | None) -> tuple[float, float]:
    window = [1.0, 6.0]
    if root is not None and (root / DATASET_JSON).is_file():
        window = json.loads((root / DATASET_JSON).read_text()).get("force_window", window)
    return (
        cfg.f_min if cfg.f_min is not None else float(window[0]),
        cfg.f_max if cfg.f_max is not None else float(window[1]),
    )


def log_dataset_episode(view: RerunView, repo_id: str, root: Path, episode: int) -> int:
    """Log one dataset episode; returns the frames logged."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset(repo_id, root=root, episodes=[episode])
    if len(ds) == 0:
        raise RecordingError(f"episode {episode} of {str(root)!r} has no frames")
    keys = DatasetSchema.from_features(ds.meta.features).image_keys
    for i in range(len(ds)):
        item = ds[i]
        images = None
        if i % view.image_every == 0:
            images = {
                name: (item[key].permute(1, 2, 0).numpy() * 255).round().astype(np.uint8)
                for name, key in keys.items()
            }
        view.log_frame_arrays(float(item["timestamp"]), i, frame_arrays(item), images)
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


def run(cfg: VizConfig) -> dict[str, object]:
    """View what ``cfg`` names; returns what was logged and where."""
    if (cfg.mcap is None) == (cfg.repo_id is None or cfg.root is None):
        raise ConfigError("give either --mcap=FILE or both --repo_id and --root")
    if cfg.save is None and cfg.mode == "none":
        raise ConfigError("nothing to show on: give --save=FILE.rrd or --mode=serve/spawn/connect")
    cameras: list[str] = []
    if cfg.mcap is None:
        from lerobot.datasets.dataset_metadata import LeRobotDatasetMetadata

        assert cfg.repo_id is not None and cfg.root is not None
        meta = LeRobotDatasetMetadata(cfg.repo_id, root=cfg.root)
        cameras = list(DatasetSchema.from_features(meta.features).cameras)
    blueprint = make_blueprint(cameras)
    rec, url = open_recording(
        "dexteleop_viz", rrd_path=cfg.save, mode=cfg.mode, url=cfg.url, blueprint=blueprint
    )
    if url:
        print(f"serving Rerun at {url} (open with: rerun --connect {url})", flush=True)
    window = _force_window(cfg, cfg.root if cfg.mcap is None else cfg.mcap.parent.parent)
    view = RerunView(rec, cameras, force_window=window, image_every=cfg.image_every)
    report = None
    if cfg.mcap is not None:
        n, report = log_mcap(view, cfg.mcap)
    else:
        assert cfg.repo_id is not None and cfg.root is not None
        n = log_dataset_episode(view, cfg.repo_id, cfg.root, cfg.episode)
    rec.flush()
    if url is None:
        rec.disconnect()  # closes the file sink, writing the .rrd footer
    return {
        "logged": n,
        "rrd": str(cfg.save) if cfg.save else None,
        "url": url,
        "mcap_report": report.to_dict() if report is not None else None,
    }


def main(argv: list[str] | None = None) -> None:
    logging.basicConfig(level=logging.INFO)
    cfg = draccus.parse(VizConfig, args=argv)
    try:
        out = run(cfg)
    except DexTeleopError as e:
        print(f"dexteleop-viz: {e}", file=sys.stderr)
        raise SystemExit(2) from None
    if out["rrd"]:
        print(f"wrote {out['rrd']} ({out['logged']} entries; open with: rerun {out['rrd']})")
    if out["url"]:
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass


if __name__ == "__main__":
    main()
