"""The recording loop: control at a fixed rate, feedback every tick, episodes and resets.

Per tick: ``obs = robot.get_observation()``; ``teleop.send_feedback(obs)`` (the residual
sees the latest joints and tactile); ``action = teleop.get_action()``;
``robot.send_action(action)``; then the frame (observation, ``teleop.last_step``, task)
goes to the :class:`EpisodeWriter` and the viewer.

While the robot reports a hardware fault (``robot.hardware_fault()``: protective or
emergency stop, lost link) frames are not recorded: the episode pauses, keeps everything
recorded before, resumes when the fault clears, and its metadata lists the faults and
the paused ticks. Robot hardware records (``robot.drain_hardware_log()``: safety events,
faults, dry-run commands) go to the episode MCAP every tick.

Ticks follow a fixed schedule; a tick that overruns by more than a whole period skips the
missed slots (counted as dropped frames, together with any frame the video encoder drops)
and re-anchors the schedule instead of bursting to catch up.

With a robot that renders its cameras off the control path (``request_images``: the sim's
render worker process), a tick only reads joints and tactile, queues the images of that
state and steps; a :class:`FrameSink` thread then completes the frame (waits for its
images, writes the dataset frame and MCAP, logs the viewer), so rendering, encoding and
viewer logging never hold up the control step. Before the first episode the loop measures
the render worker and the machine's load and says plainly when the rate cannot be held.
"""

from __future__ import annotations

import logging
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dexteleop.collector.record.episode_control import EpisodeControl
from dexteleop.collector.record.frame_sink import FrameSink, PendingFrame
from dexteleop.collector.record.status_line import RecordStatus, StatusLine
from dexteleop.datasets.episode_writer import EpisodeWriter, SavedEpisode
from dexteleop.datasets.teleop_step import TeleopStep
from dexteleop.errors import RecordingError
from dexteleop.models.bimanual_constants import FORCE_KEYS, JOINT_KEYS
from dexteleop.realtime_priority import CONTROL_RT_PRIORITY, HELPER_NICE, RealtimePhase
from dexteleop.tasks.scripted_task_operator import show_scene

logger = logging.getLogger(__name__)


@dataclass
class PhaseResult:
    """One episode or reset period."""

    ticks: int = 0
    started_at_s: float = 0.0  # the loop clock at the phase's first tick [s]
    duration_s: float = 0.0
    dropped: int = 0
    peak_force: float = 0.0
    tick_times_s: list[float] = field(default_factory=list)
    tick_cpu_s: list[float] = field(default_factory=list)  # the control thread's CPU per tick
    paused_ticks: int = 0
    faults: list[dict[str, Any]] = field(default_factory=list)
    # Control-thread time per stage [s] (observe with request_images, teleop, act, hand_off;
    # sync: write, view).
    stage_s: dict[str, list[float]] = field(default_factory=dict)
    # One record per drop: tick index, time into the phase [s], slots skipped, how late the
    # tick ended [ms] and its duration and stages [ms] (where the drops come from).
    drop_events: list[dict[str, Any]] = field(default_factory=list)
    # The control thread's scheduling during the phase (``SCHED_FIFO 10``, ``normal (...)``).
    scheduling: str = "normal"

    @property
    def loop_hz(self) -> float:
        return self.ticks / self.duration_s if self.duration_s > 0 else 0.0


@dataclass
class RecordSummary:
    """What a recording session did."""

    saved: list[SavedEpisode] = field(default_factory=list)
    rerecorded: int = 0
    set_aside: list[str] = field(default_factory=list)  # MCAPs of episodes not saved
    stopped_early: bool = False
    episodes: list[PhaseResult] = field(default_factory=list)
    # Off the control thread, per frame [s]: image wait, write, view, render (FrameSink).
    sink_stage_s: dict[str, list[float]] = field(default_factory=dict)
    rate_warnings: list[str] = field(default_factory=list)


class RecordLoop:
    """Runs episodes of teleoperation at ``fps`` and records them.

    Args:
        robot: a connected LeRobot ``Robot`` (``reset()`` is called between episodes when
            it has one: the sim puts the scene back).
        teleop: a connected ``Teleoperator``; its ``last_step`` (a :class:`TeleopStep`)
            is read after every ``get_action``. ``on_episode_start(index)`` is called when
            present. Without ``last_step`` the action is recorded as ``q_tele = q_final``.
        writer: where episodes go (None: teleoperate without recording).
        fps: control rate [Hz].
        num_episodes, episode_time_s, reset_time_s: session shape [s].
        task: task text of every frame.
        viewer: optional object with ``log_tick(t, observation, step, q_sent)``.
        control: episode control (keyboard listener and gestures feed it).
        status: live status line.
        clock, sleep: time source [s] and sleep, replaceable in tests.
        save_untracked: save an episode in which no tick had a tracked hand (otherwise it
            is set aside: not in the dataset, its MCAP in ``raw/interrupted/``).
        async_images: render cameras off the control path when the robot can
            (``request_images``); False renders them inside ``get_observation``.
        realtime: keep the control thread on time: the render worker and the frame sink
            (and the encoder threads it starts) run at a lower priority, the GIL switch
            interval is 1 ms, and full garbage collections wait for the end of a phase
            (:mod:`dexteleop.realtime_priority`).
        helper_nice: the helpers' nice increment with ``realtime`` (0: same priority).
        rt_priority: with ``realtime``, the control thread's ``SCHED_FIFO`` priority during
            each phase where the user may (0: normal scheduling; refused: normal, said once).
    """

    def __init__(
        self,
        robot: Any,
        teleop: Any,
        writer: EpisodeWriter | None,
        *,
        fps: int,
        num_episodes: int,
        episode_time_s: float,
        reset_time_s: float,
        task: str,
        viewer: Any | None = None,
        control: EpisodeControl | None = None,
        status: StatusLine | None = None,
        clock: Callable[[], float] = time.perf_counter,
        sleep: Callable[[float], None] = time.sleep,
        save_untracked: bool = False,
        async_images: bool = True,
        realtime: bool = True,
        helper_nice: int = HELPER_NICE,
        rt_priority: int = CONTROL_RT_PRIORITY,
    ) -> None:
        self.robot = robot
        self.teleop = teleop
        self.writer = writer
        self.fps = fps
        self.period = 1.0 / fps
        self.num_episodes = num_episodes
        self.episode_time_s = episode_time_s
        self.reset_time_s = reset_time_s
        self.task = task
        self.viewer = viewer
        self.control = control or EpisodeControl()
        self.status_line = status or StatusLine(enabled=False)
        self.clock = clock
        self.sleep = sleep
        self.on_saved: Callable[[SavedEpisode], None] | None = None
        self._fault: str | None = None
        self.save_untracked = save_untracked
        self._first_index = 0
        self.async_images = async_images and bool(getattr(robot, "supports_async_images", False))
        self._sink: FrameSink | None = None
        self._ticks_total = 0  # every tick of the session (the viewer's image schedule)
        self.rate_warnings: list[str] = []
        self._checked_rate = False
        self._stage: dict[str, float] = {}
        self.realtime = realtime
        if helper_nice < 0:
            raise RecordingError(f"helper_nice is {helper_nice}; expected >= 0")
        self.helper_nice = helper_nice if realtime else 0
        if not 0 <= rt_priority <= 99:
            raise RecordingError(f"rt_priority is {rt_priority}; expected 0 (off) or 1-99")
        self._rt_phase = RealtimePhase(rt_priority=rt_priority if realtime else 0)

    # ------------------------------------------------------------- pipeline
    def start(self) -> None:
        """Start the render worker and frame sink (once) and report whether the machine can
        hold the rate: render time per frame against the period, and the load average."""
        if self._sink is not None or not self.async_images:
            return
        render_s = float(self.robot.start_image_worker(nice=self.helper_nice))
        self._sink = FrameSink(self.writer, self.viewer, nice=self.helper_nice)
        n_cams = len(getattr(self.robot, "cameras", {}))
        logger.info(
            "cameras render off the control path: %.1f ms per frame (%d cameras) for a "
            "%.1f ms period",
            1e3 * render_s,
            n_cams,
            1e3 * self.period,
        )
        if render_s > 0.9 * self.period:
            self._warn_rate(
                f"rendering {n_cams} cameras takes {1e3 * render_s:.1f} ms per frame, over "
                f"90 % of the {1e3 * self.period:.1f} ms period at {self.fps} Hz: ticks will "
                "be dropped; use fewer or smaller cameras or a lower --dataset.fps"
            )
        cores = os.cpu_count() or 1
        load = os.getloadavg()[0] if hasattr(os, "getloadavg") else 0.0
        if load > cores - 0.5:
            self._warn_rate(
                f"the machine is busy (load average {load:.1f} on {cores} cores): the "
                f"{self.fps} Hz loop may drop ticks"
            )

    def close(self) -> None:
        """Finish queued frames and stop the frame sink (the robot owns the render worker)."""
        sink, self._sink = self._sink, None
        if sink is not None:
            sink.close()

    def _warn_rate(self, text: str) -> None:
        self.rate_warnings.append(text)
        logger.warning("cannot hold the rate: %s", text)

    def _check_first_second(self, res: PhaseResult) -> None:
        """After the first second of recording, say so if ticks do not fit the period."""
        self._checked_rate = True
        p50 = float(np.median(res.tick_times_s))
        if res.dropped or p50 > 0.8 * self.period:
            self._warn_rate(
                f"first second: {res.dropped} dropped ticks, median tick {1e3 * p50:.1f} ms "
                f"for a {1e3 * self.period:.1f} ms period at {self.fps} Hz"
            )

    # ----------------------------------------------------------------- session
    def run(self) -> RecordSummary:
        """Record ``num_episodes`` episodes (fewer if stopped); returns the summary."""
        summary = RecordSummary()
        done = self.writer.num_episodes if self.writer is not None else 0
        self._first_index = done
        target = done + self.num_episodes
        first = True
        try:
            self.start()
            summary = self._run_episodes(summary, done, target, first)
        finally:
            sink = self._sink
            self.close()
            if sink is not None:
                summary.sink_stage_s = sink.stage_s
            summary.rate_warnings = list(self.rate_warnings)
        self.status_line.end_line()
        return summary

    def _run_episodes(
        self, summary: RecordSummary, done: int, target: int, first: bool
    ) -> RecordSummary:
        while done < target:
            if not first:
                # Sim scenes reset right before each episode (also with no reset period), so
                # the reset period's teleoperation cannot disturb the next start.
                self._reset_scene()
            first = False
            self._start_episode(done)
            result = self.run_phase(record=True, duration_s=self.episode_time_s, episode=done)
            summary.episodes.append(result)
            rerecord = self.control.rerecord
            if self.writer is not None:
                if rerecord:
                    n = self.writer.discard_episode()
                    logger.info("episode %d re-recorded: %d frames discarded", done, n)
                    summary.rerecorded += 1
                elif self.writer.pending_frames and self._untracked_set_aside(done, summary):
                    done += 1
                elif self.writer.pending_frames:
                    extra: dict[str, Any] = {
                        "dropped_frames": result.dropped,
                        "peak_force_n": round(result.peak_force, 4),
                        "loop_hz": round(result.loop_hz, 3),
                        "control_scheduling": result.scheduling,
                    }
                    if result.faults:
                        # Marked: the operator sees which episodes had a fault-paused span.
                        extra["hardware_faults"] = result.faults
                        extra["paused_ticks"] = result.paused_ticks
                    quality = self._quality()
                    if quality is not None:
                        extra["tracking_quality"] = quality.summary()
                    # Simulated robots add the task's trial physics and the stages reached.
                    meta_fn = getattr(self.robot, "episode_metadata", None)
                    if callable(meta_fn):
                        extra.update(meta_fn())
                    saved = self.writer.save_episode(extra)
                    summary.saved.append(saved)
                    if self.on_saved is not None:
                        self.on_saved(saved)
                    done += 1
            elif not rerecord:
                done += 1
            if self.control.quit:
                summary.stopped_early = done < target
                break
            if (done < target or rerecord) and self.reset_time_s > 0:
                self.run_phase(record=False, duration_s=self.reset_time_s, episode=done)
                if self.control.quit:
                    summary.stopped_early = True
                    break
        return summary

    def _quality(self) -> Any | None:
        fn = getattr(self.teleop, "tracking_quality", None)
        return fn() if callable(fn) else None

    def _untracked_set_aside(self, index: int, summary: RecordSummary) -> bool:
        """Set the episode aside when no tick had a tracked hand (unless allowed)."""
        q = self._quality()
        if q is None or self.save_untracked or q.tracked_ticks > 0:
            return False
        assert self.writer is not None
        kept = self.writer.set_aside_episode("no tracked frame")
        self.status_line.end_line()
        print(
            f"episode {index} NOT saved: not one tick had a tracked hand "
            f"({q.status_text()}); raw streams kept in {kept}; pass "
            "--save_untracked_episodes=true to keep such episodes",
            file=sys.stderr,
            flush=True,
        )
        summary.set_aside.append(str(kept))
        return True

    def _start_episode(self, index: int) -> None:
        self.control.new_phase()
        hook = getattr(self.teleop, "on_episode_start", None)
        if callable(hook):
            # A simulated scene tells the operator where its objects are (what a person
            # sees on the table); real robots have no such layout.
            layout_fn = getattr(self.robot, "scene_layout", None)
            layout = layout_fn() if callable(layout_fn) else None
            hook(index, layout) if layout is not None else hook(index)

    def _reset_scene(self) -> None:
        reset = getattr(self.robot, "reset", None)
        if callable(reset):
            reset()

    # ------------------------------------------------------------------- phase
    def run_phase(self, record: bool, duration_s: float, episode: int) -> PhaseResult:
        """Run ticks for ``duration_s`` or until a request ends the phase."""
        self.control.new_phase()
        res = PhaseResult()
        status = RecordStatus(
            phase="record" if record else "reset",
            episode=episode - self._first_index,
            num_episodes=self.num_episodes,
            duration_s=duration_s,
            dataset_index=episode if self._first_index else None,
        )
        quality = self._quality() if record else None
        n_ticks = round(duration_s * self.fps)
        self.start()
        if self.realtime:
            self._rt_phase.begin()
        res.scheduling = self._rt_phase.scheduling.describe()
        try:
            self._run_ticks(res, status, record, n_ticks, quality)
        finally:
            self._rt_phase.end()
        if self._sink is not None:
            self._sink.flush()  # every frame of the phase is in the writer before a save
        if record and self.writer is not None:
            res.dropped += self.writer.video_dropped_frames
        status.dropped = res.dropped
        self.status_line.update(status, force=True)
        return res

    def _run_ticks(
        self, res: PhaseResult, status: RecordStatus, record: bool, n_ticks: int, quality: Any
    ) -> None:
        """The phase's ticks on a fixed schedule (see the module docstring for drops)."""
        warned: set[str] = set()
        t_start = self.clock()
        res.started_at_s = t_start
        deadline = t_start
        while res.ticks < n_ticks and not self.control.end_phase:
            t0 = self.clock()
            cpu0 = time.thread_time()
            step, obs = self.tick(record)
            cpu = time.thread_time() - cpu0
            res.ticks += 1
            if self._fault is not None:
                res.paused_ticks += 1
                if not res.faults or res.faults[-1]["detail"] != self._fault:
                    res.faults.append({"tick": res.ticks - 1, "detail": self._fault})
            t1 = self.clock()
            res.tick_times_s.append(t1 - t0)
            res.tick_cpu_s.append(cpu)
            for k, v in self._stage.items():
                res.stage_s.setdefault(k, []).append(v)
            if record and not self._checked_rate and res.ticks == self.fps:
                self._check_first_second(res)
            if step is not None:
                # Gesture events are already in the episode MCAP (written with the step).
                self.control.on_gestures(step.events)
            forces = np.fromiter((obs[k] for k in FORCE_KEYS), float, len(FORCE_KEYS))
            peak = float(np.linalg.norm(forces.reshape(-1, 3), axis=1).max())
            res.peak_force = max(res.peak_force, peak)
            deadline += self.period
            late = t1 - deadline
            if late > self.period:
                missed = int(late // self.period)
                res.dropped += missed
                deadline += missed * self.period
                res.drop_events.append(
                    {
                        "tick": res.ticks - 1,
                        "t_s": round(t1 - t_start, 3),
                        "missed": missed,
                        "late_ms": round(1e3 * late, 2),
                        "tick_ms": round(1e3 * (t1 - t0), 2),
                        # The control thread's own CPU time in the tick: far below tick_ms
                        # means it waited (another thread or process had the core, the GIL).
                        "cpu_ms": round(1e3 * cpu, 2),
                        "stage_ms": {k: round(1e3 * v, 2) for k, v in self._stage.items()},
                    }
                )
            elif late < 0:
                self.sleep(-late)
            elapsed = self.clock() - t_start
            status.elapsed_s = elapsed
            status.loop_hz = res.ticks / elapsed if elapsed > 0 else 0.0
            status.dropped = res.dropped + (
                self.writer.video_dropped_frames if (record and self.writer) else 0
            )
            status.peak_force = res.peak_force
            status.latency_ms = 1e3 * (step.latency if step is not None else 0.0)
            if quality is not None:
                self._warn_live(quality, elapsed, warned)
                status.quality = quality.status_text() if quality.degraded() else ""
            self.status_line.update(status)
        res.duration_s = self.clock() - t_start

    def _warn_live(self, quality: Any, elapsed: float, warned: set[str]) -> None:
        """Print each crossed quality threshold once per episode, as it happens."""
        th = quality.thresholds
        new: list[tuple[str, str]] = []
        if elapsed >= th.no_frames_after_s and quality.source_delta().get("received", 0) == 0:
            new.append(("none", f"the tracking source produced nothing for {elapsed:.1f} s"))
        if elapsed >= 1.0 and quality.tracked_fraction < th.min_tracked_fraction:
            new.append(
                (
                    "low",
                    f"tracked {100 * quality.tracked_fraction:.0f}% of ticks "
                    f"(< {100 * th.min_tracked_fraction:.0f}%)",
                )
            )
        for key, text in new:
            if key not in warned:
                warned.add(key)
                self.status_line.end_line()
                print(f"WARNING tracking: {text}; {quality.status_text()}", file=sys.stderr)

    def tick(self, record: bool) -> tuple[TeleopStep | None, dict[str, Any]]:
        """One control tick; returns the teleop step and the observation."""
        if self.control.pop_engage_toggle() and hasattr(self.teleop, "engaged"):
            if self.teleop.engaged:
                self.teleop.disengage()
            else:
                self.teleop.engage()
        c = self.clock
        t0 = c()
        sink = self._sink
        ticket = None
        t_images = t0
        if sink is not None:
            obs = self.robot.get_state_observation()
            t_images = c()
            view_images = self.viewer is not None and self._ticks_total % self._image_every == 0
            if (record and self.writer is not None) or view_images:
                # Queued before the step: the images show the state this observation reads.
                ticket = self.robot.request_images(
                    self._ticks_total,
                    jpeg_quality=getattr(self.viewer, "jpeg_quality", None)
                    if view_images
                    else None,
                )
        else:
            obs = self.robot.get_observation()
        t1 = c()
        self.teleop.send_feedback(obs)
        sim = getattr(self.robot, "sim", None)
        if sim is not None and hasattr(self.teleop, "source"):
            # A scripted operator sees the simulated scene, as the evaluation's recording
            # lets it (a no-op for other sources and tasks).
            show_scene(self.teleop.source, sim.task, sim.model, sim.data)
        action = self.teleop.get_action()
        t2 = c()
        step = getattr(self.teleop, "last_step", None)
        if step is None:
            try:
                q = np.array([float(action[k]) for k in JOINT_KEYS])
            except KeyError as e:
                raise RecordingError(f"teleop action lacks {e.args[0]!r}") from None
            step = TeleopStep.passthrough(q)
        elif not isinstance(step, TeleopStep):
            raise RecordingError(
                f"teleop.last_step is a {type(step).__name__}; expected a TeleopStep"
            )
        fault_fn = getattr(self.robot, "hardware_fault", None)
        fault = fault_fn() if callable(fault_fn) else None
        if fault != self._fault:
            if fault is not None:
                logger.error("hardware fault, recording paused: %s", fault)
            else:
                logger.warning("hardware fault cleared, recording resumes")
            self._fault = fault
        sent = self.robot.send_action(action)
        drain = getattr(self.robot, "drain_hardware_log", None)
        hardware = drain() if callable(drain) else []
        t3 = c()
        self._ticks_total += 1
        stage = {"observe": t1 - t0, "teleop": t2 - t1, "act": t3 - t2}
        if sink is not None:
            # Queuing the render (within observe): long only when every render slot is
            # still waiting for the worker.
            stage["request_images"] = t1 - t_images
            # The sink adds images to its own copy; the caller keeps reading floats only. It
            # also writes the hardware records, so that one thread writes the episode MCAP.
            sink.put(
                PendingFrame(
                    dict(obs), step, sent, ticket, record, self.task, fault is None, hardware
                )
            )
            stage["hand_off"] = c() - t3
        else:
            if record and self.writer is not None:
                if fault is None:
                    self.writer.add_frame(obs, step, self.task)
                self.writer.log_hardware(hardware)
            t4 = c()
            if self.viewer is not None:
                self.viewer.log_tick(obs, step, sent)
            stage["write"] = t4 - t3
            stage["view"] = c() - t4
        self._stage = stage
        return step, obs

    @property
    def _image_every(self) -> int:
        return max(1, int(getattr(self.viewer, "image_every", 1)))
