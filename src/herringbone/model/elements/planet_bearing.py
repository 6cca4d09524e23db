"""Line elements of a planetary stage: the planet bearings as a family, and the block builder of all its line elements.

Every element of a planetary stage acts along one line: its deflection is a fixed linear
combination of at most eight DOFs, delta = G q - e(t), and its force F = kappa(t) g(delta) + c delta'
(g the dead zone of half-width b, :func:`herringbone.model.elements.helical_mesh.dead_zone`) is
applied as -G^T F. That is the law of the helical mesh family, whose NumPy functions and compiled
kernel (:mod:`.helical_mesh_kernel`) are general in G. :func:`build` makes the block of such
elements for a given family:

* the sun-planet and ring-planet meshes are blocks of the helical mesh family itself (a helix whose
  G is built here from the stage's geometry instead of :meth:`~.helical_mesh.Helix.projection`), so
  that every output of the helical meshes (mesh deflection, force, stiffness, TE, load share, the
  mesh energy of each mode) covers them;
* the planet bearings are this family, ``planet_bearing``: a linear spring between a planet and the
  pin the carrier's rotation moves, i.e. on three bodies' DOFs (the carrier's rotation among them),
  which the linear element table (two DOFs per element) cannot carry. It is a line element without
  backlash, stiffness wave or error: its NumPy laws are the helical mesh family's, its compiled functions
  (:mod:`.planet_bearing_kernel`) those of a linear spring over the element's used slots only.

Coordinates (docs/planetary.md), in the carrier frame, as Lin and Parker (1999, J. Vib. Acoust.
121:316-321): sun, ring and carrier with x, y and theta, planet n at the angle psi_n with x, y (along
the carrier's axes, not Lin and Parker's radial and tangential zeta, eta: a rotation by psi_n per
planet, which changes no frequency) and theta; rotations enter as u = r theta (r the base radius, for
the carrier the radius of the planet centres). With psi_sn = psi_n - alpha_s and psi_rn = psi_n + alpha_r:

* sun-planet mesh: delta_sn = -x_s sin psi_sn + y_s cos psi_sn + u_s + x_n sin psi_sn - y_n cos psi_sn + u_n
  (with x_n sin psi_sn - y_n cos psi_sn = -zeta_n sin alpha_s - eta_n cos alpha_s);
* ring-planet (internal) mesh: delta_rn = -x_r sin psi_rn + y_r cos psi_rn + u_r + x_n sin psi_rn
  - y_n cos psi_rn - u_n (Lin and Parker's sign: u_r - u_n);
* planet bearing, radial and tangential (planet minus its pin): d_rad = (x_n - x_c) cos psi_n +
  (y_n - y_c) sin psi_n, d_tan = -(x_n - x_c) sin psi_n + (y_n - y_c) cos psi_n - u_c.

Each mesh has the stage's mesh frequency (the reference mesh frequency of a train that is one
stage: frequency ratio 1) and its phase gamma from the tooth numbers and planet angles
(:func:`herringbone.model.planetary.phasing.mesh_phases`): its stiffness wave is delayed by gamma
mesh periods (the ``phase`` of :class:`~herringbone.model.mesh_stiffness.RectangularMeshStiffness`)
and its error e sin(psi + phi) by the same amount (phi = -2 pi gamma).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..mesh_stiffness import RectangularMeshStiffness
from . import helical_mesh
from .base import FamilyBlock

__all__ = ["FAMILY", "KINDS", "LineElement", "build", "static_force", "static_tangent", "with_clearance_scale",
           "observe", "force", "jacobian", "observe_dynamic", "deflections"]

FAMILY = "planet_bearing"
KERNEL = "herringbone.model.elements.planet_bearing_kernel"
#: Element kinds, stored per element as the shared integer array ``kind``.
KINDS = ("sun_planet", "ring_planet", "bearing_radial", "bearing_tangential")


@dataclass(frozen=True)
class LineElement:
    """One line element in SI units.

    Attributes
    ----------
    name : str
    kind : str
        One of :data:`KINDS`.
    terms : tuple of (str, str, float)
        (node, direction, coefficient) of G: dimensionless on x and y, [m] on theta (the radius of
        u = r theta); at most eight, DOFs the topology lacks (grounded) left out.
    mean_stiffness : float
        [N/m].
    wave : RectangularMeshStiffness or None
        The stiffness wave of a mesh (its mean is ``mean_stiffness``); None for a constant stiffness.
    fourier_order : int
    damping : float
        [N s/m].
    half_backlash, te_amplitude : float
        [m].
    te_phase : float
        [rad].
    static_error : float
        e0 [m] of delta = G q - e0: a planet pin's position error along the bearing's line (radial outward,
        tangential counter-clockwise), 0 for a mesh.
    """

    name: str
    kind: str
    terms: tuple
    mean_stiffness: float
    wave: RectangularMeshStiffness | None
    fourier_order: int
    damping: float
    half_backlash: float = 0.0
    te_amplitude: float = 0.0
    te_phase: float = 0.0
    static_error: float = 0.0


def build(elements: list[LineElement], topology, k_ref: float, c_ref: float, length: float,
          family: str = FAMILY) -> FamilyBlock:
    """The block of ``family`` (this one, or ``helical_mesh`` for the meshes): the per-point and shared arrays of
    :func:`herringbone.model.elements.helical_mesh.build` (so the helical mesh kernel reads it), plus the shared
    ``kind`` (n,) int64 (index into :data:`KINDS`).

    Unused G slots hold other DOFs of the train (distinct, as the NumPy tangent's fancy indexing needs) with
    coefficient 0.
    """
    n = len(elements)
    order = max([e.fourier_order for e in elements if e.wave is not None], default=0)
    dof = np.zeros((n, 8), dtype=np.int64)
    g = np.zeros((n, 8))
    kap_a, kap_b = np.zeros((n, order)), np.zeros((n, order))
    S = topology.scale
    for k, el in enumerate(elements):
        if not 0 < len(el.terms) <= 8:
            raise ValueError(f"line element '{el.name}' has {len(el.terms)} terms (1 to 8)")
        idx = [topology.index(node, d) for node, d, _ in el.terms]
        spare = [i for i in range(topology.n_dof) if i not in idx][:8 - len(idx)]
        if len(idx) + len(spare) < 8:
            raise ValueError(f"line element '{el.name}': the train has {topology.n_dof} DOFs, fewer than the 8 "
                             "slots of a line element")
        dof[k, :] = idx + spare
        g[k, :len(idx)] = [c * S[i] for (_, _, c), i in zip(el.terms, idx)]
        if el.wave is not None and el.fourier_order:
            a, b = el.wave.fourier(el.fourier_order)
            kap_a[k, :el.fourier_order] = np.asarray(a) / k_ref
            kap_b[k, :el.fourier_order] = np.asarray(b) / k_ref
    return FamilyBlock(
        family=family, names=tuple(e.name for e in elements), dof=dof,
        per_point={
            "g": g, "kap0": np.array([e.mean_stiffness / k_ref for e in elements]), "kap_a": kap_a, "kap_b": kap_b,
            "c": np.array([e.damping / c_ref for e in elements]),
            "b": np.array([e.half_backlash / length for e in elements]),
            "te_amp": np.array([e.te_amplitude / length for e in elements]), "e0": np.array([e.static_error / length for e in elements]),
            "te_a": np.zeros((n, 0)), "te_b": np.zeros((n, 0)),
        },
        shared={
            "te_phase": np.array([e.te_phase for e in elements], dtype=float),
            "contact_only": np.zeros(n, dtype=bool), "freq_ratio": np.ones(n), "te_rate": np.ones(n),
            "kind": np.array([KINDS.index(e.kind) for e in elements], dtype=np.int64),
        },
    )


# The static and dynamic NumPy laws of the bearings are those of the helical mesh family (general in G); the compiled
# kernel (planet_bearing_kernel) is their linear special case.
deflections = helical_mesh.deflections
static_force = helical_mesh.static_force
static_tangent = helical_mesh.static_tangent
with_clearance_scale = helical_mesh.with_clearance_scale
force = helical_mesh.force
jacobian = helical_mesh.jacobian
stiffness = helical_mesh.stiffness


def observe(block: FamilyBlock, q: np.ndarray) -> dict:
    """Static ``deflection`` and ``force`` (dimensionless, planet minus pin positive) of every bearing, (n,) each."""
    out = helical_mesh.observe(block, q)
    return {"deflection": out["mesh_deflection"], "force": out["mesh_force"]}


def observe_dynamic(block: FamilyBlock, psi: np.ndarray, q: np.ndarray, v: np.ndarray, omega) -> dict:
    """Dynamic ``deflection`` (G q) and ``force`` (k delta + c delta') of every element, (n, N) each, and the
    ``bearing_force`` (n_bearing, 2, N) of every planet bearing with its ``bearing_names``.

    A planet bearing is a radial and a tangential element (:data:`KINDS`); its reaction, the force the planet
    exerts on its pin (x, y in the carrier frame, dimensionless per k_ref L), is the sum over the two of
    F g_xy, with g_xy the element's G entries on the planet's x and y (its first two terms: a planet is never
    grounded). The bearing is named as its elements without the ``.radial`` suffix."""
    out = helical_mesh.observe_dynamic(block, psi, q, v, omega)
    force = out["mesh_force"]
    kind = block.shared["kind"]
    radial = np.flatnonzero(kind == KINDS.index("bearing_radial"))
    g = block.per_point["g"]
    reaction = np.stack([force[k] * g[k, :2, None] + force[k + 1] * g[k + 1, :2, None] for k in radial])
    names = tuple(block.names[k].removesuffix(".radial") for k in radial)
    if np.any(kind[radial + 1] != KINDS.index("bearing_tangential")):
        raise ValueError(f"planet bearing elements of {names} are not radial-tangential pairs")
    return {"deflection": out["mesh_deflection"], "force": force, "bearing_force": reaction,
            "bearing_names": names}
