"""The radial rolling-element law shared by the ball and roller bearing families (docs/model.md §5).

delta_k = x cos(theta_k) + y sin(theta_k) - c_r, Q_k = K_n [delta_k]_+^n, F = sum_k Q_k (cos, sin),
with theta_k = theta_0 + 2 pi k / Z + rho psi (rho: cage angle rate per unit reference-mesh phase,
0 for a frozen cage). The force evaluations call the physics functions of
:mod:`herringbone.model.bearing`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..bearing import bearing_tangent_stiffness, rolling_law_cs, rolling_tangent_cs
from .base import FamilyBlock

__all__ = ["RollingBearing", "build_block", "static_force", "static_tangent", "with_clearance_scale", "observe"]


@dataclass(frozen=True)
class RollingBearing:
    """One radial rolling bearing in SI units, acting between a node and ground.

    Attributes
    ----------
    name, node : str
    contact_constant : float
        K_n [N/m^n] of one rolling element (both raceway contacts in series).
    clearance : float
        Per-element radial offset c_r [m].
    exponent : float
    n_elements : int
    cage_ratio : float
        Cage angle rate / reference mesh phase rate (signed, 0 when frozen).
    cage_phase : float
        theta_0 [rad].
    """

    name: str
    node: str
    contact_constant: float
    clearance: float
    exponent: float
    n_elements: int
    cage_ratio: float
    cage_phase: float


def build_block(family: str, bearings: list[RollingBearing], topology, k_ref: float, length: float) -> FamilyBlock:
    """Per point: ``kn`` (n,) = K_n L^(n-1)/k_ref, ``clear`` (n,) = c_r/L. Shared: ``exp``, ``n_balls``,
    ``cage_ratio``, ``cage_phase`` (n,)."""
    return FamilyBlock(
        family=family,
        names=tuple(b.name for b in bearings),
        dof=np.array([[topology.index(b.node, "x"), topology.index(b.node, "y")] for b in bearings],
                     dtype=np.int64).reshape(len(bearings), 2),
        per_point={
            "kn": np.array([b.contact_constant * length ** (b.exponent - 1.0) / k_ref for b in bearings]),
            "clear": np.array([b.clearance / length for b in bearings]),
        },
        shared={
            "exp": np.array([b.exponent for b in bearings]),
            "n_balls": np.array([b.n_elements for b in bearings], dtype=np.int64),
            "cage_ratio": np.array([b.cage_ratio for b in bearings]),
            "cage_phase": np.array([b.cage_phase for b in bearings]),
        },
    )


def element_angles(block: FamilyBlock, e: int, psi: float = 0.0) -> np.ndarray:
    """Angles theta_k of bearing ``e``'s rolling elements at reference phase ``psi``, (Z,)."""
    s = block.shared
    z = int(s["n_balls"][e])
    return s["cage_phase"][e] + 2.0 * np.pi * np.arange(z) / z + s["cage_ratio"][e] * psi


def _static_groups(block: FamilyBlock) -> list[tuple[np.ndarray, float, np.ndarray, np.ndarray]]:
    """The bearings of equal element count and exponent, evaluated together at psi = 0: (indices (g,), exponent,
    cos and sin of their element angles (g, Z))."""
    groups: dict[tuple[int, float], list[int]] = {}
    for e in range(len(block)):
        groups.setdefault((int(block.shared["n_balls"][e]), float(block.shared["exp"][e])), []).append(e)
    out = []
    for (_, n), idx in groups.items():
        a = np.stack([element_angles(block, e) for e in idx])
        out.append((np.array(idx, dtype=np.int64), n, np.cos(a), np.sin(a)))
    return out


def forces(block: FamilyBlock, q: np.ndarray) -> np.ndarray:
    """Static (psi = 0) restoring forces (Fx, Fy) of every bearing, (n, 2)."""
    p = block.per_point
    out = np.zeros((len(block), 2))
    for idx, n, c, s in _static_groups(block):
        d = block.dof[idx]
        fx, fy = rolling_law_cs(q[d[:, 0]], q[d[:, 1]], c, s, p["kn"][idx][:, None], p["clear"][idx][:, None], n)
        out[idx, 0], out[idx, 1] = fx, fy
    return out


def static_force(block: FamilyBlock, q: np.ndarray) -> np.ndarray:
    out = np.zeros(q.shape[0])
    np.add.at(out, block.dof, forces(block, q))
    return out


def static_tangent(block: FamilyBlock, q: np.ndarray, n_dof: int) -> np.ndarray:
    p = block.per_point
    J = np.zeros((n_dof, n_dof))
    for idx, n, c, s in _static_groups(block):
        d = block.dof[idx]
        k = rolling_tangent_cs(q[d[:, 0]], q[d[:, 1]], c, s, p["kn"][idx][:, None], p["clear"][idx][:, None], n)
        for g, e in enumerate(idx):
            J[np.ix_(block.dof[e], block.dof[e])] += k[g]
    return J


def with_clearance_scale(block: FamilyBlock, s: float) -> FamilyBlock:
    return block.with_per_point(clear=s * block.per_point["clear"])


def observe(block: FamilyBlock, q: np.ndarray) -> dict:
    """``bearing_force`` (n, 2): the static reactions (x, y), dimensionless."""
    return {"bearing_force": forces(block, q)}


# ---- the dynamic part of the contract (NumPy, vectorised over N time samples) ----------------------------------
def _angle_parts(block: FamilyBlock, idx, psi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The two terms of theta_k = (theta_0 + 2 pi k / Z) + rho psi of the bearings ``idx`` (one element count Z):
    (g, 1, Z) and (g, N, 1)."""
    s = block.shared
    z = int(s["n_balls"][idx[0]])
    a = s["cage_phase"][idx][:, None, None] + 2.0 * np.pi * np.arange(z)[None, None, :] / z
    return a, s["cage_ratio"][idx][:, None, None] * np.asarray(psi, dtype=float)[None, :, None]


def element_angles_over(block: FamilyBlock, e: int, psi: np.ndarray) -> np.ndarray:
    """Angles theta_k = theta_0 + 2 pi k / Z + rho psi of bearing ``e`` at the phases ``psi`` (N,), (N, Z)."""
    a, r = _angle_parts(block, [e], psi)
    return (a + r)[0]


def dynamic_forces(block: FamilyBlock, psi: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Restoring forces (Fx, Fy) of every bearing at the phases ``psi`` (N,), shape (n, 2, N).

    ``q`` (n_dof, N). Evaluated by the law of :func:`herringbone.model.bearing.bearing_force`
    (:func:`~herringbone.model.bearing.rolling_law`, the bearings of one element count and exponent in one call)
    with the rolling-element angles of :func:`element_angles_over`, their cosines and sines by angle addition
    (theta_k = a_k + rho psi: the trigonometric functions of Z + N angles, not of N Z).
    """
    p, s = block.per_point, block.shared
    psi = np.asarray(psi, dtype=float)
    out = np.zeros((len(block), 2, psi.shape[0]))
    groups: dict[tuple, list[int]] = {}
    for e in range(len(block)):  # bearings with one element count and exponent are evaluated together
        groups.setdefault((int(s["n_balls"][e]), float(s["exp"][e])), []).append(e)
    for (_, n), idx in groups.items():
        ix, iy = block.dof[idx, 0], block.dof[idx, 1]
        a, r = _angle_parts(block, idx, psi)  # (g, 1, Z), (g, N, 1)
        ca, sa, cr, sr = np.cos(a), np.sin(a), np.cos(r), np.sin(r)
        col = (slice(None), None, None)
        fx, fy = rolling_law_cs(q[ix], q[iy], ca * cr - sa * sr, sa * cr + ca * sr, p["kn"][idx][col],
                                p["clear"][idx][col], n)
        out[idx, 0], out[idx, 1] = fx, fy
    return out


def force(block: FamilyBlock, psi: np.ndarray, q: np.ndarray, v: np.ndarray, omega) -> np.ndarray:
    """Generalised bearing force (n_dof, N), the sign of :func:`static_force`.

    ``psi`` (N,), ``q`` (n_dof, N); the law does not depend on ``v`` (bearing damping is a linear
    element) nor on ``omega`` (the cage angle is rho psi); both are accepted for the contract.
    """
    out = np.zeros(q.shape)
    f = dynamic_forces(block, psi, q)
    for e in range(len(block)):
        out[block.dof[e]] += f[e]
    return out


def jacobian(block: FamilyBlock, psi: np.ndarray, q: np.ndarray, v: np.ndarray,
             omega) -> tuple[np.ndarray, np.ndarray]:
    """Exact derivatives of :func:`force`, ``(dfdq, dfdv)`` each (N, n_dof, n_dof); dfdv = 0.

    A loaded element (delta_k > 0) adds n K_n delta_k^(n-1) (cos, sin)^T (cos, sin)
    (:func:`herringbone.model.bearing.bearing_tangent_stiffness`).
    """
    p, s = block.per_point, block.shared
    n_dof, N = q.shape
    dq = np.zeros((N, n_dof, n_dof))
    for e in range(len(block)):
        d = block.dof[e]
        dq[(slice(None),) + np.ix_(d, d)] += bearing_tangent_stiffness(
            q[d[0]], q[d[1]], element_angles_over(block, e, psi), p["kn"][e], p["clear"][e], s["exp"][e])
    return dq, np.zeros((N, n_dof, n_dof))


def observe_dynamic(block: FamilyBlock, psi: np.ndarray, q: np.ndarray, v: np.ndarray, omega) -> dict:
    """``bearing_force`` (n, 2, N): the reactions (x, y) of every bearing, dimensionless (per k_ref L)."""
    return {"bearing_force": dynamic_forces(block, psi, q)}


__all__ += ["element_angles_over", "dynamic_forces", "force", "jacobian", "observe_dynamic"]
