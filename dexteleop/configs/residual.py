"""Parameters of the tactile residual (paper section 3.3, eq. 6-17), SI units throughout.

One dataclass, :class:`ResidualConfig`, draccus-compatible (plain fields with defaults),
plus named presets in :data:`RESIDUAL_PRESETS`. Names follow the paper's symbols where it
has them. Cost weights are chosen so that every QP term is a squared length: force and
torque errors are turned into displacements by the virtual stiffnesses ``K_F``/``K_tau``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from dexteleop.errors import ConfigError

RESIDUAL_METHODS: tuple[str, ...] = ("none", "pd", "force_tracking", "dexteleop")
QP_SOLVERS: tuple[str, ...] = ("box_qp", "proxsuite")
CONTACT_GROUPINGS: tuple[str, ...] = ("per_hand", "joint")
STIFFNESS_MODELS: tuple[str, ...] = ("servo", "constant")
RESIDUAL_JOINT_SETS: tuple[str, ...] = ("hand", "arm_hand")
BALANCE_TARGETS: tuple[str, ...] = ("load", "constant")


@dataclass
class ResidualConfig:
    """Tactile residual parameters.

    Attributes:
        method: residual method, one of :data:`RESIDUAL_METHODS`.
        solver: box-QP backend, one of :data:`QP_SOLVERS`.
        control_rate_hz: tick rate of the teleoperator [Hz]; sets the slew limit per tick.
        force_sign: +1 when the tactile forces are the forces the object exerts on the
            fingertip (what a tactile sensor measures; the paper's convention), -1 when they
            are the forces the fingertip exerts on the object.
        f_release: force magnitude at or below which a contact is released [N].
        f_contact: force magnitude at or above which a contact is established [N].
        activation_slope: logistic slope ``k`` of the activation weight [1/N]; the midpoint
            ``m`` is ``(f_release + f_contact) / 2``.
        f_min, f_max: safe force window per fingertip [N].
        friction_cones: split each contact's force about the pad's surface normal and keep
            it inside its friction cone (``friction_cones.py``): the window acts on the
            normal force, along the pad normal, with a floor that holds the measured
            tangential load (preset ``dexteleop_cones``). False (default): the paper's
            window on ``||f_i||`` along the force; the cones lift more balls but drop more
            in transport and lose the spoon (``docs/method.md``).
        friction_prior: friction coefficient assumed before two contacts, and the highest
            estimate; 1.0 is silicone skin on dry surfaces, high so that the floor starts
            low.
        friction_min: lowest friction estimate; 0.2 is below PTFE-like plastics on skin,
            the most slippery objects a hand is asked to hold.
        friction_estimate: estimate the friction from the cone ratios the grasp needs
            (``FrictionEstimator``); False keeps ``friction_prior``.
        grip_safety_margin: the grip's safety margin over the slip force, as a fraction of
            the normal force, ``(f_n - f_n,slip) / f_n``; people keep 0.1-0.4 (Westling
            and Johansson 1984), 0.25 is the middle.
        f_hard: hard limit per fingertip [N]: the cone floor never asks more, and a contact
            whose floor lifts it above ``f_max`` is opened only above ``f_hard``.
        cone_pass_through: a contact at its cone limit gets the operator's own closing (the
            force ``fhat`` the command alone would produce), up to ``f_hard``: while a
            grasp slips the operator's closing intent passes through.
        load_floor: the floor also covers an equal share of the estimated load carried by
            friction alone (``dexteleop`` with ``balance_targets="load"``).
        tangential_stiffness_ratio: the QP's force model at a sticking contact, tangential
            over normal contact stiffness ``k_t / k_n``, in (0, 1]: 1 (default) is the
            isotropic ``K_i I``; 2/3 is Mindlin's ratio ``2(1 - nu) / (2 - nu)`` for an
            incompressible elastomer pad (``nu = 0.5``). Below 1 needs ``friction_cones``
            (the pad normal splits a contact's displacement).
        sliding_friction: the balance rows' force model at a contact at its estimated
            friction (sliding): its tangential force follows its normal force,
            ``df_t = mu_hat df_n`` along the slip, and its tangential displacement changes
            nothing, so the balance term sees that pressing harder is what raises the
            friction that carries the load. Needs ``friction_cones``.
        stiffness_model: how the contact stiffness ``K_i`` of each fingertip is obtained, one
            of :data:`STIFFNESS_MODELS`: ``"servo"`` (default) from the position-servo gains
            and the contact Jacobian in series with the pad (``ContactStiffness``),
            ``"constant"`` the single ``stiffness`` for every fingertip.
        stiffness: ``K_F`` [N/m]: the contact stiffness of the ``"constant"`` model, and the
            reference stiffness that turns net-force errors into displacements in ``l_B``.
        pad_stiffness: normal stiffness of a fingertip pad against the object [N/m] (series
            compliance of the ``"servo"`` model); 2.5e4 N/m is what the simulated pads show
            (0.3 mm at 7.5 N).
        force_gain: fraction ``alpha`` in (0, 1] of a fingertip's predicted force error the
            residual corrects per tick. 1 is dead-beat for an exact ``K_i``; below 1 the loop
            tolerates a stiffness error up to a factor ``2 / alpha`` and filters contact
            transients, and it is still integral (the error, not the residual, is scaled).
        hold_margin: how far [m] the residual may close a fingertip along its normal
            beyond the operator's command to keep a contact at ``f_min`` (at least
            ``(f_min - f_release) / K_i``); ``inf`` leaves closing unlimited (the
            paper). Sized to the tracking error: a Quest fingertip error of ~1 cm that
            briefly opens the hand must not release the object, an operator who opens the
            hand further does.
        release_opening_rad: the operator lets go of what a hand holds once its commanded
            finger flexion (summed per finger, averaged over the hand's five fingers) has
            opened this far [rad] below its value at the grasp; the hand's contacts then
            leave the residual until the operator closes again (half that opening) or the
            contacts end. :data:`NEVER_RELEASE_OPENING` never (the paper, which does not
            say how a residual lets go). 0.8 rad is twice the largest drop a hold shows
            under the headset's tracking error and under a third of a release's.
        slip_speed: a hand whose contact point moves on a pad faster than this [m/s]
            slips: none of its fingers opens further (``PadSlip``);
            :data:`NEVER_SLIP_SPEED` (default) never. Presets ``dexteleop_slip`` and
            ``force_tracking_slip`` use :data:`SLIP_SPEED`.
        window_relax: inside the window, return a fingertip's residual towards the
            operator's command as far as the force stays inside the window (True), or hold
            it (False): the residual is only as large as the window needs.
        opposed_ceiling: with the balance term (method ``dexteleop``), raise each
            contact's ceiling to the part of the others' push (same contact group) that
            points into it, at most ``f_hard`` (``opposed_ceiling.py``): the window does not
            open the thumb that the closing fingers press the object against. Force
            tracking has no balance and keeps the paper's per-finger window. Opt-in
            (preset ``dexteleop_opposed``): no measurable gain on held-out operators
            (``studies/residual_opposed``).
        torque_stiffness: ``K_tau`` mapping a torque error to a moment of displacement
            [N/m]; equal to ``stiffness`` is the consistent choice.
        lambda_f: weight of the localized force tracking term ``l_F`` [1/m^2].
        lambda_fb: weight of the net-force balance term [1/m^2].
        lambda_tb: weight of the net-torque balance term [1/m^4].
        epsilon_force: deadband on the net force error [N]. On top of it, the balance term
            is only applied as far as it keeps every active fingertip's predicted force in
            ``[f_min, f_max]`` (or no further out than force tracking alone would leave it).
        epsilon_torque: deadband on the net torque error [N m].
        balance_targets: where ``F*``, ``tau*`` come from, one of :data:`BALANCE_TARGETS`:
            ``"load"`` (default) the held object's load estimated from the tactile readings
            once the grasp is steady (``ObjectLoadEstimator``: weight plus inertial load of
            the measured motion), ``"constant"`` the fixed ``force_target``/``torque_target``.
        force_target: target net contact force ``F*`` per contact group, world [N]
            (``balance_targets="constant"``).
        torque_target: target net torque ``tau*`` about the object centre, world [N m]
            (``balance_targets="constant"``).
        load_settle_s: how long the same two or more fingertips must be active before the
            load is estimated [s].
        load_steady_accel: largest contact-centroid acceleration at which the grasp counts
            as steady [m/s^2].
        load_time_constant_s: low-pass time constant of the mass and torque estimates [s].
        load_accel_ticks: spacing of the second difference of the contact centroid that
            gives its acceleration [ticks].
        balance_guard: keep ``l_B`` secondary to the force window (the ``dexteleop``
            guard, see ``docs/method.md``); False uses the full QP's minimiser as is.
        residual_joints: which joints the QP residual may correct, one of
            :data:`RESIDUAL_JOINT_SETS`: ``"hand"`` (default) the 22 finger joints of each hand
            holding a contact, ``"arm_hand"`` the whole 28-joint arm+hand branch. The paper
            applies "localized" corrections through the fingertip contact Jacobians; on a
            held, movable object the arm carries hand *and* object, so an arm correction
            changes no grasp force (the fixed-object force model says it does) and only
            drags the grasp away from where the operator moves it.
        contact_groups: ``"per_hand"`` (each hand holds its own object) or ``"joint"``
            (both hands hold one object).
        nominal_weight_arm, nominal_weight_hand: ``H_0`` diagonal that keeps ``q_final``
            near the operator's command ``q_tele`` [1/rad^2]; the arm is heavier so that
            corrections prefer the fingers.
        smoothness_weight: ``H_0``/``g_0`` term ``||dq - dq_prev||^2`` that smooths the
            residual over ticks [1/rad^2].
        slew_scale_arm, slew_scale_hand: fraction of each joint's maximum speed ``v_max``
            the residual may change per second; ``delta = scale * v_max / control_rate_hz``.
        pd_kp: joint PD baseline proportional gain [rad/N] per finger flexion joint.
        pd_kd: joint PD baseline derivative gain [rad s/N].
        box_qp_max_iter: projected-Newton iteration cap of the own solver, after which its
            exact active-set phase finishes the solve.
        proxsuite_eps_abs: proxsuite absolute tolerance; 1e-8 or tighter (looser returned
            wrong active sets on this problem).
    """

    method: str = "dexteleop"
    solver: str = "box_qp"
    control_rate_hz: float = 30.0
    force_sign: float = 1.0
    f_release: float = 0.2
    f_contact: float = 0.5
    activation_slope: float = 40.0
    f_min: float = 2.5
    f_max: float = 8.0
    friction_cones: bool = False
    friction_prior: float = 1.0
    friction_min: float = 0.2
    friction_estimate: bool = True
    grip_safety_margin: float = 0.25
    f_hard: float = 15.0
    cone_pass_through: bool = True
    load_floor: bool = True
    tangential_stiffness_ratio: float = 1.0
    sliding_friction: bool = False
    stiffness_model: str = "servo"
    stiffness: float = 800.0
    pad_stiffness: float = 2.5e4
    force_gain: float = 0.5
    hold_margin: float = 0.012
    release_opening_rad: float = 0.8
    slip_speed: float = 100.0
    window_relax: bool = True
    opposed_ceiling: bool = False
    torque_stiffness: float = 800.0
    lambda_f: float = 1.0e4
    lambda_fb: float = 200.0
    lambda_tb: float = 2.0e5
    epsilon_force: float = 0.5
    epsilon_torque: float = 0.02
    force_target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    torque_target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    balance_targets: str = "load"
    load_settle_s: float = 0.3
    load_steady_accel: float = 1.5
    load_time_constant_s: float = 0.5
    load_accel_ticks: int = 3
    balance_guard: bool = True
    contact_groups: str = "per_hand"
    residual_joints: str = "hand"
    nominal_weight_arm: float = 100.0
    nominal_weight_hand: float = 0.1
    smoothness_weight: float = 0.05
    slew_scale_arm: float = 0.1
    slew_scale_hand: float = 0.5
    pd_kp: float = 0.02
    pd_kd: float = 0.0005
    box_qp_max_iter: int = 20
    proxsuite_eps_abs: float = 1.0e-9

    def __post_init__(self) -> None:
        self.validate()

    @property
    def dt(self) -> float:
        """Control period [s]."""
        return 1.0 / self.control_rate_hz

    @property
    def activation_midpoint(self) -> float:
        """Logistic midpoint ``m = (f_release + f_contact) / 2`` [N]."""
        return 0.5 * (self.f_release + self.f_contact)

    def validate(self) -> None:
        """Raise :class:`ConfigError` naming the offending field, value and valid range."""
        if self.method not in RESIDUAL_METHODS:
            raise ConfigError(
                f"method {self.method!r} is unknown; valid: {', '.join(RESIDUAL_METHODS)}"
            )
        if self.solver not in QP_SOLVERS:
            raise ConfigError(f"solver {self.solver!r} is unknown; valid: {', '.join(QP_SOLVERS)}")
        if self.contact_groups not in CONTACT_GROUPINGS:
            raise ConfigError(
                f"contact_groups {self.contact_groups!r} is unknown; "
                f"valid: {', '.join(CONTACT_GROUPINGS)}"
            )
        if self.residual_joints not in RESIDUAL_JOINT_SETS:
            raise ConfigError(
                f"residual_joints {self.residual_joints!r} is unknown; "
                f"valid: {', '.join(RESIDUAL_JOINT_SETS)}"
            )
        if self.balance_targets not in BALANCE_TARGETS:
            raise ConfigError(
                f"balance_targets {self.balance_targets!r} is unknown; "
                f"valid: {', '.join(BALANCE_TARGETS)}"
            )
        if self.stiffness_model not in STIFFNESS_MODELS:
            raise ConfigError(
                f"stiffness_model {self.stiffness_model!r} is unknown; "
                f"valid: {', '.join(STIFFNESS_MODELS)}"
            )
        if not (math.isfinite(self.force_gain) and 0.0 < self.force_gain <= 1.0):
            raise ConfigError(f"force_gain is {self.force_gain}; expected a value in (0, 1]")
        if self.force_sign not in (1.0, -1.0):
            raise ConfigError(f"force_sign is {self.force_sign}; expected +1.0 or -1.0")
        positive = (
            "control_rate_hz",
            "activation_slope",
            "stiffness",
            "pad_stiffness",
            "torque_stiffness",
            "nominal_weight_arm",
            "nominal_weight_hand",
            "proxsuite_eps_abs",
            "friction_prior",
            "friction_min",
        )
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ConfigError(f"{name} is {value}; expected a finite value > 0")
        non_negative = (
            "f_release",
            "lambda_f",
            "lambda_fb",
            "lambda_tb",
            "epsilon_force",
            "epsilon_torque",
            "load_settle_s",
            "load_steady_accel",
            "load_time_constant_s",
            "smoothness_weight",
            "slew_scale_arm",
            "slew_scale_hand",
            "pd_kp",
            "pd_kd",
        )
        for name in non_negative:
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ConfigError(f"{name} is {value}; expected a finite value >= 0")
        if not self.release_opening_rad > 0.0:  # inf allowed: never let go
            raise ConfigError(
                f"release_opening_rad is {self.release_opening_rad}; expected > 0 rad (or inf)"
            )
        if not self.slip_speed > 0.0:
            raise ConfigError(f"slip_speed is {self.slip_speed}; expected > 0 m/s")
        if not self.hold_margin >= 0.0:  # inf allowed: unlimited closing
            raise ConfigError(f"hold_margin is {self.hold_margin}; expected a value >= 0 (or inf)")
        if self.load_accel_ticks < 1:
            raise ConfigError(f"load_accel_ticks is {self.load_accel_ticks}; expected >= 1")
        if not self.f_release < self.f_contact:
            raise ConfigError(
                f"f_release={self.f_release} N must be below f_contact={self.f_contact} N "
                "(the hysteresis band)"
            )
        if not self.f_contact <= self.f_min < self.f_max:
            raise ConfigError(
                f"force window [{self.f_min}, {self.f_max}] N must satisfy "
                f"f_contact ({self.f_contact} N) <= f_min < f_max"
            )
        if not self.friction_min <= self.friction_prior:
            raise ConfigError(
                f"friction_min={self.friction_min} must not exceed "
                f"friction_prior={self.friction_prior}"
            )
        if not (math.isfinite(self.grip_safety_margin) and 0.0 <= self.grip_safety_margin < 1.0):
            raise ConfigError(
                f"grip_safety_margin is {self.grip_safety_margin}; expected a fraction in [0, 1)"
            )
        rho = self.tangential_stiffness_ratio
        if not (math.isfinite(rho) and 0.0 < rho <= 1.0):
            raise ConfigError(f"tangential_stiffness_ratio is {rho}; expected k_t / k_n in (0, 1]")
        if (rho != 1.0 or self.sliding_friction) and not self.friction_cones:
            raise ConfigError(
                f"tangential_stiffness_ratio={rho}, sliding_friction={self.sliding_friction} "
                "need friction_cones=True (the pad normal splits a contact's displacement)"
            )
        if not (math.isfinite(self.f_hard) and self.f_hard >= self.f_max):
            raise ConfigError(
                f"f_hard is {self.f_hard} N; expected a finite limit >= f_max ({self.f_max} N)"
            )
        if self.proxsuite_eps_abs > 1e-8:
            raise ConfigError(
                f"proxsuite_eps_abs is {self.proxsuite_eps_abs}; expected <= 1e-8 "
                "(looser settings return wrong solutions on this problem)"
            )
        if self.box_qp_max_iter < 1:
            raise ConfigError(f"box_qp_max_iter is {self.box_qp_max_iter}; expected >= 1")
        for name in ("force_target", "torque_target"):
            value = tuple(getattr(self, name))
            if len(value) != 3 or not all(math.isfinite(v) for v in value):
                raise ConfigError(f"{name} is {value}; expected 3 finite numbers")


# Closing beyond the operator's command not limited: 1 m is past any fingertip's travel
# (finite, so that configs stay JSON-serialisable).
UNLIMITED_HOLD_MARGIN = 1.0
# No slip gate: 100 m/s is past any contact point's speed on a pad (finite, as below).
NEVER_SLIP_SPEED = 100.0
# The slip gate's threshold [m/s]: of 0.01, 0.02 and 0.05 on Ball Assembly development
# recordings (operator seeds 1000-1019, the gated residual in the loop), the one that placed
# most; 0.05 lifted no more balls than no gate (docs/method.md, "Slip while the grasp forms").
SLIP_SPEED = 0.02
# Never let go: 100 rad per finger is past any hand's flexion travel (finite, as above).
NEVER_RELEASE_OPENING = 100.0

# The paper's formulation literally (sec. 3.3, eq. 9-17): Delta q over the arm and hand
# joints, one constant K_F (and K_tau), the whole force error corrected per tick
# (alpha = 1), closing not limited, no release, an in-window residual held, l_B not
# guarded, the window on ||f_i||. Its F*,
# tau* are the "target load specifications": the load estimate (see ObjectLoadEstimator).
PAPER = ResidualConfig(
    residual_joints="arm_hand",
    stiffness_model="constant",
    force_gain=1.0,
    window_relax=False,
    hold_margin=UNLIMITED_HOLD_MARGIN,
    release_opening_rad=NEVER_RELEASE_OPENING,
    balance_guard=False,
    friction_cones=False,
)

# Tangential over normal stiffness of an elastic contact, 2(1 - nu) / (2 - nu) (Mindlin,
# J. Appl. Mech. 1949; Johnson, Contact Mechanics, 1985, sec. 7.2), at nu = 0.5 (rubber-like,
# incompressible pads).
MINDLIN_RATIO = 2.0 / 3.0

RESIDUAL_PRESETS: dict[str, ResidualConfig] = {
    "dexteleop": ResidualConfig(),
    "force_tracking": ResidualConfig(method="force_tracking"),
    "pd": ResidualConfig(method="pd"),
    "none": ResidualConfig(method="none"),
    "bimanual_object": ResidualConfig(contact_groups="joint"),
    "paper": PAPER,
    # Ablations of the default, one change each (docs/method.md, "Deviations").
    "balance_only": ResidualConfig(lambda_f=0.0, balance_guard=False),
    "dexteleop_no_guard": ResidualConfig(balance_guard=False),
    "dexteleop_arm_hand": ResidualConfig(residual_joints="arm_hand"),
    "dexteleop_zero_targets": ResidualConfig(balance_targets="constant"),
    "dexteleop_constant_stiffness": ResidualConfig(stiffness_model="constant"),
    "dexteleop_alpha1": ResidualConfig(force_gain=1.0),
    "dexteleop_no_relax": ResidualConfig(window_relax=False),
    "dexteleop_no_margin": ResidualConfig(hold_margin=UNLIMITED_HOLD_MARGIN),
    "dexteleop_no_release": ResidualConfig(release_opening_rad=NEVER_RELEASE_OPENING),
    # The window's ceiling raised to the balance demand (docs/method.md), opt-in: no
    # measurable gain on held-out operators.
    "dexteleop_opposed": ResidualConfig(opposed_ceiling=True),
    # The slip gate (docs/method.md), opt-in: it loses Stir in Cup's cup.
    "dexteleop_slip": ResidualConfig(slip_speed=SLIP_SPEED),
    "force_tracking_slip": ResidualConfig(method="force_tracking", slip_speed=SLIP_SPEED),
    "force_tracking_arm_hand": ResidualConfig(method="force_tracking", residual_joints="arm_hand"),
    # The friction cones (docs/method.md), and their elements one off each.
    "dexteleop_cones": ResidualConfig(friction_cones=True),
    "force_tracking_cones": ResidualConfig(method="force_tracking", friction_cones=True),
    "dexteleop_cones_no_friction_estimate": ResidualConfig(
        friction_cones=True, friction_estimate=False
    ),
    "dexteleop_cones_no_load_floor": ResidualConfig(friction_cones=True, load_floor=False),
    "dexteleop_cones_no_pass_through": ResidualConfig(friction_cones=True, cone_pass_through=False),
    # The tangential force model on the cones (docs/method.md), and its elements one off each.
    "dexteleop_cones_tangential": ResidualConfig(
        friction_cones=True, tangential_stiffness_ratio=MINDLIN_RATIO, sliding_friction=True
    ),
    "force_tracking_cones_tangential": ResidualConfig(
        method="force_tracking", friction_cones=True, tangential_stiffness_ratio=MINDLIN_RATIO
    ),
    "dexteleop_cones_tangential_no_sliding": ResidualConfig(
        friction_cones=True, tangential_stiffness_ratio=MINDLIN_RATIO
    ),
    "dexteleop_cones_sliding": ResidualConfig(friction_cones=True, sliding_friction=True),
}


def residual_preset(name: str, **overrides: object) -> ResidualConfig:
    """A copy of a named preset with field overrides, e.g. ``residual_preset("pd", pd_kp=0.01)``."""
    try:
        base = RESIDUAL_PRESETS[name]
    except KeyError:
        raise ConfigError(
            f"residual preset {name!r} is unknown; valid: {', '.join(RESIDUAL_PRESETS)}"
        ) from None
    return replace(base, **overrides)  # type: ignore[arg-type]
