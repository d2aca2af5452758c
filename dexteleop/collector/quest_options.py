"""The options of the Quest 3 teleoperator (``--teleop.type=dexteleop_quest``) and their
checks, without LeRobot: the commands check them before they import LeRobot and torch.
:class:`~dexteleop.collector.config_dexteleop_quest.DexTeleopQuestConfig` is this plus
LeRobot's ``TeleoperatorConfig``."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from dexteleop.configs.residual import ResidualConfig
from dexteleop.errors import ConfigError
from dexteleop.sim_operator.scripted_source_config import ScriptedSourceConfig

SOURCES = ("quest", "mcap", "scripted")
ENGAGE_MODES = ("auto", "gesture", "key")


@dataclass
class QuestSourceConfig:
    """The headset page server (see ``docs/quest.md``).

    Attributes:
        host: interface for HTTPS (``0.0.0.0`` so the headset reaches it over Wi-Fi).
        https_port: HTTPS port (self-signed certificate kept in the user config dir).
        http_port: plain-HTTP port on localhost, for ``adb reverse``.
        token: session token; random when unset (printed at start).
    """

    host: str = "0.0.0.0"
    https_port: int = 8443
    http_port: int = 8080
    token: str | None = None


# A gap up to this long [s] (a few dropped headset frames) is bridged without a new ramp.
HEADSET_RAMP_AFTER_GAP_S = 0.25


@dataclass
class DexTeleopQuestOptions:
    """Meta Quest 3 hand tracking -> arm IK + hand retargeting + tactile residual.

    Attributes:
        source: ``quest`` (live headset), ``mcap`` (replay a recorded stream) or
            ``scripted`` (simulated operator, the default for simulation).
        fps: control rate [Hz]; each ``get_action`` is one tick.
        mcap_path: recorded tracking stream for ``source=mcap``.
        mcap_speed: replay speed (1 = recorded speed).
        retarget_preset: hand retargeting vector set (``configs/retarget_presets.py``).
        residual: tactile residual parameters (``--teleop.residual.method=dexteleop``...).
        engage: ``auto`` (follow at once), ``gesture`` (the headset start gesture) or ``key``
            (the record loop's ``e`` key); unset means ``gesture`` for the live headset, so a
            robot never follows before the operator asks, and ``auto`` otherwise.
        ramp_time_s: time to blend from the measured pose to the tracked command on
            engaging and when tracking returns after a gap [s].
        ramp_after_gap_s: a hand that returns after more than this without a usable frame
            starts a new ramp (and a filter reset) [s]; after a shorter gap (a few dropped
            frames) the command, held during the gap, follows again at once, and a ramp in
            progress goes on. 0: every gap, even one dropped frame, restarts the whole
            ramp, so the robot lags the operator by up to ``ramp_time_s`` after each
            dropout. Unset means 0.25 for headset tracking (``quest`` and ``mcap``: a live
            or recorded Quest drops frames in every grasp) and 0 for the ``scripted``
            operator, whose task scripts and the frozen evaluation were developed with 0
            (Ball Assembly's scripted grasp loses the ball at 0.25 until it is re-planned).
        max_frame_age_s: live frames older than this are dropped as stale [s].
        tracking_lost_s: a control tick counts as untracked when no hand was tracked for
            this long (tracking quality; the hold-and-ramp safety acts per frame) [s].
        operator_translation: robot-world position of the headset origin [m].
        operator_yaw: operator heading relative to the robot [rad].
    """

    source: str = "scripted"
    fps: int = 30
    quest: QuestSourceConfig = field(default_factory=QuestSourceConfig)
    scripted: ScriptedSourceConfig = field(default_factory=ScriptedSourceConfig)
    mcap_path: Path | None = None
    mcap_speed: float = 1.0
    retarget_preset: str = "dexpilot_pip"
    residual: ResidualConfig = field(default_factory=ResidualConfig)
    engage: str | None = None
    ramp_time_s: float = 1.0
    max_frame_age_s: float = 0.1
    tracking_lost_s: float = 0.25
    ramp_after_gap_s: float | None = None
    operator_translation: tuple[float, float, float] = (-0.2, 0.0, -0.25)
    operator_yaw: float = 0.0

    def __post_init__(self) -> None:
        if self.source not in SOURCES:
            raise ConfigError(f"teleop.source={self.source!r}; expected one of {SOURCES}")
        if self.engage is None:
            self.engage = "gesture" if self.source == "quest" else "auto"
        if self.ramp_after_gap_s is None:
            self.ramp_after_gap_s = HEADSET_RAMP_AFTER_GAP_S if self.source != "scripted" else 0.0
        if self.engage not in ENGAGE_MODES:
            raise ConfigError(f"teleop.engage={self.engage!r}; expected one of {ENGAGE_MODES}")
        if self.source == "mcap" and self.mcap_path is None:
            raise ConfigError("teleop.source='mcap' needs teleop.mcap_path (a recorded .mcap file)")
        if not 1 <= self.fps <= 1000:
            raise ConfigError(f"teleop.fps={self.fps}; expected an integer rate in [1, 1000] Hz")
        if not (self.ramp_time_s >= 0 and self.max_frame_age_s > 0):
            raise ConfigError(
                f"teleop.ramp_time_s={self.ramp_time_s} and max_frame_age_s="
                f"{self.max_frame_age_s}; expected >= 0 and > 0 s"
            )
        if not self.ramp_after_gap_s >= 0:
            raise ConfigError(
                f"teleop.ramp_after_gap_s={self.ramp_after_gap_s}; expected >= 0 s "
                "(0: every gap, however short, restarts the ramp)"
            )
        if self.residual.control_rate_hz != self.fps:
            self.residual.control_rate_hz = float(self.fps)
            self.residual.validate()
