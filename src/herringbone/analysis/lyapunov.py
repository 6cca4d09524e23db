"""Largest Lyapunov exponent (two-trajectory Benettin method) and Lyapunov spectrum (QR method), for any System.

The method needs no Jacobian, so it is valid for the piecewise-smooth forces of the
gear model (backlash dead zone, Hertz contact with clearance): every point is
integrated together with a copy displaced by d0; after each excitation period the
separation d is measured, ln(d/d0) accumulated, and the copy pulled back to distance
d0 along the separation (Benettin et al. 1980). All points of a sweep and their copies
run as one ensemble through the compiled kernel (the system's ``tiled`` wrapper).
The measurement loop advances the ensemble from Python one renormalisation interval at a
time (one compiled kernel call each) and renormalises it in compiled code (below: no fast-math,
sums over the state in index order, so a point's bits do not depend on its batch). A loop
entirely inside compiled code, for the train's kernel, gave the same bits but ran 2-29 % slower
on the paper train (benchmarks/README.md, issue 13): the per-interval return to Python costs
less than what the larger compiled unit lost.

The k largest exponents (:func:`lyapunov_spectrum`) follow k separations at once, all
k + 1 trajectories of every point in one batch, re-orthonormalised by QR (Gram-Schmidt)
so that the j-th column measures the growth of j-volumes; again only finite differences
of trajectories, no Jacobian. Discrete maps (:class:`~herringbone.systems.maps.MapSystem`)
go through both functions, one iteration per period.

The estimate's uncertainty is the standard error of the mean over blocks of periods.
Neutral directions a system declares (the gear model's rigid-body rotation, whose speed
perturbation would drift linearly and fake a positive exponent) are projected out of
the separation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from ..errors import ConfigError
from ..integrate.fixed_step import ProgressCallback, run_chunked
from ..systems.base import System

__all__ = ["LyapunovResult", "largest_lyapunov", "LyapunovSpectrum", "lyapunov_spectrum", "kaplan_yorke_dimension"]


def _column_dots(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dot products of the columns of ``a`` and ``b`` (n, P), summed row by row in a fixed order.

    NumPy reduces a single column (n, 1) pairwise but several columns row by row, and BLAS
    does a matrix-vector product in another order than a matrix-matrix one; summing in one
    fixed order makes a point's value independent of how many points share its batch.
    """
    acc = a[0] * b[0]
    for i in range(1, a.shape[0]):
        acc = acc + a[i] * b[i]
    return acc


def _column_means(a: np.ndarray) -> np.ndarray:
    """Means of the columns of ``a`` (m, P), summed in the fixed order of :func:`_column_dots`."""
    return _column_dots(a, np.ones_like(a)) / a.shape[0]


def _neutral(system: System) -> np.ndarray:
    """The system's neutral (rigid-body) directions (n_state, m), m = 0 when it declares none.

    Neutral directions (:meth:`System.neutral_directions`) are not dynamics: they are projected
    out of every separation.
    """
    neutral = system.neutral_directions() if hasattr(system, "neutral_directions") else None
    if neutral is None:
        return np.zeros((system.n_state, 0))
    return np.ascontiguousarray(neutral, dtype=float)


# The renormalisation, compiled without fast-math (exact division and square root, no contraction or
# reassociation): the same IEEE operations, in the same order, as the NumPy loop it replaced.


@njit(cache=True, error_model="numpy")
def _project_into(v, w, neutral):
    """v (n,) less its components along the orthonormal columns of ``neutral`` (n, m), in place.

    Every dot product is taken with the unprojected v (kept in the scratch w (n,)), summed over i in
    index order.
    """
    n = v.shape[0]
    if neutral.shape[1] == 0:
        return
    for i in range(n):
        w[i] = v[i]
    for j in range(neutral.shape[1]):
        dot = neutral[0, j] * w[0]
        for i in range(1, n):
            dot = dot + neutral[i, j] * w[i]
        for i in range(n):
            v[i] = v[i] - neutral[i, j] * dot


@njit(cache=True, error_model="numpy")
def _separation(Y, p, c, P, neutral, v, w):
    """v (n,) = Y[:, c P + p] - Y[:, p] (copy c of point p less the point), neutral directions projected out."""
    for i in range(Y.shape[0]):
        v[i] = Y[i, c * P + p] - Y[i, p]
    _project_into(v, w, neutral)


@njit(cache=True, error_model="numpy")
def _norm(v):
    """sqrt(sum v_i^2), summed in index order."""
    s = v[0] * v[0]
    for i in range(1, v.shape[0]):
        s = s + v[i] * v[i]
    return np.sqrt(s)


@njit(cache=True, error_model="numpy")
def _gram_schmidt_rows(V, r):
    """Rows of V (k, n) orthonormalised in place by modified Gram-Schmidt, each row twice; r (k,) = |R_jj|.

    The second pass ("twice is enough") keeps the rows orthogonal to rounding when they differ in
    length by many orders of magnitude, as strongly contracting directions do. A zero or non-finite
    row is divided by 1.
    """
    k, n = V.shape
    for j in range(k):
        for _ in range(2):
            for m in range(j):
                dot = V[m, 0] * V[j, 0]
                for i in range(1, n):
                    dot = dot + V[m, i] * V[j, i]
                for i in range(n):
                    V[j, i] = V[j, i] - V[m, i] * dot
        rj = _norm(V[j])
        r[j] = rj
        den = rj if rj > 0 else 1.0
        for i in range(n):
            V[j, i] = V[j, i] / den


@njit(cache=True, error_model="numpy")
def _project_columns(A, neutral):
    """A copy of A (n, m) with the neutral directions (n, n_neutral; orthonormal columns) projected out of each
    column."""
    out = np.empty_like(A)
    v = np.empty(A.shape[0])
    w = np.empty(A.shape[0])
    for c in range(A.shape[1]):
        for i in range(A.shape[0]):
            v[i] = A[i, c]
        _project_into(v, w, neutral)
        for i in range(A.shape[0]):
            out[i, c] = v[i]
    return out


@njit(cache=True, error_model="numpy")
def _orthonormal_rows(R, neutral):
    """The rows of R (k, n) with the neutral directions projected out, then orthonormalised (k, n)."""
    V = np.empty_like(R)
    w = np.empty(R.shape[1])
    for j in range(R.shape[0]):
        for i in range(R.shape[1]):
            V[j, i] = R[j, i]
        _project_into(V[j], w, neutral)
    _gram_schmidt_rows(V, np.empty(R.shape[0]))
    return V


@njit(cache=True, error_model="numpy")
def _renormalise_pairs(Y, P, neutral, scale, d):
    """Two-trajectory renormalisation of every point (Benettin et al. 1980), in place.

    Parameters
    ----------
    Y : ndarray (n, 2 P)
        Points 0..P-1 and their copies P..2P-1; each copy is reset to the distance ``scale[p]`` from its
        point along the separation (neutral directions projected out), or onto the point where the
        separation is zero or not finite.
    P : int
    neutral : ndarray (n, m)
        Orthonormal neutral directions (m may be 0).
    scale : ndarray (P,)
        The reference separation of every point.
    d : ndarray (P,)
        Receives the separation |y_copy - y| (projected) before the reset.
    """
    n = Y.shape[0]
    v = np.empty(n)
    w = np.empty(n)
    for p in range(P):
        _separation(Y, p, 1, P, neutral, v, w)
        dp = _norm(v)
        d[p] = dp
        c = scale[p] / dp if (np.isfinite(dp) and dp > 0) else 0.0
        for i in range(n):
            Y[i, P + p] = Y[i, p] + v[i] * c


@njit(cache=True, error_model="numpy")
def _renormalise_qr(Y, P, neutral, scale, q0, r):
    """QR renormalisation of k copies of every point (Benettin et al. 1980; Shimada & Nagashima 1979), in place.

    Parameters
    ----------
    Y : ndarray (n, (k + 1) P)
        Points 0..P-1, then copy j of point p at column (j + 1) P + p; the separations (neutral
        directions projected out) are orthonormalised by modified Gram-Schmidt and each copy reset to
        ``scale[p]`` along its new direction (along ``q0`` where a point's R has a zero or non-finite
        diagonal).
    P : int
    neutral : ndarray (n, m)
    scale : ndarray (P,)
    q0 : ndarray (k, n, P)
        The fall-back directions.
    r : ndarray (k, P)
        Receives |R_jj| of every point.
    """
    k, n = q0.shape[0], Y.shape[0]
    V = np.empty((k, n))
    w = np.empty(n)
    rr = np.empty(k)
    for p in range(P):
        for j in range(k):
            _separation(Y, p, j + 1, P, neutral, V[j], w)
        _gram_schmidt_rows(V, rr)
        ok = True
        for j in range(k):
            r[j, p] = rr[j]
            if not (np.isfinite(rr[j]) and rr[j] > 0):
                ok = False
        for j in range(k):
            for i in range(n):
                qi = V[j, i] if ok else q0[j, i, p]
                Y[i, (j + 1) * P + p] = Y[i, p] + scale[p] * qi


@dataclass(frozen=True)
class LyapunovResult:
    """Largest Lyapunov exponents of the points of a system.

    Attributes
    ----------
    exponent : ndarray (P,)
        Per unit of the system's time (``time_unit``).
    per_period : ndarray (P,)
        Per excitation period (exponent times period): the growth exponent of the
        stroboscopic map, ln|multiplier| for a periodic orbit.
    error : ndarray (P,)
        Standard error of ``exponent`` (from ``n_blocks`` blocks of periods).
    history : ndarray (n_periods, P)
        ln(d_k / d0) of every period.
    time_unit : str
    success : ndarray (P,) bool
        False where a trajectory diverged.
    message : str
    """

    exponent: np.ndarray
    per_period: np.ndarray
    error: np.ndarray
    history: np.ndarray
    time_unit: str
    success: np.ndarray
    message: str


def largest_lyapunov(
    system: System,
    y0: np.ndarray,
    *,
    steps_per_period: int,
    periods: int,
    transient_periods: int = 0,
    d0: float = 1e-8,
    n_blocks: int = 10,
    seed: int = 0,
    progress: ProgressCallback | None = None,
) -> LyapunovResult:
    """Largest Lyapunov exponent of every point of ``system`` (two-trajectory method).

    Parameters
    ----------
    system : System
    y0 : ndarray (n_state,) or (n_state, P)
        Initial state(s); the transient is integrated from here first.
    steps_per_period : int
        RK4 steps per excitation period.
    periods : int
        Periods over which ln(d/d0) is averaged (>= n_blocks).
    transient_periods : int
        Periods integrated before the measurement starts.
    d0 : float
        Separation, relative to max(1, |y|) of each point.
    n_blocks : int
        Blocks for the standard error.
    seed : int
        Seed of the random initial separation direction (the same direction for all points).

    Raises
    ------
    ConfigError
        For an option out of range (named, with its value and the valid range; a ValueError).
    """
    neutral = _neutral(system)
    problems = _spectrum_problems(system, y0, 1, steps_per_period, periods, transient_periods, None, n_blocks, d0,
                                  neutral.shape[1])
    if problems:
        raise ConfigError(problems, "largest_lyapunov options")
    P, n = system.size, system.n_state
    y = np.array(np.broadcast_to(np.asarray(y0, dtype=float).reshape(n, -1), (n, P)), order="C")
    total = transient_periods + periods
    if transient_periods:
        st = run_chunked(system, y, steps_per_period=steps_per_period, transient_periods=transient_periods,
                         recorded_periods=0, record_every=steps_per_period)
        bad0 = st.diverged_at >= 0
    else:
        bad0 = np.zeros(P, dtype=bool)
    if progress is not None:
        progress(transient_periods, total)
    # one separation direction for every point, so a point's exponent does not depend on the batch it is in
    rng = np.random.default_rng(seed)
    u = _project_columns(rng.normal(size=(n, 1)), neutral)
    u = np.repeat(u / np.sqrt(_column_dots(u, u)), P, axis=1)
    scale = d0 * np.maximum(1.0, np.sqrt(_column_dots(y, y)))
    Y = np.ascontiguousarray(np.concatenate([y, y + scale * u], axis=1))
    growth, diverged = _renormalised_run(system, Y, P, neutral, scale, np.zeros((0, n, P)), steps_per_period,
                                         steps_per_period, transient_periods, periods, progress)
    d = growth[:, 0]
    ok = np.isfinite(d) & (d > 0)
    hist = np.where(ok, np.log(np.where(ok, d, 1.0) / scale), np.nan)  # ln(d_k / d0) of every period
    period = system.period
    per_period, err = _block_stats(hist, n_blocks)  # per period
    success = ~bad0 & np.all(diverged.reshape(2, P) < 0, axis=0) & np.all(np.isfinite(hist), axis=0)
    msg = "ok" if success.all() else f"{int((~success).sum())} of {P} points diverged"
    return LyapunovResult(
        exponent=per_period / period,
        per_period=per_period,
        error=err / period,
        history=hist,
        time_unit=getattr(system, "time_unit", "1"),
        success=success,
        message=msg,
    )


@dataclass(frozen=True)
class LyapunovSpectrum:
    """The k largest Lyapunov exponents of the points of a system.

    Attributes
    ----------
    exponents : ndarray (k, P)
        Per unit of the system's time (``time_unit``), in the order of the QR columns, which
        converge to descending order (a short run may leave close exponents unsorted).
    per_period : ndarray (k, P)
        Per excitation period (per iteration for a map).
    error : ndarray (k, P)
        Standard error of ``exponents`` (from ``n_blocks`` blocks of periods).
    total, total_error : ndarray (P,)
        Sum of the k exponents per unit time and its standard error (from the block sums,
        not the sum of the errors): the mean rate of change of ln(k-volume), exactly the
        mean divergence of the flow when k is the state dimension.
    kaplan_yorke : ndarray (P,)
        Kaplan-Yorke dimension (:func:`kaplan_yorke_dimension`); NaN where the k exponents
        still sum to >= 0 (more exponents are needed).
    history : ndarray (n_periods, k, P)
        ln(R_jj / d0) summed over each period.
    time_unit : str
    success : ndarray (P,) bool
        False where a trajectory diverged.
    message : str
    """

    exponents: np.ndarray
    per_period: np.ndarray
    error: np.ndarray
    total: np.ndarray
    total_error: np.ndarray
    kaplan_yorke: np.ndarray
    history: np.ndarray
    time_unit: str
    success: np.ndarray
    message: str


def kaplan_yorke_dimension(exponents: np.ndarray) -> np.ndarray:
    """Kaplan-Yorke dimension ``D = j + (l_1 + ... + l_j) / |l_{j+1}|`` of each column.

    ``j`` is the largest count of (descending) exponents whose sum is >= 0.

    Parameters
    ----------
    exponents : ndarray (k,) or (k, P)

    Returns
    -------
    ndarray (P,) or float
        0 where the largest exponent is negative; NaN where all k sum to >= 0 (D >= k, not
        determined by these k exponents) or an exponent is NaN.
    """
    lam = np.asarray(exponents, dtype=float)
    one = lam.ndim == 1
    lam = -np.sort(-lam.reshape(lam.shape[0], -1), axis=0)
    k = lam.shape[0]
    cs = np.cumsum(lam, axis=0)  # sequential along the exponents: independent of P
    j = np.sum(cs >= 0.0, axis=0)  # the partial sums rise then fall: {cs >= 0} is a prefix
    cols = np.arange(lam.shape[1])
    ji = np.minimum(j, k - 1)
    part = np.where(j > 0, cs[np.maximum(ji - 1, 0), cols], 0.0)
    d = np.where(j == 0, 0.0, np.where(j < k, j + part / np.abs(lam[ji, cols]), np.nan))
    d = np.where(np.all(np.isfinite(lam), axis=0), d, np.nan)
    return float(d[0]) if one else d


def _spectrum_problems(system: System, y0, k, steps_per_period, periods, transient_periods, renorm_every, n_blocks,
                       d0, n_neutral: int) -> list[str]:
    """What is wrong with the options of :func:`lyapunov_spectrum` (empty when nothing)."""
    n = system.n_state
    free = n - n_neutral
    out = []

    def is_int(x):
        return not isinstance(x, bool) and isinstance(x, (int, np.integer))

    if not is_int(k) or not 1 <= k <= free:
        why = f" ({n} states less {n_neutral} neutral direction(s))" if n_neutral else ""
        out.append(f"k = {k!r}: must be an integer in [1, {free}]{why}")
    if not is_int(steps_per_period) or steps_per_period < 1:
        out.append(f"steps_per_period = {steps_per_period!r}: must be an integer >= 1")
    elif renorm_every is not None and (not is_int(renorm_every) or renorm_every < 1
                                       or steps_per_period % renorm_every):
        out.append(f"renorm_every = {renorm_every!r}: must be a positive integer dividing "
                   f"steps_per_period = {steps_per_period}")
    if not is_int(n_blocks) or n_blocks < 2:
        out.append(f"n_blocks = {n_blocks!r}: must be an integer >= 2")
    elif not is_int(periods) or periods < n_blocks:
        out.append(f"periods = {periods!r}: must be an integer >= n_blocks = {n_blocks}")
    if not is_int(transient_periods) or transient_periods < 0:
        out.append(f"transient_periods = {transient_periods!r}: must be an integer >= 0")
    if not isinstance(d0, (int, float)) or not 0 < d0 < 1e-2:
        out.append(f"d0 = {d0!r}: must lie in (0, 1e-2)")
    shape = np.shape(y0)
    if shape not in ((n,), (n, 1), (n, system.size)):
        out.append(f"y0: shape {shape}; must be ({n},) or ({n}, {system.size}) (n_state, P)")
    else:
        try:
            finite = bool(np.all(np.isfinite(np.asarray(y0, dtype=float))))
        except (TypeError, ValueError):
            finite = False
        if not finite:
            out.append("y0: must be finite numbers")
    return out


def lyapunov_spectrum(
    system: System,
    y0: np.ndarray,
    *,
    k: int,
    steps_per_period: int,
    periods: int,
    transient_periods: int = 0,
    renorm_every: int | None = None,
    d0: float = 1e-8,
    n_blocks: int = 10,
    seed: int = 0,
    progress: ProgressCallback | None = None,
) -> LyapunovSpectrum:
    """The k largest Lyapunov exponents of every point of ``system`` (Benettin QR method).

    The tangent dynamics are finite-difference flows, so no Jacobian is needed and the
    method holds for non-smooth forces (dead zone, Hertz contact): every point runs with k
    copies displaced by d0 along orthonormal directions q_1..q_k, all k + 1 trajectories of
    all points in one compiled batch (the system's ``tiled(k + 1)``). Every ``renorm_every``
    steps the separations (neutral directions projected out) are orthonormalised by QR
    (modified Gram-Schmidt), ln(|R_jj| / d0) is accumulated and the copies are reset to d0
    along the new q_j (Benettin et al. 1980; Shimada & Nagashima 1979).

    Parameters
    ----------
    system : System
    y0 : ndarray (n_state,) or (n_state, P)
        Initial state(s); the transient is integrated from here first.
    k : int
        Number of exponents, 1 <= k <= n_state less the system's neutral directions.
    steps_per_period : int
        Integration steps per excitation period (for a map: any count, one iteration per period).
    periods : int
        Periods over which the exponents are averaged (>= n_blocks).
    transient_periods : int
        Periods integrated before the measurement starts.
    renorm_every : int, optional
        Steps between re-orthonormalisations, dividing ``steps_per_period`` (default: once per
        period). Shorter intervals keep strongly contracting directions far above rounding
        (a separation d0 exp(lambda_k h) must stay >> 1e-16 |y|).
    d0 : float
        Separation, relative to max(1, |y|) of each point.
    n_blocks : int
        Blocks of periods for the standard errors.
    seed : int
        Seed of the random initial directions (the same for all points).
    progress : callable, optional
        ``progress(done, total)`` in periods.

    Returns
    -------
    LyapunovSpectrum

    Raises
    ------
    ConfigError
        For an option out of range (named, with its value and the valid range).
    """
    neutral = _neutral(system)
    problems = _spectrum_problems(system, y0, k, steps_per_period, periods, transient_periods, renorm_every, n_blocks,
                                  d0, neutral.shape[1])
    if problems:
        raise ConfigError(problems, "lyapunov_spectrum options")
    every = steps_per_period if renorm_every is None else int(renorm_every)
    P, n = system.size, system.n_state
    y = np.array(np.broadcast_to(np.asarray(y0, dtype=float).reshape(n, -1), (n, P)), order="C")
    total = transient_periods + periods
    bad0 = np.zeros(P, dtype=bool)
    if transient_periods:
        st = run_chunked(system, y, steps_per_period=steps_per_period, transient_periods=transient_periods,
                         recorded_periods=0, record_every=steps_per_period)
        bad0 = st.diverged_at >= 0
    if progress is not None:
        progress(transient_periods, total)
    # the same k start directions for every point (orthonormal, neutral directions left out)
    rng = np.random.default_rng(seed)
    q0 = np.ascontiguousarray(np.repeat(_orthonormal_rows(rng.normal(size=(k, n)), neutral)[:, :, None], P, axis=2))
    scale = d0 * np.maximum(1.0, np.sqrt(_column_dots(y, y)))
    Y = np.ascontiguousarray(np.concatenate([y] + [y + scale * q0[j] for j in range(k)], axis=1))
    growth, diverged = _renormalised_run(system, Y, P, neutral, scale, q0, steps_per_period, every,
                                         transient_periods, periods, progress)
    with np.errstate(over="ignore", invalid="ignore"):  # a diverging point turns NaN and is flagged
        hist = _qr_history(growth, scale, steps_per_period // every)
    return _spectrum_result(system, hist, n_blocks, bad0, diverged.reshape(k + 1, P))


def _qr_history(growth: np.ndarray, scale: np.ndarray, per_period: int) -> np.ndarray:
    """ln(|R_jj| / d0) summed over each period, (periods, k, P), from |R_jj| of every interval ``growth``
    (periods * per_period, k, P); NaN for a period in which a point's R had a zero or non-finite diagonal."""
    n_int, k, P = growth.shape
    g = growth.reshape(n_int // per_period, per_period, k, P)
    ok = np.all(np.isfinite(g) & (g > 0), axis=2, keepdims=True)
    logs = np.where(ok, np.log(np.where(ok, g, scale) / scale), np.nan)
    hist = np.zeros((n_int // per_period, k, P))
    for s in range(per_period):  # in interval order
        hist += logs[:, s]
    return hist


def _renormalised_run(system, Y, P, neutral, scale, q0, steps_per_period, every, transient_periods, periods,
                      progress):
    """The measurement loop: ``every`` steps of all trajectories (one kernel call), then the renormalisation.

    Parameters
    ----------
    Y : ndarray (n, (k + 1) P)
        The P points, then copy j of point p at column (j + 1) P + p (k = 1 when ``q0`` has no rows);
        advanced in place.
    q0 : ndarray (k, n, P) or (0, n, P)
        The QR fall-back directions (:func:`_renormalise_qr`), or none
        for the two-trajectory renormalisation (:func:`_renormalise_pairs`).

    Returns
    -------
    growth : ndarray (periods * steps_per_period // every, k, P)
        The separation (k = 1) or |R_jj| of every point after every interval.
    diverged : ndarray ((k + 1) P,) int
        Divergence step of every trajectory (-1: none).
    """
    k = max(q0.shape[0], 1)
    ens = system.tiled(k + 1)
    per_period = steps_per_period // every
    growth = np.zeros((periods * per_period, k, P))
    diverged = np.full((k + 1) * P, -1, dtype=np.int64)
    first = transient_periods * steps_per_period
    total = transient_periods + periods
    empty = np.zeros((0, system.n_state, (k + 1) * P))
    for m in range(periods * per_period):
        ens.advance(Y, first + m * every, every, steps_per_period, empty, 0, steps_per_period, diverged)
        if q0.shape[0] == 0:
            _renormalise_pairs(Y, P, neutral, scale, growth[m, 0])
        else:
            _renormalise_qr(Y, P, neutral, scale, q0, growth[m])
        done = (m + 1) // per_period
        if progress is not None and (m + 1) % per_period == 0 and (done % 10 == 0 or done == periods):
            progress(transient_periods + done, total)
    return growth, diverged


def _block_stats(hist: np.ndarray, n_blocks: int) -> tuple[np.ndarray, np.ndarray]:
    """Mean per period and its standard error over ``n_blocks`` blocks, for ``hist`` (n_periods, P)."""
    block_means = np.stack([_column_means(b) for b in np.array_split(hist, n_blocks, axis=0)])
    dev = block_means - _column_means(block_means)
    return _column_means(hist), np.sqrt(_column_dots(dev, dev) / (n_blocks - 1)) / np.sqrt(n_blocks)


def _spectrum_result(system, hist, n_blocks, bad0, diverged) -> LyapunovSpectrum:
    """Exponents, errors, sum and Kaplan-Yorke dimension of the per-period history (n_periods, k, P)."""
    k = hist.shape[1]
    stats = [_block_stats(hist[:, j], n_blocks) for j in range(k)]
    per_period = np.stack([s[0] for s in stats])
    err = np.stack([s[1] for s in stats])
    summed = hist[:, 0].copy()
    for j in range(1, k):
        summed = summed + hist[:, j]
    tot, tot_err = _block_stats(summed, n_blocks)
    period = system.period
    success = ~bad0 & np.all(diverged < 0, axis=0) & np.all(np.isfinite(hist), axis=(0, 1))
    P = hist.shape[2]
    msg = "ok" if success.all() else f"{int((~success).sum())} of {P} points diverged"
    return LyapunovSpectrum(
        exponents=per_period / period,
        per_period=per_period,
        error=err / period,
        total=tot / period,
        total_error=tot_err / period,
        kaplan_yorke=kaplan_yorke_dimension(per_period),
        history=hist,
        time_unit=getattr(system, "time_unit", "1"),
        success=success,
        message=msg,
    )
