"""Kernel side of the rolling planet bearings (:mod:`herringbone.model.elements.planet_rolling`).

Per bearing and point: d = G q - e0 and d' = G q' over its five DOFs, then the radial rolling-element law of
:mod:`.rolling_kernel` on d at the directions phi_k = theta_0 + pi + 2 pi k / Z + rho psi (one phase angle per
bearing: rate rho, offset theta_0 + pi), delta_k = d . (cos phi_k, sin phi_k) - c_r, Q_k = K_n [delta_k]_+^n
(the exponent 3/2 as d sqrt(d), any other as a power), and acc -= G^T (sum_k Q_k (cos, sin) + c d').
:func:`.rolling_kernel.accumulate` reads x and y from two state entries and so cannot take a computed d; the
contact loop is written here with the same arithmetic per element (it leaves the station bearings' kernel, and
so the paper preset's bits, untouched). Contract: :mod:`herringbone.kernels.codegen`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit

from ...kernels.kernel_util import FASTMATH, cols
from .base import FamilyBlock
from .packing import same, stack
from .rolling_kernel import element_tables

__all__ = ["FIELDS", "pack", "block_local", "n_rates", "rates", "levels", "fill", "accumulate"]

#: dof (B, 5) int64, g (B, 2, 5, P), kn, clear, c (B, P), e0 (B, 2, P), exp (B,), n_balls (B,) int64,
#: cage_ratio, cage_phase (B,), c0, s0 (B, Z) cos and sin of 2 pi k / Z.
FIELDS = ("dof", "g", "kn", "clear", "c", "e0", "exp", "n_balls", "cage_ratio", "cage_phase", "c0", "s0")


def pack(blocks: Sequence[FamilyBlock]) -> tuple:
    """The rolling planet bearings of P points as kernel arrays (fields :data:`FIELDS`)."""
    out = {"dof": same(blocks, "planet bearing DOFs", lambda b: b.dof, np.int64)}
    for k in ("g", "kn", "clear", "c", "e0"):
        out[k] = stack([b.per_point[k] for b in blocks])
    for k in ("exp", "cage_ratio", "cage_phase"):
        out[k] = same(blocks, k, lambda b, k=k: b.shared[k], float)
    nb = same(blocks, "n_balls", lambda b: b.shared["n_balls"], np.int64)
    out["n_balls"] = nb
    out["c0"], out["s0"] = element_tables(nb)
    return tuple(out[f] for f in FIELDS)


@njit(cache=True)
def block_local(p0, nb, pr, glob):
    """Block-local copies of the per-point arrays, and scratch (6, nb) for d, d' and the force."""
    return (pr[0], cols(pr[1], p0, nb), cols(pr[2], p0, nb), cols(pr[3], p0, nb), cols(pr[4], p0, nb),
            cols(pr[5], p0, nb), pr[6], pr[7], pr[8], pr[9], pr[10], pr[11], np.zeros((6, nb)))


@njit(cache=True)
def n_rates(pr):
    """One cage angle per bearing."""
    return pr[0].shape[0]


@njit(cache=True)
def rates(pr, w, o, r0):
    """w[r0 + b] = rho, o[r0 + b] = theta_0 + pi of bearing b."""
    for b in range(pr[0].shape[0]):
        w[r0 + b] = pr[8][b]
        o[r0 + b] = pr[9][b] + math.pi


@njit(cache=True)
def levels(nlev, nb, pr):
    """cos and sin (nlev, B, Z) of the law's directions phi_k at ``nlev`` time levels."""
    z = max(pr[10].shape[1], 1)
    return (np.empty((nlev, pr[0].shape[0], z)), np.empty((nlev, pr[0].shape[0], z)))


@njit(inline="always", cache=True, fastmath=FASTMATH)
def fill(nb, lv, cc, cs, r0, pr, lev):
    """Time level lv: cos and sin of phi_k = (cage angle + pi) + 2 pi k / Z of every bearing."""
    bcb, bsb = lev
    n_balls, c0, s0 = pr[7], pr[10], pr[11]
    for bb in range(pr[0].shape[0]):
        ca = cc[r0 + bb]
        sa = cs[r0 + bb]
        for i in range(n_balls[bb]):
            bcb[lv, bb, i] = ca * c0[bb, i] - sa * s0[bb, i]
            bsb[lv, bb, i] = sa * c0[bb, i] + ca * s0[bb, i]


@njit(inline="always", cache=True, fastmath=FASTMATH)
def accumulate(nb, Y, si, n, acc, t1, t2, lv, pr, lev):
    """acc -= G^T (F(d) + c d') of every rolling planet bearing (module docstring)."""
    bc, bs = lev
    dof, g, kn, clear, c, e0, exps, n_balls, scr = pr[0], pr[1], pr[2], pr[3], pr[4], pr[5], pr[6], pr[7], pr[12]
    for b in range(dof.shape[0]):
        for p in range(nb):
            scr[0, p] = -e0[b, 0, p]
            scr[1, p] = -e0[b, 1, p]
            scr[2, p] = 0.0
            scr[3, p] = 0.0
            scr[4, p] = 0.0
            scr[5, p] = 0.0
        for k in range(5):
            d = dof[b, k]
            for p in range(nb):
                scr[0, p] += g[b, 0, k, p] * Y[si, d, p]
                scr[1, p] += g[b, 1, k, p] * Y[si, d, p]
                scr[2, p] += g[b, 0, k, p] * Y[si, n + d, p]
                scr[3, p] += g[b, 1, k, p] * Y[si, n + d, p]
        ex = exps[b]
        for i in range(n_balls[b]):
            cb = bc[lv, b, i]
            sb = bs[lv, b, i]
            if ex == 1.5:
                for p in range(nb):
                    dl = scr[0, p] * cb + scr[1, p] * sb - clear[b, p]
                    dl = dl if dl > 0.0 else 0.0
                    f = kn[b, p] * dl * math.sqrt(dl)
                    scr[4, p] += f * cb
                    scr[5, p] += f * sb
            else:
                for p in range(nb):
                    dl = scr[0, p] * cb + scr[1, p] * sb - clear[b, p]
                    f = kn[b, p] * dl**ex if dl > 0.0 else 0.0
                    scr[4, p] += f * cb
                    scr[5, p] += f * sb
        for p in range(nb):
            scr[4, p] += c[b, p] * scr[2, p]
            scr[5, p] += c[b, p] * scr[3, p]
        for k in range(5):
            d = dof[b, k]
            for p in range(nb):
                acc[d, p] -= g[b, 0, k, p] * scr[4, p] + g[b, 1, k, p] * scr[5, p]
