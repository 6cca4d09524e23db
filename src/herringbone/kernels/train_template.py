"""Source template of the generated train kernel (filled in by :mod:`herringbone.kernels.codegen`).

``$``-placeholders are replaced by lines that call the kernel functions of each family present:
``$imports``, ``$block_local``, ``$unpack``, ``$repack``, ``$offsets``, ``$levels``, ``$rates``, ``$fill``,
``$accumulate``
(each line already indented), ``$families`` (a comment).

Layout and determinism. The state is (2 n, P), point index innermost; points are integrated in
blocks of at most ``BLOCK`` (a ``prange`` over blocks), each with contiguous block-local copies of
its per-point parameters. Time-dependent terms (mesh stiffness harmonics, transmission error, load
fluctuation, rolling-element angles) depend only on the phase psi of the reference mesh, shared by
all points; they are evaluated once per RK4 time level for the block, by one angle addition from a
base evaluated directly every ``_RESYNC`` steps, so the terms at half-step j depend on j alone, not on
how a run is cut into calls. Rolling elements that cannot touch for any point of a block are skipped
(a bound with a margin far above round-off, so a skipped force is exactly 0). The fast-math flags
exclude FMA contraction and reassociation, so every point's arithmetic is the same IEEE operations
whatever block it is in: a point's trajectory is bit-identical across batch sizes and chunkings.
The thread count comes from :mod:`herringbone.kernels.threads` (cacheable).
"""

TEMPLATE = '''"""Generated train kernel for the element families: $families.

Written by herringbone.kernels.codegen from herringbone.kernels.train_template; do not edit (the
file name is a hash of everything it depends on, so a changed family makes a new file).
"""

import math

import numpy as np
from numba import njit, prange

from herringbone.kernels.threads import num_threads as _num_threads
from herringbone.kernels.kernel_util import FASTMATH as _FASTMATH
from herringbone.kernels.kernel_util import cols as _cols
from herringbone.model.elements.linear_kernel import accumulate as _lin_acc
from herringbone.model.elements.linear_kernel import block_local as _lin_bl
$imports

BLOCK = $block
_RESYNC = $resync
FAMILIES = $family_tuple


@njit(cache=True)
def _block_local(p0, nb, glob, lin, fams):
    """Block-local copies of the per-point arrays (trailing axis nb) of points p0..p0+nb-1."""
    minv, f_const, f_fluct, omega, fluct_ratio = glob
    g2 = (_cols(minv, p0, nb), _cols(f_const, p0, nb), _cols(f_fluct, p0, nb), _cols(omega, p0, nb), fluct_ratio)
    l2 = _lin_bl(p0, nb, lin)
$block_local
    return g2, l2, fl


@njit(cache=True)
def _offsets(fl):
    """First phase-angle index of each family (index 0 is the load fluctuation), and their number."""
    r0 = 1
$offsets
    return offs, r0


@njit(cache=True)
def _levels(nlev, n, nb, fl):
    """Storage of nlev time levels: the external force and each family's time-dependent terms."""
    fq = np.empty((nlev, n, nb))
$levels
    return fq, flev


@njit(cache=True)
def _rates(glob, fl, offs, nr):
    """Phase rates w and offsets o of the angles a_r = o_r + w_r psi: [fluctuation | families]."""
    w = np.zeros(nr)
    o = np.zeros(nr)
    w[0] = glob[4]
$rates
    return w, o


@njit(cache=True)
def _phase_tables(hdpsi, w):
    """cos and sin of w_r k hdpsi, k = 0..2 _RESYNC (the rotations of the angle-addition steps)."""
    nk = 2 * _RESYNC + 1
    tc = np.empty((w.shape[0], nk))
    ts = np.empty((w.shape[0], nk))
    for r in range(w.shape[0]):
        for k in range(nk):
            x = w[r] * (k * hdpsi)
            tc[r, k] = math.cos(x)
            ts[r, k] = math.sin(x)
    return tc, ts


@njit(inline="always", cache=True, fastmath=_FASTMATH)
def _direct_phases(psi, w, o, cc, cs):
    for r in range(w.shape[0]):
        a = o[r] + w[r] * psi
        cc[r] = math.cos(a)
        cs[r] = math.sin(a)


@njit(inline="always", cache=True, fastmath=_FASTMATH)
def _fill_level(nb, lv, cc, cs, glob, fl, lev, offs):
    """Time level lv from the phase cosines cc, sines cs: f_const + f_fluct cos(r_f psi), then the families."""
    fq, flev = lev
    minv, f_const, f_fluct, omega, fluct_ratio = glob
    cf = cc[0]
    n = f_const.shape[0]
    for k in range(n):
        for p in range(nb):
            fq[lv, k, p] = f_const[k, p] + f_fluct[k, p] * cf
$fill


@njit(inline="always", cache=True, fastmath=_FASTMATH, error_model="numpy")
def _forces(nb, Y, si, acc, t1, t2, lv, lev, flat, glob, lin, fl):
    """acc (n, nb) = the generalised forces on the block's nb points in state Y[si] (2 n, nb) at time level lv."""
    fq, flev = lev
    Yf, Kf, accf, fqf, minvf = flat
    n = glob[0].shape[0]
    for k in range(n * nb):
        accf[k] = fqf[lv, k]
    _lin_acc(nb, Y, si, n, acc, lin)
$accumulate


@njit(inline="always", cache=True, fastmath=_FASTMATH, error_model="numpy")
def _rhs(nb, Y, si, K, ks, acc, t1, t2, lv, lev, flat, glob, lin, fl):
    """dy/dtau of the block's nb points (state Y[si], (2 n, nb)) into K[ks] at time level lv."""
    Yf, Kf, accf, fqf, minvf = flat
    nq = glob[0].shape[0] * nb
    _forces(nb, Y, si, acc, t1, t2, lv, lev, flat, glob, lin, fl)
    for k in range(nq):
        Kf[ks, k] = Yf[si, nq + k]
    for k in range(nq):
        Kf[ks, nq + k] = accf[k] * minvf[k]


@njit(inline="always", cache=True, fastmath=_FASTMATH)
def _level(nb, lv, j, wcur, phase, glob, fl, lev, offs):
    """Time level lv at global half-step j (psi = psi0 + j dpsi / 2); returns the current window."""
    psi0, hdpsi, w, o, base, tc, ts, cc, cs = phase
    wj = (j - 1) // (2 * _RESYNC)
    if wj != wcur:
        wcur = wj
        _direct_phases(psi0 + (2 * _RESYNC * wcur) * hdpsi, w, o, base[0], base[1])
    k = j - 2 * _RESYNC * wcur
    for r in range(w.shape[0]):
        cc[r] = base[0, r] * tc[r, k] - base[1, r] * ts[r, k]
        cs[r] = base[1, r] * tc[r, k] + base[0, r] * ts[r, k]
    _fill_level(nb, lv, cc, cs, glob, fl, lev, offs)
    return wcur

$steps

@njit(cache=True)
def _run_block(y, p0, nb, step0, n_steps, steps_per_period, psi0, record_every, out, rec0, diverged_at, limit,
               glob, lin, fams):
    g2, l2, fl = _block_local(p0, nb, glob, lin, fams)
    offs, nr = _offsets(fl)
    ns = y.shape[0]
    Y = np.empty((2, ns, nb))
    for s in range(ns):
        for p in range(nb):
            Y[0, s, p] = y[s, p0 + p]
    K = np.empty((4, ns, nb))
    hdt = np.empty((ns, nb))
    for p in range(nb):
        h = 0.5 * ((2.0 * math.pi / steps_per_period) / g2[3][p])
        for s in range(ns):
            hdt[s, p] = h
    lev = _levels(3, ns // 2, nb, fl)
    hdpsi = math.pi / steps_per_period
    w, o = _rates(g2, fl, offs, nr)
    tc, ts = _phase_tables(hdpsi, w)
    phase = (psi0, hdpsi, w, o, np.empty((2, w.shape[0])), tc, ts, np.empty(w.shape[0]), np.empty(w.shape[0]))
    acc = np.empty((ns // 2, nb))
    flat = (Y.reshape(2, ns * nb), K.reshape(4, ns * nb), acc.reshape(ns // 2 * nb), lev[0].reshape(3, ns // 2 * nb),
            g2[0].reshape(ns // 2 * nb))
    if nb == 1:  # a single simulation: the variant compiled for one point, without point loops
        _steps_w1(Y, K, hdt.reshape(ns * nb), acc, np.empty(nb), np.empty(nb), lev, flat, phase, p0, step0, n_steps,
                  steps_per_period, record_every, out, rec0, diverged_at, limit, g2, l2, fl, offs)
    else:
        _steps_w0(Y, K, hdt.reshape(ns * nb), acc, np.empty(nb), np.empty(nb), lev, flat, phase, p0, step0, n_steps,
                  steps_per_period, record_every, out, rec0, diverged_at, limit, g2, l2, fl, offs)
    for s in range(ns):
        for p in range(nb):
            y[s, p0 + p] = Y[0, s, p]


@njit(cache=True, parallel=True, nogil=True)
def rk4_run(y, step0, n_steps, steps_per_period, psi0, record_every, out, rec0, diverged_at, limit, glob, lin, fams):
    """Advance every point of y (2 n, P) n_steps RK4 steps in place (arguments as
    the module docstring of herringbone.kernels.train_template: y (2 n, P) is advanced in place, out[rec0 + k]
    receives the k-th record taken every record_every steps, diverged_at[p] the step at which point p left
    |y| <= limit; fams: the packed arrays of each family, in FAMILIES order)."""
    P = y.shape[1]
    if P == 0 or n_steps <= 0:
        return
    nth = max(_num_threads() & 0xFFFF, 1)
    nblk = (P + BLOCK - 1) // BLOCK
    nblk = min(((nblk + nth - 1) // nth) * nth, P)
    size = P // nblk
    extra = P - size * nblk
$unpack
    for ib in prange(nblk):
        blk = np.int64(ib)
        p0 = blk * size + min(blk, extra)
        nb = size + (1 if blk < extra else 0)
        alive = False
        for p in range(nb):
            if diverged_at[p0 + p] < 0:
                alive = True
        if alive:
            # the tuple of tuples is rebuilt inside the parallel loop: a parfor cannot take it as an argument
            _run_block(y, p0, nb, step0, n_steps, steps_per_period, psi0, record_every, out, rec0,
                       diverged_at, limit, glob, lin, $repack)


@njit(cache=True, fastmath=_FASTMATH, error_model="numpy")
def rhs_batch(psi, y, glob, lin, fams):
    """dy/dtau of all P points at phase psi; y (2 n, P)."""
    P = y.shape[1]
    ns = y.shape[0]
    glob, lin, fl = _block_local(0, P, glob, lin, fams)
    offs, nr = _offsets(fl)
    lev = _levels(1, ns // 2, P, fl)
    w, o = _rates(glob, fl, offs, nr)
    cc = np.empty(w.shape[0])
    cs = np.empty(w.shape[0])
    _direct_phases(psi, w, o, cc, cs)
    _fill_level(P, 0, cc, cs, glob, fl, lev, offs)
    Y = np.empty((1, ns, P))
    for s in range(ns):
        for p in range(P):
            Y[0, s, p] = y[s, p]
    K = np.empty((1, ns, P))
    acc = np.empty((ns // 2, P))
    flat = (Y.reshape(1, ns * P), K.reshape(1, ns * P), acc.reshape(ns // 2 * P), lev[0].reshape(1, ns // 2 * P),
            glob[0].reshape(ns // 2 * P))
    _rhs(P, Y, 0, K, 0, acc, np.empty(P), np.empty(P), 0, lev, flat, glob, lin, fl)
    return K[0]
'''

#: The RK4 step loop of one block; ``$width`` 0: any block width, 1: one point (no point loops).
STEPS = '''
@njit(cache=True, fastmath=_FASTMATH, error_model="numpy", _nrt=False)
def _steps_w$width(Y, K, hdtf, acc, t1, t2, lev, flat, phase, p0, step0, n_steps, steps_per_period, record_every, out,
             rec0, diverged_at, limit, glob, lin, fl, offs):
    """RK4 steps of one block; Y (2, 2 n, nb) state and stage state, K (4, 2 n, nb) stage derivatives,
    hdtf (2 n nb) = dtau_p / 2 of each state entry."""
    Yf, Kf, accf, fqf, minvf = flat
    nb = $nb
    ns = Y.shape[1]
    nq = (ns // 2) * nb
    n_alive = 0
    for p in range(nb):
        if diverged_at[p0 + p] < 0:
            n_alive += 1
    ls = 0
    le = 2
    wcur = _level(nb, ls, 2 * step0, -(1 << 60), phase, glob, fl, lev, offs)
    r = rec0
    for nstep in range(n_steps):
        gstep = step0 + nstep
        lm = 3 - ls - le
        wcur = _level(nb, lm, 2 * gstep + 1, wcur, phase, glob, fl, lev, offs)
        wcur = _level(nb, le, 2 * gstep + 2, wcur, phase, glob, fl, lev, offs)
        for stage in range(4):
            si = 0 if stage == 0 else 1
            lv = ls if stage == 0 else (lm if stage < 3 else le)
            _forces(nb, Y, si, acc, t1, t2, lv, lev, flat, glob, lin, fl)
            # the stage derivative K[stage] (velocities, then acc M^-1) and the next stage state in one pass,
            # the same operations as forming K first (no FMA contraction); positions first, since the
            # position rows of Y[1] are formed from its velocity rows
            if stage < 3:
                cst = 2.0 if stage == 2 else 1.0
                for k in range(nq):
                    kv = Yf[si, nq + k]
                    Kf[stage, k] = kv
                    Yf[1, k] = Yf[0, k] + cst * hdtf[k] * kv
                for k in range(nq):
                    ka = accf[k] * minvf[k]
                    Kf[stage, nq + k] = ka
                    Yf[1, nq + k] = Yf[0, nq + k] + cst * hdtf[nq + k] * ka
            else:
                for k in range(nq):
                    Yf[0, k] += 2.0 * hdtf[k] * (Kf[0, k] + 2.0 * (Kf[1, k] + Kf[2, k]) + Yf[1, nq + k]) * (1.0 / 6.0)
                for k in range(nq):
                    ka = accf[k] * minvf[k]
                    Yf[0, nq + k] += (2.0 * hdtf[nq + k] * (Kf[0, nq + k] + 2.0 * (Kf[1, nq + k] + Kf[2, nq + k]) + ka)
                                      * (1.0 / 6.0))
        ls, le = le, ls
        if (gstep + 1) % record_every == 0:
            if r < out.shape[0]:
                for s in range(ns):
                    for p in range(nb):
                        out[r, s, p0 + p] = Y[0, s, p]
            r += 1
        if (gstep + 1) % steps_per_period == 0 or nstep == n_steps - 1:
            for p in range(nb):
                if diverged_at[p0 + p] < 0:
                    for s in range(ns):
                        if not (abs(Y[0, s, p]) <= limit):
                            diverged_at[p0 + p] = gstep
                            n_alive -= 1
                            break
            if n_alive == 0:
                break

'''
