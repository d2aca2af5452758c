"""One scripted Stir in Cup episode through the whole teleop pipeline (nominal physics).

Scripted operator (with its imperfections, seed 0) -> headset frames -> arm IK + hand
retargeting -> tactile residual -> simulated robot; the task's stage detector scores it.

The script's wrist poses are first checked against the arms' IK (every pose reachable
from the home configuration without a branch jump), as a planner would before running
physics. Stage 1 (the left hand's thumb-index-middle side grasp holds the cup lifted
off the table) is asserted; stage 2 is not yet: the right pinch now closes on the spoon
handle and pulls the spoon out of its stand, but the spoon swings about the two pad
contacts and falls during the transport. The rest holds for any sound run: bounded pad
forces, the cup never knocked over, nothing dropped on the floor.
"""

from __future__ import annotations

import numpy as np
import pytest

from dexteleop.collector import DexTeleopQuest, DexTeleopQuestConfig
from dexteleop.collector.retarget.arm_ik import ArmIK
from dexteleop.collector.retarget.hand_frame import R_WRIST_HAND
from dexteleop.collector.scripted_task_operator import nominal_layout, script_for_task
from dexteleop.configs.tasks import task_preset
from dexteleop.robots import DexTeleopBimanual, DexTeleopBimanualConfig
from dexteleop.robots.models.bimanual_scene import ARM_HOME
from dexteleop.spatial import quat_to_matrix

TASK = "stir_in_cup"
FPS = 30
# A ceiling on any fingertip pad's contact force while holding a 0.15 kg cup and a 0.03 kg
# spoon [N]: well above the ~5-25 N these grasps take, far below a crushing contact.
MAX_PAD_FORCE_N = 50.0
# Largest joint step between two 30 Hz script samples that is still one IK branch [rad]:
# the wrist turns at most ~2.5 rad/s in the script (0.08 rad per tick); a branch flip
# jumps by ~pi.
MAX_IK_STEP_RAD = 0.5


def test_every_scripted_wrist_pose_is_reachable() -> None:
    script = script_for_task(TASK, nominal_layout(TASK))
    for side in ("left", "right"):
        ik = ArmIK(side)
        q = np.array(ARM_HOME[side])
        for k in range(round(script.duration * FPS)):
            sample = script.sample(side, k / FPS)
            assert sample is not None
            pose, _ = sample
            T = np.eye(4)
            T[:3, :3] = quat_to_matrix(pose.quat_wxyz) @ R_WRIST_HAND
            T[:3, 3] = pose.position
            result = ik.solve(T, q)
            assert result.reachable, (side, k / FPS, script.label_at(side, k / FPS))
            assert np.abs(result.q - q).max() < MAX_IK_STEP_RAD, (side, k / FPS)
            q = result.q


@pytest.fixture(scope="module")
def episode():
    """(stage result, max pad force [N]) of one full episode, seed 0."""
    tcfg = DexTeleopQuestConfig(source="scripted")
    tcfg.scripted.task = TASK
    tcfg.scripted.seed = 0
    with (
        DexTeleopBimanual(DexTeleopBimanualConfig(cameras={}, task=TASK)) as robot,
        DexTeleopQuest(tcfg) as teleop,
    ):
        task = robot.sim.task
        task.set_trial(None)  # nominal physics
        robot.reset()
        teleop.prepare_episode(task.initial_keypoints())
        history, f_max = [], 0.0
        for _ in range(round((teleop.source.script.duration + 1.0) * FPS)):
            obs = robot.get_observation()
            teleop.send_feedback(obs)
            robot.send_action(teleop.get_action())
            history.append(task.state(robot.sim.model, robot.sim.data))
            forces, _ = robot.read_tactile()
            f_max = max(f_max, float(np.linalg.norm(forces, axis=1).max()))
        return task.stages(history), f_max


def test_fingertip_forces_stay_sane(episode) -> None:
    _, f_max = episode
    assert np.isfinite(f_max) and f_max < MAX_PAD_FORCE_N


def test_cup_is_held_and_lifted(episode) -> None:
    result, _ = episode
    assert result.passed[result.names.index("cup_held")], result.as_dict()


def test_cup_stays_upright_and_nothing_is_dropped(episode) -> None:
    result, _ = episode
    assert result.details["max_tilt_rad"] < task_preset(TASK).max_tilt, result.as_dict()
    assert result.details["tilted_at"] is None
    assert all(t is None for t in result.details["dropped_at"].values()), result.as_dict()
