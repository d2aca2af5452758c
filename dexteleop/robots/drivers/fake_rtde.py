"""In-memory stand-ins for ``ur_rtde``'s control and receive interfaces (tests, benchmarks).

They implement the methods :class:`URRtdeArmDriver` calls with ur_rtde's signatures,
record every call with its time, and model an ideal arm: the measured joints are the last
``servoJ`` command. Faults (protective stop, emergency stop, lost link) are injected by
setting :class:`FakeURController` fields. This is the hardware boundary faked the way
LeRobot fakes its motor buses; nothing here talks to a robot.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import timedelta
from typing import Any

import numpy as np

from dexteleop.robots.drivers.arm_driver import ROBOT_MODE_RUNNING
from dexteleop.robots.drivers.ur_safety_status import (
    BIT_ESTOP,
    BIT_NORMAL,
    BIT_PROTECTIVE_STOP,
    BIT_ROBOT_ESTOP,
)


@dataclass
class FakeURController:
    """The shared state of one fake UR controller (what both interfaces see).

    Attributes:
        q: measured joints [rad].
        robot_mode: RTDE robot mode (7 running).
        safety_bits: RTDE safety status bits (1 normal).
        link_up: the network link; False makes both interfaces report disconnected.
        reconnect_succeeds: whether ``reconnect()`` restores a dropped link.
        program_running: the RTDE control script runs on the controller.
        calls: (time [s], method, args) of every call made, in order.
    """

    q: np.ndarray = field(default_factory=lambda: np.zeros(6))
    robot_mode: int = ROBOT_MODE_RUNNING
    safety_bits: int = BIT_NORMAL
    link_up: bool = True
    reconnect_succeeds: bool = True
    program_running: bool = True
    period_s: float = 0.002
    calls: list[tuple[float, str, tuple[Any, ...]]] = field(default_factory=list)
    lock: threading.Lock = field(default_factory=threading.Lock)
    clock: Callable[[], float] = time.perf_counter

    def record(self, method: str, *args: Any) -> None:
        with self.lock:
            self.calls.append((self.clock(), method, args))

    def names(self) -> list[str]:
        """Method names called so far, in order."""
        with self.lock:
            return [c[1] for c in self.calls]

    def count(self, method: str) -> int:
        return self.names().count(method)

    def times(self, method: str) -> list[float]:
        with self.lock:
            return [c[0] for c in self.calls if c[1] == method]

    def args(self, method: str) -> list[tuple[Any, ...]]:
        with self.lock:
            return [c[2] for c in self.calls if c[1] == method]

    # Fault injection.
    def protective_stop(self) -> None:
        self.safety_bits = BIT_PROTECTIVE_STOP
        self.program_running = False

    def emergency_stop(self) -> None:
        self.safety_bits = BIT_ROBOT_ESTOP | BIT_ESTOP
        self.program_running = False

    def clear_stop(self) -> None:
        self.safety_bits = BIT_NORMAL


class FakeRTDEControlInterface:
    """``rtde_control.RTDEControlInterface`` over a :class:`FakeURController`."""

    def __init__(self, robot: FakeURController, realtime: bool = True) -> None:
        self.robot = robot
        self.realtime = realtime
        self._connected = True

    def _require_link(self, method: str) -> None:
        if not (self.robot.link_up and self._connected):
            raise RuntimeError(f"{method}: RTDE control interface is not connected")

    def initPeriod(self) -> timedelta:
        return timedelta(seconds=time.perf_counter())

    def waitPeriod(self, t_start: timedelta) -> None:
        if not self.realtime:
            return
        # Like ur_rtde: sleep most of the remaining period, spin the last part.
        end = t_start.total_seconds() + self.robot.period_s
        remaining = end - time.perf_counter()
        if remaining > 3e-4:
            time.sleep(remaining - 3e-4)
        while time.perf_counter() < end:
            pass

    def servoJ(
        self,
        q: list[float],
        speed: float,
        acceleration: float,
        time_s: float,
        lookahead_time: float,
        gain: float,
    ) -> bool:
        self._require_link("servoJ")
        self.robot.record("servoJ", list(q), speed, acceleration, time_s, lookahead_time, gain)
        if self.robot.safety_bits == BIT_NORMAL:
            self.robot.q = np.asarray(q, dtype=float).copy()
        return True

    def servoStop(self, a: float = 10.0) -> bool:
        self.robot.record("servoStop", a)
        return True

    def stopJ(self, a: float = 2.0, asynchronous: bool = False) -> None:
        self.robot.record("stopJ", a, asynchronous)

    def setWatchdog(self, min_frequency: float = 10.0) -> bool:
        self.robot.record("setWatchdog", min_frequency)
        return True

    def kickWatchdog(self) -> bool:
        self.robot.record("kickWatchdog")
        return True

    def stopScript(self) -> None:
        self.robot.record("stopScript")

    def isConnected(self) -> bool:
        return self.robot.link_up and self._connected

    def reconnect(self) -> bool:
        self.robot.record("control.reconnect")
        if self.robot.reconnect_succeeds:
            self.robot.link_up = True
            self._connected = True
        return self.isConnected()

    def isProgramRunning(self) -> bool:
        return self.robot.program_running

    def reuploadScript(self) -> bool:
        self.robot.record("reuploadScript")
        self.robot.program_running = True
        return True

    def disconnect(self) -> None:
        self.robot.record("control.disconnect")
        self._connected = False


class FakeRTDEReceiveInterface:
    """``rtde_receive.RTDEReceiveInterface`` over a :class:`FakeURController`."""

    def __init__(self, robot: FakeURController) -> None:
        self.robot = robot
        self._connected = True

    def _require_link(self) -> None:
        if not (self.robot.link_up and self._connected):
            raise RuntimeError("RTDE receive interface is not connected")

    def getActualQ(self) -> list[float]:
        self._require_link()
        return self.robot.q.tolist()

    def getRobotMode(self) -> int:
        self._require_link()
        return self.robot.robot_mode

    def getSafetyStatusBits(self) -> int:
        self._require_link()
        return self.robot.safety_bits

    def isProtectiveStopped(self) -> bool:
        return bool(self.robot.safety_bits & BIT_PROTECTIVE_STOP)

    def isEmergencyStopped(self) -> bool:
        return bool(self.robot.safety_bits & (BIT_ROBOT_ESTOP | BIT_ESTOP))

    def isConnected(self) -> bool:
        return self.robot.link_up and self._connected

    def reconnect(self) -> bool:
        self.robot.record("receive.reconnect")
        if self.robot.reconnect_succeeds:
            self.robot.link_up = True
            self._connected = True
        return self.isConnected()

    def disconnect(self) -> None:
        self.robot.record("receive.disconnect")
        self._connected = False


def fake_interfaces(
    robots: FakeURController | dict[str, FakeURController], realtime: bool = True
) -> Callable[[str, bool], tuple[FakeRTDEControlInterface | None, FakeRTDEReceiveInterface]]:
    """An ``interfaces=`` factory for :class:`URRtdeArmDriver` opening fakes.

    ``robots``: one controller for every host, or controllers by host address.
    """

    def open_fakes(
        host: str, read_only: bool
    ) -> tuple[FakeRTDEControlInterface | None, FakeRTDEReceiveInterface]:
        robot = robots[host] if isinstance(robots, dict) else robots
        if not robot.link_up:
            raise RuntimeError(f"cannot connect to {host}")
        robot.record("open", host, read_only)
        control = None if read_only else FakeRTDEControlInterface(robot, realtime=realtime)
        return control, FakeRTDEReceiveInterface(robot)

    return open_fakes
