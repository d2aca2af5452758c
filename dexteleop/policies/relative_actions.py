"""Arm action chunks relative to the joints measured when the chunk was planned.

A policy trained on absolute joint targets must place each target within the range the
demonstrations span (for the right elbow 0.85 rad), so a normalised error of a few
percent is centimetres at the hand. Relative to the measured joints at the chunk's first
observation, the arm's targets span a fraction of that (the relative trajectories of UMI,
Chi et al., RSS 2024); measured on the 200-demonstration set, the right arm's mean error
on training chunks fell from 4.4 to 3.3 mrad. Training subtracts the current state
(the last observation step) from every arm action of the chunk; at run time the state
when the chunk was sampled is added back to each arm action of that chunk.

The hands' targets stay absolute: a finger's target is a grip posture that contact and
the neighbouring fingers hold the finger short of (a command-to-state gap of 0.02 rad
median, 0.1 rad at the 99th percentile in the 200-demonstration set, against 0.0002-0.002 rad
median for the arm joints), and a gap re-added at every chunk walks a free finger away: a policy
with relative hand targets drove the right ring DIP to 0.72 rad where the demonstrations
never exceed 0.11 (``studies/policies/README.md``).

Pure array math; the training view and the policy runner apply it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from dexteleop.models.bimanual_constants import JOINT_KEYS, LEFT_ARM, RIGHT_ARM

RELATIVE_ACTIONS = "relative_actions"
"""Key in ``dexteleop_training.json``: the checkpoint's arm actions are relative."""
RELATIVE_JOINTS = "relative_joints"
"""Key in ``dexteleop_training.json``: the names of the joints whose actions are relative."""
ARM_JOINTS: tuple[str, ...] = JOINT_KEYS[LEFT_ARM] + JOINT_KEYS[RIGHT_ARM]
"""The joints made relative: both arms' six joints."""


def relative_mask(names: Sequence[str] | None = None) -> NDArray[np.float64]:
    """(56,) 1.0 where the action is relative (``names``, default the arm joints), else 0."""
    chosen = set(ARM_JOINTS if names is None else names)
    unknown = chosen - set(JOINT_KEYS)
    if unknown:
        raise ValueError(f"unknown joints {sorted(unknown)}; expected names of {JOINT_KEYS[:2]}...")
    return np.array([1.0 if k in chosen else 0.0 for k in JOINT_KEYS])


def relative_action_stats(
    actions: NDArray[np.floating],
    states: NDArray[np.floating],
    episodes: NDArray[np.integer],
    offsets: Sequence[int],
    mask: NDArray[np.floating] | None = None,
) -> dict[str, NDArray[np.float32]]:
    """LeRobot-style statistics (min, max, mean, std, count) of the relative actions.

    Args:
        actions: (N, D) recorded actions [rad], rows in frame order within each episode.
        states: (N, D) measured joints [rad] of the same frames.
        episodes: (N,) episode index per row.
        offsets: the action chunk's frame offsets (LeRobot's ``action_delta_indices``).
        mask: (D,) 1 where the action is relative, 0 where absolute; default all relative.

    Every frame ``t`` and offset ``h`` contribute ``actions[t + h] - mask * states[t]``,
    ``t + h`` clamped to ``t``'s episode as LeRobot pads the chunk at the episode's ends.
    """
    a = np.asarray(actions, dtype=np.float64)
    s = np.asarray(states, dtype=np.float64)
    if mask is not None:
        s = s * np.asarray(mask, dtype=np.float64)
    ep = np.asarray(episodes)
    if a.ndim != 2 or a.shape != s.shape or ep.shape != (len(a),):
        raise ValueError(
            f"actions {a.shape}, states {s.shape}, episodes {ep.shape}; expected (N, D), "
            "(N, D) and (N,)"
        )
    if len(a) == 0 or not offsets:
        raise ValueError("no frames or no action offsets to compute statistics from")
    # First and last row of each row's episode (episodes are contiguous runs).
    change = np.flatnonzero(np.diff(ep)) + 1
    starts = np.concatenate(([0], change))
    ends = np.concatenate((change, [len(ep)])) - 1
    run = np.repeat(np.arange(len(starts)), ends - starts + 1)
    first, last = starts[run], ends[run]
    rows = np.arange(len(a))
    lo = np.full(a.shape[1], np.inf)
    hi = np.full(a.shape[1], -np.inf)
    total = np.zeros(a.shape[1])
    squares = np.zeros(a.shape[1])
    for h in offsets:
        rel = a[np.clip(rows + int(h), first, last)] - s
        lo, hi = np.minimum(lo, rel.min(0)), np.maximum(hi, rel.max(0))
        total += rel.sum(0)
        squares += (rel**2).sum(0)
    n = len(a) * len(offsets)
    mean = total / n
    std = np.sqrt(np.maximum(squares / n - mean**2, 0.0))
    return {
        "min": lo.astype(np.float32),
        "max": hi.astype(np.float32),
        "mean": mean.astype(np.float32),
        "std": std.astype(np.float32),
        "count": np.array([n]),
    }
