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

The first n that passes is reported; it may be a multiple of the motion's period (a transient that spirals
in may pass at n = 7 before n = 1 when its rotation per period is close to 2 pi / 7); the recorded points
decide the period (:func:`herringbone.analysis.classify.classify_motion`). tol is ``rtol`` times the
attractor's size (the largest range of any observable over every sample of the last block, as the motion
classifier's tolerance) plus 1e-12. Quasi-periodic and
chaotic motion never passes, and runs to the maximum transient.
"""

from __future__ import annotations

import numpy as np

__all__ = ["settled_period"]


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
