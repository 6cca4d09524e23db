"""Kernel side of the planet bearings: linear line elements, f = k (G q - e0) + c G q', acc -= G^T f.

A planet bearing (:mod:`.planet_bearing`) is a line element with the arithmetic of a helix but without
backlash, stiffness wave or transmission error, and with only the few DOFs its line touches (two to five of
the eight slots of :func:`.planet_bearing.build`). Its block is packed as the helical mesh family's
(:func:`.helical_mesh_kernel.pack`, which :func:`pack` checks for the missing terms); the compiled functions
here (the family kernel contract of :mod:`herringbone.kernels.codegen`) keep of each element only the slots
whose coefficient is non-zero at some point of the batch, and have no time-dependent terms (no phase angles,
no time levels).

Every operation that is left is the helical mesh kernel's, in its order (delta = ((-e0 + g_1 q_1) + g_2 q_2)
+ ..., f = k delta + c delta', acc_d -= g_d f); what is dropped adds or subtracts a zero (a zero coefficient
times a finite state, the dead zone of half-width 0, a TE of amplitude 0), so for finite states the result is
the helical mesh kernel's but for the sign of an exact zero
(tests/kernels/test_planetary_kernel_reference.py checks the trajectories against the states stored before
this kernel).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from ...kernels.kernel_util import FASTMATH, cols
from .base import FamilyBlock
from .helical_mesh_kernel import FIELDS
from .helical_mesh_kernel import pack as _mesh_pack
from .steady_kernel import fill, levels, n_rates, rates  # noqa: F401  (no time-dependent terms)

__all__ = ["FIELDS", "pack", "block_local", "n_rates", "rates", "levels", "fill", "accumulate"]


def pack(blocks: Sequence[FamilyBlock]) -> tuple:
    """The planet bearings of P points as kernel arrays (fields :data:`FIELDS` of the helical mesh family).

    Raises
    ------
    ValueError
        An element with a backlash, stiffness harmonics, a transmission error or contact-only damping, which
        this kernel (linear elements) does not integrate.
    """
    packed = _mesh_pack(blocks)
    f = dict(zip(FIELDS, packed))
    for name, arr in (("half backlash", f["b"]), ("stiffness harmonics", f["kap_a"]),
                      ("stiffness harmonics", f["kap_b"]), ("TE amplitude", f["te_amp"]), ("TE curve", f["te_a"]),
                      ("TE curve", f["te_b"]), ("contact-only damping", f["contact_only"])):
        if np.any(arr != 0):
            raise ValueError(f"planet bearing elements are linear springs: a non-zero {name} cannot be integrated "
                             "by the planet bearing kernel")
    return packed


@njit(cache=True)
def block_local(p0, nb, arrays, glob):
    """Of points p0..p0+nb-1: the number of used slots of each element (H,), their DOFs (H, T) and
    coefficients (H, T, nb), the stiffness kappa0, damping c and static error e0 (H, nb) each.

    A slot is used when its coefficient is non-zero at some point of the whole batch (not only of this block,
    so that every point runs the same operations in any block)."""
    dof, g = arrays[0], arrays[1]
    nh, ns, P = g.shape
    nt = np.zeros(nh, dtype=np.int64)
    sd = np.zeros((nh, ns), dtype=np.int64)
    used = np.zeros((nh, ns), dtype=np.bool_)
    for h in range(nh):
        for k in range(ns):
            for p in range(P):
                if g[h, k, p] != 0.0:
                    used[h, k] = True
            if used[h, k]:
                sd[h, nt[h]] = dof[h, k]
                nt[h] += 1
    gl = np.zeros((nh, ns, nb))
    for h in range(nh):
        j = 0
        for k in range(ns):
            if used[h, k]:
                for p in range(nb):
                    gl[h, j, p] = g[h, k, p0 + p]
                j += 1
    return (nt, sd, gl, cols(arrays[2], p0, nb), cols(arrays[5], p0, nb), cols(arrays[8], p0, nb))


@njit(inline="always", cache=True, fastmath=FASTMATH)
def accumulate(nb, Y, si, n, acc, t1, t2, lv, local, lev):
    """acc -= G^T (kappa0 (G q - e0) + c G q') of every element over its used slots; t1, t2 (nb,) scratch."""
    nt, sd, gl, kap0, c, e0 = local
    for h in range(nt.shape[0]):
        for p in range(nb):
            t1[p] = -e0[h, p]
            t2[p] = 0.0
        for k in range(nt[h]):
            d = sd[h, k]
            for p in range(nb):
                t1[p] += gl[h, k, p] * Y[si, d, p]
                t2[p] += gl[h, k, p] * Y[si, n + d, p]
        for p in range(nb):
            t1[p] = kap0[h, p] * t1[p] + c[h, p] * t2[p]
        for k in range(nt[h]):
            d = sd[h, k]
            for p in range(nb):
                acc[d, p] -= gl[h, k, p] * t1[p]
