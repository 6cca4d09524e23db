"""The bordered linear systems of pseudo-arclength continuation, and a chord corrector that reuses
the LU factorisation of the last accepted point.

A continuation step solves linear systems with the augmented matrix ``[[dR/dx, dR/dw]; a^T]``
(``m + k`` residual rows, k of them gauge rows, ``m + 1`` columns, one border row a). Each system is
solved as the square bordered system of :func:`herringbone.resonance.hb._lin_solve` (k Lagrange
multipliers along the gauge directions in the residual rows), whose border row sits at index m.

**Chord corrector.** The tangent of an accepted point z_i is the solution of that system with the
Jacobian at z_i and the previous tangent as the border row; :class:`BorderedLU` keeps its LU
factors. The corrector of the next point (from the predictor z_i + s t_i, border row t_i) then
iterates ``z <- z - A^{-1} F(z)`` with ``F = [R(z); a . z - c]`` and A that factorised matrix with
its border row replaced by a (a rank-one change, applied by the Sherman-Morrison formula): every
iteration costs one residual evaluation and two triangular solves instead of a Jacobian and an
LU. The iteration converges linearly, with a rate that shrinks with the step (the distance from
z_i); :func:`chord_correct` stops as soon as the residual fails to drop by :data:`CHORD_RATE`
per iteration, and the caller then falls back to Newton's method from the predictor.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

__all__ = ["BorderedLU", "chord_correct", "CHORD_RATE", "CHORD_MAX_ITER"]

#: The chord iteration gives up (the caller falls back to Newton) when an iteration reduces the
#: residual norm by less than this factor.
CHORD_RATE = 0.25
#: Largest number of chord iterations of one corrector.
CHORD_MAX_ITER = 20


def _augmented(J: np.ndarray, Jw: np.ndarray, row: np.ndarray, m: int, k: int) -> np.ndarray:
    """[[dR/dx, dR/dw]; row] with the k gauge rows moved to the end (for ``_lin_solve``)."""
    A = np.hstack([J, Jw[:, None]])
    if k:
        return np.vstack([A[:m], row[None, :], A[m:]])
    return np.vstack([A, row[None, :]])


def _rhs(R: np.ndarray, g: float, m: int, k: int) -> np.ndarray:
    """The right-hand side [R; g] in the row order of :func:`_augmented` (gauge rows last)."""
    if k:
        return np.concatenate([R[:m], [g], R[m:]])
    return np.concatenate([R, [g]])


class BorderedLU:
    """LU factors of the square bordered form of ``[[J, Jw]; row]`` (see :func:`hb._lin_solve`).

    Parameters
    ----------
    J : ndarray (m + k, m)
        dR/dx, the k gauge rows last.
    Jw : ndarray (m + k,)
        dR/dw (of the continuation variable).
    row : ndarray (m + 1,)
        The border row.
    m, k : int
        Coefficients and gauge equations.

    ``ok`` is False when the matrix is singular (the factors are then unusable).
    """

    def __init__(self, J: np.ndarray, Jw: np.ndarray, row: np.ndarray, m: int, k: int):
        A = _augmented(J, Jw, row, m, k)
        c = m + 1
        if k:
            S = np.zeros((c + k, c + k))
            S[:, :c] = A
            S[:m, c:] = A[-k:, :m].T
        else:
            S = A
        self.m, self.k, self.c = m, k, c
        self.row = np.array(row, dtype=float)
        self._sm: tuple[np.ndarray, np.ndarray, np.ndarray, float] | None = None
        self.ok = bool(np.all(np.isfinite(S)))
        if self.ok:
            self.lu = sla.lu_factor(S, check_finite=False)
            d = np.abs(np.diag(self.lu[0]))
            self.ok = bool(d.min() > 1e-14 * max(d.max(), 1e-300))

    def solve(self, b: np.ndarray, row: np.ndarray | None = None) -> np.ndarray:
        """Solution (m + 1,) of ``[[J, Jw]; row] z = b`` (b in the order of :func:`_rhs`).

        ``row`` other than the factorised one is applied as a rank-one change of the border row
        (Sherman-Morrison; its two vectors are cached for the last ``row``).
        """
        bb = np.zeros(self.c + self.k)
        bb[: b.size] = b
        y = sla.lu_solve(self.lu, bb, check_finite=False)
        if row is None or np.array_equal(row, self.row):
            return y[: self.c]
        sm = self._sm
        if sm is None or not np.array_equal(sm[0], row):
            u = np.zeros(self.c + self.k)
            u[: self.c] = row - self.row
            e = np.zeros(self.c + self.k)
            e[self.m] = 1.0
            v = sla.lu_solve(self.lu, e, check_finite=False)
            sm = self._sm = (np.array(row, dtype=float), u, v, 1.0 + float(u @ v))
        _, u, v, den = sm
        return (y - v * (float(u @ y) / den))[: self.c]

    def tangent(self, t_prev: np.ndarray) -> np.ndarray:
        """Unit null vector of [J, Jw] oriented along ``t_prev`` (the factorised row), or ``t_prev``
        itself if the solve fails (the rule of ``continuation._tangent``)."""
        e = np.zeros(self.m + self.k + 1)
        e[self.m] = 1.0
        return oriented_unit(self.solve(e), t_prev)


def oriented_unit(t: np.ndarray, t_prev: np.ndarray) -> np.ndarray:
    """``t`` normalised and turned to point along ``t_prev``; ``t_prev`` itself if ``t`` is zero or not finite
    (a tangent solve that failed)."""
    nt = np.linalg.norm(t)
    if not np.isfinite(nt) or nt == 0:
        return t_prev.copy()
    t = t / nt
    return -t if t @ t_prev < 0 else t


def chord_correct(prob, lu: BorderedLU, z0: np.ndarray, a: np.ndarray, c: float, tol: float, valid,
                  max_iter: int = CHORD_MAX_ITER):
    """Chord iteration for ``R(x, w) = 0``, ``a . z = c`` from ``z0`` with the factors ``lu``.

    Parameters
    ----------
    prob : HBProblem
        Gives ``residual(x, w)``, ``residual_scale(w)``, ``m``, ``k_gauge``.
    lu : BorderedLU
    z0 : ndarray (m + 1,)
        Start (x, w).
    a, c : ndarray (m + 1,), float
        The constraint.
    tol : float
        Residual tolerance relative to ``residual_scale``.
    valid : callable
        Admissible values of the continuation variable.

    Returns
    -------
    converged : bool
    z : ndarray (m + 1,)
    iterations : int
        Chord steps taken.
    residual_norm : float
    """
    m, k = prob.m, prob.k_gauge
    z = np.array(z0, dtype=float)
    rn_prev = np.inf
    for it in range(max_iter + 1):
        w = float(z[-1])
        if not (np.isfinite(w) and valid(w)):
            return False, z, it, np.inf
        R = prob.residual(z[:-1], w)
        rn = float(np.linalg.norm(R))
        g = float(a @ z - c)
        if not np.isfinite(rn):
            return False, z, it, rn
        if rn <= tol * prob.residual_scale(w) and abs(g) <= 1e-12 * (1.0 + abs(c)):
            return True, z, it, rn
        if rn > CHORD_RATE * rn_prev or it == max_iter:
            return False, z, it, rn
        dz = lu.solve(_rhs(R, g, m, k), a)
        if not np.all(np.isfinite(dz)):
            return False, z, it, rn
        z = z - dz
        rn_prev = rn
    return False, z, max_iter, rn
