"""DynamicsSpec: one definition of a train's dimensionless dynamics, shared by every view.

    M_bar q'' + (linear elements) + sum over families of their forces = f_const + f_fluct cos(r psi)

with psi = omega_e tau the phase of the reference mesh. The spec holds the diagonal mass, the
linear element table, one :class:`~herringbone.model.elements.base.FamilyBlock` per element
family present, the loads, the scales and the train's rigid-body rotation. Statics and modes use
its ``static_*`` methods; a compiled kernel reads the same arrays.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .elements import FAMILIES
from .elements.base import FamilyBlock
from .elements.linear import LinearTable
from .topology import Topology

__all__ = ["Scales", "DynamicsSpec", "reported_bearings"]


@dataclass(frozen=True)
class Scales:
    """Scales of the dimensionless form.

    Attributes
    ----------
    length : float
        L [m].
    k_ref : float
        Reference stiffness [N/m] (mean of the reference helix's unscaled wave).
    m_e : float
        Reference mass [kg] (Eq. 31 for the reference helix).
    omega_n : float
        sqrt(k_ref/m_e) [rad/s].
    omega_m : float
        Reference mesh angular frequency [rad/s].
    """

    length: float
    k_ref: float
    m_e: float
    omega_n: float
    omega_m: float

    @property
    def force(self) -> float:
        """k_ref L [N]: the unit of dimensionless forces."""
        return self.k_ref * self.length


@dataclass(frozen=True)
class DynamicsSpec:
    """The assembled dimensionless train (build it with :func:`herringbone.model.train.build_train`).

    Attributes
    ----------
    name : str
    topology : Topology
    mass : ndarray (n,)
        Diagonal of M_bar.
    linear : LinearTable
    families : dict of str -> FamilyBlock
        Only the families present, in :data:`~herringbone.model.elements.FAMILIES` order.
    f_const, f_fluct : ndarray (n,)
        Mean load and amplitude of the fluctuating load (dimensionless).
    fluct_ratio : float
        Load fluctuation frequency over the reference mesh frequency.
    omega : float
        omega_e = omega_m/omega_n.
    scales : Scales
    rigid_modes : ndarray (n, k)
        Orthonormal rigid-body rotations of the train (k = 0 or 1).
    info : dict
        SI quantities for outputs (torques, shaft speeds, helix and bearing records).
    """

    name: str
    topology: Topology
    mass: np.ndarray
    linear: LinearTable
    families: dict
    f_const: np.ndarray
    f_fluct: np.ndarray
    fluct_ratio: float
    omega: float
    scales: Scales
    rigid_modes: np.ndarray
    info: dict = field(default_factory=dict)

    @property
    def n_dof(self) -> int:
        return self.topology.n_dof

    @property
    def dof_names(self) -> tuple[str, ...]:
        return self.topology.dof_names

    @property
    def M(self) -> np.ndarray:
        return np.diag(self.mass)

    @property
    def K(self) -> np.ndarray:
        """Stiffness of the linear elements (n, n)."""
        return self.linear.stiffness_matrix(self.n_dof)

    @property
    def C(self) -> np.ndarray:
        """Damping of the linear elements (n, n)."""
        return self.linear.damping_matrix(self.n_dof)

    def block(self, family: str) -> FamilyBlock | None:
        return self.families.get(family)

    def static_force(self, q: np.ndarray) -> np.ndarray:
        """Restoring force of every element in the static state (linear and families), (n,)."""
        r = self.K @ q
        for name, blk in self.families.items():
            r = r + FAMILIES[name].static_force(blk, q)
        return r

    def static_residual(self, q: np.ndarray) -> np.ndarray:
        """static_force(q) - f_const, (n,)."""
        return self.static_force(q) - self.f_const

    def static_tangent(self, q: np.ndarray) -> np.ndarray:
        """d static_force / dq, (n, n)."""
        J = self.K
        for name, blk in self.families.items():
            J = J + FAMILIES[name].static_tangent(blk, q, self.n_dof)
        return J

    def with_clearance_scale(self, s: float) -> "DynamicsSpec":
        """The spec with every clearance (backlash, bearing clearance) multiplied by ``s``."""
        return replace(self, families={n: FAMILIES[n].with_clearance_scale(b, s) for n, b in self.families.items()})

    def at_excitation(self, omega_e: float) -> "DynamicsSpec":
        """The spec at the excitation frequency ``omega_e`` (omega_m / omega_n): ``omega``, ``scales.omega_m`` and
        the static state of every family whose statics depend on it (the family's ``at_excitation``: the carrier
        frame's speed, the journal bearings' shaft speeds). The arithmetic is the builder's (omega_m = omega_e
        omega_n, omega = omega_m / omega_n), so the result equals the spec built with
        ``excitation.frequency_ratio = omega_e`` to the last bit."""
        omega_m = float(omega_e) * self.scales.omega_n
        omega = omega_m / self.scales.omega_n
        fams = {n: (FAMILIES[n].at_excitation(b, omega) if hasattr(FAMILIES[n], "at_excitation") else b)
                for n, b in self.families.items()}
        return replace(self, families=fams, omega=omega, scales=replace(self.scales, omega_m=omega_m))

    @property
    def has_clearance(self) -> bool:
        probe = self.with_clearance_scale(0.0)
        return any(not all(np.array_equal(b.per_point[k], probe.families[n].per_point[k]) for k in b.per_point)
                   for n, b in self.families.items())

    def observe_static(self, q: np.ndarray) -> dict:
        """Family -> its named static outputs by element (see each family's ``observe``)."""
        return {n: FAMILIES[n].observe(b, q) for n, b in self.families.items()}

    def dynamic_force(self, psi: np.ndarray, q: np.ndarray, v: np.ndarray, *, linear: bool = True,
                      omega=None) -> np.ndarray:
        """Restoring force of every element at phases ``psi`` (N,), positions ``q``, velocities ``v`` = dq/dtau
        (n, N), shape (n, N); ``M q'' + dynamic_force = external_force`` is the equation of motion.

        ``linear``: include K q + C v of the linear elements (False: the element families only, the
        ``f_nl`` of a :class:`~herringbone.resonance.hb.SecondOrderSystem`). ``omega``: the
        excitation frequency (default ``self.omega``; an (N,) array aligned with the samples is allowed).
        """
        w = self.omega if omega is None else omega
        r = self.K @ q + self.C @ v if linear else np.zeros(np.shape(q))
        for name, blk in self.families.items():
            r = r + FAMILIES[name].force(blk, psi, q, v, w)
        return r

    def dynamic_jacobian(self, psi: np.ndarray, q: np.ndarray, v: np.ndarray, *, linear: bool = True,
                         omega=None) -> tuple[np.ndarray, np.ndarray]:
        """Derivatives ``(d/dq, d/dv)`` of :meth:`dynamic_force`, each (N, n, n) (``[j, i, l] = d f_i / d x_l``)."""
        w = self.omega if omega is None else omega
        N = np.shape(q)[1]
        shape = (N, self.n_dof, self.n_dof)
        dq = np.broadcast_to(self.K, shape).copy() if linear else np.zeros(shape)
        dv = np.broadcast_to(self.C, shape).copy() if linear else np.zeros(shape)
        for name, blk in self.families.items():
            a, b = FAMILIES[name].jacobian(blk, psi, q, v, w)
            dq += a
            dv += b
        return dq, dv

    def external_force(self, psi: np.ndarray) -> np.ndarray:
        """f_const + f_fluct cos(fluct_ratio psi) at phases ``psi`` (N,), shape (n, N)."""
        psi = np.asarray(psi, dtype=float)
        return self.f_const[:, None] + self.f_fluct[:, None] * np.cos(self.fluct_ratio * psi)[None, :]

    def observe_dynamic(self, psi: np.ndarray, q: np.ndarray, v: np.ndarray, omega=None) -> dict:
        """Family -> its named dynamic outputs by element, (n_el, N) or (n_el, 2, N) (see each family's
        ``observe_dynamic``)."""
        w = self.omega if omega is None else omega
        return {n: FAMILIES[n].observe_dynamic(b, psi, q, v, w) for n, b in self.families.items()}

    def to_si(self, q: np.ndarray) -> np.ndarray:
        """Physical coordinates [m, rad] of dimensionless ``q`` (n, ...)."""
        s = (self.scales.length * self.topology.scale).reshape((-1,) + (1,) * (np.ndim(q) - 1))
        return np.asarray(q) * s


def reported_bearings(spec: DynamicsSpec, family: str, outputs: dict) -> tuple[str, ...]:
    """Names of the bearings whose reactions ``outputs`` (the family's part of
    :meth:`DynamicsSpec.observe_dynamic`) report in ``bearing_force``: the family's ``bearing_names`` where it
    gives them (a family whose elements are parts of bearings, such as the radial and tangential springs of a
    planet bearing), else its elements' names."""
    return tuple(outputs.get("bearing_names", spec.families[family].names))

