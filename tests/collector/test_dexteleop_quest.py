"""The teleoperator: tracking -> IK + retargeting -> residual, engagement, lost tracking."""

from __future__ import annotations

import shutil
from collections import deque

import numpy as np
import pytest
from lerobot.teleoperators.teleoperator import Teleoperator
from lerobot.teleoperators.utils import make_teleoperator_from_config

from dexteleop.collector import DexTeleopQuest, DexTeleopQuestConfig
from dexteleop.collector.dexteleop_quest import home_configuration
from dexteleop.configs.residual import ResidualConfig
from dexteleop.errors import ConfigError
from dexteleop.models.bimanual_constants import FORCE_KEYS, HAND_SLICES, JOINT_KEYS
from dexteleop.models.robot_kinematics import RobotKinematics
from dexteleop.retarget.arm_ik import ArmWorkspace
from dexteleop.retarget.operator_calibration import OperatorCalibration
from dexteleop.robots import DexTeleopBimanual, DexTeleopBimanualConfig
from dexteleop.robots.dexteleop_bimanual import rated_joint_velocity
from dexteleop.tasks.scripted_task_operator import make_scripted_operator, nominal_layout
from dexteleop.tracking.coordinate_frames import OperatorToRobotConfig
from dexteleop.tracking.episode_event import EpisodeEvent, EpisodeEventKind
from dexteleop.tracking.tracking_frame import TrackingFrame
from dexteleop.tracking.tracking_source import TrackingSource


class _QueueSource(TrackingSource):
    """Hands out pre-made frames, one per read; ``None`` entries simulate lost tracking."""

    def __init__(self, frames: list[TrackingFrame | None]) -> None:
        super().__init__()
        self.queue = deque(frames)

    def read(self, timeout_s: float = 0.0) -> TrackingFrame | None:
        return self.queue.popleft() if self.queue else None


def _scripted_frames(n: int) -> list[TrackingFrame]:
    cfg = DexTeleopQuestConfig()
    cfg.scripted.imperfections = False
    op = make_scripted_operator(
        cfg.scripted, nominal_layout("ball_assembly"), OperatorToRobotConfig(), clock=lambda: 0.0
    )
    return list(op.frames(n / 30))[:n]


def _as_array(action: dict) -> np.ndarray:
    return np.array([action[k] for k in JOINT_KEYS])


def test_is_a_lerobot_teleoperator_built_by_the_stock_factory() -> None:
    teleop = make_teleoperator_from_config(DexTeleopQuestConfig())
    assert isinstance(teleop, Teleoperator) and isinstance(teleop, DexTeleopQuest)
    assert list(teleop.action_features) == list(JOINT_KEYS)
    assert "right_thumb.force_z" in teleop.feedback_features
    with pytest.raises(ConfigError, match="mcap_path"):
        DexTeleopQuestConfig(source="mcap")
    with pytest.raises(ConfigError, match=r"teleop\.source='glove'"):
        DexTeleopQuestConfig(source="glove")


def test_scripted_teleop_drives_the_robot_smoothly() -> None:
    cfg = DexTeleopQuestConfig(ramp_time_s=1.0)
    rcfg = DexTeleopBimanualConfig(cameras={}, task="ball_assembly")
    with DexTeleopBimanual(rcfg) as robot, DexTeleopQuest(cfg) as teleop:
        teleop.prepare_episode(robot.sim.task.initial_keypoints())
        step_limit = rated_joint_velocity() / 30
        prev = None
        contact_free, touched = 0, False
        for _ in range(90):
            obs = robot.get_observation()
            teleop.send_feedback(obs)
            q = _as_array(teleop.get_action())
            assert np.all(np.isfinite(q))
            assert np.all(q >= robot.limiter.lower - 1e-9) and np.all(
                q <= robot.limiter.upper + 1e-9
            )
            if prev is None:
                # Engaging starts from the measured pose: no jump on the first command.
                q_meas = _as_array(obs)
                assert np.abs(q - q_meas).max() < 0.05
            else:
                assert np.all(np.abs(q - prev) <= step_limit + 1e-6)
            step = teleop.last_step
            touched = touched or any(obs[k] for k in FORCE_KEYS)
            if not touched:
                # No fingertip has touched anything yet: the residual has nothing to
                # correct, so the robot gets the retargeted command itself.
                contact_free += 1
                np.testing.assert_array_equal(step.dq, 0.0)
                np.testing.assert_allclose(q, step.q_tele, atol=1e-9)
            sent = _as_array(robot.send_action(dict(zip(JOINT_KEYS, q, strict=True))))
            np.testing.assert_allclose(sent, q, atol=1e-9)
            prev = q
        assert contact_free > 10
        assert step.human_valid.all() or step.human_valid[1]
        # After the ramp the right palm follows the operator's wrist towards the ball.
        kin = RobotKinematics.default()
        palm = kin.frame_pose(robot.sim.joint_positions(), "right_hand_C_MC")[:3, 3]
        assert (
            np.linalg.norm(palm - kin.frame_pose(home_configuration(), "right_hand_C_MC")[:3, 3])
            > 0.02
        )


def test_lost_tracking_holds_and_return_ramps() -> None:
    frames = _scripted_frames(60)
    lost = 20
    stream: list[TrackingFrame | None] = [*frames[:10], *([None] * lost), *frames[40:]]
    teleop = DexTeleopQuest(DexTeleopQuestConfig(ramp_time_s=0.5), source=_QueueSource(stream))
    teleop.connect()
    actions = [_as_array(teleop.get_action()) for _ in range(len(stream))]
    teleop.disconnect()
    held = np.array(actions[10 : 10 + lost])
    # Lost tracking: the command holds exactly (no drift, no jump to a stale target).
    assert np.abs(held - actions[9]).max() < 1e-9
    # Tracking returns 30 frames later in the script: the command ramps over 0.5 s
    # instead of jumping to where the operator's hand now is.
    after = np.array(actions[10 + lost :])
    jumps = np.abs(np.diff(np.vstack([actions[9 + lost], after]), axis=0)).max(axis=1)
    total = np.abs(after[-1] - actions[9 + lost]).max()
    assert jumps.max() < total / 5 + 1e-6


def _actions(stream: list[TrackingFrame | None], cfg: DexTeleopQuestConfig) -> np.ndarray:
    teleop = DexTeleopQuest(cfg, source=_QueueSource(stream))
    teleop.connect()
    out = np.array([_as_array(teleop.get_action()) for _ in range(len(stream))])
    teleop.disconnect()
    return out


def test_a_few_dropped_frames_hold_then_follow_at_once_without_a_new_ramp() -> None:
    # The engage ramp (0.5 s = 15 ticks) is over by tick 40; frames 40-41 are dropped
    # (67 ms, under ramp_after_gap_s = 0.25 s), frames 42.. are the operator's.
    frames = _scripted_frames(70)
    cfg = DexTeleopQuestConfig(ramp_time_s=0.5, ramp_after_gap_s=0.25)
    ref = _actions(list(frames), cfg)
    got = _actions([*frames[:40], None, None, *frames[42:]], cfg)
    np.testing.assert_array_equal(got[40:42], [got[39], got[39]])  # held during the gap
    # Back on the operator at once: within a few percent of the undropped run (the
    # retargeter's regularisation remembers its last solution, so the difference decays
    # over a few ticks), where a restarted ramp lagged by 0.21 rad, more than the
    # operator's whole motion over the ramp.
    moved = np.abs(ref[45] - got[39]).max()
    assert moved > 0.1  # the operator really moved meanwhile
    assert np.abs(got[42:60] - ref[42:60]).max() < 0.1 * moved
    # A dropout inside the engage ramp neither restarts nor ends it: the command goes on
    # blending (no jump to the target), the ramp ends on time, at tick 15, and the
    # command follows the operator from there. What is left is the retargeter's memory
    # of the missed frame (0.016 rad at tick 6); a restarted ramp lags by 0.43 rad.
    got = _actions([*frames[:5], None, *frames[6:]], cfg)
    assert np.abs(got[6:40] - ref[6:40]).max() < 0.2 * moved
    # A gap longer than ramp_after_gap_s ramps again, and 0 (the scripted operator's
    # default) makes any gap do.
    got = _actions(
        [*frames[:40], None, None, *frames[42:]],
        DexTeleopQuestConfig(ramp_time_s=0.5, ramp_after_gap_s=0.0),
    )
    assert np.abs(got[45] - ref[45]).max() > 0.3 * moved
    with pytest.raises(ConfigError, match="ramp_after_gap_s=-1"):
        DexTeleopQuestConfig(ramp_after_gap_s=-1)


def test_headset_sources_bridge_short_gaps_by_default_and_the_scripted_operator_does_not() -> None:
    # A live or recorded headset drops frames in every grasp, so by default a short gap
    # must not restart the ramp; the scripted operator keeps 0, with which its task
    # scripts and the frozen evaluation were developed. An explicit value wins.
    assert DexTeleopQuestConfig(source="quest").ramp_after_gap_s == 0.25
    assert DexTeleopQuestConfig(source="mcap", mcap_path="x.mcap").ramp_after_gap_s == 0.25
    assert DexTeleopQuestConfig(source="scripted").ramp_after_gap_s == 0.0
    assert DexTeleopQuestConfig(source="quest", ramp_after_gap_s=0.0).ramp_after_gap_s == 0.0
    assert DexTeleopQuestConfig(source="scripted", ramp_after_gap_s=0.1).ramp_after_gap_s == 0.1


def test_gesture_engagement_waits_for_the_operator() -> None:
    frames = _scripted_frames(60)
    cfg = DexTeleopQuestConfig(engage="gesture", ramp_time_s=1.0)
    teleop = DexTeleopQuest(cfg, source=_QueueSource(frames))
    teleop.connect()
    first = [_as_array(teleop.get_action()) for _ in range(10)]
    assert not teleop.last_step.engaged
    assert np.abs(np.array(first) - home_configuration()).max() < 1e-9
    teleop.engage()
    after = np.array([_as_array(teleop.get_action()) for _ in range(50)])
    teleop.disconnect()
    assert teleop.last_step.engaged
    # Engaging ramps from the held pose over 1 s (30 ticks) to the operator's command:
    # the first tick moves 1/30 of the way, the command then follows the operator.
    assert 0.0 < np.abs(after[0] - first[-1]).max() < np.abs(after[29] - first[-1]).max() / 20
    assert np.abs(after[-1] - home_configuration()).max() > 0.05


def test_next_episode_restarts_the_scripted_operator_with_a_new_seed() -> None:
    layout = nominal_layout("ball_assembly")

    def episode(teleop: DexTeleopQuest, index: int) -> np.ndarray:
        teleop.on_episode_start(index, layout)
        hands = []
        for _ in range(40):
            teleop.get_action()
            hands.append(teleop.last_step.human_joints.copy())
        assert teleop.last_step.human_valid.all()  # frames flow at once in every episode
        return np.array(hands)

    with DexTeleopQuest(DexTeleopQuestConfig()) as teleop:
        first, second, again = episode(teleop, 0), episode(teleop, 1), episode(teleop, 0)
    np.testing.assert_allclose(again, first)  # same seed, same stream
    assert np.abs(second - first).max() > 1e-4  # episode 1 draws another seed


def test_live_headset_waits_for_the_engage_gesture_by_default() -> None:
    assert DexTeleopQuestConfig(source="quest").engage == "gesture"
    assert DexTeleopQuestConfig(source="scripted").engage == "auto"
    assert DexTeleopQuestConfig(source="quest", engage="key").engage == "key"


def test_calibrate_writes_the_operator_calibration_and_recreates_its_folder(tmp_path) -> None:
    folder = tmp_path / "calibration" / "teleop"
    teleop = DexTeleopQuest(DexTeleopQuestConfig(id="operator_a", calibration_dir=folder))
    default_right = teleop.operator_calibration.hand_scale["right"]
    teleop.operator_calibration.hand_scale["left"] = 0.8
    # The folder vanished since start-up (a cleaned scratch disk): calibrate makes it again.
    shutil.rmtree(tmp_path / "calibration")
    teleop.calibrate()
    saved = OperatorCalibration.load(folder / "operator_a.json")
    assert saved.hand_scale == {"left": 0.8, "right": default_right}


def test_a_saved_operator_calibration_is_loaded_at_start_up(tmp_path) -> None:
    cfg = DexTeleopQuestConfig(id="operator_a", calibration_dir=tmp_path)
    teleop = DexTeleopQuest(cfg)
    teleop.operator_calibration.hand_scale["left"] = 0.8
    teleop.calibrate()
    again = DexTeleopQuest(DexTeleopQuestConfig(id="operator_a", calibration_dir=tmp_path))
    assert again.operator_calibration.hand_scale["left"] == 0.8


def test_connect_without_an_episode_streams_the_configured_seed() -> None:
    def hands(seed_offset: int | None) -> np.ndarray:
        with DexTeleopQuest(DexTeleopQuestConfig()) as teleop:
            if seed_offset is not None:
                teleop.prepare_episode(None, seed_offset=seed_offset)
            out = []
            for _ in range(40):
                teleop.get_action()
                out.append(teleop.last_step.human_joints.copy())
        return np.array(out)

    plain = hands(None)
    # ``scripted.seed + 0`` until an episode asks for another offset.
    np.testing.assert_allclose(plain, hands(0))
    assert np.abs(plain - hands(1)).max() > 1e-4


def _feedback(q: np.ndarray, tip: str, force: np.ndarray, point: np.ndarray) -> dict:
    obs = {f"{k}": float(v) for k, v in zip(JOINT_KEYS, q, strict=True)}
    for key in FORCE_KEYS:
        obs[key] = 0.0
        obs[key.replace(".force_", ".contact_")] = 0.0
    for a, f, p in zip("xyz", force, point, strict=True):
        obs[f"{tip}.force_{a}"] = float(f)
        obs[f"{tip}.contact_{a}"] = float(p)
    return obs


def test_the_configured_residual_method_is_the_one_that_runs() -> None:
    # One fingertip pressed at 3 f_max: the QP residual opens it, "none" passes q_tele on.
    frames = _scripted_frames(3)
    dq = {}
    for method in ("dexteleop", "none"):
        cfg = DexTeleopQuestConfig(residual=ResidualConfig(method=method))
        teleop = DexTeleopQuest(cfg, source=_QueueSource(frames))
        teleop.connect()
        teleop.get_action()
        f_max = cfg.residual.f_max
        q = teleop.last_step.q_final
        teleop.send_feedback(
            _feedback(q, "right_index", np.array([0.0, 0.0, 3 * f_max]), np.array([0.5, -0.2, 1.0]))
        )
        teleop.get_action()
        dq[method] = teleop.last_step.dq
        teleop.disconnect()
    np.testing.assert_array_equal(dq["none"], 0.0)
    assert np.abs(dq["dexteleop"]).max() > 1e-4


def test_stop_gesture_disengages_and_holds_the_last_command() -> None:
    frames = _scripted_frames(60)
    source = _QueueSource(frames)
    teleop = DexTeleopQuest(DexTeleopQuestConfig(engage="gesture", ramp_time_s=0.0), source=source)
    teleop.connect()
    for _ in range(3):
        teleop.get_action()
    assert teleop.last_step.engaged is False and teleop.last_step.events == []
    source._push_event(EpisodeEvent(EpisodeEventKind.START, 0.0, 0.0))
    teleop.get_action()
    assert teleop.last_step.engaged is True and teleop.last_step.events == ["start"]
    moving = [_as_array(teleop.get_action()) for _ in range(20)]
    assert np.abs(moving[-1] - moving[0]).max() > 1e-3  # following the operator
    source._push_event(EpisodeEvent(EpisodeEventKind.STOP, 0.0, 0.0))
    stopped = _as_array(teleop.get_action())
    step = teleop.last_step
    # The dataset stores float(engaged): exactly False, and the event is recorded.
    assert step.engaged is False and step.events == ["stop"]
    held = np.array([_as_array(teleop.get_action()) for _ in range(20)])
    teleop.disconnect()
    np.testing.assert_array_equal(stopped, moving[-1])
    np.testing.assert_array_equal(held - moving[-1], 0.0)


def test_tracking_quality_counts_lost_time_in_control_ticks() -> None:
    # 10 tracked ticks, then 30 without frames. At 30 Hz with tracking_lost_s = 0.25 a tick
    # k (t = k / 30 s) still counts as tracked while (k - 10) / 30 <= 0.25, i.e. k <= 17:
    # 17 tracked ticks, 23 lost ones = 23 / 30 s.
    frames = _scripted_frames(10)
    cfg = DexTeleopQuestConfig()
    assert (cfg.fps, cfg.tracking_lost_s) == (30, 0.25)
    for episode in (False, True):
        teleop = DexTeleopQuest(cfg, source=_QueueSource(list(frames)))
        teleop.connect()
        if episode:
            teleop.prepare_episode(None)  # the episode's counters start afresh, same period
        for _ in range(40):
            teleop.get_action()
        quality = teleop.tracking_quality()
        teleop.disconnect()
        assert (quality.ticks, quality.tracked_ticks, quality.frames_used) == (40, 17, 10)
        assert quality.lost_time_s == pytest.approx(23 / 30, abs=1e-12)
        assert quality.summary()["tracking_lost_s"] == 0.767


def test_hand_speed_limit_counts_the_time_since_that_hands_last_frame() -> None:
    # The smooth preset caps each finger joint at max_speed * dt, dt the time since the
    # hand's previous frame. After 20 ticks without tracking the script's right hand has
    # closed further than one tick's cap (7.5 rad/s / 30 Hz = 0.25 rad): the command
    # catches up at once (21 ticks' worth allowed), instead of crawling at 0.25 rad per tick.
    frames = _scripted_frames(62)
    gap = 20
    stream = [*frames[:40], *([None] * gap), frames[40 + gap]]
    cfg = DexTeleopQuestConfig(retarget_preset="dexpilot_pip_smooth", ramp_time_s=0.0)
    teleop = DexTeleopQuest(cfg, source=_QueueSource(stream))
    teleop.connect()
    q_tele = []
    for _ in stream:
        teleop.get_action()
        q_tele.append(teleop.last_step.q_tele.copy())
    teleop.disconnect()
    hand = HAND_SLICES["right"]
    steps = np.abs(np.diff(np.array(q_tele)[:40, hand], axis=0)).max(axis=1)
    assert steps.max() <= 7.5 / 30 + 1e-9  # while tracked: at most one tick's cap per tick
    jump = np.abs(q_tele[-1][hand] - q_tele[39][hand]).max()
    assert 7.5 / 30 + 0.05 < jump <= 7.5 * (gap + 1) / 30


def test_before_the_first_tick_there_is_no_step() -> None:
    # The record loop falls back to the action itself when a teleop has no step yet.
    teleop = DexTeleopQuest(DexTeleopQuestConfig(), source=_QueueSource(_scripted_frames(1)))
    assert teleop.last_step is None
    teleop.connect()
    assert teleop.last_step is None
    teleop.get_action()
    teleop.disconnect()
    assert teleop.last_step is not None and teleop.last_step.human_valid.all()
    assert teleop.last_step.human_valid.dtype == np.bool_  # TeleopStep's documented type


def test_its_name_shows_the_id_only_when_there_is_one(tmp_path) -> None:
    assert str(DexTeleopQuest(DexTeleopQuestConfig())) == "DexTeleopQuest"
    cfg = DexTeleopQuestConfig(id="op_a", calibration_dir=tmp_path)
    assert str(DexTeleopQuest(cfg)) == "DexTeleopQuest 'op_a'"


def test_a_saved_calibration_reaches_the_retargeters_and_the_arm_ik(tmp_path) -> None:
    cfg = DexTeleopQuestConfig(id="operator_b", calibration_dir=tmp_path)
    teleop = DexTeleopQuest(cfg)
    teleop.operator_calibration.hand_scale["left"] = 0.8
    teleop.operator_calibration.workspace["left"] = ArmWorkspace((0.05, 0.0, -0.02), 1.25)
    teleop.calibrate()
    again = DexTeleopQuest(DexTeleopQuestConfig(id="operator_b", calibration_dir=tmp_path))
    default = DexTeleopQuest(DexTeleopQuestConfig())
    assert again.retargeters["left"].hand_scale == 0.8
    assert again.retargeters["right"].hand_scale == default.retargeters["right"].hand_scale
    assert again.arm_ik["left"].workspace == ArmWorkspace((0.05, 0.0, -0.02), 1.25)
    assert again.arm_ik["right"].workspace == ArmWorkspace()


def test_mcap_replay_runs_at_its_speed_on_the_control_tick_clock(tmp_path) -> None:
    # Replayed at 2x on the tick clock (tick k at k / 30 s), the frame used on tick 10 was
    # recorded 2 * 9 / 30 = 0.6 s after the first one, however fast the loop runs.
    from dexteleop.datasets.mcap import McapStreamWriter

    path = tmp_path / "op.mcap"
    with McapStreamWriter(path) as w:
        for f in _scripted_frames(60):
            w.write_frame(f)
    cfg = DexTeleopQuestConfig(source="mcap", mcap_path=path, mcap_speed=2.0)
    with DexTeleopQuest(cfg) as teleop:
        times = []
        for _ in range(10):
            teleop.get_action()
            times.append(teleop.last_step.frame_time)
    assert times[-1] - times[0] == pytest.approx(0.6, abs=0.5 / 30)


def test_contact_jacobians_are_taken_at_the_measured_joints() -> None:
    # The robot lags its command: the feedback's joints, not the last command, locate the
    # contact, so the Jacobians must be evaluated there.
    frames = _scripted_frames(3)
    teleop = DexTeleopQuest(DexTeleopQuestConfig(), source=_QueueSource(frames))
    teleop.connect()
    teleop.get_action()
    lagging = teleop.last_step.q_final.copy()
    lagging[HAND_SLICES["right"]] += 0.3
    seen = []
    compute = teleop._jacobians.compute
    teleop._jacobians.compute = lambda q, p: seen.append(np.array(q)) or compute(q, p)
    teleop.send_feedback(
        _feedback(lagging, "right_index", np.array([0.0, 0.0, 2.0]), np.array([0.5, -0.2, 1.0]))
    )
    teleop.get_action()
    teleop.disconnect()
    assert len(seen) == 1
    np.testing.assert_array_equal(seen[0], lagging)


def test_ticks_before_the_first_tracked_frame_count_as_lost() -> None:
    # 5 ticks without frames, then 10 tracked: only the 10 (and the 0.25 s = 7 ticks after
    # them, still within tracking_lost_s) count as tracked.
    frames = _scripted_frames(10)
    teleop = DexTeleopQuest(DexTeleopQuestConfig(), source=_QueueSource([None] * 5 + frames))
    teleop.connect()
    for _ in range(5 + 10 + 10):
        teleop.get_action()
    quality = teleop.tracking_quality()
    teleop.disconnect()
    assert (quality.ticks, quality.tracked_ticks) == (25, 17)


def test_the_scripted_operator_stands_where_the_teleop_thinks_the_headset_is() -> None:
    # The scripted operator plans in robot world and sends headset-frame frames; the teleop
    # maps them back with its own operator placement. Wherever the headset is placed, the
    # hands then land on the same world positions, so the robot gets the same command.
    human = []
    for translation, yaw in (((-0.2, 0.0, -0.25), 0.0), ((0.3, 0.2, -0.1), 0.4)):
        cfg = DexTeleopQuestConfig(operator_translation=translation, operator_yaw=yaw)
        teleop = DexTeleopQuest(cfg)
        teleop.prepare_episode(nominal_layout("ball_assembly"))
        teleop.connect()
        for _ in range(15):  # 0.5 s: past the latency and a start-up dropout
            teleop.get_action()
        human.append(teleop.last_step.human_joints.copy())
        teleop.disconnect()
    assert np.abs(human[0]).max() > 0.1  # tracked hands, not zeros
    np.testing.assert_allclose(human[0], human[1], atol=1e-9)


class _EpochSource(_QueueSource):
    """A queue source whose stream restarts (a new page, a seek) before frame ``at``."""

    def __init__(self, frames: list[TrackingFrame | None], at: int) -> None:
        super().__init__(frames)
        self.reads, self.at = 0, at

    def read(self, timeout_s: float = 0.0) -> TrackingFrame | None:
        self.reads += 1
        if self.reads == self.at + 1:
            self._epoch += 1
        return super().read(timeout_s)


def test_the_first_frame_of_a_new_stream_is_still_speed_limited() -> None:
    # A new stream 1.2 s further on in the script, straight after the old one: the smooth
    # preset's joint speed limit (7.5 rad/s) caps the first new frame at one tick's step,
    # even though that hand has no previous frame time in the new stream.
    frames = _scripted_frames(80)
    cfg = DexTeleopQuestConfig(retarget_preset="dexpilot_pip_smooth", ramp_time_s=0.0)
    teleop = DexTeleopQuest(cfg, source=_EpochSource([*frames[:20], frames[56]], at=20))
    teleop.connect()
    q_tele = []
    for _ in range(21):
        teleop.get_action()
        q_tele.append(teleop.last_step.q_tele.copy())
    teleop.disconnect()
    hand = HAND_SLICES["right"]
    jump = np.abs(q_tele[20][hand] - q_tele[19][hand]).max()
    assert jump == pytest.approx(7.5 / 30, abs=1e-9)  # capped, and there was more to move


def test_each_tracked_human_hand_is_stored_under_its_own_side() -> None:
    """``last_step.human_joints[k]`` is side k's tracked hand in the robot world (left 0,
    right 1): a swap would silently mirror every dataset's human hands."""
    from dexteleop.tracking.coordinate_frames import xr_to_world
    from dexteleop.tracking.tracking_frame import HandFrame

    frame = _scripted_frames(1)[0]
    only_left = frame.replace(right=HandFrame.untracked("right"))
    only_right = frame.replace(left=HandFrame.untracked("left"))
    cfg = DexTeleopQuestConfig()
    world = xr_to_world(frame, OperatorToRobotConfig(cfg.operator_translation, cfg.operator_yaw))
    for sent, side in ((only_left, 0), (only_right, 1)):
        teleop = DexTeleopQuest(cfg, source=_QueueSource([sent]))
        teleop.connect()
        try:
            teleop.get_action()
            step = teleop.last_step
        finally:
            teleop.disconnect()
        assert step.human_valid.tolist() == [side == 0, side == 1]
        expected = (world.left, world.right)[side].joint_positions
        np.testing.assert_allclose(step.human_joints[side], expected, atol=1e-12)
        assert not step.human_joints[1 - side].any()  # the untracked side stays empty
    # The two hands differ, so a swap cannot go unnoticed.
    assert np.abs(world.left.joint_positions - world.right.joint_positions).max() > 0.1
