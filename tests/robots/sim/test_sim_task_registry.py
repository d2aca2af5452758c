"""Every registered task builds, runs on the robot, reports stages; trials are reproducible."""

from __future__ import annotations

import numpy as np
import pytest

from dexteleop.configs.tasks import TASK_PRESETS
from dexteleop.errors import ConfigError
from dexteleop.robots import DexTeleopBimanual, DexTeleopBimanualConfig
from dexteleop.robots.dexteleop_bimanual import JOINT_KEYS
from dexteleop.robots.sim.sim_task import SimTask
from dexteleop.robots.sim.tasks import TASKS, StageResult, make_task, registered_tasks
from dexteleop.robots.sim.tasks.physics_randomization import draw_trial_physics


def test_registry_lists_presets_and_rejects_unknown_names() -> None:
    assert set(TASKS) == {"ball_assembly", "stir_in_cup"}
    assert set(registered_tasks()) == set(TASK_PRESETS)
    with pytest.raises(ConfigError, match="ball_assembly"):
        make_task("stir_in_mug")


@pytest.mark.parametrize("name", sorted(TASK_PRESETS))
def test_task_holds_home_for_2_s_without_nan(name: str) -> None:
    """ "Zero action" = the action holds the current (home) targets: zero *change*, since
    actions are absolute joint targets. The objects must stay put and finite."""
    with DexTeleopBimanual(DexTeleopBimanualConfig(task=name, cameras={})) as robot:
        task = robot.sim.task
        assert isinstance(task, SimTask) and task.instruction
        start = task.initial_object_poses()
        hold = dict(zip(JOINT_KEYS, robot.sim.joint_targets().tolist(), strict=True))
        history = []
        for _ in range(2 * robot.config.fps):
            robot.send_action(hold)
            history.append(task.state(robot.sim.model, robot.sim.data))
        assert np.isfinite(robot.sim.data.qpos).all() and np.isfinite(robot.sim.data.qvel).all()
        for obj, pose in start.items():
            end = history[-1].objects[obj]
            assert np.linalg.norm(end.pos - pose.pos) < 2e-3, obj
            assert not end.hand_contact()
        result = task.stages(history)
        assert isinstance(result, StageResult)
        assert len(result.names) == 3 and not any(result.passed)
        assert task.metadata()["task"] == name


def test_trial_physics_depend_on_index_and_seed_only() -> None:
    objects = make_task("stir_in_cup").object_physics()
    a = draw_trial_physics(objects, 7, seed=3)
    assert a == draw_trial_physics(objects, 7, seed=3)
    assert a != draw_trial_physics(objects, 8, seed=3)
    assert a != draw_trial_physics(objects, 7, seed=4)
    for name, phys in objects.items():
        assert phys.mass.low <= a.mass[name] <= phys.mass.high
        assert phys.friction.low <= a.friction[name] <= phys.friction.high
    with pytest.raises(ConfigError):
        draw_trial_physics(objects, -1)


def test_same_trial_gives_same_model_physics_whatever_ran_before() -> None:
    """Two robots with different histories (trials, sim seeds): same index -> same physics."""

    def physics_after(trials: list[int], sim_seed: int) -> tuple[np.ndarray, np.ndarray, dict]:
        cfg = DexTeleopBimanualConfig(task="ball_assembly", cameras={})
        cfg.tactile.seed = sim_seed
        with DexTeleopBimanual(cfg) as robot:
            task = robot.sim.task
            for index in trials:
                task.set_trial(index, seed=11)
                robot.reset()
            m = robot.sim.model
            bid, gid = m.body("ball").id, m.geom("ball_geom").id
            return m.body_mass[bid].copy(), m.geom_friction[gid].copy(), task.metadata()["physics"]

    m1, f1, meta1 = physics_after([5], sim_seed=0)
    m2, f2, meta2 = physics_after([2, 9, 5], sim_seed=42)
    np.testing.assert_array_equal(m1, m2)
    np.testing.assert_array_equal(f1, f2)
    assert meta1 == meta2 and meta1["trial_index"] == 5
    assert meta1["mass_kg"]["ball"] == pytest.approx(float(m1))
    m3, _, _ = physics_after([6], sim_seed=0)
    assert m3 != m1
