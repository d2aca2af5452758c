"""Stir in Cup reaches stage 3 ("stirred") in the evaluation's own replay, residual on.

A perfect operator (dev seed 100) is recorded at nominal physics with the residual off,
as the evaluation records; the recording replayed with the ``dexteleop`` residual under
trial 0's physics holds the cup, puts the spoon in it and winds the tip ``loops`` times
about the cup's axis without tilting it past the limit or dropping anything. What makes
stage 3 possible is the stirring wrist pitch (the spoon uprighted in the cup, so the bowl
does not wedge between the wall and the rim): at the grip's pitch stage 3 fails.
"""

from __future__ import annotations

from pathlib import Path

from dexteleop.collector.tracking.scripted.operator_imperfections import OperatorImperfections
from dexteleop.configs.residual import residual_preset
from dexteleop.evaluation.nominal_trajectory import record_scripted
from dexteleop.evaluation.replay_runner import TrialSpec
from dexteleop.evaluation.trial_executors import run_trial

TASK = "stir_in_cup"


def test_perfect_operator_stirs_with_the_residual_in_replay(tmp_path: Path) -> None:
    traj = record_scripted(TASK, 100, OperatorImperfections.none())
    path = traj.save(tmp_path / "stir.npz")
    spec = TrialSpec(TASK, "dexteleop", residual_preset("dexteleop"), 0, str(path), 0, 1)
    row = run_trial(spec).row
    assert (row["stage_1"], row["stage_2"], row["stage_3"]) == (1, 1, 1), row
