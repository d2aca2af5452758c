"""UR RTDE arm driver against the faked ur_rtde boundary (no robot): calls, rates,
interpolation, faults, reconnect, watchdog, read-only (dry run), the install hint.

Most tests drive ``servo_tick`` directly with an injected clock (deterministic); the
thread tests run the real 500 Hz thread for a fraction of a second and assert counts
with wide tolerances only.
"""

from __future__ import annotations

import builtins
import time

import numpy as np
import pytest

from dexteleop.errors import ConfigError
from dexteleop.robots.drivers.arm_driver import ArmFault
from dexteleop.robots.drivers.fake_rtde import FakeURController, fake_interfaces
from dexteleop.robots.drivers.ur_rtde_arm_driver import (
    HardwareError,
    URRtdeArmConfig,
    URRtdeArmDriver,
    default_rtde_interfaces,
)


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def _driver(robot: FakeURController, clock: Clock, **cfg) -> URRtdeArmDriver:
    d = URRtdeArmDriver(
        "left_arm",
        URRtdeArmConfig(host="10.0.0.1", **cfg),
        1 / 30,
        interfaces=fake_interfaces(robot, realtime=False),
        clock=clock,
    )
    # Open the fakes without the thread: the tests tick the servo loop themselves.
    d.control, d.receive = d._interfaces(d.config.host, False)
    d.interp.reset(d._actual_q())
    return d


def _ticks(d: URRtdeArmDriver, clock: Clock, n: int) -> None:
    for _ in range(n):
        d.servo_tick()
        clock.t += d.servo_dt


def test_servoj_streams_interpolated_targets_with_bounds() -> None:
    robot, clock = FakeURController(), Clock()
    d = _driver(robot, clock, max_velocity=1.0, max_acceleration=4.0)
    target = np.array([0.3, -0.2, 0.1, 0.0, 0.05, -0.1])
    for _ in range(30):  # 1 s of 30 Hz targets, each one tick of 1/30 s apart
        d.send_joint_targets(target)
        _ticks(d, clock, 16)
    args = robot.args("servoJ")
    assert len(args) == 30 * 16
    q = np.array([a[0] for a in args])
    _, speed, acc, dt, lookahead, gain = args[0]
    assert (speed, acc, dt, lookahead, gain) == (0.0, 0.0, 0.002, 0.1, 300.0)
    v = np.diff(q, axis=0) / 0.002
    assert np.abs(v).max() <= 1.0 + 1e-9
    assert np.abs(np.diff(v, axis=0) / 0.002).max() <= 4.0 + 1e-6
    np.testing.assert_allclose(q[-1], target, atol=1e-6)  # arrived
    assert np.all(np.abs(q) <= np.abs(target) + 1e-5)  # never beyond it (to 10 µrad)


def test_watchdog_holds_then_stops_and_restarts_from_measured_joints() -> None:
    robot, clock = FakeURController(), Clock()
    d = _driver(robot, clock, hold_after_s=0.1, stop_after_s=0.3)
    d.send_joint_targets(np.full(6, 0.5))
    _ticks(d, clock, 40)  # 0.08 s: still moving towards the target
    assert d.stats.holds == 0
    _ticks(d, clock, 20)  # past 0.1 s without a target: hold
    assert d.stats.holds == 1
    held = robot.q.copy()
    assert np.all(held < 0.5)  # stopped short of the stale target
    _ticks(d, clock, 100)  # past 0.3 s: servoStop + stopJ, no more servoJ
    assert d.stats.watchdog_stops == 1
    names = robot.names()
    i_stop = names.index("servoStop")
    assert names[i_stop + 1] == "stopJ"
    assert "servoJ" not in names[i_stop:]
    assert not d.status().servoing
    # The braking phase stayed near where the hold began (bounded deceleration).
    assert np.abs(robot.q - held).max() < 0.05
    n = robot.count("servoJ")
    d.send_joint_targets(robot.q + 0.01)
    _ticks(d, clock, 5)
    assert robot.count("servoJ") == n + 5 and d.status().servoing


def test_protective_stop_is_reported_and_nothing_is_sent_until_cleared() -> None:
    robot, clock = FakeURController(), Clock()
    d = _driver(robot, clock)
    d.send_joint_targets(np.full(6, 0.2))
    _ticks(d, clock, 10)
    robot.protective_stop()
    n = robot.count("servoJ")
    for _ in range(10):
        d.send_joint_targets(np.full(6, 0.2))
        _ticks(d, clock, 16)
    assert robot.count("servoJ") == n
    st = d.status()
    assert st.fault is ArmFault.PROTECTIVE_STOP and "protective" in st.detail
    robot.clear_stop()
    _ticks(d, clock, 1)
    assert robot.count("reuploadScript") == 1  # the controller ended the script
    assert d.status().ok
    q_at_stop = robot.q.copy()
    d.send_joint_targets(np.full(6, 0.2))
    _ticks(d, clock, 1)
    # Restarted from the measured joints: the first command is one bounded step away.
    first = np.array(robot.args("servoJ")[-1][0])
    assert np.abs(first - q_at_stop).max() <= 1.0 * 0.002 + 1e-9


def test_emergency_stop_is_reported() -> None:
    robot, clock = FakeURController(), Clock()
    d = _driver(robot, clock)
    robot.emergency_stop()
    _ticks(d, clock, 2)
    assert d.status().fault is ArmFault.EMERGENCY_STOP


def test_lost_link_reconnects_at_the_configured_interval() -> None:
    robot, clock = FakeURController(), Clock()
    d = _driver(robot, clock, reconnect_interval_s=0.1)
    d.send_joint_targets(np.full(6, 0.1))
    _ticks(d, clock, 5)
    robot.link_up = False
    robot.reconnect_succeeds = False
    _ticks(d, clock, 150)  # 0.3 s down
    assert d.status().fault is ArmFault.LINK_LOST
    assert 3 <= d.stats.reconnect_attempts <= 4
    n = robot.count("servoJ")
    robot.reconnect_succeeds = True
    _ticks(d, clock, 60)
    assert d.stats.reconnects == 1 and d.status().ok
    assert robot.count("servoJ") == n  # no command until a fresh target arrives
    d.send_joint_targets(np.full(6, 0.1))
    _ticks(d, clock, 3)
    assert robot.count("servoJ") == n + 3


def test_targets_are_validated() -> None:
    d = _driver(FakeURController(), Clock())
    with pytest.raises(ValueError, match="6 finite angles"):
        d.send_joint_targets([0.0] * 5)
    with pytest.raises(ValueError, match="6 finite angles"):
        d.send_joint_targets([0.0, 0.0, np.nan, 0.0, 0.0, 0.0])


def test_config_is_validated() -> None:
    with pytest.raises(ConfigError, match=r"left\.lookahead_time=0\.5"):
        URRtdeArmConfig(host="x", lookahead_time=0.5).validate("left")
    with pytest.raises(ConfigError, match="hold_after_s"):
        URRtdeArmConfig(host="x", hold_after_s=1.0, stop_after_s=0.5).validate("left")


def test_read_only_opens_no_control_interface_and_sends_nothing() -> None:
    robot = FakeURController()
    d = URRtdeArmDriver(
        "left_arm",
        URRtdeArmConfig(host="h"),
        1 / 30,
        interfaces=fake_interfaces(robot),
        read_only=True,
    )
    d.connect()
    d.send_joint_targets(np.ones(6))
    d.disconnect()
    assert robot.args("open") == [("h", True)]
    assert not {"servoJ", "servoStop", "stopJ"} & set(robot.names())


def test_missing_ur_rtde_gives_the_install_hint(monkeypatch) -> None:
    real_import = builtins.__import__

    def no_rtde(name, *args, **kwargs):
        if name.startswith("rtde_"):
            raise ImportError(f"No module named {name!r}")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_rtde)
    with pytest.raises(HardwareError, match=r"pip install 'dexteleop\[real\]'"):
        default_rtde_interfaces("192.168.1.10", read_only=False)


def test_servo_thread_runs_near_500_hz_and_stops_the_arm_on_disconnect() -> None:
    robot = FakeURController()
    d = URRtdeArmDriver(
        "left_arm", URRtdeArmConfig(host="h"), 1 / 30, interfaces=fake_interfaces(robot)
    )
    d.connect()
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < 0.2:
        d.send_joint_targets(np.full(6, 0.05))
        time.sleep(1 / 30)
    d.disconnect()
    elapsed = time.perf_counter() - t0
    n = robot.count("servoJ")
    # Rate: wide bounds (shared CI machines), never more than the controller rate.
    assert 0.1 * 500 * elapsed <= n <= 500 * elapsed + 5
    names = robot.names()
    tail = names[names.index("servoStop") :]
    assert tail[:2] == ["servoStop", "stopJ"] and "stopScript" in tail
    assert "servoJ" not in tail


def test_a_stalled_control_loop_stops_the_arm_without_disconnect() -> None:
    robot = FakeURController()
    d = URRtdeArmDriver(
        "left_arm",
        URRtdeArmConfig(host="h", hold_after_s=0.02, stop_after_s=0.05),
        1 / 30,
        interfaces=fake_interfaces(robot),
    )
    d.connect()
    try:
        d.send_joint_targets(np.full(6, 0.05))
        deadline = time.perf_counter() + 2.0
        while d.stats.watchdog_stops == 0 and time.perf_counter() < deadline:
            time.sleep(0.01)
        assert d.stats.watchdog_stops == 1
        assert robot.count("stopJ") == 1
    finally:
        d.disconnect()


def test_controller_watchdog_is_set_and_fed_while_idle() -> None:
    robot, clock = FakeURController(), Clock()
    d = _driver(robot, clock)
    _ticks(d, clock, 10)  # idle: no target yet
    assert robot.count("kickWatchdog") == 10 and robot.count("servoJ") == 0
    d.send_joint_targets(np.full(6, 0.01))
    _ticks(d, clock, 10)  # servoing: servoJ feeds the watchdog
    assert robot.count("kickWatchdog") == 10 and robot.count("servoJ") == 10
    d2 = URRtdeArmDriver(
        "arm", URRtdeArmConfig(host="h"), 1 / 30, interfaces=fake_interfaces(robot)
    )
    d2.connect()
    d2.disconnect()
    assert robot.args("setWatchdog") == [(10.0,)]
