"""Record-loop benchmark: three 640x480 cameras at 30 fps, and the save time of the episode.

Runs one episode of ``--seconds`` (default 60) on the simulated robot with a playback
teleop (no tracking or residual cost: this measures the recorder, rendering and encoding),
streaming h264 encoding, and writes JSON to ``benchmarks/results/record.json``.

Usage: ``python benchmarks/bench_record.py [--seconds 60] [--width 640 --height 480]``
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("HF_HUB_OFFLINE", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests/collector/record"))

from playback_teleop import PlaybackTeleop, PlaybackTeleopConfig

from dexteleop.collector.record.record_loop import RecordLoop
from dexteleop.datasets.dataset_schema import DatasetSchema
from dexteleop.datasets.episode_writer import EpisodeWriter
from dexteleop.robots import (
    DexTeleopBimanual,
    DexTeleopBimanualConfig,
    SimCameraConfig,
)
from dexteleop.robots.models.bimanual_constants import CAMERA_NAMES


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--fps", type=int, default=30)
    ap.add_argument("--vcodec", default="h264")
    ap.add_argument("--encoder-threads", type=int, default=None)
    ap.add_argument("--output", type=Path, default=Path("benchmarks/results/record.json"))
    args = ap.parse_args()

    cams = {n: SimCameraConfig(args.width, args.height) for n in CAMERA_NAMES}
    rcfg = DexTeleopBimanualConfig(fps=args.fps, cameras=cams)
    root = Path(tempfile.mkdtemp()) / "bench_ds"
    robot = DexTeleopBimanual(rcfg)
    robot.connect()
    teleop = PlaybackTeleop(PlaybackTeleopConfig())
    teleop.connect()
    # Camera render cost alone, for the report.
    t = time.perf_counter()
    for _ in range(10):
        for n in cams:
            robot.sim.render(n)
    render_ms = (time.perf_counter() - t) / (10 * len(cams)) * 1e3

    writer = EpisodeWriter(
        "local/bench_record",
        root,
        DatasetSchema.from_robot_config(rcfg),
        args.fps,
        vcodec=args.vcodec,
        encoder_threads=args.encoder_threads,
    )
    loop = RecordLoop(
        robot,
        teleop,
        writer,
        fps=args.fps,
        num_episodes=1,
        episode_time_s=args.seconds,
        reset_time_s=0.0,
        task="benchmark",
    )
    res = loop.run_phase(record=True, duration_s=args.seconds, episode=0)
    frames = writer.pending_frames
    t = time.perf_counter()
    saved = writer.save_episode()
    save_s = time.perf_counter() - t
    writer.close()
    robot.disconnect()
    ticks = np.array(res.tick_times_s) * 1e3
    out = {
        "cameras": len(cams),
        "image_size": [args.width, args.height],
        "fps_target": args.fps,
        "vcodec": args.vcodec,
        "streaming_encoding": True,
        "encoder_threads": args.encoder_threads,
        "episode_s": args.seconds,
        "frames": frames,
        "loop_hz": round(res.loop_hz, 3),
        "dropped_frames": res.dropped,
        "tick_ms_p50": round(float(np.percentile(ticks, 50)), 3),
        "tick_ms_p99": round(float(np.percentile(ticks, 99)), 3),
        "tick_ms_max": round(float(ticks.max()), 3),
        "render_ms_per_image": round(render_ms, 3),
        "episode_save_s": round(save_s, 3),
        "saved_length": saved.length,
        "cpu_count": os.cpu_count(),
        "machine": platform.machine(),
        "python": platform.python_version(),
    }
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps(out, indent=2) + "\n")
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
