"""The one-DOF oscillators of the package as one compiled law: direct integration and monodromy matrices.

The reduced torsional gear model (docs/model.md §8), its cubic fit and the Duffing oscillator are all::

    x'' + c x' + k x + (1 + kappa cos psi) (a_dz g_b(x) + a1 x + a3 x^3) = f0 + f cos psi,   psi = w t,

with the dead zone ``g_b(x) = x - clip(x, -b, b)``. :class:`ScalarLaw` holds the coefficients as a named
record; :func:`scalar_oscillator` is the right-hand side in the form of :mod:`herringbone.kernels.generic_rk4`
(``f(t, y, p, dy)``), for the state ``(x, v)`` (2 components) or the state with its fundamental matrix
``(x, v, Phi_00, Phi_01, Phi_10, Phi_11)`` (6 components; ``Phi' = [[0, 1], [-a, -c]] Phi`` with
``a = k + (1 + kappa cos psi) (a_dz [|x| > b] + a1 + 3 a3 x^2)``). The same compiled function thus serves
the direct-integration sweeps and the Floquet analysis of a branch (:func:`variational_flow`), through the
package's one compiled RK4 loop for user systems (``rk4_run_generic``, with this function compiled in and
cached on disk by :mod:`herringbone.kernels.specialise`).
"""

from __future__ import annotations

import math
from dataclasses import astuple, dataclass

import numpy as np
from numba import njit

from ..kernels.specialise import rk4_run
from ..kernels.threads import threads_for

__all__ = ["ScalarLaw", "scalar_oscillator", "variational_flow", "N_PARAMS"]

#: Length of a parameter column: the nine coefficients of :class:`ScalarLaw` and the frequency w.
N_PARAMS = 10


@dataclass(frozen=True)
class ScalarLaw:
    """Coefficients of ``x'' + c x' + k x + (1 + kappa cos psi)(a_dz g_b(x) + a1 x + a3 x^3) = f0 + f cos psi``.

    All dimensionless (the package's reduced time); ``b >= 0`` is the half backlash of the dead zone.
    """

    c: float = 0.0
    k: float = 0.0
    kappa: float = 0.0
    a_dz: float = 0.0
    b: float = 0.0
    a1: float = 0.0
    a3: float = 0.0
    f0: float = 0.0
    f: float = 0.0

    def params(self, w) -> np.ndarray:
        """Parameter columns (N_PARAMS, P) of :func:`scalar_oscillator` at the frequencies ``w`` (P,)."""
        w = np.atleast_1d(np.asarray(w, dtype=float))
        head = np.repeat(np.array(astuple(self), dtype=float)[:, None], w.size, axis=1)
        return np.vstack([head, w[None, :]])


@njit(cache=True)
def scalar_oscillator(t, y, p, dy):
    """dy/dt of ``(x, v)`` or of ``(x, v, Phi)`` (Phi row-major 2 x 2); p as :meth:`ScalarLaw.params`."""
    c, k, kappa, a_dz, b, a1, a3, f0, f, w = p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9]
    x = y[0]
    cs = math.cos(w * t)
    mod = 1.0 + kappa * cs
    g = x - min(max(x, -b), b)
    dy[0] = y[1]
    dy[1] = f0 + f * cs - c * y[1] - k * x - mod * (a_dz * g + a1 * x + a3 * x * x * x)
    if y.shape[0] > 2:
        a = k + mod * (a_dz * (1.0 if abs(x) > b else 0.0) + a1 + 3.0 * a3 * x * x)
        dy[2] = y[4]
        dy[3] = y[5]
        dy[4] = -a * y[2] - c * y[4]
        dy[5] = -a * y[3] - c * y[5]


def variational_flow(law: ScalarLaw, w: np.ndarray, y0: np.ndarray, nu: int, steps: int):
    """RK4 over one period ``2 pi nu / w`` of P orbits and their fundamental matrices, compiled.

    Parameters
    ----------
    law : ScalarLaw
    w : ndarray (P,)
        Excitation frequencies.
    y0 : ndarray (2, P)
        Initial states (x, v).
    nu : int
        Periods of the excitation per period of the orbit.
    steps : int
        RK4 steps per orbit period.

    Returns
    -------
    y_T : ndarray (2, P)
    phi_T : ndarray (P, 2, 2)
        Monodromy matrices in the state order (x, v).
    """
    w = np.asarray(w, dtype=float).reshape(-1)
    P = w.size
    Y = np.zeros((6, P))
    Y[:2] = np.asarray(y0, dtype=float).reshape(2, P)
    Y[2] = Y[5] = 1.0
    dt = 2.0 * np.pi * nu / (w * steps)
    out = np.empty((0, 6, P))
    diverged = np.full(P, -1, dtype=np.int64)
    with threads_for(P, steps):
        rk4_run(scalar_oscillator, Y, np.zeros(P), dt, int(steps), int(steps), int(steps) + 1, out, 0,
                diverged, 0, np.inf, law.params(w))
    Y[:, diverged >= 0] = np.nan  # the loop stops a point at a non-finite state: its flow is undefined
    return Y[:2].copy(), Y[2:].T.reshape(P, 2, 2).copy()
