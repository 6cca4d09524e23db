"""Mass, stiffness, gyroscopic and centripetal matrices of Lin and Parker's planetary model.

Coordinates (Lin and Parker 1999, J. Vib. Acoust. 121:316-321, Fig. 1), all in the frame that
rotates with the carrier at the constant speed Omega_c, in metres:

* central member j in (carrier, ring, sun): ``x_j``, ``y_j`` (translations along the carrier's
  axes) and ``u_j = r_j theta_j`` (rotation times its base radius; for the carrier the radius of
  the circle of planet centres);
* planet n at the angle psi_n: ``zeta_n`` (radial), ``eta_n`` (tangential, counter-clockwise) and
  ``u_n = r_p theta_n``.

The DOF vector is ``[x_c, y_c, u_c, x_r, y_r, u_r, x_s, y_s, u_s, zeta_1, eta_1, u_1, ...]``,
3 (N + 3) entries. With psi_sn = psi_n - alpha_s and psi_rn = psi_n + alpha_r, the mesh
deflections (compression positive) and the planet bearing deflections are

    delta_sn = -x_s sin psi_sn + y_s cos psi_sn - zeta_n sin alpha_s - eta_n cos alpha_s + u_s + u_n
    delta_rn = -x_r sin psi_rn + y_r cos psi_rn + zeta_n sin alpha_r - eta_n cos alpha_r + u_r - u_n
    d_rad,n  = zeta_n - (x_c cos psi_n + y_c sin psi_n)
    d_tan,n  = eta_n - (-x_c sin psi_n + y_c cos psi_n + u_c)

each a row vector ``g`` with ``delta = g q``. The potential energy is
``1/2 sum_n (k_sp delta_sn^2 + k_rp delta_rn^2 + k_p (d_rad,n^2 + d_tan,n^2)) + 1/2 sum_j
(k_j (x_j^2 + y_j^2) + k_ju u_j^2)`` with ``k_ju = k_theta,j / r_j^2``, so
``K = sum_n (k_sp g_sn^T g_sn + k_rp g_rn^T g_rn + k_p (b_rad^T b_rad + b_tan^T b_tan)) + K_support``.
The equations of motion (Lin and Parker's Eq. 1) are

    M q'' + Omega_c G q' + (K - Omega_c^2 K_Omega) q = f

with ``M = diag(m_j, m_j, I_j / r_j^2, ...)``, per body ``G_j = [[0, -2 m_j, 0], [2 m_j, 0, 0],
[0, 0, 0]]`` and ``K_Omega,j = diag(m_j, m_j, 0)``. A grounded support removes its DOFs
(:func:`free_dofs`); a free support adds nothing.
"""

from __future__ import annotations

import math

import numpy as np

from .stage import CENTRAL, PlanetaryStage

__all__ = ["dof_names", "n_dof", "central_index", "planet_index", "mesh_rows", "bearing_rows",
           "support_stiffness", "free_dofs", "mass_matrix", "stiffness_matrix", "gyroscopic_matrix",
           "centripetal_matrix"]


def n_dof(stage: PlanetaryStage) -> int:
    """3 (N + 3)."""
    return 3 * (stage.n_planets + 3)


def central_index(member: str) -> int:
    """Index of ``x`` of a central member (``y`` and ``u`` follow)."""
    return 3 * CENTRAL.index(member)


def planet_index(n: int) -> int:
    """Index of ``zeta`` of planet ``n`` (0-based; ``eta`` and ``u`` follow)."""
    return 9 + 3 * n


def dof_names(stage: PlanetaryStage) -> list[str]:
    """``carrier.x, carrier.y, carrier.u, ring.x, ..., planet1.zeta, planet1.eta, planet1.u, ...``."""
    names = [f"{m}.{d}" for m in CENTRAL for d in ("x", "y", "u")]
    for n in range(stage.n_planets):
        names += [f"planet{n + 1}.{d}" for d in ("zeta", "eta", "u")]
    return names


def mesh_rows(stage: PlanetaryStage) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``g_sn`` and ``g_rn`` with ``delta_sn = g_sn q``, ``delta_rn = g_rn q``.

    Returns
    -------
    g_s, g_r : ndarray (N, n_dof), dimensionless
    """
    psi = stage.angles_rad
    a_s = math.radians(stage.meshes.sun_pressure_angle_deg)
    a_r = math.radians(stage.meshes.ring_pressure_angle_deg)
    n, nd = stage.n_planets, n_dof(stage)
    g_s, g_r = np.zeros((n, nd)), np.zeros((n, nd))
    js, jr = central_index("sun"), central_index("ring")
    for k in range(n):
        p = planet_index(k)
        ps, pr = psi[k] - a_s, psi[k] + a_r
        g_s[k, js:js + 3] = (-math.sin(ps), math.cos(ps), 1.0)
        g_s[k, p:p + 3] = (-math.sin(a_s), -math.cos(a_s), 1.0)
        g_r[k, jr:jr + 3] = (-math.sin(pr), math.cos(pr), 1.0)
        g_r[k, p:p + 3] = (math.sin(a_r), -math.cos(a_r), -1.0)
    return g_s, g_r


def bearing_rows(stage: PlanetaryStage) -> tuple[np.ndarray, np.ndarray]:
    """Rows of the radial and tangential planet bearing deflections (planet minus carrier pin).

    Returns
    -------
    b_rad, b_tan : ndarray (N, n_dof), dimensionless
    """
    psi = stage.angles_rad
    n, nd = stage.n_planets, n_dof(stage)
    b_rad, b_tan = np.zeros((n, nd)), np.zeros((n, nd))
    jc = central_index("carrier")
    for k in range(n):
        p = planet_index(k)
        c, s = math.cos(psi[k]), math.sin(psi[k])
        b_rad[k, p] = 1.0
        b_rad[k, jc:jc + 2] = (-c, -s)
        b_tan[k, p + 1] = 1.0
        b_tan[k, jc:jc + 3] = (s, -c, -1.0)
    return b_rad, b_tan


def support_stiffness(stage: PlanetaryStage) -> np.ndarray:
    """Diagonal support stiffness per DOF [N/m]: 0 free, inf grounded, torsional as k_theta / r^2.

    Returns
    -------
    ndarray (n_dof,)
    """
    k = np.zeros(n_dof(stage))
    for m in CENTRAL:
        body = stage.member(m)
        j = central_index(m)
        k[j:j + 2] = body.support.k_translational
        k[j + 2] = body.support.k_torsional / body.base_radius_m ** 2
    return k


def free_dofs(stage: PlanetaryStage) -> np.ndarray:
    """Boolean mask (n_dof,) of the DOFs that are not grounded."""
    return np.isfinite(support_stiffness(stage))


def mass_matrix(stage: PlanetaryStage) -> np.ndarray:
    """``M`` (n_dof, n_dof) [kg]."""
    d = []
    for m in CENTRAL:
        b = stage.member(m)
        d += [b.mass_kg, b.mass_kg, b.equivalent_mass_kg]
    p = stage.planets
    d += [p.mass_kg, p.mass_kg, p.equivalent_mass_kg] * stage.n_planets
    return np.diag(d)


def stiffness_matrix(stage: PlanetaryStage) -> np.ndarray:
    """``K`` (n_dof, n_dof) [N/m]: meshes, planet bearings and the finite supports (grounded ones as 0)."""
    g_s, g_r = mesh_rows(stage)
    b_rad, b_tan = bearing_rows(stage)
    k = (stage.meshes.sun_planet_N_per_m * g_s.T @ g_s + stage.meshes.ring_planet_N_per_m * g_r.T @ g_r
         + stage.planets.bearing_N_per_m * (b_rad.T @ b_rad + b_tan.T @ b_tan))
    ks = support_stiffness(stage)
    k += np.diag(np.where(np.isfinite(ks), ks, 0.0))
    return k


def _per_body(stage: PlanetaryStage, block) -> np.ndarray:
    masses = [stage.member(m).mass_kg for m in CENTRAL] + [stage.planets.mass_kg] * stage.n_planets
    out = np.zeros((n_dof(stage), n_dof(stage)))
    for i, m in enumerate(masses):
        out[3 * i:3 * i + 3, 3 * i:3 * i + 3] = block(m)
    return out


def gyroscopic_matrix(stage: PlanetaryStage) -> np.ndarray:
    """``G`` (n_dof, n_dof) [kg], skew-symmetric; the damping-like term is ``Omega_c G q'``."""
    return _per_body(stage, lambda m: np.array([[0.0, -2.0 * m, 0.0], [2.0 * m, 0.0, 0.0], [0.0, 0.0, 0.0]]))


def centripetal_matrix(stage: PlanetaryStage) -> np.ndarray:
    """``K_Omega`` (n_dof, n_dof) [kg]; the stiffness term is ``-Omega_c^2 K_Omega q``.

    The Hessian of ``1/2 sum_j m_j (x_j^2 + y_j^2) + 1/2 sum_n m_p (zeta_n^2 + (eta_n - u_c)^2)``: every
    central member's translation, and each planet's displacement from where the carrier's rotation u_c
    carries it. Lin and Parker's diag(m, m, 0) per body puts m_p on eta_n alone; that drops the
    geometric stiffness of the planet bearings' preload m_p Omega_c^2 r_c (the constant centripetal force,
    which the linear model leaves out), which turns with the carrier: a rigid rotation of carrier and
    planets is then no longer a steady state of the turning frame (a spurious torque m_p Omega_c^2 r_c^2
    theta_c per planet, an unstable rigid mode of a stage free to turn). With the preload's term the
    rigid rotation is exact (docs/planetary.md, "The carrier frame").
    """
    out = _per_body(stage, lambda m: np.diag([m, m, 0.0]))
    uc = central_index("carrier") + 2
    m = stage.planets.mass_kg
    for n in range(stage.n_planets):
        eta = planet_index(n) + 1
        out[uc, uc] += m
        out[eta, uc] -= m
        out[uc, eta] -= m
    return out
