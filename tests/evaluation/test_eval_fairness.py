"""Fairness of the replay: every method replays the same q_tele under the same trial physics."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dexteleop.configs.residual import residual_preset
from dexteleop.evaluation.eval_config import EvalConfig
from dexteleop.evaluation.evaluation_run import EvaluationRun
from dexteleop.evaluation.nominal_trajectory import NominalTrajectory
from dexteleop.evaluation.replay_runner import ReplayRunner, TrialSpec
from dexteleop.tasks import task_preset
from dexteleop.tasks.physics_randomization import draw_trial_physics

METHODS = ("none", "pd", "force_tracking", "dexteleop")


def _spec(path: Path, method: str, trial: int) -> TrialSpec:
    return TrialSpec("ball_assembly", method, residual_preset(method), 0, str(path), trial, 1)


def test_every_method_gets_the_same_trial_physics(short_trajectory: Path) -> None:
    runner = ReplayRunner()
    try:
        rows = {m: runner.run(_spec(short_trajectory, m, 3)).row for m in METHODS}
        other = runner.run(_spec(short_trajectory, "none", 4)).row
    finally:
        runner.close()
    expected = draw_trial_physics({"ball": task_preset("ball_assembly").ball}, 3, 1)
    for m, row in rows.items():
        assert row["mass"] == expected.mass["ball"], m
        assert row["friction"] == expected.friction["ball"], m
        assert row["ticks"] == NominalTrajectory.load_npz(short_trajectory).ticks
    assert (other["mass"], other["friction"]) != (rows["none"]["mass"], rows["none"]["friction"])
    # The methods do differ on the same trial (the residual acts once the hand touches).
    assert rows["dexteleop"]["max_dq_hand"] > 0.0 == rows["none"]["max_dq_hand"]


def test_a_trial_does_not_depend_on_what_ran_before_in_the_worker(
    short_trajectory: Path,
) -> None:
    a = ReplayRunner()
    b = ReplayRunner()
    try:
        first = a.run(_spec(short_trajectory, "dexteleop", 0)).row
        a.run(_spec(short_trajectory, "pd", 5))
        again = a.run(_spec(short_trajectory, "dexteleop", 0)).row
        fresh = b.run(_spec(short_trajectory, "dexteleop", 0)).row
    finally:
        a.close()
        b.close()
    skip = {"wall_s", "cpu_s"}
    for key in first:
        if key in skip:
            continue
        assert again[key] == pytest.approx(first[key], nan_ok=True), key
        assert fresh[key] == pytest.approx(first[key], nan_ok=True), key


def test_no_residual_replays_the_recorded_command(short_trajectory: Path) -> None:
    runner = ReplayRunner()
    traj = NominalTrajectory.load_npz(short_trajectory)
    try:
        out = runner.run(_spec(short_trajectory, "none", 0))
        robot = runner._robots["ball_assembly"]
        # The last command the robot holds is the recording's last q_tele (within limits).
        np.testing.assert_allclose(robot.sim.joint_targets(), traj.q_tele[-1], atol=1e-6)
    finally:
        runner.close()
    assert out.row["max_dq_arm"] == 0.0


def test_the_plan_pairs_every_method_with_the_same_trajectory_and_trials(tmp_path: Path) -> None:
    args = EvalConfig(out=tmp_path, trials=3, trajectories=2, methods=list(METHODS))
    ev = EvaluationRun(args)
    paths = {
        (task, "default"): [tmp_path / f"{task}_{k}.npz" for k in range(2)] for task in args.tasks
    }
    specs = ev.specs(paths)
    assert len(specs) == 2 * 2 * 3 * len(METHODS)
    groups: dict[tuple, set] = {}
    for s in specs:
        groups.setdefault((s.task, s.trajectory, s.trial), set()).add(
            (s.trajectory_path, s.physics_seed, s.window)
        )
    assert all(len(v) == 1 for v in groups.values())
    methods = {}
    for s in specs:
        methods.setdefault((s.task, s.trajectory, s.trial), []).append(s.method)
    assert all(sorted(v) == sorted(METHODS) for v in methods.values())


@pytest.mark.parametrize(
    ("preset", "with_frames"), [("dexteleop_cones", True), ("dexteleop", False)]
)
def test_the_replay_gives_the_cones_their_fingertip_frames(
    short_trajectory: Path, preset: str, with_frames: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The friction cones need the fingertip frames: a replay of a cones preset passes them
    (and its ticks in contact get a cone split), one without the cones skips computing them."""
    import dexteleop.evaluation.replay_runner as replay_runner
    from dexteleop.residual.tactile_residual import TactileResidual

    seen: list[tuple[bool, bool]] = []

    class Recording(TactileResidual):
        def compute(self, *args, **kwargs):  # type: ignore[no-untyped-def]
            out = super().compute(*args, **kwargs)
            frames = args[5] if len(args) > 5 else kwargs.get("fingertip_frames")
            seen.append((frames is not None, out.cones is not None))
            return out

    monkeypatch.setattr(replay_runner, "TactileResidual", Recording)
    runner = ReplayRunner()
    try:
        runner.run(_spec(short_trajectory, preset, 0))
    finally:
        runner.close()
    assert seen and all(frames == with_frames for frames, _ in seen)
    assert any(cones for _, cones in seen) == with_frames
