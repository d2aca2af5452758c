"""Episode control requests from the keyboard, headset gestures and timers (pure state).

Keyboard (as ``lerobot-record``): right arrow / ``n`` ends the episode (saved), left arrow
/ ``r`` ends it and re-records it, Esc / ``q`` saves it and stops recording; ``e`` engages or
disengages the teleoperator (``--teleop.engage=key``). Headset
gestures arrive as ``TeleopStep.events``: ``stop`` ends the episode (saved), ``rerecord``
re-records it, ``start`` ends the reset period early.
"""

from __future__ import annotations

import logging
import sys
import threading
from typing import Any

logger = logging.getLogger(__name__)

_KEYS = {
    "right": "next",
    "n": "next",
    "left": "rerecord",
    "r": "rerecord",
    "esc": "quit",
    "q": "quit",
    "e": "engage",
}
_GESTURES = {"stop": "next", "rerecord": "rerecord", "start": "start"}


class EpisodeControl:
    """Collects requests between ticks; the record loop reads and clears them per phase."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.end_phase = False
        self.rerecord = False
        self.quit = False
        self._engage_toggles = 0
        self.log: list[tuple[str, str]] = []  # (request, origin) for the MCAP / tests

    def request(self, what: str, origin: str) -> None:
        """``what`` is ``next``, ``rerecord``, ``quit``, ``start`` or ``engage`` (a toggle)."""
        with self._lock:
            if what not in ("next", "rerecord", "quit", "start", "engage"):
                raise ValueError(f"unknown request {what!r}")
            self.log.append((what, origin))
            if what == "engage":
                # Engaging does not end the phase: the operator takes over mid-episode.
                self._engage_toggles += 1
                return
            self.end_phase = True
            if what == "rerecord":
                self.rerecord = True
            elif what == "quit":
                self.quit = True

    def on_key(self, name: str) -> None:
        what = _KEYS.get(name.lower())
        if what is not None:
            self.request(what, "keyboard")

    def on_gestures(self, events: list[str]) -> None:
        for e in events:
            what = _GESTURES.get(e)
            if what is not None:
                self.request(what, "gesture")

    def pop_engage_toggle(self) -> bool:
        """Whether an odd number of engage toggles arrived since the last call."""
        with self._lock:
            odd, self._engage_toggles = self._engage_toggles % 2 == 1, 0
        return odd

    def new_phase(self) -> None:
        """Clear per-phase flags (``quit`` stays set)."""
        with self._lock:
            self.end_phase = False
            self.rerecord = False


def start_keyboard(control: EpisodeControl) -> Any:
    """Start LeRobot's key listener feeding ``control`` when stdin is a TTY; else None."""
    if not sys.stdin.isatty():
        logger.info("no TTY: episodes are driven by timers and headset gestures")
        return None
    from lerobot.utils.keyboard_input import create_key_listener

    return create_key_listener(
        control.on_key, controls_help="right/n next, left/r re-record, esc/q stop, e engage"
    )
