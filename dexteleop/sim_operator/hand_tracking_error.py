"""Headset hand-tracking error on the operator's skeleton, derived from published figures.

Pure math. A camera-based hand tracker fits a skeleton with the operator's fixed bone
lengths to the images, so its errors are errors of that fit: the hand's pose (palm
position, hand orientation) and the finger joint angles. A fit pulls the skeleton towards
the fingertips it sees, so the joint angles are much further off than the tips: most of
each finger's angle error moves its intermediate joints and leaves its tip in place (the
*null space* of the finger's tip Jacobian). Every part has a slow component, a bias that
drifts smoothly over seconds (two cascaded first-order filters of white noise), and a fast
one, frame-to-frame jitter far below the accuracy.

The published figures the model reproduces (``tests/sim_operator/test_hand_tracking_error.py``
checks its statistics against them):

- Quest 2 hand tracking against motion capture: fingertip position error 1.1 cm on
  average, finger joint-angle error 9.6 deg, delay 45 ms (Abdlkarim et al., "A
  methodological framework to assess the accuracy of virtual reality hand-tracking
  systems: a case study with the Meta Quest 2", Behavior Research Methods 56:1052-1063,
  2024).
- Optical hand tracker palm-position error 5.2-5.3 mm with a positional variability of
  0.4-0.8 mm (Leap Motion Controller 2 on a robot-moved hand, Sensors 25(24):7473, 2025):
  the palm figure and the jitter. No Quest palm figure is published.

Where no figure exists the model says so and exposes the choice:

- ``own_finger_share``: how much of a fingertip's error (beyond the palm's) belongs to its
  own finger rather than to the whole hand's orientation. Two touching fingertips share
  the palm and hand-orientation parts, so this sets their *relative* error, which a pinch
  depends on; no study reports it. The default, 0.5, is the middle of the range (fixed
  before any task ran with it); ``studies/operator_model/`` shows the yields over 0-1.
- ``time_constant_s``: how long the slow part lasts. The Quest study fits its positional
  error with a lens-distortion model (a smooth function of where the hand is), so the
  error changes as the hand moves through the view, over seconds; 2 s is an assumption.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from dexteleop.errors import ConfigError
from dexteleop.sim_operator.human_hand_model import NUM_HAND_ANGLES, GraspParams, HumanHandModel
from dexteleop.spatial import axis_angle_matrix

# Mean norm of a 3D isotropic Gaussian per unit standard deviation per axis: sqrt(8 / pi).
MEAN_NORM_PER_SIGMA = float(np.sqrt(8.0 / np.pi))
# Mean absolute value of a 1D Gaussian per unit standard deviation: sqrt(2 / pi).
MEAN_ABS_PER_SIGMA = float(np.sqrt(2.0 / np.pi))
# The angles of each chain in :meth:`HumanHandModel.joint_angles` order (thumb, 4 fingers).
CHAINS: tuple[slice, ...] = tuple(slice(4 * k, 4 * k + 4) for k in range(5))
# Flexion joints, the "finger joint angles" of the figure: thumb MCP and IP, and each
# finger's MCP, PIP and DIP (its spread and the thumb's CMC and opposition are not
# flexions between two bones).
FLEXION_ANGLES: tuple[int, ...] = (2, 3) + tuple(4 * k + j for k in range(1, 5) for j in (1, 2, 3))
# Hand shapes the error budget is averaged over: open to closed power, sphere and pinch grasps.
_BUDGET_SHAPES = tuple(
    GraspParams(p, c, pinch, sphere)
    for p in (0.0, 0.5, 1.0)
    for c in (0.0, 0.3, 0.6, 0.9)
    for pinch, sphere in ((0.0, 0.0), (0.0, 1.0), (1.0, 0.0))
)
_FD_STEP = 1e-5  # rad, finite-difference step of the tip Jacobians


@dataclass(frozen=True)
class TrackingErrorFigures:
    """The published figures (and the two choices) the tracking error is built from.

    Attributes:
        fingertip_error_m: mean fingertip position error, world [m] (Quest 2: 0.011).
        joint_angle_error_rad: mean absolute finger flexion-angle error [rad] (Quest 2:
            9.6 deg).
        palm_error_m: mean palm position error [m] (optical tracker: 5.2 mm).
        jitter_m: frame-to-frame positional variability per axis [m] (0.4-0.8 mm).
        own_finger_share: share of the fingertip error variance beyond the palm's that is
            the finger's own (0: all from the hand's orientation, shared by touching tips;
            1: all from the finger's joints). No published figure (module docstring).
        time_constant_s: correlation time of the slow part [s] (an assumption, module
            docstring).
    """

    fingertip_error_m: float = 0.011
    joint_angle_error_rad: float = float(np.radians(9.6))
    palm_error_m: float = 0.0052
    jitter_m: float = 0.0006
    own_finger_share: float = 0.5
    time_constant_s: float = 2.0

    def __post_init__(self) -> None:
        for name in ("fingertip_error_m", "joint_angle_error_rad", "palm_error_m", "jitter_m"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0.0):
                raise ConfigError(f"{name} is {v!r}; expected a number >= 0")
        if not 0.0 <= self.own_finger_share <= 1.0:
            raise ConfigError(f"own_finger_share is {self.own_finger_share!r}; expected [0, 1]")
        if not self.time_constant_s > 0.0:
            raise ConfigError(f"time_constant_s is {self.time_constant_s!r}; expected > 0 s")
        if self.palm_error_m > self.fingertip_error_m:
            raise ConfigError(
                f"palm_error_m={self.palm_error_m!r} exceeds fingertip_error_m="
                f"{self.fingertip_error_m!r}; the fingertips carry the palm's error and more"
            )

    def scaled(self, k: float) -> TrackingErrorFigures:
        """Every error multiplied by ``k`` (0: a perfect tracker)."""
        return TrackingErrorFigures(
            self.fingertip_error_m * k,
            self.joint_angle_error_rad * k,
            self.palm_error_m * k,
            self.jitter_m * k,
            self.own_finger_share,
            self.time_constant_s,
        )


class TrackingErrorParams(NamedTuple):
    """Standard deviations of the slow errors that reproduce the figures.

    Attributes:
        palm_m: palm (wrist) position error per axis [m].
        rotation_rad: hand orientation error per axis [rad].
        joint_rad: per joint angle error before the fit pulls it towards the tips [rad].
        tip_fit: the share of each finger's angle error the fit removes from its tip's
            direction (1: the tips are untouched by the angle errors).
    """

    palm_m: float
    rotation_rad: float
    joint_rad: float
    tip_fit: float


def finger_tip_jacobians(model: HumanHandModel, angles: NDArray[np.float64]) -> list[NDArray]:
    """Per chain (thumb, index .. little) the (3, 4) Jacobian of its tip [m/rad], wrist frame."""
    out = []
    for k, chain in enumerate(CHAINS):
        a = np.array(angles[chain], dtype=float)
        tip = model.chain_tip(k, a)
        J = np.empty((3, 4))
        for j in range(4):
            a[j] += _FD_STEP
            J[:, j] = (model.chain_tip(k, a) - tip) / _FD_STEP
            a[j] -= _FD_STEP
        out.append(J)
    return out


def tip_projectors(jacobians: list[NDArray]) -> list[NDArray]:
    """Per chain the (4, 4) orthogonal projector onto the row space of its tip Jacobian."""
    return [np.linalg.pinv(J) @ J for J in jacobians]


@cache
def _budget_geometry() -> tuple[float, float, float]:
    """Averages over the budget shapes (average hand): palm-to-tip distance squared [m^2],
    trace of J J^T per chain [m^2] and the projector's diagonal over the flexion joints."""
    model = HumanHandModel()
    lever, gain, diag = [], [], []
    for g in _BUDGET_SHAPES:
        a = model.joint_angles(g)
        P = model.pose_from_angles(a)[0]
        lever.extend(np.sum((P[[5, 10, 15, 20, 25]] - P[0]) ** 2, axis=1))
        Js = finger_tip_jacobians(model, a)
        gain.extend(float(np.trace(J @ J.T)) for J in Js)
        full = np.zeros(NUM_HAND_ANGLES)
        for chain, Pr in zip(CHAINS, tip_projectors(Js), strict=True):
            full[chain] = np.diag(Pr)
        diag.extend(full[list(FLEXION_ANGLES)])
    return float(np.mean(lever)), float(np.mean(gain)), float(np.mean(diag))


def derive_params(figures: TrackingErrorFigures) -> TrackingErrorParams:
    """The slow-error standard deviations that reproduce ``figures`` (closed form).

    The fingertip error's mean square is split into the palm's, the hand orientation's
    (``E|w x r|^2 = 2 s_r^2 |r|^2`` over a palm-to-tip lever ``r``) and the finger's own
    (``(1 - tip_fit)^2 s_j^2 tr(J J^T)``); the flexion angles' mean square,
    ``s_j^2 (1 - (1 - (1 - tip_fit)^2) p)`` with ``p`` the projector's mean diagonal, gives the
    second equation for ``s_j`` and ``tip_fit``.
    """
    f = figures
    palm = f.palm_error_m / MEAN_NORM_PER_SIGMA
    tip_ms = 3.0 * (f.fingertip_error_m / MEAN_NORM_PER_SIGMA) ** 2
    rest = max(tip_ms - 3.0 * palm**2, 0.0)
    if f.fingertip_error_m == 0.0 or f.joint_angle_error_rad == 0.0:
        return TrackingErrorParams(palm, 0.0, 0.0, 1.0)
    lever, gain, p = _budget_geometry()
    rotation = float(np.sqrt((1.0 - f.own_finger_share) * rest / (2.0 * lever)))
    own = f.own_finger_share * rest
    angle_ms = (f.joint_angle_error_rad / MEAN_ABS_PER_SIGMA) ** 2
    # beta = (1 - tip_fit)^2 from the two equations; beta <= 1 needs angle errors large
    # enough to explain the finger's own tip error.
    beta = own * (1.0 - p) / (gain * angle_ms - own * p)
    if not 0.0 <= beta <= 1.0:
        raise ConfigError(
            f"joint_angle_error_rad={f.joint_angle_error_rad!r} cannot produce the fingertip "
            f"error left for the fingers ({np.sqrt(own) * 1e3:.1f} mm RMS); expected larger "
            "angle errors or a smaller own_finger_share"
        )
    joint = float(np.sqrt(angle_ms / (1.0 - (1.0 - beta) * p)))
    return TrackingErrorParams(palm, rotation, joint, float(1.0 - np.sqrt(beta)))


class TrackedHand(NamedTuple):
    """One sample of the tracker's estimate of one hand (wrist frame unless stated).

    Attributes:
        angles: (20,) estimated joint angles [rad].
        palm_offset: (3,) wrist position error [m].
        rotation: (3,) hand orientation error, rotation vector [rad].
        jitter: (26, 3) white positional jitter per joint [m].
    """

    angles: NDArray[np.float64]
    palm_offset: NDArray[np.float64]
    rotation: NDArray[np.float64]
    jitter: NDArray[np.float64]


def tracked_joint_positions(
    model: HumanHandModel,
    tracked: TrackedHand,
    side: str,
    wrist_rotation: NDArray[np.float64],
    wrist_position: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The tracker's estimate of the 26 OpenXR joints, world frame.

    Args:
        model: the operator's skeleton.
        tracked: one sample of :meth:`HandTrackingError.step`.
        side: ``"left"`` or ``"right"``.
        wrist_rotation: (3, 3) true wrist orientation, world from wrist.
        wrist_position: (3,) true wrist position [m].

    Returns:
        ``(positions (26, 3) [m], estimated wrist rotation (3, 3), joint quaternions
        (26, 4) wxyz in the wrist frame, joint radii (26,) [m])``.
    """
    P, Q, radii = model.pose_from_angles(tracked.angles, side)
    angle = float(np.linalg.norm(tracked.rotation))
    R_err = axis_angle_matrix(tracked.rotation, angle) if angle > 1e-12 else np.eye(3)
    R = R_err @ wrist_rotation
    # The orientation error turns the hand about its palm (the centre of the fit), so the
    # palm's error is the position error alone.
    palm = P[0] @ wrist_rotation.T + wrist_position
    pos = (P - P[0]) @ R.T + palm + tracked.palm_offset + tracked.jitter
    return pos, R, Q, radii


class HandTrackingError:
    """The tracker's error on one hand, sample by sample (deterministic from ``rng``).

    Args:
        figures: what the error reproduces.
        model: the operator's skeleton (its bone lengths are the tracker's).
        rate_hz: tracking rate [Hz].
        rng: the random generator (consumed in a fixed order per sample).
    """

    def __init__(
        self,
        figures: TrackingErrorFigures,
        model: HumanHandModel,
        rate_hz: float,
        rng: np.random.Generator,
    ) -> None:
        self.figures = figures
        self.params = derive_params(figures)
        self.model = model
        # Two cascaded first-order stages of half the time constant each: a smooth drift
        # (a first-order process alone would move the slow error by sigma * sqrt(2 / (rate
        # * tau)) per sample, several times the tracker's measured frame-to-frame
        # variability).
        self._a = float(np.exp(-2.0 / (rate_hz * figures.time_constant_s)))
        self._rng = rng
        p = self.params
        self._sigmas = (p.palm_m, p.rotation_rad, p.joint_rad)
        self._last_angles: NDArray[np.float64] | None = None
        self._last_projectors: list[NDArray] = []
        shapes = (3, 3, NUM_HAND_ANGLES)
        self._drive = [np.zeros(n) for n in shapes]
        self._slow = [np.zeros(n) for n in shapes]
        # Stationary start, so the bias is there from the first sample: the cascade's
        # stationary law has var(drive) = 1, cov(drive, slow) = 1 / (1 + a) and
        # var(slow) = (1 + a^2) / (1 + a)^2.
        a = self._a
        for d, x in zip(self._drive, self._slow, strict=True):
            d[:] = rng.standard_normal(d.shape)
            x[:] = d / (1.0 + a) + a / (1.0 + a) * rng.standard_normal(x.shape)

    def _advance(self) -> list[NDArray]:
        """One sample of the smooth drifts, unit variance (scaled by their sigmas by the caller)."""
        a = self._a
        # Stationary variance of the second stage is (1 + a^2) / (1 + a)^2 of the first's.
        norm = (1.0 + a) / np.sqrt(1.0 + a * a)
        out = []
        for d, x in zip(self._drive, self._slow, strict=True):
            d *= a
            d += np.sqrt(1.0 - a * a) * self._rng.standard_normal(d.shape)
            x *= a
            x += (1.0 - a) * d
            out.append(norm * x)
        return out

    def _projectors(self, angles: NDArray[np.float64]) -> list[NDArray]:
        # A held grasp repeats its angles sample after sample: reuse the last projectors.
        if self._last_angles is None or not np.array_equal(angles, self._last_angles):
            self._last_angles = np.array(angles, dtype=float)
            self._last_projectors = tip_projectors(finger_tip_jacobians(self.model, angles))
        return self._last_projectors

    def step(self, angles: NDArray[np.float64]) -> TrackedHand:
        """Advance one sample; the tracker's estimate for the true ``angles`` [rad]."""
        p = self.params
        palm, rot, joint = (
            sigma * x for sigma, x in zip(self._sigmas, self._advance(), strict=True)
        )
        jitter = self.figures.jitter_m * self._rng.standard_normal((26, 3))
        err = joint
        if p.tip_fit > 0.0 and p.joint_rad > 0.0:
            # The fit keeps the tips: remove tip_fit of each chain's error along the
            # directions that move its tip.
            projectors = self._projectors(angles)
            for chain, Pr in zip(CHAINS, projectors, strict=True):
                err[chain] -= p.tip_fit * (Pr @ err[chain])
        return TrackedHand(angles + err, palm, rot, jitter)
