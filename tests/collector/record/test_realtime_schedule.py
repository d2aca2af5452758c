"""The control loop stays on time: its schedule, helper priorities and garbage collection.

A fake clock drives the loop, so the schedule figures are exact and independent of the
machine's load.
"""

from __future__ import annotations

import gc
import os
import sys
import threading

import pytest

from dexteleop.collector.record.frame_sink import FrameSink, PendingFrame
from dexteleop.collector.record.record_loop import RecordLoop
from dexteleop.datasets.teleop_step import TeleopStep
from dexteleop.models.bimanual_constants import FORCE_KEYS, JOINT_KEYS
from dexteleop.realtime_priority import (
    CONTROL_RT_PRIORITY,
    HELPER_NICE,
    SWITCH_INTERVAL_S,
    ControlThreadScheduling,
    RealtimePhase,
    lower_thread_priority,
)

FPS = 30
P = 1.0 / FPS


def _policy(tid: int = 0) -> tuple[int, int]:
    """(policy without the reset-on-fork flag, priority) of a thread (0: the caller)."""
    if not hasattr(os, "sched_getscheduler"):
        return (0, 0)
    flag = getattr(os, "SCHED_RESET_ON_FORK", 0)
    return (os.sched_getscheduler(tid) & ~flag, os.sched_getparam(tid).sched_priority)


def _fifo_permitted() -> bool:
    probe = ControlThreadScheduling(1)
    try:
        return probe.enter()
    finally:
        probe.leave()


class _Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t

    def sleep(self, dt: float) -> None:
        self.t += dt


class _Robot:
    """Joints and forces only; each ``send_action`` takes the scripted time."""

    def __init__(self, clock: _Clock, durations: dict[int, float], default: float) -> None:
        self.clock, self.durations, self.default, self.n = clock, durations, default, 0
        self.gc_thresholds: list[tuple[int, int, int]] = []
        self.frozen: list[int] = []
        self.switch: list[float] = []
        self.policies: list[tuple[int, int]] = []  # the control thread's, per tick

    def get_observation(self) -> dict[str, float]:
        self.gc_thresholds.append(gc.get_threshold())
        self.switch.append(sys.getswitchinterval())
        self.frozen.append(gc.get_freeze_count())
        return dict.fromkeys(list(JOINT_KEYS) + list(FORCE_KEYS), 0.0)

    def send_action(self, action: dict[str, float]) -> dict[str, float]:
        self.policies.append(_policy())
        self.clock.t += self.durations.get(self.n, self.default)
        self.n += 1
        return action


class _Teleop:
    def send_feedback(self, obs: dict[str, float]) -> None:
        pass

    def get_action(self) -> dict[str, float]:
        return dict.fromkeys(JOINT_KEYS, 0.0)


def _phase(durations: dict[int, float], ticks: int = 20, default: float = 0.4 * P, **kw):
    clock = _Clock()
    robot = _Robot(clock, durations, default)
    loop = RecordLoop(
        robot,
        _Teleop(),
        None,
        fps=FPS,
        num_episodes=1,
        episode_time_s=ticks / FPS,
        reset_time_s=0.0,
        task="t",
        clock=clock,
        sleep=clock.sleep,
        **kw,
    )
    return loop.run_phase(record=True, duration_s=ticks / FPS, episode=0), robot


def test_jitter_shorter_than_a_period_is_absorbed() -> None:
    # One tick 1.9 periods long: the next starts at once and the schedule catches up.
    res, _ = _phase({5: 1.9 * P})
    assert res.dropped == 0 and res.drop_events == []
    assert res.duration_s == pytest.approx(20 * P)


def test_a_long_stall_drops_slots_and_says_when() -> None:
    # 3.5 periods: slots 6 and 7 are gone (the tick ends 2.5 periods after slot 6 began).
    res, _ = _phase({5: 3.5 * P})
    assert res.dropped == 2
    (event,) = res.drop_events
    assert event["tick"] == 5 and event["missed"] == 2
    assert event["tick_ms"] == pytest.approx(1e3 * 3.5 * P, abs=0.01)
    assert event["late_ms"] == pytest.approx(1e3 * 2.5 * P, abs=0.01)
    assert set(event["stage_ms"]) == {"observe", "teleop", "act", "write", "view"}
    assert 0.0 <= event["cpu_ms"] < event["tick_ms"]  # the fake clock's time is not CPU
    assert len(res.tick_cpu_s) == res.ticks


def test_no_full_collection_during_a_phase_and_thresholds_restored() -> None:
    before = gc.get_threshold()
    interval = sys.getswitchinterval()
    _, robot = _phase({})
    assert robot.switch and all(s == SWITCH_INTERVAL_S < interval for s in robot.switch)
    assert sys.getswitchinterval() == interval
    assert all(t[2] > 1000 for t in robot.gc_thresholds)  # generation 2 held off every tick
    assert all(t[:2] == before[:2] for t in robot.gc_thresholds)  # young ones keep running
    # Survivors of set-up were frozen (never scanned again during the phase), then released.
    assert gc.get_threshold() == before and gc.get_freeze_count() < min(robot.frozen)
    _, robot = _phase({}, realtime=False)
    assert all(t == before for t in robot.gc_thresholds)
    assert all(s == interval for s in robot.switch)


def test_realtime_phase_freezes_and_collects_the_phase_leftovers() -> None:
    egc = RealtimePhase()
    gc.collect()
    base = gc.get_freeze_count()
    egc.begin()
    try:
        assert egc.active and gc.get_freeze_count() > base + 1000
        found: list[bool] = []

        class Cycle:
            def __del__(self) -> None:
                found.append(True)

        c = Cycle()
        c.self = c  # garbage only a collection frees
        del c
    finally:
        egc.end()
    assert found == [True]  # end() collected the phase's cyclic garbage
    assert gc.get_freeze_count() <= base and not egc.active


def test_realtime_phase_runs_the_native_thread_pools_single_threaded() -> None:
    import numpy as np  # noqa: F401  (loads OpenBLAS, the pool the control tick uses)
    from threadpoolctl import threadpool_info, threadpool_limits

    with threadpool_limits(limits=2):  # a known starting point on any machine
        before = {p["filepath"]: p["num_threads"] for p in threadpool_info()}
        assert any(p["user_api"] == "blas" for p in threadpool_info())
        phase = RealtimePhase()
        phase.begin()
        try:
            assert all(p["num_threads"] == 1 for p in threadpool_info())
        finally:
            phase.end()
        assert {p["filepath"]: p["num_threads"] for p in threadpool_info()} == before
    with pytest.raises(ValueError, match="native_threads 0"):
        RealtimePhase(native_threads=0)


def _nice(tid: int) -> int:
    return os.getpriority(os.PRIO_PROCESS, tid)


@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="per-thread nice is Linux")
def test_sink_thread_and_the_threads_it_starts_yield_to_the_control_thread() -> None:
    seen: dict[str, int] = {}

    class _Writer:
        def add_frame(self, obs, step, task) -> None:
            # The streaming encoder starts its threads from the first add_frame.
            def enc() -> None:
                seen["encoder"] = _nice(threading.get_native_id())

            t = threading.Thread(target=enc)
            t.start()
            t.join()

        def log_hardware(self, hw) -> None:
            pass

    main = _nice(threading.get_native_id())
    sink = FrameSink(_Writer(), None, nice=HELPER_NICE)
    sink.put(PendingFrame({}, TeleopStep.passthrough([0.0] * len(JOINT_KEYS)), {}, None, True, "t"))
    sink.flush()
    assert sink.native_id is not None
    assert _nice(sink.native_id) == min(19, main + HELPER_NICE)
    sink.close()
    assert seen["encoder"] == min(19, main + HELPER_NICE)
    assert _nice(threading.get_native_id()) == main  # the caller's own priority is kept


def test_priority_is_only_ever_lowered() -> None:
    with pytest.raises(ValueError, match="only lowering"):
        lower_thread_priority(-1)


def test_helper_nice_out_of_range_is_refused(tmp_path) -> None:
    from dexteleop.collector.record.record_config import (
        DexTeleopRecordConfig,
        RecordDatasetConfig,
    )
    from dexteleop.errors import ConfigError

    ds = RecordDatasetConfig(repo_id="local/x", root=tmp_path / "ds", single_task="t")
    with pytest.raises(ConfigError, match="helper_nice=-1"):
        DexTeleopRecordConfig(dataset=ds, helper_nice=-1)


FIFO = getattr(os, "SCHED_FIFO", -1)
needs_fifo = pytest.mark.skipif(
    not _fifo_permitted(), reason="SCHED_FIFO is not permitted to this user or platform"
)


@needs_fifo
def test_the_control_thread_runs_real_time_during_a_phase_and_normal_after() -> None:
    before = _policy()
    res, robot = _phase({})
    assert robot.policies and all(p == (FIFO, CONTROL_RT_PRIORITY) for p in robot.policies)
    assert res.scheduling == f"SCHED_FIFO {CONTROL_RT_PRIORITY}"
    assert _policy() == before  # the save and the collection after a phase are not real-time
    res, robot = _phase({}, rt_priority=0)
    assert all(p == before for p in robot.policies) and res.scheduling == "normal"
    res, robot = _phase({}, realtime=False)
    assert all(p == before for p in robot.policies) and res.scheduling == "normal"


@needs_fifo
def test_only_the_calling_thread_is_raised_and_its_children_do_not_inherit() -> None:
    sched = ControlThreadScheduling(CONTROL_RT_PRIORITY)
    other = threading.Thread(target=threading.Event().wait, args=(2.0,), daemon=True)
    other.start()
    seen: dict[str, tuple[int, int]] = {}
    assert sched.enter() and sched.granted
    try:
        assert _policy() == (FIFO, CONTROL_RT_PRIORITY)
        assert other.native_id is not None and _policy(other.native_id)[0] != FIFO
        # A thread started now (an encoder, a viewer thread) runs at normal priority.
        child = threading.Thread(target=lambda: seen.setdefault("child", _policy()))
        child.start()
        child.join()
    finally:
        sched.leave()
    assert seen["child"][0] != FIFO
    assert _policy()[0] != FIFO and not sched.granted


def test_a_refused_real_time_priority_runs_normal_and_says_why_once(monkeypatch, caplog) -> None:
    if not hasattr(os, "sched_setscheduler"):
        pytest.skip("no sched_setscheduler on this platform")

    def refuse(*args: object) -> None:
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    before = _policy()
    phase = RealtimePhase(rt_priority=CONTROL_RT_PRIORITY)
    with caplog.at_level("WARNING", logger="dexteleop.realtime_priority"):
        for _ in range(2):
            phase.begin()
            assert phase.active and _policy() == before
            phase.end()
    text = phase.scheduling.describe()
    refused = "not permitted (Operation not permitted)"
    assert text == f"normal (SCHED_FIFO {CONTROL_RT_PRIORITY} {refused})"
    warnings = [r.getMessage() for r in caplog.records]
    assert len(warnings) == 1 and "rtprio" in warnings[0] and "--realtime_priority=0" in warnings[0]


def test_realtime_priority_out_of_range_is_refused(tmp_path) -> None:
    from dexteleop.collector.record.record_config import (
        DexTeleopRecordConfig,
        RecordDatasetConfig,
    )
    from dexteleop.errors import ConfigError

    ds = RecordDatasetConfig(repo_id="local/x", root=tmp_path / "ds", single_task="t")
    with pytest.raises(ConfigError, match=r"realtime_priority=120; expected .* \[1, 99\]"):
        DexTeleopRecordConfig(dataset=ds, realtime_priority=120)
    with pytest.raises(ValueError, match="-1"):
        ControlThreadScheduling(-1)
