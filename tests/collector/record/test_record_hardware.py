"""Recording on ``backend=real`` with the hardware boundary faked: a protective stop
pauses the episode (frames before and after are kept, the episode is marked), and a dry
run's unsent commands land in the episode MCAP."""

from __future__ import annotations

from functools import partial

import numpy as np
from lerobot.datasets.lerobot_dataset import LeRobotDataset
from playback_teleop import PlaybackTeleop, PlaybackTeleopConfig

from dexteleop.collector.record.record_config import DexTeleopRecordConfig, RecordDatasetConfig
from dexteleop.collector.record.record_session import record
from dexteleop.datasets.episode_writer import read_episode_records
from dexteleop.datasets.raw_stream_logger import HARDWARE_TOPIC
from dexteleop.models.bimanual_scene import ARM_HOME
from dexteleop.robots import DexTeleopBimanual, DexTeleopBimanualConfig
from dexteleop.robots.drivers.backend_factory import make_real_backend
from dexteleop.robots.drivers.fake_rtde import FakeURController, fake_interfaces
from dexteleop.robots.drivers.fake_sharpa import FakeSharpaSdk
from dexteleop.robots.drivers.real_backend_config import RealBackendConfig
from dexteleop.robots.drivers.ur_rtde_arm_driver import URRtdeArmConfig
from dexteleop.tracking.mcap import McapStreamReader

HOSTS = {"left": "10.0.0.1", "right": "10.0.0.2"}


def _robot(dry_run: bool) -> tuple[DexTeleopBimanual, dict[str, FakeURController]]:
    arms = {s: FakeURController(q=np.asarray(ARM_HOME[s])) for s in HOSTS}
    cfg = DexTeleopBimanualConfig(
        backend="real",
        cameras={},  # no video: keeps the test short
        dry_run=dry_run,
        real=RealBackendConfig(
            left_arm=URRtdeArmConfig(host=HOSTS["left"]),
            right_arm=URRtdeArmConfig(host=HOSTS["right"]),
            move_home=False,
        ),
    )
    factory = partial(
        make_real_backend,
        arm_interfaces=fake_interfaces({HOSTS[s]: r for s, r in arms.items()}),
        sharpa_sdk=FakeSharpaSdk(),
        make_cameras=lambda cfgs: {},
    )
    return DexTeleopBimanual(cfg, real_backend=factory), arms


class _StopAt(PlaybackTeleop):
    """Playback that triggers a protective stop on the left arm for ticks [a, b)."""

    def __init__(self, arm: FakeURController, a: int, b: int) -> None:
        super().__init__(PlaybackTeleopConfig())
        self.arm, self.a, self.b = arm, a, b

    def get_action(self):
        if self.tick == self.a:
            self.arm.protective_stop()
        if self.tick == self.b:
            self.arm.clear_stop()
        return super().get_action()


def _cfg(root) -> DexTeleopRecordConfig:
    ds = RecordDatasetConfig(
        repo_id="local/hw",
        root=root,
        num_episodes=1,
        episode_time_s=0.5,
        reset_time_s=0.0,
        single_task="hw",
        fps=30,
    )
    return DexTeleopRecordConfig(
        robot=DexTeleopBimanualConfig(cameras={}), dataset=ds, keyboard=False
    )


def test_protective_stop_pauses_and_marks_the_episode(tmp_path) -> None:
    robot, arms = _robot(dry_run=False)
    teleop = _StopAt(arms["left"], 4, 9)
    summary = record(_cfg(tmp_path / "ds"), robot=robot, teleop=teleop)
    saved = summary.saved[0]
    # The fault is seen on the tick after the stop (ticks 5..9); those frames are paused.
    assert saved.length == 15 - summary.episodes[0].paused_ticks
    assert 4 <= summary.episodes[0].paused_ticks <= 6
    rec = read_episode_records(tmp_path / "ds")[0]
    faults = rec["extra"]["hardware_faults"]
    assert "left_arm: protective_stop" in faults[0]["detail"]
    assert rec["extra"]["paused_ticks"] == summary.episodes[0].paused_ticks
    assert len(LeRobotDataset("local/hw", root=tmp_path / "ds")) == saved.length
    msgs = [
        m.data
        for m in McapStreamReader(tmp_path / "ds" / rec["mcap"]).messages(topics={HARDWARE_TOPIC})
    ]
    assert [m["kind"] for m in msgs] == ["fault", "fault_cleared"]


def test_dry_run_commands_are_in_the_mcap_and_nothing_is_sent(tmp_path) -> None:
    robot, arms = _robot(dry_run=True)
    record(_cfg(tmp_path / "ds"), robot=robot, teleop=PlaybackTeleop(PlaybackTeleopConfig()))
    rec = read_episode_records(tmp_path / "ds")[0]
    msgs = [
        m.data
        for m in McapStreamReader(tmp_path / "ds" / rec["mcap"]).messages(topics={HARDWARE_TOPIC})
    ]
    cmds = [m for m in msgs if m["kind"] == "command"]
    assert len(cmds) == 15 * 4
    left = [m for m in cmds if m["driver"] == "left_arm"]
    assert len(left[0]["q"]) == 6 and left[0]["q"] != left[-1]["q"]  # the sway was logged
    for arm in arms.values():
        assert arm.count("servoJ") == 0
