"""Kernel side of the helical mesh family: packer and compiled block functions.

The contract of a family kernel module is described in :mod:`herringbone.kernels.codegen`.
Time-dependent terms of helix h (kappa(r psi), e sin(r psi + phi)) use the phase rate r = the
helix's frequency ratio; the dead-zone force kappa g(delta) + c delta' (docs/model.md §3-4).
The arithmetic is that of the single kernel it replaced (kernels/train_rk4.py, removed) operation for operation.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from ...kernels.kernel_util import FASTMATH, cols
from .base import FamilyBlock
from .packing import same, stack

__all__ = ["FIELDS", "pack", "block_local", "n_rates", "rates", "levels", "fill", "accumulate"]

#: dof (H, 8) int64, g (H, 8, P), kap0 (H, P), kap_a, kap_b (H, L, P), c, b, te_amp, e0 (H, P),
#: te_phase (H,), contact_only (H,) int64, freq_ratio (H,).
FIELDS = ("dof", "g", "kap0", "kap_a", "kap_b", "c", "b", "te_amp", "e0", "te_phase", "contact_only", "freq_ratio")


def pack(blocks: Sequence[FamilyBlock]) -> tuple:
    """The helices of P points as kernel arrays (fields :data:`FIELDS`)."""
    out = {"dof": same(blocks, "mesh DOFs", lambda b: b.dof, np.int64)}
    for k in ("g", "kap0", "kap_a", "kap_b", "c", "b", "te_amp", "e0"):
        out[k] = stack([b.per_point[k] for b in blocks])
    for k in ("te_phase", "freq_ratio"):
        out[k] = same(blocks, k, lambda b, k=k: b.shared[k], float)
    out["contact_only"] = same(blocks, "contact_only", lambda b: b.shared["contact_only"], np.int64)
    return tuple(out[f] for f in FIELDS)


@njit(cache=True)
def block_local(p0, nb, mesh, glob):
    """Block-local copies (points p0..p0+nb-1), plus cos and sin of the TE phases and e omega."""
    omega = glob[3]
    te_amp = cols(mesh[7], p0, nb)
    teo = np.empty_like(te_amp)  # e omega (the TE rate amplitude before the frequency ratio)
    for h in range(te_amp.shape[0]):
        for p in range(nb):
            teo[h, p] = te_amp[h, p] * omega[p0 + p]
    return (mesh[0], cols(mesh[1], p0, nb), cols(mesh[2], p0, nb), cols(mesh[3], p0, nb), cols(mesh[4], p0, nb),
            cols(mesh[5], p0, nb), cols(mesh[6], p0, nb), te_amp, cols(mesh[8], p0, nb),
            mesh[9], mesh[10], mesh[11], np.cos(mesh[9]), np.sin(mesh[9]), teo)


@njit(cache=True)
def n_rates(mesh):
    """One phase angle per helix."""
    return mesh[0].shape[0]


@njit(cache=True)
def rates(mesh, w, o, r0):
    """w[r0 + h] = the frequency ratio of helix h (offset 0)."""
    for h in range(mesh[0].shape[0]):
        w[r0 + h] = mesh[11][h]


@njit(cache=True)
def levels(nlev, nb, mesh):
    """kappa (nlev, H, nb) and the TE terms (nlev, 2, H, nb) of ``nlev`` time levels."""
    nh = mesh[0].shape[0]
    return (np.empty((nlev, nh, nb)), np.empty((nlev, 2, nh, nb)))


@njit(inline="always", cache=True, fastmath=FASTMATH)
def fill(nb, lv, cc, cs, r0, mesh, lev):
    """Time level lv: kappa, -e0 - e sin(r psi + phi) and -e r omega cos(r psi + phi)."""
    kap, tev = lev
    dof, g, kap0, kap_a, kap_b, c, b, te_amp, e0, te_phase, contact_only, freq_ratio, cph, sph, teo = mesh
    nh = dof.shape[0]
    nharm = kap_a.shape[1]
    for h in range(nh):
        c1 = cc[r0 + h]
        s1 = cs[r0 + h]
        sp = s1 * cph[h] + c1 * sph[h]
        cp = c1 * cph[h] - s1 * sph[h]
        for p in range(nb):
            kap[lv, h, p] = kap0[h, p]
        cl = c1
        sl = s1
        for l in range(nharm):
            for p in range(nb):
                kap[lv, h, p] += kap_a[h, l, p] * cl + kap_b[h, l, p] * sl
            cl, sl = cl * c1 - sl * s1, sl * c1 + cl * s1
        rw = freq_ratio[h] * cp
        for p in range(nb):
            tev[lv, 0, h, p] = -e0[h, p] - te_amp[h, p] * sp
            tev[lv, 1, h, p] = -teo[h, p] * rw


@njit(inline="always", cache=True, fastmath=FASTMATH)
def accumulate(nb, Y, si, n, acc, t1, t2, lv, mesh, lev):
    """acc -= G^T (kappa g(delta) + c delta') of every helix; t1, t2 (nb,) scratch."""
    kap, tev = lev
    dof, g, kap0, kap_a, kap_b, c, b, te_amp, e0, te_phase, contact_only, freq_ratio, cph, sph, teo = mesh
    for h in range(dof.shape[0]):
        for p in range(nb):
            t1[p] = tev[lv, 0, h, p]
            t2[p] = tev[lv, 1, h, p]
        for k in range(8):
            d = dof[h, k]
            for p in range(nb):
                t1[p] += g[h, k, p] * Y[si, d, p]
                t2[p] += g[h, k, p] * Y[si, n + d, p]
        if contact_only[h] != 0:
            for p in range(nb):
                delta = t1[p]
                bm = b[h, p]
                lo = -bm
                cl = delta if delta > lo else lo
                cl = cl if cl < bm else bm
                gd = delta - cl
                damp = c[h, p] * t2[p]
                damp = damp if gd != 0.0 else 0.0
                t1[p] = kap[lv, h, p] * gd + damp
        else:
            for p in range(nb):
                delta = t1[p]
                bm = b[h, p]
                lo = -bm
                cl = delta if delta > lo else lo
                cl = cl if cl < bm else bm
                t1[p] = kap[lv, h, p] * (delta - cl) + c[h, p] * t2[p]
        for k in range(8):
            d = dof[h, k]
            for p in range(nb):
                acc[d, p] -= g[h, k, p] * t1[p]
