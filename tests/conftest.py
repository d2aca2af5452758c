"""Test-wide settings: offline Hub, headless rendering, locations of the shared reference files."""

from __future__ import annotations

import os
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
