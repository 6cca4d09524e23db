"""Motion classes of systems forced at several incommensurate frequencies (mesh and bearings).

A gear train with rotating cages is forced at the mesh frequency and at the ball-pass
frequencies of its bearings, which are not harmonics of the mesh frequency. No motion is then
strictly periodic, and the single-frequency rules of :func:`~herringbone.analysis.classify.classify_motion`
cannot tell a motion locked to the mesh with a small bearing modulation from a quasi-periodic
motion with a frequency of its own. This module can:

* **mesh-locked period-n with a modulation**: sampled once per excitation (mesh) period, a motion
  locked to the mesh with period n and modulated by the forcing frequencies ``nu_i`` (in cycles
  per excitation period) satisfies ``P_k = G_{k mod n}(2 pi nu_1 k, 2 pi nu_2 k, ...)`` with
  smooth functions G_j of the forcing phases: the stroboscopic points of each residue class lie on
  a closed curve (a torus for two or more independent nu_i) parameterised by the known phases, and
  every spectral line of the motion is a combination ``m f_mesh / n + sum_i n_i f_i``.
  :func:`fit_modulation` fits G_j by least squares as a trigonometric polynomial in the combination
  phases (order up to ``max_order``); the motion is locked when the fit residual is within
  ``curve_rtol`` times the attractor's size. The modulation amplitude is half the range of the fitted
  modulation (``G_j`` minus its mean) over the samples, and the first-order amplitude of each
  forcing frequency is reported too (for a linear system, exactly the amplitude of the response to
  that forcing, by superposition);
* **quasi-periodic**: not locked and a Lyapunov exponent zero within its uncertainty (or a small
  0-1 test K); the strongest frequency the forcing lattice does not explain is reported as the new
  frequency;
* **chaotic**: not locked and a positive exponent beyond its uncertainty (or a large K);
* **unresolved** (``"?"``) otherwise, always with the reason in ``evidence["reason"]``.

:func:`lattice_lines` checks, where a finely sampled record exists, that every strong spectral line
lies on the lattice ``m / n + sum_i n_i nu_i`` within the frequency resolution.
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Sequence

import numpy as np

from .classify import LYAPUNOV_ZERO, K_CHAOTIC, K_REGULAR, MotionClass, _optional_finite, classify_motion

__all__ = ["modulation_frequencies", "combination_frequencies", "fit_modulation", "predict_next_window", "window_samples",
           "lattice_lines",
           "classify_multifrequency", "CURVE_RTOL", "MAX_ORDER", "LINE_RTOL", "LINE_ORDER"]

#: Default fit residual (rms, relative to the attractor's size) below which the points lie on the curve.
CURVE_RTOL = 1e-3
#: Default largest combination order sum |n_i| of the modulation fit.
MAX_ORDER = 6
#: Largest combination order of the spectral-line test (the lattice of two generators is dense beyond).
LINE_ORDER = 3
#: Spectral lines weaker than this fraction of the strongest non-constant line are not tested.
LINE_RTOL = 1e-2
#: Folded combination frequencies closer than this (cycles per sample) alias.
_ALIAS = 1e-9
#: At least this many samples per fitted coefficient.
_SAMPLES_PER_COEFFICIENT = 2


def modulation_frequencies(forcing: Sequence[float], *, tol: float = 1e-9) -> np.ndarray:
    """The forcing frequencies that modulate the stroboscopic map: folded into (0, 1/2], distinct.

    Parameters
    ----------
    forcing : sequence of float
        Forcing frequencies other than the excitation (mesh) frequency, in cycles per excitation
        period (f_i / f_mesh), any sign.
    tol : float
        Frequencies within ``tol`` of a harmonic of the excitation frequency (they do not modulate
        the once-per-period samples) are dropped, and frequencies within ``tol`` of each other merged.

    Returns
    -------
    ndarray (k,)
        Increasing; empty when every forcing frequency is a harmonic of the excitation frequency.
    """
    nu = np.abs(np.asarray(forcing, dtype=float).ravel())
    if not np.all(np.isfinite(nu)):
        raise ValueError(f"forcing frequencies must be finite, got {forcing!r}")
    out: list[float] = []
    for v in np.sort(nu):
        frac = v % 1.0
        if min(frac, 1.0 - frac) <= tol:
            continue
        if all(abs(v - u) > tol for u in out):
            out.append(float(v))
    return np.asarray(out)


def combination_frequencies(nus: np.ndarray, order: int) -> list[tuple[tuple[int, ...], float]]:
    """Combinations ``sum_i n_i nu_i`` with ``1 <= sum |n_i| <= order``, one of each +- pair.

    Returns
    -------
    list of (coefficients (k,), frequency)
        In order of increasing total order.
    """
    return list(_combinations(tuple(float(v) for v in np.asarray(nus, dtype=float).ravel()), int(order)))


@functools.lru_cache(maxsize=256)
def _combinations(nus: tuple, order: int) -> tuple:
    k = len(nus)
    combos = []
    for total in range(1, order + 1):
        for c in itertools.product(range(-total, total + 1), repeat=k):
            if sum(abs(x) for x in c) != total:
                continue
            first = next(x for x in c if x != 0)
            if first < 0:  # keep one of c and -c
                continue
            combos.append((tuple(int(x) for x in c), float(np.dot(c, nus))))
    return tuple(combos)


@functools.lru_cache(maxsize=1024)
def _columns(nus: tuple, order: int, n: int) -> tuple:
    """The combinations a residue class of period n resolves: (frequencies (m,), has_sin (m,) bool,
    first-order forcing index (m,) int, -1 for higher orders). A combination is left out when it
    aliases exactly (for the class) onto the constant or an earlier one; its sine at the class's
    Nyquist frequency too."""
    combos = _combinations(nus, order)
    freqs, sins, first, seen = [], [], [], [0.0]
    for c, f in combos:
        fold = (n * f) % 1.0  # frequency per sample of the class
        fold = min(fold, 1.0 - fold)
        if any(abs(fold - s) < _ALIAS for s in seen):
            continue
        seen.append(fold)
        freqs.append(f)
        sins.append(fold < 0.5 - _ALIAS)
        first.append(int(np.flatnonzero(c)[0]) if sum(abs(x) for x in c) == 1 else -1)
    return np.array(freqs), np.array(sins, dtype=bool), np.array(first, dtype=int)


def _design(k_index: np.ndarray, freqs: np.ndarray, sins: np.ndarray) -> np.ndarray:
    """Columns 1, cos, sin (where ``sins``) of the phases ``2 pi f k`` at sample indices ``k_index``."""
    ph = 2.0 * np.pi * np.outer(k_index, freqs)
    return np.concatenate([np.ones((k_index.size, 1)), np.cos(ph), np.sin(ph[:, sins])], axis=1)


def _least_squares(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Least-squares coefficients by the normal equations with a ridge of 1e-12 of their mean diagonal
    (columns of nearly aliasing combinations stay solvable; the bias is far below the tolerances)."""
    G = A.T @ A
    G[np.diag_indices_from(G)] += 1e-12 * np.trace(G) / G.shape[0]
    return np.linalg.solve(G, A.T @ b)


def fit_modulation(points: np.ndarray, nus: np.ndarray, n: int = 1, *, max_order: int = MAX_ORDER) -> dict | None:
    """Least-squares fit of period-n stroboscopic points as smooth functions of the forcing phases.

    Parameters
    ----------
    points : array_like (N, d)
        Once-per-excitation-period samples, sample k at phase ``2 pi nu_i k`` of forcing i.
    nus : array_like (k,)
        Modulating frequencies in cycles per excitation period (:func:`modulation_frequencies`).
    n : int
        Period in excitation periods; each residue class ``k mod n`` gets its own curve.
    max_order : int
        Largest total order of the combination phases; lowered until every class has at least
        two samples per coefficient.

    Returns
    -------
    dict or None
        None if even order 1 has too few samples. Else ``order`` (used), ``residual`` (d,) rms of
        the residual times sqrt(N / (N - coefficients)) (an unbiased estimate), ``modulation`` (d,)
        half the range of the fitted modulation over the samples, ``first_order`` (k, d) the
        amplitude of the term of frequency nu_i (the largest over the classes), ``fitted`` (N, d)
        and ``residuals`` (N, d).
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim == 1:
        pts = pts[:, None]
    N, d = pts.shape
    key = tuple(float(v) for v in np.asarray(nus, dtype=float).ravel())
    idx = np.arange(N)
    classes = [idx[j::n] for j in range(n)]
    smallest = min(c.size for c in classes)
    for order in range(max_order, 0, -1):
        freqs, sins, first_of = _columns(key, order, n)
        n_col = 1 + freqs.size + int(sins.sum())
        if smallest < _SAMPLES_PER_COEFFICIENT * n_col:
            continue
        fitted = np.empty_like(pts)
        first = np.zeros((len(key), d))
        sin_col = 1 + freqs.size + np.cumsum(sins) - 1  # column of each sine
        for c in classes:
            A = _design(c, freqs, sins)
            coef = _least_squares(A, pts[c])
            fitted[c] = A @ coef
            for m in np.flatnonzero(first_of >= 0):
                amp = np.hypot(coef[1 + m], coef[sin_col[m]]) if sins[m] else np.abs(coef[1 + m])
                first[first_of[m]] = np.maximum(first[first_of[m]], amp)
        n_coef = n * n_col
        res = pts - fitted
        means = np.stack([fitted[c].mean(axis=0) for c in classes])  # (n, d): the locked orbit's points
        modul = fitted - means[idx % n]
        return {
            "order": order,
            "residual": np.sqrt(np.mean(res ** 2, axis=0) * N / max(N - n_coef, 1)),
            "modulation": 0.5 * (modul.max(axis=0) - modul.min(axis=0)),
            "first_order": first,
            "fitted": fitted,
            "residuals": res,
        }
    return None


@functools.lru_cache(maxsize=256)
def _next_window_map(nus: tuple, n: int, window: int, order: int) -> np.ndarray | None:
    """(window, window) matrix taking a window's samples to the predictions at the next window's samples
    (the least-squares fit of :func:`fit_modulation` at ``order`` per residue class, evaluated ahead)."""
    freqs, sins, _ = _columns(nus, order, n)
    n_col = 1 + freqs.size + int(sins.sum())
    idx = np.arange(window)
    out = np.zeros((window, window))
    for j in range(n):
        c = idx[j::n]
        if c.size < _SAMPLES_PER_COEFFICIENT * n_col:
            return None
        A = _design(c, freqs, sins)
        G = A.T @ A
        G[np.diag_indices_from(G)] += 1e-12 * np.trace(G) / G.shape[0]  # the ridge of _least_squares
        out[np.ix_(c, c)] = _design(c + window, freqs, sins) @ np.linalg.solve(G, A.T)
    return out


def window_samples(nus: np.ndarray, n: int = 1, *, order: int = 2) -> int:
    """The fewest samples of a window that :func:`predict_next_window` can fit at ``order``: n residue classes
    of two samples per coefficient each."""
    freqs, sins, _ = _columns(tuple(float(v) for v in np.asarray(nus, dtype=float).ravel()), int(order), int(n))
    return int(n) * _SAMPLES_PER_COEFFICIENT * (1 + freqs.size + int(sins.sum()))


def predict_next_window(points: np.ndarray, nus: np.ndarray, n: int = 1, *, order: int = 2) -> np.ndarray | None:
    """The samples that follow a window of a mesh-locked, settled motion, predicted from the window.

    The fit of :func:`fit_modulation` (each residue class ``k mod n`` a trigonometric polynomial of total
    order ``order`` in the forcing phases ``2 pi nu_i k``) of the W samples ``points`` (W, d), evaluated at
    the W samples after them. A motion locked to the excitation with period n and settled continues on its
    curve, so the next window's samples differ from the prediction by the fit's truncation only; a
    remnant of the transient, or a frequency of the motion's own, adds to the difference.

    Parameters
    ----------
    points : array_like (W, d)
        Once-per-excitation-period samples; W a multiple of n.
    nus : array_like (k,)
        Modulating frequencies (:func:`modulation_frequencies`), cycles per excitation period.
    n : int
    order : int

    Returns
    -------
    ndarray (W, d) or None
        None if a class has fewer than two samples per coefficient.
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim == 1:
        pts = pts[:, None]
    if pts.shape[0] % n:
        raise ValueError(f"the window's {pts.shape[0]} samples must be a multiple of n = {n}")
    key = tuple(float(v) for v in np.asarray(nus, dtype=float).ravel())
    m = _next_window_map(key, int(n), pts.shape[0], int(order))
    return None if m is None else m @ pts


def lattice_lines(signal: np.ndarray, samples_per_period: int, nus: np.ndarray, n: int = 1, *,
                  max_order: int = LINE_ORDER, rel: float = LINE_RTOL) -> dict:
    """Strong spectral lines of a record and whether each lies on the lattice ``m / n + sum_i n_i nu_i``.

    Parameters
    ----------
    signal : array_like (M,)
        Samples, ``samples_per_period`` per excitation period, over a whole number of periods.
    samples_per_period : int
    nus : array_like (k,)
        Modulating frequencies, cycles per excitation period.
    n : int
        Period of the locked motion (lines at multiples of 1/n of the excitation frequency).
    max_order : int
        Largest total order ``sum |n_i|`` of the lattice lines.
    rel : float
        Local maxima of the Hann-windowed amplitude spectrum above ``rel`` times the largest
        non-constant one are tested.

    Returns
    -------
    dict
        ``resolution`` (cycles per period, one bin), ``lines`` (frequency, amplitude, on_lattice) of
        every tested line, ``unexplained`` (frequency, amplitude) of those off the lattice by more
        than two bins (the Hann main lobe), strongest first.
    """
    x = np.asarray(signal, dtype=float)
    M = x.size
    spp = int(samples_per_period)
    periods = M / spp
    win = np.hanning(M)
    amp = np.abs(np.fft.rfft((x - x.mean()) * win)) * 2.0 / win.sum()
    f = np.arange(amp.size) / periods  # cycles per excitation period
    resolution = 1.0 / periods
    peaks = [i for i in range(2, amp.size - 1) if amp[i] >= amp[i - 1] and amp[i] > amp[i + 1]]
    if not peaks:
        return {"resolution": resolution, "lines": [], "unexplained": []}
    top = max(amp[i] for i in peaks)
    combos = [0.0] + [fc for _, fc in combination_frequencies(nus, max_order)]
    lines = []
    for i in peaks:
        if amp[i] < rel * top:
            continue
        fi = f[i]
        off = min(abs(abs(fi - s * c) - round(abs(fi - s * c) * n) / n) for c in combos for s in (1.0, -1.0))
        lines.append((float(fi), float(amp[i]), bool(off <= 2.0 * resolution)))
    unexplained = sorted(((fi, a) for fi, a, ok in lines if not ok), key=lambda t: -t[1])
    return {"resolution": resolution, "lines": lines, "unexplained": unexplained}


def _strobe_new_frequency(residuals: np.ndarray) -> float | None:
    """Dominant frequency (cycles per excitation period, folded into [0, 1/2]) of fit residuals."""
    r = residuals - residuals.mean(axis=0)
    if r.shape[0] < 8 or not np.any(r):
        return None
    win = np.hanning(r.shape[0])[:, None]
    power = (np.abs(np.fft.rfft(r * win, axis=0)) ** 2).sum(axis=1)
    power[0] = 0.0
    return float(np.argmax(power) / r.shape[0])


def classify_multifrequency(
    points: np.ndarray,
    forcing: Sequence[float],
    *,
    lyapunov: float | None = None,
    lyapunov_error: float | None = None,
    zero_one_K: float | None = None,
    max_period: int = 16,
    rtol: float = 1e-4,
    atol: float | None = None,
    scale: float | None = None,
    curve_rtol: float = CURVE_RTOL,
    max_order: int = MAX_ORDER,
    record: np.ndarray | None = None,
    samples_per_period: int | None = None,
) -> MotionClass:
    """Classify a steady motion of a system forced at the excitation frequency and at ``forcing``.

    Without a modulating frequency (every entry of ``forcing`` a harmonic of the excitation
    frequency, or none) this is :func:`~herringbone.analysis.classify.classify_motion`, unchanged.
    Otherwise, in order:

    1. **locked** (not tried with an exponent over ten times its margin: a locked motion is an
       attracting torus; with a smaller positive one, locking is a contradiction reported as ``"?"``):
       the smallest n <= ``max_period`` for which :func:`fit_modulation` leaves a
       residual (every coordinate) within ``curve_rtol * scale`` and, with a ``record``, no strong
       spectral line off the lattice (:func:`lattice_lines`): kind ``"periodic"``, period n, and
       ``modulation`` its largest modulation amplitude (label ``"P<n>+mod"``); a modulation within
       the period tolerance ``atol`` is none (label ``"P<n>"``);
    2. not locked, with an exponent ``lam`` (error ``e``; ``thr = max(3 e, 1e-3)``): chaotic if
       ``lam > 3 e`` and ``lam > 1e-3``; quasi-periodic if ``|lam| <= thr``; else unresolved;
    3. not locked, with the 0-1 test K: quasi-periodic below 0.2, chaotic above 0.8, else unresolved;
    4. unresolved.

    ``evidence`` holds the numbers (``fit_residual``, ``fit_order``, ``modulation_amplitude``,
    ``first_order_amplitude``, ``new_frequency`` the strongest frequency off the lattice, in cycles
    per excitation period, from the record or, folded into [0, 1/2], from the stroboscopic residuals,
    ``unexplained_lines``), ``rule`` and, for ``"?"``, ``reason``.

    Parameters
    ----------
    points : array_like (N, d) or (N,)
        Stroboscopic points, one per excitation period.
    forcing : sequence of float
        Other forcing frequencies, in cycles per excitation period.
    lyapunov, lyapunov_error, zero_one_K
        As for :func:`~herringbone.analysis.classify.classify_motion` (per excitation period).
    max_period : int
    rtol, atol : float
        Period tolerance (as for classify_motion); ``atol`` also bounds a modulation called none.
    scale : float, optional
        Size of the attractor (the largest range of the coordinates over the whole motion);
        default: the range of the points.
    curve_rtol : float
        Residual of the modulation fit, relative to ``scale``, below which the motion is locked.
    max_order : int
        Largest combination order of the fit.
    record : array_like (M,), optional
        A finely sampled coordinate over whole periods, for the spectral-line test.
    samples_per_period : int, optional
        Of ``record``.

    Returns
    -------
    MotionClass
    """
    nus = modulation_frequencies(forcing)
    if nus.size == 0:
        return classify_motion(points, lyapunov=lyapunov, lyapunov_error=lyapunov_error, zero_one_K=zero_one_K,
                               max_period=max_period, rtol=rtol, atol=atol)
    lam = _optional_finite("lyapunov", lyapunov)
    err = _optional_finite("lyapunov_error", lyapunov_error)
    if err is not None and err < 0.0:
        raise ValueError(f"lyapunov_error must be >= 0, got {lyapunov_error!r}")
    k01 = _optional_finite("zero_one_K", zero_one_K)
    pts = np.asarray(points, dtype=float)
    if pts.ndim == 1:
        pts = pts[:, None]
    size = float(np.ptp(pts, axis=0).max()) if scale is None else float(scale)
    tol_curve = curve_rtol * size + 1e-12
    tol_point = rtol * size + 1e-12 if atol is None else float(atol)
    err0 = 0.0 if err is None else err
    threshold = max(3.0 * err0, LYAPUNOV_ZERO)
    evidence = {"forcing": [float(v) for v in nus], "n_points": int(pts.shape[0]), "max_period": int(max_period),
                "curve_tolerance": tol_curve, "lyapunov": lam, "lyapunov_error": err,
                "lyapunov_threshold": threshold if lam is not None else None, "zero_one_K": k01}
    first_fit = None
    best = None
    # a locked motion is an attracting torus of the stroboscopic map (negative exponent): an exponent
    # ten times beyond its margin excludes it, and only period 1 is fitted (for the evidence)
    positive = lam is not None and lam > 3.0 * err0 and lam > LYAPUNOV_ZERO
    strong = positive and lam > 10.0 * threshold
    for n in range(1, 2 if strong else max_period + 1):
        fit = fit_modulation(pts, nus, n, max_order=max_order)
        if fit is None:
            break
        if first_fit is None:
            first_fit = fit
        worst = float(fit["residual"].max())
        if best is None or worst < best[1]:
            best = (n, worst)
        if worst > tol_curve or strong:
            continue
        if positive:
            return MotionClass("unresolved", None, {
                **evidence, "period": n, "fit_residual": worst, "rule": "locked but positive exponent",
                "reason": f"the points lie on a curve of the forcing phases (period {n}) but the Lyapunov exponent "
                          f"{lam:.3g} +- {err0:.2g} is positive beyond its uncertainty"})
        lines = None
        if record is not None and samples_per_period:
            lines = lattice_lines(record, samples_per_period, nus, n, max_order=min(fit["order"], LINE_ORDER))
            if lines["unexplained"]:
                evidence["unexplained_lines"] = lines["unexplained"][:5]
                evidence["new_frequency"] = lines["unexplained"][0][0]
                continue
        amp = float(fit["modulation"].max())
        ev = {**evidence, "period": n, "fit_order": fit["order"], "fit_residual": worst,
              "modulation_amplitude": amp, "modulation_per_coordinate": fit["modulation"].tolist(),
              "first_order_amplitude": fit["first_order"].tolist(),
              "spectral_lines": None if lines is None else len(lines["lines"])}
        if amp <= tol_point:
            return MotionClass("periodic", n, {**ev, "rule": "stroboscopic period (modulation within the tolerance)"})
        return MotionClass("periodic", n, {**ev, "rule": "locked to the excitation, points on a curve of the "
                                                          "forcing phases"}, modulation=amp)
    if best is not None:
        evidence.update({"best_period": best[0], "fit_residual": best[1]})
    if first_fit is not None and "new_frequency" not in evidence:
        evidence["new_frequency"] = _strobe_new_frequency(first_fit["residuals"])
    off = "the points do not lie on a curve of the forcing phases"
    if first_fit is None:
        return MotionClass("unresolved", None, {**evidence, "rule": "too few points",
                                                "reason": f"{pts.shape[0]} stroboscopic points are too few for a "
                                                          "modulation fit"})
    if lam is not None:
        if lam > 3.0 * err0 and lam > LYAPUNOV_ZERO:
            return MotionClass("chaotic", None, {**evidence, "rule": f"{off}; positive Lyapunov exponent"})
        if abs(lam) <= threshold:
            return MotionClass("quasi-periodic", None, {**evidence, "rule": f"{off}; zero Lyapunov exponent"})
        return MotionClass("unresolved", None, {
            **evidence, "rule": "negative exponent, not locked",
            "reason": f"negative Lyapunov exponent {lam:.3g} but {off} within {curve_rtol:g} of the attractor's "
                      f"size (best residual {best[1] / size if size else float('nan'):.2g} at period {best[0]}): a "
                      f"period above {max_period}, a slow transient or a modulation needing a higher order"})
    if k01 is not None:
        if k01 < K_REGULAR:
            return MotionClass("quasi-periodic", None, {**evidence, "rule": f"{off}; 0-1 test K < 0.2"})
        if k01 > K_CHAOTIC:
            return MotionClass("chaotic", None, {**evidence, "rule": f"{off}; 0-1 test K > 0.8"})
        return MotionClass("unresolved", None, {**evidence, "rule": "0-1 test K inconclusive",
                                                "reason": f"{off} and the 0-1 test gives K = {k01:.2f}, "
                                                          "between 0.2 and 0.8"})
    return MotionClass("unresolved", None, {**evidence, "rule": "no chaos indicator",
                                            "reason": f"{off} and neither a Lyapunov exponent nor a 0-1 test "
                                                      "is available"})
