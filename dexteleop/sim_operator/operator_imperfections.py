"""The headset's and the person's imperfections, from published figures (never tuned per task)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from dexteleop.errors import ConfigError
from dexteleop.sim_operator.hand_tracking_error import TrackingErrorFigures

# Fields that describe an error's size (``scaled`` multiplies them; the rest give its shape).
SIZE_FIELDS: tuple[str, ...] = (
    "fingertip_error_m",
    "joint_angle_error_rad",
    "palm_error_m",
    "jitter_m",
    "drop_probability",
    "latency_s",
    "over_closure",
    "visual_delay_s",
    "visual_threshold_rad",
)


@dataclass(frozen=True)
class OperatorImperfections:
    """What makes the scripted operator a person seen by a Quest 3 rather than a script.

    The tracker (see :mod:`~dexteleop.sim_operator.hand_tracking_error` for the sources):

    Attributes:
        fingertip_error_m: mean fingertip position error [m] (Quest 2: 1.1 cm).
        joint_angle_error_rad: mean finger flexion-angle error [rad] (Quest 2: 9.6 deg).
        palm_error_m: mean palm position error [m] (optical tracker: 5.2 mm).
        jitter_m: frame-to-frame jitter per axis [m] (optical tracker: 0.4-0.8 mm).
        own_finger_share: share of a fingertip's error (beyond the palm's) that is its own
            finger's; sets the relative error of touching fingertips (no published figure).
        error_time_constant_s: how long the slow tracking error lasts [s] (an assumption).
        latency_s: delay from the motion to the frame's arrival [s] (Quest 2: 45 ms).
        drop_probability: chance that a sample starts a tracking dropout (no published
            figure; hand tracking loses the hand in occluded grasps).
        drop_mean_frames: mean length of a dropout [samples].

    The person:

    Attributes:
        over_closure: closure added while grasping (no haptic feedback: operators squeeze
            through the object), in closure units (1 = from open to the script's full
            grasp). Calibrated with the residual off (method ``none``) against the paper's
            only measurement of how hard people squeeze without feedback, the no-residual
            thumb force on Ball Assembly (31.6 +- 10.5 N), with
            ``studies/operator_calibration/calibrate_operator.py``.
        visual_delay_s: from a seen error to the first correction [s] (Saunders and Knill,
            Exp Brain Res 162:458-473, 2005: 117 ms for direction, 130-200 ms for distance).
        visual_threshold_rad: smallest seen error corrected, as a visual angle [rad] (0.8 deg,
            Miall, Weir and Stein, J Motor Behavior 25:53-63, 1993).
        correction_rate_hz: bandwidth of the visual corrections [Hz] (0.5: visual feedback
            acts between 0.5 and 1.8 Hz in manual tracking, same source; faster oscillates
            with the loop's delays).
        max_retries: how often a visibly failed grasp is tried again (a person gives up
            after a few tries; no published figure).
    """

    fingertip_error_m: float = 0.011
    joint_angle_error_rad: float = math.radians(9.6)
    palm_error_m: float = 0.0052
    jitter_m: float = 0.0006
    own_finger_share: float = 0.5
    error_time_constant_s: float = 2.0
    latency_s: float = 0.045
    drop_probability: float = 0.02
    drop_mean_frames: float = 3.0
    over_closure: float = 4.0
    visual_delay_s: float = 0.15
    visual_threshold_rad: float = math.radians(0.8)
    correction_rate_hz: float = 0.5
    max_retries: int = 2

    def __post_init__(self) -> None:
        for name in (*SIZE_FIELDS, "correction_rate_hz"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0.0):
                raise ConfigError(f"{name} is {v!r}; expected a finite number >= 0")
        if not 0.0 <= self.drop_probability < 1.0:
            raise ConfigError(f"drop_probability is {self.drop_probability!r}; expected [0, 1)")
        if not self.drop_mean_frames >= 1:
            raise ConfigError(f"drop_mean_frames is {self.drop_mean_frames!r}; expected >= 1")
        if not 0.0 < self.correction_rate_hz <= 2.0:
            raise ConfigError(
                f"correction_rate_hz is {self.correction_rate_hz!r}; expected in (0, 2] Hz"
            )
        if not (isinstance(self.max_retries, int) and self.max_retries >= 0):
            raise ConfigError(f"max_retries is {self.max_retries!r}; expected an integer >= 0")
        self.tracking_figures()  # validates the tracker's figures

    def tracking_figures(self) -> TrackingErrorFigures:
        """The tracker's figures (:class:`TrackingErrorFigures`)."""
        return TrackingErrorFigures(
            self.fingertip_error_m,
            self.joint_angle_error_rad,
            self.palm_error_m,
            self.jitter_m,
            self.own_finger_share,
            self.error_time_constant_s,
        )

    @classmethod
    def none(cls) -> OperatorImperfections:
        """A perfect tracker and a person with instant, exact vision who does not squeeze."""
        return cls(**dict.fromkeys(SIZE_FIELDS, 0.0))  # type: ignore[arg-type]
