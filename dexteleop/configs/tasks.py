"""Named presets of the simulated tasks: object sizes and poses, physics ranges, instructions.

A preset fully defines one task variant: the scene objects it adds, where they start,
the instruction text stored in datasets, the per-trial physics ranges and the stage
detector thresholds. Positions are in the robot world (Z up, X forward, Y left) [m],
masses in kg, friction coefficients dimensionless (torsional and rolling ones in m, as
MuJoCo defines them), angles in rad, times in s.

Presets are looked up by name with :func:`task_preset`; the task registry
(:mod:`dexteleop.robots.sim.tasks`) builds a task from its preset.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from dexteleop.errors import ConfigError


@dataclass(frozen=True)
class ParamRange:
    """A physical parameter: its nominal value and the uniform range trials draw it from.

    Attributes:
        nominal: value used when no trial is set (and by the scripted grasp test).
        low, high: bounds of the uniform per-trial draw (``low <= nominal <= high``).
    """

    nominal: float
    low: float
    high: float

    def __post_init__(self) -> None:
        if not self.low <= self.nominal <= self.high:
            raise ConfigError(
                f"ParamRange(nominal={self.nominal}, low={self.low}, high={self.high}); "
                "expected low <= nominal <= high"
            )


@dataclass(frozen=True)
class ObjectContact:
    """Contact parameters carried by an object's geoms (MuJoCo solref/solimp/condim).

    Object geoms get a higher contact priority than the fingertip pads so that the
    object's (randomized) friction governs every contact it takes part in; they therefore
    also carry a soft, pad-like ``solref`` (10 ms time constant, critically damped) so a
    grasp still compresses a few millimetres, as a silicone pad does, instead of meeting a
    rigid contact that a position-controlled hand would squeeze through.

    Attributes:
        solref: (time constant [s], damping ratio).
        solimp: MuJoCo impedance (dmin, dmax, width [m], midpoint, power).
        condim: 6 = sliding, torsional and rolling friction (elliptic cones).
        torsional: torsional friction coefficient [m]: resists spinning about the normal.
        rolling: rolling friction coefficient [m]: stops a ball rolling forever.
    """

    solref: tuple[float, float] = (0.01, 1.0)
    solimp: tuple[float, float, float, float, float] = (0.9, 0.99, 0.002, 0.5, 2.0)
    condim: int = 6
    torsional: float = 0.005
    rolling: float = 0.0002


@dataclass(frozen=True)
class ObjectPhysics:
    """Per-trial physics of one movable object.

    Attributes:
        mass: total mass [kg]; inertia is scaled with it (same shape, same density field).
        friction: sliding friction coefficient of every geom of the object.
        contact: contact softness and the torsional / rolling coefficients.
    """

    mass: ParamRange
    friction: ParamRange
    contact: ObjectContact = field(default_factory=ObjectContact)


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
        position_jitter: half-width of a uniform per-trial shift of the ball start in x
            and y [m]; 0 keeps the start identical across trials, as trajectory replay
            needs.
        lift_margin: stage 1: ball bottom this far above the table [m].
        hold_time: stage 1: grasped and lifted for at least this long [s].
        drop_grace: a grasp may lose all hand contact this long before it counts as a
            drop [s] (contacts flicker at a few ticks).
        above_radius: stage 2: ball centre within this horizontal distance of the holder
            axis [m].
        settle_time: stage 3: resting, released, in the holder for this long [s].
        rest_speed: stage 3: ball speed below this counts as resting [m/s].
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
    position_jitter: float = 0.0
    lift_margin: float = 0.03
    hold_time: float = 0.2
    drop_grace: float = 0.15
    above_radius: float = 0.04
    settle_time: float = 0.3
    rest_speed: float = 0.05

    def __post_init__(self) -> None:
        if self.side not in ("left", "right"):
            raise ConfigError(f"{self.name}.side={self.side!r}; expected 'left' or 'right'")
        if not 0.0 < self.holder_inner_radius < self.ball_radius:
            raise ConfigError(
                f"{self.name}.holder_inner_radius={self.holder_inner_radius}; expected in "
                f"(0, ball_radius={self.ball_radius}) so the ball sits on the socket"
            )


@dataclass(frozen=True)
class StirInCupPreset:
    """Stir in Cup: the left hand holds a cup, the right hand stirs in it with a spoon.

    The spoon starts upright in a fixed utensil stand (handle up), so it is pinched from
    above and can be carried, tip down, into the cup.

    Attributes:
        name: preset name.
        instruction: task text stored in datasets.
        cup_xy: centre of the cup's base on the table (x, y) [m].
        cup_radius: outer radius [m]. 3 cm (a 6 cm tumbler): the robot hand's side grasp
            opens its thumb-to-fingers gap to ~11 cm, which clears a 6 cm cup (plus the pads)
            by ~1.7 cm a side against the operator's ~1 cm tracking error; the earlier 8 cm
            cup left ~1.3 cm and the thumb landed on the rim.
        cup_height: [m].
        cup_wall: wall and bottom thickness [m].
        cup_segments: number of box segments approximating the round wall.
        stand_xy: spoon stand axis (x, y) [m].
        stand_height: height of the stand's collar [m].
        spoon_length: handle tip to bowl tip [m].
        spoon_handle_radius: [m].
        spoon_bowl_radius: bowl sphere radius [m].
        cup, spoon: mass and friction ranges.
        lift_margin: stage 1: cup bottom this far above the table [m] (0: holding it on
            the table counts).
        hold_time: stage 1 and 2: held for at least this long [s].
        drop_grace: no hand contact this long while off the table counts as a drop [s].
        loops: stage 3: full turns of the spoon tip about the cup axis.
        max_tilt: the cup's axis may tilt at most this much from vertical [rad].
        tip_margin: the spoon tip must be this far inside the cup wall [m].
    """

    name: str = "stir_in_cup"
    instruction: str = "Hold the cup with the left hand and stir inside it with the spoon."
    cup_xy: tuple[float, float] = (0.32, 0.20)
    cup_radius: float = 0.03
    cup_height: float = 0.12
    cup_wall: float = 0.004
    cup_segments: int = 16
    stand_xy: tuple[float, float] = (0.30, -0.16)
    stand_height: float = 0.07
    spoon_length: float = 0.18
    spoon_handle_radius: float = 0.005
    spoon_bowl_radius: float = 0.011
    cup: ObjectPhysics = field(
        default_factory=lambda: ObjectPhysics(
            mass=ParamRange(0.15, 0.10, 0.25), friction=ParamRange(0.8, 0.6, 1.0)
        )
    )
    spoon: ObjectPhysics = field(
        default_factory=lambda: ObjectPhysics(
            mass=ParamRange(0.03, 0.02, 0.05), friction=ParamRange(0.8, 0.6, 1.0)
        )
    )
    lift_margin: float = 0.01
    hold_time: float = 0.2
    drop_grace: float = 0.15
    loops: int = 3
    max_tilt: float = 0.5
    tip_margin: float = 0.002

    def __post_init__(self) -> None:
        if self.cup_segments < 6:
            raise ConfigError(f"{self.name}.cup_segments={self.cup_segments}; expected >= 6")
        if not 0.0 < self.cup_wall < self.cup_radius / 2:
            raise ConfigError(
                f"{self.name}.cup_wall={self.cup_wall}; expected in (0, cup_radius/2)"
            )
        if self.loops < 1:
            raise ConfigError(f"{self.name}.loops={self.loops}; expected an integer >= 1")


TaskPreset = BallAssemblyPreset | StirInCupPreset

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


TASK_PRESETS: dict[str, TaskPreset] = {
    "ball_assembly": BallAssemblyPreset(),
    "stir_in_cup": StirInCupPreset(),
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


def task_preset(name: str) -> TaskPreset:
    """The preset called ``name``; raises :class:`ConfigError` listing the valid names."""
    try:
        return TASK_PRESETS[name]
    except KeyError:
        raise ConfigError(
            f"unknown task preset {name!r}; expected one of {sorted(TASK_PRESETS)}"
        ) from None
