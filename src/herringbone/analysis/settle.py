"""When has a transient settled? A test on stroboscopic (Poincaré) points, for early-ending transients.

A sweep with continuation starts each parameter value from the state of its neighbour, which is
already close to the new attractor, so most of a fixed transient is wasted on a point that settled
long ago. :func:`settled_period` decides, from the stroboscopic points integrated so far, whether
the motion has settled onto a period-n orbit (n = 1 .. ``max_period``) and the transient may end.

The test, for each n, on the distances d_k = max over observables |x_k - x_{k-n}| between
stroboscopic points n periods apart, over the last two blocks of ``block`` periods:

* ``last`` = max of d over the last block, ``prev`` = max over the block before it;
* at round-off (``last <= 1e-3 tol``) the orbit has settled;
* otherwise the remnant of the transient must be shrinking (``last < prev``): taking it as a
  geometric decay, r = (last / prev)^(n / block) per n periods (at most 0.999), the distance of the
  newest point from the settled orbit is at most about ``last r / (1 - r)``, and the orbit has
  settled when that is <= tol;

Under forcing at frequencies incommensurate with the excitation (a gear train's ball-pass frequencies),
no motion is strictly periodic and the test above never passes. :func:`settled_modulated` tests
instead whether the motion is locked to the excitation with period n and a modulation, and settled: each
of three consecutive windows of W samples (W = n x twice the coefficients of the modulation fit of
:func:`~herringbone.analysis.multifrequency.predict_next_window`) predicts the next, and with ``prev`` the
largest error of predicting the second window from the first and ``last`` of the third from the second,
the motion has settled when ``last <= tol`` and either it no longer shrinks (``last >= prev``: the fit's
own truncation, the floor) or, taking the remnant as decaying geometrically at r = last / prev per
window, the error and all that is still to come, ``last / (1 - r)``, is within tol. tol is ``rtol``
times the attractor's size: the truncation floor of a low-order fit is about 1e-4 of the size for the
paper's train, so this test takes an rtol near the motion classifier's own curve tolerance (1e-3), not
the 1e-6 of the periodic test.

The first n that passes is reported; it may be a multiple of the motion's period (a transient that spirals
in may pass at n = 7 before n = 1 when its rotation per period is close to 2 pi / 7); the recorded points
decide the period (:func:`herringbone.analysis.classify.classify_motion`). tol is ``rtol`` times the
attractor's size (the largest range of any observable over every sample of the last block, as the motion
classifier's tolerance) plus 1e-12. Quasi-periodic and
chaotic motion never passes, and runs to the maximum transient.
"""

from __future__ import annotations

import numpy as np

from .multifrequency import predict_next_window, window_samples

#: Total order of the modulation fit of :func:`settled_modulated`.
MODULATED_ORDER = 2
#: Largest period n that :func:`settled_modulated` tests (its windows grow with n).
MODULATED_MAX_PERIOD = 4

__all__ = ["settled_period", "settled_modulated", "modulated_window", "MODULATED_ORDER", "MODULATED_MAX_PERIOD"]


def settled_period(history: np.ndarray, span: float, *, rtol: float, block: int, max_period: int) -> int:
    """The smallest period n <= ``max_period`` onto which the stroboscopic points have settled, or 0.

    Parameters
    ----------
    history : ndarray (k, m)
        Stroboscopic points, oldest first, of m observables (k >= 2 ``block`` + n is needed to test n).
    span : float
        Size of the attractor (largest range of the observables over the last block's samples).
    rtol : float
        Tolerance relative to ``span``.
    block : int
        Periods per block (>= 1).
    max_period : int

    Returns
    -------
    int
        n, or 0 while not settled.
    """
    h = np.asarray(history, dtype=float)
    tol = rtol * float(span) + 1e-12
    k = h.shape[0]
    top = min(max_period, k - 2 * block)  # the largest n with enough points
    if top < 1:
        return 0
    n_all = np.arange(1, top + 1)
    rows = np.arange(k - 2 * block, k)
    d = np.abs(h[rows][None] - h[rows[None, :] - n_all[:, None]]).max(axis=2)  # (top, 2 block)
    finite = np.isfinite(d).all(axis=1)
    last, prev = d[:, block:].max(axis=1), d[:, :block].max(axis=1)
    for j, n in enumerate(n_all):
        if not finite[j]:
            return 0
        lj, pj = float(last[j]), float(prev[j])
        if lj <= 1e-3 * tol:
            return int(n)
        if lj >= pj:
            continue
        r = min((lj / pj) ** (n / block), 0.999)
        if lj * r / (1.0 - r) <= tol:
            return int(n)
    return 0


def modulated_window(nus: np.ndarray, n: int) -> int:
    """Samples per window of :func:`settled_modulated` for period n: the fewest its fit at
    :data:`MODULATED_ORDER` needs (:func:`~herringbone.analysis.multifrequency.window_samples`)."""
    return window_samples(nus, n, order=MODULATED_ORDER)


def settled_modulated(history: np.ndarray, span: float, nus: np.ndarray, *, rtol: float, max_period: int) -> int:
    """The smallest period n <= min(``max_period``, :data:`MODULATED_MAX_PERIOD`) onto which the motion has
    settled, locked to the excitation and modulated at the frequencies ``nus``, or 0 (module docstring).

    Parameters
    ----------
    history : ndarray (k, m)
        Stroboscopic points, oldest first (k >= 3 :func:`modulated_window` (nus, n) is needed to test n).
    span : float
        Size of the attractor.
    nus : ndarray (j,)
        Modulating frequencies, cycles per excitation period
        (:func:`~herringbone.analysis.multifrequency.modulation_frequencies`), at least one.
    rtol : float
        Tolerance relative to ``span``.
    max_period : int
    """
    h = np.asarray(history, dtype=float)
    tol = rtol * float(span) + 1e-12
    k = h.shape[0]
    for n in range(1, min(max_period, MODULATED_MAX_PERIOD) + 1):
        w = modulated_window(nus, n)
        if k < 3 * w:
            break
        a, b, c = h[k - 3 * w:k - 2 * w], h[k - 2 * w:k - w], h[k - w:]
        pa = predict_next_window(a, nus, n, order=MODULATED_ORDER)
        pb = predict_next_window(b, nus, n, order=MODULATED_ORDER)
        if pa is None or pb is None:
            continue
        prev, last = float(np.abs(b - pa).max()), float(np.abs(c - pb).max())
        if not (np.isfinite(prev) and np.isfinite(last)):
            return 0
        if last > tol:
            continue
        if last >= prev:
            return n
        r = min(last / prev, 0.999)
        if last / (1.0 - r) <= tol:
            return n
    return 0

