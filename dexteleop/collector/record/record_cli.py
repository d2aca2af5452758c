"""``dexteleop-record``: teleoperate the robot and record LeRobot v3 episodes.

Writes the dataset at ``--dataset.root``, one MCAP per episode under ``<root>/raw/`` and,
with ``--rrd_path``, a Rerun recording; prints where everything went. See
:mod:`dexteleop.collector.record.record_config` for the flags and ``docs/dataset.md`` for
the dataset schema.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import sys
from pathlib import Path
from typing import Any

from lerobot.configs import parser

from dexteleop.collector.record.episode_control import EpisodeControl, start_keyboard
from dexteleop.collector.record.record_config import DexTeleopRecordConfig
from dexteleop.collector.record.record_loop import RecordLoop, RecordSummary
from dexteleop.collector.record.status_line import StatusLine
from dexteleop.datasets.dataset_schema import DatasetSchema
from dexteleop.datasets.episode_writer import EpisodeWriter, SavedEpisode
from dexteleop.errors import ConfigError, DexTeleopError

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
    from dexteleop.configs.residual import ResidualConfig

    r = ResidualConfig()
    return r.f_min, r.f_max


def record(
    cfg: DexTeleopRecordConfig, robot: Any | None = None, teleop: Any | None = None
) -> RecordSummary:
    """Run a recording session; ``robot``/``teleop`` override the configs (tests, scripts)."""
    from lerobot.robots import make_robot_from_config
    from lerobot.teleoperators import make_teleoperator_from_config

    if teleop is None and cfg.teleop is None:
        raise ConfigError("a teleoperator is required: pass --teleop.type=dexteleop_quest")
    robot = robot if robot is not None else make_robot_from_config(cfg.robot)
    teleop = teleop if teleop is not None else make_teleoperator_from_config(cfg.teleop)
    root = cfg.dataset.resolved_root()
    listener = None
    writer = None
    rec = None
    try:
        if not robot.is_connected:
            robot.connect()
        if not teleop.is_connected:
            teleop.connect()
        task = _task_text(cfg, robot)
        window = _force_window(teleop)
        schema = DatasetSchema.from_robot_config(cfg.robot)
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
        viewer = None
        if cfg.display_data or cfg.rrd_path is not None:
            from dexteleop.datasets.rerun_view import RerunView, make_blueprint, open_recording

            cams = list(schema.cameras)
            mode = cfg.display_mode if cfg.display_data else "none"
            rec, url = open_recording(
                "dexteleop_record",
                rrd_path=cfg.rrd_path,
                mode=mode,
                url=cfg.display_url,
                blueprint=make_blueprint(cams),
            )
            if url:
                print(f"Rerun: connect a viewer with `rerun --connect {url}`", flush=True)
            viewer = RerunView(
                rec, cams, window, image_every=cfg.display_image_every, fps=cfg.dataset.fps
            )
        control = EpisodeControl()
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
        )

        def announce(saved: SavedEpisode) -> None:
            loop.status_line.end_line()
            stages = saved.extra.get("stages", {}).get("stages", {})
            reached = (
                " ; stages "
                + ", ".join(f"{k} {'ok' if v['passed'] else 'no'}" for k, v in stages.items())
                if stages
                else ""
            )
            print(
                f"saved episode {saved.episode_index} ({saved.length} frames, "
                f"{saved.save_time_s:.2f} s) -> {root} ; MCAP {root / saved.mcap}{reached}",
                flush=True,
            )

        loop.on_saved = announce
        summary = loop.run()
    finally:
        if listener is not None:
            listener.stop()
        if writer is not None:
            writer.close()
        if rec is not None:
            rec.flush()
            rec.disconnect()  # closes the file sink, writing the .rrd footer
        if teleop.is_connected:
            teleop.disconnect()
        if robot.is_connected:
            robot.disconnect()
    print(
        f"dataset: {root.resolve()} ({writer.num_episodes} episodes; "
        f"load with LeRobotDataset({cfg.dataset.repo_id!r}, root={str(root)!r}))"
    )
    print(f"MCAP raw streams: {(root / 'raw').resolve()}")
    if cfg.rrd_path is not None:
        print(f"Rerun recording: {Path(cfg.rrd_path).resolve()} (open with: rerun {cfg.rrd_path})")
    if cfg.dataset.push_to_hub:
        from dexteleop.datasets.hub_push import HubPushError, push_dataset

        try:
            url = push_dataset(
                cfg.dataset.repo_id, root, private=cfg.dataset.private, tags=cfg.dataset.tags
            )
            print(f"pushed to {url}")
        except HubPushError as e:
            print(f"push failed: {e}", file=sys.stderr)
    return summary


def _record_cli(cfg: DexTeleopRecordConfig) -> RecordSummary:
    return record(cfg)


# LeRobot's parser.wrap reads the config class from the annotation object; this module's
# annotations are postponed strings, so give it the class itself.
_record_cli.__annotations__["cfg"] = DexTeleopRecordConfig
_record_cli = parser.wrap()(_record_cli)


def main() -> None:
    """Entry point of ``dexteleop-record``."""
    from lerobot.utils.import_utils import register_third_party_plugins

    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    register_third_party_plugins()
    try:
        summary = _record_cli()
    except DexTeleopError as e:
        print(f"dexteleop-record: {e}", file=sys.stderr)
        raise SystemExit(2) from None
    saved = [dataclasses.asdict(s) for s in summary.saved]
    logger.info("session: %s", json.dumps({"saved": saved, "rerecorded": summary.rerecorded}))


if __name__ == "__main__":
    main()
