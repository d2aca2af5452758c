"""The dataset schema: every key named with the right shape; frames round-trip values."""

from __future__ import annotations

import numpy as np
import pytest

from dexteleop.datasets.dataset_schema import (
    CONTACT_KEYS,
    FORCE_KEYS,
    JOINT_KEYS,
    DatasetSchema,
    frame_arrays,
)
from dexteleop.datasets.teleop_step import TeleopStep
from dexteleop.errors import RecordingError
from dexteleop.robots import DexTeleopBimanualConfig, SimCameraConfig


def test_features_have_named_dimensions():
    cfg = DexTeleopBimanualConfig(cameras={"head": SimCameraConfig(64, 48)})
    feats = DatasetSchema.from_robot_config(cfg).features
    expected = {
        "observation.state": 56,
        "observation.tactile.force": 30,
        "observation.tactile.contact_point": 30,
        "observation.tactile.activation": 10,
        "action": 56,
        "teleop.q_tele": 56,
        "teleop.dq": 56,
        "teleop.human_joints": 156,
    }
    for key, n in expected.items():
        assert feats[key]["shape"] == (n,)
        assert len(feats[key]["names"]) == n
        assert len(set(feats[key]["names"])) == n
    assert feats["observation.images.head"] == {
        "dtype": "video",
        "shape": (48, 64, 3),
        "names": ["height", "width", "channels"],
    }
    assert feats["teleop.human_joints"]["names"][3:6] == [
        "left.wrist.x",
        "left.wrist.y",
        "left.wrist.z",
    ]
    assert all("/" not in k for k in feats)


def test_build_frame_round_trips_values():
    rng = np.random.default_rng(1)
    schema = DatasetSchema({"head": (48, 64)})
    obs = {k: float(v) for k, v in zip(JOINT_KEYS, rng.normal(size=56), strict=True)}
    obs |= {k: float(v) for k, v in zip(FORCE_KEYS, rng.normal(size=30), strict=True)}
    obs |= {k: float(v) for k, v in zip(CONTACT_KEYS, rng.normal(size=30), strict=True)}
    obs["head"] = rng.integers(0, 255, (48, 64, 3), dtype=np.uint8)
    q = rng.normal(size=56)
    dq = 0.01 * rng.normal(size=56)
    hands = rng.normal(size=(2, 26, 3))
    step = TeleopStep(
        q + dq, q, dq, rng.random(10), hands, np.array([True, False]), 5.0, 0.01, True, []
    )
    frame = schema.build_frame(obs, step, "do it")
    feats = schema.features
    assert set(frame) == set(feats) | {"task"}
    for k, ft in feats.items():
        if ft["dtype"] != "video":
            assert frame[k].dtype == np.dtype(ft["dtype"]) and frame[k].shape == ft["shape"]
    back = frame_arrays(frame)
    np.testing.assert_allclose(back["q"], [obs[k] for k in JOINT_KEYS], rtol=1e-6)
    np.testing.assert_allclose(back["q_final"], q + dq, rtol=1e-6)
    np.testing.assert_allclose(back["human_joints"], hands, rtol=1e-6)
    np.testing.assert_allclose(back["force"].ravel(), [obs[k] for k in FORCE_KEYS], rtol=1e-6)
    assert back["human_valid"].tolist() == [True, False]


def test_missing_observation_key_is_named():
    schema = DatasetSchema({})
    with pytest.raises(RecordingError, match=r"left_shoulder_pan\.pos"):
        schema.build_frame({}, TeleopStep.passthrough(np.zeros(56)), "t")


def test_teleop_step_checks_shapes():
    with pytest.raises(RecordingError, match="q_tele has shape"):
        TeleopStep.passthrough(np.zeros(56), q_tele=np.zeros(55))
    with pytest.raises(RecordingError, match="unknown event"):
        TeleopStep.passthrough(np.zeros(56), events=["jump"])
