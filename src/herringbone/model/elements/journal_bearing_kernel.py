"""Kernel side of the journal bearing family (the law of :mod:`herringbone.model.elements.journal_bearing`).

No time-dependent terms (no phase angles, empty levels); the film force of each bearing is
evaluated point by point from the state. Contract: :mod:`herringbone.kernels.codegen`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit

from ...kernels.kernel_util import FASTMATH, cols
from .base import FamilyBlock
from .packing import same, stack
from .steady_kernel import fill, levels, n_rates, rates  # noqa: F401  (no time-dependent terms)

__all__ = ["FIELDS", "pack", "block_local", "n_rates", "rates", "levels", "fill", "accumulate"]

#: dof (B, 2) int64, cj, clear (B, P), speed_ratio (B,).
FIELDS = ("dof", "cj", "clear", "speed_ratio")


def pack(blocks: Sequence[FamilyBlock]) -> tuple:
    """The journal bearings of P points as kernel arrays (fields :data:`FIELDS`)."""
    return (same(blocks, "journal bearing DOFs", lambda b: b.dof, np.int64), stack([b.per_point["cj"] for b in blocks]),
            stack([b.per_point["clear"] for b in blocks]),
            same(blocks, "journal speed_ratio", lambda b: b.shared["speed_ratio"], float))


@njit(cache=True)
def block_local(p0, nb, jb, glob):
    """Block-local cj, 1/c and the shaft speeds speed_ratio omega_e of each point (B, nb)."""
    omega = glob[3]
    ratio = jb[3]
    speed = np.empty((ratio.shape[0], nb))
    for b in range(ratio.shape[0]):
        for p in range(nb):
            speed[b, p] = ratio[b] * omega[p0 + p]
    return (jb[0], cols(jb[1], p0, nb), cols(jb[2], p0, nb), speed)


@njit(inline="always", cache=True, fastmath=FASTMATH)
def _film(ex, ey, dex, dey, w):
    """Film force on the journal over C (see journal_bearing.film_force); 0 at the centre."""
    e2 = ex * ex + ey * ey
    if e2 == 0.0:
        return 0.0, 0.0
    e = math.sqrt(e2)
    g = 1.0 - e2
    sg = math.sqrt(g)
    rad = ex * dex + ey * dey
    crs = ex * dey - ey * dex
    wt = w * e2 - 2.0 * crs
    s = 1.0 if wt >= 0.0 else -1.0
    fr = -(abs(wt) / (g * g) + math.pi * (rad / e) * (1.0 + 2.0 * e2) / (2.0 * g * g * sg))
    ft = math.pi * wt / (4.0 * e * g * sg) + 2.0 * s * rad / (g * g)
    return (fr * ex - ft * ey) / e, (fr * ey + ft * ex) / e


@njit(inline="always", cache=True, fastmath=FASTMATH)
def accumulate(nb, Y, si, n, acc, t1, t2, lv, jb, lev):
    """acc += the film force on each journal (acc -= the restoring force)."""
    dof, cj, clear, speed = jb
    for b in range(dof.shape[0]):
        ix = dof[b, 0]
        iy = dof[b, 1]
        for p in range(nb):
            c = clear[b, p]
            fx, fy = _film(Y[si, ix, p] / c, Y[si, iy, p] / c, Y[si, n + ix, p] / c, Y[si, n + iy, p] / c,
                           speed[b, p])
            acc[ix, p] += cj[b, p] * fx
            acc[iy, p] += cj[b, p] * fy
