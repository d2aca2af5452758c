"""``dexteleop-rollout``: trials in the sim, recorded as a dexteleop dataset, stage table."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from policy_test_data import ENV_CAMERAS

from dexteleop.cli.rollout import main
from dexteleop.policies.policy_rollout import ROLLOUT_JSON
from dexteleop.policies.stage_table import format_stage_table, stage_success

pytestmark = pytest.mark.timeout(900)


@pytest.mark.slow
def test_rollout_cli_records_trials_with_the_residual(
    tactile_policy: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from dexteleop.datasets.episode_writer import read_episode_records

    root = tmp_path / "rollouts"
    monkeypatch.setattr(
        sys,
        "argv",
        [
            "dexteleop-rollout",
            f"--policy.path={tactile_policy}",
            "--policy.device=cpu",
            "--env.task=ball_assembly",
            f"--env.cameras={ENV_CAMERAS}",
            "--env.episode_length=6",
            "--env.trial_seed=3",
            "--n_trials=2",
            "--first_trial=4",
            "--residual.method=dexteleop",
            "--dataset.repo_id=local/rollouts",
            f"--dataset.root={root}",
        ],
    )
    main()
    printed = capsys.readouterr().out
    assert "| ball_assembly | policy (tactile) + residual dexteleop |" in printed
    ds = LeRobotDataset("local/rollouts", root=root)
    assert ds.num_episodes == 2 and ds.num_frames == 12
    assert {"observation.state", "observation.tactile.force", "teleop.q_tele", "teleop.dq"} <= set(
        ds.features
    )
    frame = ds[3]
    # action = q_tele + dq (the residual on top of the policy's action), within float32.
    np.testing.assert_allclose(
        frame["action"].numpy(),
        (frame["teleop.q_tele"] + frame["teleop.dq"]).numpy(),
        atol=1e-5,
    )
    records = read_episode_records(root)
    assert [r["extra"]["trial"] for r in records] == [
        {"index": 4, "seed": 3, "vary_start": True},
        {"index": 5, "seed": 3, "vary_start": True},
    ]
    assert "stages" in records[0]["extra"] and "sim_task" in records[0]["extra"]
    summary = json.loads((root / ROLLOUT_JSON).read_text())
    assert summary["trials"] == 2
    assert set(summary["stage_success"]) == {"grasped_lifted", "transported", "placed"}


def test_stage_table_counts_each_stage() -> None:
    def result(*passed: bool, independent: tuple[bool, ...] = (False, False, False)) -> dict:
        names = ("a", "b", "c")
        return {
            "stages": {
                n: {"passed": p, "independent": i}
                for n, p, i in zip(names, passed, independent, strict=True)
            },
            "success": all(passed),
        }

    tally = stage_success(
        "m",
        [
            result(True, True, False),
            result(True, False, True),  # stage 3 without stage 2: does not count
            result(False, True, True, independent=(False, True, False)),  # stage 2 counts
        ],
        task="t",
        forces_n=[1.0, 3.0],
    )
    assert tally.passed == (2, 2, 1) and tally.successes == 0
    assert tally.force_mean_n == 2.0 and tally.force_std_n == 1.0
    table = format_stage_table([tally])
    assert "| t | m | 67% [21–94] | 67% [21–94] | 33% [6–79] | 2.00 ± 1.00 | 3 |" in table


@pytest.mark.slow
def test_rollout_refuses_an_environment_state_the_policy_was_not_trained_on(
    tactile_policy: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    import shutil

    model = tmp_path / "pretrained_model"
    shutil.copytree(tactile_policy, model)
    info_path = model / "dexteleop_training.json"
    info = json.loads(info_path.read_text())
    info["object_state"] = True  # the env would add the ball's pose: 47 dimensions, not 40
    info_path.write_text(json.dumps(info))
    monkeypatch.setattr(
        sys,
        "argv",
        [
            "dexteleop-rollout",
            f"--policy.path={model}",
            "--policy.device=cpu",
            f"--env.cameras={ENV_CAMERAS}",
            "--n_trials=1",
            f"--dataset.root={tmp_path / 'rollouts'}",
        ],
    )
    with pytest.raises(SystemExit) as exit_info:
        main()
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert "expects observation.environment_state of shape (40,)" in err and "(47,)" in err
    assert not (tmp_path / "rollouts").exists()  # refused before anything was recorded
