"""A recording session: connect, open the dataset and viewer, run the loop, clean up, report.

:func:`record` is what ``dexteleop-record`` runs (and what tests and scripts call with
their own robot or teleoperator). It writes the dataset at ``--dataset.root``, one MCAP
per episode under ``<root>/raw/`` and, with ``--rrd_path``, a Rerun recording, and prints
where everything went. The flags are :class:`DexTeleopRecordConfig`; the dataset schema
is in ``docs/dataset.md``.
"""

from __future__ import annotations

import contextlib
import errno
import logging
import shutil
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from dexteleop.collector.record.episode_control import EpisodeControl, start_keyboard
from dexteleop.collector.record.record_config import DexTeleopRecordConfig
from dexteleop.collector.record.record_loop import RecordLoop, RecordSummary
from dexteleop.collector.record.status_line import StatusLine
from dexteleop.configs.residual import ResidualConfig
from dexteleop.datasets.dataset_schema import DatasetSchema
from dexteleop.datasets.episode_writer import EpisodeWriter, SavedEpisode
from dexteleop.datasets.ffmpeg_log import quiet_libraries
from dexteleop.datasets.hub_push import HubPushError, push_dataset
from dexteleop.errors import ConfigError, RecordingError

logger = logging.getLogger(__name__)


def _task_text(cfg: DexTeleopRecordConfig, robot: Any) -> str:
    if cfg.dataset.single_task:
        return cfg.dataset.single_task
    task = getattr(getattr(robot, "sim", None), "task", None)
    if task is not None and getattr(task, "instruction", ""):
        return str(task.instruction)
    raise ConfigError("no task text: pass --dataset.single_task='...'")


def _force_window(teleop: Any) -> tuple[float, float]:
    window = getattr(teleop, "force_window", None)
    if window is not None:
        return float(window[0]), float(window[1])

    r = ResidualConfig()
    return r.f_min, r.f_max


def _disk_error(e: OSError, root: Path) -> RecordingError:
    """A disk error that names the cause (``ENOSPC``...) and the file."""
    name = errno.errorcode.get(e.errno or 0, "E?")
    where = e.filename or root
    return RecordingError(
        f"disk error {name} ({e.strerror or e}) writing {str(where)!r}; committed episodes "
        f"in {str(root)!r} are kept (continue with --resume=true once there is room)"
    )


def _episode_bytes(cfg: DexTeleopRecordConfig) -> float:
    """Rough size of one episode on disk [B]: video, parquet and MCAP per frame."""
    frames = cfg.dataset.episode_time_s * cfg.dataset.fps
    cams = getattr(cfg.robot, "cameras", {}) or {}
    # h264 at the recorder's preset: about a tenth of a byte per pixel; MCAP ~16 kB/tick.
    video = sum(0.1 * getattr(c, "width", 640) * getattr(c, "height", 480) for c in cams.values())
    return frames * (video + 16e3 + 2e3)


def _check_free_space(cfg: DexTeleopRecordConfig, root: Path) -> None:
    need = _episode_bytes(cfg) * cfg.dataset.num_episodes
    probe = root
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    free = shutil.disk_usage(probe).free
    if free < need:
        print(
            f"WARNING disk: {free / 1e6:.0f} MB free at {str(probe)!r} but "
            f"{cfg.dataset.num_episodes} episodes of {cfg.dataset.episode_time_s:g} s need about "
            f"{need / 1e6:.0f} MB; recording stops with a disk error when it runs out",
            file=sys.stderr,
            flush=True,
        )


@contextlib.contextmanager
def _ctrl_c_ends_session(control: EpisodeControl) -> Iterator[None]:
    """First Ctrl-C (SIGINT) or SIGTERM: end the session like Esc; a second one aborts."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    hits = [0]

    def handler(signum: int, frame: Any) -> None:
        hits[0] += 1
        if hits[0] > 1:
            raise KeyboardInterrupt
        print(
            f"\n{signal.Signals(signum).name}: ending the session (the running episode is "
            "saved if it has frames; press Ctrl-C again to abort)",
            file=sys.stderr,
            flush=True,
        )
        control.request("quit", "signal")

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def record(
    cfg: DexTeleopRecordConfig, robot: Any | None = None, teleop: Any | None = None
) -> RecordSummary:
    """Run a recording session; ``robot``/``teleop`` override the configs (tests, scripts)."""
    control = EpisodeControl()
    with _ctrl_c_ends_session(control):
        try:
            return _record(cfg, robot, teleop, control)
        except OSError as e:
            raise _disk_error(e, cfg.dataset.resolved_root()) from e


def _record(
    cfg: DexTeleopRecordConfig, robot: Any | None, teleop: Any | None, control: EpisodeControl
) -> RecordSummary:
    from lerobot.robots import make_robot_from_config
    from lerobot.teleoperators import make_teleoperator_from_config

    if teleop is None and cfg.teleop is None:
        raise ConfigError("a teleoperator is required: pass --teleop.type=dexteleop_quest")
    robot = robot if robot is not None else make_robot_from_config(cfg.robot)
    teleop = teleop if teleop is not None else make_teleoperator_from_config(cfg.teleop)
    root = cfg.dataset.resolved_root()
    listener = writer = rec = viewer = None
    if not cfg.verbose:
        quiet_libraries()
    try:
        if not robot.is_connected:
            robot.connect()
        if not teleop.is_connected:
            teleop.connect()
        task = _task_text(cfg, robot)
        window = _force_window(teleop)
        schema = DatasetSchema.from_robot_config(cfg.robot)
        _check_free_space(cfg, root)
        writer = EpisodeWriter(
            cfg.dataset.repo_id,
            root,
            schema,
            cfg.dataset.fps,
            robot_type=getattr(robot, "name", None),
            resume=cfg.resume,
            vcodec=cfg.dataset.vcodec,
            streaming_encoding=cfg.dataset.streaming_encoding,
            encoder_threads=cfg.dataset.encoder_threads,
            dataset_info={"force_window": list(window), "task": task},
        )
        if cfg.display_data or cfg.rrd_path is not None:
            rec, viewer = _open_viewer(cfg, list(schema.cameras), window, schema.tactile_images)
        if cfg.keyboard:
            listener = start_keyboard(control)
        loop = RecordLoop(
            robot,
            teleop,
            writer,
            fps=cfg.dataset.fps,
            num_episodes=cfg.dataset.num_episodes,
            episode_time_s=cfg.dataset.episode_time_s,
            reset_time_s=cfg.dataset.reset_time_s,
            task=task,
            viewer=viewer,
            control=control,
            status=StatusLine(enabled=cfg.status_line),
            save_untracked=cfg.save_untracked_episodes,
            async_images=cfg.async_cameras,
            realtime=cfg.realtime,
            helper_nice=cfg.helper_nice,
            rt_priority=cfg.realtime_priority,
        )
        loop.on_saved = lambda saved: _announce(loop, saved, root)
        summary = loop.run()
    finally:
        _clean_up(_clean_up_steps(listener, writer, rec, viewer, teleop, robot))
    _report(cfg, summary, root, writer.num_episodes)
    if cfg.dataset.push_to_hub:
        _push(cfg, root)
    return summary


def _open_viewer(
    cfg: DexTeleopRecordConfig,
    cams: list[str],
    window: tuple[float, float],
    tactile_images: bool = False,
) -> tuple[Any, Any]:
    """The Rerun recording (file and/or live viewer) and the view that logs every tick."""
    # Rerun is imported only by a session that views or writes an .rrd.
    from dexteleop.datasets.rerun_view import RerunView, make_blueprint, open_recording

    mode = cfg.display_mode if cfg.display_data else "none"
    rec, url = open_recording(
        "dexteleop_record",
        rrd_path=cfg.rrd_path,
        mode=mode,
        url=cfg.display_url,
        blueprint=make_blueprint(cams, tactile_images),
    )
    if url:
        print(f"Rerun: connect a viewer with `rerun --connect {url}`", flush=True)
    viewer = RerunView(
        rec,
        cams,
        window,
        image_every=cfg.display_image_every,
        fps=cfg.dataset.fps,
        jpeg_quality=cfg.display_jpeg_quality or None,
    )
    return rec, viewer


def _announce(loop: RecordLoop, saved: SavedEpisode, root: Path) -> None:
    """One line per saved episode: frames, save time, where, stages, tracking quality."""
    loop.status_line.end_line()
    stages = saved.extra.get("stages", {}).get("stages", {})
    reached = (
        " ; stages " + ", ".join(f"{k} {'ok' if v['passed'] else 'no'}" for k, v in stages.items())
        if stages
        else ""
    )
    q = saved.extra.get("tracking_quality") or {}
    tracked = (
        f" ; tracked {100 * q['tracked_fraction']:.0f}%"
        + (f" WARNING {', '.join(q['warnings'])}" if q.get("warnings") else "")
        if q
        else ""
    )
    print(
        f"saved episode {saved.episode_index} ({saved.length} frames, "
        f"{saved.save_time_s:.2f} s) -> {root} ; MCAP {root / saved.mcap}{reached}"
        f"{tracked}",
        flush=True,
    )


def _clean_up_steps(
    listener: Any, writer: Any, rec: Any, viewer: Any, teleop: Any, robot: Any
) -> list[Callable[[], Any]]:
    """What to close, in order: keyboard, dataset, Rerun (last plot rows, then the file's
    footer), teleoperator, robot."""
    steps: list[Callable[[], Any]] = []
    if listener is not None:
        steps.append(listener.stop)
    if writer is not None:
        steps.append(writer.close)
    if rec is not None:
        if viewer is not None:
            steps.append(viewer.flush_series)  # the last buffered plot rows
        steps += [rec.flush, rec.disconnect]  # closes the file sink (.rrd footer)
    if teleop.is_connected:
        steps.append(teleop.disconnect)
    if robot.is_connected:
        steps.append(robot.disconnect)
    return steps


def _clean_up(steps: list[Callable[[], Any]]) -> None:
    # Each clean-up step runs even when another fails, and none hides the error that ended
    # the session (a full disk must not surface as a clean-up KeyError).
    for step in steps:
        try:
            step()
        except Exception as e:
            logger.warning("clean-up %s failed: %s: %s", step.__qualname__, type(e).__name__, e)


def _report(cfg: DexTeleopRecordConfig, summary: RecordSummary, root: Path, episodes: int) -> None:
    """Where everything went: episodes saved and set aside, dataset, MCAP, Rerun."""
    stopped = " (stopped early)" if summary.stopped_early else ""
    print(
        f"session{stopped}: {len(summary.saved)} episodes saved, {summary.rerecorded} "
        f"re-recorded, {len(summary.set_aside)} set aside (raw streams kept: "
        f"{', '.join(summary.set_aside) or 'none'})"
    )
    print(
        f"dataset: {root.resolve()} ({episodes} episodes; "
        f"load with LeRobotDataset({cfg.dataset.repo_id!r}, root={str(root)!r}))"
    )
    print(f"MCAP raw streams: {(root / 'raw').resolve()}")
    if cfg.rrd_path is not None:
        print(f"Rerun recording: {Path(cfg.rrd_path).resolve()} (open with: rerun {cfg.rrd_path})")


def _push(cfg: DexTeleopRecordConfig, root: Path) -> None:
    """Upload with LeRobot's own ``push_to_hub``; a failure is reported, the dataset kept."""
    try:
        url = push_dataset(
            cfg.dataset.repo_id, root, private=cfg.dataset.private, tags=cfg.dataset.tags
        )
        print(f"pushed to {url}")
    except HubPushError as e:
        print(f"push failed: {e}", file=sys.stderr)
