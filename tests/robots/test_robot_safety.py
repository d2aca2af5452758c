"""The safety checks on the robot's command path (sim backend; the real one shares it) and
the sim dry run."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dexteleop.robots import DexTeleopBimanual, DexTeleopBimanualConfig
from dexteleop.robots.dexteleop_bimanual import JOINT_KEYS
from dexteleop.robots.models.bimanual_constants import LEFT_ARM
from dexteleop.robots.safety.safety_config import SafetyConfig

BIG = {
    f"{s}_wrist_{b}": (v, v, v)
    for s in ("left", "right")
    for b, v in (("lower", -3.0), ("upper", 3.0))
}


def _action(q: np.ndarray) -> dict[str, float]:
    return dict(zip(JOINT_KEYS, q.tolist(), strict=True))


def _sweep_sign(robot: DexTeleopBimanual, home: np.ndarray) -> float:
    """Direction of the left shoulder pan that moves the left wrist towards the right arm."""
    q = home.copy()
    q[LEFT_ARM.start] += 0.1
    y = robot.safety.assess(q).wrist_position["left"][1]
    return -1.0 if y > robot.safety.assess(home).wrist_position["left"][1] else 1.0


def test_send_action_never_sends_the_arms_into_each_other() -> None:
    cfg = DexTeleopBimanualConfig(cameras={}, safety=SafetyConfig(min_distance=0.03, **BIG))
    with DexTeleopBimanual(cfg) as robot:
        home = robot.sim.joint_positions()
        sign = _sweep_sign(robot, home)
        target = home.copy()
        for _ in range(150):  # the slew limit walks the pan towards a target 2 rad away
            target[LEFT_ARM.start] = home[LEFT_ARM.start] + sign * 2.0
            sent = np.array(list(robot.send_action(_action(target)).values()))
            assert robot.safety.assess(sent).min_distance >= 0.03 - 1e-9
        log = robot.drain_hardware_log()
        assert log and {r["kind"] for r in log} == {"arm_distance"}
        # The simulated arms stopped short of the other arm, too.
        assert robot.safety.assess(robot.sim.joint_positions()).min_distance > 0.0


def test_send_action_keeps_the_wrist_in_its_box() -> None:
    box = SafetyConfig()
    with DexTeleopBimanual(DexTeleopBimanualConfig(cameras={}, safety=box)) as robot:
        home = robot.sim.joint_positions()
        target = home.copy()
        target[LEFT_ARM.start + 1] += 1.0  # shoulder lift down: the wrist would enter the table
        for _ in range(60):
            sent = np.array(list(robot.send_action(_action(target)).values()))
        wrist = robot.safety.assess(sent).wrist_position["left"]
        assert np.all(wrist >= np.array(box.left_wrist_lower) - 1e-9)
        assert np.all(wrist <= np.array(box.left_wrist_upper) + 1e-9)
        log = robot.drain_hardware_log()
        assert {r["kind"] for r in log} == {"workspace"}
        # Each record keeps the monitor's event: the side, the excess [m] and its explanation.
        for r in log:
            assert r["side"] == "left" and r["value"] > 0.0
            assert "left wrist would be at" in r["detail"] and "left arm held" in r["detail"]


def test_sim_dry_run_logs_commands_and_the_sim_holds_still() -> None:
    with DexTeleopBimanual(DexTeleopBimanualConfig(cameras={}, dry_run=True)) as robot:
        home = robot.sim.joint_positions()
        target = home + 0.01
        for _ in range(10):
            robot.send_action(_action(target))
        np.testing.assert_allclose(robot.sim.joint_positions(), home, atol=2e-3)
        log = robot.drain_hardware_log()
        assert len(log) == 10 * 4 and all(r["kind"] == "command" for r in log)
        assert robot.sim.time > 0.3  # the simulation ran; only the commands were withheld


def test_move_home_ramps_back_through_the_limited_path() -> None:
    with DexTeleopBimanual(DexTeleopBimanualConfig(cameras={}, task="ball_assembly")) as robot:
        home = robot.sim.joint_positions()
        away = home.copy()
        away[LEFT_ARM] += 0.2
        for _ in range(30):
            robot.send_action(_action(away))
        assert np.abs(robot.sim.joint_positions() - home).max() > 0.1
        # At 1 rad/s and 30 Hz the largest joint move d [rad] takes ceil(30 d) ticks of 1/30 s
        # (simulated time is quantised to 2 ms physics steps).
        dist = np.abs(robot.sim.joint_positions() - home).max()
        t0 = robot.sim.time
        assert robot.move_home(speed=1.0)
        assert robot.sim.time - t0 == pytest.approx(math.ceil(30 * dist) / 30, abs=2e-3)
        for _ in range(15):  # let the position servos settle on the last target
            robot.send_action(_action(home))
        np.testing.assert_allclose(robot.sim.joint_positions()[LEFT_ARM], home[LEFT_ARM], atol=0.01)
