"""Hub push: LeRobot's own upload is called; offline it fails clearly and keeps the data.

The Hub is never contacted: HfApi is mocked in the success test, and the offline test runs
with HF_HUB_OFFLINE=1 (set by conftest), where huggingface_hub refuses before any request.
"""

from __future__ import annotations

from unittest import mock

import pytest
from huggingface_hub.errors import OfflineModeIsEnabled
from lerobot.datasets.lerobot_dataset import LeRobotDataset
from small_dataset import write_small_dataset

from dexteleop.datasets.hub_push import HubPushError, push_dataset

REPO = "someone/hub_test"


def test_offline_push_fails_clearly_and_keeps_dataset(tmp_path, monkeypatch):
    root = write_small_dataset(tmp_path / "ds", REPO, episodes=1, frames=4)
    before = sorted(p.relative_to(root) for p in root.rglob("*"))
    # Mocked: the real create_repo raises this under HF_HUB_OFFLINE=1; mocking keeps the test
    # independent of how huggingface_hub reads the variable at import time.
    with (
        mock.patch(
            "lerobot.datasets.lerobot_dataset.HfApi.create_repo",
            side_effect=OfflineModeIsEnabled("offline"),
        ),
        pytest.raises(HubPushError, match="offline mode") as err,
    ):
        push_dataset(REPO, root)
    assert str(root) in str(err.value)
    assert sorted(p.relative_to(root) for p in root.rglob("*")) == before
    assert LeRobotDataset(REPO, root=root).num_episodes == 1


def test_no_network_is_a_clear_error(tmp_path):
    import httpx

    root = write_small_dataset(tmp_path / "ds", REPO, episodes=1, frames=4)
    with (
        mock.patch(
            "lerobot.datasets.lerobot_dataset.HfApi.create_repo",
            side_effect=httpx.ConnectError("no route"),
        ),
        pytest.raises(HubPushError, match="no connection"),
    ):
        push_dataset(REPO, root)


def test_push_uses_lerobot_upload(tmp_path):
    root = write_small_dataset(tmp_path / "ds", REPO, episodes=1, frames=4)
    with (
        mock.patch("lerobot.datasets.lerobot_dataset.HfApi") as api,
        mock.patch("lerobot.datasets.lerobot_dataset.create_lerobot_dataset_card") as card,
    ):
        url = push_dataset(REPO, root, private=True, tags=["dexteleop"])
    assert url.endswith(REPO)
    api.return_value.create_repo.assert_called_once()
    kwargs = api.return_value.upload_folder.call_args.kwargs
    assert kwargs["repo_id"] == REPO and kwargs["folder_path"] == root
    assert "images/" in kwargs["ignore_patterns"]
    card.return_value.push_to_hub.assert_called_once()


def test_missing_dataset(tmp_path):
    with pytest.raises(HubPushError, match="no dataset"):
        push_dataset(REPO, tmp_path / "nothing")
