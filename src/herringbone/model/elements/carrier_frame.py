"""The carrier frame's inertial terms: gyroscopic coupling and centripetal softening of a planetary stage.

A planetary stage is modelled in the frame that turns with the carrier at the constant speed
Omega_c (Lin and Parker 1999, J. Vib. Acoust. 121:316-321, Eq. 1; docs/planetary.md). For every body
j with translations x_j, y_j along the carrier's axes, that frame adds to the equations of motion

    m_j (x'' - 2 Omega_c y' - Omega_c^2 d_x) = F_x,    m_j (y'' + 2 Omega_c x' - Omega_c^2 d_y) = F_y,

i.e. ``M q'' + Omega_c G q' + (K - Omega_c^2 K_Omega) q = f`` with, per body, G_j = [[0, -2 m_j],
[2 m_j, 0]] on (x, y) and K_Omega the Hessian of 1/2 m_j |d_j|^2
(:func:`herringbone.model.planetary.matrices.centripetal_matrix`). For a central member d = (x, y);
for a planet d is its displacement from where the carrier's rotation carries it,
d = (x + u_c sin psi_n, y - u_c cos psi_n) (u_c = r_c theta_c): the planet bearing's preload
m_p Omega_c^2 r_c turns with the carrier, so that a rigid rotation of carrier and planets is a steady
state (Lin and Parker's diag(m, m, 0) per body leaves this term out). The family holds one element per
body with both x and y; its generalised restoring force (the sign of K q, as every family's) is

    f_(x, y) = Omega_c G_j (x', y') - m_j Omega_c^2 B_j^T d_j,   B_j = d d_j / dq,

on x, y and, for a planet, on the carrier's rotation. The skew velocity coupling is what the symmetric
linear element table cannot carry. Omega_c is tied to the excitation: Omega_c / omega_n = ``rate``
omega_e, ``rate`` the signed carrier speed per unit mesh frequency (w_c / (Z_s |w_s - w_c|) of Willis'
speeds), omega_e = omega_m / omega_n the excitation frequency of a point, so a frequency or speed
sweep turns the carrier at each point's own speed. Statics (``static_force``, ``static_tangent``)
hold the centripetal part at the block's ``speed`` (the configured speed); the gyroscopic part does no
work and vanishes at rest.

Dimensionless (docs/model.md §7): q_bar = q/L, tau = omega_n t, forces per k_ref L, so the block holds
``m`` = m_j / m_e (the x, y scale is 1; the carrier's rotation coordinate is u_c / L).
"""

from __future__ import annotations

import numpy as np

from .base import FamilyBlock

__all__ = ["FAMILY", "build", "static_force", "static_tangent", "with_clearance_scale", "observe", "force",
           "jacobian", "observe_dynamic", "at_excitation", "gyroscopic_matrix"]

FAMILY = "carrier_frame"


def build(bodies: list[tuple[str, int, int, int, float, float, float]], rate: float, omega_e: float,
          m_e: float) -> FamilyBlock:
    """The family block of a stage's bodies.

    Parameters
    ----------
    bodies : list of (name, x index, y index, carrier rotation index or -1, a_x, a_y, mass [kg])
        Every body of the stage with both translations; d = (x + a_x u, y + a_y u) with u the carrier's
        dimensionless rotation (a planet: a = (sin psi_n, -cos psi_n); a central member: index -1, a = 0).
    rate : float
        Omega_c / omega_m: signed carrier speed (counter-clockwise) per unit mesh frequency.
    omega_e : float
        omega_m / omega_n of the configured speed (the statics' carrier speed is ``rate omega_e``).
    m_e : float
        Reference mass [kg].

    Returns
    -------
    FamilyBlock
        ``dof`` (B, 3) (x, y, carrier rotation or -1); per point ``m`` (B,) = m_j / m_e and ``speed`` (B,) =
        Omega_c / omega_n; shared ``rate`` (B,) and ``a`` (B, 2).
    """
    n = len(bodies)
    return FamilyBlock(
        family=FAMILY,
        names=tuple(b[0] for b in bodies),
        dof=np.array([b[1:4] for b in bodies], dtype=np.int64).reshape(n, 3),
        per_point={"m": np.array([b[6] / m_e for b in bodies], dtype=float),
                   "speed": np.full(n, float(rate) * float(omega_e))},
        shared={"rate": np.full(n, float(rate)), "a": np.array([b[4:6] for b in bodies], dtype=float).reshape(n, 2)},
    )


def _rows(block: FamilyBlock, n_dof: int) -> np.ndarray:
    """B_j (B, 2, n_dof): d_j = B_j q."""
    out = np.zeros((len(block), 2, n_dof))
    for e, (ix, iy, it) in enumerate(block.dof):
        out[e, 0, ix] = 1.0
        out[e, 1, iy] = 1.0
        if it >= 0:
            out[e, :, it] += block.shared["a"][e]
    return out


def at_excitation(block: FamilyBlock, omega_e: float) -> FamilyBlock:
    """The block with its statics' carrier speed set to ``rate omega_e`` (another operating speed)."""
    return block.with_per_point(speed=block.shared["rate"] * float(omega_e))


def _terms(block: FamilyBlock, q: np.ndarray, v: np.ndarray, speed: np.ndarray) -> np.ndarray:
    """Restoring forces (n_dof, ...) at states q, v (n_dof, ...) and carrier speeds ``speed`` (B,)."""
    B = _rows(block, q.shape[0])
    shape = (-1,) + (1,) * (q.ndim - 1)
    m = block.per_point["m"].reshape(shape)
    w = np.asarray(speed, dtype=float).reshape(shape)
    d = np.einsum("bkn,n...->bk...", B, q)
    ix, iy = block.dof[:, 0], block.dof[:, 1]
    gx, gy = -2.0 * m * w * v[iy], 2.0 * m * w * v[ix]
    out = -np.einsum("bkn,bk...->n...", B, (m * w * w)[:, None] * d)
    np.add.at(out, ix, gx)
    np.add.at(out, iy, gy)
    return out


def static_force(block: FamilyBlock, q: np.ndarray) -> np.ndarray:
    """The centripetal restoring force -m Omega_c^2 B^T d at the block's ``speed``, (n_dof,)."""
    return _terms(block, q, np.zeros_like(q), block.per_point["speed"])


def static_tangent(block: FamilyBlock, q: np.ndarray, n_dof: int) -> np.ndarray:
    """d static_force / dq: -Omega_c^2 K_Omega (n_dof, n_dof) at the block's ``speed``."""
    B = _rows(block, n_dof)
    k = block.per_point["m"] * block.per_point["speed"] ** 2
    return -np.einsum("b,bkn,bkm->nm", k, B, B)


def gyroscopic_matrix(block: FamilyBlock, n_dof: int) -> np.ndarray:
    """Omega_c G at the block's ``speed`` (n_dof, n_dof), skew: d force / d v."""
    G = np.zeros((n_dof, n_dof))
    g = 2.0 * block.per_point["m"] * block.per_point["speed"]
    for e in range(len(block)):
        ix, iy = block.dof[e, :2]
        G[ix, iy] -= g[e]
        G[iy, ix] += g[e]
    return G


def with_clearance_scale(block: FamilyBlock, s: float) -> FamilyBlock:
    """Unchanged (no clearance)."""
    return block


def observe(block: FamilyBlock, q: np.ndarray) -> dict:
    """``displacement`` (B, 2): every body's d (its displacement from the carrier's rigid rotation), dimensionless."""
    return {"displacement": np.einsum("bkn,n->bk", _rows(block, q.shape[0]), q)}


def _speed(block: FamilyBlock, omega) -> np.ndarray:
    return block.shared["rate"] * float(omega)


def force(block: FamilyBlock, psi: np.ndarray, q: np.ndarray, v: np.ndarray, omega) -> np.ndarray:
    """Generalised restoring force (n_dof, N) at states q, v = dq/dtau (n_dof, N), carrier speed ``rate omega``."""
    return _terms(block, q, v, _speed(block, omega))


def jacobian(block: FamilyBlock, psi: np.ndarray, q: np.ndarray, v: np.ndarray,
             omega) -> tuple[np.ndarray, np.ndarray]:
    """(dfdq, dfdv), each (N, n_dof, n_dof), analytic: -Omega_c^2 K_Omega and Omega_c G."""
    n_dof, N = q.shape
    blk = at_excitation(block, omega)
    dq = np.broadcast_to(static_tangent(blk, q, n_dof), (N, n_dof, n_dof)).copy()
    dv = np.broadcast_to(gyroscopic_matrix(blk, n_dof), (N, n_dof, n_dof)).copy()
    return dq, dv


def observe_dynamic(block: FamilyBlock, psi: np.ndarray, q: np.ndarray, v: np.ndarray, omega) -> dict:
    """``displacement`` (B, 2, N): every body's d, dimensionless."""
    return {"displacement": np.einsum("bkn,n...->bk...", _rows(block, q.shape[0]), q)}
