"""The LeRobot feature schema of a dexteleop dataset and the frame builder (pure).

Keys (every dimension named; see ``docs/dataset.md``):

===================================  =========  ===========================================
key                                  shape      content
===================================  =========  ===========================================
``observation.state``                (56,)      measured joint positions [rad]
``observation.tactile.force``        (30,)      fingertip contact force, world [N]
``observation.tactile.contact_point``(30,)      fingertip contact point, world [m]
``observation.tactile.activation``   (10,)      contact activation weight [0, 1]
``observation.images.<camera>``      (H, W, 3)  camera video
``observation.tactile.deform.<tip>`` (240, 240, 3) fingertip deformation video (optional)
``observation.sim.object_pose``      (7 n,)     task objects' poses (optional, simulation)
``action``                           (56,)      joint targets sent, ``q_final`` [rad]
``teleop.q_tele``                    (56,)      retargeted command before the residual [rad]
``teleop.dq``                        (56,)      tactile residual [rad]
``teleop.human_joints``              (156,)     tracked hand joints, world [m]
``teleop.human_valid``               (2,)       hand tracked (1) or not (0)
``teleop.engaged``                   (1,)       operator engaged (1) or not (0)
``teleop.latency``                   (1,)       tracking-to-command latency [s]
``teleop.frame_time``                (1,)       headset frame time, host monotonic [s]
===================================  =========  ===========================================
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dexteleop.datasets.teleop_step import TeleopStep
from dexteleop.errors import RecordingError
from dexteleop.models.bimanual_constants import (
    CONTACT_KEYS,
    DEFORM_KEYS,
    FINGERTIPS,
    FORCE_KEYS,
    JOINT_KEYS,
)
from dexteleop.models.sharpa_wave_constants import DEFORM_SHAPE
from dexteleop.tracking.hand_joints import OPENXR_JOINT_NAMES

STATE = "observation.state"
FORCE = "observation.tactile.force"
CONTACT_POINT = "observation.tactile.contact_point"
ACTIVATION = "observation.tactile.activation"
IMAGE_PREFIX = "observation.images."
DEFORM_PREFIX = "observation.tactile.deform."
DEFORM_IMAGE_KEYS: tuple[str, ...] = tuple(DEFORM_PREFIX + t for t in FINGERTIPS)
OBJECT_POSE = "observation.sim.object_pose"
ACTION = "action"
Q_TELE = "teleop.q_tele"
DQ = "teleop.dq"
HUMAN_JOINTS = "teleop.human_joints"
HUMAN_VALID = "teleop.human_valid"
ENGAGED = "teleop.engaged"
LATENCY = "teleop.latency"
FRAME_TIME = "teleop.frame_time"

SCHEMA_VERSION = 1

# Robot observation keys in the same order as the dataset columns.
ACTIVATION_NAMES: tuple[str, ...] = tuple(f"{t}.activation" for t in FINGERTIPS)
HUMAN_JOINT_NAMES: tuple[str, ...] = tuple(
    f"{side}.{j}.{a}" for side in ("left", "right") for j in OPENXR_JOINT_NAMES for a in "xyz"
)


def _vector(names: tuple[str, ...], dtype: str = "float32") -> dict[str, Any]:
    return {"dtype": dtype, "shape": (len(names),), "names": list(names)}


@dataclass(frozen=True)
class DatasetSchema:
    """Features of a dexteleop dataset for a given camera set.

    Args:
        cameras: camera name -> (height, width) [px], in the robot's camera order.
        tactile_images: the ten fingertip deformation maps as video streams.
        object_pose_names: names of the ``observation.sim.object_pose`` dimensions
            (``ball.pos_x`` ...), which are also their observation keys; empty: no object
            poses (hardware, or ``robot.object_state=false``).
    """

    cameras: Mapping[str, tuple[int, int]]
    tactile_images: bool = False
    object_pose_names: tuple[str, ...] = ()

    @classmethod
    def from_robot_config(cls, config: Any) -> DatasetSchema:
        """The schema for a ``DexTeleopBimanualConfig`` (``cameras``, ``tactile.images``)."""
        tactile = getattr(config, "tactile", None)
        task = getattr(config, "task", None)
        objects: tuple[str, ...] = ()
        if getattr(config, "object_state", False) and task is not None:
            from dexteleop.tasks.task_registry import object_pose_names

            objects = object_pose_names(task)
        return cls(
            {name: (cam.height, cam.width) for name, cam in config.cameras.items()},
            tactile_images=bool(getattr(tactile, "images", False)),
            object_pose_names=objects,
        )

    @classmethod
    def from_features(cls, features: Mapping[str, Mapping[str, Any]]) -> DatasetSchema:
        """The schema of an existing dataset (``LeRobotDatasetMetadata.features``)."""
        cams = {
            k[len(IMAGE_PREFIX) :]: (int(ft["shape"][0]), int(ft["shape"][1]))
            for k, ft in features.items()
            if k.startswith(IMAGE_PREFIX)
        }
        pose = features.get(OBJECT_POSE)
        return cls(
            cams,
            tactile_images=any(k in features for k in DEFORM_IMAGE_KEYS),
            object_pose_names=tuple(pose["names"]) if pose is not None else (),
        )

    @property
    def image_keys(self) -> dict[str, str]:
        """Camera name -> dataset key."""
        return {name: IMAGE_PREFIX + name for name in self.cameras}

    @property
    def features(self) -> dict[str, dict[str, Any]]:
        """LeRobot feature spec for ``LeRobotDataset.create``."""
        feats: dict[str, dict[str, Any]] = {
            STATE: _vector(JOINT_KEYS),
            FORCE: _vector(FORCE_KEYS),
            CONTACT_POINT: _vector(CONTACT_KEYS),
            ACTIVATION: _vector(ACTIVATION_NAMES),
        }
        for name, (h, w) in self.cameras.items():
            feats[IMAGE_PREFIX + name] = {
                "dtype": "video",
                "shape": (h, w, 3),
                "names": ["height", "width", "channels"],
            }
        if self.tactile_images:
            for key in DEFORM_IMAGE_KEYS:
                feats[key] = {
                    "dtype": "video",
                    "shape": (*DEFORM_SHAPE, 3),
                    "names": ["height", "width", "channels"],
                }
        if self.object_pose_names:
            feats[OBJECT_POSE] = _vector(self.object_pose_names)
        feats[ACTION] = _vector(JOINT_KEYS)
        feats[Q_TELE] = _vector(JOINT_KEYS)
        feats[DQ] = _vector(JOINT_KEYS)
        feats[HUMAN_JOINTS] = _vector(HUMAN_JOINT_NAMES)
        feats[HUMAN_VALID] = _vector(("left", "right"))
        feats[ENGAGED] = _vector(("engaged",))
        feats[LATENCY] = _vector(("latency_s",))
        # float64: monotonic clocks are ~1e5 s, where float32 resolves only ~8 ms.
        feats[FRAME_TIME] = _vector(("frame_time_s",), dtype="float64")
        return feats

    def check_features(self, features: Mapping[str, Mapping[str, Any]]) -> None:
        """Raise :class:`RecordingError` if an existing dataset's features differ from ours."""
        ours = self.features
        missing = sorted(set(ours) - set(features))
        extra = sorted(k for k in set(features) - set(ours) if not _is_lerobot_default(k))
        bad = sorted(
            k
            for k in set(ours) & set(features)
            if tuple(features[k]["shape"]) != tuple(ours[k]["shape"])
            or features[k]["dtype"] != ours[k]["dtype"]
        )
        if missing or extra or bad:
            raise RecordingError(
                f"dataset features do not match the recorder's: missing {missing}, "
                f"unexpected {extra}, different shape or dtype {bad} "
                "(resume with the same cameras, image sizes, robot.tactile.images and "
                "robot.object_state)"
            )

    def build_frame(
        self, observation: Mapping[str, Any], step: TeleopStep, task: str
    ) -> dict[str, Any]:
        """A LeRobot frame dict from a robot observation, the teleop step and the task text.

        ``action`` is ``step.q_final``. Raises :class:`RecordingError` naming missing keys.
        """
        try:
            state = _gather(observation, JOINT_KEYS)
            force = _gather(observation, FORCE_KEYS)
            contact = _gather(observation, CONTACT_KEYS)
            frame: dict[str, Any] = {
                STATE: state,
                FORCE: force,
                CONTACT_POINT: contact,
                ACTIVATION: np.asarray(step.activation, dtype=np.float32),
            }
            for name, key in self.image_keys.items():
                frame[key] = observation[name]
            if self.tactile_images:
                for obs_key, key in zip(DEFORM_KEYS, DEFORM_IMAGE_KEYS, strict=True):
                    frame[key] = _grey_rgb(observation[obs_key])
            if self.object_pose_names:
                frame[OBJECT_POSE] = _gather(observation, self.object_pose_names)
        except KeyError as e:
            raise RecordingError(
                f"observation lacks key {e.args[0]!r}; expected the robot's joint, tactile "
                f"and camera keys (cameras {list(self.cameras)}, tactile images "
                f"{self.tactile_images}, object poses {len(self.object_pose_names) // 7})"
            ) from None
        frame[ACTION] = np.asarray(step.q_final, dtype=np.float32)
        frame[Q_TELE] = np.asarray(step.q_tele, dtype=np.float32)
        frame[DQ] = np.asarray(step.dq, dtype=np.float32)
        frame[HUMAN_JOINTS] = np.asarray(step.human_joints, dtype=np.float32).reshape(-1)
        frame[HUMAN_VALID] = np.asarray(step.human_valid, dtype=np.float32)
        frame[ENGAGED] = np.array([float(step.engaged)], dtype=np.float32)
        frame[LATENCY] = np.array([step.latency], dtype=np.float32)
        frame[FRAME_TIME] = np.array([step.frame_time], dtype=np.float64)
        frame["task"] = task
        return frame


_BLANK_MAP = np.zeros((*DEFORM_SHAPE, 3), dtype=np.uint8)
_BLANK_MAP.flags.writeable = False


def _grey_rgb(image: Any) -> NDArray[np.uint8]:
    """A contiguous (H, W, 3) uint8 copy of a grey map given as (H, W) or (H, W, 3) (the
    robot hands over a read-only three-channel view of one level): what the video encoder
    copies fast. Blank maps (most fingertips, most of the time) share one array."""
    a = np.asarray(image)
    grey = a[..., 0] if a.ndim == 3 else a
    if grey.shape == DEFORM_SHAPE and not grey.any():
        return _BLANK_MAP
    return np.dstack((grey, grey, grey)).astype(np.uint8, copy=False)


def _gather(observation: Mapping[str, Any], keys: tuple[str, ...]) -> NDArray[np.float32]:
    return np.fromiter((observation[k] for k in keys), dtype=np.float32, count=len(keys))


def _is_lerobot_default(key: str) -> bool:
    return key in {"timestamp", "frame_index", "episode_index", "index", "task_index"}


def frame_arrays(frame: Mapping[str, Any]) -> dict[str, NDArray[np.float64]]:
    """Un-flatten a dataset frame (or batch row) into named arrays for viewers.

    Returns ``q`` (56,), ``q_final`` (56,), ``q_tele`` (56,), ``dq`` (56,), ``force`` (10, 3),
    ``contact`` (10, 3), ``activation`` (10,), ``human_joints`` (2, 26, 3), ``human_valid`` (2,).
    """

    def arr(key: str) -> NDArray[np.float64]:
        v = frame[key]
        v = v.numpy() if hasattr(v, "numpy") else v
        return np.asarray(v, dtype=np.float64)

    return {
        "q": arr(STATE),
        "q_final": arr(ACTION),
        "q_tele": arr(Q_TELE),
        "dq": arr(DQ),
        "force": arr(FORCE).reshape(-1, 3),
        "contact": arr(CONTACT_POINT).reshape(-1, 3),
        "activation": arr(ACTIVATION),
        "human_joints": arr(HUMAN_JOINTS).reshape(2, -1, 3),
        "human_valid": arr(HUMAN_VALID) > 0.5,
    }
