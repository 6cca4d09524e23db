"""Kernel side of the helical mesh family: packer and compiled block functions.

The contract of a family kernel module is described in :mod:`herringbone.kernels.codegen`.
Time-dependent terms of helix h (kappa(r psi), e sin(r psi + phi)) use the phase rate r = the
helix's frequency ratio; the dead-zone force kappa g(delta) + c delta' (docs/model.md §3-4).
The arithmetic is that of the single kernel it replaced (kernels/train_rk4.py, removed) operation for operation.
A measured TE curve (model/te_curve.py) adds, per helix, harmonics a_k cos(k th) + b_k sin(k th) of its own
angle th = rho psi (one more phase rate per helix, present only when some helix has a curve); without
curves that series has no terms and every other operation is unchanged.
A helix whose G is the same number at every point of a block (a sweep of one geometry) is accumulated with
scalar coefficients, its eight slots in one pass over the points (issue 15: a planetary stage has twelve
helices), and two such helices on the same DOFs (the helices of one herringbone mesh) share that pass; the
operations and their order are those of the per-point slot loops, so no point's bits change.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit

from ...kernels.kernel_util import FASTMATH, cols
from .base import FamilyBlock
from .packing import same, stack

__all__ = ["FIELDS", "pack", "block_local", "n_rates", "rates", "levels", "fill", "accumulate", "packed_transmission_error"]

#: dof (H, 8) int64, g (H, 8, P), kap0 (H, P), kap_a, kap_b (H, L, P), c, b, te_amp, e0 (H, P),
#: te_phase (H,), contact_only (H,) int64, freq_ratio (H,), te_a, te_b (H, K, P), te_rate (H,).
#: (:func:`block_local` appends guni (H,) bool and gs (H, 8) of :func:`uniform_coefficients` and pair (H,) bool
#: of :func:`shared_pairs`.)
FIELDS = ("dof", "g", "kap0", "kap_a", "kap_b", "c", "b", "te_amp", "e0", "te_phase", "contact_only", "freq_ratio",
          "te_a", "te_b", "te_rate")


def pack(blocks: Sequence[FamilyBlock]) -> tuple:
    """The helices of P points as kernel arrays (fields :data:`FIELDS`)."""
    out = {"dof": same(blocks, "mesh DOFs", lambda b: b.dof, np.int64)}
    for k in ("g", "kap0", "kap_a", "kap_b", "c", "b", "te_amp", "e0", "te_a", "te_b"):
        out[k] = stack([b.per_point[k] for b in blocks])
    for k in ("te_phase", "freq_ratio", "te_rate"):
        out[k] = same(blocks, k, lambda b, k=k: b.shared[k], float)
    out["contact_only"] = same(blocks, "contact_only", lambda b: b.shared["contact_only"], np.int64)
    return tuple(out[f] for f in FIELDS)


@njit(cache=True)
def uniform_coefficients(g, p0, nb):
    """Of each helix h, whether its G entries g[h, k, p] (H, 8, P) are the same number, bit for bit (the sign of
    a zero included), at every point p0..p0+nb-1, (H,) bool, and those of point p0, (H, 8).

    A helix with a uniform G is accumulated with scalar coefficients: the same numbers in the same operations
    (a frequency or load sweep of one geometry), without loading G per point."""
    nh, ns = g.shape[0], g.shape[1]
    guni = np.ones(nh, dtype=np.bool_)
    gs = np.empty((nh, ns))
    for h in range(nh):
        for k in range(ns):
            a = g[h, k, p0]
            gs[h, k] = a
            for p in range(p0 + 1, p0 + nb):
                x = g[h, k, p]
                if x != a or math.copysign(1.0, x) != math.copysign(1.0, a):
                    guni[h] = False
    return guni, gs


@njit(cache=True)
def shared_pairs(dof, contact_only, guni):
    """pair[h]: helices h and h + 1 both have a uniform G, the same DOFs and the same contact law (the two
    helices of a herringbone mesh of a planetary stage); they are gathered in one pass over the points."""
    nh = dof.shape[0]
    pair = np.zeros(nh, dtype=np.bool_)
    h = 0
    while h + 1 < nh:
        ok = guni[h] and guni[h + 1] and contact_only[h] == contact_only[h + 1]
        for k in range(dof.shape[1]):
            if dof[h, k] != dof[h + 1, k]:
                ok = False
        if ok:
            pair[h] = True
            h += 2
        else:
            h += 1
    return pair


@njit(inline="always", cache=True, fastmath=FASTMATH)
def _line_force(delta, vel, bm, kp, cm, co):
    """kappa g(delta) + c delta' (the damping only in contact when co), the operations of the slot loops."""
    lo = -bm
    cl = delta if delta > lo else lo
    cl = cl if cl < bm else bm
    if co:
        gd = delta - cl
        damp = cm * vel
        damp = damp if gd != 0.0 else 0.0
        return kp * gd + damp
    return kp * (delta - cl) + cm * vel


@njit(cache=True)
def block_local(p0, nb, mesh, glob):
    """Block-local copies (points p0..p0+nb-1), plus cos and sin of the TE phases, e omega, the TE
    curves' a_k, b_k and their rate amplitudes k rho omega a_k, k rho omega b_k, and the helices whose G is
    the same at every point of the block with that G (:func:`uniform_coefficients`)."""
    omega = glob[3]
    guni, gs = uniform_coefficients(mesh[1], p0, nb)
    pair = shared_pairs(mesh[0], mesh[10], guni)
    te_amp = cols(mesh[7], p0, nb)
    teo = np.empty_like(te_amp)  # e omega (the TE rate amplitude before the frequency ratio)
    for h in range(te_amp.shape[0]):
        for p in range(nb):
            teo[h, p] = te_amp[h, p] * omega[p0 + p]
    te_a = cols(mesh[12], p0, nb)
    te_b = cols(mesh[13], p0, nb)
    taw = np.empty_like(te_a)
    tbw = np.empty_like(te_b)
    for h in range(te_a.shape[0]):
        for k in range(te_a.shape[1]):
            for p in range(nb):
                kw = (k + 1) * mesh[14][h] * omega[p0 + p]
                taw[h, k, p] = kw * te_a[h, k, p]
                tbw[h, k, p] = kw * te_b[h, k, p]
    return (mesh[0], cols(mesh[1], p0, nb), cols(mesh[2], p0, nb), cols(mesh[3], p0, nb), cols(mesh[4], p0, nb),
            cols(mesh[5], p0, nb), cols(mesh[6], p0, nb), te_amp, cols(mesh[8], p0, nb),
            mesh[9], mesh[10], mesh[11], np.cos(mesh[9]), np.sin(mesh[9]), teo, te_a, te_b, taw, tbw, mesh[14],
            guni, gs, pair)


@njit(cache=True)
def n_rates(mesh):
    """One phase angle per helix, and one more per helix for the TE curves when some helix has one."""
    nh = mesh[0].shape[0]
    return nh + (nh if mesh[15].shape[1] > 0 else 0)


@njit(cache=True)
def rates(mesh, w, o, r0):
    """w[r0 + h] = the frequency ratio of helix h, w[r0 + H + h] = its TE curve's rate rho (offsets 0)."""
    nh = mesh[0].shape[0]
    for h in range(nh):
        w[r0 + h] = mesh[11][h]
    if mesh[15].shape[1] > 0:
        for h in range(nh):
            w[r0 + nh + h] = mesh[19][h]


@njit(cache=True)
def levels(nlev, nb, mesh):
    """kappa (nlev, H, nb) and the TE terms (nlev, 2, H, nb) of ``nlev`` time levels."""
    nh = mesh[0].shape[0]
    return (np.empty((nlev, nh, nb)), np.empty((nlev, 2, nh, nb)))


@njit(inline="always", cache=True, fastmath=FASTMATH)
def fill(nb, lv, cc, cs, r0, mesh, lev):
    """Time level lv: kappa, -e0 - e sin(r psi + phi) - sum_k (a_k cos k th + b_k sin k th) and
    -e r omega cos(r psi + phi) - sum_k k rho omega (b_k cos k th - a_k sin k th), th = rho psi."""
    kap, tev = lev
    (dof, g, kap0, kap_a, kap_b, c, b, te_amp, e0, te_phase, contact_only, freq_ratio, cph, sph, teo,
     te_a, te_b, taw, tbw, te_rate, guni, gs, pair) = mesh
    nh = dof.shape[0]
    nharm = kap_a.shape[1]
    nte = te_a.shape[1]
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
        if nte > 0:
            c1 = cc[r0 + nh + h]
            s1 = cs[r0 + nh + h]
            cl = c1
            sl = s1
            for k in range(nte):
                for p in range(nb):
                    tev[lv, 0, h, p] -= te_a[h, k, p] * cl + te_b[h, k, p] * sl
                    tev[lv, 1, h, p] -= tbw[h, k, p] * cl - taw[h, k, p] * sl
                cl, sl = cl * c1 - sl * s1, sl * c1 + cl * s1


@njit(inline="always", cache=True, fastmath=FASTMATH)
def accumulate(nb, Y, si, n, acc, t1, t2, lv, mesh, lev):
    """acc -= G^T (kappa g(delta) + c delta') of every helix; t1, t2 (nb,) scratch.

    delta = (((e + g_0 q_0) + g_1 q_1) + ...) + g_7 q_7 (e the TE term of the level), delta' alike; for a helix
    with a uniform G (:func:`uniform_coefficients`) in one pass over the points with scalar g_k, else slot by
    slot with g_k per point; two helices on the same DOFs (:func:`shared_pairs`) in one pass for both, each
    force then subtracted helix by helix: the same operations in the same order in every case (a helix's
    gather reads the state only, so the next helix's may come before this one's subtraction)."""
    kap, tev = lev
    dof, g, contact_only, b, c = mesh[0], mesh[1], mesh[10], mesh[6], mesh[5]
    guni, gs, pair = mesh[20], mesh[21], mesh[22]
    nh = dof.shape[0]
    h = 0
    while h < nh:
        if pair[h]:
            e = h + 1
            co = contact_only[h] != 0
            d0, d1, d2, d3 = dof[h, 0], dof[h, 1], dof[h, 2], dof[h, 3]
            d4, d5, d6, d7 = dof[h, 4], dof[h, 5], dof[h, 6], dof[h, 7]
            a0, a1, a2, a3 = gs[h, 0], gs[h, 1], gs[h, 2], gs[h, 3]
            a4, a5, a6, a7 = gs[h, 4], gs[h, 5], gs[h, 6], gs[h, 7]
            b0, b1, b2, b3 = gs[e, 0], gs[e, 1], gs[e, 2], gs[e, 3]
            b4, b5, b6, b7 = gs[e, 4], gs[e, 5], gs[e, 6], gs[e, 7]
            for p in range(nb):
                q0 = Y[si, d0, p]
                q1 = Y[si, d1, p]
                q2 = Y[si, d2, p]
                q3 = Y[si, d3, p]
                q4 = Y[si, d4, p]
                q5 = Y[si, d5, p]
                q6 = Y[si, d6, p]
                q7 = Y[si, d7, p]
                da = tev[lv, 0, h, p] + a0 * q0
                db = tev[lv, 0, e, p] + b0 * q0
                da = da + a1 * q1
                db = db + b1 * q1
                da = da + a2 * q2
                db = db + b2 * q2
                da = da + a3 * q3
                db = db + b3 * q3
                da = da + a4 * q4
                db = db + b4 * q4
                da = da + a5 * q5
                db = db + b5 * q5
                da = da + a6 * q6
                db = db + b6 * q6
                da = da + a7 * q7
                db = db + b7 * q7
                v0 = Y[si, n + d0, p]
                v1 = Y[si, n + d1, p]
                v2 = Y[si, n + d2, p]
                v3 = Y[si, n + d3, p]
                v4 = Y[si, n + d4, p]
                v5 = Y[si, n + d5, p]
                v6 = Y[si, n + d6, p]
                v7 = Y[si, n + d7, p]
                va = tev[lv, 1, h, p] + a0 * v0
                vb = tev[lv, 1, e, p] + b0 * v0
                va = va + a1 * v1
                vb = vb + b1 * v1
                va = va + a2 * v2
                vb = vb + b2 * v2
                va = va + a3 * v3
                vb = vb + b3 * v3
                va = va + a4 * v4
                vb = vb + b4 * v4
                va = va + a5 * v5
                vb = vb + b5 * v5
                va = va + a6 * v6
                vb = vb + b6 * v6
                va = va + a7 * v7
                vb = vb + b7 * v7
                t1[p] = _line_force(da, va, b[h, p], kap[lv, h, p], c[h, p], co)
                t2[p] = _line_force(db, vb, b[e, p], kap[lv, e, p], c[e, p], co)
            for k in range(8):
                d = dof[h, k]
                gk = gs[h, k]
                for p in range(nb):
                    acc[d, p] -= gk * t1[p]
            for k in range(8):
                d = dof[h, k]
                gk = gs[e, k]
                for p in range(nb):
                    acc[d, p] -= gk * t2[p]
            h += 2
            continue
        if guni[h]:
            d0, d1, d2, d3 = dof[h, 0], dof[h, 1], dof[h, 2], dof[h, 3]
            d4, d5, d6, d7 = dof[h, 4], dof[h, 5], dof[h, 6], dof[h, 7]
            g0, g1, g2, g3 = gs[h, 0], gs[h, 1], gs[h, 2], gs[h, 3]
            g4, g5, g6, g7 = gs[h, 4], gs[h, 5], gs[h, 6], gs[h, 7]
            for p in range(nb):
                delta = tev[lv, 0, h, p] + g0 * Y[si, d0, p]
                delta = delta + g1 * Y[si, d1, p]
                delta = delta + g2 * Y[si, d2, p]
                delta = delta + g3 * Y[si, d3, p]
                delta = delta + g4 * Y[si, d4, p]
                delta = delta + g5 * Y[si, d5, p]
                delta = delta + g6 * Y[si, d6, p]
                t1[p] = delta + g7 * Y[si, d7, p]
                vel = tev[lv, 1, h, p] + g0 * Y[si, n + d0, p]
                vel = vel + g1 * Y[si, n + d1, p]
                vel = vel + g2 * Y[si, n + d2, p]
                vel = vel + g3 * Y[si, n + d3, p]
                vel = vel + g4 * Y[si, n + d4, p]
                vel = vel + g5 * Y[si, n + d5, p]
                vel = vel + g6 * Y[si, n + d6, p]
                t2[p] = vel + g7 * Y[si, n + d7, p]
        else:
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
        if guni[h]:
            for k in range(8):
                d = dof[h, k]
                gk = gs[h, k]
                for p in range(nb):
                    acc[d, p] -= gk * t1[p]
        else:
            for k in range(8):
                d = dof[h, k]
                for p in range(nb):
                    acc[d, p] -= g[h, k, p] * t1[p]
        h += 1


def packed_transmission_error(mesh: tuple, psi) -> np.ndarray:
    """NumPy: e(psi) of every helix from the packed arrays of :func:`pack`, shape (H, N, P) for phases ``psi`` (N,).

    e sin(r psi + phi) plus the TE curves' series sum_k (a_k cos(k rho psi) + b_k sin(k rho psi)).
    """
    te_amp, te_phase, ratio, te_a, te_b, te_rate = (mesh[FIELDS.index(f)] for f in
                                                    ("te_amp", "te_phase", "freq_ratio", "te_a", "te_b", "te_rate"))
    psi = np.asarray(psi, dtype=float)
    out = np.empty((te_amp.shape[0], psi.shape[0], te_amp.shape[1]))
    for h in range(te_amp.shape[0]):
        out[h] = te_amp[h][None, :] * np.sin(ratio[h] * psi + te_phase[h])[:, None]
        for k in range(te_a.shape[1]):
            th = (k + 1) * te_rate[h] * psi
            out[h] = out[h] + te_a[h, k][None, :] * np.cos(th)[:, None] + te_b[h, k][None, :] * np.sin(th)[:, None]
    return out
