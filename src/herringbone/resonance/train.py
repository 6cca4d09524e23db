"""A gear train (:class:`~herringbone.model.spec.DynamicsSpec`) as a second-order system for harmonic
balance, and the Floquet stability of its branches by shooting through the compiled kernel.

The spec's linear elements give M, C and K; the element families (meshes, rolling bearings) are the
nonlinear force, evaluated vectorised over time samples with their piecewise Jacobian
(:meth:`DynamicsSpec.dynamic_force` and ``dynamic_jacobian`` with ``linear=False``). The phase of
the harmonic balance is the phase psi of the reference mesh and its frequency w is the excitation
frequency omega_e, which enters the forces through the transmission-error rate e r omega cos(...):
each sample is evaluated with its own w (``batch_w``), as if the spec's ``omega`` were w. The
train's rigid rotation (``spec.rigid_modes``) is pinned by a gauge.

A periodic solution of period 2 pi in psi needs every time-dependent term to repeat with it:

* the rolling-element angles: a rotating cage makes the bearing forces quasi-periodic (the
  element-pass frequencies are not harmonics of the mesh frequency), so ``cage = "frozen"``;
* every helix's mesh frequency and the load fluctuation must be integer multiples of the reference
  mesh frequency (within 1e-9: the ratios are products of tooth-number quotients). A multi-stage
  train needs its slowest mesh as the reference (``scaling.reference_mesh``) and tooth numbers that
  make the other ratios integers.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import ConfigError
from ..model.elements import helical_mesh
from ..model.spec import DynamicsSpec
from ..systems.train_batch import TrainBatch, train_batch
from ..systems.train_statics import static_equilibrium
from .floquet import STABILITY_TOL, detect_bifurcations
from .hb import SecondOrderSystem
from .train_aft import COMPILED_FAMILIES, train_aft

__all__ = ["train_second_order", "train_branch_stability", "check_periodic"]

#: The compiled evaluation is used for sample sets of at least this many phases (an AFT grid, N >= 4H+1),
#: and kept for this many sample sets.
_AFT_MIN_SAMPLES = 8
_AFT_CACHE = 4
#: A frequency ratio within this (relative) of an integer counts as that integer (the ratios are
#: products of tooth-count quotients, exact only to round-off).
_INTEGER_TOL = 1e-9


def _is_integer(r: float) -> bool:
    return abs(r - round(r)) <= _INTEGER_TOL * max(1.0, abs(r)) and round(r) != 0


def check_periodic(spec: DynamicsSpec) -> None:
    """Refuse a train whose forces are not 2 pi-periodic in the reference-mesh phase.

    Raises
    ------
    ConfigError
        (a ValueError) If a cage rotates, or a helix's mesh frequency or the load fluctuation is not
        an integer multiple of the reference mesh frequency; the message names the element and its ratio.
    """
    source = f"train '{spec.name}' for harmonic balance"
    for fam, blk in spec.families.items():  # the rolling families (station and planet bearings) have a cage
        if "cage_ratio" in blk.shared and np.any(blk.shared["cage_ratio"] != 0.0):
            raise ConfigError([
                f"harmonic balance of train '{spec.name}' needs cage = 'frozen' (with a rotating cage the ball-pass "
                "frequencies are not harmonics of the mesh frequency, so no periodic solution exists)"], source)
    mesh = spec.families.get(helical_mesh.FAMILY)
    if mesh is not None:
        for name, r in zip(mesh.names, mesh.shared["freq_ratio"]):
            if not _is_integer(float(r)):
                raise ConfigError([
                    f"helix '{name}' meshes at {float(r):.12g} times the reference mesh frequency: harmonic balance "
                    "needs every mesh frequency to be an integer multiple of the reference one (a periodic solution "
                    "at the excitation period); set scaling.reference_mesh to the slowest mesh, and use tooth "
                    "numbers that make the ratios integers"], source)
        te_rate = mesh.shared.get("te_rate")
        for name, r, a in zip(mesh.names, te_rate if te_rate is not None else (), mesh.per_point.get("te_a", ())):
            if np.any(a != 0.0) and not _is_integer(float(r)):
                raise ConfigError([
                    f"helix '{name}' has a TE curve whose fundamental is {float(r):.12g} times the reference mesh "
                    "frequency (a curve over one revolution has sub-harmonics of it): harmonic balance needs a periodic "
                    "solution at the excitation period; give a curve over one mesh cycle (te_curve_period = "
                    "'mesh')"], source)
    if np.any(spec.f_fluct != 0.0) and not _is_integer(float(spec.fluct_ratio)):
        raise ConfigError([f"load.fluctuation_frequency_ratio = {spec.fluct_ratio} must be an integer for a "
                           "periodic solution at the excitation period"], source)


def train_second_order(spec: DynamicsSpec, q_static: np.ndarray | None = None) -> SecondOrderSystem:
    """``M q'' + C q' + K q + f_nl(psi, q, q'; w) = f_ext(psi)`` of a train in dimensionless time tau.

    Parameters
    ----------
    spec : DynamicsSpec
        With a frozen cage and integer frequency ratios (:func:`check_periodic`).
    q_static : ndarray (n,), optional
        The static equilibrium (solved by :func:`herringbone.systems.train_statics.static_equilibrium`
        if not given): the constant harmonic of the default initial guess.

    Returns
    -------
    SecondOrderSystem
        M, C, K (n, n) of the spec's linear elements; ``nonlinear``, ``jacobian`` the element families,
        vectorised over the samples with w (a float or (N,) array) as the excitation frequency omega_e
        (for a float w, meshes and rolling bearings by the compiled code of
        :mod:`herringbone.resonance.train_aft`, its phase-only terms kept for the last phases seen);
        ``forcing`` f_const + f_fluct cos(r_f psi); ``gauge`` the rigid rotation (or None).

    Raises
    ------
    ConfigError
        If the train has no periodic solution (:func:`check_periodic`).
    ValueError
        If its statics do not converge.
    """
    check_periodic(spec)
    if q_static is None:
        eq = static_equilibrium(spec)
        if not eq.success:
            raise ValueError(f"static equilibrium of train '{spec.name}' (the HB initial guess): {eq.message}")
        q_static = eq.q

    compiled: dict = {}   # compiled evaluators (train_aft.TrainAFT) of the last sample sets, by their phases
    supported = all(f in COMPILED_FAMILIES for f in spec.families)

    def fast(psi, w):
        """The compiled evaluator at the phases psi (an AFT sample set: at least _AFT_MIN_SAMPLES) for a
        scalar w, or None (the NumPy path: time integration, w per sample)."""
        if not supported or np.ndim(w) != 0 or np.ndim(psi) != 1 or np.size(psi) < _AFT_MIN_SAMPLES:
            return None
        key = np.asarray(psi, dtype=float).tobytes()
        ev = compiled.get(key)
        if ev is None:
            if len(compiled) >= _AFT_CACHE:
                compiled.pop(next(iter(compiled)))
            ev = compiled[key] = train_aft(spec, psi)
        return ev

    def nonlinear(psi, q, v, w):
        ev = fast(psi, w)
        if ev is not None:
            return ev.force(q, v, w)
        return spec.dynamic_force(psi, q, v, linear=False, omega=w)

    def jacobian(psi, q, v, w):
        ev = fast(psi, w)
        if ev is not None:
            return ev.jacobian(q, v, w)
        return spec.dynamic_jacobian(psi, q, v, linear=False, omega=w)

    def forcing(psi, w):
        return spec.external_force(psi)

    phi = spec.rigid_modes
    return SecondOrderSystem(
        M=spec.M, C=spec.C, K=spec.K, nonlinear=nonlinear, jacobian=jacobian, forcing=forcing,
        gauge=phi if phi.shape[1] else None, name=f"train '{spec.name}' ({spec.n_dof} DOF)",
        q_static=np.asarray(q_static, dtype=float), w_explicit=True, batch_w=True,
    )


def _neutral_complement(batch, n_state: int) -> np.ndarray:
    """Orthonormal basis (2 n, 2 n - k) of the complement of the rigid rotation's angle and speed directions."""
    rigid = batch.neutral_directions()
    if rigid is None:
        return np.eye(n_state)
    return np.linalg.svd(np.eye(n_state) - rigid @ rigid.T)[0][:, : n_state - rigid.shape[1]]


def _batch_at_speeds(spec: DynamicsSpec, omega: np.ndarray) -> TrainBatch:
    """The kernel batch of P = len(omega) copies of ``spec``, copy p at omega_e = omega[p].

    The same arrays as ``train_batch([replace(spec, omega=w) for w in omega])`` without packing P
    points: the packers give every per-point array a trailing points axis and leave the shared ones
    as they are (:mod:`herringbone.model.elements.packing`), so the arrays whose shape differs
    between the batches of one and of two copies are the per-point ones; they are repeated P times.
    """
    one, two = train_batch([spec]), train_batch([spec, spec])
    P = int(omega.size)

    def tile(a1, a2):
        if isinstance(a1, tuple):
            return tuple(tile(x1, x2) for x1, x2 in zip(a1, a2))
        if isinstance(a1, np.ndarray) and a1.shape != np.shape(a2):
            return np.ascontiguousarray(np.repeat(a1, P, axis=-1))
        return a1

    glob, lin, fams = tile(one.glob, two.glob), tile(one.lin, two.lin), tile(one.fams, two.fams)
    return TrainBatch(specs=(spec,) * P, glob=glob, lin=lin, fams=fams, kernel=one.kernel).at_speed(omega)


def train_branch_stability(spec: DynamicsSpec, branch, eps: float = 1e-6, steps_per_period: int = 256):
    """Floquet multipliers along a harmonic-balance branch of a train, by the compiled kernel.

    The monodromy matrix of every branch point is built from forward differences: the orbit's state
    at psi = 0 and 2 n copies displaced by ``eps`` (relative to max(1, max|y|)) along each state axis
    are integrated over the orbit's period (``branch.nu`` excitation periods) together, as one batch
    of the compiled RK4 (:meth:`~herringbone.systems.train_batch.TrainBatch.advance`,
    ``steps_per_period`` steps per excitation period), each point with omega_e = its branch frequency. The rigid-rotation directions (angle and speed) are
    deflated before the eigenvalues are taken.

    Parameters
    ----------
    spec : DynamicsSpec
        The train of the branch (its ``omega`` is replaced by each point's w).
    branch : Branch
        From :func:`herringbone.resonance.continuation.continue_branch` on :func:`train_second_order`.
    eps : float
        Relative displacement of the forward differences.
    steps_per_period : int
        RK4 steps per excitation period.

    Returns
    -------
    Branch
        A copy with ``stability`` (m,), ``multipliers`` (m, 2 n - k) sorted by decreasing modulus, and
        ``bifurcations`` filled in.
    """
    check_periodic(spec)
    n, n_pts = spec.n_dof, len(branch.w)
    ns = 2 * n
    y0 = np.zeros((ns, n_pts))
    for i in range(n_pts):
        q, v = branch.solution(i).state(np.array([0.0]))
        y0[:n, i], y0[n:, i] = q[:, 0], v[:, 0]
    # copy 0: the orbit; copies 1..2n: displaced along each state axis; column k n_pts + i has omega_e = w_i
    batch = _batch_at_speeds(spec, np.tile(np.asarray(branch.w, dtype=float), ns + 1))
    h = eps * np.maximum(1.0, np.abs(y0).max(axis=0))
    Y = np.tile(y0, (1, ns + 1))
    for k in range(ns):
        Y[k, (k + 1) * n_pts:(k + 2) * n_pts] += h
    Y = np.ascontiguousarray(Y)
    diverged = np.full(Y.shape[1], -1, dtype=np.int64)
    n_steps = int(branch.nu) * steps_per_period  # the orbit's period: nu excitation periods
    batch.advance(Y, 0, n_steps, steps_per_period, np.zeros((0, ns, Y.shape[1])), 0, n_steps, diverged)
    base = Y[:, :n_pts]
    W = _neutral_complement(batch, ns)
    mult = np.zeros((n_pts, W.shape[1]), dtype=complex)
    for i in range(n_pts):
        Phi = np.stack([(Y[:, (k + 1) * n_pts + i] - base[:, i]) / h[i] for k in range(ns)], axis=1)
        mult[i] = np.linalg.eigvals(W.T @ Phi @ W)
    order = np.argsort(-np.abs(mult), axis=1)
    mult = np.take_along_axis(mult, order, axis=1)
    stable = np.abs(mult).max(axis=1) < 1.0 + STABILITY_TOL
    out = replace(branch, stability=stable, multipliers=mult)
    return replace(out, bifurcations=detect_bifurcations(out))
