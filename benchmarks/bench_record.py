"""Record-pipeline benchmark: what ``dexteleop-record`` runs, end to end, on the simulator.

Scripted operator -> arm IK + hand retargeting -> ``dexteleop`` tactile residual ->
simulated robot with contacts -> three cameras (640x480 by default) -> h264 LeRobot dataset
+ MCAP, with the Rerun viewer off, writing an ``.rrd`` (``--rrd_path``) or serving a live
viewer (``--display_data``, gRPC). It calls the same ``record()`` as the CLI.

Reports per run: loop rate, dropped ticks (late ticks + encoder drops), tick p50/p99, the
control thread's stages (observe, teleop, act, hand-off) and the frame sink's (image wait,
dataset/MCAP write, viewer log, worker render time), ``.rrd`` size, and the machine's
load average before and after (the machine may be shared: read the figures with it).
Each drop is listed (tick, time into the episode, how late, the tick's stages and its
control-thread CPU time), with every garbage collection over 5 ms (time into the episode),
to show where drops come from.

Usage::

    python benchmarks/bench_record.py [--seconds 60] [--episodes 1] [--viewer none rrd display]
        [--sync] [--no_realtime] [--helper_nice 5] [--realtime_priority 10]
        [--tactile_images]

``--episodes N`` records N consecutive episodes in one session (what a user's session
does: encoder and viewer start-up fall in the first) and reports each one's dropped
ticks and drop events (``episodes``); the other per-run figures are the first episode's.

JSON goes to ``benchmarks/results/record.json`` (``--output``).
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import platform
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("HF_HUB_OFFLINE", "1")

from dexteleop.collector.config_dexteleop_quest import DexTeleopQuestConfig
from dexteleop.collector.record.record_config import (
    DexTeleopRecordConfig,
    RecordDatasetConfig,
)
from dexteleop.collector.record.record_session import record
from dexteleop.configs.residual import ResidualConfig
from dexteleop.models.bimanual_constants import CAMERA_NAMES
from dexteleop.realtime_priority import CONTROL_RT_PRIORITY
from dexteleop.robots.config_dexteleop_bimanual import (
    DexTeleopBimanualConfig,
    SimCameraConfig,
    TactileSensorConfig,
)


def _ms(values: list[float]) -> dict[str, float]:
    if not values:
        return {}
    a = np.asarray(values) * 1e3
    return {
        "p50": round(float(np.percentile(a, 50)), 3),
        "p99": round(float(np.percentile(a, 99)), 3),
        "mean": round(float(a.mean()), 3),
    }


def run_once(args: argparse.Namespace, viewer: str, work: Path) -> dict[str, Any]:
    """``args.episodes`` episodes of ``args.seconds`` with the given viewer; returns their
    figures."""
    root = work / f"ds_{viewer}"
    rrd = work / f"{viewer}.rrd" if viewer == "rrd" else None
    cams = {n: SimCameraConfig(args.width, args.height) for n in CAMERA_NAMES[: args.cameras]}
    cfg = DexTeleopRecordConfig(
        robot=DexTeleopBimanualConfig(
            fps=args.fps,
            cameras=cams,
            task=args.task,
            tactile=TactileSensorConfig(images=args.tactile_images),
        ),
        teleop=DexTeleopQuestConfig(
            source="scripted", fps=args.fps, residual=ResidualConfig(method="dexteleop")
        ),
        dataset=RecordDatasetConfig(
            repo_id="local/bench_record",
            root=root,
            fps=args.fps,
            num_episodes=args.episodes,
            episode_time_s=args.seconds,
            reset_time_s=0.0,
        ),
        display_data=viewer == "display",
        display_mode="serve",
        rrd_path=rrd,
        keyboard=False,
        status_line=False,
        async_cameras=not args.sync,
        realtime=not args.no_realtime,
        helper_nice=args.helper_nice,
        realtime_priority=args.realtime_priority,
    )
    gc_events: list[dict[str, float]] = []
    gc_t0: dict[str, float] = {}

    def gc_probe(phase: str, info: dict[str, int]) -> None:
        # Every collection with its generation and duration, to match against the drops.
        now = time.perf_counter()
        if phase == "start":
            gc_t0["t"] = now
        elif "t" in gc_t0:
            gc_events.append(
                {"gen": info["generation"], "t_s": now, "ms": 1e3 * (now - gc_t0["t"])}
            )

    gc.callbacks.append(gc_probe)
    load0 = os.getloadavg()
    ru0 = resource.getrusage(resource.RUSAGE_SELF)
    ch0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    summary = record(cfg)
    wall = time.perf_counter() - t0
    gc.callbacks.remove(gc_probe)
    load1 = os.getloadavg()
    ru1 = resource.getrusage(resource.RUSAGE_SELF)
    ch1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    ep = summary.episodes[0]
    out: dict[str, Any] = {
        "viewer": viewer,
        "loop_hz": round(ep.loop_hz, 3),
        "ticks": ep.ticks,
        "dropped_ticks": ep.dropped,
        "episode_wall_s": round(ep.duration_s, 3),
        "control_scheduling": ep.scheduling,
        "dropped_ticks_per_episode": [e.dropped for e in summary.episodes],
        "tick_ms_all_episodes": _ms([t for e in summary.episodes for t in e.tick_times_s]),
        "tick_ms": _ms(ep.tick_times_s),
        # The control thread's own CPU time per tick (tick_ms minus this: waiting).
        "tick_cpu_ms": _ms(ep.tick_cpu_s),
        "control_stage_ms": {k: _ms(v) for k, v in ep.stage_s.items()},
        "sink_stage_ms": {k: _ms(v) for k, v in summary.sink_stage_s.items()},
        "saved_frames": summary.saved[0].length if summary.saved else 0,
        "episode_save_s": round(summary.saved[0].save_time_s, 3) if summary.saved else None,
        "session_wall_s": round(wall, 3),
        # CPU demand, independent of how busy the machine is: recorder process (control,
        # sink, encoder and Rerun threads) and the render worker (a child process).
        "cpu_s": {
            "recorder": round(ru1.ru_utime + ru1.ru_stime - ru0.ru_utime - ru0.ru_stime, 2),
            "render_worker": round(ch1.ru_utime + ch1.ru_stime - ch0.ru_utime - ch0.ru_stime, 2),
        },
        "cpu_cores_used": round(
            (
                ru1.ru_utime
                + ru1.ru_stime
                - ru0.ru_utime
                - ru0.ru_stime
                + ch1.ru_utime
                + ch1.ru_stime
                - ch0.ru_utime
                - ch0.ru_stime
            )
            / wall,
            2,
        ),
        "rate_warnings": summary.rate_warnings,
        "drop_events": ep.drop_events,
        "gc": {
            f"gen{g}": {
                "count": len(ms := [e["ms"] for e in gc_events if e["gen"] == g]),
                "max_ms": round(max(ms), 2) if ms else 0.0,
                "total_ms": round(sum(ms), 1),
            }
            for g in (0, 1, 2)
        },
        # Time into the episode (as the drop events' t_s); outside [0, episode_wall_s]: the
        # loop's own collections before and after the episode.
        "gc_over_5ms": [
            {
                "gen": e["gen"],
                "t_s": round(e["t_s"] - ep.started_at_s, 3),
                "ms": round(e["ms"], 1),
                "in_episode": 0.0 <= e["t_s"] - ep.started_at_s <= ep.duration_s,
            }
            for e in gc_events
            if e["ms"] > 5.0
        ],
        "load_average_1min_before_after": [round(load0[0], 2), round(load1[0], 2)],
        # Per episode of the session: where its ticks were dropped (s into the episode).
        "episodes": [
            {
                "ticks": e.ticks,
                "dropped_ticks": e.dropped,
                "loop_hz": round(e.loop_hz, 3),
                "control_scheduling": e.scheduling,
                "tick_ms": _ms(e.tick_times_s),
                "drop_events": e.drop_events,
            }
            for e in summary.episodes
        ],
    }
    if rrd is not None:
        out["rrd_bytes"] = rrd.stat().st_size
        out["rrd_mb_per_min"] = round(rrd.stat().st_size / 1e6 * 60.0 / args.seconds, 2)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--episodes", type=int, default=1, help="consecutive episodes per session")
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--cameras", type=int, default=3, choices=[0, 1, 2, 3])
    ap.add_argument("--fps", type=int, default=30)
    ap.add_argument("--task", default="ball_assembly")
    ap.add_argument(
        "--tactile_images",
        action="store_true",
        help="also record the ten 240x240 fingertip deformation maps (robot.tactile.images)",
    )
    ap.add_argument(
        "--viewer", nargs="+", default=["none", "rrd"], choices=["none", "rrd", "display"]
    )
    ap.add_argument("--sync", action="store_true", help="render inside the tick (old design)")
    ap.add_argument(
        "--helper_nice",
        type=int,
        default=5,
        help="nice increment of the render worker, frame sink and encoders (0: none)",
    )
    ap.add_argument(
        "--realtime_priority",
        type=int,
        default=CONTROL_RT_PRIORITY,
        help="the control thread's SCHED_FIFO priority where permitted (0: normal scheduling)",
    )
    ap.add_argument(
        "--no_realtime",
        action="store_true",
        help="helpers at the control thread's priority, full GC collections mid-episode "
        "(the previous behaviour, for comparison)",
    )
    ap.add_argument("--output", type=Path, default=Path("benchmarks/results/record.json"))
    ap.add_argument("--one", default=None, help=argparse.SUPPRESS)  # child: one viewer run
    args = ap.parse_args()

    if args.one is not None:
        # One recording session per process, as a user runs it (and Rerun's gRPC server
        # is never started in a process that already closed another recording).
        work = Path(tempfile.mkdtemp(prefix="bench_record_"))
        try:
            result = run_once(args, args.one, work)
        finally:
            shutil.rmtree(work, ignore_errors=True)
        args.output.write_text(json.dumps(result))
        return
    runs = []
    for viewer in args.viewer:
        with tempfile.NamedTemporaryFile(suffix=".json") as tmp:
            child = [sys.executable, __file__, "--one", viewer, "--output", tmp.name]
            child += ["--seconds", str(args.seconds), "--episodes", str(args.episodes)]
            child += ["--width", str(args.width)]
            child += ["--height", str(args.height), "--cameras", str(args.cameras)]
            child += ["--fps", str(args.fps), "--task", args.task] + (["--sync"] * args.sync)
            child += ["--no_realtime"] * args.no_realtime + ["--helper_nice", str(args.helper_nice)]
            child += ["--realtime_priority", str(args.realtime_priority)]
            child += ["--tactile_images"] * args.tactile_images
            subprocess.run(child, check=True)
            runs.append(json.loads(Path(tmp.name).read_text()))
    out = {
        "pipeline": "scripted operator -> arm IK + retargeting -> dexteleop residual -> "
        "MuJoCo sim with contacts -> cameras -> h264 dataset + MCAP (+ Rerun)",
        "cameras": args.cameras,
        "image_size": [args.width, args.height],
        "fps_target": args.fps,
        "episode_s": args.seconds,
        "episodes_per_session": args.episodes,
        "task": args.task,
        "tactile_images": "10 x 240x240 synthetic deformation maps"
        if args.tactile_images
        else None,
        "cameras_rendered": "inside the tick" if args.sync else "render worker process",
        "realtime": not args.no_realtime,
        "helper_nice": 0 if args.no_realtime else args.helper_nice,
        "realtime_priority": 0 if args.no_realtime else args.realtime_priority,
        "runs": runs,
        "machine": {
            "cpu_count": os.cpu_count(),
            "machine": platform.machine(),
            "python": platform.python_version(),
        },
    }
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps(out, indent=2) + "\n")
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
