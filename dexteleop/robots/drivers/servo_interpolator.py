"""Upsample control-rate joint targets to the servo rate with bounded velocity and acceleration.

Pure math (no I/O, no clock): the servo thread of an arm driver calls :meth:`step` once per
servo period. Each new target starts a linear reference from where the reference is now to
the target, spread over one control period; a per-joint tracker follows that reference with
``|v| <= v_max`` and ``|dv/dt| <= a_max``, braking so that it stops at a held target
without overshoot.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


class ServoInterpolator:
    """Bounded velocity/acceleration interpolation of joint targets.

    Args:
        max_velocity: per-joint speed bound [rad/s], shape (n,).
        max_acceleration: per-joint acceleration bound [rad/s^2], shape (n,).
        servo_dt: servo period [s] (0.002 for the UR e-Series 500 Hz controller).
        target_period: expected period of new targets [s] (1/30 for the 30 Hz control loop).
    """

    def __init__(
        self,
        max_velocity: ArrayLike,
        max_acceleration: ArrayLike,
        servo_dt: float,
        target_period: float,
    ) -> None:
        self.v_max = np.asarray(max_velocity, dtype=float).copy()
        self.a_max = np.asarray(max_acceleration, dtype=float).copy()
        if self.v_max.shape != self.a_max.shape or self.v_max.ndim != 1:
            raise ValueError(
                f"max_velocity {self.v_max.shape} and max_acceleration {self.a_max.shape} "
                "must be equal 1-D shapes"
            )
        if np.any(self.v_max <= 0) or np.any(self.a_max <= 0):
            raise ValueError("max_velocity and max_acceleration must be > 0")
        if servo_dt <= 0 or target_period < servo_dt:
            raise ValueError(
                f"servo_dt={servo_dt} s and target_period={target_period} s; expected "
                "0 < servo_dt <= target_period"
            )
        self.dt = float(servo_dt)
        self.period = float(target_period)
        n = self.v_max.size
        self.position = np.zeros(n)
        self.velocity = np.zeros(n)
        self._seg_start = np.zeros(n)
        self._seg_end = np.zeros(n)
        self._seg_t = 0.0

    def reset(self, q: ArrayLike) -> None:
        """Start at rest at ``q`` [rad] (e.g. the measured joints), holding ``q``."""
        q = np.asarray(q, dtype=float)
        if q.shape != self.position.shape:
            raise ValueError(f"q has shape {q.shape}; expected {self.position.shape}")
        self.position[:] = q
        self.velocity[:] = 0.0
        self._seg_start[:] = q
        self._seg_end[:] = q
        self._seg_t = self.period

    @property
    def target(self) -> NDArray[np.float64]:
        """The latest target [rad]."""
        return self._seg_end.copy()

    def reference(self) -> NDArray[np.float64]:
        """The linear reference now [rad] (between the previous and the latest target)."""
        s = min(self._seg_t / self.period, 1.0)
        return self._seg_start + s * (self._seg_end - self._seg_start)

    def set_target(self, q: ArrayLike) -> None:
        """A new control-rate target [rad]; the reference moves to it over one period."""
        q = np.asarray(q, dtype=float)
        if q.shape != self.position.shape:
            raise ValueError(f"target has shape {q.shape}; expected {self.position.shape}")
        self._seg_start = self.reference()
        self._seg_end = q.copy()
        self._seg_t = 0.0

    def hold(self) -> None:
        """Make the current position the target: the tracker brakes to rest."""
        self._seg_start = self.position.copy()
        self._seg_end = self.position.copy()
        self._seg_t = self.period

    def step(self) -> NDArray[np.float64]:
        """Advance one servo period; returns the servo command [rad]."""
        self._seg_t = min(self._seg_t + self.dt, self.period)
        error = self.reference() - self.position
        dist = np.abs(error)
        # Largest speed from which the joint still stops at the reference when it brakes
        # by a_max*dt per period (the discrete form of sqrt(2 a d): d = v^2/2a + v dt/2),
        # and the speed that reaches it within this period: never faster, nor v_max.
        a, dt = self.a_max, self.dt
        v_stop = a * (np.sqrt(0.25 * dt * dt + 2.0 * dist / a) - 0.5 * dt)
        v_des = np.sign(error) * np.minimum(self.v_max, np.minimum(v_stop, dist / dt))
        dv = np.clip(v_des - self.velocity, -self.a_max * self.dt, self.a_max * self.dt)
        self.velocity = self.velocity + dv
        self.position = self.position + self.velocity * self.dt
        return self.position.copy()

    @property
    def at_rest(self) -> bool:
        """At the latest target with zero velocity (to 1e-9 rad)."""
        return bool(
            np.all(np.abs(self._seg_end - self.position) < 1e-9)
            and np.all(np.abs(self.velocity) < 1e-9)
        )
