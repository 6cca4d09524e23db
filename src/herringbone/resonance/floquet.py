"""Floquet stability of harmonic-balance solutions (shooting, Hill's method), and bifurcations along a branch.

**Monodromy.** In first-order form ``y = (q, v)`` the system of
:class:`~herringbone.resonance.hb.SecondOrderSystem` reads
``q' = v, v' = M^-1 (f_ext - C v - K q - f_nl)``. The periodic orbit, started from the HB state
at ``psi = 0``, and the fundamental matrix ``Phi`` of the variational equations::

    Phi' = [[0, I], [-M^-1 (K + dfdq), -M^-1 (C + dfdv)]] Phi,   Phi(0) = I,

are integrated together over one period ``T = 2 pi nu / w`` by fixed-step classical RK4 in
NumPy (all 2n columns at once; with ``system.batch_w`` all points of a branch at once too), or,
for a one-DOF system with a ``scalar_law``, by the same RK4 steps in compiled code
(:mod:`herringbone.resonance.scalar_oscillator`).
The multipliers are the eigenvalues of ``Phi(T)``; the solution is stable when all of them
(trivial ones excluded, below) lie inside the unit circle: ``max |mu| < 1 + tol``.

**Orbit correction.** At low harmonic orders the HB state is not on the periodic orbit of the
ODE, and the trajectory started from it is not periodic: its monodromy can be far off (on the
H = 1 Duffing middle branch |mu| = 0.88 where the orbit is unstable). With ``correct=True``
(:func:`floquet_batch`; always along a branch, :func:`branch_stability`) the initial state is
first corrected by shooting, Newton on ``y(T) - y(0) = 0`` with the Jacobian ``Phi - I``, and the
monodromy is that of the corrected orbit. Next to a fold of a low-H branch, where the HB fold
is off the exact one, the correction may land on the exact orbit of the neighbouring branch;
``stability="both"`` flags such points by comparing with Hill's method.

**Trivial multipliers of a gauge (rigid-body) mode.** If ``system.gauge = G`` (n, k), a rigid
displacement ``(q, v) = (G c, 0)`` is carried unchanged over a period (K G = 0 and f_nl is
invariant along G), so ``Phi [G; 0] = [G; 0]``: k multipliers are exactly 1. If moreover the
rigid motion is undamped (``C G = 0``), the rigid velocity ``(0, G c)`` maps to
``(T G c, G c)``, and the span of ``[G; 0], [0; G]`` is invariant with 2k multipliers 1. These
are excluded by deflation, not by picking eigenvalues near 1: with V an orthonormal basis of the
invariant subspace (the displacement directions, plus the velocity directions when the test
``|Phi [0;G] - [T G; G]| <= 1e-6 (1 + T)`` holds) and W an orthonormal basis of its orthogonal
complement, ``Phi`` is block triangular in the basis [V, W], and the remaining multipliers are
the eigenvalues of ``W^T Phi W`` (the map induced on the quotient space). If ``Phi V = V`` fails
(f_nl not invariant along the gauge) the k eigenvalues nearest 1 are removed instead and
``FloquetResult.message`` says so.

**Bifurcations** along a branch are located where the number of multipliers outside the unit
circle changes: a real multiplier through +1 (``fold`` when the tangent's w-component also
changes sign there, ``branch_point`` otherwise), through -1 (``period_doubling``), or a complex
pair (``neimark_sacker``). The crossing is placed by linear interpolation of ``|mu| - 1`` between
the two points, or, with ``refine=True``, by an Illinois (regula falsi) search on ``|mu(w)| - 1``
with the HB solution re-solved at fixed w for each trial frequency (not for folds, which the
continuation refines itself): to round-off instead of O(step^2). Where the kind's multiplier is
missing at one end (a complex pair that collides on the negative axis and sends one multiplier
through -1 within the step), the largest modulus of all is followed instead.

**Hill's method** (:func:`hill_multipliers`) gives the same multipliers from the HB Jacobian by
a quadratic eigenvalue problem; it is cheaper but approximate (the Floquet exponents converge
with H, slowly for non-smooth forces). It is consistent with the HB folds at any H (a multiplier
is exactly 1 where the HB Jacobian is singular). ``branch_stability(method=...)`` offers
"shooting", "hill" and "both" (the two compared point by point).

**Folds** of ``branch.folds`` are confirmed by pairing them with the crossings of +1 that are
their neighbours along the arc (:func:`detect_bifurcations`), independently of the step size.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .hb import HBProblem, HBSolution, SecondOrderSystem
from .scalar_oscillator import variational_flow
from .shooting import STABILITY_TOL, newton_periodic

__all__ = [
    "FloquetResult",
    "monodromy",
    "floquet_multipliers",
    "floquet_analysis",
    "floquet_batch",
    "branch_stability",
    "detect_bifurcations",
    "hill_multipliers",
]


@dataclass(frozen=True)
class FloquetResult:
    """Floquet multipliers of one periodic solution.

    Attributes
    ----------
    multipliers : ndarray complex (2n - excluded,)
        Sorted by decreasing modulus; trivial gauge multipliers excluded.
    all_multipliers : ndarray complex (2n,)
        Eigenvalues of the full monodromy matrix.
    monodromy : ndarray (2n, 2n)
    excluded : int
        Number of trivial multipliers removed (0 without gauge).
    defect : float
        Periodicity defect of the integrated orbit, |y(T) - y(0)| / (1 + |y(0)|): small when the
        HB orbit is accurate (it grows with the instability of the orbit and the HB truncation).
    stable : bool
        max |multipliers| < 1 + tol.
    max_modulus : float
    message : str
    corrected : bool
        The orbit was corrected by shooting before the monodromy was taken (``correct=True`` of
        :func:`floquet_batch` and the Newton iteration converged); False: the monodromy is that
        of the trajectory started from the HB state.
    correction : float
        |y0 - y0_HB| / (1 + |y0_HB|), the distance of the corrected initial state from the HB
        state (0 without correction): an estimate of the HB truncation error.
    initial_state : ndarray (2n,) or None
        (q, v) at psi = 0 of the orbit whose monodromy was taken.
    """

    multipliers: np.ndarray
    all_multipliers: np.ndarray
    monodromy: np.ndarray
    excluded: int
    defect: float
    stable: bool
    max_modulus: float
    message: str = ""
    corrected: bool = False
    correction: float = 0.0
    initial_state: np.ndarray | None = None


def _integrate(system: SecondOrderSystem, w: np.ndarray, y0: np.ndarray, nu: int, steps: int):
    """RK4 over one period of P orbits and their fundamental matrices.

    w (P,), y0 (2n, P). Returns y(T) (2n, P) and Phi(T) (P, 2n, 2n). The callables receive w
    as an array (P,) if ``system.batch_w``, else P must be 1 and they receive a float. A system with a
    ``scalar_law`` is integrated in compiled code (:func:`~herringbone.resonance.scalar_oscillator.variational_flow`,
    the same RK4 steps).
    """
    if system.scalar_law is not None:
        return variational_flow(system.scalar_law, w, y0, nu, steps)
    n = system.n
    P = w.size
    Minv = np.linalg.inv(system.M)
    MK = Minv @ system.K
    MC = Minv @ system.C
    wv = w if system.batch_w else float(w[0])
    h = 2 * np.pi * nu / (w * steps)                      # (P,) time step
    dpsi = 2 * np.pi * nu / steps

    def rhs(psi_s, Y, Phi):
        psi = np.full(P, psi_s)
        q, v = Y[:n], Y[n:]
        fnl = np.asarray(system.nonlinear(psi, q, v, wv), dtype=float).reshape(n, P)
        fe = np.asarray(system.forcing(psi, wv), dtype=float).reshape(n, P)
        acc = Minv @ (fe - fnl) - MC @ v - MK @ q
        dq, dv = system.jacobian(psi, q, v, wv)
        Aq = MK + Minv @ np.asarray(dq, dtype=float).reshape(P, n, n)
        Av = MC + Minv @ np.asarray(dv, dtype=float).reshape(P, n, n)
        Pq, Pv = Phi[:, :n, :], Phi[:, n:, :]
        dPhi = np.concatenate([Pv, -(Aq @ Pq) - (Av @ Pv)], axis=1)
        return np.concatenate([v, acc], axis=0), dPhi

    Y = np.array(y0, dtype=float, copy=True)
    Phi = np.broadcast_to(np.eye(2 * n), (P, 2 * n, 2 * n)).copy()
    hY = h[None, :]
    hP = h[:, None, None]
    for j in range(steps):
        p0 = j * dpsi
        k1, K1 = rhs(p0, Y, Phi)
        k2, K2 = rhs(p0 + 0.5 * dpsi, Y + 0.5 * hY * k1, Phi + 0.5 * hP * K1)
        k3, K3 = rhs(p0 + 0.5 * dpsi, Y + 0.5 * hY * k2, Phi + 0.5 * hP * K2)
        k4, K4 = rhs(p0 + dpsi, Y + hY * k3, Phi + hP * K3)
        Y = Y + (hY / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
        Phi = Phi + (hP / 6.0) * (K1 + 2.0 * (K2 + K3) + K4)
    return Y, Phi


def _batched(system: SecondOrderSystem) -> bool:
    """Whether one integration can take several points of a branch (each with its own w)."""
    return system.batch_w or system.scalar_law is not None


def _initial_state(sol_coeffs: np.ndarray, w: float, H: int, nu: int, n: int) -> np.ndarray:
    Q = np.asarray(sol_coeffs).reshape(2 * H + 1, n)
    q0 = Q[0] + Q[1::2].sum(axis=0)                                     # theta = 0
    k = np.arange(1, H + 1)[:, None]
    v0 = (w / nu) * (k * Q[2::2]).sum(axis=0)
    return np.concatenate([q0, v0])


def _deflate(system: SecondOrderSystem, Phi: np.ndarray, T: float, tol: float = 1e-6):
    """Multipliers with the trivial gauge multipliers removed (see the module docstring)."""
    n = system.n
    all_mu = np.linalg.eigvals(Phi)
    Gb = system.gauge_basis
    if Gb is None:
        return all_mu, all_mu, 0, ""
    k = Gb.shape[1]
    Z = np.zeros_like(Gb)
    Vpos = np.vstack([Gb, Z])
    Vvel = np.vstack([Z, Gb])
    scale = 1.0 + np.linalg.norm(Phi, 2)
    if np.linalg.norm(Phi @ Vpos - Vpos) > tol * scale:
        idx = np.argsort(np.abs(all_mu - 1.0))[k:]
        return all_mu[idx], all_mu, k, ("the gauge directions are not invariant under the monodromy "
                                        "(f_nl not invariant along the gauge?): removed the eigenvalues nearest 1")
    V = Vpos
    msg = "excluded the rigid displacement"
    if np.linalg.norm(Phi @ Vvel - (T * Vpos + Vvel)) <= tol * (1.0 + T) * scale:
        V = np.hstack([Vpos, Vvel])
        msg = "excluded the rigid displacement and (undamped) rigid velocity"
    Qf, _ = np.linalg.qr(V, mode="complete")
    Wc = Qf[:, V.shape[1]:]
    mu = np.linalg.eigvals(Wc.T @ Phi @ Wc)
    return mu, all_mu, V.shape[1], msg


def _result(system, Phi, Y_T, y0, T, tol, defect=None, corrected=False, correction=0.0) -> FloquetResult:
    mu, all_mu, excl, msg = _deflate(system, Phi, T)
    order = np.argsort(-np.abs(mu), kind="stable")
    mu = mu[order]
    mx = float(np.max(np.abs(mu))) if mu.size else 0.0
    if defect is None:
        defect = float(np.linalg.norm(Y_T - y0) / (1.0 + np.linalg.norm(y0)))
    return FloquetResult(multipliers=mu, all_multipliers=all_mu, monodromy=Phi, excluded=excl, defect=defect,
                         stable=bool(mx < 1.0 + tol), max_modulus=mx, message=msg, corrected=corrected,
                         correction=correction, initial_state=np.array(y0, dtype=float))


def _shooting_correct(system, w, y0, YT, Phi, nu, steps, max_iter, rtol):
    """Newton on y(T; y0) - y0 = 0 for the orbits of one batch (w (P,), y0 (2n, P)).

    :func:`~herringbone.resonance.shooting.newton_periodic` (the Newton of every shooting in the
    package) with the flow of :func:`_integrate` (the RK4 of the orbit and its variational
    equations). The Jacobian is Phi - I (least squares, the minimum-norm step, for a gauge system
    where it is singular). Returns (y0, YT, Phi, converged (P,)) with the corrected states where
    Newton converged (|y(T) - y0| <= rtol (1 + |y0|)) and the inputs elsewhere.
    """

    def flow(yc, idx):
        if _batched(system):
            return _integrate(system, w[idx], yc, nu, steps)
        out = [_integrate(system, w[[j]], yc[:, [k]], nu, steps) for k, j in enumerate(idx)]
        return np.concatenate([o[0] for o in out], axis=1), np.concatenate([o[1] for o in out], axis=0)

    y0, YT, Phi, done, _, _ = newton_periodic(flow, y0, YT, Phi, max_iter=max_iter, rtol=rtol)
    return y0, YT, Phi, done


def floquet_batch(system: SecondOrderSystem, w, coefficients, H: int, nu: int = 1, steps: int = 512,
                  tol: float = STABILITY_TOL, chunk: int = 256, correct: bool = False,
                  correct_max_iter: int = 8, correct_tol: float = 1e-10) -> list[FloquetResult]:
    """Floquet analysis of many HB solutions (w (P,), coefficients (P, n(2H+1))).

    One vectorised integration per chunk of points if ``system.batch_w``, else one per point.
    With ``correct`` the initial state of each orbit is first corrected by shooting (Newton on
    ``y(T) - y(0) = 0``, at most ``correct_max_iter`` iterations, converged when
    ``|y(T) - y(0)| <= correct_tol (1 + |y(0)|)``), so that the monodromy is that of the periodic
    orbit of the ODE, not of the trajectory started from the (truncated) HB state: needed for
    low harmonic orders. Where Newton does not converge (e.g. between the HB fold and the
    exact fold, where the orbit does not exist) the uncorrected result is kept and
    ``FloquetResult.corrected`` is False.
    """
    w = np.atleast_1d(np.asarray(w, dtype=float))
    C = np.asarray(coefficients, dtype=float).reshape(w.size, -1)
    n = system.n
    steps = int(steps)
    if steps < 4:
        raise ValueError("steps must be >= 4")
    y0 = np.stack([_initial_state(C[i], w[i], H, nu, n) for i in range(w.size)], axis=1)   # (2n, P)
    out: list[FloquetResult] = []
    size = chunk if _batched(system) else 1
    for s0 in range(0, w.size, size):
        sl = slice(s0, min(s0 + size, w.size))
        YT, Phi = _integrate(system, w[sl], y0[:, sl], nu, steps)
        y_hb = y0[:, sl]
        defect = np.linalg.norm(YT - y_hb, axis=0) / (1.0 + np.linalg.norm(y_hb, axis=0))
        yc, done = y_hb, np.zeros(y_hb.shape[1], dtype=bool)
        if correct:
            yc, YT, Phi, done = _shooting_correct(system, w[sl], y_hb, YT, Phi, nu, steps, correct_max_iter,
                                                  correct_tol)
        for j, i in enumerate(range(sl.start, sl.stop)):
            corr = float(np.linalg.norm(yc[:, j] - y_hb[:, j]) / (1.0 + np.linalg.norm(y_hb[:, j])))
            out.append(_result(system, Phi[j], YT[:, j], yc[:, j], 2 * np.pi * nu / w[i], tol,
                               defect=float(defect[j]), corrected=bool(done[j]), correction=corr))
    return out


def floquet_analysis(system: SecondOrderSystem, solution: HBSolution, steps: int = 512,
                     tol: float = STABILITY_TOL) -> FloquetResult:
    """Monodromy, multipliers and stability of one HB solution."""
    return floquet_batch(system, [solution.w], solution.coeffs[None, :], solution.H, solution.nu, steps, tol)[0]


def monodromy(system: SecondOrderSystem, solution: HBSolution, steps: int = 512) -> np.ndarray:
    """Monodromy matrix (2n, 2n) over one period 2 pi nu / w, state order (q, v), by RK4 with
    ``steps`` fixed steps."""
    return floquet_analysis(system, solution, steps).monodromy


def floquet_multipliers(system: SecondOrderSystem, solution: HBSolution, steps: int = 512,
                        exclude_gauge: bool = True) -> np.ndarray:
    """Floquet multipliers (sorted by decreasing modulus); without the trivial gauge ones unless
    ``exclude_gauge`` is False."""
    res = floquet_analysis(system, solution, steps)
    if exclude_gauge:
        return res.multipliers
    return res.all_multipliers[np.argsort(-np.abs(res.all_multipliers), kind="stable")]


# ----------------------------------------------------------------------------------------------
# along a branch
# ----------------------------------------------------------------------------------------------


STABILITY_METHODS = ("shooting", "hill", "both")


def _pad(rows: list[np.ndarray]) -> np.ndarray:
    width = max((r.size for r in rows), default=0)
    mu = np.full((len(rows), width), np.nan + 0j)
    for i, r in enumerate(rows):
        mu[i, : r.size] = r
    return mu


def branch_stability(branch, steps: int = 512, tol: float = STABILITY_TOL, refine: bool = False,
                     method: str = "shooting", fold_merge: float = 1e-3) -> None:
    """Fill ``branch.stability``, ``.multipliers``, ``.floquet`` and ``.bifurcations`` in place.

    Parameters
    ----------
    steps : int
        RK4 steps per period of the shooting.
    tol : float
        Stability test max |mu| < 1 + tol.
    refine : bool
        Locate period-doubling, Neimark-Sacker and branch points by a root search on the
        crossing multiplier (see :func:`detect_bifurcations`) instead of interpolation.
    method : {"shooting", "hill", "both"}
        "shooting": the monodromy of the orbit corrected by shooting
        (:func:`floquet_batch` with ``correct=True``), the multipliers of the ODE;
        "hill": :func:`hill_multipliers` of the HB Jacobian, consistent with the HB folds at any H
        (a multiplier is exactly 1 where the HB Jacobian is singular) but only as accurate as
        the truncation; "both": the shooting result in ``stability``/``multipliers``, Hill's in
        ``hill_stability``/``hill_multipliers``, and ``stability_disagrees`` (m,) True where the
        two labels differ (near folds the truncation moves the HB fold off the exact one: there
        a disagreement says H is too small).
    fold_merge : float
        See :func:`detect_bifurcations`.
    """
    if method not in STABILITY_METHODS:
        raise ValueError(f"stability method {method!r} is not one of {STABILITY_METHODS}")
    branch.stability_method = method
    if len(branch) == 0:
        branch.floquet, branch.stability, branch.bifurcations = [], np.zeros(0, bool), []
        branch.multipliers = np.zeros((0, 2 * branch.system.n), complex)
        return
    if method in ("hill", "both"):
        sols = [branch.solution(i) for i in range(len(branch))]
        mh = _pad([hill_multipliers(sol.system, sol, branch.N) for sol in sols])
        sh = np.nanmax(np.abs(mh), axis=1) < 1.0 + tol
        branch.hill_multipliers, branch.hill_stability = mh, sh
    if method == "hill":
        branch.floquet, branch.stability, branch.multipliers = None, sh, mh
    else:
        if hasattr(branch, "system_at"):   # a parameter branch: each point its own system
            res = [floquet_batch(sol.system, [sol.w], sol.coeffs[None, :], branch.H, branch.nu, steps, tol,
                                 correct=True)[0] for sol in (branch.solution(i) for i in range(len(branch)))]
        else:
            res = floquet_batch(branch.system, branch.w, branch.coefficients, branch.H, branch.nu, steps, tol,
                                correct=True)
        branch.floquet = res
        branch.stability = np.array([r.stable for r in res], dtype=bool)
        branch.multipliers = _pad([r.multipliers for r in res])
        if method == "both":
            branch.stability_disagrees = branch.stability != sh
    branch.bifurcations = detect_bifurcations(branch, tol, refine=refine, steps=steps, fold_merge=fold_merge)


def _counts(mu: np.ndarray, tol: float):
    mu = mu[np.isfinite(mu)]
    out = np.abs(mu) > 1.0 + tol
    real = mu.imag == 0
    return (int(np.sum(out & real & (mu.real > 0))), int(np.sum(out & real & (mu.real < 0))),
            int(np.sum(out & ~real)))


def _closest(mu: np.ndarray, kind: int):
    """The multiplier of the given kind (0: real > 0, 1: real < 0, 2: complex) nearest the unit circle."""
    mu = mu[np.isfinite(mu)]
    if kind == 0:
        sel = mu[(mu.imag == 0) & (mu.real > 0)]
    elif kind == 1:
        sel = mu[(mu.imag == 0) & (mu.real < 0)]
    else:
        sel = mu[mu.imag != 0]
    if sel.size == 0:
        return None
    return sel[np.argmin(np.abs(np.abs(sel) - 1.0))]


def _crossing_value(mu: np.ndarray, kind: int, fallback: bool) -> float | None:
    """|mu| - 1 of the kind's multiplier nearest the unit circle; with ``fallback`` (the kind is
    missing at one end of the interval: e.g. a complex pair that collides on the negative real axis
    and sends one real multiplier through -1) the largest modulus of all, minus 1."""
    mu = mu[np.isfinite(mu)]
    if fallback:
        return float(np.abs(mu).max()) - 1.0 if mu.size else None
    m = _closest(mu, kind)
    return None if m is None else abs(m) - 1.0


def _crossing_fraction(mu_a: np.ndarray, mu_b: np.ndarray, kind: int) -> float:
    """Where between two points a multiplier of the given kind (0: +1, 1: -1, 2: complex) crosses."""
    fb = _closest(mu_a, kind) is None or _closest(mu_b, kind) is None
    ra, rb = _crossing_value(mu_a, kind, fb), _crossing_value(mu_b, kind, fb)
    if ra is None or rb is None:
        return 0.5
    if ra == rb or ra * rb > 0:
        return 0.5
    return float(ra / (ra - rb))


def _refine_crossing(branch, i: int, kind: int, frac: float, steps: int, max_iter: int = 40):
    """Frequency where the kind's multiplier crosses the unit circle between points i and i + 1.

    Illinois regula falsi (:func:`~herringbone.resonance.hb.illinois`) on g(w) = |mu(w)| - 1, each
    trial solving HB at fixed w (started from the interpolated coefficients) and its multipliers
    by the branch's stability method (``branch.stability_method``; shooting: RK4 with ``steps``
    steps). Returns (w, fraction, refined, evaluations); refined is False (and the interpolation is
    kept) when a trial HB solve failed or the multiplier could not be followed.
    """
    from .hb import illinois

    wa, wb = float(branch.w[i]), float(branch.w[i + 1])
    ca, cb = branch.coefficients[i], branch.coefficients[i + 1]
    fb = _closest(branch.multipliers[i], kind) is None or _closest(branch.multipliers[i + 1], kind) is None
    ga, gb = _crossing_value(branch.multipliers[i], kind, fb), _crossing_value(branch.multipliers[i + 1], kind, fb)
    w_lin = wa + frac * (wb - wa)
    if ga is None or gb is None or wa == wb or ga * gb > 0:
        return w_lin, frac, False, 0
    method = getattr(branch, "stability_method", None) or "shooting"

    def g(f):
        sol = branch.solve_at(wa + f * (wb - wa), ca + f * (cb - ca))
        if not sol.success:
            return None
        if method == "hill":
            mu = hill_multipliers(sol.system, sol, branch.N)
        else:
            mu = floquet_batch(sol.system, [sol.w], sol.coeffs[None, :], branch.H, branch.nu, steps,
                               correct=True)[0].multipliers
        r = _crossing_value(mu, kind, fb)
        return None if r is None else (r, None)

    f, _, status, evals = illinois(g, 0.0, 1.0, ga, gb,
                                   1e-13 * (1.0 + abs(wa)) / abs(wb - wa), max_iter=max_iter)
    if status == "failed" or f is None:
        return w_lin, frac, False, evals
    return wa + f * (wb - wa), f, True, evals


def _arclength(branch) -> np.ndarray:
    """(m,) cumulative chord length of the branch points in (x, w)."""
    z = np.column_stack([branch.coefficients, branch.w])
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(z, axis=0), axis=1))])


def _pair_folds(fold_pos: list[float], cross_pos: list[float]) -> dict[int, int]:
    """Pair folds with crossings of +1 that are neighbours along the arc (no other fold or
    crossing between them), the closest pairs first. Returns {crossing: fold}."""
    seq = sorted([(p, 0, j) for j, p in enumerate(fold_pos)] + [(p, 1, c) for c, p in enumerate(cross_pos)])
    cand = [(abs(b[0] - a[0]), k) for k, (a, b) in enumerate(zip(seq, seq[1:])) if a[1] != b[1]]
    used: set[int] = set()
    pairs: dict[int, int] = {}
    for _, k in sorted(cand):
        if k in used or k + 1 in used:
            continue
        used.update((k, k + 1))
        a, b = seq[k], seq[k + 1]
        f, c = (a, b) if a[1] == 0 else (b, a)
        pairs[c[2]] = f[2]
    return pairs


def detect_bifurcations(branch, tol: float = STABILITY_TOL, refine: bool = False, steps: int = 512,
                        fold_merge: float = 1e-3) -> list[dict]:
    """Bifurcations between successive points of a branch with multipliers (see module docstring).

    Every fold of ``branch.folds`` is reported as kind "fold" (at its refined location), with
    ``confirmed`` telling whether a real multiplier crosses +1 next to it: the crossings of +1
    and the folds are ordered along the arc, and a fold and a crossing that are neighbours in
    that order (no other fold or crossing between them) are paired, the closest pairs (in
    arclength) first. This does not depend on the step size. An inaccurate truncation, e.g.
    H = 1, can place the HB fold and the shooting stability change a few points apart (see
    ``stability="both"`` of :func:`~herringbone.resonance.continuation.continue_branch`).
    Crossings of +1 not paired with a fold but closer to one than ``fold_merge`` times the
    branch's w range, in w, are counted in the fold's ``jitter`` (a multiplier hovering at +1 next
    to the fold, within the accuracy of the stability method; the same tolerance as the grouping
    of fold clusters, see :mod:`~herringbone.resonance.continuation`); the other unpaired
    crossings of +1 are reported as "branch_point".

    With ``refine`` the other crossings are located by :func:`_refine_crossing`; each event then
    has ``refined`` (bool) and ``evaluations`` (trial frequencies of the search, one HB solve and
    one stability evaluation each). Without it ``refined`` is False and ``evaluations`` 0.
    """
    mu = branch.multipliers
    events: list[dict] = []
    folds = list(branch.folds)
    names = ("branch_point", "period_doubling", "neimark_sacker")
    crossings: list[tuple[int, int, float]] = []     # (interval, kind, fraction)
    for i in range(len(branch) - 1):
        ca, cb = _counts(mu[i], tol), _counts(mu[i + 1], tol)
        if sum(ca) == sum(cb):
            continue   # e.g. a complex pair colliding into two reals outside the circle
        sgn = np.sign(sum(cb) - sum(ca))
        for kind in range(3):
            d = cb[kind] - ca[kind]
            if d != 0 and np.sign(d) == sgn:
                crossings.append((i, kind, _crossing_fraction(mu[i], mu[i + 1], kind)))
    s = _arclength(branch) if len(branch) else np.zeros(0)
    plus = [c for c, (_, kind, _) in enumerate(crossings) if kind == 0]
    cross_pos = [s[crossings[c][0]] + crossings[c][2] * (s[crossings[c][0] + 1] - s[crossings[c][0]]) for c in plus]
    fold_pos = []
    for fd in folds:
        i = fd["index"]
        zf = np.concatenate([fd["coefficients"], [fd["w"]]])
        fold_pos.append(float(s[i] + np.linalg.norm(zf - np.concatenate([branch.coefficients[i], [branch.w[i]]]))))
    pairs = _pair_folds(fold_pos, cross_pos)
    confirmed = [False] * len(folds)
    paired = set()
    for c_local, j in pairs.items():
        confirmed[j] = True
        paired.add(plus[c_local])
    jitter = [0] * len(folds)
    tol_w = fold_merge * float(np.ptp(branch.w)) if len(branch) else 0.0
    for c in plus:
        i, _, frac = crossings[c]
        if c in paired or not folds:
            continue
        w_c = branch.w[i] + frac * (branch.w[i + 1] - branch.w[i])
        d = [abs(w_c - fd["w"]) for fd in folds]
        j = int(np.argmin(d))
        if d[j] < tol_w:
            jitter[j] += 1
            paired.add(c)
    for c, (i, kind, frac) in enumerate(crossings):
        if c in paired:
            continue
        w_ev, refined, evals = float(branch.w[i] + frac * (branch.w[i + 1] - branch.w[i])), False, 0
        if refine:
            w_ev, frac, refined, evals = _refine_crossing(branch, i, kind, frac, steps)
        events.append(dict(kind=names[kind], w=w_ev,
                           amplitude=branch.amplitude[i] + frac * (branch.amplitude[i + 1] - branch.amplitude[i]),
                           index=i, multipliers=mu[i if frac < 0.5 else i + 1], confirmed=True,
                           refined=refined, evaluations=evals))
    for j, fd in enumerate(folds):
        events.append(dict(kind="fold", w=fd["w"], amplitude=np.asarray(fd["amplitude"]), index=fd["index"],
                           multipliers=mu[fd["index"]], confirmed=confirmed[j], jitter=jitter[j]))
    events.sort(key=lambda e: (e["index"], e["w"]))
    return events


# ----------------------------------------------------------------------------------------------
# Hill's method
# ----------------------------------------------------------------------------------------------


def hill_multipliers(system: SecondOrderSystem, solution: HBSolution, N: int | None = None) -> np.ndarray:
    """Floquet multipliers from Hill's method (sorted by decreasing modulus, gauge ones excluded).

    A perturbation ``e^{lambda t} p(theta)`` with p in the truncated Fourier space satisfies
    ``(J + lambda D1 + lambda^2 D2) p = 0`` with J the HB Jacobian, ``D2 = I (x) M`` and
    ``D1 = 2 (w/nu) D (x) M + I (x) C + Galerkin(dfdv)``. Of the 2m eigenvalues (families
    ``lambda + i j w/nu``), one per family is kept: the 2n with the smallest |Im lambda| (the
    central members; ties broken by how centred the eigenvector's complex spectrum is on harmonic
    0), skipping members of an already chosen family. The
    multipliers are ``exp(lambda T)``, ``T = 2 pi nu / w``. For a gauge system the
    ``excluded`` multipliers nearest 1 (as many as shooting excludes, decided from C G = 0) are
    dropped.
    """
    n, H, nu, w = system.n, solution.H, solution.nu, solution.w
    prob = HBProblem(system, H, nu, N if N is not None else (solution.N or None))
    m, G = prob.m, prob.G
    _, J, _ = prob.residual_jacobian(solution.coeffs, w, want_w=False)
    J = J[:m]
    r = w / nu
    I_G = np.eye(G)
    D2 = np.kron(I_G, system.M)
    D1 = 2 * r * np.kron(prob.D, system.M) + np.kron(I_G, system.C) + prob.velocity_galerkin(solution.coeffs, w)
    D2inv = np.linalg.inv(D2)
    A = np.block([[np.zeros((m, m)), np.eye(m)], [-D2inv @ J, -D2inv @ D1]])
    lam, vec = np.linalg.eig(A)
    U = vec[:m].reshape(G, n, 2 * m)            # real-basis coefficients of each eigenvector
    c = np.zeros((2 * H + 1, n, 2 * m), dtype=complex)   # complex harmonics -H..H
    c[H] = U[0]
    for k in range(1, H + 1):
        a, b = U[2 * k - 1], U[2 * k]
        c[H + k] = 0.5 * (a - 1j * b)
        c[H - k] = 0.5 * (a + 1j * b)
    wgt = np.sum(np.abs(c) ** 2, axis=1)        # (2H+1, 2m)
    ks = np.arange(-H, H + 1)[:, None]
    centroid = np.sum(ks * wgt, axis=0) / np.maximum(np.sum(wgt, axis=0), 1e-300)
    # the members of a family differ by i j w/nu; the truncation spoils the outer ones (large
    # |Im lambda|), so the central member of each family (smallest |Im lambda|) is taken, ties
    # (|Im| = w/(2 nu), a negative multiplier) broken by the spectrum's centroid
    order = np.lexsort((np.abs(centroid), np.round(np.abs(lam.imag) / r, 9)))
    chosen: list[complex] = []
    for idx in order:
        l = lam[idx]
        same = False
        for s in chosen:
            dk = (l.imag - s.imag) / r
            if abs(l.real - s.real) <= 1e-6 * (1.0 + abs(s.real)) + 1e-4 * r and abs(dk - round(dk)) < 1e-3 \
                    and round(dk) != 0:
                same = True
                break
        if not same:
            chosen.append(l)
        if len(chosen) == 2 * n:
            break
    T = 2 * np.pi * nu / w
    mu = np.exp(np.array(chosen) * T)
    k = system.n_gauge
    if k:
        Gb = system.gauge_basis
        excl = k
        if np.linalg.norm(system.C @ Gb) <= 1e-12 * (1.0 + np.linalg.norm(system.C)):
            excl = 2 * k
        mu = mu[np.argsort(np.abs(mu - 1.0))[excl:]]
    return mu[np.argsort(-np.abs(mu), kind="stable")]
