"""Crash repair on hand-built dataset folders: what a kill at each point leaves, and what
:func:`repair_dataset` must make of it (files named in the module's commit protocol).

No LeRobot dataset is built: the repair only reads ``meta/info.json``'s episode count, the
journal and the file tree, so the folders are written out here file by file."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from dexteleop.datasets.episode_writer import (
    RepairReport,
    mcap_relpath,
    read_episode_records,
    repair_dataset,
)
from dexteleop.errors import RecordingError


def _write(root: Path, rel: str, text: str = "x") -> None:
    (root / rel).parent.mkdir(parents=True, exist_ok=True)
    (root / rel).write_text(text)


def _dataset(root: Path, total: int, records: list[int]) -> None:
    _write(root, "meta/info.json", json.dumps({"total_episodes": total}))
    rows = "".join(
        json.dumps({"episode_index": i, "mcap": mcap_relpath(i)}) + "\n" for i in records
    )
    _write(root, "meta/dexteleop_episodes.jsonl", rows)
    for i in records:
        _write(root, mcap_relpath(i))


def test_paths_records_and_report() -> None:
    assert mcap_relpath(3) == "raw/episode_000003.mcap"
    assert mcap_relpath(12, partial=True) == "raw/episode_000012.partial.mcap"
    assert not RepairReport().changed
    assert RepairReport(rolled_back_save=True).changed
    assert RepairReport(removed=["a"]).changed
    assert RepairReport(interrupted_mcaps=["a"]).changed
    assert RepairReport(recovered_mcaps=["a"]).changed


def test_records_skip_a_torn_last_line(tmp_path) -> None:
    assert read_episode_records(tmp_path) == []
    _write(tmp_path, "meta/dexteleop_episodes.jsonl", '{"episode_index": 0}\n{"episode_ind')
    assert read_episode_records(tmp_path) == [{"episode_index": 0}]


def test_not_a_dataset_is_an_error(tmp_path) -> None:
    with pytest.raises(RecordingError, match=r"no meta/info\.json"):
        repair_dataset(tmp_path)


def test_a_kill_during_a_save_is_rolled_back(tmp_path) -> None:
    root = tmp_path
    _dataset(root, 1, [0])
    kept = ["data/chunk-000/file-000.parquet", "meta/episodes/chunk-000/file-000.parquet"]
    for rel in kept:
        _write(root, rel, "committed")
    # The save of episode 1 had backed up info.json and stats.json (tasks.parquet did not
    # exist yet), then written new files and rewritten all three in place.
    _write(root, "meta/.dexteleop_backup/info.json", json.dumps({"total_episodes": 1}))
    _write(root, "meta/.dexteleop_backup/stats.json", "old stats")
    state = {"episode_index": 1, "files": sorted(kept)}
    _write(root, "meta/dexteleop_journal.json", json.dumps(state))
    new = ["data/chunk-000/file-001.parquet", "videos/cam/chunk-000/file-001.mp4"]
    for rel in new:
        _write(root, rel, "half written")
    _write(root, "meta/info.json", json.dumps({"total_episodes": 2}))
    _write(root, "meta/stats.json", "new stats")
    _write(root, "meta/tasks.parquet", "new tasks")
    _write(root, "other/notes.txt", "not tracked")  # outside data/, videos/, meta/episodes/
    report = repair_dataset(root)
    assert report.rolled_back_save and report.changed
    assert report.removed == [*sorted(new), "meta/tasks.parquet"]
    for rel in kept:
        assert (root / rel).read_text() == "committed"
    assert not any((root / rel).exists() for rel in new)
    assert json.loads((root / "meta/info.json").read_text()) == {"total_episodes": 1}
    assert (root / "meta/stats.json").read_text() == "old stats"
    assert not (root / "meta/tasks.parquet").exists()
    assert not (root / "meta/dexteleop_journal.json").exists()
    assert not (root / "meta/.dexteleop_backup").exists()
    assert (root / "other/notes.txt").exists()
    assert report.recovered_mcaps == [] and report.interrupted_mcaps == []


def test_temporary_frames_are_removed(tmp_path) -> None:
    _dataset(tmp_path, 0, [])
    _write(tmp_path, "images/cam/frame_000000.png")
    _write(tmp_path, "tmp_encode/part.mp4")
    _write(tmp_path, "tmpfile", "a file, not a folder")
    _write(tmp_path, "meta/.dexteleop_backup/info.json")  # no journal: a stale backup
    report = repair_dataset(tmp_path)
    assert sorted(report.removed) == ["images", "tmp_encode"] and not report.rolled_back_save
    assert (tmp_path / "tmpfile").is_file() and not (tmp_path / "images").exists()
    assert not (tmp_path / "meta/.dexteleop_backup").exists()


def test_committed_episodes_without_a_record_are_recovered(tmp_path) -> None:
    root = tmp_path
    _dataset(root, 3, [0])
    # Episode 1 committed but its MCAP was never renamed; episode 2 has no MCAP at all.
    _write(root, mcap_relpath(1, partial=True), "episode 1")
    report = repair_dataset(root)
    assert report.recovered_mcaps == [mcap_relpath(1), mcap_relpath(2)]
    assert (root / mcap_relpath(1)).read_text() == "episode 1"
    assert not (root / mcap_relpath(1, partial=True)).exists()
    assert read_episode_records(root) == [
        {"episode_index": 0, "mcap": mcap_relpath(0)},
        {"episode_index": 1, "mcap": mcap_relpath(1), "recovered": True},
        {"episode_index": 2, "mcap": None, "recovered": True},
    ]
    # Both final and partial present: the final one is kept, the partial set aside.
    root2 = tmp_path / "b"
    _dataset(root2, 1, [])
    _write(root2, mcap_relpath(0), "final")
    _write(root2, mcap_relpath(0, partial=True), "partial")
    report = repair_dataset(root2)
    assert (root2 / mcap_relpath(0)).read_text() == "final"
    assert report.recovered_mcaps == [mcap_relpath(0)]
    (aside,) = report.interrupted_mcaps
    assert re.fullmatch(r"raw/interrupted/episode_000000\.partial_\d+\.mcap", aside)


def test_uncommitted_mcaps_are_set_aside_and_records_trimmed(tmp_path) -> None:
    root = tmp_path
    _dataset(root, 2, [0, 1, 2])  # a record (2) beyond the committed episodes
    _write(root, mcap_relpath(3, partial=True), "in progress")
    report = repair_dataset(root)
    names = sorted(Path(p).name for p in report.interrupted_mcaps)
    assert len(names) == 2
    assert re.fullmatch(r"episode_000002_\d+\.mcap", names[0])
    assert re.fullmatch(r"episode_000003\.partial_\d+\.mcap", names[1])
    assert all(p.startswith("raw/interrupted/") for p in report.interrupted_mcaps)
    assert all((root / p).is_file() for p in report.interrupted_mcaps)
    assert (root / mcap_relpath(0)).is_file() and (root / mcap_relpath(1)).is_file()
    assert [r["episode_index"] for r in read_episode_records(root)] == [0, 1]
    assert report.recovered_mcaps == [] and report.changed


def test_an_intact_dataset_is_left_alone(tmp_path) -> None:
    _dataset(tmp_path, 2, [0, 1])
    before = (tmp_path / "meta/dexteleop_episodes.jsonl").read_text()
    report = repair_dataset(tmp_path)
    assert report == RepairReport() and not report.changed
    assert (tmp_path / "meta/dexteleop_episodes.jsonl").read_text() == before
