"""Static equilibrium and linear modes of a train (:class:`~herringbone.model.spec.DynamicsSpec`).

The one implementation of both (docs/model.md §6, "Initial state: static equilibrium"), written
against the spec's element families (their ``static_force`` and ``static_tangent``):

* the static state has mean mesh stiffness, no transmission error, no load fluctuation and the
  rolling elements at their t = 0 angles;
* continuation in the clearances (backlash and bearing clearance grown from 0 in five levels, the
  previous solution moved at each level by the clearance increment along each shaft's bearing
  load), pseudo-transient Newton steps (J + M/dt^2, dt following the residual) with backtracking
  and minimum-norm least-squares solves; one change: dt at least doubles after a full step that
  lowers the residual, so that a heavy node on a soft support (M/dt^2 >> J, e.g. a roller bearing
  without clearance, whose tangent vanishes at zero load) does not creep;
* the gauge phi^T q = 0 for the train's rigid rotation (if free), a Lagrange-multiplier row.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ..model.elements import FAMILIES, helical_mesh
from ..model.gyroscopic import gyroscopic_modes
from ..model.spec import DynamicsSpec

__all__ = ["TrainEquilibrium", "TrainModes", "static_equilibrium", "static_key", "modal_analysis", "gyroscopic_matrix"]

_ROLLING = ("ball_bearing", "roller_bearing")


@dataclass(frozen=True)
class TrainEquilibrium:
    """Result of :func:`static_equilibrium` (dimensionless unless noted).

    Attributes
    ----------
    q : ndarray (n,)
    outputs : dict
        Family -> named arrays by element (``mesh_deflection``, ``mesh_force``, ``bearing_force`` ...).
    residual : float
        Max-norm of the force residual.
    iterations : int
    success : bool
    message : str
    """

    q: np.ndarray
    outputs: dict
    residual: float
    iterations: int
    success: bool
    message: str

    @property
    def state(self) -> np.ndarray:
        """(q, q' = 0), shape (2 n,)."""
        return np.concatenate([self.q, np.zeros_like(self.q)])


def _newton(spec: DynamicsSpec, q: np.ndarray, phi: np.ndarray, tol_abs: float, max_iter: int):
    """Newton iteration regularised by M/dt^2 (pseudo-transient continuation) with backtracking."""
    n, k = spec.n_dof, phi.shape[1]
    r = spec.static_residual(q)
    rn = np.abs(r).max()
    dt = 1.0
    it = 0
    while rn > tol_abs and it < max_iter:
        it += 1
        J = spec.static_tangent(q) + np.diag(spec.mass / dt**2)
        if k:
            A = np.zeros((n + k, n + k))
            A[:n, :n], A[:n, n:], A[n:, :n] = J, phi, phi.T
            dq = np.linalg.lstsq(A, np.concatenate([-r, -phi.T @ q]), rcond=1e-13)[0][:n]
        else:
            dq = np.linalg.lstsq(J, -r, rcond=1e-13)[0]
        step = 1.0
        for _ in range(20):
            q_new = q + step * dq
            r_new = spec.static_residual(q_new)
            rn_new = np.abs(r_new).max()
            if rn_new < 4.0 * rn:
                break
            step *= 0.5
        growth = rn / max(rn_new, 1e-300)
        if step == 1.0 and rn_new < rn:  # a full step that helps: let dt grow even if slowly converging
            growth = max(growth, 2.0)
        dt = float(np.clip(dt * min(growth, 10.0), 1e-3, 1e12))
        q, r, rn = q_new, r_new, rn_new
    return q, float(rn), it


def _shift_along_bearing_loads(spec: DynamicsSpec, loaded: DynamicsSpec, q: np.ndarray, ds: float) -> np.ndarray:
    """Move each shaft laterally by ds x (its first bearing's clearance in ``spec``) along its total
    bearing load in ``loaded`` (the previous continuation level)."""
    q = q.copy()
    topo = spec.topology
    for shaft in topo.shafts:
        f = np.zeros(2)
        clear = None
        for fam in _ROLLING:
            blk = spec.families.get(fam)
            if blk is None:
                continue
            forces = FAMILIES[fam].observe(loaded.families[fam], q)["bearing_force"]
            for e in range(len(blk)):
                node = spec.dof_names[blk.dof[e, 0]].rsplit(".", 1)[0]
                if topo.node_by_name[node].shaft == shaft:
                    f += forces[e]
                    clear = blk.per_point["clear"][e] if clear is None else clear
        nf = np.hypot(*f)
        if clear is not None and nf > 0:
            shift = ds * clear * f / nf
            q[topo.shaft_dofs(shaft, "x")] += shift[0]
            q[topo.shaft_dofs(shaft, "y")] += shift[1]
    return q


def _array_key(a) -> tuple:
    a = np.asarray(a)
    return (a.dtype.str, a.shape, a.tobytes())


def static_key(spec: DynamicsSpec) -> tuple:
    """A hashable key of everything :func:`static_equilibrium` reads: specs with equal keys have the same static
    equilibrium, bit for bit (the same Newton iterates).

    The topology's nodes (masses, shafts, directions) and radii, the masses, the constant load, the rigid modes,
    the linear elements' stiffness (not their damping), and every family block's DOFs and arrays except those its
    module lists in ``STATIC_UNUSED`` (arrays the family's static contract, ``static_force``, ``static_tangent``,
    ``observe`` and ``with_clearance_scale``, never reads: a mesh's damping, stiffness harmonics, transmission
    error). Not the excitation frequency: a frequency sweep's points share one key, and so do the points of a
    damping sweep.
    """
    topo, lin = spec.topology, spec.linear
    parts = [topo.nodes, tuple(sorted(topo.scale_radius.items())), _array_key(spec.mass), _array_key(spec.f_const),
             _array_key(spec.rigid_modes), tuple(_array_key(getattr(lin, f)) for f in ("i", "j", "gi", "gj", "k"))]
    for name, blk in spec.families.items():
        unused = getattr(FAMILIES[name], "STATIC_UNUSED", ())
        parts.append((name, _array_key(blk.dof),
                      tuple((k, _array_key(v)) for k, v in sorted(blk.per_point.items()) if k not in unused),
                      tuple((k, _array_key(v)) for k, v in sorted(blk.shared.items()) if k not in unused)))
    return tuple(parts)


def static_equilibrium(spec: DynamicsSpec, tol: float = 1e-10, max_iter: int = 200,
                       q0: np.ndarray | None = None) -> TrainEquilibrium:
    """Solve the static equilibrium of ``spec`` (teeth in contact, bearings through their clearance).

    Parameters
    ----------
    spec : DynamicsSpec
    tol : float
        Threshold on the max-norm of the force residual, relative to the largest load component.
    max_iter : int
        Newton iterations per continuation level.
    q0 : ndarray (n,), optional
        A starting guess, tried first with the full clearances.

    Returns
    -------
    TrainEquilibrium
        ``success`` False (with a message) if the iteration did not converge.
    """
    phi = spec.rigid_modes
    tol_abs = tol * max(np.abs(spec.f_const).max(initial=0.0), 1e-12)

    def result(q, rn, it, how):
        ok = rn <= tol_abs
        msg = (f"converged in {it} iterations{how} (residual {rn:.2e})" if ok else
               f"not converged after {it} iterations (residual {rn:.2e}, tolerance {tol_abs:.2e})")
        return TrainEquilibrium(q=q, outputs=spec.observe_static(q), residual=rn, iterations=it, success=bool(ok),
                                message=msg)

    if q0 is not None:
        q, rn, it = _newton(spec, np.array(q0, dtype=float), phi, tol_abs, min(max_iter, 40))
        if rn <= tol_abs:
            return result(q, rn, it, " from the guess")
    q = np.zeros(spec.n_dof)
    levels = np.linspace(0.0, 1.0, 6) if spec.has_clearance else np.array([1.0])
    total, prev, rn, last = 0, 0.0, np.inf, None
    for s in levels:
        level = spec.with_clearance_scale(s)
        if last is not None and s > 0:
            q = _shift_along_bearing_loads(spec, last, q, s - prev)
        q, rn, it = _newton(level, q, phi, tol_abs if s == 1.0 else 1e-3 * tol_abs**0.5, max_iter)
        total += it
        prev, last = s, level
    return result(q, rn, total, "")


@dataclass(frozen=True)
class TrainModes:
    """Undamped modes of the train linearised at its static equilibrium.

    Attributes
    ----------
    omega : ndarray (n,)
        omega/omega_n, ascending.
    frequency_hz : ndarray (n,)
    shapes : ndarray (n_dof, n)
        Mass-normalised (dimensionless coordinates); complex (``phi^H M phi = 1``) with gyroscopic terms.
    mesh_energy_share : ndarray (n, n_helices)
        Fraction of each mode's strain energy in each helix.
    helix_names : tuple of str
    rigid : ndarray (n,) bool
        omega below 1e-6.
    equilibrium : TrainEquilibrium
    """

    omega: np.ndarray
    frequency_hz: np.ndarray
    shapes: np.ndarray
    mesh_energy_share: np.ndarray
    helix_names: tuple[str, ...]
    rigid: np.ndarray
    equilibrium: TrainEquilibrium
    dof_names: tuple[str, ...] = ()

    def dominant_dofs(self, k: int, n: int = 3) -> list[str]:
        """The ``n`` DOF names with the largest entries of mode ``k`` (kinetic-energy weighting aside)."""
        order = np.argsort(-np.abs(self.shapes[:, k]))[:n]
        return [self.dof_names[i] for i in order]

    def table(self) -> list[dict]:
        """One row per mode, for printing and JSON: mode, omega/omega_n, f [Hz], mesh energy by helix, rigid,
        dominant DOFs."""
        return [{"mode": k + 1, "omega_over_omega_n": float(self.omega[k]), "frequency_hz": float(self.frequency_hz[k]),
                 "mesh_energy": {h: float(self.mesh_energy_share[k, e]) for e, h in enumerate(self.helix_names)},
                 "rigid": bool(self.rigid[k]), "dominant_dofs": self.dominant_dofs(k)}
                for k in range(len(self.omega))]


def gyroscopic_matrix(spec: DynamicsSpec) -> np.ndarray | None:
    """The sum of the families' velocity couplings that do no work (``gyroscopic_matrix`` of a family, e.g. the
    carrier frame's Omega_c G) at the spec's speed, (n, n) dimensionless; None when no family has one."""
    mats = [FAMILIES[name].gyroscopic_matrix(blk, spec.n_dof) for name, blk in spec.families.items()
            if hasattr(FAMILIES[name], "gyroscopic_matrix")]
    return sum(mats) if mats else None


def modal_analysis(spec: DynamicsSpec, equilibrium: TrainEquilibrium | None = None) -> TrainModes:
    """Natural frequencies, mode shapes and mesh energy shares at the static equilibrium.

    Linearisation: mean stiffness of each helix in contact, the tangent of every loaded rolling
    element, the linear elements (and the carrier frame's centripetal softening); no damping. With a
    gyroscopic coupling (:func:`gyroscopic_matrix`, a planetary stage's carrier frame terms) the
    eigenproblem is the gyroscopic one (:func:`herringbone.model.gyroscopic.gyroscopic_modes`): complex
    shapes with ``phi^H M phi = 1``, energies from their moduli.
    """
    eq = equilibrium if equilibrium is not None else static_equilibrium(spec)
    K = spec.static_tangent(eq.q)
    K = 0.5 * (K + K.T)
    G = gyroscopic_matrix(spec)
    if G is None:
        lam, vec = scipy.linalg.eigh(K, spec.M)
        omega = np.sqrt(np.clip(lam, 0.0, None))
    else:
        omega, vec = gyroscopic_modes(spec.M, K, G)
    strain = np.real(np.einsum("ik,ij,jk->k", vec.conj(), K, vec))
    blk = spec.families.get(helical_mesh.FAMILY)
    names = blk.names if blk is not None else ()
    mesh = np.zeros((len(omega), len(names)))
    if blk is not None:
        contact = helical_mesh.in_contact(blk, eq.q)
        for e in np.flatnonzero(contact):
            mesh[:, e] = blk.per_point["kap0"][e] * np.abs(blk.per_point["g"][e] @ vec[blk.dof[e]]) ** 2
    share = np.divide(mesh, strain[:, None], out=np.zeros_like(mesh), where=strain[:, None] > 1e-14)
    return TrainModes(omega=omega, frequency_hz=omega * spec.scales.omega_n / (2 * np.pi), shapes=vec,
                      mesh_energy_share=share, helix_names=tuple(names), rigid=omega < 1e-6, equilibrium=eq,
                      dof_names=tuple(spec.dof_names))
