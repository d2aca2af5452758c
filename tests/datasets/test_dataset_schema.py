"""The dataset schema: every key named with the right shape; frames round-trip values."""

from __future__ import annotations

import numpy as np
import pytest

from dexteleop.datasets.dataset_schema import DatasetSchema, frame_arrays
from dexteleop.datasets.teleop_step import TeleopStep
from dexteleop.errors import RecordingError
from dexteleop.models.bimanual_constants import CONTACT_KEYS, FORCE_KEYS, JOINT_KEYS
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
    np.testing.assert_allclose(back["q_final"], q + dq, rtol=1e-6)
    np.testing.assert_allclose(back["q_tele"], q, rtol=1e-6)
    np.testing.assert_allclose(back["dq"], dq, rtol=1e-6)
    np.testing.assert_allclose(back["human_joints"], hands, rtol=1e-6)
    assert back["human_valid"].tolist() == [True, False]


# The fingertip order of the robot, written out (left then right, thumb to pinky).
TIPS = [
    f"{s}_{f}" for s in ("left", "right") for f in ("thumb", "index", "middle", "ring", "pinky")
]


def test_columns_follow_the_documented_layout():
    """Each column's value is built from its own name, so a column filled from the wrong
    key, grouped axis-major or with the hands swapped shows up (key order written here,
    not taken from the module)."""
    schema = DatasetSchema({})
    obs = {k: 0.001 * i for i, k in enumerate(JOINT_KEYS)}
    for i, tip in enumerate(TIPS):
        for a, axis in enumerate("xyz"):
            obs[f"{tip}.force_{axis}"] = 10.0 * i + a  # force of tip i, axis a [N]
            obs[f"{tip}.contact_{axis}"] = -(10.0 * i + a) - 0.5  # its contact point [m]
    hands = np.zeros((2, 26, 3))
    hands[0, :, 0] = 1.0 + 0.01 * np.arange(26)  # left hand: x = 1.00 .. 1.25
    hands[1, :, 0] = -1.0  # right hand
    step = TeleopStep.passthrough(np.zeros(56), human_joints=hands)
    frame = schema.build_frame(obs, step, "t")
    force = np.array([10.0 * i + a for i in range(10) for a in range(3)])  # per fingertip
    np.testing.assert_array_equal(frame["observation.tactile.force"], force)
    np.testing.assert_array_equal(frame["observation.tactile.contact_point"], -force - 0.5)
    names = schema.features["observation.tactile.force"]["names"]
    assert names[:4] == [
        "left_thumb.force_x",
        "left_thumb.force_y",
        "left_thumb.force_z",
        "left_index.force_x",
    ]
    assert names[-1] == "right_pinky.force_z"
    assert (
        schema.features["observation.tactile.contact_point"]["names"][3] == "left_index.contact_x"
    )
    human = frame["teleop.human_joints"]
    np.testing.assert_allclose(human[0:3], [1.0, 0.0, 0.0])  # left palm first
    np.testing.assert_allclose(human[3:6], [1.01, 0.0, 0.0])  # then the left wrist
    np.testing.assert_allclose(human[78:81], [-1.0, 0.0, 0.0])  # the right hand's palm
    assert schema.features["teleop.human_joints"]["names"][78] == "right.palm.x"
    back = frame_arrays(frame)
    np.testing.assert_array_equal(back["force"][7], [70.0, 71.0, 72.0])  # right_middle
    np.testing.assert_array_equal(back["contact"][7], [-70.5, -71.5, -72.5])
    np.testing.assert_allclose(back["human_joints"][0, 1], [1.01, 0.0, 0.0])
    np.testing.assert_array_equal(frame["observation.state"][:3], np.float32([0.0, 0.001, 0.002]))


def test_missing_observation_key_is_named():
    schema = DatasetSchema({})
    with pytest.raises(RecordingError, match=r"left_shoulder_pan\.pos"):
        schema.build_frame({}, TeleopStep.passthrough(np.zeros(56)), "t")


def test_teleop_step_checks_shapes():
    with pytest.raises(RecordingError, match="q_tele has shape"):
        TeleopStep.passthrough(np.zeros(56), q_tele=np.zeros(55))
    with pytest.raises(RecordingError, match="unknown event"):
        TeleopStep.passthrough(np.zeros(56), events=["jump"])


def test_frame_passes_images_task_and_float_times_through() -> None:
    schema = DatasetSchema({"head": (2, 3)})
    obs = dict.fromkeys(JOINT_KEYS, 0.0) | dict.fromkeys(FORCE_KEYS + CONTACT_KEYS, 0.0)
    obs["head"] = np.arange(18, dtype=np.uint8).reshape(2, 3, 3)
    step = TeleopStep.passthrough(np.zeros(56), frame_time=5, activation=np.full(10, 0.25))
    frame = schema.build_frame(obs, step, "stack the balls")
    assert frame["observation.images.head"] is obs["head"]
    assert frame["task"] == "stack the balls"
    assert frame["teleop.frame_time"].dtype == np.float64 and frame["teleop.frame_time"][0] == 5.0
    back = frame_arrays(frame)
    assert all(v.dtype in (np.float64, np.bool_) for v in back.values())
    np.testing.assert_array_equal(back["activation"], np.full(10, 0.25))
    np.testing.assert_array_equal(back["q"], np.zeros(56))


def test_passthrough_step_is_float_with_boolean_hand_flags() -> None:
    step = TeleopStep.passthrough(np.zeros(56, dtype=int))
    assert step.q_final.dtype == step.q_tele.dtype == np.float64
    assert step.human_valid.dtype == np.bool_ and not step.human_valid.any()


def test_schema_of_an_existing_dataset_and_feature_checks() -> None:
    schema = DatasetSchema({"head": (48, 64), "left_wrist": (24, 32)})
    feats = schema.features
    assert DatasetSchema.from_features(feats).cameras == {"head": (48, 64), "left_wrist": (24, 32)}
    lerobot_defaults = {
        key: {"dtype": "int64", "shape": (1,), "names": None}
        for key in ("timestamp", "frame_index", "episode_index", "index", "task_index")
    }
    schema.check_features(feats | lerobot_defaults)  # LeRobot's own columns are fine
    missing = {k: v for k, v in feats.items() if k != "teleop.dq"}
    with pytest.raises(RecordingError, match=r"missing \['teleop\.dq'\]"):
        schema.check_features(missing)
    with pytest.raises(RecordingError, match=r"unexpected \['extra'\]"):
        schema.check_features(feats | {"extra": feats["action"]})
    other_size = feats | {
        "observation.images.head": {**feats["observation.images.head"], "shape": (96, 128, 3)}
    }
    with pytest.raises(
        RecordingError, match=r"different shape or dtype \['observation\.images\.head'\]"
    ):
        schema.check_features(other_size)
    other_dtype = feats | {"action": {**feats["action"], "dtype": "float64"}}
    with pytest.raises(RecordingError, match=r"different shape or dtype \['action'\]"):
        schema.check_features(other_dtype)
    with pytest.raises(RecordingError, match=r"missing \[\], unexpected \[\], different"):
        schema.check_features(other_dtype)


def test_object_poses_are_a_named_column_of_the_simulated_objects() -> None:
    """``robot.object_state`` adds ``observation.sim.object_pose``: the observation's
    object keys in order, and the schema read back from a dataset knows them."""
    from dexteleop.datasets.dataset_schema import OBJECT_POSE

    cfg = DexTeleopBimanualConfig(task="ball_assembly", cameras={}, object_state=True)
    schema = DatasetSchema.from_robot_config(cfg)
    names = schema.object_pose_names
    assert names[0] == "ball.pos_x" and names[-1] == "ball.quat_z" and len(names) == 7
    assert schema.features[OBJECT_POSE]["names"] == list(names)
    assert DatasetSchema.from_features(schema.features) == schema
    plain = DatasetSchema.from_robot_config(DexTeleopBimanualConfig(task="ball_assembly"))
    assert OBJECT_POSE not in plain.features
    rng = np.random.default_rng(2)
    keys = JOINT_KEYS + FORCE_KEYS + CONTACT_KEYS
    obs = {k: float(v) for k, v in zip(keys, rng.normal(size=len(keys)), strict=True)}
    pose = rng.normal(size=7)
    obs |= dict(zip(names, pose.tolist(), strict=True))
    step = TeleopStep.passthrough(np.zeros(56))
    frame = schema.build_frame(obs, step, "t")
    np.testing.assert_allclose(frame[OBJECT_POSE], pose, rtol=1e-6)
    del obs["ball.quat_x"]
    with pytest.raises(RecordingError, match=r"lacks key 'ball\.quat_x'.*object poses 1"):
        schema.build_frame(obs, step, "t")
