"""Friction cones of the fingertip contacts: split, online friction estimate, force window.

Pure math with a little persistent state. A fingertip force ``f`` (the force the object
exerts on the pad, world [N]) splits along the pad's outward surface normal ``n`` at the
contact point into a normal force ``f_n = -f.n`` (pressing, > 0) and a tangential force
``f_t = f + f_n n``. The contact sticks while ``|f_t| <= mu f_n``; the *cone ratio*
``|f_t| / f_n`` reaches the friction coefficient ``mu`` when it slides.

People hold objects this way (Johansson and Westling, Exp Brain Res 1984, 1987): the grip
(normal) force follows the load (tangential) force at a ratio a *safety margin* above the
slip ratio, and a slip raises the grip force within about 75 ms. Here, per contact:

* the friction estimate ``mu_hat`` of the contact's group (one object) is the highest
  cone ratio its grasp has needed (:class:`FrictionEstimator`): a lower bound on ``mu``
  that reaches ``mu`` when the grasp slips, ``friction_prior`` before two contacts;
* a contact whose ratio is above ``mu_hat`` by more than the margin cannot be one pad on
  one surface (it would slide off): it touches two things at once (another finger, the
  table), so its reading says nothing about the cone and it keeps the window on
  ``||f_i||``;
* the force window's floor is the normal force that holds the measured tangential load
  with the margin, ``|f_t| / (mu_hat (1 - grip_safety_margin))`` (the margin as Westling
  and Johansson define it, ``(f_n - f_n,slip) / f_n``), and at least ``f_min``;
* so a contact near its cone limit (ratio at or above ``(1 - margin) mu_hat``) has a floor
  above its present force: it is never opened, only closed, up to the hard limit
  ``f_hard`` (the window's ceiling is raised to the floor), because an opened finger there
  drops the object; above ``f_hard`` it is opened as any other.

The window then acts on ``f_n`` and the residual pushes along the pad normal, which
changes ``f_n`` and not ``|f_t|`` of a sticking contact; pushing along the force direction
(the magnitude-only formulation) scales both and leaves the ratio where it is.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from dexteleop.configs.residual import ResidualConfig
from dexteleop.models.bimanual_constants import FINGERTIPS, NUM_FINGERTIPS
from dexteleop.residual.contact_state import ContactEstimate, ContactGroups
from dexteleop.residual.object_load import GRAVITY, LoadTargets

# A split whose tangential part exceeds this multiple of its normal part is not a pad
# contact (no friction coefficient is that high): the point is off the pad capsule's
# surface, so that contact falls back to the magnitude formulation.
MAX_CONE_RATIO = 2.0


class PadGeometry:
    """The fingertip pads as capsules fixed in their fingertip frames.

    Args:
        segments: (10, 2, 3) start and end of each pad's axis segment in its fingertip
            frame [m] (canonical fingertip order).
        radius: pad radius [m].
    """

    def __init__(self, segments: NDArray[np.float64], radius: float) -> None:
        seg = np.asarray(segments, dtype=float)
        if seg.shape != (NUM_FINGERTIPS, 2, 3):
            raise ValueError(f"segments have shape {seg.shape}; expected ({NUM_FINGERTIPS}, 2, 3)")
        self.start = seg[:, 0]
        self.axis = seg[:, 1] - seg[:, 0]
        self.length2 = np.einsum("ij,ij->i", self.axis, self.axis)
        self.radius = float(radius)

    @classmethod
    def default(cls) -> PadGeometry:
        """The built-in Sharpa Wave pads (``dexteleop.models.sharpa_wave``)."""
        from dexteleop.models.sharpa_wave import PAD_RADIUS, pad_segment_in_fingertip

        segments = np.array([pad_segment_in_fingertip(tip.split("_", 1)[1]) for tip in FINGERTIPS])
        return cls(segments, PAD_RADIUS)

    def local_points(
        self,
        rotations: NDArray[np.float64],
        positions: NDArray[np.float64],
        points_world: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """Contact points in their fingertip frames (10, 3) [m]."""
        return np.einsum("ikj,ik->ij", rotations, points_world - positions)

    def normals(
        self,
        rotations: NDArray[np.float64],
        local_points: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """Outward unit surface normals (10, 3), world, at pad-frame contact points.

        The normal of a capsule is the direction from the nearest point of its axis
        segment; a point on the axis itself has none (zero row).
        """
        t = np.einsum("ij,ij->i", local_points - self.start, self.axis) / self.length2
        nearest = self.start + np.clip(t, 0.0, 1.0)[:, None] * self.axis
        radial = local_points - nearest
        norm = np.sqrt(np.einsum("ij,ij->i", radial, radial))
        local_n = np.divide(
            radial, norm[:, None], out=np.zeros_like(radial), where=norm[:, None] > 1e-9
        )
        return np.einsum("ijk,ik->ij", rotations, local_n)


class ContactCones(NamedTuple):
    """The cone split of one tick's contacts.

    Attributes:
        inward_normals: (10, 3) the pads' unit inward normals (the push direction of a
            cone contact).
        force_directions: (10, 3) unit force directions (zero without force).
        magnitudes: (10,) ``||f_i||`` [N].
        normal_force: (10,) ``f_n`` [N] (0 where not valid).
        tangential_force: (10,) ``|f_t|`` [N] (0 where not valid).
        ratio: (10,) ``|f_t| / f_n`` (0 where not valid).
        valid: (10,) the split is a pad contact (``f_n > 0`` and ratio at most
            :data:`MAX_CONE_RATIO`).
    """

    inward_normals: NDArray[np.float64]
    force_directions: NDArray[np.float64]
    magnitudes: NDArray[np.float64]
    normal_force: NDArray[np.float64]
    tangential_force: NDArray[np.float64]
    ratio: NDArray[np.float64]
    valid: NDArray[np.bool_]


def force_directions(contact: ContactEstimate) -> NDArray[np.float64]:
    """(10, 3) unit directions of the fingertip forces (zero rows without force)."""
    f, mags = contact.forces, contact.magnitudes
    return np.divide(f, mags[:, None], out=np.zeros_like(f), where=mags[:, None] > 0)


def split_cones(contact: ContactEstimate, normals_out: NDArray[np.float64]) -> ContactCones:
    """Normal/tangential split of the active contacts' forces about the pad normals."""
    f = contact.forces
    fn = -np.einsum("ij,ij->i", f, normals_out)
    ft_vec = f + fn[:, None] * normals_out
    ft = np.sqrt(np.einsum("ij,ij->i", ft_vec, ft_vec))
    has_normal = np.einsum("ij,ij->i", normals_out, normals_out) > 0.5
    valid = contact.active & has_normal & (fn > 0.0) & (ft <= MAX_CONE_RATIO * fn)
    ratio = np.divide(ft, fn, out=np.zeros_like(ft), where=valid)
    return ContactCones(
        inward_normals=-normals_out,
        force_directions=force_directions(contact),
        magnitudes=contact.magnitudes,
        normal_force=np.where(valid, fn, 0.0),
        tangential_force=np.where(valid, ft, 0.0),
        ratio=ratio,
        valid=valid,
    )


class FrictionEstimate(NamedTuple):
    """This tick's friction estimate.

    Attributes:
        friction: (10,) ``mu_hat`` of each fingertip's contact group.
        needed: (n_groups,) the highest cone ratio the group's grasp has needed so far
            (NaN before two contacts).
    """

    friction: NDArray[np.float64]
    needed: NDArray[np.float64]


class FrictionEstimator:
    """Per contact group friction coefficient from the cone ratios the grasp needs.

    A contact that sticks has a cone ratio below ``mu``; a held object that slides does so
    as a whole, every contact at ``mu``. So the highest ratio the grasp has needed is a
    lower bound on ``mu`` that reaches it at the first slip. The ratio used is the group's
    *second* highest on each tick: a single pad touching two things at once (another
    finger, the table) can read a ratio no friction allows, two pads rarely do. The
    estimate is that lower bound, within ``[friction_min, friction_prior]``, and the prior
    before two contacts; the floor built on it asks for the margin above what the grasp
    has needed, never less than what holding with the true ``mu`` asks.

    Args:
        config: residual parameters (``friction_*``).
        groups: the contact groups (one held object each).
    """

    def __init__(self, config: ResidualConfig, groups: ContactGroups) -> None:
        self.config = config
        self.groups = groups
        self._group_of = np.full(NUM_FINGERTIPS, -1, dtype=np.intp)
        for gi, group in enumerate(groups):
            self._group_of[list(group)] = gi
        self.reset()

    def reset(self) -> None:
        """Forget every estimate (new episode)."""
        self.mu = np.full(len(self.groups), self.config.friction_prior)
        self.needed = np.full(len(self.groups), np.nan)

    def update(self, contact: ContactEstimate, cones: ContactCones) -> FrictionEstimate:
        """Estimate for this tick from this tick's cone ratios."""
        cfg = self.config
        for gi, group in enumerate(self.groups):
            idx = list(group)
            if not contact.active[idx].any():
                # Released: the next object is another one.
                self.mu[gi] = cfg.friction_prior
                self.needed[gi] = np.nan
                continue
            if not cfg.friction_estimate:
                continue
            ratios = np.sort(cones.ratio[[i for i in idx if cones.valid[i]]])
            ratios = ratios[ratios <= cfg.friction_prior]
            if ratios.size >= 2:
                self.needed[gi] = np.fmax(self.needed[gi], ratios[-2])
            if not np.isnan(self.needed[gi]):
                self.mu[gi] = min(max(self.needed[gi], cfg.friction_min), cfg.friction_prior)
        friction = np.where(
            self._group_of >= 0, self.mu[np.maximum(self._group_of, 0)], cfg.friction_prior
        )
        return FrictionEstimate(friction, self.needed.copy())


class ConeWindow(NamedTuple):
    """What the QP's force rows use per fingertip, with the cones in.

    Attributes:
        directions: (10, 3) unit push direction into the fingertip.
        pressing: (10,) the force the window acts on [N].
        lower: (10,) window floor [N].
        upper: (10,) window ceiling [N].
        at_limit: (10,) the contact is at its cone limit, within the margin (diagnostic:
            its floor is at or above its present force).
        cone: (10,) the window acts on the pad-normal force (``directions`` is the pad's
            inward normal); False: on the magnitude along the force.
        tangents: (10, 3) unit direction of the tangential force on the fingertip (zero
            where none or not ``cone``).
        friction: (10,) the friction estimate ``mu_hat`` of each contact (0: none).
        sliding: (10,) a ``cone`` contact at or beyond its estimated friction.
    """

    directions: NDArray[np.float64]
    pressing: NDArray[np.float64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    at_limit: NDArray[np.bool_]
    cone: NDArray[np.bool_]
    tangents: NDArray[np.float64]
    friction: NDArray[np.float64]
    sliding: NDArray[np.bool_]


def load_floor(
    config: ResidualConfig,
    contact: ContactEstimate,
    cones: ContactCones,
    friction: FrictionEstimate,
    load: LoadTargets,
) -> NDArray[np.float64]:
    """(10,) normal force [N] each valid contact needs to carry an equal share of its
    group's estimated load ``m_hat |g - a|`` by friction alone, with the margin.

    Friction alone is the conservative case: a contact below the object's equator carries
    part of the load through its normal force as well.
    """
    out = np.zeros(NUM_FINGERTIPS)
    keep = 1.0 - config.grip_safety_margin
    for gi, group in enumerate(contact.groups):
        mass = float(load.mass[gi])
        idx = [i for i in group if cones.valid[i]]
        if not idx or not np.isfinite(mass):
            continue
        weight = mass * float(np.linalg.norm(GRAVITY - load.acceleration[gi]))
        out[idx] = weight / (friction.friction[idx] * keep * len(idx))
    return out


def cone_window(
    config: ResidualConfig,
    cones: ContactCones,
    friction: FrictionEstimate,
    load_floor: NDArray[np.float64] | None = None,
) -> ConeWindow:
    """The per-contact force window (module docstring).

    Args:
        config: residual parameters (``f_min``, ``f_max``, ``f_hard``, margin, switches).
        cones: this tick's split.
        friction: this tick's friction estimate.
        load_floor: (10,) normal force each contact needs for its share of the held
            object's load [N] (``ObjectLoadEstimator``), or None.
    """
    cfg = config
    keep = 1.0 - cfg.grip_safety_margin
    mu = friction.friction
    # Inside the estimated cone (give or take the margin): one pad on one surface.
    cone = cones.valid & (cones.ratio * keep <= mu)
    needed = cones.tangential_force / (mu * keep)
    if load_floor is not None:
        needed = np.maximum(needed, load_floor)
    lower = np.where(cone, np.clip(needed, cfg.f_min, cfg.f_hard), cfg.f_min)
    at_limit = cone & (cones.ratio >= keep * mu)
    upper = np.maximum(cfg.f_max, lower)
    directions = np.where(cone[:, None], cones.inward_normals, cones.force_directions)
    pressing = np.where(cone, cones.normal_force, cones.magnitudes)
    # The force on the fingertip is f_n n + |f_t| t (n inward): t from what is left of f.
    f_t = (
        cones.magnitudes[:, None] * cones.force_directions
        - cones.normal_force[:, None] * cones.inward_normals
    )
    norm_t = np.linalg.norm(f_t, axis=1)
    has_t = cone & (norm_t > 1e-9)
    tangents = np.where(has_t[:, None], f_t / np.where(has_t, norm_t, 1.0)[:, None], 0.0)
    mu_c = np.broadcast_to(np.asarray(mu, dtype=float), (NUM_FINGERTIPS,))
    # At or past the estimate: the largest ratio the grasp has needed is where it slips.
    sliding = has_t & (cones.ratio >= mu_c)
    return ConeWindow(
        directions, pressing, lower, upper, at_limit, cone, tangents, mu_c.copy(), sliding
    )


def pass_operator_closing(
    window: ConeWindow, operator_force: NDArray[np.float64], f_hard: float
) -> ConeWindow:
    """At its cone limit a contact gets the operator's own closing, up to ``f_hard``.

    ``operator_force`` (10,) [N] is the force the operator's command alone would produce
    (``fhat``). A residual that has opened a finger would otherwise close it back only at
    the force gain's pace, holding a slipping grasp open; the operator who squeezes harder
    means to hold on.
    """
    lo = np.where(
        window.at_limit,
        np.maximum(window.lower, np.minimum(operator_force, f_hard)),
        window.lower,
    )
    return window._replace(lower=lo, upper=np.maximum(window.upper, lo))


def magnitude_window(config: ResidualConfig, contact: ContactEstimate) -> ConeWindow:
    """The paper's window: ``||f_i||`` in ``[f_min, f_max]`` along the force direction."""
    return ConeWindow(
        force_directions(contact),
        contact.magnitudes,
        np.full(NUM_FINGERTIPS, config.f_min),
        np.full(NUM_FINGERTIPS, config.f_max),
        np.zeros(NUM_FINGERTIPS, dtype=bool),
        np.zeros(NUM_FINGERTIPS, dtype=bool),
        np.zeros((NUM_FINGERTIPS, 3)),
        np.zeros(NUM_FINGERTIPS),
        np.zeros(NUM_FINGERTIPS, dtype=bool),
    )
