"""Residual methods behind one interface, selectable by name (the paper's baselines + ours).

* ``none``: no residual.
* ``pd``: joint-level PD on the finger flexion joints from raw tactile thresholds.
* ``force_tracking``: the QP with the localized force term ``l_F`` only.
* ``dexteleop``: the QP with ``l_F`` and the balance term ``l_B``.

A method returns a *raw* residual;
:class:`~dexteleop.residual.tactile_residual.TactileResidual` applies the
same joint-limit and slew clamp to every method afterwards.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar, NamedTuple

import numpy as np
from numpy.typing import NDArray

from dexteleop.configs.residual import ResidualConfig
from dexteleop.errors import ConfigError
from dexteleop.models.bimanual_constants import (
    HAND_SLICES,
    HAND_TIPS,
    NUM_FINGERTIPS,
    NUM_JOINTS,
)
from dexteleop.models.sharpa_wave_constants import FINGERS, HAND_JOINT_NAMES, SIDES
from dexteleop.residual.box_qp import BoxQPResult
from dexteleop.residual.contact_state import ContactEstimate
from dexteleop.residual.friction_cones import (
    ContactCones,
    FrictionEstimate,
    cone_window,
    load_floor,
)
from dexteleop.residual.object_load import LoadTargets, ObjectLoadEstimator
from dexteleop.residual.qp_solvers import BoxQPBackend, make_box_qp_solver
from dexteleop.residual.residual_problem import JointLimits, ResidualProblem, ResidualQP

# Flexion joints per finger (the joints the PD baseline opens); abduction joints and the
# pinky's palm joint do not move a fingertip away from a grasped object.
_FLEXION_SUFFIXES = ("_FE", "_PIP", "_DIP", "_IP")


def finger_flexion_joints() -> tuple[NDArray[np.intp], ...]:
    """For each of the 10 fingertips, the indices (into 56) of its flexion joints.

    On the Sharpa Wave every flexion joint closes towards positive angles, so opening is
    the negative direction.
    """
    out = []
    for side in SIDES:
        start = HAND_SLICES[side].start
        for finger in FINGERS:
            idx = [
                start + j
                for j, name in enumerate(HAND_JOINT_NAMES)
                if name.startswith(f"{finger}_") and name.endswith(_FLEXION_SUFFIXES)
            ]
            out.append(np.array(idx, dtype=np.intp))
    return tuple(out)


def hand_flexion_joints() -> tuple[NDArray[np.intp], ...]:
    """For each hand (left, right), the indices (into 56) of all its fingers' flexion joints."""
    fingers = finger_flexion_joints()
    return tuple(np.concatenate(fingers[tips]) for tips in HAND_TIPS)


class RawResidual(NamedTuple):
    """A method's residual before the shared clamp.

    Attributes:
        dq: (56,) raw residual [rad].
        problem: the QP that was built (QP methods with an active contact), else None.
        solution: the QP solution, else None.
        balance_scale: fraction ``s`` of the balance correction the window guard let
            through (1: the full QP's minimiser was used; < 1: a blend with the
            force-tracking minimiser).
        load: the balance targets of this tick (``balance_targets="load"``), else None.
    """

    dq: NDArray[np.float64]
    problem: ResidualQP | None
    solution: BoxQPResult | None
    balance_scale: float = 1.0
    load: LoadTargets | None = None


class ResidualMethod(ABC):
    """Base class: ``compute`` maps one tick's inputs to a raw residual.

    Args:
        config: residual parameters.
        limits: joint limits (canonical order).
    """

    name: ClassVar[str]
    # Whether ``compute`` reads the contact Jacobians (callers may pass None otherwise).
    needs_jacobians: ClassVar[bool] = True

    def __init__(self, config: ResidualConfig, limits: JointLimits) -> None:
        self.config = config
        self.limits = limits

    def reset(self) -> None:  # noqa: B027 - optional hook, most methods keep no state
        """Forget per-episode state."""

    @abstractmethod
    def compute(
        self,
        q_tele: NDArray[np.float64],
        dq_prev: NDArray[np.float64],
        q_cmd_prev: NDArray[np.float64],
        contact: ContactEstimate,
        jacobians: NDArray[np.float64] | None,
        cones: tuple[ContactCones, FrictionEstimate] | None = None,
    ) -> RawResidual:
        """Raw residual for this tick (see :class:`ResidualProblem.build` for the arguments;
        ``cones``: this tick's friction-cone split and estimate, None without them)."""


class NoResidual(ResidualMethod):
    """Exact kinematic mapping: ``dq = 0``."""

    name = "none"
    needs_jacobians = False

    def compute(self, q_tele, dq_prev, q_cmd_prev, contact, jacobians, cones=None) -> RawResidual:
        return RawResidual(np.zeros(NUM_JOINTS), None, None)


class JointPDResidual(ResidualMethod):
    """Joint-level PD baseline: open a finger's flexion joints when its raw force exceeds ``f_max``.

    Per fingertip, ``e_i = max(||f_i|| - f_max, 0)`` [N] from the raw reading (no
    hysteresis, no Jacobian) and ``u_i = max(kp e_i + kd de_i/dt, 0)`` [rad] is subtracted
    from every flexion joint of that finger. It is proportional, not integral, so it settles
    above ``f_max``: that is the baseline's known weakness.
    """

    name = "pd"
    needs_jacobians = False

    def __init__(self, config: ResidualConfig, limits: JointLimits) -> None:
        super().__init__(config, limits)
        self.flexion = finger_flexion_joints()
        self.e_prev = np.zeros(NUM_FINGERTIPS)

    def reset(self) -> None:
        self.e_prev[:] = 0.0

    def compute(self, q_tele, dq_prev, q_cmd_prev, contact, jacobians, cones=None) -> RawResidual:
        cfg = self.config
        e = np.maximum(contact.magnitudes - cfg.f_max, 0.0)
        u = np.maximum(cfg.pd_kp * e + cfg.pd_kd * (e - self.e_prev) / cfg.dt, 0.0)
        self.e_prev = e
        dq = np.zeros(NUM_JOINTS)
        for i, joints in enumerate(self.flexion):
            dq[joints] = -u[i]
        return RawResidual(dq, None, None)


class QPResidual(ResidualMethod):
    """Residual from the box QP; subclasses choose whether the balance term is in."""

    balance: ClassVar[bool]

    def __init__(self, config: ResidualConfig, limits: JointLimits) -> None:
        super().__init__(config, limits)
        self.problem = ResidualProblem(config, limits)
        # One persistent solver per variable set (left, right, both) and role (full QP,
        # force-tracking-only QP of the balance guard) so warm starts match.
        self._solvers: dict[tuple[int, int, str], BoxQPBackend] = {}
        self._load: ObjectLoadEstimator | None = None

    def reset(self) -> None:
        self._solvers.clear()
        if self._load is not None:
            self._load.reset()

    def _load_targets(self, contact: ContactEstimate) -> LoadTargets | None:
        if not (self.balance and self.config.balance_targets == "load"):
            return None
        if self._load is None or self._load.n_groups != len(contact.groups):
            self._load = ObjectLoadEstimator(self.config, len(contact.groups))
        return self._load.update(contact)

    def _solver(self, joints: NDArray[np.intp], role: str = "full") -> BoxQPBackend:
        key = (int(joints[0]), int(joints.size), role)
        solver = self._solvers.get(key)
        if solver is None:
            solver = make_box_qp_solver(self.config.solver, self.config)
            self._solvers[key] = solver
        return solver

    def compute(self, q_tele, dq_prev, q_cmd_prev, contact, jacobians, cones=None) -> RawResidual:
        dq = self.problem.nominal_residual(dq_prev)
        # Updated on every tick (contact or not) so that a release forgets the object.
        load = self._load_targets(contact)
        if not contact.active.any():
            return RawResidual(dq, None, None, 1.0, load)
        if jacobians is None:
            raise ConfigError(
                f"residual method {self.name!r} needs contact Jacobians (10, 3, 56); got None"
            )
        targets = None if load is None else (load.force, load.torque)
        window = None
        if cones is not None:
            split, friction = cones
            floor = None
            if load is not None and self.config.load_floor:
                floor = load_floor(self.config, contact, split, friction, load)
            window = cone_window(self.config, split, friction, floor)
        problem = self.problem.build(
            q_tele,
            dq_prev,
            q_cmd_prev,
            contact,
            jacobians,
            balance=self.balance,
            load_targets=targets,
            window=window,
        )
        qp = problem.qp
        joints = problem.joints
        x0 = dq_prev[joints]
        solution = self._solver(joints).solve(qp.H, qp.g, qp.lower, qp.upper, x0)
        scale = 1.0
        if problem.local_qp is not None and self.config.balance_guard:
            solution, scale = self._guard_balance(problem, contact, solution, x0)
        dq[joints] = solution.x
        return RawResidual(dq, problem, solution, scale, load)

    def _guard_balance(
        self,
        problem: ResidualQP,
        contact: ContactEstimate,
        full: BoxQPResult,
        x0: NDArray[np.float64],
    ) -> tuple[BoxQPResult, float]:
        """Keep ``l_B`` secondary: use it only as far as the force window allows.

        The balance rows may trade one finger's force against another's. If the full
        solution predicts an active fingertip outside its window (``[f_min, f_max]``, or
        the cone window), the force-tracking
        solution ``x_F`` (no balance rows) is computed and the residual is
        ``x_F + s (x_full - x_F)`` with the largest ``s`` in [0, 1] that leaves no predicted
        force further outside the window than ``x_F`` does. Predicted forces are affine in
        ``x``, so ``s`` is exact, and the blend stays inside the (convex) box.
        """
        fhat, G = problem.predicted_forces, problem.force_sensitivity
        act = contact.active
        lo, hi = problem.window.lower[act], problem.window.upper[act]
        p_full = fhat[act] - G[act] @ full.x
        if np.all((p_full >= lo) & (p_full <= hi)):
            return full, 1.0
        qp = problem.local_qp
        local = self._solver(problem.joints, "local").solve(qp.H, qp.g, qp.lower, qp.upper, x0)
        p_loc = fhat[act] - G[act] @ local.x
        upper = np.maximum(hi, p_loc)
        lower = np.minimum(lo, p_loc)
        d = p_full - p_loc
        with np.errstate(divide="ignore", invalid="ignore"):
            room = np.where(
                d > 0.0, (upper - p_loc) / d, np.where(d < 0.0, (lower - p_loc) / d, 1.0)
            )
        s = float(np.clip(np.min(room, initial=1.0), 0.0, 1.0))
        x = local.x + s * (full.x - local.x)
        kkt = max(full.kkt_error, local.kkt_error)
        converged = full.converged and local.converged
        return BoxQPResult(x, full.iterations + local.iterations, converged, kkt), s


class ForceTrackingResidual(QPResidual):
    """Ablation: localized force tracking ``l_F`` only."""

    name = "force_tracking"
    balance = False


class DexTeleopResidual(QPResidual):
    """The full method: ``l_F + l_B``."""

    name = "dexteleop"
    balance = True


RESIDUAL_METHODS: dict[str, type[ResidualMethod]] = {
    cls.name: cls for cls in (NoResidual, JointPDResidual, ForceTrackingResidual, DexTeleopResidual)
}


def make_residual_method(name: str, config: ResidualConfig, limits: JointLimits) -> ResidualMethod:
    """A residual method by name (valid: the keys of :data:`RESIDUAL_METHODS`)."""
    try:
        cls = RESIDUAL_METHODS[name]
    except KeyError:
        raise ConfigError(
            f"residual method {name!r} is unknown; valid: {', '.join(RESIDUAL_METHODS)}"
        ) from None
    return cls(config, limits)
