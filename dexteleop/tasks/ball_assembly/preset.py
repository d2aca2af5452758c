"""Ball Assembly presets: the scene's sizes and poses, the ball's physics, the stage thresholds.

Positions are in the robot world (Z up, X forward, Y left) [m], masses in kg, times in s.
``PRESETS`` holds the default task and its named variants (a debugging variant with the
physics fixed, and the ball contact models of the balance-term study).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from dexteleop.errors import ConfigError
from dexteleop.tasks.ball_assembly.stage_detector import BallAssemblyThresholds
from dexteleop.tasks.object_physics import ObjectContact, ObjectPhysics, ParamRange


@dataclass(frozen=True)
class BallAssemblyPreset:
    """Ball Assembly: grasp a slippery ball with the right hand and place it in a holder.

    Attributes:
        name: preset name.
        instruction: task text stored in datasets.
        side: the arm that does the task.
        ball_radius: [m].
        ball_xy: ball start on the table (x, y) [m]; it rests on the table top.
        holder_xy: holder axis (x, y) [m].
        holder_base_radius, holder_base_height: the pedestal cylinder [m].
        holder_inner_radius: radius of the socket ring the ball sits on [m]
            (< ``ball_radius``); the ring sits on top of the pedestal.
        holder_lip_height: height of the socket ring [m].
        ball: mass and friction ranges (a slippery ball: low sliding friction).
        position_jitter: half-width of the uniform shift of the ball start in x and y [m],
            drawn per trial when the trial varies the start (``set_trial(...,
            vary_start=True)``: demonstrations for policy learning). 3 cm: the ball is put
            down by hand on a marked spot. Trajectory replay keeps the nominal start.
        stages: the stage detector's thresholds (lift, hold, drop, placement).
    """

    name: str = "ball_assembly"
    instruction: str = "Pick up the ball and place it in the holder."
    side: str = "right"
    ball_radius: float = 0.035
    ball_xy: tuple[float, float] = (0.32, -0.24)
    holder_xy: tuple[float, float] = (0.34, -0.02)
    holder_base_radius: float = 0.045
    holder_base_height: float = 0.03
    holder_inner_radius: float = 0.024
    holder_lip_height: float = 0.015
    ball: ObjectPhysics = field(
        default_factory=lambda: ObjectPhysics(
            mass=ParamRange(0.10, 0.06, 0.16),
            friction=ParamRange(0.5, 0.35, 0.7),
            contact=ObjectContact(torsional=0.003, rolling=0.001),
        )
    )
    position_jitter: float = 0.03
    stages: BallAssemblyThresholds = field(default_factory=BallAssemblyThresholds)

    def __post_init__(self) -> None:
        if self.side not in ("left", "right"):
            raise ConfigError(f"{self.name}.side={self.side!r}; expected 'left' or 'right'")
        if not 0.0 < self.holder_inner_radius < self.ball_radius:
            raise ConfigError(
                f"{self.name}.holder_inner_radius={self.holder_inner_radius}; expected in "
                f"(0, ball_radius={self.ball_radius}) so the ball sits on the socket"
            )


# Ball contact variants for the balance-term study (docs/method.md, "Can the sim show a
# destabilising torque"). The default ball resists spinning about a contact normal with
# 0.003 m x normal force and rolling with 0.001 m x normal force, a ~1 cm-radius contact
# patch. A fingertip pad pressed on a 7 cm ball at 2.5-8 N makes a patch of about 4 mm
# radius; with Hertz-like pressure the largest torsional moment is (3 pi / 16) mu N a =
# 0.59 x 0.5 x 4 mm ~ 1.2 mm x N, and a lossy silicone pad's rolling-resistance lever is a
# fraction (~0.05-0.1) of that patch, ~0.2 mm. ``_LOW_SPIN`` uses those physical values;
# ``_POINT`` (condim 3) removes torsional and rolling resistance entirely, the bounding
# case in which only sliding friction holds the ball against a torque.
_LOW_SPIN_BALL_CONTACT = ObjectContact(torsional=0.0012, rolling=0.0002)
_POINT_BALL_CONTACT = ObjectContact(condim=3, torsional=0.0, rolling=0.0)


def _ball_contact_variant(name: str, contact: ObjectContact) -> BallAssemblyPreset:
    """Ball Assembly with the default physics ranges and another ball contact model."""
    base = BallAssemblyPreset()
    return replace(base, name=name, ball=replace(base.ball, contact=contact))


PRESETS: dict[str, BallAssemblyPreset] = {
    "ball_assembly": BallAssemblyPreset(),
    # Physics fixed at nominal on every trial (ranges collapsed), for debugging a script.
    "ball_assembly_nominal": replace(
        BallAssemblyPreset(),
        name="ball_assembly_nominal",
        ball=ObjectPhysics(
            mass=ParamRange(0.10, 0.10, 0.10),
            friction=ParamRange(0.5, 0.5, 0.5),
            contact=ObjectContact(torsional=0.003, rolling=0.001),
        ),
    ),
    # The ball's contact model varied, physics ranges unchanged (comment above).
    "ball_assembly_low_spin": _ball_contact_variant(
        "ball_assembly_low_spin", _LOW_SPIN_BALL_CONTACT
    ),
    "ball_assembly_point_contact": _ball_contact_variant(
        "ball_assembly_point_contact", _POINT_BALL_CONTACT
    ),
}
