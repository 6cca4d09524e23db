"""Test support: the SI quantities of the paper's pair read from the assembled train, in the 24-DOF order.

The ISO and bearing tests were written against the 24-DOF SI model (model/assembly.py, removed in
issue 9). They check the physics of one gear pair, so they read the same SI numbers from the train
built from a flat configuration: geometry and ISO stiffness of mesh ``main``, the helices' waves,
the SI mass, stiffness and mesh rows back-transformed from the dimensionless spec
(q_SI = L S q_bar: K_SI = k_ref S^-1 K_bar S^-1, M_SI = m_e S^-1 M_bar S^-1, G_SI = G_bar S^-1), with
the DOFs permuted to the old order x1 y1 z1 theta1 ... x4 y4 z4 theta4 xA1 yA1 ... xB2 yB2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from herringbone.config import HerringboneConfig
from herringbone.config.run import as_run_config

OLD_NAMES = [f"g{j}.{c}" for j in (1, 2, 3, 4) for c in ("x", "y", "z", "theta")] + [
    f"n{b}.{c}" for b in ("A1", "A2", "B1", "B2") for c in ("x", "y")]


@dataclass(frozen=True)
class SIPair:
    config: HerringboneConfig
    spec: object
    geometry: object
    iso: object
    waves: tuple
    masses: np.ndarray
    M: np.ndarray
    K: np.ndarray
    G: np.ndarray
    k_ref: float
    m_e: float
    input_torque: float
    mesh_period: float
    bearings: tuple


def si_pair(config: HerringboneConfig) -> SIPair:
    run = as_run_config(config)
    spec = run.spec()
    perm = np.array([spec.dof_names.index(n) for n in OLD_NAMES])
    s = (spec.scales.length * spec.topology.scale)[perm] / spec.scales.length  # S per DOF
    inv = np.diag(1.0 / s)
    K = spec.scales.k_ref * inv @ spec.K[np.ix_(perm, perm)] @ inv
    M = spec.scales.m_e * inv @ spec.M[np.ix_(perm, perm)] @ inv
    mesh = spec.families["helical_mesh"]
    G = np.zeros((2, spec.n_dof))
    for e in range(2):
        G[e, mesh.dof[e]] = mesh.per_point["g"][e]
    G = G[:, perm] @ inv
    rec = spec.info["meshes"]["main"]
    return SIPair(config=run.flat, spec=spec, geometry=rec.geometry, iso=rec.iso,
                  waves=tuple(h.wave for h in spec.info["helices"]), masses=np.diag(M).copy(), M=M, K=K, G=G,
                  k_ref=spec.scales.k_ref, m_e=spec.scales.m_e, input_torque=spec.info["input_torque"],
                  mesh_period=2.0 * math.pi / spec.scales.omega_m,
                  bearings=tuple((*spec.info["ball_bearings"], *spec.info["roller_bearings"])))
