"""Compiled fixed-step RK4 for any ODE system written as a numba function.

A user system is a ``numba.njit`` function ``f(t, y, p, dy)`` that writes dy/dt of the
state ``y`` (shape (n,)) with parameters ``p`` (shape (n_par,)) into ``dy``. The loop
below integrates P parameter points in parallel (``prange`` over points), the whole
step loop inside the compiled code, with the same recording and divergence contract as
the train kernel (:mod:`herringbone.kernels.train_template`). Nothing from the package is imported.

Numba compiles this loop once per user function (functions are first-class
arguments) and cannot cache such a specialisation on disk; :mod:`herringbone.kernels.specialise`
writes the text of these two functions with ``f`` fixed into a generated module that it can cache,
for any function a module defines at its top level.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

__all__ = ["rk4_run_generic", "rhs_generic"]


@njit(parallel=True)
def rk4_run_generic(f, y, t_start, dt, n_steps, steps_per_period, record_every, out, rec0, diverged_at, step0, limit,
                    params):
    """Advance every column of ``y`` (n, P) by ``n_steps`` RK4 steps of size ``dt[p]`` from ``t_start[p]``.

    Records after every global step s with (s + 1) % record_every == 0 into
    ``out[rec0 + k, :, p]``; checks for non-finite or > ``limit`` states once per
    ``steps_per_period`` steps and at the end, setting ``diverged_at[p]`` to the global step.
    """
    n, P = y.shape
    for p in prange(P):
        if diverged_at[p] >= 0:
            continue
        yy = y[:, p].copy()
        k1 = np.empty(n)
        k2 = np.empty(n)
        k3 = np.empty(n)
        k4 = np.empty(n)
        yt = np.empty(n)
        pp = params[:, p].copy()
        h = dt[p]
        r = rec0
        for m in range(n_steps):
            g = step0 + m
            t = t_start[p] + m * h
            f(t, yy, pp, k1)
            for i in range(n):
                yt[i] = yy[i] + 0.5 * h * k1[i]
            f(t + 0.5 * h, yt, pp, k2)
            for i in range(n):
                yt[i] = yy[i] + 0.5 * h * k2[i]
            f(t + 0.5 * h, yt, pp, k3)
            for i in range(n):
                yt[i] = yy[i] + h * k3[i]
            f(t + h, yt, pp, k4)
            for i in range(n):
                yy[i] += h * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]) / 6.0
            if (g + 1) % record_every == 0:
                if r < out.shape[0]:
                    for i in range(n):
                        out[r, i, p] = yy[i]
                r += 1
            if (g + 1) % steps_per_period == 0 or m == n_steps - 1:
                bad = False
                for i in range(n):
                    if not (abs(yy[i]) <= limit):
                        bad = True
                if bad:
                    diverged_at[p] = g
                    break
        for i in range(n):
            y[i, p] = yy[i]


@njit
def rhs_generic(f, t, y, params):
    """dy/dt of every column: t (P,), y (n, P), params (n_par, P)."""
    n, P = y.shape
    dy = np.empty((n, P))
    tmp = np.empty(n)
    for p in range(P):
        f(t[p], y[:, p].copy(), params[:, p].copy(), tmp)
        dy[:, p] = tmp
    return dy
