"""Harmonic balance with alternating frequency-time (AFT) evaluation of non-smooth forces.

The system is a forced second-order ODE, periodic in the excitation phase ``psi = w t``::

    M q'' + C q' + K q + f_nl(psi, q, q'; w) = f_ext(psi; w),        q in R^n

(see :class:`SecondOrderSystem`). A periodic solution of period ``2 pi nu / w`` (``nu = 1``:
period-1, ``nu = 2``: period-2 branches) is sought as the truncated Fourier series in
``theta = psi / nu``::

    q(psi) = c0 + sum_{k=1}^{H} [a_k cos(k psi/nu) + b_k sin(k psi/nu)].

**Unknowns.** The coefficients are stacked harmonic-major: the (2H+1, n) array
``Q = [c0; a1; b1; a2; b2; ...]`` (one row per coefficient, one column per DOF) flattened row by
row into ``x`` of length ``n (2H+1)``; ``x[g*n + i]`` is coefficient ``g`` of DOF ``i``.

**Residual (AFT).** The linear part is evaluated in the frequency domain: harmonic ``k`` with
``W = k w / nu`` gives ``(K - W^2 M) a_k + W C b_k`` and ``(K - W^2 M) b_k - W C a_k``. The
nonlinear and external forces are evaluated in time on ``N`` equally spaced phases
``psi_j = 2 pi nu j / N`` (``N >= 4H+1``, default ``8H``) from ``q = E Q`` and
``q' = (w/nu) E D Q`` (E the (N, 2H+1) Fourier basis, D the derivative in coefficient space),
and projected back with the discrete Fourier projector ``P = (2/N) E^T`` (first row halved), so
``P E = I``. The Galerkin residual is ``R = L(w) x + vec(P (f_nl - f_ext)^T)``.

**Jacobian.** Analytic, from the time-domain jacobians of ``f_nl``::

    dR/dx = L(w) + sum_j P[:, j] (dfdq_j E[j, :] + (w/nu) dfdv_j (E D)[j, :])

(assembled from the discrete Fourier coefficients up to 2H of the nonzero entries of dfdq and dfdv by
the product-to-sum identities, see ``HBProblem._galerkin``; L(w) is added block by block), and
``dR/dw`` analytically for the linear part and the
velocity dependence, plus a central finite difference for any explicit ``w`` dependence of
``f_nl`` and ``f_ext`` (skipped when ``system.w_explicit`` is False).

**Gauge.** When K has null directions (rigid-body modes, e.g. the free rotation of the 24-DOF
gear model), ``system.gauge`` (n, k) lists them. The constant harmonic along them is then
undetermined; it is pinned by the k extra equations ``G^T c0 = 0`` appended to the residual.
The ``n(2H+1) + k`` equations in ``n(2H+1)`` unknowns are consistent when f_nl is invariant along
the rigid modes and the mean load along them balances (the k projections ``G^T`` of the
constant-harmonic equations are then identically satisfied). Each Newton (and continuation) step
solves the overdetermined linear system exactly as a square bordered system with k Lagrange
multipliers along the gauge directions in the residual rows (one LU; see ``_lin_solve``), whose
solution is the exact one with zero multipliers when the system is consistent. If the mean load
does not balance, the residual cannot vanish and the solver reports non-convergence.

**Samples.** The default ``N = 8H`` is enough for polynomial forces (no aliasing into the
retained harmonics needs ``N >= (d+1)H + 1`` for degree d). For non-smooth forces the AFT
quadrature of a kink converges only like ``1/N^2`` and the discrete residual is piecewise
smooth; use ``N`` of several hundred (e.g. 512 for H = 9) and check with
:func:`convergence_in_harmonics`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from .blas_threads import single_blas_thread
from .galerkin import galerkin_weights
from .scalar_oscillator import ScalarLaw

__all__ = [
    "SecondOrderSystem",
    "duffing_system",
    "dead_zone_system",
    "HBProblem",
    "HBSolution",
    "solve_hb",
    "ConvergenceTable",
    "convergence_in_harmonics",
    "fourier_extrema",
]


# ----------------------------------------------------------------------------------------------
# the system
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class SecondOrderSystem:
    """``M q'' + C q' + K q + f_nl(psi, q, q'; w) = f_ext(psi; w)``, n DOFs, periodic in ``psi = w t``.

    Parameters
    ----------
    M, C, K : array_like (n, n)
        Mass, damping and stiffness matrices (M invertible).
    nonlinear : callable
        ``nonlinear(psi (N,), q (n, N), v (n, N), w) -> (n, N)``, vectorised over the N samples;
        ``v = dq/dt``.
    jacobian : callable
        ``jacobian(psi, q, v, w) -> (dfdq (N, n, n), dfdv (N, n, n))`` with
        ``dfdq[j, i, l] = d f_i / d q_l`` at sample j.
    forcing : callable
        ``forcing(psi (N,), w) -> (n, N)``.
    gauge : array_like (n, k) or (n,), optional
        Null directions of K (rigid-body modes) whose constant harmonic is pinned to zero by
        extra equations. f_nl must be invariant along them (internal forces), and the mean load
        along them must balance, for a periodic solution to exist.
    name : str
    q_static : array_like (n,), optional
        A static state used as the constant harmonic of the default initial guess (e.g. the
        static equilibrium under the mean load). Needed when f_nl is flat at q = 0 (dead zone).
    w_explicit : bool
        f_nl or f_ext depend on w explicitly (not only through v). If False, dR/dw skips the
        finite difference of those two functions.
    batch_w : bool
        The three callables accept ``w`` as an array (N,) aligned with the samples (broadcasting
        along the last axis). Floquet analysis of a whole branch then runs in one vectorised
        integration instead of one per point.
    scalar_law : ScalarLaw, optional
        The same one-DOF system (M = 1) as the coefficients of the package's compiled scalar law
        (:mod:`herringbone.resonance.scalar_oscillator`): Floquet analysis and shooting then integrate
        the orbits and their monodromy in compiled code, all points of a branch at once. The callables
        must describe the same system (they are used by the harmonic balance).
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    nonlinear: Callable
    jacobian: Callable
    forcing: Callable
    gauge: np.ndarray | None = None
    name: str = ""
    q_static: np.ndarray | None = None
    w_explicit: bool = True
    batch_w: bool = False
    scalar_law: ScalarLaw | None = None

    def __post_init__(self):
        M = np.atleast_2d(np.asarray(self.M, dtype=float))
        n = M.shape[0]
        C = np.atleast_2d(np.asarray(self.C, dtype=float))
        K = np.atleast_2d(np.asarray(self.K, dtype=float))
        for name, A in (("M", M), ("C", C), ("K", K)):
            if A.shape != (n, n):
                raise ValueError(f"{name} must have shape ({n}, {n}); got {A.shape}")
            if not np.all(np.isfinite(A)):
                raise ValueError(f"{name} has non-finite entries")
        if abs(np.linalg.det(M)) == 0.0 or np.linalg.cond(M) > 1e14:
            raise ValueError("M must be invertible")
        object.__setattr__(self, "M", M)
        object.__setattr__(self, "C", C)
        object.__setattr__(self, "K", K)
        if self.gauge is not None:
            G = np.asarray(self.gauge, dtype=float)
            if G.ndim == 1:
                G = G[:, None]
            if G.ndim != 2 or G.shape[0] != n or G.shape[1] < 1 or G.shape[1] >= n + 1:
                raise ValueError(f"gauge must have shape ({n}, k); got {G.shape}")
            if np.linalg.matrix_rank(G) != G.shape[1]:
                raise ValueError("gauge columns must be linearly independent")
            object.__setattr__(self, "gauge", G)
        if self.q_static is not None:
            qs = np.asarray(self.q_static, dtype=float).reshape(-1)
            if qs.shape != (n,):
                raise ValueError(f"q_static must have shape ({n},); got {qs.shape}")
            object.__setattr__(self, "q_static", qs)
        if self.scalar_law is not None and (n != 1 or M[0, 0] != 1.0):
            raise ValueError(f"scalar_law describes one DOF of unit mass; got M = {M.tolist()}")

    @property
    def n(self) -> int:
        """Number of DOFs."""
        return self.M.shape[0]

    @property
    def gauge_basis(self) -> np.ndarray | None:
        """Orthonormal basis (n, k) of the gauge directions, or None."""
        if self.gauge is None:
            return None
        Qg, _ = np.linalg.qr(self.gauge)
        return Qg

    @property
    def n_gauge(self) -> int:
        return 0 if self.gauge is None else self.gauge.shape[1]


def duffing_system(delta: float, alpha: float, beta: float, gamma: float) -> SecondOrderSystem:
    """``x'' + delta x' + alpha x + beta x^3 = gamma cos(psi)``."""
    delta, alpha, beta, gamma = (float(v) for v in (delta, alpha, beta, gamma))

    def nonlinear(psi, q, v, w):
        return beta * q**3

    def jacobian(psi, q, v, w):
        N = q.shape[1]
        dq = (3.0 * beta * q[0] ** 2).reshape(N, 1, 1)
        return dq, np.zeros((N, 1, 1))

    def forcing(psi, w):
        return gamma * np.cos(np.asarray(psi, dtype=float))[None, :]

    return SecondOrderSystem(
        M=[[1.0]], C=[[delta]], K=[[alpha]], nonlinear=nonlinear, jacobian=jacobian, forcing=forcing,
        name=f"duffing(delta={delta:g}, alpha={alpha:g}, beta={beta:g}, gamma={gamma:g})",
        w_explicit=False, batch_w=True, scalar_law=ScalarLaw(c=delta, k=alpha, a3=beta, f=gamma),
    )


def dead_zone_system(xi: float, p: float, f0: float, f: float, kappa: float = 0.0,
                     backlash: float = 1.0) -> SecondOrderSystem:
    """The reduced torsional gear model (docs/model.md §8)::

        x'' + 2 xi p x' + p (1 + kappa cos psi) g(x) = f0 + f cos psi,

    with the dead zone ``g(x) = x - b`` for ``x > b``, 0 for ``|x| <= b``, ``x + b`` for
    ``x < -b`` (``b = backlash``). ``q_static`` is the static contact equilibrium
    ``sign(f0) (b + |f0| / p)`` (0 if ``f0 = 0``).
    """
    xi, p, f0, f, kappa, b = (float(v) for v in (xi, p, f0, f, kappa, backlash))
    if b < 0:
        raise ValueError(f"backlash must be >= 0; got {b}")
    if p <= 0:
        raise ValueError(f"p must be > 0; got {p}")

    def nonlinear(psi, q, v, w):
        x = q[0]
        g = x - np.clip(x, -b, b)
        return (p * (1.0 + kappa * np.cos(psi)) * g)[None, :]

    def jacobian(psi, q, v, w):
        x = q[0]
        N = x.shape[0]
        dq = (p * (1.0 + kappa * np.cos(psi)) * (np.abs(x) > b)).reshape(N, 1, 1)
        return dq, np.zeros((N, 1, 1))

    def forcing(psi, w):
        return (f0 + f * np.cos(np.asarray(psi, dtype=float)))[None, :]

    qs = 0.0 if f0 == 0 else math.copysign(b + abs(f0) / p, f0)
    return SecondOrderSystem(
        M=[[1.0]], C=[[2.0 * xi * p]], K=[[0.0]], nonlinear=nonlinear, jacobian=jacobian, forcing=forcing,
        name=f"dead_zone(xi={xi:g}, p={p:g}, f0={f0:g}, f={f:g}, kappa={kappa:g}, b={b:g})",
        q_static=np.array([qs]), w_explicit=False, batch_w=True,
        scalar_law=ScalarLaw(c=2.0 * xi * p, kappa=kappa, a_dz=p, b=b, f0=f0, f=f),
    )


# ----------------------------------------------------------------------------------------------
# Fourier helpers
# ----------------------------------------------------------------------------------------------


def fourier_basis(theta: np.ndarray, H: int) -> np.ndarray:
    """E (len(theta), 2H+1): columns 1, cos(theta), sin(theta), cos(2 theta), ..."""
    theta = np.asarray(theta, dtype=float)
    E = np.empty((theta.size, 2 * H + 1))
    E[:, 0] = 1.0
    if H:
        kt = np.outer(theta, np.arange(1, H + 1))
        E[:, 1::2] = np.cos(kt)
        E[:, 2::2] = np.sin(kt)
    return E


def derivative_matrix(H: int) -> np.ndarray:
    """D (2H+1, 2H+1) with coefficients of dq/dtheta = D @ coefficients of q."""
    G = 2 * H + 1
    D = np.zeros((G, G))
    for k in range(1, H + 1):
        D[2 * k - 1, 2 * k] = k
        D[2 * k, 2 * k - 1] = -k
    return D


def fourier_extrema(Qd: np.ndarray, n_grid: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Maximum and minimum over theta of the real series with coefficients ``Qd (..., 2H+1)``.

    A grid search followed by Newton's method on the derivative (exact to round-off for a smooth
    extremum; never worse than the grid value).
    """
    Qd = np.asarray(Qd, dtype=float)
    G = Qd.shape[-1]
    H = (G - 1) // 2
    if H == 0:
        return Qd[..., 0].copy(), Qd[..., 0].copy()
    ns = n_grid or max(256, 16 * G)
    th = 2 * np.pi * np.arange(ns) / ns
    k = np.arange(1, H + 1, dtype=float)
    a = Qd[..., 1::2]
    b = Qd[..., 2::2]
    vals = Qd[..., :1] + a @ np.cos(np.outer(k, th)) + b @ np.sin(np.outer(k, th))
    dth = 2 * np.pi / ns
    out = []
    for sign in (1.0, -1.0):
        idx = np.argmax(sign * vals, axis=-1)
        grid_best = np.take_along_axis(vals, idx[..., None], axis=-1)[..., 0]
        t0 = th[idx]
        t = t0.copy()
        for _ in range(8):
            kt = t[..., None] * k
            ck, sk = np.cos(kt), np.sin(kt)
            d1 = np.sum(k * (b * ck - a * sk), axis=-1)
            d2 = np.sum(-(k**2) * (a * ck + b * sk), axis=-1)
            ok = sign * d2 < 0
            with np.errstate(divide="ignore", invalid="ignore"):
                dt = np.where(ok, -d1 / np.where(ok, d2, 1.0), 0.0)
            t = np.clip(t + np.clip(dt, -dth, dth), t0 - dth, t0 + dth)
        kt = t[..., None] * k
        fv = Qd[..., 0] + np.sum(a * np.cos(kt) + b * np.sin(kt), axis=-1)
        out.append(sign * np.maximum(sign * fv, sign * grid_best))
    return out[0], out[1]


def _resize_coeffs(x: np.ndarray, n: int, H_from: int, H_to: int, factor: int = 1) -> np.ndarray:
    """Coefficient vector of order H_from mapped to order H_to; source harmonic k goes to k*factor."""
    Qf = np.asarray(x, dtype=float).reshape(2 * H_from + 1, n)
    Qt = np.zeros((2 * H_to + 1, n))
    Qt[0] = Qf[0]
    for k in range(1, H_from + 1):
        kt = k * factor
        if kt > H_to:
            break
        Qt[2 * kt - 1] = Qf[2 * k - 1]
        Qt[2 * kt] = Qf[2 * k]
    return Qt.reshape(-1)


def _lin_solve(A: np.ndarray, b: np.ndarray, k: int = 0, m: int = 0) -> np.ndarray:
    """Solve ``A x = b``.

    ``k = 0``: A square, LU (least squares as the fallback for a singular A).

    ``k > 0``: A has ``c + k`` rows and ``c`` columns, its last k rows are the gauge equations
    ``[B, 0]`` and its first m rows the HB residual rows (whose columns 0..m-1 are the
    coefficients). The consistent overdetermined system is solved as the square bordered system
    with Lagrange multipliers l along the gauge directions in the residual rows::

        [[A_top, P^T], [B_g, 0]] [x; l] = b,     P^T[:m] = B^T,

    which has the exact solution (x, l = 0) whenever A x = b is consistent, and costs one LU.
    """
    if k == 0 and A.shape[0] == A.shape[1]:
        try:
            x = np.linalg.solve(A, b)
            if np.all(np.isfinite(x)):
                return x
        except np.linalg.LinAlgError:
            pass
    elif k > 0 and A.shape[0] == A.shape[1] + k:
        c = A.shape[1]
        Bg = A[-k:]
        S = np.zeros((c + k, c + k))
        S[:c, :c] = A[:-k]
        S[:m, c:] = Bg[:, :m].T
        S[c:, :c] = Bg
        try:
            x = np.linalg.solve(S, b)[:c]
            if np.all(np.isfinite(x)):
                return x
        except np.linalg.LinAlgError:
            pass
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(b))):
        return np.full(A.shape[1], np.nan)
    x, *_ = sla.lstsq(A, b, lapack_driver="gelsd", check_finite=False)
    return x


def illinois(func, a: float, b: float, ga: float, gb: float, xtol: float, gtol: float = 1e-13,
             max_iter: int = 40):
    """Root of g on [a, b] by the Illinois variant of regula falsi (g(a) = ga, g(b) = gb of opposite sign).

    Used where an evaluation may fail (a corrector or an HB solve that does not converge), so
    ``scipy.optimize.brentq`` does not fit: ``func(x)`` returns ``(g, payload)``, or None on failure.

    Returns
    -------
    x, payload : the last successful evaluation (None, None if there was none)
    status : str
        "converged" (|g| < gtol or the bracket narrower than xtol), "max_iter" or "failed" (an
        evaluation failed; x, payload are then the last successful one).
    evaluations : int
    """
    side, x_ok, p_ok, evals = 0, None, None, 0
    for _ in range(max_iter):
        x = b - gb * (b - a) / (gb - ga) if gb != ga else 0.5 * (a + b)
        if not a < x < b:
            x = 0.5 * (a + b)
        r = func(x)
        evals += 1
        if r is None:
            return x_ok, p_ok, "failed", evals
        g, x_ok, p_ok = float(r[0]), x, r[1]
        if abs(g) < gtol or (b - a) < xtol:
            return x_ok, p_ok, "converged", evals
        if (g > 0) == (ga > 0):
            a, ga = x, g
            if side == -1:
                gb *= 0.5
            side = -1
        else:
            b, gb = x, g
            if side == 1:
                ga *= 0.5
            side = 1
    return x_ok, p_ok, "max_iter", evals


# ----------------------------------------------------------------------------------------------
# the discretised problem
# ----------------------------------------------------------------------------------------------


class HBProblem:
    """The harmonic-balance equations of ``system`` with H harmonics of ``w/nu`` and N time samples.

    ``residual(x, w)`` and ``residual_jacobian(x, w)`` return the extended residual of length
    ``m + k`` (``m = n (2H+1)``, k gauge equations) and its derivatives (``(m+k, m)`` and ``(m+k,)``).
    """

    def __init__(self, system: SecondOrderSystem, H: int, nu: int = 1, N: int | None = None):
        H = int(H)
        nu = int(nu)
        if H < 1:
            raise ValueError(f"H must be >= 1; got {H}")
        if nu < 1:
            raise ValueError(f"nu must be a positive integer; got {nu}")
        N = 8 * H if N is None else int(N)
        if N < 4 * H + 1:
            raise ValueError(f"N = {N} time samples are too few for H = {H}: need N >= 4H+1 = {4 * H + 1}")
        self.system = system
        self.n = n = system.n
        self.H, self.nu, self.N = H, nu, N
        self.G = G = 2 * H + 1
        self.m = n * G
        self.k_gauge = system.n_gauge
        theta = 2 * np.pi * np.arange(N) / N
        self.theta = theta
        self.psi = nu * theta
        self.E = E = fourier_basis(theta, H)
        self.D = D = derivative_matrix(H)
        self.ED = E @ D
        P = (2.0 / N) * E.T
        P[0] *= 0.5
        self.P = P
        # Galerkin weights, rows g*G + h (see _galerkin): P[g, j] E[j, h] = (_w_e @ _f2h)[g*G + h, j]
        self._f2h, self._w_e = galerkin_weights(theta, H, N)
        self._w_ed = (self._w_e.reshape(G, G, -1).transpose(0, 2, 1) @ D).transpose(0, 2, 1).reshape(G * G, -1)
        I_G = np.eye(G)
        self.L0 = np.kron(I_G, system.K)
        self.L1 = np.kron(D, system.C)
        self.L2 = np.kron(D @ D, system.M)
        if self.k_gauge:
            B = np.zeros((self.k_gauge, self.m))
            B[:, :n] = system.gauge_basis.T
            self.B = B
        else:
            self.B = None
        self._fext_cache: tuple[float, np.ndarray] | None = None

    # -- helpers -----------------------------------------------------------------------------
    @property
    def n_eq(self) -> int:
        return self.m + self.k_gauge

    def coeff_matrix(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(x, dtype=float).reshape(self.G, self.n)

    def time_state(self, x: np.ndarray, w: float) -> tuple[np.ndarray, np.ndarray]:
        """q (n, N) and v = dq/dt (n, N) at the AFT samples."""
        Q = self.coeff_matrix(x)
        return (self.E @ Q).T, (w / self.nu) * (self.ED @ Q).T

    def _forcing_coeffs(self, w: float) -> np.ndarray:
        c = self._fext_cache
        if c is not None and c[0] == w:
            return c[1]
        fe = np.asarray(self.system.forcing(self.psi, w), dtype=float).reshape(self.n, self.N)
        Fc = (self.P @ fe.T).reshape(-1)
        self._fext_cache = (w, Fc)
        return Fc

    def residual_scale(self, w: float) -> float:
        """Reference magnitude for the convergence test: max(1, |forcing coefficients|)."""
        return max(1.0, float(np.linalg.norm(self._forcing_coeffs(w))))

    def linear_matrix(self, w: float) -> np.ndarray:
        r = w / self.nu
        return r * r * self.L2 + r * self.L1 + self.L0

    def _linear_apply(self, x: np.ndarray, r: float) -> np.ndarray:
        """``L(w) x`` (m,) for r = w/nu, in coefficient form: Q K^T + r D Q C^T + r^2 D^2 Q M^T."""
        sys, Q = self.system, self.coeff_matrix(x)
        DQ = self.D @ Q
        return (Q @ sys.K.T + r * (DQ @ sys.C.T) + (r * r) * ((self.D @ DQ) @ sys.M.T)).reshape(-1)

    def _add_linear(self, J4: np.ndarray, r: float) -> None:
        """Add L(w) (r = w/nu) to ``J4`` (G, n, G, n) in place: the blocks K - (r k)^2 M of harmonic k
        on the diagonal, +-r k C coupling a_k and b_k (the nonzero blocks of the Kronecker sums)."""
        sys, H = self.system, self.H
        g = np.arange(self.G)
        k = (g + 1) // 2
        J4[g, :, g, :] += sys.K[None] - ((r * k) ** 2)[:, None, None] * sys.M[None]
        if H:
            a, b = np.arange(1, 2 * H, 2), np.arange(2, 2 * H + 1, 2)
            rkC = (r * np.arange(1, H + 1))[:, None, None] * sys.C[None]
            J4[a, :, b, :] += rkC
            J4[b, :, a, :] -= rkC

    # -- residual ----------------------------------------------------------------------------
    def residual(self, x: np.ndarray, w: float) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        q, v = self.time_state(x, w)
        fnl = np.asarray(self.system.nonlinear(self.psi, q, v, w), dtype=float).reshape(self.n, self.N)
        R = self._linear_apply(x, w / self.nu) + (self.P @ fnl.T).reshape(-1) - self._forcing_coeffs(w)
        if self.B is not None:
            R = np.concatenate([R, self.B @ x])
        return R

    def residual_jacobian(self, x: np.ndarray, w: float, want_w: bool = True):
        """Residual (m+k,), dR/dx (m+k, m) and dR/dw (m+k,) (None unless ``want_w``)."""
        x = np.asarray(x, dtype=float)
        n, N, G, m, nu = self.n, self.N, self.G, self.m, self.nu
        sys = self.system
        r = w / nu
        Q = self.coeff_matrix(x)
        q = (self.E @ Q).T
        vdw = (self.ED @ Q).T / nu          # dq/dt divided by w
        v = w * vdw
        fnl = np.asarray(sys.nonlinear(self.psi, q, v, w), dtype=float).reshape(n, N)
        R = self._linear_apply(x, r) + (self.P @ fnl.T).reshape(-1) - self._forcing_coeffs(w)
        dq, dv = sys.jacobian(self.psi, q, v, w)
        dq = np.asarray(dq, dtype=float).reshape(N, n * n)
        dv = np.asarray(dv, dtype=float).reshape(N, n * n)
        has_v = bool(np.any(dv))
        J4 = self._galerkin(dq, r * dv if has_v else None).reshape(G, n, G, n)
        self._add_linear(J4, r)
        J = J4.reshape(m, m)
        Jw = None
        if want_w:
            DQ = self.D @ Q
            Jw = ((2.0 * w / nu**2) * ((self.D @ DQ) @ sys.M.T) + (1.0 / nu) * (DQ @ sys.C.T)).reshape(-1)
            if has_v:
                tv = np.einsum("jil,lj->ji", dv.reshape(N, n, n), vdw)
                Jw = Jw + (self.P @ tv).reshape(-1)
            if sys.w_explicit:
                h = 1e-6 * max(1.0, abs(w))
                fp = np.asarray(sys.nonlinear(self.psi, q, v, w + h), dtype=float).reshape(n, N) - \
                    np.asarray(sys.forcing(self.psi, w + h), dtype=float).reshape(n, N)
                fm = np.asarray(sys.nonlinear(self.psi, q, v, w - h), dtype=float).reshape(n, N) - \
                    np.asarray(sys.forcing(self.psi, w - h), dtype=float).reshape(n, N)
                Jw = Jw + (self.P @ ((fp - fm) / (2 * h)).T).reshape(-1)
        if self.B is not None:
            R = np.concatenate([R, self.B @ x])
            J = np.vstack([J, self.B])
            if Jw is not None:
                Jw = np.concatenate([Jw, np.zeros(self.k_gauge)])
        return R, J, Jw

    def _galerkin(self, dq: np.ndarray, dv: np.ndarray | None) -> np.ndarray:
        """(m, m) matrix sum_j P[:, j] (dq_j E[j, :] + dv_j (E D)[j, :]) in the (g, i), (h, l) layout.

        dq, dv: (N, n*n) time-domain jacobians (dv already multiplied by w/nu, or None).

        Block (g, h) of the result is ``sum_j P[g, j] E[j, h] dq_j``. With the product-to-sum
        identities (cos k th cos l th = (cos (k-l) th + cos (k+l) th)/2, ...) the weights
        ``P[g, j] E[j, h]`` are a fixed combination ``_w_e`` (G^2, 2(2H+1)) of the rows
        cos(k theta_j), sin(k theta_j), k = 0..2H (``_f2h``): the sums are the discrete Fourier
        coefficients up to 2H of the entries (i, l) of dq that are nonzero at some sample (the
        element families couple few DOF pairs), combined and scattered into the (G, n, G, n) array.
        The dq' part uses ``_w_ed``, the same weights times D (the derivative of E's columns).
        """
        n, G, m = self.n, self.G, self.m
        if n == 1:
            J = (self.P * dq[:, 0]) @ self.E
            if dv is not None:
                J = J + (self.P * dv[:, 0]) @ self.ED
            return J
        used = np.any(dq != 0.0, axis=0)
        if dv is not None:
            used |= np.any(dv != 0.0, axis=0)
        nz = np.flatnonzero(used)
        # the products by scipy's BLAS, as the LU factorisations of the continuation (scipy.linalg): with
        # NumPy's BLAS too, two OpenBLAS thread pools alternate and, on a loaded machine, wait for each other
        gemm = sla.blas.dgemm
        T = gemm(1.0, self._w_e, gemm(1.0, self._f2h, dq[:, nz]))       # (G*G, nnz)
        if dv is not None:
            T = gemm(1.0, self._w_ed, gemm(1.0, self._f2h, dv[:, nz]), 1.0, T)
        J = np.zeros((G, n, G, n))
        J[:, nz // n, :, nz % n] = T.reshape(G, G, nz.size).transpose(2, 0, 1)
        return J.reshape(m, m)

    def velocity_galerkin(self, x: np.ndarray, w: float) -> np.ndarray:
        """Galerkin matrix (m, m) of ``dfdv`` along the solution (used by Hill's method)."""
        n, N = self.n, self.N
        q, v = self.time_state(x, w)
        _, dv = self.system.jacobian(self.psi, q, v, w)
        dv = np.asarray(dv, dtype=float).reshape(N, n * n)
        return self._galerkin(dv, None)

    # -- initial guesses -----------------------------------------------------------------------
    def initial_guess(self, x0=None) -> np.ndarray:
        """Coefficient vector from None (q_static, no harmonics), an HBSolution, or an array.

        An HBSolution of another order H (or of a divisor of nu) is resampled; an array of
        length n(2H'+1) for another H' is padded or truncated.
        """
        n = self.n
        if x0 is None:
            x = np.zeros(self.m)
            if self.system.q_static is not None:
                x[:n] = self.system.q_static
            return x
        if isinstance(x0, HBSolution):
            if self.nu % x0.nu:
                raise ValueError(f"cannot seed a nu={self.nu} problem with a nu={x0.nu} solution")
            return _resize_coeffs(x0.coeffs, n, x0.H, self.H, self.nu // x0.nu)
        x = np.asarray(x0, dtype=float).reshape(-1)
        if x.size == self.m:
            return x.copy()
        if x.size % n == 0 and (x.size // n) % 2 == 1:
            return _resize_coeffs(x, n, (x.size // n - 1) // 2, self.H)
        raise ValueError(f"x0 has length {x.size}; expected n(2H+1) = {self.m}")


# ----------------------------------------------------------------------------------------------
# solutions
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class HBSolution:
    """A harmonic-balance solution.

    Attributes
    ----------
    coeffs : ndarray (n (2H+1),)
        Stacked coefficients (see the module docstring; ``coeff_matrix`` gives the (2H+1, n) view).
    w : float
        Excitation frequency.
    H, nu, N : int
        Harmonics, period multiple, AFT samples.
    residual_norm : float
        2-norm of the final (extended) residual.
    iterations : int
    success : bool
    message : str
    """

    coeffs: np.ndarray
    w: float
    H: int
    residual_norm: float
    iterations: int
    success: bool
    message: str
    nu: int = 1
    N: int = 0
    system: SecondOrderSystem | None = field(default=None, repr=False, compare=False)

    @property
    def n(self) -> int:
        return self.coeffs.size // (2 * self.H + 1)

    @property
    def period(self) -> float:
        """Period in time, 2 pi nu / w."""
        return 2 * np.pi * self.nu / self.w

    def coeff_matrix(self) -> np.ndarray:
        """(2H+1, n): rows c0, a1, b1, a2, b2, ..."""
        return self.coeffs.reshape(2 * self.H + 1, self.n)

    def state(self, psi) -> tuple[np.ndarray, np.ndarray]:
        """q (n, len(psi)) and v = dq/dt (n, len(psi)) at excitation phases psi."""
        psi = np.atleast_1d(np.asarray(psi, dtype=float))
        E = fourier_basis(psi / self.nu, self.H)
        Q = self.coeff_matrix()
        return (E @ Q).T, (self.w / self.nu) * (E @ derivative_matrix(self.H) @ Q).T

    def time_series(self, n_points: int = 256) -> tuple[np.ndarray, np.ndarray]:
        """psi (n_points,) over one period [0, 2 pi nu) and q (n, n_points)."""
        psi = 2 * np.pi * self.nu * np.arange(n_points) / n_points
        return psi, self.state(psi)[0]

    def extrema(self, dof: int = 0) -> tuple[float, float]:
        mx, mn = fourier_extrema(self.coeff_matrix()[:, dof])
        return float(mx), float(mn)

    def amplitude(self, dof: int = 0) -> float:
        """(max - min) / 2 of q_dof over a period (grid search refined by Newton)."""
        mx, mn = self.extrema(dof)
        return 0.5 * (mx - mn)

    def mean(self, dof: int = 0) -> float:
        return float(self.coeff_matrix()[0, dof])

    def harmonic_amplitudes(self, dof: int = 0) -> np.ndarray:
        """(H+1,): |c0| and sqrt(a_k^2 + b_k^2) for k = 1..H (harmonics of w/nu)."""
        Q = self.coeff_matrix()[:, dof]
        return np.concatenate([[abs(Q[0])], np.hypot(Q[1::2], Q[2::2])])


def _newton(prob: HBProblem, x: np.ndarray, w: float, tol: float, max_iter: int):
    """Newton's method with a backtracking (Armijo) line search at fixed w."""
    scale = prob.residual_scale(w)
    R = prob.residual(x, w)
    rn = float(np.linalg.norm(R))
    if not np.isfinite(rn):
        return x, rn, 0, False, "the residual of the initial guess is not finite"
    for it in range(1, max_iter + 1):
        if rn <= tol * scale:
            return x, rn, it - 1, True, f"converged in {it - 1} iterations"
        _, J, _ = prob.residual_jacobian(x, w, want_w=False)
        dx = _lin_solve(J, -R, prob.k_gauge, prob.m)
        if not np.all(np.isfinite(dx)):
            return x, rn, it, False, "the Newton step is not finite (singular Jacobian)"
        lam = 1.0
        while True:
            xt = x + lam * dx
            Rt = prob.residual(xt, w)
            rt = float(np.linalg.norm(Rt))
            if np.isfinite(rt) and rt <= (1.0 - 1e-4 * lam) * rn:
                break
            lam *= 0.5
            if lam < 1.0 / 1024:
                break
        if not (np.isfinite(rt) and rt < rn):
            # no decrease: accept if the residual is at its round-off level
            roundoff = 1e3 * np.finfo(float).eps * (np.abs(J).max() * np.abs(x).max() + scale)
            small = np.linalg.norm(dx) <= 1e-12 * (1.0 + np.linalg.norm(x)) or rn <= roundoff
            if small and rn <= math.sqrt(tol) * scale:
                return x, rn, it, True, f"converged to round-off ({rn:.2e}) in {it} iterations"
            return x, rn, it, False, (f"the line search found no decrease of the residual ({rn:.3e}) at "
                                      f"iteration {it}; try another initial guess x0")
        x, R, rn = xt, Rt, rt
        if np.linalg.norm(lam * dx) <= 1e-14 * (1.0 + np.linalg.norm(x)) and rn <= math.sqrt(tol) * scale:
            return x, rn, it, True, f"converged to round-off ({rn:.2e}) in {it} iterations"
    if rn <= tol * scale:
        return x, rn, max_iter, True, f"converged in {max_iter} iterations"
    return x, rn, max_iter, False, (f"Newton did not converge in {max_iter} iterations (residual {rn:.3e}, "
                                    f"tolerance {tol * scale:.1e})")


@single_blas_thread()
def solve_hb(system: SecondOrderSystem, w: float, H: int, x0=None, nu: int = 1, N: int | None = None,
             tol: float = 1e-10, max_iter: int = 50, problem: HBProblem | None = None) -> HBSolution:
    """Periodic solution of ``system`` at frequency ``w`` with H harmonics of ``w/nu``.

    Newton's method with a backtracking line search on the AFT residual. Convergence: 2-norm of
    the residual <= ``tol * max(1, |forcing coefficients|)``.

    Parameters
    ----------
    x0 : None, HBSolution or array
        Initial guess (see :meth:`HBProblem.initial_guess`); None starts from ``system.q_static``
        (or zero) without harmonics.
    N : int, optional
        AFT time samples, >= 4H+1 (default 8H). Non-smooth forces need more for accuracy.
    problem : HBProblem, optional
        A prebuilt problem (same system, H, nu, N) to reuse.
    """
    w = float(w)
    prob = problem if problem is not None else HBProblem(system, H, nu, N)
    x = prob.initial_guess(x0)
    x, rn, it, ok, msg = _newton(prob, x, w, tol, max_iter)
    return HBSolution(coeffs=x, w=w, H=prob.H, residual_norm=rn, iterations=it, success=ok, message=msg,
                      nu=prob.nu, N=prob.N, system=system)


# ----------------------------------------------------------------------------------------------
# convergence in the number of harmonics
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ConvergenceTable:
    """Amplitude against the number of harmonics at one frequency.

    ``rows`` holds one dict per H: H, N, amplitude (n,), relative_change (n,) (|A_H - A_prev| / |A_H|,
    NaN for the first row), residual_norm, iterations, success. ``solutions`` the HBSolutions.
    """

    w: float
    rows: list
    solutions: list = field(repr=False)

    @property
    def H(self) -> np.ndarray:
        return np.array([r["H"] for r in self.rows])

    @property
    def amplitudes(self) -> np.ndarray:
        return np.array([r["amplitude"] for r in self.rows])

    @property
    def relative_change(self) -> np.ndarray:
        return np.array([r["relative_change"] for r in self.rows])

    def __str__(self) -> str:
        lines = [f"harmonic convergence at w = {self.w:.6g}",
                 f"{'H':>4} {'N':>6} {'amplitude(dof 0)':>18} {'rel. change':>12} {'residual':>10} ok"]
        for r in self.rows:
            ch = r["relative_change"][0]
            chs = "-" if not np.isfinite(ch) else f"{ch:.2e}"
            lines.append(f"{r['H']:>4} {r['N']:>6} {r['amplitude'][0]:>18.10g} {chs:>12} "
                         f"{r['residual_norm']:>10.1e} {'yes' if r['success'] else 'NO'}")
        return "\n".join(lines)


def convergence_in_harmonics(system: SecondOrderSystem, w: float, Hs: Sequence[int] = (1, 3, 5, 7, 9, 11, 13, 15),
                             x0=None, nu: int = 1, N_per_H: int = 8, N_min: int = 0, tol: float = 1e-10,
                             max_iter: int = 50) -> ConvergenceTable:
    """Solve at ``w`` for each H in ``Hs`` (each seeded by the previous one) and tabulate the
    amplitude of every DOF and its relative change per added harmonic(s).

    N = max(N_per_H * H, N_min, 4H+1) samples for each H.
    """
    rows, sols = [], []
    prev_amp = None
    seed = x0
    for H in Hs:
        N = max(N_per_H * int(H), int(N_min), 4 * int(H) + 1)
        sol = solve_hb(system, w, H, x0=seed, nu=nu, N=N, tol=tol, max_iter=max_iter)
        amp = np.array([sol.amplitude(i) for i in range(sol.n)])
        if prev_amp is None:
            ch = np.full(sol.n, np.nan)
        else:
            with np.errstate(divide="ignore", invalid="ignore"):
                ch = np.abs(amp - prev_amp) / np.where(amp != 0, np.abs(amp), 1.0)
        rows.append(dict(H=int(H), N=N, amplitude=amp, relative_change=ch, residual_norm=sol.residual_norm,
                         iterations=sol.iterations, success=sol.success))
        sols.append(sol)
        prev_amp = amp
        if sol.success:
            seed = sol
    return ConvergenceTable(w=float(w), rows=rows, solutions=sols)
