"""Demonstrations are chosen as the paper's was: recorded again until every stage passes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dexteleop.evaluation import trajectory_store
from dexteleop.evaluation.eval_config import EvalConfig
from dexteleop.evaluation.nominal_trajectory import NominalTrajectory, operator_fingerprint
from dexteleop.evaluation.trajectory_store import TrajectoryStore
from dexteleop.sim_operator.operator_imperfections import OperatorImperfections

PASSING = {3001, 3004}  # the fake operators whose recording passes every stage
IMP = OperatorImperfections()


def _fake_record(job):
    """A recording without the simulator: seeds in PASSING pass all three stages, the
    others pass the first ``seed % 3`` (so the best failure is well defined)."""
    task, seed, imp, tail_s, fps, max_ticks, method = job
    n = 3 if seed in PASSING else seed % 3
    stages = {f"s{i}": {"passed": i < n} for i in range(3)}
    meta = {
        "operator_seed": seed,
        "recording_stages": {"stages": stages},
        "retries": {"right": 0},
        "operator_fingerprint": operator_fingerprint(
            task, seed, imp, tail_s, fps, max_ticks, method
        ),
    }
    _fake_record.calls.append(seed)
    return NominalTrajectory(task, fps, np.zeros((3, 56)), "scripted", meta)


@pytest.fixture
def fake_recorder(monkeypatch):
    _fake_record.calls = []
    monkeypatch.setattr(trajectory_store, "_record_one", _fake_record)
    return _fake_record


def _store(tmp_path: Path, **kw) -> TrajectoryStore:
    cfg = EvalConfig(out=tmp_path, operator_seed=3000, workers=1, **kw)
    return TrajectoryStore(tmp_path / "trajectories", cfg)


def test_each_demonstration_is_the_next_operator_that_passes(tmp_path, fake_recorder) -> None:
    store = _store(tmp_path, trajectories=2, choose_tries=4)
    paths = store.paths("ball_assembly", "default", IMP, None)
    seeds = [NominalTrajectory.load_npz(p).meta["operator_seed"] for p in paths]
    assert seeds == [3001, 3004]
    log = json.loads(store.choice_log("ball_assembly", "default").read_text())
    assert [t["seed"] for t in log["tries"]] == [3000, 3001, 3002, 3003, 3004]
    assert log["passes"] == 2 and log["yield"] == pytest.approx(2 / 5)
    assert log["record_method"] == "dexteleop"
    # Cached: a second run records nothing.
    n = len(fake_recorder.calls)
    assert store.paths("ball_assembly", "default", IMP, None) == paths
    assert len(fake_recorder.calls) == n


def test_after_too_many_failures_the_best_one_is_kept_and_marked(tmp_path, fake_recorder) -> None:
    store = _store(tmp_path, trajectories=2, choose_tries=2)
    paths = store.paths("ball_assembly", "default", IMP, None)
    second = NominalTrajectory.load_npz(paths[1]).meta
    # 3002 passes 2 stages, 3003 none: the better failure is kept, flagged as failing.
    assert second["operator_seed"] == 3002
    assert second["chosen"] == {"passed_every_stage": False, "slot": 1}
    assert NominalTrajectory.load_npz(paths[0]).meta["chosen"]["passed_every_stage"]


def test_without_choice_trajectory_k_is_seed_plus_k(tmp_path, fake_recorder) -> None:
    store = _store(tmp_path, trajectories=2, choose=False)
    paths = store.paths("ball_assembly", "default", IMP, None)
    seeds = [NominalTrajectory.load_npz(p).meta["operator_seed"] for p in paths]
    assert seeds == [3000, 3001]
