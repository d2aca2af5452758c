"""Stir in Cup reaches stage 3 ("stirred") with a perfect operator, and its replay with the
residual keeps the cup held and the spoon in it.

A perfect operator (dev seed 100) is recorded closed loop at nominal physics with the
residual off, as the evaluation records: that recording holds the cup, puts the spoon in it
and winds the tip ``loops`` times about the cup's axis without tilting it past the limit or
dropping anything. What makes stage 3 possible is the stirring wrist pitch (the spoon
uprighted in the cup, so the bowl does not wedge between the wall and the rim): at the
grip's pitch it fails. Replayed open loop with the ``dexteleop`` residual under trial 0 of
the tests' physics seed 0 (not the reported seed 1), stages 1 and 2 pass; stage 3 is not
asserted there: under that trial's mass and friction the spoon sits differently in the
grip and the open-loop circle winds less than three turns.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from dexteleop.configs.residual import residual_preset
from dexteleop.evaluation.nominal_trajectory import record_scripted
from dexteleop.evaluation.replay_runner import TrialSpec
from dexteleop.evaluation.trial_executors import run_trial
from dexteleop.sim_operator.operator_imperfections import OperatorImperfections

TASK = "stir_in_cup"


@pytest.mark.slow
def test_perfect_operator_stirs_and_the_residual_replay_keeps_cup_and_spoon(
    tmp_path: Path,
) -> None:
    traj = record_scripted(TASK, 100, OperatorImperfections.none())
    stages = traj.meta["recording_stages"]["stages"]
    passed = {name: bool(s["passed"]) for name, s in stages.items()}
    assert passed == {"cup_held": True, "spoon_in_cup": True, "stirred": True}, stages
    path = traj.save(tmp_path / "stir.npz")
    # Replayed through the residual under three physics draws: the cup and the spoon are
    # kept (stages 1 and 2) in at least two.
    rows = [
        run_trial(
            TrialSpec(TASK, "dexteleop", residual_preset("dexteleop"), 0, str(path), trial, 0)
        ).row
        for trial in range(3)
    ]
    kept = [(r["stage_1"], r["stage_2"]) == (1, 1) for r in rows]
    assert sum(kept) >= 2, rows
