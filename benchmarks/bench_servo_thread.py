"""Servo thread timing of the UR RTDE arm driver against the faked ur_rtde boundary.

Runs the real driver (its 500 Hz thread, ``initPeriod``/``waitPeriod`` pacing as in the
fake, ``servoJ`` per period) while a 30 Hz loop streams targets, for ``SECONDS`` s, and
measures the period-to-period interval of the servo loop and the interval between
``servoJ`` calls. On hardware the pacing is ur_rtde's own; this measures the Python-side
loop (GIL, interpolation, status reads). Prints JSON and writes
``benchmarks/results/servo_thread.json``.
"""

from __future__ import annotations

import json
import platform
import time
from pathlib import Path

import numpy as np

from dexteleop.robots.drivers.fake_rtde import FakeURController, fake_interfaces
from dexteleop.robots.drivers.ur_rtde_arm_driver import URRtdeArmConfig, URRtdeArmDriver

SECONDS = 5.0


def _stats(dt: np.ndarray) -> dict[str, float]:
    ms = dt * 1e3
    jitter = np.abs(ms - 2.0)
    return {
        "count": int(ms.size),
        "p50_ms": round(float(np.median(ms)), 4),
        "p99_ms": round(float(np.percentile(ms, 99)), 4),
        "max_ms": round(float(ms.max()), 4),
        "jitter_p50_ms": round(float(np.median(jitter)), 4),
        "jitter_p99_ms": round(float(np.percentile(jitter, 99)), 4),
        "over_3ms_fraction": round(float(np.mean(ms > 3.0)), 5),
    }


def main() -> None:
    robot = FakeURController()
    drv = URRtdeArmDriver(
        "arm",
        URRtdeArmConfig(host="fake"),
        1 / 30,
        interfaces=fake_interfaces(robot),
        record_period_starts=True,
    )
    drv.connect()
    t0 = time.perf_counter()
    k = 0
    while time.perf_counter() - t0 < SECONDS:
        k += 1
        drv.send_joint_targets(0.3 * np.sin(2 * np.pi * 0.5 * k / 30) * np.ones(6))
        time.sleep(max(0.0, t0 + k / 30 - time.perf_counter()))
    drv.disconnect()
    periods = np.diff(np.array(drv.stats.period_starts))
    servo = np.diff(np.array(robot.times("servoJ")))
    out = {
        "benchmark": "servo_thread",
        "seconds": SECONDS,
        "servo_rate_hz": 500,
        "target_rate_hz": 30,
        "servo_periods": _stats(periods),
        "servoj_intervals": _stats(servo),
        "servoj_rate_hz": round(float(len(robot.times("servoJ")) / SECONDS), 1),
        "machine": platform.platform(),
        "python": platform.python_version(),
        "note": "fake ur_rtde (in-memory); a loaded shared CPU inflates the tails",
    }
    print(json.dumps(out, indent=2))
    path = Path(__file__).parent / "results" / "servo_thread.json"
    path.write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
