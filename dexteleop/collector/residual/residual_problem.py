"""The residual QP of paper eq. 9-17: cost ``H, g`` and box bounds over ``dq``.

Pure and inspectable (mink's ``build_*``): arrays in, a :class:`ResidualQP` out; solving
is elsewhere. ``docs/method.md`` states the formulation with equations. In short, with
``c = q_cmd_prev - q_tele`` the residual already applied (re-expressed against today's
operator command) and ``K = K_F``:

* per-finger rows ``sqrt(lambda_F w_i) (-J_i dq + rho_i)``, ``rho_i = (r_i / K) n_i``,
  where ``r_i`` is how far the force the operator's command would produce,
  ``fhat_i = ||f_i|| + K n_i^T J_i c``, lies outside ``[f_min, f_max]``;
* per contact group with two or more active contacts, balance rows
  ``sqrt(lambda_fb) (A_F dq + rho_F)`` and ``sqrt(lambda_tb) (A_tau dq + rho_tau)`` with
  ``A_F = sum_i w_i (-J_i)``,
  ``A_tau = sum_i w_i [p_i]_x (-J_i)`` and deadbanded net force/torque errors;
* nominal ``H_0 = diag(lambda_0) + lambda_s I``, ``g_0 = -lambda_s dq_prev``;
* box: joint limits around ``q_tele`` intersected with the slew box around ``dq_prev``.

Only the joints of arm+hand branches holding an active contact are variables.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexteleop.collector.residual.contact_state import ContactEstimate, ResidualInputError
from dexteleop.configs.residual import ResidualConfig
from dexteleop.robots.models.bimanual_constants import (
    ARM_SLICES,
    BRANCH_SLICES,
    HAND_SLICES,
    NUM_FINGERTIPS,
    NUM_JOINTS,
)
from dexteleop.robots.models.sharpa_wave_constants import HAND_JOINTS, SIDES
from dexteleop.robots.models.ur7e_constants import JOINT_LOWER, JOINT_UPPER, JOINT_VELOCITY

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
    norm = float(np.linalg.norm(r))
    if norm <= epsilon:
        return np.zeros_like(r)
    return (1.0 - epsilon / norm) * r


def force_window_errors(
    fhat: NDArray[np.float64], f_min: float, f_max: float, f_release: float
) -> NDArray[np.float64]:
    """Scalar force error ``r_i`` [N]: ``fhat`` above ``f_max`` (> 0) or below ``f_min`` (< 0).

    The pull towards ``f_min`` saturates at ``f_min - f_release``: an operator who opens
    the hand takes the predicted force below ``f_release`` and the contact is released,
    instead of the residual holding the object against their will.
    """
    over = np.maximum(fhat - f_max, 0.0)
    under = np.maximum(np.minimum(fhat - f_min, 0.0), -(f_min - f_release))
    return over + under


def branch_joints(active: NDArray[np.bool_]) -> NDArray[np.intp]:
    """Indices of the arm+hand branches (28 joints each) holding an active contact."""
    parts = [
        np.arange(BRANCH_SLICES[side].start, BRANCH_SLICES[side].stop)
        for k, side in enumerate(SIDES)
        if active[k * FINGERS_PER_HAND : (k + 1) * FINGERS_PER_HAND].any()
    ]
    return np.concatenate(parts) if parts else np.zeros(0, dtype=np.intp)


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
        force_errors: (10,) ``r_i`` [N] (0 for inactive fingertips).
        predicted_forces: (10,) ``fhat_i`` [N]: force magnitude the operator's command
            would produce without a residual change.
        net_force_errors: (n_groups, 3) deadbanded ``r_F`` [N].
        net_torque_errors: (n_groups, 3) deadbanded ``r_tau`` [N m].
        rows: stacked weighted rows ``M`` with targets ``b``: the QP cost is
            ``1/2 dq'H_0 dq + g_0'dq + ||M dq + b||^2``.
        targets: ``b``.
    """

    qp: BoxQP
    joints: NDArray[np.intp]
    force_errors: NDArray[np.float64]
    predicted_forces: NDArray[np.float64]
    net_force_errors: NDArray[np.float64]
    net_torque_errors: NDArray[np.float64]
    rows: NDArray[np.float64]
    targets: NDArray[np.float64]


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
        self.tau_target = np.asarray(config.torque_target, dtype=float)

    def build(
        self,
        q_tele: ArrayLike,
        dq_prev: ArrayLike,
        q_cmd_prev: ArrayLike,
        contact: ContactEstimate,
        jacobians: ArrayLike,
        balance: bool = True,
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
        """
        cfg = self.config
        q_tele = np.asarray(q_tele, dtype=float)
        dq_prev = np.asarray(dq_prev, dtype=float)
        J_all = np.asarray(jacobians, dtype=float)
        if J_all.shape != (NUM_FINGERTIPS, 3, NUM_JOINTS):
            raise ResidualInputError(
                f"jacobians have shape {J_all.shape}; expected ({NUM_FINGERTIPS}, 3, {NUM_JOINTS})"
            )
        c = np.asarray(q_cmd_prev, dtype=float) - q_tele
        K = cfg.stiffness
        active = contact.active
        joints = branch_joints(active)
        w = contact.weights
        n_groups = len(contact.groups)
        r = np.zeros(NUM_FINGERTIPS)
        fhat = np.zeros(NUM_FINGERTIPS)
        rF = np.zeros((n_groups, 3))
        rT = np.zeros((n_groups, 3))

        # Force on each fingertip the operator's command would produce (isotropic virtual
        # spring about the last command): f_i + K J_i c. Its normal part gives fhat.
        f_pred = contact.forces + K * (J_all @ c)
        mags = contact.magnitudes
        normals = np.divide(
            contact.forces,
            mags[:, None],
            out=np.zeros_like(contact.forces),
            where=mags[:, None] > 0,
        )
        fhat[active] = np.einsum("ij,ij->i", normals[active], f_pred[active])
        r[active] = force_window_errors(fhat[active], cfg.f_min, cfg.f_max, cfg.f_release)

        J = J_all[:, :, joints]  # (10, 3, n)
        rows: list[NDArray[np.float64]] = []
        targets: list[NDArray[np.float64]] = []
        if cfg.lambda_f > 0.0:
            for i in np.flatnonzero(active):
                sw = np.sqrt(cfg.lambda_f * w[i])
                rows.append(-sw * J[i])
                targets.append(sw * (r[i] / K) * normals[i])
        if balance:
            for gi, group in enumerate(contact.groups):
                idx = [i for i in group if active[i]]
                if len(idx) < 2:
                    # One contact is a push, not a grasp: its net force cannot balance.
                    continue
                wg = w[idx]
                F = wg @ f_pred[idx]
                tau = wg @ np.cross(contact.lever_arms[idx], f_pred[idx])
                rF[gi] = deadband(F - self.F_target, cfg.epsilon_force)
                rT[gi] = deadband(tau - self.tau_target, cfg.epsilon_torque)
                A_F = -np.einsum("i,ijk->jk", wg, J[idx])
                A_tau = -np.einsum(
                    "i,ijl,ilk->jk", wg, _skew_stack(contact.lever_arms[idx]), J[idx]
                )
                if cfg.lambda_fb > 0.0:
                    s = np.sqrt(cfg.lambda_fb)
                    rows.append(s * A_F)
                    targets.append(s * rF[gi] / K)
                if cfg.lambda_tb > 0.0:
                    s = np.sqrt(cfg.lambda_tb)
                    rows.append(s * A_tau)
                    targets.append(s * rT[gi] / cfg.torque_stiffness)

        n = joints.size
        M = np.concatenate(rows) if rows else np.zeros((0, n))
        b = np.concatenate(targets) if targets else np.zeros(0)
        lam_s = cfg.smoothness_weight
        H = 2.0 * (M.T @ M)
        H[np.diag_indices(n)] += self.nominal_weights[joints] + lam_s
        g = 2.0 * (M.T @ b) - lam_s * dq_prev[joints]
        lo, hi = residual_bounds(q_tele, dq_prev, self.limits, self.delta)
        return ResidualQP(
            qp=BoxQP(H, g, lo[joints], hi[joints]),
            joints=joints,
            force_errors=r,
            predicted_forces=fhat,
            net_force_errors=rF,
            net_torque_errors=rT,
            rows=M,
            targets=b,
        )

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
