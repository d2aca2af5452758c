"""Crash-safe episode writing on top of LeRobot's ``LeRobotDataset`` (v3).

Why a wrapper: LeRobot v3 keeps the data and episode-metadata ``ParquetWriter`` objects
open across episodes and writes their footers only in ``finalize()``; a ``kill -9`` then
leaves footer-less parquet files and *every* episode of the session unreadable. Here each
saved episode is committed on its own:

1. before ``save_episode`` a journal (``meta/dexteleop_journal.json``) lists the files
   under ``data/``, ``videos/`` and ``meta/episodes/`` and backs up ``info.json``,
   ``stats.json`` and ``tasks.parquet`` (the only files LeRobot rewrites in place);
2. ``save_episode()`` then ``finalize()`` close every parquet writer (footers written);
3. deleting the journal is the commit point;
4. the episode's MCAP file is renamed from ``*.partial.mcap`` and recorded in
   ``meta/dexteleop_episodes.jsonl``;
5. the dataset is reopened with ``LeRobotDataset.resume``: LeRobot then starts new data,
   episode-metadata and video files for the next episode (it never appends to files of a
   previous session), so committed files are never opened for writing again.

A kill between two saves therefore leaves only closed, consistent files plus temporary
frames (``images/``, ``tmp*/``) that stock LeRobot ignores. A kill *during* a save leaves
the journal; :func:`repair_dataset` (run by ``resume=True``) rolls it back. The cost is one
set of files per episode and about a second per save to reopen the dataset.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import time
from collections.abc import Iterable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from lerobot.configs.video import RGBEncoderConfig
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from dexteleop.datasets.dataset_schema import SCHEMA_VERSION, DatasetSchema
from dexteleop.datasets.raw_stream_logger import RawStreamLogger
from dexteleop.datasets.sampled_stats_video_encoder import RecordingDataset
from dexteleop.datasets.teleop_step import TeleopStep
from dexteleop.errors import RecordingError

logger = logging.getLogger(__name__)

RAW_DIR = "raw"
EPISODES_JSONL = "meta/dexteleop_episodes.jsonl"
DATASET_JSON = "meta/dexteleop.json"
JOURNAL = "meta/dexteleop_journal.json"
BACKUP_DIR = "meta/.dexteleop_backup"
_BACKED_UP = ("meta/info.json", "meta/stats.json", "meta/tasks.parquet")
_TRACKED_DIRS = ("data", "videos", "meta/episodes")


def mcap_relpath(episode_index: int, partial: bool = False) -> str:
    """Path of an episode's MCAP file relative to the dataset root."""
    suffix = ".partial.mcap" if partial else ".mcap"
    return f"{RAW_DIR}/episode_{episode_index:06d}{suffix}"


@dataclass
class SavedEpisode:
    """What :meth:`EpisodeWriter.save_episode` committed.

    Attributes:
        episode_index: index in the dataset.
        length: frames.
        mcap: MCAP path relative to the dataset root.
        save_time_s: wall time of the save (encode, write, finalize, reopen) [s].
        extra: recorder figures stored with it (dropped frames, peak force, ...).
    """

    episode_index: int
    length: int
    task: str
    mcap: str
    save_time_s: float
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass
class RepairReport:
    """What :func:`repair_dataset` found and did."""

    rolled_back_save: bool = False
    removed: list[str] = field(default_factory=list)
    interrupted_mcaps: list[str] = field(default_factory=list)
    recovered_mcaps: list[str] = field(default_factory=list)

    @property
    def changed(self) -> bool:
        return bool(
            self.rolled_back_save or self.removed or self.interrupted_mcaps or self.recovered_mcaps
        )


def _fsync_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (temp file, fsync, rename)."""
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _list_files(root: Path, dirs: Iterable[str]) -> list[str]:
    out = []
    for d in dirs:
        base = root / d
        if base.is_dir():
            out += [str(p.relative_to(root)) for p in base.rglob("*") if p.is_file()]
    return sorted(out)


def read_episode_records(root: str | Path) -> list[dict[str, Any]]:
    """The per-episode records of ``meta/dexteleop_episodes.jsonl`` (skips a torn last line)."""
    path = Path(root) / EPISODES_JSONL
    if not path.is_file():
        return []
    records = []
    for line in path.read_text().splitlines():
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            logger.warning("ignoring a torn line in %s", path)
    return records


def _total_episodes(root: Path) -> int:
    return int(json.loads((root / "meta/info.json").read_text())["total_episodes"])


def repair_dataset(root: str | Path) -> RepairReport:
    """Bring a dataset left by a crash back to its last committed episode.

    Rolls back an interrupted save (journal present), deletes LeRobot's temporary frames,
    moves MCAP files of uncommitted episodes to ``raw/interrupted/`` and reconciles
    ``meta/dexteleop_episodes.jsonl`` with ``meta/info.json``.
    """
    root = Path(root)
    report = RepairReport()
    if not (root / "meta/info.json").is_file():
        raise RecordingError(f"{str(root)!r} is not a LeRobot dataset (no meta/info.json)")
    journal = root / JOURNAL
    if journal.is_file():
        state = json.loads(journal.read_text())
        keep = set(state["files"])
        for rel in _list_files(root, _TRACKED_DIRS):
            if rel not in keep:
                (root / rel).unlink()
                report.removed.append(rel)
        for rel in _BACKED_UP:
            backup = root / BACKUP_DIR / Path(rel).name
            if backup.is_file():
                shutil.copy2(backup, root / rel)
            elif (root / rel).is_file():  # did not exist before the save (first episode)
                (root / rel).unlink()
                report.removed.append(rel)
        journal.unlink()
        report.rolled_back_save = True
        logger.warning("rolled back an interrupted save of episode %s", state["episode_index"])
    shutil.rmtree(root / BACKUP_DIR, ignore_errors=True)
    for tmp in [root / "images", *root.glob("tmp*")]:
        if tmp.is_dir():
            shutil.rmtree(tmp)
            report.removed.append(str(tmp.relative_to(root)))
    total = _total_episodes(root)
    records = {r["episode_index"]: r for r in read_episode_records(root)}
    for i in range(total):
        final, partial = root / mcap_relpath(i), root / mcap_relpath(i, partial=True)
        if i not in records:
            # Committed in LeRobot but the recorder died before recording the MCAP.
            if partial.is_file() and not final.is_file():
                partial.rename(final)
            records[i] = {
                "episode_index": i,
                "mcap": mcap_relpath(i) if final.is_file() else None,
                "recovered": True,
            }
            report.recovered_mcaps.append(mcap_relpath(i))
    interrupted = root / RAW_DIR / "interrupted"
    for p in sorted((root / RAW_DIR).glob("episode_*.mcap")):
        index = int(p.name.split("_")[1].split(".")[0])
        if index >= total or p.name.endswith(".partial.mcap"):
            interrupted.mkdir(parents=True, exist_ok=True)
            dest = interrupted / f"{p.stem}_{int(time.time())}.mcap"
            p.rename(dest)
            report.interrupted_mcaps.append(str(dest.relative_to(root)))
    kept = [records[i] for i in sorted(records) if i < total]
    if len(kept) != len(read_episode_records(root)) or report.recovered_mcaps:
        _fsync_write(root / EPISODES_JSONL, "".join(json.dumps(r) + "\n" for r in kept))
    return report


class EpisodeWriter:
    """Writes episodes (LeRobot frames + one MCAP per episode) with per-episode commits.

    Args:
        repo_id: dataset id (``user/name``).
        root: dataset folder; must not exist unless ``resume``.
        schema: feature schema (cameras and sizes).
        fps: frame rate [Hz].
        robot_type: stored in ``info.json``.
        resume: continue an existing dataset (repairs it first).
        vcodec: video codec (``h264`` is fast on CPU; LeRobot's default is ``libsvtav1``).
        preset: encoder speed preset (None: ``ultrafast`` for h264, LeRobot's default else).
        streaming_encoding: encode video while recording (no PNG round trip; near-instant
            save) instead of writing PNGs and encoding at save time.
        image_writer_threads: PNG writer threads when not streaming.
        encoder_threads: threads per video encoder (None: codec default).
        encoder_queue_maxsize: frames buffered per camera before the encoder drops frames.
        dataset_info: extra dataset-level fields for ``meta/dexteleop.json`` (force window...).
        durable: commit every saved episode on its own (above: a kill loses at most the
            episode in progress). ``False`` saves episodes as ``lerobot-record`` does, the
            files finalized once by :meth:`close` (about 2 s less per episode, a kill loses
            the session): for generated data that can be generated again
            (``dexteleop-collect``'s shards).
    """

    def __init__(
        self,
        repo_id: str,
        root: str | Path,
        schema: DatasetSchema,
        fps: int,
        robot_type: str | None = None,
        *,
        resume: bool = False,
        vcodec: str = "h264",
        preset: str | int | None = None,
        streaming_encoding: bool = True,
        image_writer_threads: int = 4,
        encoder_threads: int | None = None,
        encoder_queue_maxsize: int = 90,
        dataset_info: dict[str, Any] | None = None,
        durable: bool = True,
    ) -> None:
        self.repo_id = repo_id
        self.durable = durable
        self.root = Path(root)
        self.schema = schema
        self.fps = fps
        try:
            if preset is None and vcodec in ("h264", "libx264"):
                # x264's default "medium" preset cannot encode three 640x480 streams at 30 fps
                # on two cores; "ultrafast" does, at a larger file size.
                preset = "ultrafast"
            self._encoder = RGBEncoderConfig(vcodec=vcodec, preset=preset)
        except ValueError as e:
            raise RecordingError(f"video codec {vcodec!r} is not usable here: {e}") from None
        self._opts: dict[str, Any] = {
            # PyAV decodes here; probing torchcodec fails noisily where FFmpeg libs are absent.
            "video_backend": "pyav",
            "rgb_encoder": self._encoder,
            "streaming_encoding": streaming_encoding,
            "image_writer_threads": 0 if streaming_encoding else image_writer_threads,
            "encoder_threads": encoder_threads,
            "encoder_queue_maxsize": encoder_queue_maxsize,
        }
        self.repair_report: RepairReport | None = None
        if resume:
            if not (self.root / "meta/info.json").is_file():
                raise RecordingError(
                    f"cannot resume: {str(self.root)!r} holds no dataset (no meta/info.json); "
                    "drop --resume to create it"
                )
            self.repair_report = repair_dataset(self.root)
            if self.repair_report.changed:
                logger.warning("repaired %s: %s", self.root, self.repair_report)
            self.dataset = self._reopen()
            schema.check_features(self.dataset.meta.features)
            if self.dataset.meta.fps != fps:
                raise RecordingError(
                    f"dataset {str(self.root)!r} was recorded at {self.dataset.meta.fps} fps; "
                    f"got --dataset.fps={fps}"
                )
        else:
            if self.root.exists():
                raise RecordingError(
                    f"dataset folder {str(self.root)!r} already exists; pass --resume=true to "
                    "continue it or choose another --dataset.root"
                )
            self.dataset = RecordingDataset.create(
                repo_id,
                fps,
                schema.features,
                root=self.root,
                robot_type=robot_type,
                use_videos=True,
                **self._opts,
            )
            info = {"schema_version": SCHEMA_VERSION, "raw_dir": RAW_DIR, "mcap_per_episode": True}
            info.update(dataset_info or {})
            _fsync_write(self.root / DATASET_JSON, json.dumps(info, indent=2))
        (self.root / RAW_DIR).mkdir(exist_ok=True)
        self._raw: RawStreamLogger | None = None
        self._hardware_pending: list[dict[str, Any]] = []
        self._task: str | None = None
        self.closed = False

    # ------------------------------------------------------------------ state
    @property
    def num_episodes(self) -> int:
        """Committed episodes."""
        return self.dataset.meta.total_episodes

    @property
    def pending_frames(self) -> int:
        """Frames added to the episode in progress."""
        buf = self.dataset.writer.episode_buffer if self.dataset.writer else None
        # A buffer left half-built by a failed write (disk full) has no size yet.
        return int(buf.get("size", 0)) if buf else 0

    @property
    def video_dropped_frames(self) -> int:
        """Frames the streaming video encoder dropped in the episode in progress."""
        enc = getattr(self.dataset.writer, "_streaming_encoder", None)
        return int(sum(getattr(enc, "_dropped_frames", {}).values())) if enc else 0

    # --------------------------------------------------------------- episodes
    def add_frame(self, observation: dict[str, Any], step: TeleopStep, task: str) -> None:
        """Add one frame (and its raw streams) to the episode in progress."""
        self._require_open()
        if self._raw is None:
            self._raw = RawStreamLogger(self.root / mcap_relpath(self.num_episodes, partial=True))
            self._task = task
        self.dataset.add_frame(self.schema.build_frame(observation, step, task))
        try:
            self._raw.log_tick(observation, step)
        except OSError as e:
            # A write error (disk full) carries no file name: name the episode's MCAP.
            e.filename = e.filename or str(self._raw.path)
            raise
        if self._hardware_pending:
            self._raw.log_hardware(self._hardware_pending)
            self._hardware_pending = []

    def log_hardware(self, records: list[dict[str, Any]]) -> None:
        """Robot hardware records (safety events, faults, dry-run commands) for the episode
        MCAP; kept until the episode's first frame opens the file, so none is lost."""
        if not records:
            return
        if self._raw is None:
            self._hardware_pending.extend(records)
        else:
            self._raw.log_hardware(records)

    def log_event(self, kind: str, origin: str) -> None:
        """Record an episode control event in the episode's MCAP (if one is open)."""
        if self._raw is not None:
            self._raw.log_event(kind, origin)

    def save_episode(self, extra: dict[str, Any] | None = None) -> SavedEpisode:
        """Commit the episode in progress; afterwards it loads with stock LeRobot."""
        self._require_open()
        length = self.pending_frames
        if length == 0:
            raise RecordingError("save_episode: the episode in progress has no frames")
        t0 = time.perf_counter()
        index = self.num_episodes
        if self.durable:
            self._write_journal(index)
            self.dataset.save_episode()
            self.dataset.finalize()
            (self.root / JOURNAL).unlink()  # commit point
            shutil.rmtree(self.root / BACKUP_DIR, ignore_errors=True)
        else:
            self.dataset.save_episode()
        if self._raw is not None:
            quality = (extra or {}).get("tracking_quality")
            if isinstance(quality, dict):
                self._raw.log_quality(quality)
            self._raw.close()
            (self.root / mcap_relpath(index, partial=True)).rename(self.root / mcap_relpath(index))
            self._raw = None
        record = SavedEpisode(
            index, length, self._task or "", mcap_relpath(index), 0.0, dict(extra or {})
        )
        with open(self.root / EPISODES_JSONL, "a") as f:
            row = {k: v for k, v in asdict(record).items() if k != "save_time_s"}
            f.write(json.dumps(row) + "\n")
            f.flush()
            os.fsync(f.fileno())
        if self.durable:
            self.dataset = self._reopen()
        record.save_time_s = time.perf_counter() - t0
        return record

    def discard_episode(self) -> int:
        """Drop the episode in progress (frames, temporary video, MCAP); returns frames dropped."""
        self._require_open()
        n = self.pending_frames
        self.dataset.clear_episode_buffer()
        self._hardware_pending = []
        if self._raw is not None:
            self._raw.close()
            self._raw.path.unlink(missing_ok=True)
            self._raw = None
        return n

    def set_aside_episode(self, why: str) -> str | None:
        """Drop the episode in progress from the dataset but keep its MCAP in
        ``raw/interrupted/``; returns that path (relative to the root), or None."""
        self._require_open()
        n = self.pending_frames
        self.dataset.clear_episode_buffer()
        kept = None
        if self._raw is not None:
            raw, self._raw = self._raw, None
            try:
                raw.close()
            except Exception as e:  # a full disk: the chunks written so far stay readable
                logger.warning("closing %s failed (%s); its chunks stay readable", raw.path, e)
            if raw.path.is_file():
                name = f"{raw.path.stem}_{int(time.time())}.mcap"
                dest = self.root / RAW_DIR / "interrupted" / name
                dest.parent.mkdir(parents=True, exist_ok=True)
                raw.path.rename(dest)
                kept = str(dest.relative_to(self.root))
        logger.warning(
            "episode %d not saved (%s): %d frames discarded; raw streams kept in %s",
            self.num_episodes,
            why,
            n,
            kept,
        )
        return kept

    def close(self) -> None:
        """Set aside any unsaved episode (MCAP kept) and finalize the dataset (idempotent)."""
        if self.closed:
            return
        self.closed = True
        try:
            if self.pending_frames or self._raw is not None:
                self.closed = False
                self.set_aside_episode("the session ended before it was saved")
                self.closed = True
        finally:
            self.dataset.finalize()

    # ---------------------------------------------------------------- helpers
    def _reopen(self) -> LeRobotDataset:
        return RecordingDataset.resume(self.repo_id, root=self.root, **self._opts)

    def _write_journal(self, index: int) -> None:
        backup = self.root / BACKUP_DIR
        shutil.rmtree(backup, ignore_errors=True)
        backup.mkdir(parents=True)
        for rel in _BACKED_UP:
            if (self.root / rel).is_file():
                shutil.copy2(self.root / rel, backup / Path(rel).name)
        state = {"episode_index": index, "files": _list_files(self.root, _TRACKED_DIRS)}
        _fsync_write(self.root / JOURNAL, json.dumps(state))

    def _require_open(self) -> None:
        if self.closed:
            raise RecordingError(f"episode writer for {str(self.root)!r} is closed")

    def __enter__(self) -> EpisodeWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
