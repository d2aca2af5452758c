"""Dependency-free box-constrained QP solver: scaled projected Newton with an arc search.

Solves ``min 1/2 x^T H x + g^T x  s.t.  lower <= x <= upper`` for symmetric positive
definite ``H`` (the residual QP always has ``H >= H_0 > 0``).

The paper solves the residual QP by projected gradient. Plain projected gradient needs
hundreds of iterations here: ``H`` mixes arm joints (large Jacobians, heavy nominal
weight) with finger joints (small Jacobians, light weight), a condition number of 1e4-1e6.
This solver keeps the projection but makes the step a Newton step (Bertsekas 1982):

1. Jacobi scaling ``x = D^{-1/2} y`` with ``D = diag(H)``, so that the scaled Hessian has a
   unit diagonal (cheap; it makes the active-set tolerance and the gradient step on bound
   variables scale-free);
2. the binding set: variables within ``eps`` of a bound whose gradient points outwards;
3. a Newton step on the free variables (Cholesky of ``H_FF``), a diagonally scaled
   gradient step on the binding ones;
4. an Armijo search along the projection arc ``P(x + alpha d)``.

For a strictly convex QP this identifies the optimal active set in a few iterations and
then lands on the exact minimiser, so the answer satisfies the KKT conditions to rounding
error rather than to a loose tolerance. Warm starting from the previous tick's solution
usually needs 1-2 iterations.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import lapack

from dexteleop.errors import SolverError

# LAPACK Cholesky factor-and-solve in one call: a fifth of the cost of cho_factor +
# cho_solve at n <= 56, where Python call overhead dominates.
_dposv = lapack.dposv


class BoxQPResult(NamedTuple):
    """Solution of a box QP.

    Attributes:
        x: minimiser (n,).
        iterations: solver iterations used.
        converged: the KKT tolerance was met.
        kkt_error: infinity norm of the projected gradient ``x - P(x - (H x + g))``.
    """

    x: NDArray[np.float64]
    iterations: int
    converged: bool
    kkt_error: float


class KKTResidual(NamedTuple):
    """KKT residuals of a candidate box-QP solution (all zero at the optimum).

    Attributes:
        primal: largest bound violation.
        stationarity: infinity norm of the projected gradient ``x - P(x - (H x + g))``,
            which vanishes iff stationarity holds with sign-feasible bound multipliers.
        complementarity: largest ``z_i * gap_i`` (multiplier times distance to its bound).
    """

    primal: float
    stationarity: float
    complementarity: float


def kkt_residual(
    H: ArrayLike, g: ArrayLike, lower: ArrayLike, upper: ArrayLike, x: ArrayLike
) -> KKTResidual:
    """KKT residuals of ``x`` for ``min 1/2 x'Hx + g'x, lower <= x <= upper``.

    The bound multipliers are ``z_lower = max(grad, 0)`` and ``z_upper = max(-grad, 0)``
    with ``grad = H x + g``; stationarity then needs every nonzero multiplier to sit on its
    bound, which complementarity measures, and the projected gradient checks both at once.
    """
    H, g, lo, hi, x = (np.asarray(a, dtype=float) for a in (H, g, lower, upper, x))
    grad = H @ x + g
    primal = float(max(np.max(lo - x, initial=0.0), np.max(x - hi, initial=0.0)))
    stationarity = float(np.max(np.abs(x - np.clip(x - grad, lo, hi)), initial=0.0))
    z_lo = np.maximum(grad, 0.0)
    z_hi = np.maximum(-grad, 0.0)
    comp = np.maximum(z_lo * np.abs(x - lo), z_hi * np.abs(hi - x))
    return KKTResidual(primal, stationarity, float(np.max(comp, initial=0.0)))


def validate_box_qp(
    H: ArrayLike, g: ArrayLike, lower: ArrayLike, upper: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Check a box QP's shapes, bounds and Hessian diagonal; returns float arrays.

    Raises:
        SolverError: naming the received shapes or the violated condition.
    """
    H = np.asarray(H, dtype=float)
    g = np.asarray(g, dtype=float)
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    n = g.shape[0]
    if H.shape != (n, n) or lo.shape != (n,) or hi.shape != (n,):
        raise SolverError(
            f"box QP shapes H={H.shape}, g={g.shape}, lower={lo.shape}, upper={hi.shape}; "
            f"expected ({n}, {n}) and ({n},)"
        )
    if np.any(lo > hi):
        raise SolverError("box QP lower bound exceeds upper bound; expected lower <= upper")
    diag = np.diag(H)
    if n and not np.all(diag > 0.0):
        raise SolverError(f"box QP Hessian has diagonal min {diag.min():.3g}; expected > 0")
    return H, g, lo, hi


class BoxQPSolver:
    """Scaled projected-Newton box-QP solver (see the module docstring).

    Args:
        max_iter: iteration cap; on reaching it the best iterate is returned with
            ``converged=False``.
        tol: relative KKT tolerance on the scaled projected gradient.
    """

    name = "box_qp"

    def __init__(self, max_iter: int = 50, tol: float = 1e-11) -> None:
        self.max_iter = int(max_iter)
        self.tol = float(tol)

    def solve(
        self,
        H: ArrayLike,
        g: ArrayLike,
        lower: ArrayLike,
        upper: ArrayLike,
        x0: ArrayLike | None = None,
    ) -> BoxQPResult:
        """Minimise ``1/2 x'Hx + g'x`` over ``lower <= x <= upper``, warm-started at ``x0``."""
        H, g, lo, hi = validate_box_qp(H, g, lower, upper)
        n = g.shape[0]
        if n == 0:
            return BoxQPResult(np.zeros(0), 0, True, 0.0)
        # Jacobi scaling: x = s * y with s = diag(H)^-1/2, so diag(Hs) = 1.
        s = 1.0 / np.sqrt(np.diag(H))
        Hs = H * (s[:, None] * s)  # np.outer(s, s), without its overhead
        gs = g * s
        ys_lo = lo / s
        ys_hi = hi / s
        y = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float) / s
        y = np.minimum(np.maximum(y, ys_lo), ys_hi)
        scale = max(float(np.max(np.abs(gs))), 1e-300)
        tol = self.tol * scale

        Hy = Hs @ y
        f = 0.5 * (y @ Hy) + gs @ y
        it = 0
        for it in range(1, self.max_iter + 1):
            grad = Hy + gs
            pg = y - np.minimum(np.maximum(y - grad, ys_lo), ys_hi)
            pg_norm = float(np.max(np.abs(pg)))
            if pg_norm <= tol:
                return BoxQPResult(y * s, it - 1, True, _unscaled_kkt(y, grad, s, lo, hi))
            eps = min(1e-3, pg_norm)
            binding = ((y - ys_lo <= eps) & (grad > 0.0)) | ((ys_hi - y <= eps) & (grad < 0.0))
            free = np.flatnonzero(~binding)
            d = -grad  # diag(Hs) = 1: the scaled gradient step on binding variables
            if free.size:
                Hff = Hs.take(free, 0).take(free, 1)
                _, step, info = _dposv(Hff, grad[free], lower=0, overwrite_a=1, overwrite_b=0)
                if info != 0:
                    raise SolverError(
                        "box QP Hessian is not positive definite on the free variables "
                        f"(LAPACK info {info}); expected H > 0 (check the nominal weights)"
                    )
                d[free] = -step
            alpha = 1.0
            for _ in range(40):
                y_new = np.minimum(np.maximum(y + alpha * d, ys_lo), ys_hi)
                Hy_new = Hs @ y_new
                f_new = 0.5 * (y_new @ Hy_new) + gs @ y_new
                # Armijo condition along the projection arc.
                if f_new <= f + 1e-4 * (grad @ (y_new - y)):
                    break
                alpha *= 0.5
            else:
                break  # no decrease left at machine precision: y is as good as it gets
            y, Hy, f = y_new, Hy_new, f_new
        grad = Hy + gs
        pg_norm = float(np.max(np.abs(y - np.minimum(np.maximum(y - grad, ys_lo), ys_hi))))
        converged = pg_norm <= max(tol, 1e3 * np.finfo(float).eps * scale)
        return BoxQPResult(y * s, it, converged, _unscaled_kkt(y, grad, s, lo, hi))


def _unscaled_kkt(
    y: NDArray[np.float64],
    grad_scaled: NDArray[np.float64],
    s: NDArray[np.float64],
    lo: NDArray[np.float64],
    hi: NDArray[np.float64],
) -> float:
    x = y * s
    grad = grad_scaled / s
    return float(np.max(np.abs(x - np.minimum(np.maximum(x - grad, lo), hi))))
