"""Settings of the command safety checks (``--robot.safety.*``)."""

from __future__ import annotations

from dataclasses import dataclass

from dexteleop.errors import ConfigError

Box = tuple[float, float, float]


@dataclass
class SafetyConfig:
    """Checks applied to every command, in sim and on hardware (after limits and slew).

    Attributes:
        enabled: run the checks below (joint limits and slew always apply).
        left_wrist_lower, left_wrist_upper: workspace box of the left wrist (the
            ``left_flange`` frame origin), world frame [m].
        right_wrist_lower, right_wrist_upper: same for the right wrist [m].
        min_distance: smallest allowed surface distance between any left capsule (arm and
            hand) and any right capsule [m]. 0 (default) forbids overlap only: the scripted
            Stir-in-Cup plan passes the forearms 4 mm apart. Use 0.02-0.05 on hardware.
        max_fingertip_force: fingertip force magnitude that triggers the hold [N].
    """

    enabled: bool = True
    left_wrist_lower: Box = (-0.40, -0.55, 0.77)
    left_wrist_upper: Box = (0.75, 0.85, 1.60)
    right_wrist_lower: Box = (-0.40, -0.85, 0.77)
    right_wrist_upper: Box = (0.75, 0.55, 1.60)
    min_distance: float = 0.0
    max_fingertip_force: float = 40.0

    def validate(self) -> None:
        """Raise :class:`ConfigError` naming the first inconsistent value."""
        for side in ("left", "right"):
            lo = getattr(self, f"{side}_wrist_lower")
            hi = getattr(self, f"{side}_wrist_upper")
            if len(lo) != 3 or len(hi) != 3 or any(a >= b for a, b in zip(lo, hi, strict=True)):
                raise ConfigError(
                    f"robot.safety.{side}_wrist_lower={tuple(lo)} / upper={tuple(hi)}; expected "
                    "3 values each with lower < upper on every axis [m]"
                )
        if not 0.0 <= self.min_distance <= 0.3:
            raise ConfigError(f"robot.safety.min_distance={self.min_distance}; expected [0, 0.3] m")
        if not self.max_fingertip_force > 0.0:
            raise ConfigError(
                f"robot.safety.max_fingertip_force={self.max_fingertip_force}; expected > 0 N"
            )
