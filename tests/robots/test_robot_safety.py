"""The safety checks on the robot's command path (sim backend; the real one shares it) and
the sim dry run."""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import pytest

from dexteleop.models.bimanual_constants import JOINT_KEYS, LEFT_ARM
from dexteleop.robots import DexTeleopBimanual, DexTeleopBimanualConfig, dexteleop_bimanual
from dexteleop.robots.safety.safety_config import SafetyConfig
from dexteleop.robots.safety.safety_monitor import SafetyEvent

BIG = {
    f"{s}_wrist_{b}": (v, v, v)
    for s in ("left", "right")
    for b, v in (("lower", -3.0), ("upper", 3.0))
}


def _action(q: np.ndarray) -> dict[str, float]:
    return dict(zip(JOINT_KEYS, q.tolist(), strict=True))


def _pan_left_shoulder(robot: DexTeleopBimanual, angle: float) -> tuple[np.ndarray, np.ndarray]:
    """Turn the left shoulder pan ``angle`` rad from home; (home, where the joints are)."""
    home = robot.sim.joint_positions()
    away = home.copy()
    away[LEFT_ARM.start] += angle
    for _ in range(30):
        robot.send_action(_action(away))
    return home, robot.sim.joint_positions()


@contextmanager
def _sent_targets(robot: DexTeleopBimanual) -> Iterator[list[np.ndarray]]:
    """The joint targets the simulator is stepped with inside the block."""
    sent: list[np.ndarray] = []
    step = robot.sim.step
    robot.sim.step = lambda q: (sent.append(np.array(q)), step(q))[1]
    try:
        yield sent
    finally:
        robot.sim.step = step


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


def test_send_action_keeps_the_wrist_in_its_box(caplog) -> None:
    box = SafetyConfig()
    with (
        caplog.at_level("INFO", logger="dexteleop.robots.dexteleop_bimanual"),
        DexTeleopBimanual(DexTeleopBimanualConfig(cameras={}, safety=box)) as robot,
    ):
        home = robot.sim.joint_positions()
        target = home.copy()
        target[LEFT_ARM.start + 1] += 1.0  # shoulder lift down: the wrist would enter the table
        t_start = time.monotonic()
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
            assert t_start <= r["t_monotonic"] <= time.monotonic()  # when it happened
    # A held arm is a warning in the log, not an info line.
    workspace = [r for r in caplog.records if r.getMessage().startswith("workspace:")]
    assert workspace and all(r.levelname == "WARNING" for r in workspace)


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


def test_move_home_never_exceeds_the_home_speed_and_ends_on_home(monkeypatch) -> None:
    # Shoulder pan turned 0.3 rad (nothing touched on the way): at 0.5 rad/s and 30 Hz the
    # ramp takes ceil(d / (0.5 / 30)) targets (d about 0.3 rad), each at most 1/60 rad further,
    # the last one home.
    with DexTeleopBimanual(DexTeleopBimanualConfig(cameras={})) as robot:
        home, q0 = _pan_left_shoulder(robot, 0.3)
        waits = []
        monkeypatch.setattr(dexteleop_bimanual.time, "sleep", waits.append)
        with _sent_targets(robot) as sent:
            assert robot.move_home(speed=0.5)
        monkeypatch.undo()
        assert waits == []  # simulated time: no wall-clock pacing (hardware waits 1/fps)
        assert robot.drain_hardware_log() == []  # no safety hold interfered
    dist = abs(q0[LEFT_ARM.start] - home[LEFT_ARM.start])
    assert len(sent) == math.ceil(dist / (0.5 / 30))
    moves = np.abs(np.diff(np.vstack([q0, *sent]), axis=0)).max(axis=1)
    assert moves.max() <= 0.5 / 30 + 1e-9
    np.testing.assert_allclose(sent[-1], home, atol=1e-12)


def test_move_home_after_a_held_tick_goes_on_from_where_it_was_held() -> None:
    # The safety layer holds the first ramp target (as a fingertip-force hold would): the
    # ramp goes on one step at a time from the held pose, so no tick moves faster than
    # the home speed to make up for it, and it still ends exactly on home, one tick later.
    with DexTeleopBimanual(DexTeleopBimanualConfig(cameras={})) as robot:
        home, q0 = _pan_left_shoulder(robot, 0.3)
        check = robot.safety.check
        calls = []

        def hold_first(q_prev, q_new, forces):
            calls.append(1)
            if len(calls) == 1:
                return np.array(q_prev, float), [SafetyEvent("force_hold", "left", 45.0, "test")]
            return check(q_prev, q_new, forces)

        robot.safety.check = hold_first
        with _sent_targets(robot) as sent:
            assert robot.move_home(speed=0.5)
    dist = abs(q0[LEFT_ARM.start] - home[LEFT_ARM.start])
    np.testing.assert_allclose(sent[0], q0, atol=1e-6)  # the held tick
    assert len(sent) == math.ceil(dist / (0.5 / 30)) + 1
    moves = np.abs(np.diff(np.vstack([q0, *sent]), axis=0)).max(axis=1)
    assert moves.max() <= 0.5 / 30 + 1e-9
    np.testing.assert_allclose(sent[-1], home, atol=1e-12)


def test_move_home_held_throughout_gives_up_after_3_s_and_says_so(caplog) -> None:
    with DexTeleopBimanual(DexTeleopBimanualConfig(cameras={})) as robot:
        home, q0 = _pan_left_shoulder(robot, 0.11)
        robot.safety.check = lambda q_prev, q_new, forces: (
            np.array(q_prev, float),
            [SafetyEvent("force_hold", "left", 45.0, "test")],
        )
        with _sent_targets(robot) as sent, caplog.at_level("WARNING"):
            assert robot.move_home(speed=0.5)
    dist = np.abs(q0 - home).max()
    assert len(sent) == math.ceil(dist / (0.5 / 30)) + 90  # the ramp's ticks plus 3 s
    assert "move to home stopped 0.1" in caplog.text and "rad short" in caplog.text


def test_move_home_at_home_reports_no_move_and_sends_nothing() -> None:
    with DexTeleopBimanual(DexTeleopBimanualConfig(cameras={})) as robot:
        with _sent_targets(robot) as sent:
            assert robot.move_home() is False  # already home: nothing to do
        assert sent == []


def test_a_hold_is_logged_when_it_starts_and_ends_and_recorded_every_tick(caplog) -> None:
    # A fingertip-force hold lasts many ticks: one warning when it starts, one line when it
    # ends, every held tick in the hardware log (the episode MCAP); a new episode's hold
    # is announced again.
    with DexTeleopBimanual(DexTeleopBimanualConfig(cameras={})) as robot:
        check = robot.safety.check
        held = {"ticks": 5}

        def hold(q_prev, q_new, forces):
            if held["ticks"] > 0:
                held["ticks"] -= 1
                return np.array(q_prev, float), [SafetyEvent("force_hold", "left", 45.0, "45 N")]
            return check(q_prev, q_new, forces)

        robot.safety.check = hold
        q = robot.backend.joint_positions()
        robot.drain_hardware_log()
        with caplog.at_level("INFO", logger=dexteleop_bimanual.logger.name):
            for _ in range(8):
                robot.send_action(_action(q))
            records = robot.drain_hardware_log()
            held["ticks"] = 10
            robot.send_action(_action(q))
            robot.reset()  # mid-hold
            robot.send_action(_action(q))
        warnings = [r for r in caplog.records if r.levelname == "WARNING"]
        assert [r.getMessage() for r in warnings] == ["force_hold: 45 N"] * 3
        assert "force_hold on the left side ended after 5 commands" in caplog.text
        assert [r["kind"] for r in records].count("force_hold") == 5
