"""Tactile images as policy input: the mosaic, its statistics, the view, a tiny training."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import torch
from policy_test_data import IMAGE_CAMERA, write_tactile_dataset

from dexteleop.datasets.dataset_schema import DEFORM_IMAGE_KEYS
from dexteleop.errors import ConfigError
from dexteleop.policies.tactile_images import (
    MOSAIC_SIZE,
    TACTILE_IMAGE,
    pooled_image_stats,
    tactile_image_stats,
    tactile_mosaic,
)
from dexteleop.policies.tactile_view import TactileMetadata, TactileTrainingView

REPO_ID = "local/tactile_images"


@pytest.fixture(scope="module")
def image_dataset_root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_tactile_dataset(tmp_path_factory.mktemp("ti") / "ds", REPO_ID, images=True)


@pytest.fixture(scope="module")
def image_dataset(image_dataset_root: Path):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    history = [-1 / 30, 0.0]
    return LeRobotDataset(
        REPO_ID,
        root=image_dataset_root,
        delta_timestamps={k: history for k in DEFORM_IMAGE_KEYS},
        video_backend="pyav",
    )


def _tiles(n: int = 10, lead: tuple[int, ...] = (2,), h: int = 4, w: int = 6) -> list:
    # Map i is filled with i + 1 (channel c adds c / 10): every tile and channel is tellable.
    chans = torch.arange(3, dtype=torch.float32).view(3, 1, 1) / 10
    return [(i + 1 + chans).expand(*lead, 3, h, w).clone() for i in range(n)]


def test_mosaic_tiles_left_hand_on_top_thumb_to_pinky() -> None:
    maps = _tiles()
    mosaic = tactile_mosaic(maps)
    assert mosaic.shape == (2, 3, 8, 30)  # history kept; 2 rows x 5 columns of 4x6 tiles
    for r in range(2):
        for c in range(5):
            tile = mosaic[..., r * 4 : (r + 1) * 4, c * 6 : (c + 1) * 6]
            torch.testing.assert_close(tile, maps[5 * r + c])
    # Unbatched (3, h, w) maps, and shrinking: each output pixel the average of its tile.
    small = tactile_mosaic([m[0] for m in maps], size=(2, 5))
    assert small.shape == (3, 2, 5)
    expected = torch.stack([m[0, :, 0, 0] for m in maps], dim=-1).reshape(3, 2, 5)
    torch.testing.assert_close(small, expected)
    assert tactile_mosaic(maps, size=IMAGE_CAMERA).shape == (2, 3, *IMAGE_CAMERA)
    # uint8 maps (LeRobot's training decodes video as uint8) stay uint8, rounded.
    as_bytes = [(20 * m[0]).to(torch.uint8) for m in maps]
    small_bytes = tactile_mosaic(as_bytes, size=(2, 5))
    assert small_bytes.dtype == torch.uint8
    torch.testing.assert_close(small_bytes, (20 * expected).round().to(torch.uint8))
    g = torch.Generator().manual_seed(0)
    noisy = [torch.randint(0, 256, (3, 8, 8), dtype=torch.uint8, generator=g) for _ in range(10)]
    as_float = tactile_mosaic([m.float() for m in noisy], size=(5, 7))
    torch.testing.assert_close(
        tactile_mosaic(noisy, size=(5, 7)), as_float.round().to(torch.uint8), atol=0, rtol=0
    )
    with pytest.raises(ConfigError, match="10 fingertip maps"):
        tactile_mosaic(maps[:9])


def _lerobot_stats(x: np.ndarray) -> dict[str, np.ndarray]:
    # As LeRobot stores a video key's statistics: per channel, shape (3, 1, 1).
    from lerobot.datasets.compute_stats import get_feature_stats

    stats = get_feature_stats(x, axis=(0, 2, 3), keepdims=True)
    return {k: v if k == "count" else v[0] for k, v in stats.items()}


@pytest.mark.parametrize("frames", [[5] * 10, [2, 9, 4, 4, 1, 7, 3, 3, 8, 5]])
def test_pooled_stats_are_those_of_the_concatenated_pixels(frames: list[int]) -> None:
    rng = np.random.default_rng(1)
    images = [
        rng.uniform(0, 1, size=(n, 3, 6, 6)) ** (1 + i) * (0.5 + 0.05 * i)
        for i, n in enumerate(frames)
    ]
    out = pooled_image_stats([_lerobot_stats(x) for x in images])
    # Per channel over every pixel of every frame of the ten maps, shaped (3, 1, 1).
    every = np.concatenate(images).transpose(1, 0, 2, 3).reshape(3, -1, 1)
    assert out["mean"].shape == (3, 1, 1)
    np.testing.assert_allclose(out["mean"], every.mean(axis=1, keepdims=True), rtol=1e-10)
    np.testing.assert_allclose(out["std"], every.std(axis=1, keepdims=True), rtol=1e-10)
    np.testing.assert_array_equal(out["min"], every.min(axis=1, keepdims=True))
    np.testing.assert_array_equal(out["max"], every.max(axis=1, keepdims=True))
    assert out["count"] == [sum(frames)]
    assert out["q01"].shape == (3, 1, 1)


def test_constant_maps_get_the_pixel_range() -> None:
    zero = {"mean": np.zeros((3, 1, 1)), "std": np.zeros((3, 1, 1))}
    zero |= {"min": np.zeros((3, 1, 1)), "max": np.zeros((3, 1, 1)), "count": np.array([4])}
    out = tactile_image_stats(dict.fromkeys(DEFORM_IMAGE_KEYS, zero))
    np.testing.assert_array_equal(out["std"], np.ones((3, 1, 1)))
    np.testing.assert_array_equal(out["max"], np.ones((3, 1, 1)))


def test_view_exposes_the_mosaic_at_the_camera_size(image_dataset) -> None:
    view = TactileTrainingView(image_dataset, tactile=False, tactile_images=True)
    ft = view.meta.features[TACTILE_IMAGE]
    assert ft["shape"] == (*IMAGE_CAMERA, 3) and ft["dtype"] == "video"
    assert not any(k.startswith("observation.tactile.") for k in view.meta.features)
    assert view.meta.camera_keys == ["observation.images.head", TACTILE_IMAGE]
    np.testing.assert_array_equal(
        view.meta.stats[TACTILE_IMAGE]["mean"],
        pooled_image_stats([image_dataset.meta.stats[k] for k in DEFORM_IMAGE_KEYS])["mean"],
    )
    item, raw = view[7], image_dataset[7]
    assert item[TACTILE_IMAGE].shape == (2, 3, *IMAGE_CAMERA)
    expected = tactile_mosaic([raw[k] for k in DEFORM_IMAGE_KEYS], IMAGE_CAMERA)
    torch.testing.assert_close(item[TACTILE_IMAGE], expected)
    # Only the left index map (row 0, column 1) is pressed, harder in the later frame.
    left_index = item[TACTILE_IMAGE][..., :12, 6:13].mean(dim=(-3, -2, -1))
    assert left_index[1] > left_index[0] > 0.05
    assert item[TACTILE_IMAGE][..., 12:, :].max() < 0.05  # right hand untouched
    assert item[f"{TACTILE_IMAGE}_is_pad"].tolist() == [False, False]
    assert not any(k.startswith("observation.tactile.") for k in item)
    assert TACTILE_IMAGE not in TactileTrainingView(image_dataset, tactile=False)[0]


def test_without_cameras_the_mosaic_keeps_full_resolution() -> None:
    video = {"dtype": "video", "shape": (240, 240, 3), "names": ["height", "width", "channels"]}
    stat = {k: np.full((3, 1, 1), 0.5) for k in ("mean", "std", "min", "max")}
    meta = SimpleNamespace(
        repo_id="local/x",
        features=dict.fromkeys(DEFORM_IMAGE_KEYS, video),
        stats=dict.fromkeys(DEFORM_IMAGE_KEYS, stat),
    )
    out = TactileMetadata(meta, tactile=False, tactile_images=True)
    assert out.tactile_image_size == MOSAIC_SIZE == (480, 1200)
    assert out.features[TACTILE_IMAGE]["shape"] == (480, 1200, 3)


def test_dataset_without_maps_fails_naming_its_tactile_keys(tmp_path: Path) -> None:
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    root = write_tactile_dataset(tmp_path / "plain", "local/plain")
    ds = LeRobotDataset("local/plain", root=root)
    with pytest.raises(ConfigError, match=r"--tactile_images.*observation\.tactile\.force"):
        TactileTrainingView(ds, tactile=True, tactile_images=True)


@pytest.fixture(scope="module")
def image_policy(image_dataset_root: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    from dexteleop.cli.train import main as train_main

    out = tmp_path_factory.mktemp("train") / "images"
    train_main(
        [
            "--preset=cpu_tiny",
            "--steps=2",
            "--save_freq=2",
            # Not the preset's 32x32: ResNet-18 reduces that to a 1x1 feature map, whose
            # spatial-softmax keypoints are constant, so no image could change the action.
            "--policy.resize_shape=[64,64]",
            f"--dataset.repo_id={REPO_ID}",
            f"--dataset.root={image_dataset_root}",
            "--dataset.video_backend=pyav",
            f"--output_dir={out}",
            "--tactile=false",
            "--tactile_images=true",
        ]
    )
    return out / "checkpoints" / "last" / "pretrained_model"


def test_trained_policy_conditions_on_the_tactile_mosaic(
    image_policy: Path, image_dataset_root: Path
) -> None:
    from lerobot.datasets.lerobot_dataset import LeRobotDataset
    from lerobot.policies import make_pre_post_processors
    from lerobot.policies.diffusion.modeling_diffusion import DiffusionPolicy

    cfg = json.loads((image_policy / "config.json").read_text())
    assert set(cfg["input_features"]) == {
        "observation.state",
        "observation.images.head",
        TACTILE_IMAGE,
    }
    assert cfg["input_features"][TACTILE_IMAGE]["shape"] == [3, *IMAGE_CAMERA]
    info = json.loads((image_policy / "dexteleop_training.json").read_text())
    assert info["tactile_images"]["size"] == list(IMAGE_CAMERA)
    assert info["tactile_images"]["sources"] == list(DEFORM_IMAGE_KEYS)

    policy = DiffusionPolicy.from_pretrained(image_policy)
    policy.eval()
    pre, _ = make_pre_post_processors(policy.config, pretrained_path=str(image_policy))
    frame = TactileTrainingView(
        LeRobotDataset(REPO_ID, root=image_dataset_root, video_backend="pyav"),
        tactile=False,
        tactile_images=True,
    )[7]
    keys = ("observation.state", "observation.images.head", TACTILE_IMAGE)

    def act(tactile_image: torch.Tensor) -> torch.Tensor:
        batch = {k: frame[k][None] for k in keys} | {"task": ["press"]}
        batch[TACTILE_IMAGE] = tactile_image[None]
        policy.reset()
        torch.manual_seed(0)  # the same diffusion noise for every call
        with torch.inference_mode():
            return policy.select_action(pre(batch))

    pressed = act(frame[TACTILE_IMAGE])
    torch.testing.assert_close(act(frame[TACTILE_IMAGE]), pressed)  # deterministic
    blank = act(torch.zeros_like(frame[TACTILE_IMAGE]))
    assert (pressed - blank).abs().max() > 1e-5, "the tactile mosaic did not reach the policy"
