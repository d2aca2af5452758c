"""Named hand-retargeting presets: the target vectors and the cost parameters (paper eq. 2-5).

A preset is side-agnostic: human keypoints are OpenXR joint names (the same for both
hands) and robot keypoints are unprefixed Sharpa Wave names (``"hand_C_MC"`` palm
origin, ``"palm"`` site, ``"<finger>_fingertip"``, or a body such as ``"index_MP"``), so
the left hand uses the same preset with its mirrored model.

Distances are robot-scale metres: human vectors are multiplied by the operator's hand
scale before they are compared with these thresholds.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from dexteleop.errors import ConfigError

_ROBOT_FINGERS = ("thumb", "index", "middle", "ring", "pinky")
_HUMAN_FINGERS = ("thumb", "index", "middle", "ring", "little")


@dataclass(frozen=True)
class TargetVector:
    """One vector ``p_task - p_origin``, on the human hand and on the robot hand.

    Attributes:
        human_origin, human_task: OpenXR joint names.
        robot_origin, robot_task: robot hand keypoint names.
        weight: nominal weight ``w_normal`` of this vector.
        project: whether project-and-escape applies (tip-to-tip pinch pairs).
        contact_distance: ``d_k``, robot vector length commanded while projected, m.
    """

    human_origin: str
    human_task: str
    robot_origin: str
    robot_task: str
    weight: float = 1.0
    project: bool = False
    contact_distance: float = 0.0


FILTER_TARGETS = ("none", "keypoints", "joints")


@dataclass(frozen=True)
class RetargetFilter:
    """Output smoothing of one hand (a One-Euro filter, reset when tracking is lost).

    Attributes:
        target: ``keypoints`` (the 26 hand-local joints before retargeting, m), ``joints``
            (the 22 solved joint angles, rad) or ``none``.
        min_cutoff: cutoff at rest [Hz].
        beta: cutoff increase per unit speed [Hz per m/s or per rad/s].
        d_cutoff: cutoff of the speed estimate [Hz].
        max_speed: joint speed limit of the output [rad/s] (0: none); with the
            ``joints`` target it caps each frame's change at ``max_speed * dt``, so the
            rare large jump (a pinch pair switching, a tracking glitch) is spread over
            frames while motion slower than the limit passes with no lag. It keeps
            limiting across tracking losses (the robot hand moves from where it is).
    """

    target: str = "none"
    min_cutoff: float = 1.0
    beta: float = 0.0
    d_cutoff: float = 1.0
    max_speed: float = 0.0

    def __post_init__(self) -> None:
        if self.target not in FILTER_TARGETS:
            raise ConfigError(
                f"retarget filter target {self.target!r}; expected one of {FILTER_TARGETS}"
            )
        if not (self.min_cutoff > 0 and self.d_cutoff > 0 and self.beta >= 0):
            raise ConfigError(
                f"retarget filter: min_cutoff={self.min_cutoff}, d_cutoff={self.d_cutoff} "
                f"(expected > 0 Hz), beta={self.beta} (expected >= 0)"
            )
        if not self.max_speed >= 0 or (self.max_speed > 0 and self.target != "joints"):
            raise ConfigError(
                f"retarget filter: max_speed={self.max_speed} rad/s with target "
                f"{self.target!r}; expected >= 0, and > 0 only with target 'joints'"
            )


@dataclass(frozen=True)
class RetargetPreset:
    """Target vectors and cost parameters of the DexPilot-style hand retargeter.

    Attributes:
        name: preset name.
        vectors: the K target vectors.
        huber_delta: Huber transition ``delta`` on the vector error norm, m.
        reg_lambda: ``lambda`` on ``||q - q_last||^2``, cost units per rad^2.
        d_project: a projected pair engages below this human (scaled) length, m.
        d_escape: and is released above this length, m (> d_project: the hysteresis band).
        w_high: weight of a projected pair.
        max_iter: solver iteration cap per frame.
        tol: step size [rad, inf-norm] at which the solver stops.
        ftol: relative cost decrease per iteration at which the solver stops.
        filter: output smoothing under tracking noise (see :class:`RetargetFilter`).
    """

    name: str
    vectors: tuple[TargetVector, ...]
    huber_delta: float = 0.02
    reg_lambda: float = 3e-5
    d_project: float = 0.03
    d_escape: float = 0.05
    w_high: float = 50.0
    max_iter: int = 20
    tol: float = 1e-3
    ftol: float = 1e-4
    filter: RetargetFilter = RetargetFilter()

    def __post_init__(self) -> None:
        if not self.vectors:
            raise ConfigError(f"preset {self.name!r} has no target vectors; expected at least one")
        for key in ("huber_delta", "d_project", "d_escape", "w_high", "tol", "ftol"):
            if not getattr(self, key) > 0:
                raise ConfigError(
                    f"preset {self.name!r}: {key} is {getattr(self, key)!r}; expected > 0"
                )
        if self.reg_lambda < 0:
            raise ConfigError(
                f"preset {self.name!r}: reg_lambda is {self.reg_lambda}; expected >= 0"
            )
        if self.d_escape <= self.d_project:
            raise ConfigError(
                f"preset {self.name!r}: d_escape ({self.d_escape} m) must exceed d_project "
                f"({self.d_project} m) for hysteresis"
            )
        if self.max_iter < 1:
            raise ConfigError(f"preset {self.name!r}: max_iter is {self.max_iter}; expected >= 1")

    def with_options(self, **changes: object) -> RetargetPreset:
        """A copy with some fields changed (for example ``reg_lambda=0``)."""
        return replace(self, **changes)


def _tip_vectors(
    pinch_distance: float, finger_pair_weight: float = 1.0
) -> tuple[TargetVector, ...]:
    """Wrist-to-tip (5) and tip-to-tip (10) vectors; the 4 thumb pairs project.

    ``finger_pair_weight``: weight of the 6 tip-to-tip pairs without the thumb (they repeat
    what the wrist-to-tip vectors already say, and pull the tips off them).
    """
    out = [
        TargetVector("wrist", f"{h}_tip", "hand_C_MC", f"{r}_fingertip")
        for h, r in zip(_HUMAN_FINGERS, _ROBOT_FINGERS, strict=True)
    ]
    for i in range(5):
        for j in range(i + 1, 5):
            out.append(
                TargetVector(
                    f"{_HUMAN_FINGERS[i]}_tip",
                    f"{_HUMAN_FINGERS[j]}_tip",
                    f"{_ROBOT_FINGERS[i]}_fingertip",
                    f"{_ROBOT_FINGERS[j]}_fingertip",
                    weight=1.0 if i == 0 else finger_pair_weight,
                    project=i == 0,
                    contact_distance=pinch_distance if i == 0 else 0.0,
                )
            )
    return tuple(out)


def _pip_vectors(weight: float) -> tuple[TargetVector, ...]:
    """Wrist to the middle joint of each finger (thumb IP, finger PIP): shapes the posture."""
    human = (
        "thumb_distal",
        "index_intermediate",
        "middle_intermediate",
        "ring_intermediate",
        "little_intermediate",
    )
    robot = ("thumb_DP", "index_MP", "middle_MP", "ring_MP", "pinky_MP")
    return tuple(
        TargetVector("wrist", h, "hand_C_MC", r, weight=weight)
        for h, r in zip(human, robot, strict=True)
    )


# Pinch contact distance: fingertip frames sit at the pad ends, so pads pressing together
# leave about 1 cm between the two frames.
PINCH_DISTANCE = 0.01

# Joint-space One-Euro smoothing of the solved hand plus a joint speed limit
# (benchmarks/bench_retarget_filter.py, real sequence, 1 cm tracking noise): a 2 Hz cutoff at
# rest that opens fast with speed (beta 0.5 per rad/s, speed estimate at 0.3 Hz so noise does
# not open it), and 7.5 rad/s (0.25 rad a frame at 30 Hz) for the rare large jump. Chosen
# on noise seed 0, then frozen. Opt-in (the ``*_smooth`` presets), not the default: its
# lag costs the open-loop scripted operator grasps (docs/method.md, "Retargeting output
# filter").
SMOOTH_JOINTS = RetargetFilter("joints", min_cutoff=2.0, beta=0.5, d_cutoff=0.3, max_speed=7.5)

_TIPS = _tip_vectors(PINCH_DISTANCE)
_TIPS_PIPS = _tip_vectors(PINCH_DISTANCE) + _pip_vectors(0.5)
# Lighter posture (PIP 0.25) and finger-pair (0.25) weights: wrist-to-tip and thumb-pair
# errors both fall on the real sequence (bench_retarget_filter.py). Used by the smooth
# presets only, for now: the default's weights are what the evaluation was run with.
_TIPS_PIPS_LIGHT = _tip_vectors(PINCH_DISTANCE, finger_pair_weight=0.25) + _pip_vectors(0.25)
RETARGET_PRESETS: dict[str, RetargetPreset] = {
    # No output filter: lowest latency.
    "dexpilot": RetargetPreset("dexpilot", _TIPS),
    "dexpilot_pip": RetargetPreset("dexpilot_pip", _TIPS_PIPS),
    # One-Euro smoothing and a speed limit for noisy tracking, about 67 ms of lag.
    "dexpilot_smooth": RetargetPreset("dexpilot_smooth", _TIPS, filter=SMOOTH_JOINTS),
    "dexpilot_pip_smooth": RetargetPreset(
        "dexpilot_pip_smooth", _TIPS_PIPS_LIGHT, filter=SMOOTH_JOINTS
    ),
    # The smooth preset's weights without its filter (lowest latency).
    "dexpilot_pip_light": RetargetPreset("dexpilot_pip_light", _TIPS_PIPS_LIGHT),
}
DEFAULT_RETARGET_PRESET = "dexpilot_pip"


def get_retarget_preset(name: str = DEFAULT_RETARGET_PRESET) -> RetargetPreset:
    """The registered preset ``name``; raises :class:`ConfigError` naming the valid options."""
    try:
        return RETARGET_PRESETS[name]
    except KeyError:
        raise ConfigError(
            f"unknown retarget preset {name!r}; expected one of {', '.join(RETARGET_PRESETS)}"
        ) from None
