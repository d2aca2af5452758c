"""The tactile residual of one teleoperation tick: ``q_final = q_tele + dq`` (paper sec. 3.3).

:class:`TactileResidual` composes the contact state (hysteresis), a residual method
(``none``/``pd``/``force_tracking``/``dexteleop``) and the final joint-limit and slew clamp
that every method goes through. It keeps the state that spans ticks: the hysteresis
flags, ``dq_prev``, the last command and the solver warm starts. Pure math: no clocks,
the tick period comes from the config.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexteleop.configs.residual import ResidualConfig
from dexteleop.models.bimanual_constants import NUM_FINGERTIPS, NUM_JOINTS
from dexteleop.residual.box_qp import BoxQPResult
from dexteleop.residual.contact_state import (
    ContactEstimate,
    ContactState,
    ResidualInputError,
)
from dexteleop.residual.friction_cones import (
    ContactCones,
    FrictionEstimate,
    FrictionEstimator,
    PadGeometry,
    split_cones,
)
from dexteleop.residual.object_load import LoadTargets
from dexteleop.residual.pad_slip import PadSlip
from dexteleop.residual.release_intent import ReleaseIntent
from dexteleop.residual.residual_method import ResidualMethod, make_residual_method
from dexteleop.residual.residual_problem import (
    JointLimits,
    ResidualQP,
    default_joint_limits,
    residual_bounds,
    slew_limits,
)


class ResidualInput(NamedTuple):
    """One tick's inputs, canonical orders, SI units.

    Attributes:
        q_tele: (56,) operator command from retargeting [rad].
        q_measured: (56,) measured joint positions [rad] (where the Jacobians are taken).
        forces_world: (10, 3) fingertip forces, world [N] (sign: ``config.force_sign``).
        points_world: (10, 3) contact points, world [m].
        jacobians: (10, 3, 56) contact-point Jacobians at ``q_measured`` [m/rad], or None
            for methods that need none (``none``, ``pd``).
        fingertip_frames: world rotations (10, 3, 3) and positions (10, 3) [m] of the
            fingertip frames at ``q_measured`` (where the pads are, for the friction
            cones), or None: no cones on this tick.
    """

    q_tele: ArrayLike
    q_measured: ArrayLike
    forces_world: ArrayLike
    points_world: ArrayLike
    jacobians: ArrayLike | None = None
    fingertip_frames: tuple[ArrayLike, ArrayLike] | None = None


class ResidualOutput(NamedTuple):
    """One tick's result.

    Attributes:
        dq: (56,) residual actually applied [rad].
        q_final: (56,) command to send, ``q_tele + dq`` within joint limits [rad].
        dq_raw: (56,) the method's residual before the shared clamp [rad].
        contact: the contact estimate (weights, hysteresis, object centres).
        problem: the QP built this tick (QP methods with contact), else None.
        solution: its solution, else None.
        held: the method returned a non-finite residual and the previous one was held.
        balance_scale: fraction of the balance correction the force-window guard let
            through (1 without a guard intervention).
        load: the balance targets ``F*``, ``tau*`` and the held-mass estimate of this tick
            (``dexteleop`` with ``balance_targets="load"``), else None.
        cones: the friction-cone split of this tick (``friction_cones`` with fingertip
            frames), else None.
        friction: the friction estimate of this tick, with ``cones``.
    """

    dq: NDArray[np.float64]
    q_final: NDArray[np.float64]
    dq_raw: NDArray[np.float64]
    contact: ContactEstimate
    problem: ResidualQP | None
    solution: BoxQPResult | None
    held: bool
    balance_scale: float = 1.0
    load: LoadTargets | None = None
    cones: ContactCones | None = None
    friction: FrictionEstimate | None = None


@dataclass
class ResidualEpisodeStats:
    """Per-episode counters of the residual QP (reset with :meth:`TactileResidual.reset`).

    Attributes:
        qp_solves: ticks on which a QP was solved.
        qp_not_converged: of those, solves whose answer missed the solver's KKT tolerance
            (the residual still uses the best iterate; a nonzero count means the residual
            was not the QP's minimiser on those ticks).
        balance_ticks: ticks with balance rows in the QP (``dexteleop`` method).
        guard_blends: of those, ticks on which the window guard scaled the balance
            correction down (``balance_scale < 1``).
        held: ticks on which a non-finite residual was replaced by the previous one.
    """

    qp_solves: int = 0
    qp_not_converged: int = 0
    balance_ticks: int = 0
    guard_blends: int = 0
    held: int = 0


class TactileResidual:
    """Force-aware residual with persistent state; call :meth:`compute` once per tick.

    Args:
        config: residual parameters (method and solver by name).
        limits: joint limits; the UR7e/Sharpa tables by default.
        groups: contact groups overriding ``config.contact_groups`` (preset name or
            fingertip index tuples).
    """

    def __init__(
        self,
        config: ResidualConfig | None = None,
        limits: JointLimits | None = None,
        groups: str | tuple[tuple[int, ...], ...] | None = None,
    ) -> None:
        self.config = config if config is not None else ResidualConfig()
        self.limits = limits if limits is not None else default_joint_limits()
        self.contact_state = ContactState(self.config, groups)
        self.release_intent = ReleaseIntent(self.config.release_opening_rad)
        self.slip = PadSlip(
            self.config.slip_speed, self.config.control_rate_hz, self.config.load_settle_s
        )
        self.method: ResidualMethod = make_residual_method(
            self.config.method, self.config, self.limits
        )
        self.pads = PadGeometry.default()
        self.friction = FrictionEstimator(self.config, self.contact_state.groups)
        self.delta = slew_limits(self.limits, self.config)
        self.dq_prev = np.zeros(NUM_JOINTS)
        self.q_cmd_prev: NDArray[np.float64] | None = None
        self.stats = ResidualEpisodeStats()

    def reset(self) -> None:
        """Start a new episode: no contact, no residual, no previous command, zero counters."""
        self.contact_state.reset()
        self.release_intent.reset()
        self.slip.reset()
        self.method.reset()
        self.friction.reset()
        self.dq_prev = np.zeros(NUM_JOINTS)
        self.q_cmd_prev = None
        self.stats = ResidualEpisodeStats()

    def compute(
        self,
        q_tele: ArrayLike,
        q_measured: ArrayLike,
        forces_world: ArrayLike,
        points_world: ArrayLike,
        jacobians: ArrayLike | None = None,
        fingertip_frames: tuple[ArrayLike, ArrayLike] | None = None,
    ) -> ResidualOutput:
        """Residual for this tick; updates the persistent state.

        Args:
            q_tele: (56,) operator command [rad].
            q_measured: (56,) measured joints [rad].
            forces_world: (10, 3) fingertip forces, world [N].
            points_world: (10, 3) contact points, world [m].
            jacobians: (10, 3, 56) contact Jacobians at ``q_measured`` [m/rad].
            fingertip_frames: world rotations (10, 3, 3) and positions (10, 3) [m] of the
                fingertip frames at ``q_measured``; None: no friction cones this tick.
        """
        q_tele = _joint_vector(q_tele, "q_tele")
        _joint_vector(q_measured, "q_measured")
        J = None
        if jacobians is not None:
            J = np.asarray(jacobians, dtype=float)
            if J.shape != (NUM_FINGERTIPS, 3, NUM_JOINTS):
                raise ResidualInputError(
                    f"jacobians have shape {J.shape}; expected ({NUM_FINGERTIPS}, 3, {NUM_JOINTS})"
                )
        contact = self.contact_state.compute(forces_world, points_world)
        # The operator opening the hand lets go: its contacts leave the residual.
        contact = self.release_intent.apply(q_tele, contact)
        if J is not None and not np.isfinite(J).all():
            # A Jacobian row with NaN would poison H; treat those fingertips as not in contact.
            bad = ~np.isfinite(J).all(axis=(1, 2))
            J = np.where(bad[:, None, None], 0.0, J)
            contact = contact._replace(
                weights=np.where(bad, 0.0, contact.weights), active=contact.active & ~bad
            )
        frames = self._frames(fingertip_frames)
        local = None if frames is None else self.pads.local_points(*frames, contact.points)
        cones = self._cones(contact, frames, local)
        if self.slip.enabled:
            self.slip.update(
                local if local is not None else contact.points,
                contact.active & (local is not None),
            )
        q_cmd_prev = self.q_cmd_prev if self.q_cmd_prev is not None else q_tele
        raw = self.method.compute(q_tele, self.dq_prev, q_cmd_prev, contact, J, cones)
        dq_raw = raw.dq
        held = not np.isfinite(dq_raw).all()
        dq = self.clamp(q_tele, self.dq_prev if held else dq_raw)
        dq = self.release_intent.keep_open(dq, self.dq_prev)
        # What the hand holds moves on its pads: no finger opens further (the operator's
        # closing passes through).
        dq = self.slip.hold_closed(dq, self.dq_prev)
        q_final = np.minimum(np.maximum(q_tele + dq, self.limits.lower), self.limits.upper)
        self.dq_prev = dq
        self.q_cmd_prev = q_final
        stats = self.stats
        if raw.solution is not None:
            stats.qp_solves += 1
            stats.qp_not_converged += not raw.solution.converged
        if raw.problem is not None and raw.problem.local_qp is not None:
            stats.balance_ticks += 1
            stats.guard_blends += raw.balance_scale < 1.0
        stats.held += held
        return ResidualOutput(
            dq,
            q_final,
            dq_raw,
            contact,
            raw.problem,
            raw.solution,
            held,
            raw.balance_scale,
            raw.load,
            None if cones is None else cones[0],
            None if cones is None else cones[1],
        )

    @property
    def uses_fingertip_frames(self) -> bool:
        """Whether :meth:`compute` reads ``fingertip_frames`` (the friction cones or the
        slip gate are on); callers may pass None otherwise and skip computing them."""
        return self.config.friction_cones or self.slip.enabled

    def _frames(
        self, fingertip_frames: tuple[ArrayLike, ArrayLike] | None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
        """Checked fingertip rotations (10, 3, 3) and positions (10, 3) [m], or None (not
        read, not given, or not finite this tick)."""
        if fingertip_frames is None or not self.uses_fingertip_frames:
            return None
        R = np.asarray(fingertip_frames[0], dtype=float)
        p = np.asarray(fingertip_frames[1], dtype=float)
        if R.shape != (NUM_FINGERTIPS, 3, 3) or p.shape != (NUM_FINGERTIPS, 3):
            raise ResidualInputError(
                f"fingertip_frames have shapes {R.shape} and {p.shape}; expected "
                f"({NUM_FINGERTIPS}, 3, 3) and ({NUM_FINGERTIPS}, 3)"
            )
        if not (np.isfinite(R).all() and np.isfinite(p).all()):
            return None  # no pad geometry this tick: the magnitude window, as without cones
        return R, p

    def _cones(
        self,
        contact: ContactEstimate,
        frames: tuple[NDArray[np.float64], NDArray[np.float64]] | None,
        local: NDArray[np.float64] | None,
    ) -> tuple[ContactCones, FrictionEstimate] | None:
        """This tick's cone split and friction estimate (None: cones off or no frames)."""
        if not self.config.friction_cones or frames is None or local is None:
            return None
        split = split_cones(contact, self.pads.normals(frames[0], local))
        return split, self.friction.update(contact, split)

    def compute_input(self, inp: ResidualInput) -> ResidualOutput:
        """:meth:`compute` on a :class:`ResidualInput`."""
        return self.compute(*inp)

    def clamp(self, q_tele: NDArray[np.float64], dq: NDArray[np.float64]) -> NDArray[np.float64]:
        """The shared final clamp: joint limits around ``q_tele`` and the per-tick slew limit."""
        lo, hi = residual_bounds(q_tele, self.dq_prev, self.limits, self.delta)
        return np.minimum(np.maximum(dq, lo), hi)


def _joint_vector(value: ArrayLike, name: str) -> NDArray[np.float64]:
    q = np.asarray(value, dtype=float)
    if q.shape != (NUM_JOINTS,):
        raise ResidualInputError(f"{name} has shape {q.shape}; expected ({NUM_JOINTS},)")
    if not np.isfinite(q).all():
        raise ResidualInputError(f"{name} has non-finite entries; expected finite joint angles")
    return q
