"""Keeping the control thread on time: helper threads and processes yield to it, the GIL
comes back to it quickly, and the garbage collector never runs a full collection in the
middle of an episode.

Why: on a small machine the control tick shares two cores with the render worker process,
three video encoder threads (each with its own libx264 threads), the frame sink and the
viewer. Any of them can take the core the tick needs; a full (generation-2) collection in a
process that imported LeRobot and torch walks about a million objects and stalls every
thread for tens of milliseconds. Both show up as late ticks.

- :func:`lower_thread_priority` raises the nice value of one thread (Linux: nice values are
  per thread, and threads a thread creates inherit its value, so nicing the frame sink also
  nices the encoder threads it starts). Raising a nice value needs no privileges.
- :class:`RealtimePhase` collects and freezes everything alive after set-up (the imported
  modules, the models: never garbage, never scanned again) and holds full collections off
  during a phase; young-generation collections, which are short, keep running. It also
  shortens the interpreter's switch interval: each time the control thread gives up the
  GIL (a MuJoCo step, a pipe write, a sleep) and a helper thread running Python takes it,
  getting it back waits for that interval (5 ms by default, several times a tick).
  And it limits the native thread pools (OpenBLAS, OpenMP) to one thread: the control
  tick's linear algebra is small (56-joint QPs, 22-joint Gauss-Newton steps), and a pool
  thread that the scheduler has parked behind the render worker makes every matrix
  product wait for it. On a loaded 2-core machine the same tick CPU (11 ms) took 98 ms
  (p50) of wall with two BLAS threads and 53 ms with one.
"""

from __future__ import annotations

import gc
import logging
import os
import sys
import threading

from threadpoolctl import threadpool_limits

logger = logging.getLogger(__name__)

# Nice increment of the helpers (render worker, frame sink, encoders, viewer threads)
# relative to the control thread: at +5 the scheduler gives the control thread about 3x
# their share of a contended core, and the helpers still use every idle cycle.
HELPER_NICE = 5

# Generation-2 threshold while a phase runs: far more generation-1 collections than an
# episode makes, so no full collection starts mid-phase.
_NO_FULL_COLLECTION = 1_000_000

# Switch interval during a phase [s]. With two threads running Python, a tick that gives up
# the GIL ten times took 198 ms (p50) at the default 5 ms and 72 ms at 1 ms (8.6 ms alone).
SWITCH_INTERVAL_S = 0.001


def lower_thread_priority(increment: int = HELPER_NICE, native_id: int | None = None) -> bool:
    """Raise the nice value of one thread (default: the calling thread) by ``increment``.

    Returns False (and changes nothing) where the platform has no per-thread nice values.
    """
    if increment < 0:
        raise ValueError(f"nice increment {increment}; expected >= 0 (only lowering priority)")
    if not hasattr(os, "setpriority") or not os.path.isdir("/proc/self/task"):
        return False
    tid = threading.get_native_id() if native_id is None else native_id
    try:
        # PRIO_PROCESS with a thread id addresses that one thread on Linux.
        now = os.getpriority(os.PRIO_PROCESS, tid)
        os.setpriority(os.PRIO_PROCESS, tid, min(19, now + increment))
    except OSError as e:  # the thread ended meanwhile: nothing to lower
        logger.debug("could not renice thread %d: %s", tid, e)
        return False
    return True


def lower_process_priority(pid: int, increment: int = HELPER_NICE) -> bool:
    """Raise the nice value of a child process's main thread (threads it starts later
    inherit it); returns False where that is not possible."""
    if increment < 0:
        raise ValueError(f"nice increment {increment}; expected >= 0 (only lowering priority)")
    if not hasattr(os, "setpriority"):
        return False
    try:
        now = os.getpriority(os.PRIO_PROCESS, pid)
        os.setpriority(os.PRIO_PROCESS, pid, min(19, now + increment))
    except OSError as e:
        logger.debug("could not renice process %d: %s", pid, e)
        return False
    return True


class RealtimePhase:
    """Interpreter settings for a control phase: full collections only between phases, a
    short GIL switch interval and single-threaded native thread pools during them.

    ``begin()`` at the start of a phase collects, freezes the survivors (moved to a
    permanent generation that collections no longer scan), raises the generation-2
    threshold, sets the switch interval and limits the native thread pools to
    ``native_threads``; ``end()`` restores all three and collects what the phase left.
    Per-tick garbage is short-lived and is still freed by the young generations during
    the phase.
    """

    def __init__(
        self, switch_interval_s: float = SWITCH_INTERVAL_S, native_threads: int = 1
    ) -> None:
        if not switch_interval_s > 0:
            raise ValueError(f"switch interval {switch_interval_s} s; expected > 0")
        if native_threads < 1:
            raise ValueError(f"native_threads {native_threads}; expected >= 1")
        self.switch_interval_s = switch_interval_s
        self.native_threads = native_threads
        self._saved: tuple[int, int, int] | None = None
        self._saved_interval = 0.0
        self._pools: threadpool_limits | None = None

    @property
    def active(self) -> bool:
        return self._saved is not None

    def begin(self) -> None:
        """Collect and freeze now, then hold full collections off (idempotent)."""
        if self._saved is not None:
            return
        gc.collect()
        gc.freeze()
        self._saved = gc.get_threshold()
        t0, t1, _ = self._saved
        gc.set_threshold(t0, t1, _NO_FULL_COLLECTION)
        self._saved_interval = sys.getswitchinterval()
        sys.setswitchinterval(self.switch_interval_s)
        self._pools = threadpool_limits(limits=self.native_threads)

    def end(self) -> None:
        """Restore the thresholds and collect the phase's leftovers (idempotent)."""
        saved, self._saved = self._saved, None
        if saved is None:
            return
        gc.set_threshold(*saved)
        sys.setswitchinterval(self._saved_interval)
        if self._pools is not None:
            self._pools.restore_original_limits()
            self._pools = None
        gc.unfreeze()
        gc.collect()
