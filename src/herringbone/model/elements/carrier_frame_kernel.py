"""Kernel side of the carrier frame's inertial terms (:mod:`herringbone.model.elements.carrier_frame`).

No time-dependent terms (no phase angles, empty levels). Per block, the carrier speed of each point
is Omega_c / omega_n = rate omega_e; with d = (x + a_x u_c, y + a_y u_c) (u_c the carrier's rotation
coordinate of a planet; none for a central member) each body gets acc += m (2 Omega_c y' + Omega_c^2 d_x)
on x, acc += m (-2 Omega_c x' + Omega_c^2 d_y) on y and a planet acc += m Omega_c^2 (a_x d_x + a_y d_y)
on u_c (minus the family's restoring force). Contract: :mod:`herringbone.kernels.codegen`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from ...kernels.kernel_util import FASTMATH
from .base import FamilyBlock
from .packing import same, stack
from .steady_kernel import fill, levels, n_rates, rates  # noqa: F401  (no time-dependent terms)

__all__ = ["FIELDS", "pack", "block_local", "n_rates", "rates", "levels", "fill", "accumulate"]

#: dof (B, 3) int64 (x, y, carrier rotation or -1), m (B, P), rate (B,), a (B, 2).
FIELDS = ("dof", "m", "rate", "a")


def pack(blocks: Sequence[FamilyBlock]) -> tuple:
    """The carrier frame terms of P points as kernel arrays (fields :data:`FIELDS`)."""
    return (same(blocks, "carrier frame DOFs", lambda b: b.dof, np.int64), stack([b.per_point["m"] for b in blocks]),
            same(blocks, "carrier frame rate", lambda b: b.shared["rate"], float),
            same(blocks, "carrier frame a", lambda b: b.shared["a"], float))


@njit(cache=True)
def block_local(p0, nb, cf, glob):
    """Per body and point: g = 2 m Omega_c and c = m Omega_c^2 (B, nb)."""
    omega = glob[3]
    m, rate = cf[1], cf[2]
    B = rate.shape[0]
    g = np.empty((B, nb))
    c = np.empty((B, nb))
    for b in range(B):
        for p in range(nb):
            w = rate[b] * omega[p0 + p]
            mm = m[b, p0 + p]
            g[b, p] = 2.0 * mm * w
            c[b, p] = mm * w * w
    return (cf[0], g, c, cf[3])


@njit(inline="always", cache=True, fastmath=FASTMATH)
def accumulate(nb, Y, si, n, acc, t1, t2, lv, cf, lev):
    """acc -= the frame's restoring force of every body."""
    dof, g, c, a = cf
    for b in range(dof.shape[0]):
        ix = dof[b, 0]
        iy = dof[b, 1]
        it = dof[b, 2]
        if it < 0:
            for p in range(nb):
                acc[ix, p] += g[b, p] * Y[si, n + iy, p] + c[b, p] * Y[si, ix, p]
                acc[iy, p] += c[b, p] * Y[si, iy, p] - g[b, p] * Y[si, n + ix, p]
        else:
            ax = a[b, 0]
            ay = a[b, 1]
            for p in range(nb):
                u = Y[si, it, p]
                dx = Y[si, ix, p] + ax * u
                dy = Y[si, iy, p] + ay * u
                acc[ix, p] += g[b, p] * Y[si, n + iy, p] + c[b, p] * dx
                acc[iy, p] += c[b, p] * dy - g[b, p] * Y[si, n + ix, p]
                acc[it, p] += c[b, p] * (ax * dx + ay * dy)
