"""kill -9 mid-episode 2: episode 1 still loads with stock LeRobot; --resume continues."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from lerobot.datasets.lerobot_dataset import LeRobotDataset

CHILD = Path(__file__).with_name("record_child.py")
REPO = "local/kill_test"


def _args(root: Path, resume: bool) -> list[str]:
    return [
        sys.executable,
        str(CHILD),
        "--robot.type=dexteleop_bimanual",
        '--robot.cameras={"head": {"width": 64, "height": 48}}',
        "--teleop.type=playback_double",
        f"--dataset.root={root}",
        f"--dataset.repo_id={REPO}",
        "--dataset.num_episodes=2",
        "--dataset.episode_time_s=1",
        "--dataset.reset_time_s=0",
        "--dataset.single_task=sway",
        "--keyboard=false",
        f"--resume={str(resume).lower()}",
    ]


def test_kill_9_mid_episode_keeps_saved_episodes(tmp_path):
    root = tmp_path / "ds"
    env = dict(os.environ, HF_HUB_OFFLINE="1", MUJOCO_GL="egl", PYTHONUNBUFFERED="1")
    log = open(tmp_path / "child.log", "w")  # noqa: SIM115
    # Slow teleop: episode 2 lasts a few seconds, so the kill lands inside it.
    proc = subprocess.Popen(
        [*_args(root, False), "--teleop.tick_sleep_s=0.1"],
        stdout=log,
        stderr=subprocess.STDOUT,
        env=env,
    )
    try:
        deadline = time.monotonic() + 240
        partial = root / "raw/episode_000001.partial.mcap"
        while not partial.exists():
            assert proc.poll() is None, (tmp_path / "child.log").read_text()[-3000:]
            assert time.monotonic() < deadline, "episode 2 never started"
            time.sleep(0.1)
        time.sleep(0.5)  # some frames into episode 2
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
        log.close()
    ds = LeRobotDataset(REPO, root=root)
    assert ds.num_episodes == 1 and len(ds) == 30
    _ = ds[29]["observation.images.head"]  # the video decodes

    done = subprocess.run(_args(root, True), env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    ds = LeRobotDataset(REPO, root=root)
    assert ds.num_episodes == 3 and len(ds) == 90
    assert (root / "raw/interrupted").is_dir()  # the killed episode's raw streams kept aside
