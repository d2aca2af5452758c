"""The record loop on the simulated robot with the playback test double.

Covers: feedback every tick, gesture re-record discards, timers drive episodes, the stock
loader reads the result, the MCAP per episode, the .rrd, and draccus flag parsing.
"""

from __future__ import annotations

import io

import draccus
import numpy as np
import pytest
from lerobot.datasets.lerobot_dataset import LeRobotDataset
from playback_teleop import PlaybackTeleop, PlaybackTeleopConfig

from dexteleop.collector.record.episode_control import EpisodeControl
from dexteleop.collector.record.record_config import DexTeleopRecordConfig, RecordDatasetConfig
from dexteleop.collector.record.record_session import record
from dexteleop.collector.record.status_line import RecordStatus, StatusLine
from dexteleop.datasets.episode_writer import read_episode_records
from dexteleop.errors import ConfigError
from dexteleop.robots import DexTeleopBimanualConfig, SimCameraConfig

REPO = "local/record_test"


def _cfg(root, **kw) -> DexTeleopRecordConfig:
    robot = DexTeleopBimanualConfig(cameras={"head": SimCameraConfig(64, 48)})
    ds = RecordDatasetConfig(
        repo_id=REPO,
        root=root,
        num_episodes=2,
        episode_time_s=0.5,
        reset_time_s=0.1,
        single_task="sway",
    )
    return DexTeleopRecordConfig(robot=robot, dataset=ds, keyboard=False, **kw)


@pytest.mark.slow
def test_session_with_gesture_rerecord(tmp_path):
    import rerun.experimental as rrx

    root = tmp_path / "ds"
    rrd = tmp_path / "view.rrd"
    teleop = PlaybackTeleop(PlaybackTeleopConfig(events="5:rerecord"))
    summary = record(_cfg(root, rrd_path=rrd), teleop=teleop)
    assert summary.rerecorded == 1
    assert [s.length for s in summary.saved] == [15, 15]
    assert teleop.episode_starts == [0, 0, 1]  # episode 0 started twice (re-recorded)
    assert teleop.feedback_count == teleop.tick  # feedback on every tick
    ds = LeRobotDataset(REPO, root=root)
    assert ds.num_episodes == 2 and len(ds) == 30
    item = ds[0]
    np.testing.assert_allclose(
        (item["action"] - item["teleop.q_tele"]).numpy(), item["teleop.dq"].numpy(), atol=1e-6
    )
    assert float(item["teleop.latency"]) == pytest.approx(0.012)
    records = read_episode_records(root)
    # Each episode says how its control thread was scheduled (the loop's own record of it).
    assert [r["extra"]["control_scheduling"] for r in records] == [
        e.scheduling for e in summary.episodes if e is not summary.episodes[0]
    ]
    assert [r["mcap"] for r in records] == [
        "raw/episode_000000.mcap",
        "raw/episode_000001.mcap",
    ]
    assert sorted(p.name for p in (root / "raw").iterdir()) == [
        "episode_000000.mcap",
        "episode_000001.mcap",
    ]
    paths = {str(p) for p in rrx.RrdReader(str(rrd)).store().schema().entity_paths()}
    for expected in ("/world/robot/capsules", "/world/tactile/forces", "/cameras/head"):
        assert expected in paths, sorted(paths)[:20]


def test_draccus_flags_and_teleop_registry(tmp_path):
    args = [
        "--robot.type=dexteleop_bimanual",
        "--robot.cameras={}",
        "--teleop.type=playback_double",
        "--teleop.events=3:stop",
        f"--dataset.root={tmp_path / 'ds'}",
        "--dataset.repo_id=local/flags",
        "--dataset.num_episodes=3",
        "--dataset.episode_time_s=2",
        "--dataset.reset_time_s=0",
        "--dataset.single_task=hello",
        "--dataset.vcodec=h264",
        "--resume=false",
        "--display_data=false",
        f"--rrd_path={tmp_path / 'x.rrd'}",
    ]
    cfg = draccus.parse(DexTeleopRecordConfig, args=args)
    assert isinstance(cfg.teleop, PlaybackTeleopConfig) and cfg.teleop.events == "3:stop"
    assert cfg.dataset.num_episodes == 3 and cfg.dataset.push_to_hub is False
    assert cfg.robot.cameras == {}
    with pytest.raises(ConfigError, match=r"robot\.fps"):
        DexTeleopRecordConfig(dataset=RecordDatasetConfig(fps=15))


def test_keyboard_and_gesture_mapping():
    c = EpisodeControl()
    c.on_key("right")
    assert c.end_phase and not c.rerecord and not c.quit
    c.new_phase()
    c.on_key("r")
    assert c.rerecord
    c.new_phase()
    c.on_gestures(["stop"])
    assert c.end_phase and not c.rerecord
    c.new_phase()
    c.on_gestures(["rerecord"])
    assert c.end_phase and c.rerecord and not c.quit
    # A stop gesture saves the episode ("next"); a start gesture only ends a reset period.
    assert c.log[-2:] == [("next", "gesture"), ("rerecord", "gesture")]
    c.on_key("esc")
    assert c.quit
    c.new_phase()
    assert c.quit and not c.end_phase


def test_engage_key_toggles_the_teleop_without_ending_the_episode():
    from dexteleop.collector import DexTeleopQuest, DexTeleopQuestConfig
    from dexteleop.collector.record.record_loop import RecordLoop
    from dexteleop.robots import DexTeleopBimanual

    c = EpisodeControl()
    c.on_key("e")
    assert not c.end_phase and c.pop_engage_toggle() and not c.pop_engage_toggle()
    c.on_key("e")
    c.on_key("e")
    assert not c.pop_engage_toggle()  # pressed twice: back where it was
    teleop = DexTeleopQuest(DexTeleopQuestConfig(engage="key"))
    with DexTeleopBimanual(DexTeleopBimanualConfig(cameras={}, task="ball_assembly")) as robot:
        teleop.connect()
        loop = RecordLoop(
            robot,
            teleop,
            None,
            fps=30,
            num_episodes=1,
            episode_time_s=1.0,
            reset_time_s=0.0,
            task="x",
            control=c,
        )
        loop.tick(record=False)
        assert not teleop.last_step.engaged
        c.on_key("e")
        loop.tick(record=False)
        assert teleop.last_step.engaged and not c.end_phase
        teleop.disconnect()


def test_status_line_text():
    out = io.StringIO()
    line = StatusLine(out, log_every_s=0.0)
    line.update(RecordStatus("record", 1, 4, 12.3, 60, 29.9, 2, 4.25, 11.0))
    assert "ep 2/4" in out.getvalue() and "29.9 Hz" in out.getvalue()
    assert "dropped 2" in out.getvalue() and "peak  4.25 N" in out.getvalue()
