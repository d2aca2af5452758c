"""The residual QP of paper eq. 9-17: cost ``H, g`` and box bounds over ``dq``.

Pure and inspectable (mink's ``build_*``): arrays in, a :class:`ResidualQP` out; solving
is elsewhere. ``docs/method.md`` states the formulation with equations. In short, with
``c = q_cmd_prev - q_tele`` the residual already applied, ``K_i`` each fingertip's contact
stiffness (servo gains in series with the pad, ``ContactStiffness``) and ``alpha`` the
force gain, the loop is closed incrementally about the applied residual:

* per-finger rows ``sqrt(lambda_F w_i) (-J_i dq + J_i c + s_i n_i)``,
  ``s_i = alpha e_i / K_i``, where ``e_i`` is how far the *measured* force lies outside
  ``[f_min, f_max]`` (closing limited so that the operator can release);
* per contact group with two or more active contacts, balance rows
  ``sqrt(lambda_fb) (A_F (dq - c) + alpha r_F / K_F)`` and the torque analogue with
  ``A_F = sum_i w_i (K_i / K_F) (-J_i)`` and deadbanded net force/torque errors; the
  same QP without them is kept for the window guard of the ``dexteleop`` method;
* nominal ``H_0 = diag(lambda_0) + lambda_s I``, ``g_0 = -lambda_s dq_prev``;
* box: joint limits around ``q_tele`` intersected with the slew box around ``dq_prev``.

Only the hand joints (``residual_joints="hand"``, default) or the whole arm+hand
branches (``"arm_hand"``) of hands holding an active contact are variables.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexteleop.configs.residual import ResidualConfig
from dexteleop.models.bimanual_constants import (
    ARM_SLICES,
    BRANCH_SLICES,
    HAND_SLICES,
    NUM_FINGERTIPS,
    NUM_JOINTS,
)
from dexteleop.models.sharpa_wave_constants import HAND_JOINTS, SIDES
from dexteleop.models.ur7e_constants import JOINT_LOWER, JOINT_UPPER, JOINT_VELOCITY
from dexteleop.residual.contact_state import ContactEstimate, ResidualInputError
from dexteleop.residual.contact_stiffness import (
    ContactStiffness,
    default_joint_stiffness,
)
from dexteleop.residual.friction_cones import (
    ConeWindow,
    magnitude_window,
    pass_operator_closing,
)
from dexteleop.residual.opposed_ceiling import opposed_ceiling

FINGERS_PER_HAND = NUM_FINGERTIPS // 2


class JointLimits(NamedTuple):
    """Per-joint limits in the canonical 56-joint order.

    Attributes:
        lower, upper: position limits [rad].
        velocity: maximum joint speed ``v_max`` [rad/s].
    """

    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    velocity: NDArray[np.float64]


def default_joint_limits() -> JointLimits:
    """Joint limits from the UR7e and Sharpa Wave constant tables."""
    lower = np.empty(NUM_JOINTS)
    upper = np.empty(NUM_JOINTS)
    velocity = np.empty(NUM_JOINTS)
    for side in SIDES:
        arm, hand = ARM_SLICES[side], HAND_SLICES[side]
        lower[arm], upper[arm], velocity[arm] = JOINT_LOWER, JOINT_UPPER, JOINT_VELOCITY
        joints = HAND_JOINTS[side]
        lower[hand] = [j.lower for j in joints]
        upper[hand] = [j.upper for j in joints]
        velocity[hand] = [j.velocity for j in joints]
    return JointLimits(lower, upper, velocity)


def arm_mask() -> NDArray[np.bool_]:
    """(56,) True for arm joints."""
    mask = np.zeros(NUM_JOINTS, dtype=bool)
    for side in SIDES:
        mask[ARM_SLICES[side]] = True
    return mask


def slew_limits(limits: JointLimits, config: ResidualConfig) -> NDArray[np.float64]:
    """Per-tick slew limit ``delta = scale * v_max * dt`` on the residual [rad]."""
    scale = np.where(arm_mask(), config.slew_scale_arm, config.slew_scale_hand)
    return scale * limits.velocity * config.dt


def residual_bounds(
    q_tele: NDArray[np.float64],
    dq_prev: NDArray[np.float64],
    limits: JointLimits,
    delta: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Box on ``dq`` (eq. 16-17): joint limits around ``q_tele``, slew box around ``dq_prev``.

    Where the two boxes do not overlap (the operator's command jumped outside the limits
    faster than the residual may move), joint limits win: the bound collapses onto the
    limit-box point nearest the slew box, so ``q_tele + dq`` is always within limits.
    """
    lim_lo = limits.lower - q_tele
    lim_hi = limits.upper - q_tele
    slew_lo = dq_prev - delta
    slew_hi = dq_prev + delta
    lo = np.maximum(lim_lo, slew_lo)
    hi = np.minimum(lim_hi, slew_hi)
    empty = lo > hi
    if np.any(empty):
        nearest = np.where(slew_hi < lim_lo, lim_lo, lim_hi)
        lo = np.where(empty, nearest, lo)
        hi = np.where(empty, nearest, hi)
    return lo, hi


def deadband(r: NDArray[np.float64], epsilon: float) -> NDArray[np.float64]:
    """Radial deadband of eq. 13: 0 inside the ball ``||r|| <= eps``, shrunk by ``eps`` outside."""
    norm = math.sqrt(float(r @ r))  # np.linalg.norm's own formula, without its overhead
    if norm <= epsilon:
        return np.zeros_like(r)
    return (1.0 - epsilon / norm) * r


def force_window_errors(
    forces: NDArray[np.float64],
    f_min: float | NDArray[np.float64],
    f_max: float | NDArray[np.float64],
) -> NDArray[np.float64]:
    """Scalar force error ``e_i`` [N]: how far ``forces`` lie above ``f_max`` (> 0) or below
    ``f_min`` (< 0); zero inside the window."""
    return np.maximum(forces - f_max, 0.0) + np.minimum(forces - f_min, 0.0)


def branch_joints(active: NDArray[np.bool_], hand_only: bool = False) -> NDArray[np.intp]:
    """Indices of the branches holding an active contact: their 22 hand joints when
    ``hand_only``, else the whole 28-joint arm+hand branch."""
    slices = HAND_SLICES if hand_only else BRANCH_SLICES
    parts = [
        np.arange(slices[side].start, slices[side].stop)
        for k, side in enumerate(SIDES)
        if active[k * FINGERS_PER_HAND : (k + 1) * FINGERS_PER_HAND].any()
    ]
    return np.concatenate(parts) if parts else np.zeros(0, dtype=np.intp)


def residual_joint_mask(joint_set: str) -> NDArray[np.bool_]:
    """(56,) True for the joints the residual may correct (``ResidualConfig.residual_joints``)."""
    return ~arm_mask() if joint_set == "hand" else np.ones(NUM_JOINTS, dtype=bool)


class BoxQP(NamedTuple):
    """``min 1/2 x'Hx + g'x  s.t.  lower <= x <= upper``."""

    H: NDArray[np.float64]
    g: NDArray[np.float64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]


class ResidualQP(NamedTuple):
    """The residual QP of one tick plus what went into it.

    Attributes:
        qp: the box QP over ``dq[joints]``.
        joints: indices (into the 56 joints) of the QP variables.
        force_errors: (10,) ``e_i`` [N]: measured force outside the window (0 inside it
            and for inactive fingertips).
        predicted_forces: (10,) ``fhat_i`` [N]: force along each push direction (the
            normal force with the cones, else the magnitude) the operator's command would
            produce without a residual change.
        net_force_errors: (n_groups, 3) deadbanded ``r_F`` [N].
        net_torque_errors: (n_groups, 3) deadbanded ``r_tau`` [N m].
        rows: stacked weighted rows ``M`` with targets ``b``: the QP cost is
            ``1/2 dq'H_0 dq + g_0'dq + ||M dq + b||^2``.
        targets: ``b``.
        stiffness: (10,) contact stiffness ``K_i`` used for each fingertip [N/m].
        force_sensitivity: (10, n) ``G`` with ``fhat - G dq[joints]`` the predicted forces
            after the residual [N] (zero rows for inactive fingertips).
        local_qp: the same QP without the balance rows (force tracking only), when balance
            rows are present, else None; the balance guard blends towards its solution.
        window: the per-fingertip force window and push directions used.
    """

    qp: BoxQP
    joints: NDArray[np.intp]
    force_errors: NDArray[np.float64]
    predicted_forces: NDArray[np.float64]
    net_force_errors: NDArray[np.float64]
    net_torque_errors: NDArray[np.float64]
    rows: NDArray[np.float64]
    targets: NDArray[np.float64]
    stiffness: NDArray[np.float64]
    force_sensitivity: NDArray[np.float64]
    local_qp: BoxQP | None
    window: ConeWindow


class _ContactLinearisation(NamedTuple):
    """One tick's contacts, linearised about the measured joints (:meth:`ResidualProblem.build`).

    Attributes:
        act: indices of the active fingertips.
        normals: (10, 3) unit push directions into the fingertip (the window's).
        J_act: (a, 3, 56) the active fingertips' contact Jacobians [m/rad].
        normal_rows: (a, 56) ``n_i^T J_i`` [m/rad].
        K: (10,) contact stiffness ``K_i`` [N/m].
        Jc: (10, 3) fingertip displacement of the applied residual [m].
        fhat: (10,) force magnitude the operator's command alone would produce [N].
        x_c: (10,) the applied residual's displacement along ``n_i`` [m].
        P_row: (a, 3, 3) force change per ``K_i`` and fingertip displacement of the
            force-tracking rows, or None: isotropic (``K_i I``).
        P_bal: (a, 3, 3) the same for the balance rows (a sliding contact's friction
            follows its normal force there), or None: isotropic.
    """

    act: NDArray[np.intp]
    normals: NDArray[np.float64]
    J_act: NDArray[np.float64]
    normal_rows: NDArray[np.float64]
    K: NDArray[np.float64]
    Jc: NDArray[np.float64]
    fhat: NDArray[np.float64]
    x_c: NDArray[np.float64]
    P_row: NDArray[np.float64] | None = None
    P_bal: NDArray[np.float64] | None = None


def contact_force_maps(
    normals: NDArray[np.float64],
    window: ConeWindow,
    ratio: float,
    sliding_friction: bool,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per contact, ``P`` with ``df = -K_i P dx`` for a fingertip displacement ``dx``:
    ``(P_row, P_bal)``, each (k, 3, 3), for ``k`` contacts (rows of ``normals`` and of the
    window's per-contact arrays).

    A sticking pad contact (``window.cone``) is ``n n^T + ratio (I - n n^T)``: normal
    stiffness ``K_i``, tangential ``ratio K_i``. For the balance rows a sliding one
    (``window.sliding`` with ``sliding_friction``) carries ``mu_hat`` times its normal
    force along its slip direction ``t`` whatever it slides by: ``(n + mu_hat t) n^T``, so
    pressing is what raises the friction that carries the load. The force-tracking rows
    keep the sticking map there: freeing a sliding pad's tangential motion in them let it
    wander (development, ``studies/residual_cones``). A contact without a pad split keeps
    ``I``.
    """
    k = normals.shape[0]
    eye = np.broadcast_to(np.eye(3), (k, 3, 3))
    nn = normals[:, :, None] * normals[:, None, :]
    stick = nn + ratio * (eye - nn) if ratio != 1.0 else eye
    cone = window.cone[:, None, None]
    P_row = np.where(cone, stick, eye)
    P_bal = P_row.copy()
    if sliding_friction:
        slide = window.sliding[:, None, None]
        follow = nn + (window.friction[:, None] * window.tangents)[:, :, None] * normals[:, None, :]
        P_bal = np.where(slide, follow, P_bal)
    return P_row, P_bal


class ResidualProblem:
    """Builds the residual QP (force tracking, optional balance, nominal terms, box).

    Args:
        config: residual parameters.
        limits: joint limits (canonical order).
    """

    def __init__(self, config: ResidualConfig, limits: JointLimits) -> None:
        self.config = config
        self.limits = limits
        self.delta = slew_limits(limits, config)
        self.nominal_weights = np.where(
            arm_mask(), config.nominal_weight_arm, config.nominal_weight_hand
        )
        self.F_target = np.asarray(config.force_target, dtype=float)
        self._stiffness_model = (
            ContactStiffness(default_joint_stiffness(), config.pad_stiffness)
            if config.stiffness_model == "servo"
            else None
        )
        self.tau_target = np.asarray(config.torque_target, dtype=float)
        self.hand_only = config.residual_joints == "hand"
        self.correctable = residual_joint_mask(config.residual_joints)
        self._joints_cache: dict[bytes, NDArray[np.intp]] = {}

    def build(
        self,
        q_tele: ArrayLike,
        dq_prev: ArrayLike,
        q_cmd_prev: ArrayLike,
        contact: ContactEstimate,
        jacobians: ArrayLike,
        balance: bool = True,
        load_targets: tuple[ArrayLike, ArrayLike] | None = None,
        window: ConeWindow | None = None,
    ) -> ResidualQP:
        """Build the QP for this tick.

        Args:
            q_tele: (56,) operator command [rad].
            dq_prev: (56,) residual sent last tick [rad].
            q_cmd_prev: (56,) command sent last tick [rad] (the configuration the measured
                forces respond to); ``q_tele`` on the first tick.
            contact: this tick's contact estimate.
            jacobians: (10, 3, 56) contact-point Jacobians at the measured joints [m/rad].
            balance: include the balance term ``l_B`` (method ``dexteleop``) or not
                (``force_tracking``).
            load_targets: per-group ``(F*, tau*)``, each (n_groups, 3) [N], [N m] (the load
                estimate of ``ObjectLoadEstimator``; a NaN row drops that group's force or
                torque rows); None: the config's constant targets.
            window: per-fingertip force window and push directions (``cone_window``);
                None: the paper's ``||f_i||`` in ``[f_min, f_max]`` along the force.
        """
        q_tele = np.asarray(q_tele, dtype=float)
        dq_prev = np.asarray(dq_prev, dtype=float)
        J_all = np.asarray(jacobians, dtype=float)
        if J_all.shape != (NUM_FINGERTIPS, 3, NUM_JOINTS):
            raise ResidualInputError(
                f"jacobians have shape {J_all.shape}; expected ({NUM_FINGERTIPS}, 3, {NUM_JOINTS})"
            )
        # Only the correctable joints' part of the last command counts as applied residual:
        # with hand-only corrections the arm follows the operator, and an arm motion carries
        # hand and held object together, so it changes no grasp force.
        c = np.where(self.correctable, np.asarray(q_cmd_prev, dtype=float) - q_tele, 0.0)
        joints = self._branch_joints(contact.active)
        if window is None:
            window = magnitude_window(self.config, contact)
        if balance and self.config.opposed_ceiling:
            # Part of the balance: the window may not open a contact below what the rest
            # of the grasp presses against it (force tracking keeps the paper's window).
            window = opposed_ceiling(window, contact, self.config.f_hard)
        lin = self._linearise(contact, J_all, c, window)
        if self.config.cone_pass_through and window.at_limit.any():
            window = pass_operator_closing(window, lin.fhat, self.config.f_hard)
        r, step = self._force_steps(contact, lin, window)
        J = lin.J_act[:, :, joints]  # (a, 3, n): active fingertips only, row k is fingertip act[k]
        # Predicted force magnitudes after the residual: fhat - G dq.
        G = np.zeros((NUM_FINGERTIPS, joints.size))
        G[lin.act] = lin.K[lin.act, None] * lin.normal_rows[:, joints]
        rows, targets = self._force_rows(contact, lin, J, step)
        n_local = len(rows)
        rF = np.zeros((len(contact.groups), 3))
        rT = np.zeros((len(contact.groups), 3))
        if balance:
            F_star, tau_star = self._load_targets(load_targets, len(contact.groups))
            for gi, group in enumerate(contact.groups):
                more = self._balance_rows(contact, lin, J, gi, group, F_star, tau_star, rF, rT)
                for row, target in more:
                    rows.append(row)
                    targets.append(target)
        qp, local_qp, M, b = self._assemble(rows, targets, n_local, q_tele, dq_prev, joints)
        return ResidualQP(
            qp=qp,
            joints=joints,
            force_errors=r,
            predicted_forces=lin.fhat,
            net_force_errors=rF,
            net_torque_errors=rT,
            rows=M,
            targets=b,
            stiffness=lin.K,
            force_sensitivity=G,
            local_qp=local_qp,
            window=window,
        )

    def _linearise(
        self,
        contact: ContactEstimate,
        J_all: NDArray[np.float64],
        c: NDArray[np.float64],
        window: ConeWindow,
    ) -> _ContactLinearisation:
        """Normals, stiffness and the force the operator's command alone would produce."""
        cfg = self.config
        active = contact.active
        act = np.flatnonzero(active)
        normals = window.directions
        # n_i^T J_i of the active fingertips, all 56 joints: the stiffness model and the force
        # sensitivity G both need it.
        J_act = J_all[act]  # (a, 3, 56)
        normal_rows = np.einsum("ij,ijk->ik", normals[act], J_act)  # (a, 56) [m/rad]
        K = np.full(NUM_FINGERTIPS, cfg.stiffness)
        if self._stiffness_model is not None and act.size:
            K[act] = self._stiffness_model.from_normal_rows(normal_rows)
        # Fingertip displacement the applied residual commands, re-expressed against today's
        # operator command [m]; the measured force responds to it through K_i.
        Jc = J_all @ c
        # Force on each fingertip the operator's command alone would produce: f_i + K_i J_i c
        # (its component along the push direction).
        f_pred = contact.forces + K[:, None] * Jc
        fhat = np.zeros(NUM_FINGERTIPS)
        fhat[active] = np.einsum("ij,ij->i", normals[active], f_pred[active])
        # Opening already applied along n_i [m].
        x_c = np.einsum("ij,ij->i", normals, Jc)
        P_row = P_bal = None
        if cfg.tangential_stiffness_ratio != 1.0 or cfg.sliding_friction:
            P_row, P_bal = contact_force_maps(
                normals, window, cfg.tangential_stiffness_ratio, cfg.sliding_friction
            )
            P_row, P_bal = P_row[act], P_bal[act]
        return _ContactLinearisation(
            act, normals, J_act, normal_rows, K, Jc, fhat, x_c, P_row, P_bal
        )

    def _force_steps(
        self, contact: ContactEstimate, lin: _ContactLinearisation, window: ConeWindow
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(e_i, s_i)``: the measured force's window error [N] and the normal step [m].

        The loop is closed incrementally about the command the forces respond to: the
        error is that of the *measured* force, and the residual already applied (J_i c) is
        held, plus a normal step of alpha e_i / K_i. Re-deriving the whole residual from a
        linear extrapolation over centimetres (fhat) is what made it jump between ticks.
        """
        cfg = self.config
        active, K, x_c = contact.active, lin.K, lin.x_c
        mags, lo, hi = window.pressing, window.lower, window.upper
        r = np.zeros(NUM_FINGERTIPS)
        r[active] = force_window_errors(mags[active], lo[active], hi[active])
        step = np.zeros(NUM_FINGERTIPS)
        step[active] = cfg.force_gain * r[active] / K[active]
        # Closing (r < 0) first gives back the residual's own opening, then squeezes at most
        # max(hold_margin, (f_lo - f_release) / K_i) beyond the operator's command: enough
        # to ride out a tracking error that briefly opens the hand (~1 cm on a Quest), while
        # an operator who opens the hand further releases the object.
        floor = np.minimum(x_c, -np.maximum(cfg.hold_margin, (lo - cfg.f_release) / K))
        step = np.where(r < 0.0, np.maximum(step, np.minimum(floor - x_c, 0.0)), step)
        if cfg.window_relax:
            # Inside the window the residual has nothing to correct: give back its own normal
            # displacement x_c (opening if > 0, closing if < 0), by at most what keeps the
            # measured force inside [f_lo, f_hi] with the gain alpha. Holding it instead kept
            # a hand opened by a transient (a tracking spike, finger-finger contact) open for
            # as long as the contact lasted, so the operator could no longer close it.
            f_in = mags[active]
            give = np.where(
                x_c[active] > 0.0,
                -np.minimum(x_c[active], cfg.force_gain * (hi[active] - f_in) / K[active]),
                np.minimum(-x_c[active], cfg.force_gain * (f_in - lo[active]) / K[active]),
            )
            inside = r[active] == 0.0
            step[active] = np.where(inside, give, step[active])
        return r, step

    def _force_rows(
        self,
        contact: ContactEstimate,
        lin: _ContactLinearisation,
        J: NDArray[np.float64],
        step: NDArray[np.float64],
    ) -> tuple[list[NDArray[np.float64]], list[NDArray[np.float64]]]:
        """The force-tracking rows ``sqrt(lambda_F w_i) (-J_i dq + J_i c + s_i n_i)``: all
        active fingertips at once, 3 rows per fingertip in fingertip order."""
        cfg, act = self.config, lin.act
        rows: list[NDArray[np.float64]] = []
        targets: list[NDArray[np.float64]] = []
        if cfg.lambda_f > 0.0 and act.size:
            sw = np.sqrt(cfg.lambda_f * contact.weights[act])
            Jc = lin.Jc[act]
            if lin.P_row is not None:
                # Rows in force per K_i: a tangential displacement costs ratio^2 of a normal
                # one at a sticking contact and nothing at a sliding one.
                J = lin.P_row @ J
                Jc = np.einsum("aij,aj->ai", lin.P_row, Jc)
            rows.append((-sw[:, None, None] * J).reshape(3 * act.size, J.shape[2]))
            targets.append((sw[:, None] * (Jc + step[act, None] * lin.normals[act])).ravel())
        return rows, targets

    def _load_targets(
        self, load_targets: tuple[ArrayLike, ArrayLike] | None, n_groups: int
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Per-group ``(F*, tau*)``: the load estimate's, else the config's constants."""
        if load_targets is None:
            return (
                np.broadcast_to(self.F_target, (n_groups, 3)),
                np.broadcast_to(self.tau_target, (n_groups, 3)),
            )
        return (
            np.asarray(load_targets[0], dtype=float).reshape(n_groups, 3),
            np.asarray(load_targets[1], dtype=float).reshape(n_groups, 3),
        )

    def _balance_rows(
        self,
        contact: ContactEstimate,
        lin: _ContactLinearisation,
        J: NDArray[np.float64],
        gi: int,
        group: tuple[int, ...],
        F_star: NDArray[np.float64],
        tau_star: NDArray[np.float64],
        rF: NDArray[np.float64],
        rT: NDArray[np.float64],
    ) -> list[tuple[NDArray[np.float64], NDArray[np.float64]]]:
        """Group ``gi``'s net force and torque rows (writes its errors into ``rF``, ``rT``).

        Net force change per dq, each fingertip through its own stiffness, divided by the
        reference K_F so that the row is a displacement (m) like l_F's; incremental about
        the applied residual like l_F: ``A (dq - c) + alpha r / K``.
        """
        cfg = self.config
        idx = [i for i in group if contact.active[i]]
        if len(idx) < 2:
            # One contact is a push, not a grasp: its net force cannot balance.
            return []
        Kf, Kt, alpha = cfg.stiffness, cfg.torque_stiffness, cfg.force_gain
        wg = contact.weights[idx]
        f_meas = contact.forces[idx]
        F = wg @ f_meas
        tau = wg @ _cross_rows(contact.lever_arms[idx], f_meas)
        # A NaN target (no load estimate yet) drops that half of the group's rows.
        has_F = bool(np.isfinite(F_star[gi]).all())
        has_T = bool(np.isfinite(tau_star[gi]).all())
        if has_F:
            rF[gi] = deadband(F - F_star[gi], cfg.epsilon_force)
        if has_T:
            rT[gi] = deadband(tau - tau_star[gi], cfg.epsilon_torque)
        wk = wg * lin.K[idx]
        skew = _skew_stack(contact.lever_arms[idx])
        row_of = np.cumsum(contact.active) - 1  # fingertip -> its row in J
        J_g = J[row_of[idx]]
        Jc_g = lin.Jc[idx]
        if lin.P_bal is not None:
            # Each contact's force change per displacement through its own force map.
            P = lin.P_bal[row_of[idx]]
            J_g = P @ J_g
            Jc_g = np.einsum("aij,aj->ai", P, Jc_g)
        out = []
        if cfg.lambda_fb > 0.0 and has_F:
            A_F = -np.einsum("i,ijk->jk", wk / Kf, J_g)
            A_Fc = -np.einsum("i,ij->j", wk / Kf, Jc_g)
            s = np.sqrt(cfg.lambda_fb)
            out.append((s * A_F, s * (alpha * rF[gi] / Kf - A_Fc)))
        if cfg.lambda_tb > 0.0 and has_T:
            A_tau = -np.einsum("i,ijl,ilk->jk", wk / Kt, skew, J_g)
            A_tauc = -np.einsum("i,ijl,il->j", wk / Kt, skew, Jc_g)
            s = np.sqrt(cfg.lambda_tb)
            out.append((s * A_tau, s * (alpha * rT[gi] / Kt - A_tauc)))
        return out

    def _assemble(
        self,
        rows: list[NDArray[np.float64]],
        targets: list[NDArray[np.float64]],
        n_local: int,
        q_tele: NDArray[np.float64],
        dq_prev: NDArray[np.float64],
        joints: NDArray[np.intp],
    ) -> tuple[BoxQP, BoxQP | None, NDArray[np.float64], NDArray[np.float64]]:
        """``(qp, local_qp, M, b)``: the cost ``1/2 dq'H_0 dq + g_0'dq + ||M dq + b||^2``
        over the box; ``local_qp`` without the balance rows (the rows after ``n_local``),
        None when there are none."""
        n = joints.size
        M = np.concatenate(rows) if rows else np.zeros((0, n))
        b = np.concatenate(targets) if targets else np.zeros(0)
        lam_s = self.config.smoothness_weight
        lo, hi = residual_bounds(q_tele, dq_prev, self.limits, self.delta)
        lo, hi = lo[joints], hi[joints]
        m_local = sum(row.shape[0] for row in rows[:n_local])
        H = 2.0 * (M[:m_local].T @ M[:m_local])
        H.flat[:: n + 1] += self.nominal_weights[joints] + lam_s
        g = 2.0 * (M[:m_local].T @ b[:m_local]) - lam_s * dq_prev[joints]
        local_qp = None
        if M.shape[0] > m_local:
            local_qp = BoxQP(H, g, lo, hi)
            MB, bB = M[m_local:], b[m_local:]
            H = H + 2.0 * (MB.T @ MB)
            g = g + 2.0 * (MB.T @ bB)
        return BoxQP(H, g, lo, hi), local_qp, M, b

    def _branch_joints(self, active: NDArray[np.bool_]) -> NDArray[np.intp]:
        # branch_joints depends only on which hands hold a contact: cached per pattern
        # (read-only, the arrays are shared between ticks).
        key = active.reshape(len(SIDES), FINGERS_PER_HAND).any(axis=1).tobytes()
        joints = self._joints_cache.get(key)
        if joints is None:
            joints = branch_joints(active, self.hand_only)
            joints.flags.writeable = False
            self._joints_cache[key] = joints
        return joints

    def contact_stiffness(
        self,
        jacobians: NDArray[np.float64],
        normals: NDArray[np.float64],
        active: NDArray[np.bool_],
    ) -> NDArray[np.float64]:
        """(10,) contact stiffness ``K_i`` [N/m]: the servo model on active tips, else ``K_F``."""
        K = np.full(NUM_FINGERTIPS, self.config.stiffness)
        if self._stiffness_model is not None and active.any():
            K[active] = self._stiffness_model.compute(jacobians[active], normals[active])
        return K

    def nominal_residual(self, dq_prev: ArrayLike) -> NDArray[np.float64]:
        """Unconstrained minimiser of the nominal terms alone (joints with no contact term).

        ``argmin 1/2 lambda_0 dq^2 + 1/2 lambda_s (dq - dq_prev)^2`` per joint: the residual
        decays geometrically back to the operator's command once contact ends.
        """
        lam_s = self.config.smoothness_weight
        return lam_s / (self.nominal_weights + lam_s) * np.asarray(dq_prev, dtype=float)


def _skew_stack(p: NDArray[np.float64]) -> NDArray[np.float64]:
    """(k, 3, 3) cross-product matrices of the rows of ``p``."""
    S = np.zeros((p.shape[0], 3, 3))
    S[:, 0, 1], S[:, 0, 2] = -p[:, 2], p[:, 1]
    S[:, 1, 0], S[:, 1, 2] = p[:, 2], -p[:, 0]
    S[:, 2, 0], S[:, 2, 1] = -p[:, 1], p[:, 0]
    return S


def _cross_rows(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Row-wise ``a x b`` of (k, 3) arrays (np.cross is several times slower on tiny arrays)."""
    out = np.empty_like(a)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out
