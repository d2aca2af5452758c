"""Varied start layouts (demonstrations for policies) and the objects' pose vector."""

from __future__ import annotations

import numpy as np
import pytest

from dexteleop.robots import DexTeleopBimanual, DexTeleopBimanualConfig
from dexteleop.tasks import make_task, object_pose_names


@pytest.fixture(scope="module")
def robot() -> DexTeleopBimanual:
    with DexTeleopBimanual(DexTeleopBimanualConfig(task="ball_assembly", cameras={})) as r:
        yield r


def _start(robot: DexTeleopBimanual, index: int | None, seed: int, vary: bool) -> np.ndarray:
    robot.sim.task.set_trial(index, seed, vary_start=vary)
    robot.reset()
    return robot.sim.task.initial_object_poses()["ball"].pos


def test_varied_starts_stay_in_the_marked_square_and_replay_keeps_the_nominal_one(
    robot: DexTeleopBimanual,
) -> None:
    task = robot.sim.task
    nominal = _start(robot, None, 0, False)
    half = task.preset.position_jitter
    assert half == pytest.approx(0.03)
    # Trajectory replay (no variation): every trial starts where the nominal start settles.
    for k in (0, 3):
        np.testing.assert_allclose(_start(robot, k, 5, False), nominal, atol=1e-9)
    starts = np.array([_start(robot, k, 5, True) for k in range(8)])
    offsets = starts[:, :2] - nominal[:2]
    assert np.all(np.abs(offsets) <= half + 1e-6)
    # Spread over the square, not a fixed shift: distinct starts, both signs on both axes.
    assert len({tuple(np.round(s, 6)) for s in starts}) == 8
    assert (offsets > 0.005).any(axis=0).all() and (offsets < -0.005).any(axis=0).all()
    np.testing.assert_allclose(starts[:, 2], nominal[2], atol=1e-4)  # on the table
    # Reproducible from (index, seed) whatever ran before; another seed lays out another.
    np.testing.assert_array_equal(_start(robot, 2, 5, True), starts[2])
    assert np.linalg.norm(_start(robot, 2, 6, True) - starts[2]) > 1e-4
    assert task.metadata()["trial"] == {"index": 2, "seed": 6, "vary_start": True}


def test_varying_the_start_leaves_the_trial_physics_unchanged(robot: DexTeleopBimanual) -> None:
    task = robot.sim.task
    _start(robot, 4, 9, False)
    fixed = task.trial_physics().as_dict()
    _start(robot, 4, 9, True)
    assert task.trial_physics().as_dict() == fixed


def test_object_pose_vector_is_the_ball_body_pose(robot: DexTeleopBimanual) -> None:
    _start(robot, 1, 5, True)
    task, m, d = robot.sim.task, robot.sim.model, robot.sim.data
    pose = task.object_pose_vector(m, d)
    state = task.state(m, d).objects["ball"]
    np.testing.assert_allclose(pose[:3], state.pos, atol=1e-12)
    np.testing.assert_allclose(pose[3:], state.quat, atol=1e-12)
    assert object_pose_names("ball_assembly") == (
        "ball.pos_x",
        "ball.pos_y",
        "ball.pos_z",
        "ball.quat_w",
        "ball.quat_x",
        "ball.quat_y",
        "ball.quat_z",
    )
    stir = make_task("stir_in_cup")
    assert len(object_pose_names("stir_in_cup")) == 7 * len(stir.object_bodies())
