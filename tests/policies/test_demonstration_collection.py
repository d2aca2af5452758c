"""``dexteleop-collect`` and the low-dimensional route, end to end at a tiny scale.

Two workers collect three successful Ball Assembly demonstrations (varied layouts and
physics, the scripted operator through the whole pipeline, a 32x24 head camera), the
shards are merged by LeRobot's ``aggregate_datasets``; ``dexteleop-train --cameras=false
--object_state=true`` trains a tiny diffusion policy on the joints, the tactile state and
the ball's pose, and the env feeds it the same inputs.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from dexteleop.datasets.dataset_schema import OBJECT_POSE
from dexteleop.datasets.tactile_features import ENV_STATE, TACTILE_DIM
from dexteleop.errors import ConfigError
from dexteleop.policies.collect_options import CollectOptions
from dexteleop.policies.demonstration_collector import (
    DemonstrationCollector,
    worker_attempts,
    worker_quotas,
)
from dexteleop.robots.bimanual_options import SimCameraConfig

pytestmark = pytest.mark.timeout(900)

REPO = "local/collect_test"


def test_attempts_and_quotas_split_the_work_without_overlap() -> None:
    assert worker_quotas(7, 2) == [4, 3] and worker_quotas(2, 3) == [1, 1, 0]
    a, b = worker_attempts(0, 2, 9), worker_attempts(1, 2, 9)
    assert list(a) == [0, 2, 4, 6, 8] and list(b) == [1, 3, 5, 7]
    assert CollectOptions(num_demonstrations=5).attempt_limit == 20
    with pytest.raises(ConfigError, match=r"max_attempts=2; expected >= num_demonstrations"):
        CollectOptions(num_demonstrations=3, max_attempts=2)
    with pytest.raises(ConfigError, match=r"residual='magic'"):
        CollectOptions(residual="magic")


@pytest.fixture(scope="module")
def collected(tmp_path_factory: pytest.TempPathFactory):
    root = tmp_path_factory.mktemp("collect") / "demos"
    opts = CollectOptions(
        num_demonstrations=3,
        workers=2,
        operator_scale=0.0,
        scene_seed=11,
        cameras={"head": SimCameraConfig(width=32, height=24)},
        repo_id=REPO,
        root=root,
    )
    return DemonstrationCollector(opts).run()


@pytest.mark.slow
def test_collection_keeps_successes_from_varied_layouts(collected) -> None:
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from dexteleop.datasets.episode_writer import read_episode_records

    root = collected.root
    ds = LeRobotDataset(REPO, root=root, video_backend="pyav")  # stock LeRobot reads it
    assert ds.num_episodes == 3 and collected.num_demonstrations == 3
    assert ds.meta.features[OBJECT_POSE]["shape"] == (7,)
    summary = json.loads((root / "meta/dexteleop.json").read_text())["collection"]
    assert summary["kept"] == 3 and summary["attempts"] == 3 + summary["discarded"]
    assert len(summary["kept_attempts"]) == 3
    records = read_episode_records(root)
    assert [r["episode_index"] for r in records] == [0, 1, 2]
    starts = []
    for r in records:
        extra = r["extra"]
        assert extra["stages"]["success"] is True  # only successes are kept
        assert extra["sim_task"]["trial"] == {
            "index": extra["attempt"],
            "seed": 11,
            "vary_start": True,
        }
        assert (root / r["mcap"]).is_file()
        starts.append(extra["sim_task"]["initial_object_poses"]["ball"]["pos"])
    assert sorted(r["extra"]["attempt"] for r in records) == summary["kept_attempts"]
    assert len({tuple(s) for s in starts}) == 3  # each demonstration laid out anew
    # The recorded object pose is the ball's: at the episode's first frame, its start.
    first = int(ds.meta.episodes["dataset_from_index"][0])
    np.testing.assert_allclose(ds[first][OBJECT_POSE][:3].numpy(), starts[0], atol=2e-3)


@pytest.mark.slow
def test_low_dimensional_policy_trains_on_joints_tactile_and_object_pose(
    collected, tmp_path: Path
) -> None:
    from dexteleop.cli.train import main as train_main
    from dexteleop.envs import DexTeleopEnv
    from dexteleop.policies.policy_runner import PolicyRunner

    out = tmp_path / "train"
    train_main(
        [
            "--preset=cpu_tiny",
            f"--dataset.repo_id={REPO}",
            f"--dataset.root={collected.root}",
            f"--output_dir={out}",
            f"--merged_dir={tmp_path / 'derived'}",
            "--cameras=false",
            "--object_state=true",
        ]
    )
    model = out / "checkpoints" / "last" / "pretrained_model"
    cfg = json.loads((model / "config.json").read_text())
    assert set(cfg["input_features"]) == {"observation.state", ENV_STATE}
    assert cfg["input_features"][ENV_STATE]["shape"] == [TACTILE_DIM + 7]
    info = json.loads((model / "dexteleop_training.json").read_text())
    assert info["object_state"] is True and info["environment_state"]["names"][-1] == (
        "ball.quat_z"
    )
    runner = PolicyRunner.load(model, device="cpu")
    assert runner.uses_tactile and runner.uses_object_state
    env = DexTeleopEnv("ball_assembly", cameras={}, object_state=True)
    try:
        obs, _ = env.reset(seed=0)
        moved = dict(obs)
        moved["environment_state"] = obs["environment_state"].copy()
        moved["environment_state"][TACTILE_DIM] += 0.03  # the ball 3 cm further
        runner.reset()
        torch.manual_seed(0)
        a = runner.act(obs)
        runner.reset()
        torch.manual_seed(0)
        b = runner.act(moved)
        assert np.abs(a - b).max() > 1e-5, "the ball's pose did not reach the policy"
    finally:
        env.close()


def test_a_collection_short_of_its_count_keeps_what_it_collected(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The attempt cap runs out at 1 of 2: the kept episode is merged, not left in a shard."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    import dexteleop.evaluation.nominal_trajectory as nominal
    from dexteleop.policies import demonstration_collector as collector

    real_attempt = collector.run_attempt
    # A few ticks an attempt; attempt 0 counts as a success, attempt 1 as a failure (the
    # bookkeeping under test, not the task).
    monkeypatch.setattr(nominal, "scripted_tick_cap", lambda *a: 5)

    def attempt(opts, robot, teleop, writer, imperfections, k):
        passed, ticks, extra = real_attempt(opts, robot, teleop, writer, imperfections, k)
        return {name: k == 0 for name in passed}, ticks, extra

    monkeypatch.setattr(collector, "run_attempt", attempt)
    root = tmp_path / "short"
    opts = CollectOptions(
        num_demonstrations=2, max_attempts=2, workers=1, cameras={}, repo_id=REPO, root=root
    )
    report = DemonstrationCollector(opts).run()
    assert not report.complete and report.num_demonstrations == 1 and report.attempts == 2
    assert not root.with_name("short.shards").exists()
    summary = json.loads((root / "meta/dexteleop.json").read_text())["collection"]
    assert summary["complete"] is False and summary["requested"] == 2
    assert summary["kept_attempts"] == [0]
    assert LeRobotDataset(REPO, root=root).num_episodes == 1


def test_worker_setup_runs_in_the_worker_before_its_first_attempt(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import dexteleop.evaluation.nominal_trajectory as nominal
    import dexteleop.policies.demonstration_collector as collector

    real_attempt = collector.run_attempt
    monkeypatch.setattr(nominal, "scripted_tick_cap", lambda *a: 5)
    events: list[str] = []

    def attempt(opts, robot, teleop, writer, imperfections, k):
        events.append(f"attempt {k}")
        return real_attempt(opts, robot, teleop, writer, imperfections, k)

    monkeypatch.setattr(collector, "run_attempt", attempt)
    opts = CollectOptions(
        num_demonstrations=1,
        max_attempts=1,
        workers=1,
        cameras={},
        repo_id=REPO,
        root=tmp_path / "setup",
    )
    with pytest.raises(ConfigError, match="kept 0 of 1"):  # 5 ticks place no ball
        DemonstrationCollector(opts).run(worker_setup=lambda w: events.append(f"setup {w}"))
    assert events == ["setup 0", "attempt 0"]
