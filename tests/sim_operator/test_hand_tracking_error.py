"""The tracking-error model reproduces the published figures it is built from (never a task).

Figures: Quest 2 fingertip error 1.1 cm mean and joint-angle error 9.6 deg (Abdlkarim et
al., Behav Res Methods 2024); optical-tracker palm error 5.2 mm with 0.4-0.8 mm
variability (Leap Motion Controller 2, Sensors 2025). Each statistic must land within 20 %
of its figure (the variability inside its published range).
"""

from __future__ import annotations

import numpy as np
import pytest

from dexteleop.errors import ConfigError
from dexteleop.sim_operator.hand_tracking_error import (
    FLEXION_ANGLES,
    HandTrackingError,
    TrackingErrorFigures,
    derive_params,
    tracked_joint_positions,
)
from dexteleop.sim_operator.human_hand_model import GraspParams, HumanHandModel

TIPS = [5, 10, 15, 20, 25]  # OpenXR thumb, index, middle, ring, little tips
PALM = 0
RATE_HZ = 30.0
# Hand shapes a teleoperator holds: open, half-closed power, sphere and pinch grasps.
SHAPES = (
    GraspParams(0.0, 0.0, 0.0, 0.0),
    GraspParams(0.5, 0.4, 0.0, 0.0),
    GraspParams(0.8, 0.6, 0.0, 1.0),
    GraspParams(0.8, 0.5, 1.0, 0.0),
)


def _sample(figures: TrackingErrorFigures, hands: int, samples: int, seed: int = 0):
    """Per hand and sample: true and tracked joint positions (world) and angles."""
    model = HumanHandModel()
    rng = np.random.default_rng(seed)
    R, p = np.eye(3), np.array([0.3, 0.0, 1.0])
    true_pos, est_pos, true_ang, est_ang = [], [], [], []
    for h in range(hands):
        shape = SHAPES[h % len(SHAPES)]
        angles = model.joint_angles(shape)
        P0 = model.pose_from_angles(angles, "right")[0] @ R.T + p
        err = HandTrackingError(figures, model, RATE_HZ, rng)
        for _ in range(samples):
            tracked = err.step(angles)
            pos = tracked_joint_positions(model, tracked, "right", R, p)[0]
            true_pos.append(P0)
            est_pos.append(pos)
            true_ang.append(angles)
            est_ang.append(tracked.angles)
    shape = (hands, samples)
    return (
        np.reshape(true_pos, (*shape, 26, 3)),
        np.reshape(est_pos, (*shape, 26, 3)),
        np.reshape(true_ang, (*shape, -1)),
        np.reshape(est_ang, (*shape, -1)),
    )


@pytest.fixture(scope="module")
def default_samples():
    # 200 hands of 2 s each: about 200 independent draws of the slow error (2 s time constant).
    return _sample(TrackingErrorFigures(), hands=200, samples=60)


def test_fingertip_error_matches_quest_figure(default_samples) -> None:
    true_pos, est_pos, _, _ = default_samples
    err = np.linalg.norm(est_pos[..., TIPS, :] - true_pos[..., TIPS, :], axis=-1)
    assert err.mean() == pytest.approx(0.011, rel=0.2)


def test_joint_angle_error_matches_quest_figure(default_samples) -> None:
    _, _, true_ang, est_ang = default_samples
    err = np.abs(est_ang[..., list(FLEXION_ANGLES)] - true_ang[..., list(FLEXION_ANGLES)])
    assert np.degrees(err.mean()) == pytest.approx(9.6, rel=0.2)


def test_palm_error_matches_optical_tracker_figure(default_samples) -> None:
    true_pos, est_pos, _, _ = default_samples
    err = np.linalg.norm(est_pos[..., PALM, :] - true_pos[..., PALM, :], axis=-1)
    assert err.mean() == pytest.approx(0.0052, rel=0.2)


def test_frame_to_frame_variability_is_the_trackers_precision(default_samples) -> None:
    # Repeatability at a still hand: the spread of consecutive samples per axis (the
    # difference of two samples has twice a sample's variance). Well under the accuracy.
    _, est_pos, _, _ = default_samples
    diff = np.diff(est_pos[..., PALM, :], axis=1)
    variability = diff.std() / np.sqrt(2.0)
    assert 0.0004 <= variability <= 0.0008
    assert variability < 0.0052 / 5


def test_error_drifts_over_seconds_not_frames(default_samples) -> None:
    # The slow part: errors 1 s apart still agree, 6 s apart they have mostly decorrelated.
    true_pos, est_pos, _, _ = default_samples
    e = (est_pos - true_pos)[..., TIPS, :]
    e = e - e.mean(axis=(0, 1))

    def corr(lag: int) -> float:
        a, b = e[:, :-lag].ravel(), e[:, lag:].ravel()
        return float(a @ b / np.sqrt((a @ a) * (b @ b)))

    assert corr(int(RATE_HZ)) > 0.6
    long = _sample(TrackingErrorFigures(), hands=16, samples=int(8 * RATE_HZ), seed=1)
    e = (long[1] - long[0])[..., TIPS, :]
    a, b = e[:, : int(2 * RATE_HZ)].ravel(), e[:, int(8 * RATE_HZ) - int(2 * RATE_HZ) :].ravel()
    assert abs(a @ b / np.sqrt((a @ a) * (b @ b))) < 0.35


def test_touching_fingertips_share_the_hand_part_of_their_error() -> None:
    # own_finger_share (no published figure) moves error between the shared hand pose and
    # the fingers' own joints: the thumb-index gap in a pinch errs less with a smaller
    # share, while each tip's own error stays at the Quest figure.
    def gap_and_tip(share: float) -> tuple[float, float]:
        figs = TrackingErrorFigures(own_finger_share=share)
        model = HumanHandModel()
        rng = np.random.default_rng(3)
        pinch = model.joint_angles(GraspParams(0.8, 0.5, 1.0, 0.0))
        P0 = model.pose_from_angles(pinch, "right")[0]
        gaps, tips = [], []
        for _ in range(150):
            err = HandTrackingError(figs, model, RATE_HZ, rng)
            pos = tracked_joint_positions(model, err.step(pinch), "right", np.eye(3), np.zeros(3))[
                0
            ]
            gaps.append(np.linalg.norm((pos[10] - pos[5]) - (P0[10] - P0[5])))
            tips.append(np.linalg.norm(pos[[5, 10]] - P0[[5, 10]], axis=-1).mean())
        return float(np.mean(gaps)), float(np.mean(tips))

    gap_low, tip_low = gap_and_tip(0.1)
    gap_high, tip_high = gap_and_tip(0.9)
    assert gap_low < 0.6 * gap_high
    assert tip_low == pytest.approx(tip_high, rel=0.3)


def test_perfect_tracker_and_impossible_figures() -> None:
    true_pos, est_pos, true_ang, est_ang = _sample(
        TrackingErrorFigures().scaled(0.0), hands=2, samples=3
    )
    np.testing.assert_allclose(est_pos, true_pos, atol=1e-12)
    np.testing.assert_allclose(est_ang, true_ang, atol=1e-12)
    # Angle errors too small to explain the fingertip error left for the fingers.
    with pytest.raises(ConfigError, match="joint_angle_error_rad"):
        derive_params(TrackingErrorFigures(joint_angle_error_rad=0.01, own_finger_share=1.0))
    with pytest.raises(ConfigError, match="own_finger_share"):
        TrackingErrorFigures(own_finger_share=1.5)
