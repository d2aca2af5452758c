"""The in-memory low-dimensional dataset gives LeRobot's own items, item for item."""

from __future__ import annotations

import pytest
import torch
from policy_test_data import write_tactile_dataset

from dexteleop.datasets.dataset_schema import ACTIVATION, FORCE, STATE
from dexteleop.errors import ConfigError
from dexteleop.policies.in_memory_frames import InMemoryFrames

# The training's windows: two observation steps, a 5-step action chunk reaching past the
# episode's end (padding) and one step before its start.
WINDOWS = {STATE: [-1 / 30, 0.0], FORCE: [-1 / 30, 0.0], ACTIVATION: [-2 / 30, 0.0]}
WINDOWS["action"] = [i / 30 for i in range(-1, 4)]


@pytest.fixture(scope="module")
def root(tmp_path_factory: pytest.TempPathFactory):
    return write_tactile_dataset(tmp_path_factory.mktemp("frames") / "ds", "local/frames")


def _assert_same(a: dict, b: dict) -> None:
    assert set(a) == set(b)
    for key, value in a.items():
        if isinstance(value, torch.Tensor):
            assert value.dtype == b[key].dtype and value.shape == b[key].shape, key
            assert torch.equal(value, b[key]), key
        else:
            assert value == b[key], key


@pytest.mark.parametrize("episodes", [None, [1]])
def test_items_equal_lerobots_at_every_frame(root, episodes) -> None:
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset("local/frames", root=root, delta_timestamps=WINDOWS, episodes=episodes)
    frames = InMemoryFrames(ds)
    assert len(frames) == len(ds) == (16 if episodes is None else 8)
    pads = 0
    for i in range(len(ds)):  # every frame, episode starts and ends included
        item = frames[i]
        _assert_same(ds[i], item)
        pads += int(item["action_is_pad"].any())
    assert pads > 0  # the windows did reach past the episodes' ends
    assert frames.num_episodes == ds.num_episodes  # the rest is LeRobot's dataset's


def test_a_dataset_with_videos_is_refused(tmp_path) -> None:
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    video_root = write_tactile_dataset(tmp_path / "v", "local/video", images=True)
    with pytest.raises(ConfigError, match=r"low-dimensional datasets only.*observation\.images"):
        InMemoryFrames(LeRobotDataset("local/video", root=video_root))
