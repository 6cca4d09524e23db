"""Kernel side of the rolling bearings (ball and roller families): packer and compiled block functions.

delta_k = x cos(theta_k) + y sin(theta_k) - c_r, Q_k = K_n [delta_k]_+^n, theta_k = theta_0 +
2 pi k / Z + rho psi (docs/model.md §5; :mod:`herringbone.model.elements.rolling`). The exponent
3/2 is evaluated as d sqrt(d), any other as a power. Rolling elements that cannot touch for any
point of a block are skipped (a bound with a margin far above round-off, so a skipped force is
exactly 0). The arithmetic is that of the single kernel it replaced (kernels/train_rk4.py, removed) operation for operation.
The family modules ``ball_bearing_kernel`` and ``roller_bearing_kernel`` re-export these.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit

from ...kernels.kernel_util import FASTMATH, cols
from .base import FamilyBlock
from .packing import same, stack

__all__ = ["FIELDS", "pack", "block_local", "n_rates", "rates", "levels", "fill", "accumulate"]

#: dof (B, 2) int64, kn, clear (B, P), exp (B,), n_balls (B,) int64, cage_ratio, cage_phase (B,),
#: c0, s0 (B, Z) cos and sin of 2 pi k / Z.
FIELDS = ("dof", "kn", "clear", "exp", "n_balls", "cage_ratio", "cage_phase", "c0", "s0")


def pack(blocks: Sequence[FamilyBlock]) -> tuple:
    """The bearings of P points as kernel arrays (fields :data:`FIELDS`)."""
    out = {"dof": same(blocks, "bearing DOFs", lambda b: b.dof, np.int64)}
    for k in ("kn", "clear"):
        out[k] = stack([b.per_point[k] for b in blocks])
    for k in ("exp", "cage_ratio", "cage_phase"):
        out[k] = same(blocks, k, lambda b, k=k: b.shared[k], float)
    nb = same(blocks, "n_balls", lambda b: b.shared["n_balls"], np.int64)
    out["n_balls"] = nb
    out["c0"], out["s0"] = element_tables(nb)
    return tuple(out[f] for f in FIELDS)


def element_tables(n_balls: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """cos and sin of 2 pi k / Z of every bearing's elements, (B, max Z), zero beyond each bearing's Z."""
    c0 = np.zeros((len(n_balls), int(n_balls.max(initial=1))))
    s0 = np.zeros_like(c0)
    for b, z in enumerate(n_balls):
        ang = 2.0 * np.pi * np.arange(z) / z
        c0[b, :z], s0[b, :z] = np.cos(ang), np.sin(ang)
    return c0, s0


@njit(cache=True)
def block_local(p0, nb, ball, glob):
    """Block-local copies, plus the smallest clearance of each bearing over the block."""
    clear = cols(ball[2], p0, nb)
    cmin = np.empty(clear.shape[0])
    for b in range(clear.shape[0]):
        c = clear[b, 0]
        for p in range(1, nb):
            c = min(c, clear[b, p])
        cmin[b] = c
    return (ball[0], cols(ball[1], p0, nb), clear, ball[3], ball[4], ball[5], ball[6], ball[7], ball[8], cmin)


@njit(cache=True)
def n_rates(ball):
    """One cage angle per bearing."""
    return ball[0].shape[0]


@njit(cache=True)
def rates(ball, w, o, r0):
    """w[r0 + b] = the cage ratio, o[r0 + b] = the cage phase of bearing b."""
    for b in range(ball[0].shape[0]):
        w[r0 + b] = ball[5][b]
        o[r0 + b] = ball[6][b]


@njit(cache=True)
def levels(nlev, nb, ball):
    """The rolling-element direction cosines and sines (nlev, B, Z) of ``nlev`` time levels."""
    z = max(ball[7].shape[1], 1)
    return (np.empty((nlev, ball[0].shape[0], z)), np.empty((nlev, ball[0].shape[0], z)))


@njit(inline="always", cache=True, fastmath=FASTMATH)
def fill(nb, lv, cc, cs, r0, ball, lev):
    """Time level lv: cos and sin of every rolling element's angle (cage angle + 2 pi k / Z)."""
    bcb, bsb = lev
    bdof, kn, clear, ex, n_balls, cage_ratio, cage_phase, c0, s0, cmin = ball
    for bb in range(bdof.shape[0]):
        ca = cc[r0 + bb]
        sa = cs[r0 + bb]
        for i in range(n_balls[bb]):
            bcb[lv, bb, i] = ca * c0[bb, i] - sa * s0[bb, i]
            bsb[lv, bb, i] = sa * c0[bb, i] + ca * s0[bb, i]


@njit(inline="always", cache=True, fastmath=FASTMATH)
def accumulate(nb, Y, si, n, acc, t1, t2, lv, brg, lev):
    """acc -= the rolling-element forces of every bearing (Eqs. 16-21 corrected); t1 (nb,) scratch."""
    bc, bs = lev
    dof, kn, clear, exps, n_balls, cage_ratio, cage_phase, c0, s0, cmin = brg
    for b in range(dof.shape[0]):
        ix = dof[b, 0]
        iy = dof[b, 1]
        cx = Y[si, ix, 0]
        cy = Y[si, iy, 0]
        rho = 0.0
        cm = cmin[b]
        if nb > 1:
            for p in range(nb):
                dx = Y[si, ix, p] - cx
                dz = Y[si, iy, p] - cy
                t1[p] = dx * dx + dz * dz
            # the max of non-negative doubles is the max of their bit patterns (an integer max vectorises)
            ti = t1.view(np.int64)
            mx = ti[0]
            for p in range(nb):
                mx = max(mx, ti[p])
            ti[0] = mx
            rho = math.sqrt(t1[0])
        lim = cm - rho - 1e-9 * (abs(cx) + abs(cy) + rho + abs(cm))
        ex = exps[b]
        for i in range(n_balls[b]):
            cb = bc[lv, b, i]
            sb = bs[lv, b, i]
            if cx * cb + cy * sb < lim:
                continue  # out of contact for every point of the block
            if ex == 1.5:
                for p in range(nb):
                    d = Y[si, ix, p] * cb + Y[si, iy, p] * sb - clear[b, p]
                    d = d if d > 0.0 else 0.0
                    f = kn[b, p] * d * math.sqrt(d)
                    acc[ix, p] -= f * cb
                    acc[iy, p] -= f * sb
            else:
                for p in range(nb):
                    d = Y[si, ix, p] * cb + Y[si, iy, p] * sb - clear[b, p]
                    f = kn[b, p] * d**ex if d > 0.0 else 0.0
                    acc[ix, p] -= f * cb
                    acc[iy, p] -= f * sb
