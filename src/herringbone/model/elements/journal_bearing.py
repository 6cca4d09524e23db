"""Plain journal bearing: short-bearing (Ocvirk) film force with half-Sommerfeld (pi-film) cavitation.

The worked example of adding an element family (docs/architecture.md). Short-bearing theory
(Ocvirk 1952; Hamrock, Schmid & Jacobson, *Fundamentals of Fluid Film Lubrication*, 2nd ed.,
2004, Ch. 12): for L/D small the circumferential pressure flow is neglected and Reynolds'
equation integrates in closed form. With the journal centre at (x, y) from the bush centre,
eccentricity ratio eps = e/c (c the radial clearance), theta measured from the line of centres
in the sense of rotation, film h = c (1 - eps cos theta), the pressure is

    p = (3 mu / h^3) (L^2/4 - z^2) [2 c eps' cos theta - c eps (Omega - 2 phi') sin theta],

Omega the shaft speed, phi the attitude of the line of centres. Half-Sommerfeld: the pressure is
kept over the half of the film where the rotational (wedge and whirl) term is positive
(theta in (pi, 2 pi) for Omega - 2 phi' > 0) and set to zero over the other half; the squeeze
term is integrated over the same half (the usual pi-film of dynamic short-bearing models; the
boundary does not move with the squeeze velocity). Integrating over the film gives, with
C = mu R L^3 / c^2, W = Omega - 2 phi' and s = sign(W),

    F_r = -C [eps^2 |W| / (1 - eps^2)^2 + pi eps' (1 + 2 eps^2) / (2 (1 - eps^2)^(5/2))],
    F_t =  C [pi eps W / (4 (1 - eps^2)^(3/2)) + 2 s eps eps' / (1 - eps^2)^2],

along the line of centres (F_r) and 90 degrees ahead of it in the sense of rotation (F_t). In
the static state (eps' = phi' = 0) this is the steady short bearing: the load
W = C Omega eps sqrt(16 eps^2 + pi^2 (1 - eps^2)) / (4 (1 - eps^2)^2) at the attitude angle
tan(phi) = pi sqrt(1 - eps^2) / (4 eps). The film carries no load at zero shaft speed. At eps >= 1
(the journal touches the bush) the law has no value (NaN): the kernel reports the point as
diverged. The bearing acts between a station's x, y and ground; its film damping is the squeeze
term (no linear damper is added).

Dimensionless (docs/model.md §7): q_bar = q/L, tau = omega_n t, force per k_ref L, so the block
holds ``cj`` = mu R L_b^3 omega_n / (c^2 k_ref L), ``clear`` = c/L and the shaft speed
Omega/omega_n = ``speed_ratio`` omega_e (``speed_ratio`` the signed shaft speed over the
reference mesh frequency, omega_e = omega_m/omega_n the excitation frequency).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import ConfigError
from .base import FamilyBlock

__all__ = ["FAMILY", "JournalBearing", "journal_bearing", "build", "build_from_config", "film_force",
           "static_force", "static_tangent", "with_clearance_scale", "observe", "force", "jacobian",
           "observe_dynamic", "at_excitation"]

FAMILY = "journal_bearing"


@dataclass(frozen=True)
class JournalBearing:
    """One plain journal bearing in SI units, between a node's x, y and ground.

    Attributes
    ----------
    name, node : str
    radius, length : float
        Journal radius R and bearing length L_b [m].
    clearance : float
        Radial clearance c [m].
    viscosity : float
        Dynamic viscosity mu [Pa s].
    speed_ratio : float
        Signed shaft speed over the reference mesh frequency (+: about +z).
    """

    name: str
    node: str
    radius: float
    length: float
    clearance: float
    viscosity: float
    speed_ratio: float

    @property
    def film_coefficient(self) -> float:
        """C = mu R L_b^3 / c^2 [N s/m]: the film force per unit of the rates in the law."""
        return self.viscosity * self.radius * self.length**3 / self.clearance**2


def journal_bearing(name: str, node: str, *, diameter: float, length: float, radial_clearance: float,
                    viscosity: float, shaft_speed_over_mesh: float) -> JournalBearing:
    """One journal bearing from SI inputs (lengths in m, viscosity in Pa s).

    Raises
    ------
    ValueError
        A non-positive dimension or viscosity, or a clearance not small against the radius
        (c/R must be below 0.05 for the thin-film theory).
    """
    for what, v in (("diameter", diameter), ("length", length), ("radial_clearance", radial_clearance),
                     ("viscosity", viscosity)):
        if not (v > 0.0 and math.isfinite(v)):
            raise ValueError(f"{what} must be a finite number > 0, got {v!r}")
    if not radial_clearance < 0.05 * diameter / 2.0:
        raise ValueError(f"radial_clearance {radial_clearance:.6g} m must be below 0.05 of the journal radius "
                         f"{diameter / 2.0:.6g} m (thin film)")
    return JournalBearing(name=name, node=node, radius=diameter / 2.0, length=length, clearance=radial_clearance,
                          viscosity=viscosity, speed_ratio=float(shaft_speed_over_mesh))


def build(bearings: list[JournalBearing], topology, k_ref: float, length: float, omega_n: float,
          omega_e: float) -> FamilyBlock:
    """The family block: per point ``cj``, ``clear``, ``speed`` = speed_ratio omega_e (static shaft speed,
    per omega_n) and ``kn`` (the film's restraint scale cj |speed|, read by the builder's check that no
    shaft floats freely); shared ``speed_ratio`` (n,)."""
    cj = np.array([b.film_coefficient * omega_n / (k_ref * length) for b in bearings])
    ratio = np.array([b.speed_ratio for b in bearings])
    return FamilyBlock(
        family=FAMILY,
        names=tuple(b.name for b in bearings),
        dof=np.array([[topology.index(b.node, "x"), topology.index(b.node, "y")] for b in bearings],
                     dtype=np.int64).reshape(len(bearings), 2),
        per_point={"cj": cj, "clear": np.array([b.clearance / length for b in bearings]),
                   "speed": ratio * omega_e, "kn": cj * np.abs(ratio * omega_e)},
        shared={"speed_ratio": ratio},
    )


def build_from_config(items, cfg, topology, speed: dict, sense: dict, ref_teeth_speed: float, scales) -> FamilyBlock:
    """The block of the ``[[journal_bearings]]`` of a train configuration (called by
    :func:`herringbone.model.train.build_train` with the shaft kinematics and the scales)."""
    shaft_of = cfg.station_shaft()
    out = []
    for b in items:
        s = shaft_of[b.station]
        try:
            out.append(journal_bearing(b.name, b.station, diameter=b.diameter_mm * 1e-3, length=b.length_mm * 1e-3,
                                       radial_clearance=b.radial_clearance_um * 1e-6, viscosity=b.viscosity_Pa_s,
                                       shaft_speed_over_mesh=sense.get(s, 1.0) * speed.get(s, 0.0) / ref_teeth_speed))
        except ValueError as err:
            raise ConfigError([f"journal bearing '{b.name}': {err}"]) from None
    return build(out, topology, scales.k_ref, scales.length, scales.omega_n, scales.omega_m / scales.omega_n)


def film_force(ex, ey, dex, dey, speed):
    """The film force on the journal over C (module docstring), NumPy, broadcasting.

    Parameters
    ----------
    ex, ey : array_like
        Eccentricity ratio components x/c, y/c.
    dex, dey : array_like
        Their rates (per unit of the time in which ``speed`` is given).
    speed : array_like
        Shaft angular speed Omega (same time unit).

    Returns
    -------
    fx, fy : ndarray
        F / C (F = C times the returned value, in the time unit's rates); 0 at the centre.
    """
    ex, ey, dex, dey, speed = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (ex, ey, dex, dey, speed)))
    e2 = ex * ex + ey * ey
    at_centre = e2 == 0.0
    e = np.where(at_centre, 1.0, np.sqrt(e2))
    g = 1.0 - e2
    with np.errstate(invalid="ignore", divide="ignore"):
        sg = np.sqrt(g)
        rad = ex * dex + ey * dey  # eps eps'
        crs = ex * dey - ey * dex  # eps^2 phi'
        wt = speed * e2 - 2.0 * crs  # eps^2 W
        s = np.where(wt >= 0.0, 1.0, -1.0)
        fr = -(np.abs(wt) / (g * g) + math.pi * (rad / e) * (1.0 + 2.0 * e2) / (2.0 * g * g * sg))
        ft = math.pi * wt / (4.0 * e * g * sg) + 2.0 * s * rad / (g * g)
        fx = np.where(at_centre, 0.0, (fr * ex - ft * ey) / e)
        fy = np.where(at_centre, 0.0, (fr * ey + ft * ex) / e)
    return fx, fy


def _reactions(block: FamilyBlock, q: np.ndarray, v: np.ndarray, speed: np.ndarray) -> np.ndarray:
    """Restoring forces (the opposite of the film force on the journal) of every bearing, (n, 2, ...)."""
    p = block.per_point
    ix, iy = block.dof[:, 0], block.dof[:, 1]
    shape = (-1,) + (1,) * (q.ndim - 1)
    c = p["clear"].reshape(shape)
    fx, fy = film_force(q[ix] / c, q[iy] / c, v[ix] / c, v[iy] / c, speed)
    cj = p["cj"].reshape(shape)
    return -np.stack([cj * fx, cj * fy], axis=1)


def static_force(block: FamilyBlock, q: np.ndarray) -> np.ndarray:
    """Restoring film force at rest (no squeeze, no whirl) at the block's shaft speeds, (n_dof,)."""
    out = np.zeros(q.shape[0])
    np.add.at(out, block.dof, _reactions(block, q, np.zeros_like(q), block.per_point["speed"]))
    return out


def static_tangent(block: FamilyBlock, q: np.ndarray, n_dof: int) -> np.ndarray:
    """d static_force / dq (n_dof, n_dof), analytic.

    At rest the film force on the journal is -C |Omega| h1(eps^2) (ex, ey) + C (pi Omega / 4)
    h2(eps^2) (-ey, ex) with h1 = eps / (1 - eps^2)^2, h2 = (1 - eps^2)^(-3/2); at the centre its
    derivative is the cross-coupled (skew) stiffness C pi Omega / 4 alone.
    """
    p = block.per_point
    J = np.zeros((n_dof, n_dof))
    rot = np.array([[0.0, -1.0], [1.0, 0.0]])
    for e in range(len(block)):
        d = block.dof[e]
        c, w = p["clear"][e], p["speed"][e]
        u = q[d] / c
        e2 = float(u @ u)
        g = 1.0 - e2
        h2, dh2 = g**-1.5, 1.5 * g**-2.5
        if e2 > 0.0:
            ecc = math.sqrt(e2)
            h1 = ecc / g**2
            dh1 = 0.5 / (ecc * g**2) + 2.0 * ecc / g**3
        else:
            h1 = dh1 = 0.0  # h1 dh1-term -> 0: |d(h1 u)/du| = O(eps)
        dfilm = (-abs(w) * (h1 * np.eye(2) + 2.0 * dh1 * np.outer(u, u))
                 + 0.25 * math.pi * w * (h2 * rot + 2.0 * dh2 * np.outer(rot @ u, u)))
        J[np.ix_(d, d)] -= p["cj"][e] * dfilm / c
    return J


def at_excitation(block: FamilyBlock, omega_e: float) -> FamilyBlock:
    """The block at the excitation frequency ``omega_e``: the statics' shaft speeds and restraint scale (as
    :func:`build`)."""
    speed = block.shared["speed_ratio"] * float(omega_e)
    return block.with_per_point(speed=speed, kn=block.per_point["cj"] * np.abs(speed))


def with_clearance_scale(block: FamilyBlock, s: float) -> FamilyBlock:
    """Unchanged: the clearance of a journal bearing is the film thickness, not a dead zone (the film
    force is smooth in q), so the static solver's continuation in the clearances leaves it alone."""
    return block


def _eccentricity(block: FamilyBlock, q: np.ndarray) -> np.ndarray:
    shape = (-1,) + (1,) * (q.ndim - 1)
    c = block.per_point["clear"].reshape(shape)
    return np.hypot(q[block.dof[:, 0]], q[block.dof[:, 1]]) / c


def observe(block: FamilyBlock, q: np.ndarray) -> dict:
    """``bearing_force`` (n, 2): the static reactions (x, y), dimensionless; ``eccentricity_ratio`` (n,)."""
    return {"bearing_force": _reactions(block, q, np.zeros_like(q), block.per_point["speed"]),
            "eccentricity_ratio": _eccentricity(block, q)}


def _speed(block: FamilyBlock, omega) -> np.ndarray:
    """Shaft speeds Omega/omega_n (n, 1) at the excitation frequency omega_e = ``omega``."""
    return (block.shared["speed_ratio"] * float(omega))[:, None]


def force(block: FamilyBlock, psi: np.ndarray, q: np.ndarray, v: np.ndarray, omega) -> np.ndarray:
    """Generalised restoring film force (n_dof, N) at states q, v = dq/dtau (n_dof, N).

    The shaft speed is speed_ratio ``omega`` (omega = omega_e); the law does not depend on ``psi``.
    """
    out = np.zeros(q.shape)
    f = _reactions(block, q, v, _speed(block, omega))
    for e in range(len(block)):
        out[block.dof[e]] += f[e]
    return out


#: Relative step (of the clearance) of the central differences of :func:`jacobian`.
FD_STEP = 1e-6


def jacobian(block: FamilyBlock, psi: np.ndarray, q: np.ndarray, v: np.ndarray,
             omega) -> tuple[np.ndarray, np.ndarray]:
    """(dfdq, dfdv), each (N, n_dof, n_dof), by central differences of :func:`force` on the bearing DOFs
    with the step :data:`FD_STEP` times the clearance (relative error about 1e-10 away from eps = 1)."""
    n_dof, N = q.shape
    dq = np.zeros((N, n_dof, n_dof))
    dv = np.zeros((N, n_dof, n_dof))
    for e in range(len(block)):
        h = FD_STEP * block.per_point["clear"][e]
        for i in block.dof[e]:
            for x, out in ((q, dq), (v, dv)):
                xp, xm = x.copy(), x.copy()
                xp[i] += h
                xm[i] -= h
                args_p = (xp, v) if x is q else (q, xp)
                args_m = (xm, v) if x is q else (q, xm)
                col = (force(block, psi, *args_p, omega) - force(block, psi, *args_m, omega)) / (2.0 * h)
                out[:, :, i] += col.T
    return dq, dv


def observe_dynamic(block: FamilyBlock, psi: np.ndarray, q: np.ndarray, v: np.ndarray, omega) -> dict:
    """``bearing_force`` (n, 2, N) restoring reactions, dimensionless; ``eccentricity_ratio`` (n, N)."""
    return {"bearing_force": _reactions(block, q, v, _speed(block, omega)),
            "eccentricity_ratio": _eccentricity(block, q)}
