"""Completes recorded frames off the control thread: images, dataset frame, MCAP, viewer.

The control tick hands over its observation (joints and tactile), teleop step and a render
ticket; a sink thread waits for that frame's images, then adds the frame to the
:class:`~dexteleop.datasets.episode_writer.EpisodeWriter` (LeRobot frame + MCAP streams; the
video encoder has its own threads) and logs it to the viewer. Frames are completed strictly
in tick order, and each one gets the images of its own ticket, so an image is always stored
with the state it shows.

A sink error (a full disk, a dead render worker) is re-raised on the control thread at the
next :meth:`FrameSink.put` or :meth:`FrameSink.flush`.
"""

from __future__ import annotations

import queue
import threading
import time
from dataclasses import dataclass, field
from typing import Any

from dexteleop.datasets.episode_writer import EpisodeWriter
from dexteleop.datasets.teleop_step import TeleopStep
from dexteleop.realtime_priority import lower_thread_priority


@dataclass
class PendingFrame:
    """One control tick waiting for its images.

    Attributes:
        observation: robot observation without images (images are added from ``ticket``).
        step: the teleop step of the tick.
        sent: the action the robot applied.
        ticket: render ticket of the tick's images (None: no images this tick).
        record: a recording phase (False: viewer only, e.g. reset periods).
        task: task text of the frame.
        store: add the frame to the episode (False while the robot reports a hardware
            fault: the episode pauses).
        hardware: robot hardware records of the tick, for the episode MCAP.
    """

    observation: dict[str, Any]
    step: TeleopStep
    sent: Any
    ticket: Any
    record: bool
    task: str
    store: bool = True
    hardware: list[Any] = field(default_factory=list)


_FLUSH = object()


class FrameSink:
    """A thread that completes :class:`PendingFrame` items in order.

    Args:
        writer: episode writer (None: no recording).
        viewer: object with ``log_tick(observation, step, sent, jpeg=...)`` (or None).
        max_pending: frames that may wait before :meth:`put` blocks the control loop
            (the backlog then shows up as late ticks rather than unbounded memory).
        nice: nice increment of the sink thread (and so of the video encoder threads it
            starts, which inherit it): the control thread gets the contended core first.
    """

    def __init__(
        self,
        writer: EpisodeWriter | None,
        viewer: Any | None,
        max_pending: int = 60,
        nice: int = 0,
    ) -> None:
        self.writer = writer
        self.viewer = viewer
        self._queue: queue.Queue[Any] = queue.Queue(maxsize=max_pending)
        self._error: BaseException | None = None
        self.nice = nice
        self.native_id: int | None = None  # the sink thread's OS id, once it runs
        self._thread = threading.Thread(target=self._run, name="dexteleop-frame-sink", daemon=True)
        self.frames_done = 0
        # Per frame [s]: waiting for its images, dataset + MCAP write, viewer logging, and
        # the render worker's own time for the images.
        self.stage_s: dict[str, list[float]] = {
            "image_wait": [],
            "write": [],
            "view": [],
            "render": [],
        }
        self._thread.start()

    def put(self, frame: PendingFrame) -> None:
        """Queue a frame (blocks while ``max_pending`` frames wait)."""
        self._raise_error()
        self._queue.put(frame)

    def flush(self) -> None:
        """Wait until every queued frame is written (call before saving an episode)."""
        self._raise_error()
        done = threading.Event()
        self._queue.put((_FLUSH, done))
        while not done.wait(0.1):
            if not self._thread.is_alive():
                break
        self._raise_error()

    def close(self) -> None:
        """Write what is queued and stop the thread (idempotent)."""
        if self._thread.is_alive():
            self._queue.put(None)
            self._thread.join()
        self._raise_error()

    @property
    def pending(self) -> int:
        return self._queue.qsize()

    def _raise_error(self) -> None:
        if self._error is not None:
            # The original exception: callers handle a full disk (OSError) or a recording
            # error exactly as they would from a write on the control thread.
            err, self._error = self._error, None
            raise err

    def _run(self) -> None:
        self.native_id = threading.get_native_id()
        if self.nice:
            lower_thread_priority(self.nice)
        while True:
            item = self._queue.get()
            if item is None:
                return
            if isinstance(item, tuple) and item[0] is _FLUSH:
                item[1].set()
                continue
            if self._error is not None:
                continue  # drain without writing after a failure; the error is reported
            try:
                self._complete(item)
            except BaseException as e:
                self._error = e

    def _complete(self, f: PendingFrame) -> None:
        st = self.stage_s
        t0 = time.perf_counter()
        jpeg: dict[str, bytes] = {}
        if f.ticket is not None:
            rendered = f.ticket.result()
            st["render"].append(rendered.render_s)
            f.observation.update(rendered.images)
            jpeg = rendered.jpeg
        t1 = time.perf_counter()
        if f.ticket is not None:
            st["image_wait"].append(t1 - t0)
        if f.record and self.writer is not None:
            if f.store:
                self.writer.add_frame(f.observation, f.step, f.task)
            self.writer.log_hardware(f.hardware)
            t2 = time.perf_counter()
            st["write"].append(t2 - t1)
            t1 = t2
        if self.viewer is not None:
            self.viewer.log_tick(f.observation, f.step, f.sent, jpeg=jpeg)
            st["view"].append(time.perf_counter() - t1)
        self.frames_done += 1
