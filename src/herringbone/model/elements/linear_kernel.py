"""Kernel side of the linear element table (always present in a train; not a family block).

``pack`` stacks the tables of a batch's points; :func:`block_local` and :func:`accumulate` are
inlined into the generated kernel (:mod:`herringbone.kernels.codegen`). The arithmetic is that of
the single kernel it replaced (kernels/train_rk4.py, removed) operation for operation (bit-identical trajectories).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from ...kernels.kernel_util import FASTMATH, cols
from .linear import LinearTable
from .packing import same, stack

__all__ = ["FIELDS", "pack", "block_local", "accumulate"]

#: i, j (E,) int64 (j = -1 ground), gi, gj (E,), k, c (E, P).
FIELDS = ("i", "j", "gi", "gj", "k", "c")


def pack(tables: Sequence[LinearTable]) -> tuple:
    """The linear tables of P points as kernel arrays (fields :data:`FIELDS`)."""
    E, P = len(tables[0].names), len(tables)
    return (same(tables, "linear i", lambda t: t.i, np.int64), same(tables, "linear j", lambda t: t.j, np.int64),
            same(tables, "linear gi", lambda t: t.gi, float), same(tables, "linear gj", lambda t: t.gj, float),
            stack([t.k for t in tables]).reshape(E, P), stack([t.c for t in tables]).reshape(E, P))


@njit(cache=True)
def block_local(p0, nb, lin):
    """Block-local copies of k and c; elements between DOFs of one scale hold k gi^2, c gi^2."""
    li, lj, gi, gj = lin[0], lin[1], lin[2], lin[3]
    lk = cols(lin[4], p0, nb)
    lc = cols(lin[5], p0, nb)
    for e in range(li.shape[0]):
        if lj[e] < 0 or gj[e] == -gi[e]:  # elementwise form of the right-hand side: k gi^2, c gi^2
            s2 = gi[e] * gi[e]
            for p in range(nb):
                lk[e, p] *= s2
                lc[e, p] *= s2
    return (li, lj, gi, gj, lk, lc)


@njit(inline="always", cache=True, fastmath=FASTMATH)
def accumulate(nb, Y, si, n, acc, lin):
    """acc -= the linear elements' forces, state Y[si] (2 n, nb)."""
    li, lj, gi, gj, lk, lc = lin
    for e in range(li.shape[0]):
        i = li[e]
        j = lj[e]
        a = gi[e]
        bcoef = gj[e]
        if j < 0:  # to ground: lk, lc hold k gi^2, c gi^2 (block-local)
            for p in range(nb):
                acc[i, p] -= lk[e, p] * Y[si, i, p] + lc[e, p] * Y[si, n + i, p]
        elif bcoef == -a:  # two DOFs of the same scale: lk, lc hold k gi^2, c gi^2
            for p in range(nb):
                f = lk[e, p] * (Y[si, i, p] - Y[si, j, p]) + lc[e, p] * (Y[si, n + i, p] - Y[si, n + j, p])
                acc[i, p] -= f
                acc[j, p] += f
        else:  # different scales (a coupling between shafts): lk, lc hold k, c
            for p in range(nb):
                u = a * Y[si, i, p] + bcoef * Y[si, j, p]
                ud = a * Y[si, n + i, p] + bcoef * Y[si, n + j, p]
                f = lk[e, p] * u + lc[e, p] * ud
                acc[i, p] -= a * f
                acc[j, p] -= bcoef * f
