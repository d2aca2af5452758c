"""UR7e arm over RTDE (``ur-rtde``): a 500 Hz servo thread streaming ``servoJ``.

The control loop (30 Hz) hands joint targets to :meth:`URRtdeArmDriver.send_joint_targets`;
the servo thread upsamples them with :class:`ServoInterpolator` (bounded velocity and
acceleration) and streams ``servoJ`` once per controller period (``initPeriod`` /
``waitPeriod``). Every servo period it also reads the robot mode and safety status bits:

- protective stop, emergency stop, safety fault, robot not running: no ``servoJ`` is sent;
  the fault is reported by :meth:`status`; when it clears the interpolator restarts from
  the measured joints (no jump to a stale target);
- lost link: reported, and both interfaces try ``reconnect()`` every
  ``reconnect_interval_s``;
- watchdog: no target for ``hold_after_s`` -> brake to rest at the current position; none
  for ``stop_after_s`` -> ``servoStop`` + ``stopJ`` (the arm stands still, servoing
  off). The next target restarts servoing from the measured joints. So a crashed or
  stalled control loop stops the arms even when nobody calls :meth:`disconnect`; and the
  controller's own RTDE watchdog (``setWatchdog``, fed by ``servoJ`` or ``kickWatchdog``)
  stops them if the whole process dies.

Only this module touches ``rtde_control`` / ``rtde_receive``, imported lazily; tests and
benchmarks pass ``interfaces=`` (see :mod:`dexteleop.robots.drivers.fake_rtde`).
"""

from __future__ import annotations

import contextlib
import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexteleop.errors import ConfigError, HardwareError
from dexteleop.robots.drivers.arm_driver import ArmFault, ArmStatus, as_arm_target
from dexteleop.robots.drivers.servo_interpolator import ServoInterpolator
from dexteleop.robots.drivers.ur_safety_status import classify_arm_state

logger = logging.getLogger(__name__)

INSTALL_HINT = (
    "the real UR backend needs the ur-rtde package: pip install 'dexteleop[real]' "
    "(or pip install 'ur-rtde>=1.6,<2')"
)


@dataclass
class URRtdeArmConfig:
    """One UR7e arm on RTDE.

    Attributes:
        host: controller IP address.
        servo_rate_hz: ``servoJ`` rate [Hz] (500: the e-Series controller period).
        lookahead_time: ``servoJ`` look-ahead [s], in [0.03, 0.2] (larger: smoother, later).
        gain: ``servoJ`` proportional gain, in [100, 2000].
        max_velocity: per-joint speed bound of the interpolation [rad/s].
        max_acceleration: per-joint acceleration bound of the interpolation [rad/s^2].
        hold_after_s: without a new target this long, brake to rest [s].
        stop_after_s: without a new target this long, ``servoStop`` + ``stopJ`` [s].
        stop_deceleration: ``stopJ`` joint deceleration [rad/s^2].
        reconnect_interval_s: time between reconnect attempts after a lost link [s].
        controller_watchdog_hz: the controller-side RTDE watchdog (``setWatchdog``): the
            controller stops the arm when the PC sends nothing for longer than 1/this, which
            also covers a killed process (0: off).
    """

    host: str = ""
    servo_rate_hz: float = 500.0
    lookahead_time: float = 0.1
    gain: float = 300.0
    max_velocity: float = 1.0
    max_acceleration: float = 4.0
    hold_after_s: float = 0.1
    stop_after_s: float = 0.5
    stop_deceleration: float = 2.0
    reconnect_interval_s: float = 1.0
    controller_watchdog_hz: float = 10.0

    def validate(self, name: str) -> None:
        """Raise :class:`ConfigError` naming the first out-of-range field."""
        checks = [
            (10.0 <= self.servo_rate_hz <= 1000.0, "servo_rate_hz", "[10, 1000] Hz"),
            (0.03 <= self.lookahead_time <= 0.2, "lookahead_time", "[0.03, 0.2] s"),
            (100.0 <= self.gain <= 2000.0, "gain", "[100, 2000]"),
            (0.0 < self.max_velocity <= np.pi, "max_velocity", "(0, pi] rad/s"),
            (0.0 < self.max_acceleration <= 40.0, "max_acceleration", "(0, 40] rad/s^2"),
            (0.0 < self.hold_after_s < self.stop_after_s, "hold_after_s", "(0, stop_after_s)"),
            (self.stop_after_s <= 5.0, "stop_after_s", "(hold_after_s, 5] s"),
            (self.stop_deceleration > 0.0, "stop_deceleration", "> 0 rad/s^2"),
            (self.reconnect_interval_s > 0.0, "reconnect_interval_s", "> 0 s"),
            (0.0 <= self.controller_watchdog_hz <= 500.0, "controller_watchdog_hz", "[0, 500] Hz"),
        ]
        for ok, attr, expected in checks:
            if not ok:
                raise ConfigError(f"{name}.{attr}={getattr(self, attr)!r}; expected {expected}")


def default_rtde_interfaces(host: str, read_only: bool) -> tuple[Any | None, Any]:
    """Open (control, receive) interfaces to ``host``; control is None when ``read_only``."""
    try:
        import rtde_control
        import rtde_receive
    except ImportError as exc:
        raise HardwareError(f"{INSTALL_HINT} ({exc})") from None
    try:
        receive = rtde_receive.RTDEReceiveInterface(host)
        control = None if read_only else rtde_control.RTDEControlInterface(host)
    except RuntimeError as exc:
        raise HardwareError(
            f"cannot open RTDE to {host!r}: {exc}; check the network set-up, that the "
            "robot is in remote control and that no other RTDE client holds it"
        ) from None
    return control, receive


@dataclass
class ServoStats:
    """Counters of the servo thread (read them for monitoring and tests)."""

    periods: int = 0
    servo_commands: int = 0
    holds: int = 0
    watchdog_stops: int = 0
    fault_periods: int = 0
    reconnect_attempts: int = 0
    reconnects: int = 0
    errors: int = 0
    period_starts: list[float] = field(default_factory=list)


class URRtdeArmDriver:
    """:class:`ArmDriver` for one UR7e over RTDE with a servo thread.

    Args:
        name: e.g. ``left_arm`` (logs and command records).
        config: RTDE and servo settings.
        control_period: period of :meth:`send_joint_targets` calls [s] (1/fps).
        interfaces: ``(host, read_only) -> (control, receive)``; default opens ur_rtde.
        read_only: open the receive interface only (dry run): nothing is ever commanded.
        clock: monotonic time source [s] for the watchdog (injectable for tests).
        record_period_starts: keep the start time of every servo period (benchmarks).
    """

    def __init__(
        self,
        name: str,
        config: URRtdeArmConfig,
        control_period: float,
        *,
        interfaces: Callable[[str, bool], tuple[Any | None, Any]] = default_rtde_interfaces,
        read_only: bool = False,
        clock: Callable[[], float] = time.monotonic,
        record_period_starts: bool = False,
    ) -> None:
        config.validate(name)
        self.name = name
        self.config = config
        self.read_only = read_only
        self._interfaces = interfaces
        self._clock = clock
        self._record_starts = record_period_starts
        self.servo_dt = 1.0 / config.servo_rate_hz
        self.interp = ServoInterpolator(
            np.full(6, config.max_velocity),
            np.full(6, config.max_acceleration),
            self.servo_dt,
            max(control_period, self.servo_dt),
        )
        self.control: Any | None = None
        self.receive: Any | None = None
        self.stats = ServoStats()
        self._lock = threading.Lock()  # guards the pending target and the rtde interfaces
        self._pending: NDArray[np.float64] | None = None
        self._last_target_t: float | None = None
        self._stop_request = False
        self._running = threading.Event()
        self._thread: threading.Thread | None = None
        self._servoing = False
        self._held = False
        self._fault = ArmFault.OK
        self._fault_detail = ""
        self._next_reconnect = 0.0
        self.thread_error: BaseException | None = None

    # -------------------------------------------------------------- lifecycle
    def connect(self) -> None:
        """Open RTDE, start at the measured joints and start the servo thread."""
        if self.receive is not None:
            raise HardwareError(f"{self.name} is already connected")
        self.control, self.receive = self._interfaces(self.config.host, self.read_only)
        if not self.receive.isConnected():
            raise HardwareError(
                f"{self.name}: RTDE receive interface to {self.config.host!r} is down"
            )
        self.interp.reset(self._actual_q())
        if self.control is not None:
            if self.config.controller_watchdog_hz > 0:
                self.control.setWatchdog(self.config.controller_watchdog_hz)
            self._running.set()
            self._thread = threading.Thread(
                target=self._servo_loop, name=f"{self.name}-servo", daemon=True
            )
            self._thread.start()
        logger.info(
            "%s connected to %s (read_only=%s)", self.name, self.config.host, self.read_only
        )

    def disconnect(self) -> None:
        """Stop the servo thread, bring the arm to rest and close both interfaces."""
        if self.receive is None:
            return
        self._running.clear()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        with self._lock:
            if self.control is not None:
                self._stop_motion()
                for call in ("stopScript", "disconnect"):
                    try:
                        getattr(self.control, call)()
                    except Exception as exc:  # the link may already be gone
                        logger.warning("%s: %s failed: %s", self.name, call, exc)
            try:
                self.receive.disconnect()
            except Exception as exc:
                logger.warning("%s: receive disconnect failed: %s", self.name, exc)
        self.control = None
        self.receive = None

    # ---------------------------------------------------------------- commands
    def send_joint_targets(self, q: ArrayLike) -> None:
        """Queue the next control-rate target [rad]; the servo thread interpolates to it."""
        target = as_arm_target(q)
        if self.read_only:
            return
        with self._lock:
            self._pending = target
            self._last_target_t = self._clock()

    def stop(self) -> None:
        """Request a stop: the servo thread sends ``servoStop`` + ``stopJ`` and waits."""
        with self._lock:
            self._stop_request = True
            self._pending = None

    # ------------------------------------------------------------------ reads
    def joint_positions(self) -> NDArray[np.float64]:
        """Measured joints (6,) [rad] from the receive interface."""
        with self._lock:
            return self._actual_q()

    def status(self) -> ArmStatus:
        """Mode, safety bits and link state now (read from the receive interface)."""
        if self.receive is None:
            return ArmStatus(ArmFault.LINK_LOST, -1, 0, False, False, "not connected")
        with self._lock:
            connected, mode, bits = self._read_state()
        fault, detail = classify_arm_state(connected, mode, bits)
        if self.thread_error is not None:
            fault = ArmFault.LINK_LOST
            detail = f"servo thread died: {self.thread_error!r}"
        return ArmStatus(fault, mode, bits, connected, self._servoing, detail)

    # ------------------------------------------------------------- servo loop
    def _servo_loop(self) -> None:
        try:
            while self._running.is_set():
                control = self.control
                t_start = control.initPeriod()
                self.servo_tick()
                control.waitPeriod(t_start)
        except BaseException as exc:  # a dying servo thread must leave the arm stopped
            self.thread_error = exc
            logger.exception("%s servo thread died", self.name)
            with self._lock:
                self._stop_motion()

    def servo_tick(self) -> None:
        """One servo period: status, reconnect, watchdog, interpolation, ``servoJ``.

        Called by the servo thread; tests call it directly with a fake clock.
        """
        now = self._clock()
        self.stats.periods += 1
        if self._record_starts:
            self.stats.period_starts.append(time.perf_counter())
        with self._lock:
            connected, mode, bits = self._read_state()
            fault, detail = classify_arm_state(connected, mode, bits)
            if fault is ArmFault.LINK_LOST:
                self._on_fault(fault, detail)
                self._try_reconnect(now)
                return
            if fault is not ArmFault.OK:
                self._on_fault(fault, detail)
                return
            if self._fault is not ArmFault.OK:
                self._recover()
            if self._stop_request:
                self._stop_request = False
                self._stop_motion()
                self._kick()
                return
            pending, self._pending = self._pending, None
            if pending is not None:
                if not self._servoing:
                    # (Re)start from where the arm is, not from a stale interpolator state.
                    self.interp.reset(self._actual_q())
                self.interp.set_target(pending)
                self._held = False
            if not self._servoing and pending is None:
                self._kick()
                return
            age = now - (self._last_target_t if self._last_target_t is not None else now)
            if age > self.config.stop_after_s:
                logger.warning("%s: no target for %.3f s; stopping the arm", self.name, age)
                self._stop_motion()
                # Counted once the stop is sent, so a reader who sees it sees the stop too.
                self.stats.watchdog_stops += 1
                self._kick()
                return
            if age > self.config.hold_after_s and not self._held:
                self.stats.holds += 1
                self.interp.hold()
                self._held = True
            q = self.interp.step()
            c = self.config
            try:
                self.control.servoJ(q.tolist(), 0.0, 0.0, self.servo_dt, c.lookahead_time, c.gain)
            except RuntimeError as exc:
                self.stats.errors += 1
                self._on_fault(ArmFault.LINK_LOST, f"servoJ failed: {exc}")
                return
            self.stats.servo_commands += 1
            self._servoing = True

    # -------------------------------------------------------------- internals
    def _actual_q(self) -> NDArray[np.float64]:
        q = np.asarray(self.receive.getActualQ(), dtype=float)
        if q.shape != (6,):
            raise HardwareError(f"{self.name}: getActualQ returned {q!r}; expected 6 angles")
        return q

    def _read_state(self) -> tuple[bool, int, int]:
        try:
            connected = bool(self.receive.isConnected()) and (
                self.control is None or bool(self.control.isConnected())
            )
            if not connected:
                return False, 0, 0
            return True, int(self.receive.getRobotMode()), int(self.receive.getSafetyStatusBits())
        except RuntimeError:
            return False, 0, 0

    def _kick(self) -> None:
        """Keep the controller watchdog fed while idle (servoJ feeds it while servoing)."""
        if self.config.controller_watchdog_hz > 0:
            self.control.kickWatchdog()

    def _on_fault(self, fault: ArmFault, detail: str) -> None:
        self.stats.fault_periods += 1
        if fault is not self._fault:
            logger.error("%s: %s", self.name, detail)
        self._fault, self._fault_detail = fault, detail
        self._servoing = False
        self._pending = None

    def _recover(self) -> None:
        logger.warning("%s: %s cleared; waiting for a new target", self.name, self._fault.value)
        self._fault, self._fault_detail = ArmFault.OK, ""
        # After a protective or emergency stop the controller ends the RTDE script.
        if self.control is not None and not self.control.isProgramRunning():
            self.control.reuploadScript()
        self.interp.reset(self._actual_q())
        self._last_target_t = None

    def _try_reconnect(self, now: float) -> None:
        if now < self._next_reconnect:
            return
        self._next_reconnect = now + self.config.reconnect_interval_s
        self.stats.reconnect_attempts += 1
        try:
            ok = bool(self.receive.reconnect())
            if self.control is not None and not self.control.isConnected():
                ok = bool(self.control.reconnect()) and ok
        except RuntimeError as exc:
            logger.warning("%s: reconnect failed: %s", self.name, exc)
            return
        if ok:
            self.stats.reconnects += 1
            logger.warning("%s: RTDE link restored", self.name)

    def _stop_motion(self) -> None:
        """servoStop + stopJ (best effort: the link may be gone). Caller holds the lock."""
        was = self._servoing
        self._servoing = False
        self._pending = None
        if self.control is None:
            return
        try:
            self.control.servoStop()
            self.control.stopJ(self.config.stop_deceleration)
        except Exception as exc:
            logger.error("%s: stopping failed: %s", self.name, exc)
        if was:
            logger.info("%s stopped", self.name)
        with contextlib.suppress(Exception):  # the link may be gone; reset on reconnect
            self.interp.reset(self._actual_q())
