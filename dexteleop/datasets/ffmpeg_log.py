"""FFmpeg's own log level (libx264 prints per-stream statistics at INFO when a video closes).

LeRobot's encoder threads reinstall FFmpeg's default log callback, which prints everything
at or above FFmpeg's global level (INFO by default) to stderr: about 25 lines per camera per
episode with libx264. Setting the global level through ``av_log_set_level`` keeps that
callback, and any later one that honours the level, quiet.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import glob
import logging
import os

logger = logging.getLogger(__name__)

# libavutil/log.h levels.
FFMPEG_LEVELS = {"quiet": -8, "panic": 0, "fatal": 8, "error": 16, "warning": 24, "info": 32}


def _libavutil() -> ctypes.CDLL | None:
    """The libavutil that PyAV loaded (its wheel bundles one), else the system one."""
    try:
        import av
    except ImportError:
        return None
    libs = os.path.join(os.path.dirname(av.__file__), os.pardir, "av.libs")
    candidates = sorted(glob.glob(os.path.join(libs, "libavutil*")))
    system = ctypes.util.find_library("avutil")
    for path in [*candidates, *([system] if system else [])]:
        try:
            return ctypes.CDLL(path)
        except OSError:
            continue
    return None


def set_ffmpeg_log_level(level: str = "error") -> bool:
    """Set FFmpeg's global log level (``quiet``, ``error``, ``warning``, ``info``...).

    Returns False (and logs why) when libavutil cannot be found; nothing else changes then.
    """
    if level not in FFMPEG_LEVELS:
        raise ValueError(f"ffmpeg log level {level!r}; expected one of {list(FFMPEG_LEVELS)}")
    lib = _libavutil()
    if lib is None:
        logger.debug("libavutil not found: FFmpeg log level left unchanged")
        return False
    lib.av_log_set_level(ctypes.c_int(FFMPEG_LEVELS[level]))
    return True


def ffmpeg_log_level() -> int | None:
    """FFmpeg's current global log level (None when libavutil cannot be found)."""
    lib = _libavutil()
    return None if lib is None else int(lib.av_log_get_level())


def quiet_libraries() -> None:
    """Silence libx264's per-stream statistics and the Hugging Face datasets progress bars
    LeRobot shows at every episode save."""
    set_ffmpeg_log_level("error")
    try:
        import datasets  # LeRobot's dataset backend

        datasets.disable_progress_bars()
    except ImportError:
        pass
