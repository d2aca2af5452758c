"""Fingertip deformation maps end to end: robot observation, dataset video, stock read-back."""

from __future__ import annotations

import numpy as np
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from dexteleop.datasets.dataset_schema import DEFORM_IMAGE_KEYS, DatasetSchema
from dexteleop.datasets.episode_writer import EpisodeWriter
from dexteleop.datasets.teleop_step import TeleopStep
from dexteleop.models.bimanual_constants import CONTACT_KEYS, DEFORM_KEYS, FORCE_KEYS, JOINT_KEYS
from dexteleop.robots.config_dexteleop_bimanual import DexTeleopBimanualConfig
from dexteleop.robots.dexteleop_bimanual import DexTeleopBimanual


def test_the_robot_observes_ten_maps_when_asked() -> None:
    cfg = DexTeleopBimanualConfig(cameras={})
    cfg.tactile.images = True
    robot = DexTeleopBimanual(cfg)
    assert all(robot.observation_features[k] == (240, 240, 3) for k in DEFORM_KEYS)
    with robot:
        obs = robot.get_observation()
    for k in DEFORM_KEYS:
        assert obs[k].shape == (240, 240, 3) and obs[k].dtype == np.uint8
    assert DatasetSchema.from_robot_config(cfg).tactile_images
    plain = DexTeleopBimanual(DexTeleopBimanualConfig(cameras={}))
    assert not set(DEFORM_KEYS) & set(plain.observation_features)


def test_maps_are_stored_as_video_and_read_back_by_stock_lerobot(tmp_path) -> None:
    schema = DatasetSchema({}, tactile_images=True)
    assert all(schema.features[k]["dtype"] == "video" for k in DEFORM_IMAGE_KEYS)
    rng = np.random.default_rng(0)
    root = tmp_path / "ds"
    with EpisodeWriter("local/deform", root, schema, 30, "dexteleop_bimanual") as w:
        for _ in range(6):
            obs = {k: float(v) for k, v in zip(JOINT_KEYS, rng.normal(size=56), strict=True)}
            obs |= dict.fromkeys(FORCE_KEYS + CONTACT_KEYS, 0.0)
            for n, key in enumerate(DEFORM_KEYS):
                m = np.zeros((240, 240, 3), dtype=np.uint8)
                m[40 * (n % 5) : 40 * (n % 5) + 40, 100:140] = 40 + 20 * n  # a patch per tip
                obs[key] = m
            w.add_frame(obs, TeleopStep.passthrough(rng.normal(size=56)), "press")
        w.save_episode()
    ds = LeRobotDataset("local/deform", root=root)
    assert DatasetSchema.from_features(ds.meta.features).tactile_images
    frame = ds[3]
    for n, key in enumerate(DEFORM_IMAGE_KEYS):
        img = frame[key].numpy()  # (3, 240, 240) in [0, 1]
        assert img.shape == (3, 240, 240)
        r = 40 * (n % 5)
        patch = img[0, r + 10 : r + 30, 110:130].mean() * 255
        assert abs(patch - (40 + 20 * n)) < 8, (key, patch)
        assert img[0, 200:, :40].mean() * 255 < 8  # untouched skin stays blank
