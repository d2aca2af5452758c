"""Test-wide settings: offline Hub, headless rendering, shared reference files, test order.

Helpers shared by tests live beside this file (``tests/`` is on the path): ``cli_process``
(the commands as child processes of a warm interpreter), ``playback_teleop`` (a
teleoperator double), ``small_dataset`` (a tiny dexteleop dataset written directly).
"""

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


@pytest.fixture
def run_lerobot_cli():
    """Run a stock LeRobot command-line tool offline, as a child of the warm interpreter
    (``cli_process``; the dexteleop plugins are found by the child itself); skips if the
    tool is not installed.

    Returns ``run(name, args, timeout=300) -> cli_process.CliResult``.
    """
    from cli_process import entry_point, run_cli

    def run(name: str, args: list[str], timeout: float = 300):
        try:
            target = entry_point(name)
        except LookupError:
            pytest.skip(f"{name} is not installed")
        return run_cli(target, args, timeout=timeout)

    return run


# Fixtures of these scopes are built once per pytest-xdist worker that runs a test needing
# them, so the tests sharing one are sent to the same worker (``--dist loadgroup``).
_SHARED_SCOPES = ("module", "package", "session")


def _shared_fixture_owners(item: pytest.Item) -> list[str]:
    """The test files and folders (``baseid``) whose module-or-wider fixtures ``item``
    uses. Fixtures of plugins and of this file are cheap and not counted."""
    info = getattr(item, "_fixtureinfo", None)
    if info is None:
        return []
    return [
        defs[-1].baseid
        for name in info.names_closure
        if (defs := info.name2fixturedefs.get(name))
        and defs[-1].scope in _SHARED_SCOPES
        and defs[-1].baseid not in ("", "tests")
    ]


def _fixture_groups(owners_per_item: list[list[str]]) -> dict[str, str]:
    """Owner -> group name: owners used together by any test are one group (union-find),
    named after its shortest owner."""
    parent: dict[str, str] = {}

    def root(x: str) -> str:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for owners in owners_per_item:
        for o in owners:
            parent.setdefault(o, o)
        for o in owners[1:]:
            a, b = sorted((root(owners[0]), root(o)), key=lambda v: (len(v), v))
            parent[b] = a
    return {o: root(o) for o in parent}


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Tests that share a module-or-wider fixture go to one pytest-xdist worker (an
    ``xdist_group`` named after the fixture's file or folder), so that the fixture is built
    once; files with slow tests come first, so the long ones do not leave one worker busy
    while the other idles at the end."""
    owners_per_item = [_shared_fixture_owners(item) for item in items]
    groups = _fixture_groups(owners_per_item)
    for item, owners in zip(items, owners_per_item, strict=True):
        if owners:
            item.add_marker(pytest.mark.xdist_group(groups[owners[0]]))
    slow_files = {item.path for item in items if item.get_closest_marker("slow") is not None}
    items.sort(key=lambda item: item.path not in slow_files)
