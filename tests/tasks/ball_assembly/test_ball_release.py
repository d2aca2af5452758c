"""The Ball Assembly release places the carried ball, for both operators: closed loop.

Regression test of a measured mechanism (studies/operator_model/README.md, "A thumb off
its stop"). At the socket the hand opens flat and the wrist is drawn away from both places
the thumb touches the ball on its way open. How the ball sits in the hand decides which one
the thumb stays on: the perfect operator carries it in the pads, and drawn only sideways
(away from the open hand's thumb) the opening thumb pushed it out of the socket on the
three collection attempts below; the over-closing operator pulls it up against the palm,
and drawn only backwards (away from the grasp's thumb pad) the flat thumb rolled it off
the ring on the three recording seeds below. Drawn both ways, all six are placed.
"""

from __future__ import annotations

import pytest

from dexteleop.configs.residual import residual_preset
from dexteleop.evaluation.method_spec import operator_imperfections
from dexteleop.evaluation.nominal_trajectory import record_scripted
from dexteleop.policies.collect_options import CollectOptions
from dexteleop.policies.demonstration_collector import make_demonstrator, run_attempt

# The collection's perfect operator (scene seed 11): all three placed drawn both ways,
# none drawn only sideways.
PERFECT_ATTEMPTS = (0, 1, 2)
# The evaluation's over-closing operator (development seeds, dexteleop in the loop): all
# three placed drawn both ways, none drawn only backwards.
OVER_CLOSING_SEEDS = (1003, 1006, 1019)


@pytest.fixture(scope="module")
def perfect() -> list[dict[str, bool]]:
    opts = CollectOptions(scene_seed=11, operator_seed=0, operator_scale=0.0, cameras={})
    robot, teleop, imperfections = make_demonstrator(opts)
    with robot, teleop:
        return [
            run_attempt(opts, robot, teleop, None, imperfections, k)[0] for k in PERFECT_ATTEMPTS
        ]


@pytest.fixture(scope="module")
def over_closing() -> list[dict[str, bool]]:
    residual = residual_preset("dexteleop", control_rate_hz=30.0)
    imperfections = operator_imperfections({}, enabled=True)
    out = []
    for seed in OVER_CLOSING_SEEDS:
        traj = record_scripted("ball_assembly", seed, imperfections, residual=residual)
        stages = traj.meta["recording_stages"]["stages"]
        out.append({stage: r["passed"] for stage, r in stages.items()})
    return out


@pytest.mark.slow
def test_the_perfect_operator_places_the_carried_ball(perfect) -> None:
    assert all(o["transported"] for o in perfect), perfect
    assert sum(o["placed"] for o in perfect) >= 2, perfect


@pytest.mark.slow
def test_the_over_closing_operator_places_the_carried_ball(over_closing) -> None:
    assert all(o["transported"] for o in over_closing), over_closing
    assert sum(o["placed"] for o in over_closing) >= 2, over_closing
