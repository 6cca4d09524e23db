"""Planet bearings of a planetary stage as rolling-element bearings (ball or cylindrical roller), family
``planet_rolling_bearing``.

The nonlinear alternative to the linear planet bearings of :mod:`.planet_bearing`: the radial
rolling-element law of :mod:`.rolling` (Hertz contact, radial clearance, rolling elements that turn
with the cage; docs/model.md §5) acting between a planet and its pin, which the carrier's translation
and rotation move.

Deflection. In the carrier frame (docs/planetary.md), planet n at the angle psi_n on the circle of
radius r_c, with the carrier's rotation entering as u_c = r_c theta_c, the planet centre minus the pin
centre is

    d = (d_x, d_y) = (x_n - x_c + u_c sin psi_n,  y_n - y_c - u_c cos psi_n) - e_n = G q - e_n,

a 2 x 5 matrix G over planet x, y and carrier x, y, theta (the rows of the linear elements' d_rad, d_tan
rotated by psi_n: d_x = d_rad cos psi_n - d_tan sin psi_n, d_y = d_rad sin psi_n + d_tan cos psi_n), e_n
the pin's position error (e_rad, e_tan) rotated likewise. Grounded carrier DOFs are left out of G.

Law. The pin is the inner ring (fixed in the carrier), the planet the outer ring. Rolling element k has
its centre at the angle theta_k about the pin centre; when the planet moves by d the outer raceway
approaches the inner one at theta_k by -d . (cos theta_k, sin theta_k), so the element is loaded on the
side opposite the displacement. With phi_k = theta_k + pi:

    delta_k = d_x cos phi_k + d_y sin phi_k - c_r,  Q_k = K_n [delta_k]_+^n,  F = sum_k Q_k (cos phi_k, sin phi_k),

exactly :func:`herringbone.model.bearing.bearing_force` on (d_x, d_y) at the angles phi_k: F is the force
with which the planet pushes its pin (along d; the pin pushes the planet with -F), and the generalised
restoring force is G^T (F + c d') (c a viscous damper on the planet's velocity relative to its pin). K_n,
c_r and n are those of the station bearings (:func:`.ball_bearing.ball_bearing`,
:func:`.roller_bearing.roller_bearing`: Hertz point contact of both raceways in series, n = 3/2; Palmgren's
line contact, n = 10/9).

Cage. The element angles turn with the cage relative to the carrier: theta_k = theta_0 + 2 pi k / Z +
rho psi (psi the stage's mesh phase, omega_m t). The planet (outer ring) turns relative to the carrier at
w_p - w_c = -(Z_s / Z_p)(w_s - w_c) (the external sun-planet mesh in the carrier frame), the pin (inner
ring) not at all; a cage between an inner ring at w_i and an outer ring at w_o turns at
(w_i (1 - gamma) + w_o (1 + gamma)) / 2 (rolling without slip, gamma = D cos alpha_0 / d_m; Harris and
Kotzalas, Rolling Bearing Analysis, Vol. 1), so with w_i = 0 and the mesh frequency
omega_m = Z_s |w_s - w_c|:

    rho = -sign(w_s - w_c) (1 + gamma) / (2 Z_p)   [cage angle per unit mesh phase],

i.e. the planet turns 1/Z_p of a turn per mesh period (one tooth) and the cage (1 + gamma)/2 of that.
This is not the outer-ring-fixed cage of :func:`herringbone.model.bearing.cage_angular_velocity`. A frozen
cage (the train's ``cage = "frozen"``) has rho = 0.

Dimensionless as the other families (docs/model.md §7): d per L, force per k_ref L; the block holds
``g`` (n, 2, 5) the coefficients of G times the DOF scales, ``kn`` = K_n L^(n-1) / k_ref, ``clear`` = c_r / L,
``c`` = c / (m_e omega_n), ``e0`` (n, 2) = e_n / L; shared ``exp``, ``n_balls``, ``cage_ratio`` (rho) and
``cage_phase`` (theta_0) and ``angle`` (psi_n, for the outputs in planet terms).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..bearing import bearing_force, bearing_tangent_stiffness
from .base import FamilyBlock

__all__ = ["FAMILY", "PlanetRollingBearing", "cage_ratio", "g_rows", "build", "deflections", "static_force",
           "static_tangent", "with_clearance_scale", "observe", "structural_stiffness", "force", "jacobian",
           "observe_dynamic", "element_angles"]

FAMILY = "planet_rolling_bearing"
#: G slots per element: planet x, y and carrier x, y, theta.
SLOTS = 5


@dataclass(frozen=True)
class PlanetRollingBearing:
    """One rolling planet bearing in SI units.

    Attributes
    ----------
    name : str
        ``<carrier>-pN`` (the bearing's name in the outputs).
    planet, carrier : str
        Node names.
    angle : float
        psi_n [rad].
    carrier_radius : float
        r_c [m] (the radius of u_c = r_c theta_c).
    contact_constant : float
        K_n [N/m^n] of one rolling element (both raceway contacts in series).
    clearance : float
        Per-element radial offset c_r [m].
    exponent : float
    n_elements : int
    cage_ratio, cage_phase : float
        rho [rad per rad of mesh phase] and theta_0 [rad].
    damping : float
        c [N s/m] on d'.
    pin_error : tuple of float
        (e_rad, e_tan) [m], the pin's position error radially outward and tangentially counter-clockwise.
    """

    name: str
    planet: str
    carrier: str
    angle: float
    carrier_radius: float
    contact_constant: float
    clearance: float
    exponent: float
    n_elements: int
    cage_ratio: float
    cage_phase: float
    damping: float = 0.0
    pin_error: tuple = (0.0, 0.0)


def cage_ratio(sun_minus_carrier_speed: float, planet_teeth: int, gamma: float) -> float:
    """rho = -sign(w_s - w_c) (1 + gamma) / (2 Z_p) (module docstring), 0 when the sun does not turn relative
    to the carrier."""
    s = float(np.sign(sun_minus_carrier_speed))
    return -s * (1.0 + gamma) / (2.0 * planet_teeth)


def g_rows(b: PlanetRollingBearing) -> tuple[tuple, tuple]:
    """The (node, direction, coefficient) terms of the rows d_x and d_y of G (coefficients 1 on x, y; [m] on
    theta), in the slot order planet x, y, carrier x, y, theta."""
    s, c, r = math.sin(b.angle), math.cos(b.angle), b.carrier_radius
    return (((b.planet, "x", 1.0), (b.planet, "y", 0.0), (b.carrier, "x", -1.0), (b.carrier, "y", 0.0),
             (b.carrier, "theta", r * s)),
            ((b.planet, "x", 0.0), (b.planet, "y", 1.0), (b.carrier, "x", 0.0), (b.carrier, "y", -1.0),
             (b.carrier, "theta", -r * c)))


def build(bearings: list[PlanetRollingBearing], topology, k_ref: float, c_ref: float, length: float) -> FamilyBlock:
    """The family block (module docstring). Slots of grounded carrier DOFs hold other DOFs of the train
    (distinct) with coefficient 0."""
    n = len(bearings)
    dof = np.zeros((n, SLOTS), dtype=np.int64)
    g = np.zeros((n, 2, SLOTS))
    e0 = np.zeros((n, 2))
    S = topology.scale
    for k, b in enumerate(bearings):
        rows = g_rows(b)
        present = [j for j, (node, d, _) in enumerate(rows[0]) if topology.has(node, d)]
        idx = [topology.index(*rows[0][j][:2]) for j in present]
        spare = [i for i in range(topology.n_dof) if i not in idx][:SLOTS - len(idx)]
        dof[k] = idx + spare
        for r in range(2):
            g[k, r, :len(idx)] = [rows[r][j][2] * S[i] for j, i in zip(present, idx)]
        cp, sp = math.cos(b.angle), math.sin(b.angle)
        er, et = b.pin_error
        e0[k] = (er * cp - et * sp) / length, (er * sp + et * cp) / length
    return FamilyBlock(
        family=FAMILY, names=tuple(b.name for b in bearings), dof=dof,
        per_point={"g": g,
                   "kn": np.array([b.contact_constant * length ** (b.exponent - 1.0) / k_ref for b in bearings]),
                   "clear": np.array([b.clearance / length for b in bearings]),
                   "c": np.array([b.damping / c_ref for b in bearings]), "e0": e0},
        shared={"exp": np.array([b.exponent for b in bearings]),
                "n_balls": np.array([b.n_elements for b in bearings], dtype=np.int64),
                "cage_ratio": np.array([b.cage_ratio for b in bearings]),
                "cage_phase": np.array([b.cage_phase for b in bearings]),
                "angle": np.array([b.angle for b in bearings])})


def element_angles(block: FamilyBlock, e: int, psi) -> np.ndarray:
    """phi_k = theta_0 + pi + 2 pi k / Z + rho psi of bearing ``e`` at the mesh phases ``psi`` (N,), (N, Z)
    (the directions of the law; theta_k = phi_k - pi the element centres about the pin)."""
    s = block.shared
    z = int(s["n_balls"][e])
    psi = np.asarray(psi, dtype=float)
    return (s["cage_phase"][e] + math.pi + 2.0 * np.pi * np.arange(z)[None, :] / z
            + s["cage_ratio"][e] * psi[:, None])


def deflections(block: FamilyBlock, q: np.ndarray) -> np.ndarray:
    """d = G q - e0 of every bearing, (n, 2) for q (n_dof,) or (n, 2, N) for q (n_dof, N)."""
    g, e0 = block.per_point["g"], block.per_point["e0"]
    qd = q[block.dof]  # (n, 5) or (n, 5, N)
    if q.ndim == 1:
        return np.einsum("erk,ek->er", g, qd) - e0
    return np.einsum("erk,ekn->ern", g, qd) - e0[:, :, None]


def _law(block: FamilyBlock, e: int, d: np.ndarray, psi) -> np.ndarray:
    """F (2, N) of bearing ``e`` at deflections d (2, N) and phases psi (N,)."""
    p, s = block.per_point, block.shared
    fx, fy = bearing_force(d[0], d[1], element_angles(block, e, psi), p["kn"][e], p["clear"][e], s["exp"][e])
    return np.stack([np.asarray(fx, dtype=float), np.asarray(fy, dtype=float)])


def _tangent(block: FamilyBlock, e: int, d: np.ndarray, psi) -> np.ndarray:
    """dF/dd (N, 2, 2) of bearing ``e``."""
    p, s = block.per_point, block.shared
    return bearing_tangent_stiffness(d[0], d[1], element_angles(block, e, psi), p["kn"][e], p["clear"][e],
                                     s["exp"][e])


def forces(block: FamilyBlock, q: np.ndarray) -> np.ndarray:
    """Static (psi = 0, no damping) forces F (planet on pin, x, y in the carrier frame) of every bearing, (n, 2)."""
    d = deflections(block, q)
    out = np.zeros((len(block), 2))
    for e in range(len(block)):
        out[e] = _law(block, e, d[e][:, None], np.zeros(1))[:, 0]
    return out


def static_force(block: FamilyBlock, q: np.ndarray) -> np.ndarray:
    """sum_e G_e^T F_e at psi = 0, (n_dof,) (the sign of K q)."""
    out = np.zeros(q.shape[0])
    f = forces(block, q)
    g = block.per_point["g"]
    for e in range(len(block)):
        out[block.dof[e]] += g[e].T @ f[e]
    return out


def static_tangent(block: FamilyBlock, q: np.ndarray, n_dof: int) -> np.ndarray:
    """d static_force / dq = sum_e G_e^T (dF/dd) G_e, (n_dof, n_dof)."""
    J = np.zeros((n_dof, n_dof))
    d = deflections(block, q)
    g = block.per_point["g"]
    for e in range(len(block)):
        k = _tangent(block, e, d[e][:, None], np.zeros(1))[0]
        J[np.ix_(block.dof[e], block.dof[e])] += g[e].T @ k @ g[e]
    return J


def with_clearance_scale(block: FamilyBlock, s: float) -> FamilyBlock:
    return block.with_per_point(clear=s * block.per_point["clear"])


def structural_stiffness(block: FamilyBlock, n_dof: int) -> np.ndarray:
    """A stand-in stiffness with the bearings' structure, for checks that need only which DOFs they join (a
    free rotation, a stage that translates freely): sum_e k_e G_e^T G_e with k_e = n K_n Z / 2 (the order of
    the tangent of half the elements loaded one length unit beyond the clearance), (n_dof, n_dof). A Hertz
    contact has no stiffness at zero load, so the static tangent at rest cannot serve."""
    J = np.zeros((n_dof, n_dof))
    p, s = block.per_point, block.shared
    for e in range(len(block)):
        k = s["exp"][e] * p["kn"][e] * s["n_balls"][e] / 2.0
        J[np.ix_(block.dof[e], block.dof[e])] += k * block.per_point["g"][e].T @ block.per_point["g"][e]
    return J


def observe(block: FamilyBlock, q: np.ndarray) -> dict:
    """``bearing_force`` (n, 2): F of every bearing (the planet's force on its pin, x and y of the carrier frame;
    dimensionless per k_ref L); ``deflection`` (n, 2): d per L."""
    return {"bearing_force": forces(block, q), "deflection": deflections(block, q)}


# ---- the dynamic part of the contract (NumPy, vectorised over N time samples) ----------------------------------
def dynamic_forces(block: FamilyBlock, psi: np.ndarray, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """F + c d' of every bearing at the phases ``psi`` (N,), states q, v (n_dof, N): (n, 2, N)."""
    psi = np.asarray(psi, dtype=float)
    d, dv = deflections(block, q), deflections(block.with_per_point(e0=0.0 * block.per_point["e0"]), v)
    c = block.per_point["c"]
    return np.stack([_law(block, e, d[e], psi) + c[e] * dv[e] for e in range(len(block))]).reshape(
        len(block), 2, psi.shape[0])


def force(block: FamilyBlock, psi: np.ndarray, q: np.ndarray, v: np.ndarray, omega) -> np.ndarray:
    """Generalised restoring force sum_e G_e^T (F_e + c_e d_e') (n_dof, N), the sign of :func:`static_force`;
    ``omega`` is not used (the cage angle is rho psi)."""
    out = np.zeros(q.shape)
    f = dynamic_forces(block, psi, q, v)
    g = block.per_point["g"]
    for e in range(len(block)):
        out[block.dof[e]] += np.einsum("rk,rn->kn", g[e], f[e])
    return out


def jacobian(block: FamilyBlock, psi: np.ndarray, q: np.ndarray, v: np.ndarray,
             omega) -> tuple[np.ndarray, np.ndarray]:
    """Exact derivatives of :func:`force`, ``(dfdq, dfdv)`` each (N, n_dof, n_dof): G^T (dF/dd) G and c G^T G."""
    n_dof, N = q.shape
    psi = np.asarray(psi, dtype=float)
    dq = np.zeros((N, n_dof, n_dof))
    dv = np.zeros((N, n_dof, n_dof))
    d = deflections(block, q)
    g = block.per_point["g"]
    for e in range(len(block)):
        ix = (slice(None),) + np.ix_(block.dof[e], block.dof[e])
        dq[ix] += np.einsum("rk,nrs,sl->nkl", g[e], _tangent(block, e, d[e], psi), g[e])
        dv[ix] += block.per_point["c"][e] * (g[e].T @ g[e])
    return dq, dv


def observe_dynamic(block: FamilyBlock, psi: np.ndarray, q: np.ndarray, v: np.ndarray, omega) -> dict:
    """``bearing_force`` (n, 2, N): F + c d' of every bearing (the planet's force on its pin, x and y of the carrier
    frame, dimensionless per k_ref L); ``deflection`` (n, 2, N): d per L."""
    return {"bearing_force": dynamic_forces(block, psi, q, v), "deflection": deflections(block, q)}


# ---- from a train's planetary stage ----------------------------------------------------------------------------
def stage_bearings(cfg, p, topology, member_speed: dict, omega_n: float) -> list[PlanetRollingBearing]:
    """The rolling planet bearings of stage ``p`` (a :class:`~herringbone.config.planetary.PlanetarySpec` whose
    ``planets.bearing`` is given) of the train ``cfg``, one per planet, SI.

    K_n and c_r as for a station bearing of the same fields (:func:`.ball_bearing.ball_bearing`, with the
    train's ``material``; :func:`.roller_bearing.roller_bearing`), the cage of the module docstring (rho from
    ``member_speed``, the speeds of sun and carrier per unit input speed; the train's ``cage`` and
    ``cage_phase_deg``), damping c = 2 xi m_p omega_n (xi = ``bearing.damping_ratio``, m_p the planet's mass).

    Raises
    ------
    ConfigError
        A geometry the bearing model refuses (balls that do not fit, a ball larger than the pitch diameter),
        naming ``planetary.<stage>.planets.bearing``.
    """
    from ...errors import ConfigError
    from ..bearing import BallBearingGeometry
    from .ball_bearing import ball_bearing
    from .roller_bearing import roller_bearing

    b = p.planets.bearing
    mat = cfg.material
    frozen = cfg.cage == "frozen"
    owner = f"planetary.{p.name}.planets.bearing"
    try:
        if b.kind == "ball":
            law = ball_bearing(owner, "", n_balls=b.n_balls, ball_diameter=b.ball_diameter_mm * 1e-3,
                               pitch_diameter=b.pitch_diameter_mm * 1e-3, inner_conformity=b.inner_conformity,
                               outer_conformity=b.outer_conformity, contact_angle=math.radians(b.contact_angle_deg),
                               clearance=b.clearance_um * 1e-6, clearance_kind=b.clearance_kind,
                               youngs_modulus=mat.youngs_modulus_GPa * 1e9, poisson_ratio=mat.poisson_ratio,
                               shaft_speed_over_mesh=0.0, frozen_cage=True, cage_phase=0.0,
                               contact_constant=b.contact_constant_N_per_m1p5)
            gamma = BallBearingGeometry(b.n_balls, b.ball_diameter_mm * 1e-3, b.pitch_diameter_mm * 1e-3,
                                        b.inner_conformity, b.outer_conformity,
                                        math.radians(b.contact_angle_deg)).gamma
        else:
            law = roller_bearing(owner, "", n_rollers=b.n_rollers, roller_diameter=b.roller_diameter_mm * 1e-3,
                                 pitch_diameter=b.pitch_diameter_mm * 1e-3,
                                 effective_length=b.effective_length_mm * 1e-3,
                                 clearance=b.clearance_um * 1e-6, clearance_kind=b.clearance_kind,
                                 shaft_speed_over_mesh=0.0, frozen_cage=True, cage_phase=0.0,
                                 contact_constant=b.contact_constant_N_per_m10_9)
            gamma = b.roller_diameter_mm / b.pitch_diameter_mm
            if not gamma < 1.0:
                raise ValueError(f"roller_diameter_mm = {b.roller_diameter_mm} must be below pitch_diameter_mm = "
                                 f"{b.pitch_diameter_mm}")
    except ValueError as err:
        given = ", ".join(f"{k} = {v}" for k, v in b.model_dump().items() if k.endswith("_mm") or k.startswith("n_"))
        raise ConfigError([f"{owner} ({given}): {err}"]) from None
    rho = 0.0 if frozen else cage_ratio(member_speed["sun"] - member_speed["carrier"], p.teeth.planet, gamma)
    car = p.central_members["carrier"]
    c = 2.0 * b.damping_ratio * p.planets.mass_kg * omega_n
    errors = p.pin_errors_um or [(0.0, 0.0)] * p.n_planets
    return [PlanetRollingBearing(name=f"{car}-{pl.rsplit('.', 1)[1]}", planet=pl, carrier=car, angle=float(psi),
                                 carrier_radius=p.carrier.base_radius_m, contact_constant=law.contact_constant,
                                 clearance=law.clearance, exponent=law.exponent, n_elements=law.n_elements,
                                 cage_ratio=float(rho), cage_phase=math.radians(cfg.cage_phase_deg), damping=float(c),
                                 pin_error=(e[0] * 1e-6, e[1] * 1e-6))
            for psi, pl, e in zip(p.angles_rad, p.planet_names, errors)]


def planet_frame_loads(block: FamilyBlock, f: np.ndarray) -> np.ndarray:
    """Forces ``f`` (n, 2) in the carrier's x, y as (radial outward, tangential counter-clockwise) at each bearing's
    planet angle psi_n (shared ``angle``), (n, 2)."""
    a = block.shared["angle"]
    c, s = np.cos(a), np.sin(a)
    return np.stack([c * f[:, 0] + s * f[:, 1], -s * f[:, 0] + c * f[:, 1]], axis=1)


__all__ += ["stage_bearings", "planet_frame_loads"]
