"""The live one-line recording status (episode, elapsed, loop rate, dropped, peak force)."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from typing import TextIO


@dataclass
class RecordStatus:
    """Figures shown in the status line.

    Attributes:
        phase: ``record`` or ``reset``.
        episode: episode index being recorded (0-based).
        num_episodes: episodes to record in the session.
        elapsed_s / duration_s: time into the phase and its length [s].
        loop_hz: measured loop rate [Hz].
        dropped: frames dropped in the episode (missed ticks + video encoder drops).
        peak_force: largest fingertip force magnitude in the episode [N].
        latency_ms: teleop end-to-end latency [ms].
        dataset_index: the episode's index in the dataset when it differs from
            ``episode`` (resumed sessions).
        quality: tracking quality text, shown when tracking is degraded ("" hides it).
    """

    phase: str = "record"
    episode: int = 0
    num_episodes: int = 0
    elapsed_s: float = 0.0
    duration_s: float = 0.0
    loop_hz: float = 0.0
    dropped: int = 0
    peak_force: float = 0.0
    latency_ms: float = 0.0
    dataset_index: int | None = None
    quality: str = ""

    def format(self) -> str:
        index = f" (#{self.dataset_index})" if self.dataset_index is not None else ""
        return (
            f"[{self.phase:6s}] ep {self.episode + 1}/{self.num_episodes}{index} "
            f"{self.elapsed_s:5.1f}/{self.duration_s:.0f} s | {self.loop_hz:5.1f} Hz | "
            f"dropped {self.dropped} | peak {self.peak_force:5.2f} N | "
            f"latency {self.latency_ms:5.1f} ms" + (f" | {self.quality}" if self.quality else "")
        )


class StatusLine:
    """Prints :class:`RecordStatus` at most ``rate_hz`` times a second.

    On a terminal the line is redrawn in place; otherwise (logs, pipes) a full line is
    printed every ``log_every_s`` seconds.
    """

    def __init__(
        self,
        stream: TextIO | None = None,
        rate_hz: float = 4.0,
        log_every_s: float = 5.0,
        enabled: bool = True,
    ) -> None:
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._period = 1.0 / rate_hz if self._tty else log_every_s
        self._last = -float("inf")
        self.last_text = ""

    def update(self, status: RecordStatus, force: bool = False) -> None:
        now = time.monotonic()
        if not self.enabled or (not force and now - self._last < self._period):
            return
        self._last = now
        self.last_text = status.format()
        if self._tty:
            self.stream.write("\r\x1b[2K" + self.last_text)
        else:
            self.stream.write(self.last_text + "\n")
        self.stream.flush()

    def end_line(self) -> None:
        """Finish the in-place line so that the next message starts on its own line."""
        if self.enabled and self._tty and self.last_text:
            self.stream.write("\n")
            self.stream.flush()
