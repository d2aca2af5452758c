"""Kinematic model of an average adult human hand giving the 26 OpenXR joints.

Pure math. Bone lengths follow published anthropometric averages for adults (hand
length, wrist crease to middle fingertip, about 0.185 m; breadth about 0.085 m). The
hand is posed by three grasp parameters in [0, 1]:

- ``preshape``: 0 flat hand; 1 open power-grasp shape (fingers slightly curled, spread,
  thumb abducted and opposed);
- ``closure``: finger flexion from the pre-shape (0) to a fist (1);
- ``pinch``: blends index and thumb towards a thumb-index tip pinch;
- ``sphere``: blends the thumb from the power-grasp path (tip curling over the index
  and middle fingers) to the fingertip-sphere path (tip opposed to the index and
  middle tips, closing the aperture between them as ``closure`` rises), the grasp used
  to pick a ball off a table with the fingertips.

Frames follow OpenXR: in every joint frame -Z points along the bone towards the
fingertip and +Y out of the back of the hand. The right hand is modelled; the left hand
is its mirror image through the wrist's YZ plane.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dexteleop.errors import ConfigError
from dexteleop.models.sharpa_wave_constants import Side
from dexteleop.spatial import axis_angle_matrix, matrix_to_quat
from dexteleop.tracking.hand_joints import FINGERTIP_JOINTS, NUM_OPENXR_JOINTS

# Right hand, wrist frame (x towards the little finger, y dorsal, -z towards the fingers), m.
# Metacarpal base positions (carpometacarpal joints).
_FINGER_BASES = {
    "index": (-0.021, 0.004, -0.022),
    "middle": (-0.004, 0.005, -0.024),
    "ring": (0.012, 0.003, -0.022),
    "little": (0.025, 0.000, -0.018),
}
# Metacarpal, proximal, intermediate, distal lengths, m.
_FINGER_LENGTHS = {
    "index": (0.064, 0.040, 0.024, 0.021),
    "middle": (0.062, 0.045, 0.028, 0.023),
    "ring": (0.056, 0.042, 0.027, 0.022),
    "little": (0.051, 0.033, 0.019, 0.020),
}
# Metacarpal splay in the palm plane (positive towards the little finger), rad.
_FINGER_SPLAY = {"index": -0.12, "middle": -0.02, "ring": 0.08, "little": 0.18}
_THUMB_BASE = (-0.020, -0.010, -0.012)
_THUMB_LENGTHS = (0.046, 0.032, 0.028)  # metacarpal, proximal, distal
_RADII_FINGER = (0.011, 0.010, 0.009, 0.008, 0.007)  # metacarpal..tip
_RADII_THUMB = (0.014, 0.011, 0.010, 0.008)
_WRIST_RADIUS = 0.02
_PALM_RADIUS = 0.03
# Fingertip-sphere grasp: the opposed thumb tip (wrist frame: 6 cm palmar, 6.5 cm along
# the hand, under the index metacarpal), and the fraction of the way to the index and
# middle tips it travels as the closure goes from 0 to 1.
SPHERE_THUMB = (-0.012, -0.060, -0.065)
_SPHERE_THUMB_TRAVEL = 0.3
_THUMB_CACHE: dict[tuple, tuple[NDArray, NDArray, NDArray]] = {}
# Hand poses kept per model (each 26 joints: about 1.2 kB).
_POSE_CACHE_SIZE = 256
_LONG_FINGERS = ("index", "middle", "ring", "little")
# Joint angles of a hand shape (:meth:`HumanHandModel.joint_angles`): 4 thumb + 4 x 4 fingers.
NUM_HAND_ANGLES = 20


@dataclass(frozen=True)
class GraspParams:
    """Hand shape: pre-shape, closure, pinch, sphere and ring/little share, each in [0, 1]."""

    preshape: float = 0.0
    closure: float = 0.0
    pinch: float = 0.0
    sphere: float = 0.0
    ring_little: float = 1.0

    def clipped(self) -> GraspParams:
        c = lambda v: float(np.clip(v, 0.0, 1.0))  # noqa: E731
        return GraspParams(
            c(self.preshape), c(self.closure), c(self.pinch), c(self.sphere), c(self.ring_little)
        )

    def with_closure(self, closure: float) -> GraspParams:
        """The same shape at another closure."""
        return GraspParams(self.preshape, closure, self.pinch, self.sphere, self.ring_little)

    @staticmethod
    def lerp(a: GraspParams, b: GraspParams, s: float) -> GraspParams:
        return GraspParams(
            a.preshape + s * (b.preshape - a.preshape),
            a.closure + s * (b.closure - a.closure),
            a.pinch + s * (b.pinch - a.pinch),
            a.sphere + s * (b.sphere - a.sphere),
            a.ring_little + s * (b.ring_little - a.ring_little),
        )


def _rx(a: float) -> NDArray[np.float64]:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a: float) -> NDArray[np.float64]:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


class HumanHandModel:
    """Average adult hand; :meth:`compute_joints` poses it in the wrist frame.

    Args:
        scale: uniform size factor (1 = average adult).
        sphere_thumb: where the fingertip-sphere grasp opposes the thumb tip at closure 0,
            right-hand wrist frame of the average hand [m] (scaled with the hand);
            :data:`SPHERE_THUMB` by default. Operators shape this grasp for the object and
            the robot hand they watch (a task plans it on the robot hand).
    """

    def __init__(
        self, scale: float = 1.0, sphere_thumb: tuple[float, float, float] | None = None
    ) -> None:
        if not 0.5 <= scale <= 1.5:
            raise ConfigError(f"hand scale is {scale!r}; expected 0.5..1.5 (1 = average adult)")
        thumb = np.asarray(SPHERE_THUMB if sphere_thumb is None else sphere_thumb, dtype=float)
        if thumb.shape != (3,) or not np.isfinite(thumb).all() or np.linalg.norm(thumb) > 0.15:
            raise ConfigError(
                f"sphere_thumb is {sphere_thumb!r}; expected 3 finite numbers within 0.15 m "
                "of the wrist (wrist frame, m)"
            )
        self.scale = float(scale)
        self.sphere_thumb: tuple[float, float, float] = (
            float(thumb[0]),
            float(thumb[1]),
            float(thumb[2]),
        )
        self._grid_n = 6
        self._build_thumb_tables()
        # Poses by (shape, side): a script holds a shape for whole phases (a carry, a stir),
        # so most samples repeat one; the cached arrays are returned as copies.
        self._poses: dict[tuple, tuple[NDArray, NDArray, NDArray]] = {}

    # -- joint angles ----------------------------------------------------------------
    @staticmethod
    def _finger_angles(name: str, g: GraspParams) -> tuple[float, float, float, float]:
        """(spread, MCP, PIP, DIP) flexion angles, rad."""
        if name in ("ring", "little") and g.ring_little < 1.0:
            k = g.ring_little
            g = GraspParams(k * g.preshape, k * g.closure, g.pinch, g.sphere)
        mcp = 0.25 * g.preshape + g.closure * (1.45 - 0.25 * g.preshape)
        pip = 0.35 * g.preshape + g.closure * (1.6 - 0.35 * g.preshape)
        dip = 0.2 * g.preshape + g.closure * (1.0 - 0.2 * g.preshape)
        spread = _FINGER_SPLAY[name] * (0.3 + 0.7 * g.preshape) * (1.0 - 0.6 * g.closure)
        if name == "index" and g.pinch > 0:
            # Pinch posture of the index: bent at MCP and PIP so its pad meets the thumb.
            p = g.pinch
            mcp, pip, dip = (
                (1 - p) * mcp + p * 0.95,
                (1 - p) * pip + p * 0.95,
                (1 - p) * dip + p * 0.45,
            )
            spread = (1 - p) * spread
        return spread, mcp, pip, dip

    @staticmethod
    def _thumb_nominal(g: GraspParams) -> NDArray[np.float64]:
        """(opposition, CMC flexion, MCP flexion, IP flexion), rad: the open thumb."""
        return np.array([0.3 + 0.5 * g.preshape, 0.1 + 0.2 * g.preshape, 0.1, 0.1])

    def _thumb_angles(self, g: GraspParams) -> NDArray[np.float64]:
        # Bilinear lookup in the pre-solved (preshape, closure) grid, then pinch blend.
        n = self._grid_n - 1
        x, y = g.preshape * n, g.closure * n
        i, j = min(int(x), n - 1), min(int(y), n - 1)
        fx, fy = x - i, y - j

        def lookup(G: NDArray) -> NDArray:
            return (
                (1 - fx) * (1 - fy) * G[i, j]
                + fx * (1 - fy) * G[i + 1, j]
                + (1 - fx) * fy * G[i, j + 1]
                + fx * fy * G[i + 1, j + 1]
            )

        a = lookup(self._thumb_grid)
        if g.sphere > 0:
            a = (1 - g.sphere) * a + g.sphere * lookup(self._sphere_grid)
        return (1 - g.pinch) * a + g.pinch * self._pinch_thumb

    # -- kinematic chains ------------------------------------------------------------
    def _finger_chain(self, name: str, g: GraspParams) -> tuple[list, list]:
        return self._finger_chain_at(name, self._finger_angles(name, g))

    def _finger_chain_at(self, name: str, angles: NDArray | tuple[float, ...]) -> tuple[list, list]:
        spread, mcp, pip, dip = angles
        L = np.asarray(_FINGER_LENGTHS[name]) * self.scale
        R = _ry(-spread)  # metacarpal frame: splay in the palm plane
        p = np.asarray(_FINGER_BASES[name]) * self.scale
        Rs, ps = [R], [p]
        for length, flex in zip(L, (mcp, pip, dip, 0.0), strict=True):
            p = p + R @ np.array([0.0, 0.0, -length])
            R = R @ _rx(-flex)  # flexion about the lateral axis, towards the palm (-Y)
            Rs.append(R)
            ps.append(p)
        return ps, Rs  # metacarpal, proximal, intermediate, distal, tip

    def _thumb_chain(self, angles: NDArray) -> tuple[list, list]:
        opp, cmc, mcp, ip = angles
        # Rest thumb frame: metacarpal pointing forward and towards the thumb side, its
        # nail (+Y) facing away from the palm's midline; opposition turns it about the
        # hand's long axis so the pad faces the fingers.
        R0 = _ry(0.6) @ axis_angle_matrix(np.array([0.0, 0.0, 1.0]), 0.9)
        R = axis_angle_matrix(np.array([0.0, 0.0, -1.0]), -opp) @ R0 @ _rx(-cmc)
        p = np.asarray(_THUMB_BASE) * self.scale
        Rs, ps = [R], [p]
        for length, flex in zip(
            np.asarray(_THUMB_LENGTHS) * self.scale, (mcp, ip, 0.0), strict=True
        ):
            p = p + R @ np.array([0.0, 0.0, -length])
            R = R @ _rx(-flex)
            Rs.append(R)
            ps.append(p)
        return ps, Rs  # metacarpal, proximal, distal, tip

    def _solve_thumb(self, target: NDArray, x0: NDArray) -> NDArray[np.float64]:
        """Thumb angles putting the thumb tip at ``target`` (wrist frame), near ``x0``."""
        from scipy.optimize import least_squares

        def resid(a: NDArray) -> NDArray:
            tps, _ = self._thumb_chain(a)
            # The small pull towards x0 picks the natural one of the redundant solutions.
            return np.concatenate([(tps[-1] - target) / 0.002, 0.3 * (a - x0)])

        lo, hi = [-0.3, -0.3, -0.2, -0.2], [2.0, 1.4, 1.2, 1.4]
        return least_squares(resid, np.clip(x0, lo, hi), bounds=(lo, hi)).x

    def _thumb_target(self, preshape: float, closure: float) -> NDArray[np.float64]:
        """Thumb tip goal: open position, moving to rest over the index and middle
        intermediate phalanges in a fist (the usual power-grasp thumb)."""
        g_open = GraspParams(preshape, 0.0, 0.0)
        t_open = self._thumb_chain(self._thumb_nominal(g_open))[0][-1]
        g_fist = GraspParams(preshape, 1.0, 0.0)
        mid = 0.5 * (
            self._finger_chain("index", g_fist)[0][2] + self._finger_chain("middle", g_fist)[0][2]
        )
        t_fist = mid + np.array([0.0, -0.018, 0.0]) * self.scale
        return (1 - closure) * t_open + closure * t_fist

    def _sphere_thumb_target(self, preshape: float, closure: float) -> NDArray[np.float64]:
        """Thumb tip goal of the fingertip-sphere grasp: opposed under the palm, moving a
        little towards the index and middle tips as the fingers close on the object."""
        g = GraspParams(preshape, closure, 0.0)
        tips = 0.5 * (
            self._finger_chain("index", g)[0][-1] + self._finger_chain("middle", g)[0][-1]
        )
        opposed = np.asarray(self.sphere_thumb) * self.scale
        return opposed + _SPHERE_THUMB_TRAVEL * closure * (tips - opposed)

    def _build_thumb_tables(self) -> None:
        key = (round(self.scale, 6), self.sphere_thumb)
        if key in _THUMB_CACHE:
            self._thumb_grid, self._pinch_thumb, self._sphere_grid = _THUMB_CACHE[key]
            return
        n = self._grid_n
        grid = np.zeros((n, n, 4))
        sphere = np.zeros((n, n, 4))
        for i, ps in enumerate(np.linspace(0, 1, n)):
            x0 = self._thumb_nominal(GraspParams(ps, 0.0, 0.0))
            for j, c in enumerate(np.linspace(0, 1, n)):
                x0 = grid[i, j] = self._solve_thumb(self._thumb_target(ps, c), x0)
            x0 = self._thumb_nominal(GraspParams(ps, 0.0, 0.0))
            for j, c in enumerate(np.linspace(0, 1, n)):
                x0 = sphere[i, j] = self._solve_thumb(self._sphere_thumb_target(ps, c), x0)
        index_tip = self._finger_chain("index", GraspParams(0.3, 0.0, 1.0))[0][-1]
        # Pads touch: the tips stop about a finger thickness apart (palmar of the index).
        pinch = self._solve_thumb(
            index_tip + np.array([0.0, -0.008, 0.004]) * self.scale, grid[n // 2, n // 2]
        )
        _THUMB_CACHE[key] = (grid, pinch, sphere)
        self._thumb_grid, self._pinch_thumb, self._sphere_grid = grid, pinch, sphere

    # -- public ----------------------------------------------------------------------
    def compute_joints(
        self, grasp: GraspParams, side: Side = "right"
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The 26 OpenXR joints in the wrist frame.

        Returns:
            ``(positions (26, 3) m, quats_wxyz (26, 4), radii (26,) m)``.
        """
        g = grasp.clipped()
        key = (g.preshape, g.closure, g.pinch, g.sphere, g.ring_little, side)
        hit = self._poses.get(key)
        if hit is None:
            hit = self._pose(g, side)
            if len(self._poses) >= _POSE_CACHE_SIZE:
                self._poses.pop(next(iter(self._poses)))  # the oldest entry
            self._poses[key] = hit
        return hit[0].copy(), hit[1].copy(), hit[2].copy()

    def joint_angles(self, grasp: GraspParams) -> NDArray[np.float64]:
        """(20,) joint angles [rad] of a hand shape: the thumb's (opposition, CMC, MCP, IP)
        flexion, then per finger (index, middle, ring, little) its (spread, MCP, PIP, DIP).

        The same for both sides (the left hand is the mirrored right hand).
        """
        g = grasp.clipped()
        out = np.empty(NUM_HAND_ANGLES)
        out[:4] = self._thumb_angles(g)
        for i, name in enumerate(_LONG_FINGERS):
            out[4 + 4 * i : 8 + 4 * i] = self._finger_angles(name, g)
        return out

    def pose_from_angles(
        self, angles: NDArray[np.float64], side: Side = "right"
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The 26 OpenXR joints in the wrist frame for :meth:`joint_angles`-ordered
        ``angles`` [rad] (a tracker's estimate of them, for instance).

        Returns:
            ``(positions (26, 3) m, quats_wxyz (26, 4), radii (26,) m)``.
        """
        a = np.asarray(angles, dtype=float)
        if a.shape != (NUM_HAND_ANGLES,) or not np.isfinite(a).all():
            raise ConfigError(
                f"hand joint angles have shape {a.shape}; expected ({NUM_HAND_ANGLES},) finite rad"
            )
        return self._pose_at(a, side)

    def chain_tip(self, chain: int, angles: NDArray[np.float64]) -> NDArray[np.float64]:
        """(3,) tip of one chain (0 thumb, 1 index .. 4 little) for its 4 ``angles`` [rad],
        right-hand wrist frame [m] (cheaper than a whole pose)."""
        if chain == 0:
            return self._thumb_chain(angles)[0][-1]
        return self._finger_chain_at(_LONG_FINGERS[chain - 1], angles)[0][-1]

    def _pose(
        self, g: GraspParams, side: Side
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        return self._pose_at(self.joint_angles(g), side)

    def _pose_at(
        self, angles: NDArray[np.float64], side: Side
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        P = np.zeros((NUM_OPENXR_JOINTS, 3))
        Rm = np.zeros((NUM_OPENXR_JOINTS, 3, 3))
        radii = np.zeros(NUM_OPENXR_JOINTS)
        Rm[1] = np.eye(3)
        radii[1] = _WRIST_RADIUS * self.scale
        tps, tRs = self._thumb_chain(angles[:4])
        P[2:6], Rm[2:6] = tps, tRs
        radii[2:6] = np.asarray(_RADII_THUMB) * self.scale
        for i, name in enumerate(_LONG_FINGERS):
            ps, Rs = self._finger_chain_at(name, angles[4 + 4 * i : 8 + 4 * i])
            k = 6 + 5 * i
            P[k : k + 5], Rm[k : k + 5] = ps, Rs
            radii[k : k + 5] = np.asarray(_RADII_FINGER) * self.scale
        # Palm: midway between the middle metacarpal and proximal joints (OpenXR's palm).
        P[0] = 0.5 * (P[11] + P[12])
        Rm[0] = Rm[11]
        radii[0] = _PALM_RADIUS * self.scale
        if side == "left":
            M = np.diag([-1.0, 1.0, 1.0])
            P = P @ M
            # Mirror each frame and flip its x axis so it stays right-handed.
            Rm = M @ Rm @ M
        elif side != "right":
            raise ConfigError(f"hand side is {side!r}; expected 'left' or 'right'")
        return P, matrix_to_quat(Rm), radii

    def fingertips(self, grasp: GraspParams, side: Side = "right") -> NDArray[np.float64]:
        """(5, 3) fingertip positions in the wrist frame, m."""
        return self.compute_joints(grasp, side)[0][list(FINGERTIP_JOINTS)]

    def closure_for_ball(self, radius: float, preshape: float = 1.0) -> float:
        """Closure at which the fingertips first touch a ball of ``radius`` m in the palm.

        The ball centre sits on the palm normal at ``radius`` plus half a finger
        thickness; the returned closure is the smallest one bringing the mean
        non-thumb fingertip distance to the centre down to ``radius``.
        """
        if not 0.005 <= radius <= 0.08:
            raise ConfigError(f"ball radius is {radius!r} m; expected 0.005..0.08 m")
        P, _, _ = self.compute_joints(GraspParams(preshape, 0.0, 0.0))
        centre = P[0] + np.array([0.0, -(radius + 0.012 * self.scale), 0.0])
        for c in np.linspace(0.0, 1.0, 201):
            tips = self.fingertips(GraspParams(preshape, c, 0.0))[1:]
            if np.mean(np.linalg.norm(tips - centre, axis=1)) <= radius:
                return float(c)
        return 1.0
