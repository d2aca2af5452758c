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
- With ``rt_priority`` it also moves the control thread to real-time scheduling
  (``SCHED_FIFO``) for the phase where the user may (root, ``CAP_SYS_NICE`` or an
  ``rtprio`` limit, as robot control stacks require): a nice value only changes a
  thread's share of a contended core, so a helper can still hold the core for a few
  milliseconds of every tick, while a real-time thread takes it the moment it wakes.
  With three 640x480 cameras and a live ``.rrd`` on 2 cores (about 85 % busy), five 20 s
  episodes dropped 0, 4, 0, 15 and 4 ticks at nice +5 alone and 0 in each with
  ``SCHED_FIFO`` (tick p99 36 ms against 17 ms). Threads and processes the control thread
  starts during the phase do not inherit it (``SCHED_RESET_ON_FORK``). Where it is not
  permitted the phase runs at normal priority and says so once.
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

# SCHED_FIFO priority of the control thread during a phase (1-99; 0: normal scheduling).
# Any real-time priority runs before every normal thread; a low one leaves the kernel's
# own real-time threads (interrupt threads at 50) ahead of it.
CONTROL_RT_PRIORITY = 10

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


def _fifo_unavailable_reason(priority: int) -> str | None:
    """Why the calling thread cannot run at ``SCHED_FIFO`` ``priority`` (None: it can)."""
    if not all(hasattr(os, n) for n in ("sched_setscheduler", "SCHED_FIFO", "SCHED_RESET_ON_FORK")):
        return "this platform has no SCHED_FIFO"
    hi = os.sched_get_priority_max(os.SCHED_FIFO)
    if not 1 <= priority <= hi:
        return f"priority {priority} is outside SCHED_FIFO's range 1-{hi}"
    return None


class ControlThreadScheduling:
    """Moves one thread to ``SCHED_FIFO`` and back (Linux).

    ``enter()`` on the thread to raise (it applies to the calling thread only); ``leave()``
    (from any thread) restores the policy it had. ``granted`` tells whether it runs
    real-time; ``describe()`` says what it runs at, and why not where refused.
    """

    def __init__(self, priority: int = CONTROL_RT_PRIORITY) -> None:
        if priority < 0:
            raise ValueError(f"real-time priority {priority}; expected 0 (off) or 1-99")
        self.priority = priority
        self.granted = False
        self.refused: str | None = None  # why SCHED_FIFO was not granted (None: not asked)
        self._tid: int | None = None
        self._saved: tuple[int, int] | None = None

    def enter(self) -> bool:
        """Raise the calling thread to ``SCHED_FIFO`` ``priority``; returns whether it is."""
        if self.priority == 0 or self._tid is not None:
            return self.granted
        reason = _fifo_unavailable_reason(self.priority)
        if reason is None:
            tid = threading.get_native_id()
            # The flag bit is part of the policy read back; only the policy is restored.
            policy = os.sched_getscheduler(0) & ~os.SCHED_RESET_ON_FORK
            saved = (policy, os.sched_getparam(0).sched_priority)
            try:
                os.sched_setscheduler(
                    0, os.SCHED_FIFO | os.SCHED_RESET_ON_FORK, os.sched_param(self.priority)
                )
            except OSError as e:
                reason = f"not permitted ({e.strerror})"
            else:
                self._tid, self._saved, self.granted = tid, saved, True
        if reason is not None and self.refused is None:
            self.refused = reason
            logger.warning(
                "the control thread runs at normal priority: SCHED_FIFO %d %s; ticks may be "
                "dropped on a busy machine (allow it with an rtprio limit, e.g. "
                "'<user> - rtprio %d' in /etc/security/limits.conf, or pass "
                "--realtime_priority=0 to not ask)",
                self.priority,
                reason,
                self.priority,
            )
        return self.granted

    def leave(self) -> None:
        """Give the thread back its previous policy (idempotent)."""
        tid, self._tid = self._tid, None
        saved, self._saved = self._saved, None
        self.granted = False
        if tid is None or saved is None:
            return
        try:
            os.sched_setscheduler(tid, saved[0], os.sched_param(saved[1]))
        except OSError as e:  # the thread ended meanwhile: nothing to restore
            logger.debug("could not restore the scheduling of thread %d: %s", tid, e)

    def describe(self) -> str:
        """``SCHED_FIFO <priority>``, ``normal`` or ``normal (SCHED_FIFO <p> <reason>)``."""
        if self.granted:
            return f"SCHED_FIFO {self.priority}"
        if self.refused is not None:
            return f"normal (SCHED_FIFO {self.priority} {self.refused})"
        return "normal"


class RealtimePhase:
    """Interpreter settings for a control phase: full collections only between phases, a
    short GIL switch interval and single-threaded native thread pools during them.

    ``begin()`` at the start of a phase collects, freezes the survivors (moved to a
    permanent generation that collections no longer scan), raises the generation-2
    threshold, sets the switch interval and limits the native thread pools to
    ``native_threads``; ``end()`` restores all three and collects what the phase left.
    Per-tick garbage is short-lived and is still freed by the young generations during
    the phase. With ``rt_priority`` > 0, ``begin()`` also moves the calling thread to
    ``SCHED_FIFO`` at that priority where permitted (:class:`ControlThreadScheduling`) and
    ``end()`` moves it back.
    """

    def __init__(
        self,
        switch_interval_s: float = SWITCH_INTERVAL_S,
        native_threads: int = 1,
        rt_priority: int = 0,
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
        self.scheduling = ControlThreadScheduling(rt_priority)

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
        self.scheduling.enter()

    def end(self) -> None:
        """Restore the thresholds and collect the phase's leftovers (idempotent)."""
        saved, self._saved = self._saved, None
        if saved is None:
            return
        self.scheduling.leave()  # first: the collection below is not real-time work
        gc.set_threshold(*saved)
        sys.setswitchinterval(self._saved_interval)
        if self._pools is not None:
            self._pools.restore_original_limits()
            self._pools = None
        gc.unfreeze()
        gc.collect()
