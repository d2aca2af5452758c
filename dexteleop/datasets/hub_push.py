"""Push a recorded dataset to the Hugging Face Hub with LeRobot's own ``push_to_hub``.

Failures (no network, offline mode, no token, Hub errors) raise :class:`HubPushError`
with the cause and the command to retry; the local dataset is never touched.
"""

from __future__ import annotations

import logging
from pathlib import Path

from dexteleop.errors import RecordingError

logger = logging.getLogger(__name__)


class HubPushError(RecordingError):
    """The dataset could not be uploaded; the local copy is intact."""


def push_dataset(
    repo_id: str,
    root: str | Path,
    *,
    private: bool = False,
    tags: list[str] | None = None,
    push_videos: bool = True,
) -> str:
    """Upload the dataset at ``root`` as ``repo_id``; returns its Hub URL.

    The episode MCAP files under ``raw/`` and the ``meta/dexteleop*`` files go along: LeRobot
    uploads the whole folder except ``images/``.
    """
    import httpx
    from huggingface_hub.errors import HfHubHTTPError, LocalTokenNotFoundError, OfflineModeIsEnabled
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    root = Path(root)
    if not (root / "meta/info.json").is_file():
        raise HubPushError(f"no dataset to push at {str(root)!r} (no meta/info.json)")
    dataset = LeRobotDataset(repo_id, root=root)
    retry = (
        'python -c "from dexteleop.datasets.hub_push import push_dataset; '
        f'push_dataset({repo_id!r}, {str(root)!r})"'
    )
    try:
        dataset.push_to_hub(private=private, tags=tags, push_videos=push_videos)
    except OfflineModeIsEnabled as e:
        raise HubPushError(
            f"cannot push {repo_id!r}: Hugging Face Hub offline mode is on (HF_HUB_OFFLINE=1): "
            f"{e}. The dataset is kept at {str(root)!r}; unset HF_HUB_OFFLINE and retry "
            f"({retry})."
        ) from e
    except LocalTokenNotFoundError as e:
        raise HubPushError(
            f"cannot push {repo_id!r}: not logged in to the Hub (run `hf auth login`). "
            f"The dataset is kept at {str(root)!r}."
        ) from e
    except HfHubHTTPError as e:
        raise HubPushError(
            f"cannot push {repo_id!r}: the Hub refused the upload: {e}. The dataset is kept at "
            f"{str(root)!r}."
        ) from e
    except (httpx.TransportError, ConnectionError, TimeoutError, OSError) as e:
        raise HubPushError(
            f"cannot push {repo_id!r}: no connection to the Hugging Face Hub "
            f"({type(e).__name__}: {e}). The dataset is kept at {str(root)!r}; retry when "
            f"online ({retry})."
        ) from e
    url = f"https://huggingface.co/datasets/{repo_id}"
    logger.info("pushed %s to %s", root, url)
    return url
