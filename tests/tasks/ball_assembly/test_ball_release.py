"""The Ball Assembly release places the carried ball: closed loop, operator scale 1.

Regression test of a measured mechanism (studies/operator_model/README.md, "The release
that places"). The over-closing operator's ball rides on the thumb and index pads under its
centre. Releasing to the sphere grasp's open shape swung the retargeted thumb into the ball
and threw it out of the socket; opening the hand flat draws the thumb out from under it.
The attempts are three of the collection's development attempts (scene seed 101, operator
seed 1000) that reach the socket and were thrown out with the old release shape.
"""

from __future__ import annotations

import pytest

from dexteleop.policies.collect_options import CollectOptions
from dexteleop.policies.demonstration_collector import make_demonstrator, run_attempt

ATTEMPTS = (10, 13, 14)


@pytest.fixture(scope="module")
def outcomes() -> list[dict[str, bool]]:
    opts = CollectOptions(scene_seed=101, operator_seed=1000, operator_scale=1.0, cameras={})
    robot, teleop, imperfections = make_demonstrator(opts)
    with robot, teleop:
        return [run_attempt(opts, robot, teleop, None, imperfections, k)[0] for k in ATTEMPTS]


def test_carried_balls_are_placed_in_the_socket(outcomes) -> None:
    assert all(o["transported"] for o in outcomes), outcomes
    # With the old release shape none of the three stays in the socket.
    assert sum(o["placed"] for o in outcomes) >= 2, outcomes
