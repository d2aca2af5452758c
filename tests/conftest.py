"""Test-wide settings: offline Hub, headless rendering, locations of the shared reference files."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("MUJOCO_GL", "egl")

REPO_ROOT = Path(__file__).resolve().parents[1]


def _shared_dir(env: str, sub: str) -> Path:
    return Path(os.environ[env]) if env in os.environ else REPO_ROOT.parent / "shared" / sub


ASSETS_DIR = _shared_dir("DEXTELEOP_ASSETS_DIR", "assets")
DATA_DIR = _shared_dir("DEXTELEOP_DATA_DIR", "data")


@pytest.fixture
def assets_dir() -> Path:
    """Vendor reference models; skips the test where they are absent."""
    if not (ASSETS_DIR / "sharpa_wave").is_dir():
        pytest.skip(f"vendor assets not found at {ASSETS_DIR} (set DEXTELEOP_ASSETS_DIR)")
    return ASSETS_DIR


@pytest.fixture
def run_lerobot_cli():
    """Run a stock LeRobot command-line tool offline (no stdin); skips if it is not installed.

    Returns ``run(name, args, timeout=300) -> subprocess.CompletedProcess`` (text output).
    """

    def run(name: str, args: list[str], timeout: float = 300) -> subprocess.CompletedProcess:
        exe = Path(sys.executable).with_name(name)
        if not exe.exists():
            found = shutil.which(name)
            if found is None:
                pytest.skip(f"{name} is not installed")
            exe = Path(found)
        env = {**os.environ, "HF_HUB_OFFLINE": "1", "MUJOCO_GL": "egl"}
        return subprocess.run(
            [str(exe), *args],
            env=env,
            capture_output=True,
            text=True,
            timeout=timeout,
            stdin=subprocess.DEVNULL,
        )

    return run
