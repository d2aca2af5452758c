"""Stock LeRobot tools on a dexteleop dataset: lerobot-dataset-viz --save 1 (offline)."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest
from small_dataset import write_small_dataset


def test_lerobot_dataset_viz_saves_rrd(tmp_path):
    exe = (
        Path(os.environ.get("VIRTUAL_ENV", Path(__file__).parents[2] / ".venv"))
        / "bin/lerobot-dataset-viz"
    )
    exe = exe if exe.exists() else shutil.which("lerobot-dataset-viz")
    if exe is None:
        pytest.skip("lerobot-dataset-viz is not installed")
    root = write_small_dataset(tmp_path / "ds", "local/viz_stock")
    out = tmp_path / "out"
    env = dict(os.environ, HF_HUB_OFFLINE="1")
    done = subprocess.run(
        [
            str(exe),
            "--repo-id=local/viz_stock",
            f"--root={root}",
            "--episode-index=1",
            "--save=1",
            f"--output-dir={out}",
            "--num-workers=0",
            "--batch-size=4",
        ],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    rrds = list(out.glob("*.rrd"))
    assert len(rrds) == 1 and rrds[0].stat().st_size > 1000
