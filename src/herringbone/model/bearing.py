"""Deep-groove ball bearing with radial clearance (Mo et al. 2023, Eqs. 13-21, Table 4).

The model is the corrected radial formulation of ``model-notes.md`` §1.3 and §2.3:

* Kinematics (Eqs. 13-15): the outer ring is fixed, the cage turns at
  ``omega_c = (Omega/2)(1 - D_w cos(alpha0)/d_m)`` and ball ``i`` (0-based) sits at
  ``theta_i(t) = theta0 + 2 pi i / Z_b + omega_c t``.
* Deflection (Eqs. 16-18, radial model): ``delta_i = x cos(theta_i) + y sin(theta_i) - c_r``,
  where ``c_r`` is the per-ball radial offset of Eq. 17 (see
  :func:`radial_offset_from_clearance`).  The Heaviside function of Eq. 18 is the
  positive part ``[delta]_+ = max(delta, 0)``.
* Contact law (Eq. 20 with the exponent corrected): ``Q_i = K_n [delta_i]_+^n`` with
  ``n = 3/2`` for balls (point contact) and ``n = 10/9`` for rollers (line contact).  The paper
  prints 2/3 and 9/10, which are the inverses.
* Bearing force (Eq. 21, x and y only): ``F = sum_i Q_i (cos theta_i, sin theta_i)``.
* Hertz constant (replaces Eq. 19, which is the tangent stiffness ``dQ/d delta``): the general
  Hertz point-contact solution with Harris's curvature sums, the two contacts of a ball in
  series.

Sign convention.  ``(x, y)`` is the displacement of the inner ring (the bearing node) relative
to the fixed outer ring.  :func:`bearing_force` returns the force the balls exert *against*
that displacement, with the sign of the displacement: the force acting on the node is
``-(Fx, Fy)``, so the term enters the left-hand side of the equations of motion as ``+F_b``
(model-notes §2.6).  Statics therefore solves ``F(x, y) = (load_x, load_y)`` for the external
load applied to the node.

All quantities are SI: m, rad, N, Pa, N/m^1.5, rad/s.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import brentq
from scipy.special import ellipe, ellipkm1

__all__ = [
    "BALL_EXPONENT", "ROLLER_EXPONENT", "STEEL_YOUNGS_MODULUS", "STEEL_POISSON_RATIO",
    "BallBearingGeometry", "PointContact", "HertzContact", "BearingConvergenceError",
    "curvature_sum_and_difference", "curvature_difference_from_ellipticity",
    "ellipticity_from_curvature_difference", "dimensionless_deflection",
    "point_contact_constant", "series_contact_constant", "hertz_contact_constant",
    "cage_angular_velocity", "ball_pass_angular_frequency", "ball_angles",
    "radial_offset_from_clearance", "bearing_force", "bearing_tangent_stiffness",
    "static_displacement", "linearised_stiffness",
    "rolling_law",
    "rolling_law_cs",
]

#: Load-deflection exponent of a ball (point contact), Q = K delta^1.5 (Eq. 20 corrected).
BALL_EXPONENT = 1.5
#: Load-deflection exponent of a roller (line contact, Palmgren), Q = K delta^(10/9).
ROLLER_EXPONENT = 10.0 / 9.0
#: Young's modulus of bearing steel used by default [Pa] (model-notes §4).
STEEL_YOUNGS_MODULUS = 206e9
#: Poisson's ratio of bearing steel used by default [-].
STEEL_POISSON_RATIO = 0.3

_KAPPA_MAX = 1e8  # upper end of the ellipticity search
_EPS = float(np.finfo(float).eps)


class BearingConvergenceError(RuntimeError):
    """The static equilibrium of a bearing could not be found to the requested tolerance."""


# ---- validation helpers --------------------------------------------------------------------
def _real(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def _positive(name: str, value, unit: str = "", strict: bool = True) -> float:
    v = _real(name, value)
    if v < 0.0 or (strict and v == 0.0):
        raise ValueError(f"{name} must be {'>' if strict else '>='} 0{unit}, got {value!r}")
    return v


def _non_negative(name: str, value, unit: str = "") -> float:
    return _positive(name, value, unit, strict=False)


def _exponent(value) -> float:
    v = _real("exponent", value)
    if not 1.0 <= v <= 3.0:
        raise ValueError(f"exponent must be in [1, 3] (1.5 ball, 10/9 roller), got {value!r}")
    return v


def _poisson(name: str, value) -> float:
    v = _real(name, value)
    if not -1.0 < v < 0.5:
        raise ValueError(f"{name} must be in (-1, 0.5), got {value!r}")
    return v


def _kappa(value) -> float:
    k = _real("kappa", value)
    if k < 1.0:
        raise ValueError(f"kappa must be >= 1, got {value!r}")
    return k


def _angles(angles) -> np.ndarray:
    a = np.asarray(angles, dtype=float)
    if a.ndim == 0 or a.shape[-1] < 1:
        raise ValueError(f"angles must have shape (..., Z) with Z >= 1, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError("angles must be finite [rad], got non-finite entries")
    return a


# ---- geometry ------------------------------------------------------------------------------
@dataclass(frozen=True)
class BallBearingGeometry:
    """Internal geometry of a deep-groove ball bearing (Table 4, model-notes §4 row 16).

    Parameters
    ----------
    n_balls : int
        Number of balls Z_b [-], >= 3 (the fewest that carry a radial load in any direction).
    ball_diameter, pitch_diameter : float
        Ball diameter D_w [m] and pitch (ball-centre) diameter d_m [m], D_w < d_m.
    inner_conformity, outer_conformity : float
        Groove conformities f_i = r_gi / D_w and f_o = r_go / D_w [-], in (0.5, 0.6].
    contact_angle : float, optional
        Free contact angle alpha0 [rad], in [0, pi/2); 0 for the radial deep-groove model.

    Notes
    -----
    The balls fit when adjacent centres, a chord ``d_m sin(pi/Z)`` apart, are >= D_w apart;
    this implies (and is slightly stricter than) the fill factor ``Z D_w / (pi d_m) < 1``.
    """

    n_balls: int
    ball_diameter: float
    pitch_diameter: float
    inner_conformity: float
    outer_conformity: float
    contact_angle: float = 0.0

    def __post_init__(self) -> None:
        z = self.n_balls
        if isinstance(z, bool) or not isinstance(z, (int, np.integer)) or z < 3:
            raise ValueError(f"n_balls must be an integer >= 3, got {z!r}")
        d = _positive("ball_diameter", self.ball_diameter, " m")
        dm = _positive("pitch_diameter", self.pitch_diameter, " m")
        if d >= dm:
            raise ValueError(f"ball_diameter must be < pitch_diameter ({dm!r} m), got {d!r}")
        for name in ("inner_conformity", "outer_conformity"):
            if not 0.5 < _real(name, getattr(self, name)) <= 0.6:
                raise ValueError(f"{name} must be in (0.5, 0.6], got {getattr(self, name)!r}")
        a = _real("contact_angle", self.contact_angle)
        if not 0.0 <= a < 0.5 * math.pi:
            raise ValueError(f"contact_angle must be in [0, pi/2) rad, got {self.contact_angle!r}")
        d_max = dm * math.sin(math.pi / z)
        if d > d_max:
            raise ValueError(
                f"ball_diameter = {self.ball_diameter!r} m: {z} balls do not fit on "
                f"pitch_diameter {dm!r} m; need ball_diameter <= d_m sin(pi/Z) = {d_max!r} m "
                f"(fill factor Z D_w/(pi d_m) = {z * d / (math.pi * dm):.4f}, must be < 1)"
            )

    @property
    def gamma(self) -> float:
        """Dimensionless ratio gamma = D_w cos(alpha0) / d_m [-] (Harris)."""
        return self.ball_diameter * math.cos(self.contact_angle) / self.pitch_diameter

    @property
    def fill_factor(self) -> float:
        """Fill factor Z D_w / (pi d_m) [-]."""
        return self.n_balls * self.ball_diameter / (math.pi * self.pitch_diameter)

    @property
    def inner_raceway_radius(self) -> float:
        """Inner raceway contact radius R_i = (d_m - D_w cos alpha0)/2 [m] (Eq. 13 corrected)."""
        return 0.5 * (self.pitch_diameter - self.ball_diameter * math.cos(self.contact_angle))

    @property
    def outer_raceway_radius(self) -> float:
        """Outer raceway contact radius R_o = (d_m + D_w cos alpha0)/2 [m] (Eq. 13 corrected)."""
        return 0.5 * (self.pitch_diameter + self.ball_diameter * math.cos(self.contact_angle))


# ---- Hertz point contact -------------------------------------------------------------------
def curvature_sum_and_difference(geometry: BallBearingGeometry,
                                 raceway: str = "inner") -> tuple[float, float]:
    """Harris curvature sum and curvature difference of a ball-raceway contact.

    Parameters
    ----------
    geometry : BallBearingGeometry
    raceway : {"inner", "outer"}

    Returns
    -------
    sum_rho, f_rho : float
        Curvature sum Sum_rho [1/m] and curvature difference F(rho) [-], in [0, 1).

    Notes
    -----
    With gamma = D_w cos(alpha0)/d_m (model-notes §2.3)::

        Sum_rho_i = (4 - 1/f_i + 2 gamma/(1 - gamma)) / D_w
        F_i       = (1/f_i + 2 gamma/(1 - gamma)) / (4 - 1/f_i + 2 gamma/(1 - gamma))
        Sum_rho_o = (4 - 1/f_o - 2 gamma/(1 + gamma)) / D_w
        F_o       = (1/f_o - 2 gamma/(1 + gamma)) / (4 - 1/f_o - 2 gamma/(1 + gamma))
    """
    g = geometry.gamma
    if raceway == "inner":
        f, t = float(geometry.inner_conformity), 2.0 * g / (1.0 - g)
    elif raceway == "outer":
        f, t = float(geometry.outer_conformity), -2.0 * g / (1.0 + g)
    else:
        raise ValueError(f"raceway must be 'inner' or 'outer', got {raceway!r}")
    s = 4.0 - 1.0 / f + t
    return s / float(geometry.ball_diameter), (1.0 / f + t) / s


def _f_rho_of_log_kappa(t: float) -> float:
    """F(rho) as a function of t = ln(kappa) >= 0, free of cancellation near kappa = 1.

    With p = 1/kappa^2 and m = 1 - p, F = ((2 - m)E - 2(1 - m)K) / (m E).  For small m the
    numerator is summed from the power series of K and E (Abramowitz & Stegun 17.3.11-12),
    whose m^0 and m^1 terms cancel exactly, so F = 3m/8 + O(m^2) is accurate to round-off.
    """
    if t <= 0.0:
        return 0.0
    p, m = math.exp(-2.0 * t), -math.expm1(-2.0 * t)
    ee = float(ellipe(m))
    if m >= 0.05:
        kk = float(ellipkm1(p))
        return ((2.0 - m) * ee - 2.0 * (1.0 - m) * kk) / (m * ee)
    # coefficient of m^n in (2 - m)E - 2(1 - m)K, in units of pi/2:
    #   2 e_n - e_(n-1) - 2 k_n + 2 k_(n-1),  k_n = a_n, e_n = a_n/(1 - 2n)
    a_prev, total, mn = 0.25, 0.0, 1.0  # a_1, running sum of c_n m^(n-1), m^(n-2)
    for n in range(2, 60):
        a_n = a_prev * ((2.0 * n - 1.0) / (2.0 * n)) ** 2
        c_n = 2.0 * a_n / (1.0 - 2.0 * n) - a_prev / (3.0 - 2.0 * n) - 2.0 * a_n + 2.0 * a_prev
        term = c_n * mn * m
        total += term
        if abs(term) < 1e-18 * abs(total):
            break
        a_prev, mn = a_n, mn * m
    return 0.5 * math.pi * total / ee


def curvature_difference_from_ellipticity(kappa: float) -> float:
    """Curvature difference F(rho) produced by a contact ellipse of ellipticity kappa.

    ``F = ((kappa^2 + 1) E(m) - 2 K(m)) / ((kappa^2 - 1) E(m))``, m = 1 - 1/kappa^2
    (Harris; model-notes §2.3), with F(1) = 0.

    Parameters
    ----------
    kappa : float
        Ellipticity a/b [-], >= 1.

    Returns
    -------
    float
        F(rho) [-], in [0, 1), increasing in kappa.
    """
    return _f_rho_of_log_kappa(math.log(_kappa(kappa)))


def ellipticity_from_curvature_difference(f_rho: float) -> float:
    """Solve F(rho) = F(kappa) for the ellipticity kappa of the contact ellipse.

    Bracketing root find (Brent) on ``ln(kappa)``; the bracket is widened until it holds the
    root, so any F(rho) in [0, 1) with kappa < 1e8 is solved.

    Parameters
    ----------
    f_rho : float
        Curvature difference F(rho) [-], in [0, 1).

    Returns
    -------
    float
        kappa = a/b [-], >= 1 (exactly 1 for F(rho) = 0, e.g. a sphere on a flat).
    """
    f = _real("f_rho", f_rho)
    if not 0.0 <= f < 1.0:
        raise ValueError(f"f_rho must be in [0, 1), got {f_rho!r}")
    if f == 0.0:
        return 1.0

    def g(t: float) -> float:
        return _f_rho_of_log_kappa(t) - f
    hi = 1.0
    while g(hi) < 0.0:
        hi *= 2.0
        if hi > math.log(_KAPPA_MAX):
            raise ValueError(f"f_rho must be < F(kappa = {_KAPPA_MAX:g}), got {f_rho!r}")
    t = brentq(g, 0.0, hi, xtol=1e-300, rtol=4.5e-15, maxiter=400)
    return math.exp(t)


def dimensionless_deflection(kappa: float) -> float:
    """Harris dimensionless contact deflection delta* (Eq. 19 corrected).

    ``delta* = (2 K(m)/pi) (pi / (2 kappa^2 E(m)))^(1/3)``, m = 1 - 1/kappa^2.

    Parameters
    ----------
    kappa : float
        Ellipticity [-], >= 1.

    Returns
    -------
    float
        delta* [-] (1 for kappa = 1).
    """
    k = _kappa(kappa)
    p = 1.0 / (k * k)  # K via ellipkm1(1 - m) stays accurate as m -> 1
    kk, ee = float(ellipkm1(p)), float(ellipe(1.0 - p))
    return 2.0 * kk / math.pi * (math.pi / (2.0 * k * k * ee)) ** (1.0 / 3.0)


@dataclass(frozen=True)
class PointContact:
    """One Hertz point contact, Q = K_c delta^1.5 (Eq. 19 corrected).

    Attributes
    ----------
    sum_rho, f_rho, kappa, delta_star, K_c : float
        Curvature sum [1/m], curvature difference [-], ellipticity a/b [-], dimensionless
        deflection [-] and contact constant [N/m^1.5].
    """

    sum_rho: float
    f_rho: float
    kappa: float
    delta_star: float
    K_c: float

    def approach(self, load):
        """Elastic approach delta = (Q/K_c)^(2/3) [m] under the normal load Q [N] (Q >= 0)."""
        q = np.asarray(load, dtype=float)
        if not np.all(np.isfinite(q) & (q >= 0.0)):
            raise ValueError(f"load must be finite and >= 0 N, got {load!r}")
        out = (q / self.K_c) ** (2.0 / 3.0)
        return float(out) if out.ndim == 0 else out


def point_contact_constant(sum_rho: float, f_rho: float,
                           youngs_modulus: float = STEEL_YOUNGS_MODULUS,
                           poisson_ratio: float = STEEL_POISSON_RATIO,
                           youngs_modulus_2: float | None = None,
                           poisson_ratio_2: float | None = None) -> PointContact:
    """General Hertz point contact constant from the curvature sum and difference.

    The approach under the load Q is (Harris; model-notes §1.3 Eq. 19 corrected)::

        delta = delta* [ (3 Q / (2 Sum_rho)) ((1-nu1^2)/E1 + (1-nu2^2)/E2) ]^(2/3) Sum_rho / 2

    so that ``Q = K_c delta^1.5`` with
    ``K_c = 4 sqrt(2) / (3 eta) Sum_rho^(-1/2) delta*^(-3/2)``, eta = sum (1 - nu^2)/E.

    Parameters
    ----------
    sum_rho, f_rho : float
        Curvature sum [1/m], > 0, and curvature difference [-], in [0, 1).
    youngs_modulus, poisson_ratio : float
        Body 1 elastic constants [Pa], [-].
    youngs_modulus_2, poisson_ratio_2 : float, optional
        Body 2 elastic constants; default equal to body 1.

    Returns
    -------
    PointContact
    """
    s = _positive("sum_rho", sum_rho, " 1/m")
    e1 = _positive("youngs_modulus", youngs_modulus, " Pa")
    n1 = _poisson("poisson_ratio", poisson_ratio)
    e2 = e1 if youngs_modulus_2 is None else _positive("youngs_modulus_2", youngs_modulus_2, " Pa")
    n2 = n1 if poisson_ratio_2 is None else _poisson("poisson_ratio_2", poisson_ratio_2)
    eta = (1.0 - n1 * n1) / e1 + (1.0 - n2 * n2) / e2
    kappa = ellipticity_from_curvature_difference(f_rho)
    dstar = dimensionless_deflection(kappa)
    k_c = 4.0 * math.sqrt(2.0) / (3.0 * eta) / math.sqrt(s) * dstar**-1.5
    return PointContact(float(s), float(f_rho), kappa, dstar, k_c)


def series_contact_constant(K_ci: float, K_co: float, exponent: float = BALL_EXPONENT) -> float:
    """Constant of two power-law contacts in series (inner and outer race of one ball).

    With ``delta = (Q/K)^(1/n)`` per contact, the deflections add:
    ``K_n = [K_ci^(-1/n) + K_co^(-1/n)]^(-n)``; for n = 3/2 this is
    ``[K_ci^(-2/3) + K_co^(-2/3)]^(-3/2)`` (model-notes §1.3 Eq. 19).

    Parameters
    ----------
    K_ci, K_co, exponent : float
        Contact constants [N/m^n], > 0, and load-deflection exponent n [-], in [1, 3].

    Returns
    -------
    float
        K_n [N/m^n].
    """
    a, b, n = _positive("K_ci", K_ci), _positive("K_co", K_co), _exponent(exponent)
    return (a ** (-1.0 / n) + b ** (-1.0 / n)) ** (-n)


@dataclass(frozen=True)
class HertzContact:
    """Hertz constants of the inner and outer contacts of one ball (SI units).

    Attributes
    ----------
    sum_rho_i, sum_rho_o, f_rho_i, f_rho_o : float
        Curvature sums [1/m] and curvature differences [-] (inner, outer).
    kappa_i, kappa_o, delta_star_i, delta_star_o : float
        Ellipticities and dimensionless deflections [-].
    K_ci, K_co, K_n : float
        Contact constants and the ball constant, both contacts in series [N/m^1.5]
        (Eq. 20, Q = K_n delta^1.5).
    youngs_modulus, poisson_ratio : float
        Elastic constants used [Pa], [-].
    """

    sum_rho_i: float
    sum_rho_o: float
    f_rho_i: float
    f_rho_o: float
    kappa_i: float
    kappa_o: float
    delta_star_i: float
    delta_star_o: float
    K_ci: float
    K_co: float
    K_n: float
    youngs_modulus: float
    poisson_ratio: float

    def to_dict(self) -> dict[str, float]:
        """All fields as a plain ``dict`` of floats."""
        return {k: float(v) for k, v in asdict(self).items()}


def hertz_contact_constant(geometry: BallBearingGeometry,
                           youngs_modulus: float = STEEL_YOUNGS_MODULUS,
                           poisson_ratio: float = STEEL_POISSON_RATIO) -> HertzContact:
    """Hertz load-deflection constant K_n of one ball (Eqs. 19-20 corrected).

    Each raceway contact is solved with :func:`point_contact_constant` (ball and rings of the
    same material); the two contacts are combined in series with
    :func:`series_contact_constant`.

    Parameters
    ----------
    geometry : BallBearingGeometry
    youngs_modulus, poisson_ratio : float
        Elastic constants of balls and rings [Pa], [-]. Harris's 2.145e5 N/mm^1.5
        (model-notes) is E ~ 207 GPa; the default 206 GPa gives constants 0.5 % lower.

    Returns
    -------
    HertzContact
    """
    if not isinstance(geometry, BallBearingGeometry):
        raise ValueError(f"geometry must be a BallBearingGeometry, got {type(geometry).__name__}")
    ci, co = (point_contact_constant(*curvature_sum_and_difference(geometry, ring),
                                     youngs_modulus, poisson_ratio) for ring in ("inner", "outer"))
    k_n = series_contact_constant(ci.K_c, co.K_c, BALL_EXPONENT)
    return HertzContact(ci.sum_rho, co.sum_rho, ci.f_rho, co.f_rho, ci.kappa, co.kappa,
                        ci.delta_star, co.delta_star, ci.K_c, co.K_c, k_n,
                        float(youngs_modulus), float(poisson_ratio))


# ---- kinematics ----------------------------------------------------------------------------
def cage_angular_velocity(shaft_speed, geometry: BallBearingGeometry):
    """Cage angular velocity, outer ring fixed (Eqs. 13-14 corrected).

    ``omega_c = (Omega/2) (1 - D_w cos(alpha0)/d_m)``.

    Parameters
    ----------
    shaft_speed : float or array_like
        Signed inner-ring (shaft) angular velocity Omega [rad/s].
    geometry : BallBearingGeometry

    Returns
    -------
    float or ndarray
        omega_c [rad/s], same sign as ``shaft_speed``.
    """
    w = np.asarray(shaft_speed, dtype=float)
    if not np.all(np.isfinite(w)):
        raise ValueError(f"shaft_speed must be finite [rad/s], got {shaft_speed!r}")
    out = 0.5 * w * (1.0 - geometry.gamma)
    return float(out) if out.ndim == 0 else out


def ball_pass_angular_frequency(shaft_speed, geometry: BallBearingGeometry):
    """Ball-pass (varying-compliance) angular frequency Z_b |omega_c| [rad/s].

    The load-zone pattern repeats each time a ball passes a fixed direction, so the bearing
    force at a fixed displacement is periodic with this angular frequency.

    Parameters
    ----------
    shaft_speed, geometry
        As in :func:`cage_angular_velocity`.

    Returns
    -------
    float or ndarray
        Z_b |omega_c| [rad/s], non-negative.
    """
    out = geometry.n_balls * np.abs(cage_angular_velocity(shaft_speed, geometry))
    return float(out) if np.ndim(out) == 0 else out


def ball_angles(t, omega_c: float, n_balls: int, theta0: float = 0.0) -> np.ndarray:
    """Angular positions of the balls (Eq. 15 with an initial cage angle).

    ``theta_i(t) = theta0 + 2 pi i / Z_b + omega_c t``, i = 0 .. Z_b - 1 (not wrapped).

    Parameters
    ----------
    t : float or array_like
        Time [s].
    omega_c, theta0 : float
        Cage angular velocity [rad/s] (0 freezes the cage, the model-notes §2.7 switch) and
        cage angle at t = 0 [rad].
    n_balls : int
        Number of balls Z_b, >= 1.

    Returns
    -------
    ndarray
        Shape ``np.shape(t) + (n_balls,)`` [rad].
    """
    if isinstance(n_balls, bool) or not isinstance(n_balls, (int, np.integer)) or n_balls < 1:
        raise ValueError(f"n_balls must be an integer >= 1, got {n_balls!r}")
    wc, th0 = _real("omega_c", omega_c), _real("theta0", theta0)
    base = th0 + 2.0 * np.pi * np.arange(n_balls) / n_balls
    return base + wc * np.asarray(t, dtype=float)[..., None]


def radial_offset_from_clearance(value: float, kind: str = "radial") -> float:
    """Per-ball radial offset c_r of Eq. 17 from a clearance value.

    Parameters
    ----------
    value : float
        Clearance [m], >= 0.
    kind : {"radial", "diametral"}
        ``"radial"``: ``value`` already is the per-ball offset c_r, i.e. the radial gap
        between one ball and its raceways with the rings concentric (Eq. 17 as printed;
        model-notes default 30 µm).  ``"diametral"``: ``value`` is the total radial play of
        the inner ring across the bearing (catalogue "radial internal clearance", P_d in
        Harris); the per-ball offset is ``value / 2``.

    Returns
    -------
    float
        c_r [m].
    """
    v = _non_negative("value", value, " m")
    if kind in ("radial", "diametral"):
        return v if kind == "radial" else 0.5 * v
    raise ValueError(f"kind must be 'radial' or 'diametral', got {kind!r}")


# ---- forces --------------------------------------------------------------------------------
def _deflections(x, y, angles, clearance):
    a = _angles(angles)
    c, s = np.cos(a), np.sin(a)
    x, y = np.asarray(x, dtype=float)[..., None], np.asarray(y, dtype=float)[..., None]
    return x * c + y * s - clearance, c, s


def _check_law(K_n, clearance, exponent):
    return (_positive("K_n", K_n, " N/m^n"), _non_negative("clearance", clearance, " m"),
            _exponent(exponent))


def bearing_force(x, y, angles, K_n: float, clearance: float, exponent: float = BALL_EXPONENT):
    """Radial bearing force (Eqs. 16-21 corrected).

    ``delta_i = x cos(theta_i) + y sin(theta_i) - c_r``, ``Q_i = K_n [delta_i]_+^n``,
    ``(Fx, Fy) = sum_i Q_i (cos theta_i, sin theta_i)``.

    Parameters
    ----------
    x, y : float or array_like
        Inner-ring displacement relative to the outer ring [m]; broadcast together.
    angles : array_like
        Ball angles [rad], shape (Z,) or (..., Z) (balls on the last axis, leading axes
        broadcast against ``x`` and ``y``, e.g. the output of :func:`ball_angles`).
    K_n, clearance, exponent : float
        Ball constant [N/m^n], > 0; per-ball radial offset c_r [m], >= 0 (see
        :func:`radial_offset_from_clearance`); exponent n [-], 1.5 ball (default), 10/9 roller.

    Returns
    -------
    Fx, Fy : float or ndarray
        Restoring force of the balls on the inner ring, with the sign of the displacement
        [N]; the force acting on the node is its negative.
    """
    k, c_r, n = _check_law(K_n, clearance, exponent)
    fx, fy = rolling_law(x, y, _angles(angles), k, c_r, n)
    return (float(fx), float(fy)) if fx.ndim == 0 else (fx, fy)


def rolling_law(x, y, angles, k, c_r, n):
    """The law of :func:`bearing_force` without its argument checks, for callers that evaluate many bearings at
    once: ``k`` and ``c_r`` may be arrays broadcasting against ``x[..., None]`` (e.g. one value per bearing),
    ``angles`` (..., Z) finite. Returns (Fx, Fy) arrays of the broadcast shape without the Z axis."""
    return rolling_law_cs(x, y, np.cos(angles), np.sin(angles), k, c_r, n)


def rolling_law_cs(x, y, c, s, k, c_r, n):
    """:func:`rolling_law` with the cosines ``c`` and sines ``s`` of the angles given (..., Z). The exponent 3/2 is
    evaluated as d sqrt(d), as the compiled kernel does (model/elements/rolling_kernel.py)."""
    xb, yb = np.asarray(x, dtype=float)[..., None], np.asarray(y, dtype=float)[..., None]
    dp = np.maximum(xb * c + yb * s - c_r, 0.0)
    q = k * (dp * np.sqrt(dp) if n == BALL_EXPONENT else dp**n)
    return np.sum(q * c, axis=-1), np.sum(q * s, axis=-1)


def bearing_tangent_stiffness(x, y, angles, K_n: float, clearance: float,
                              exponent: float = BALL_EXPONENT) -> np.ndarray:
    """Analytic tangent stiffness dF/d(x, y) of :func:`bearing_force`.

    ``K = sum_i n K_n [delta_i]_+^(n-1) [[c^2, c s], [c s, s^2]]``, c = cos theta_i,
    s = sin theta_i.  Positive semi-definite; zero when no ball is in contact.  This is the
    matrix counterpart of the paper's Eq. 19 object (dQ/d delta = 1.5 K_n delta^(1/2)).

    Parameters
    ----------
    x, y, angles, K_n, clearance, exponent
        As in :func:`bearing_force`.

    Returns
    -------
    ndarray
        Shape ``broadcast_shape + (2, 2)`` [N/m], ``[[dFx/dx, dFx/dy], [dFy/dx, dFy/dy]]``.
    """
    k, c_r, n = _check_law(K_n, clearance, exponent)
    a = _angles(angles)
    return rolling_tangent_cs(x, y, np.cos(a), np.sin(a), k, c_r, n)


def rolling_tangent_cs(x, y, c, s, k, c_r, n) -> np.ndarray:
    """The tangent of :func:`bearing_tangent_stiffness` without its argument checks, the cosines ``c`` and sines
    ``s`` of the angles given (..., Z); ``k`` and ``c_r`` may broadcast against ``x[..., None]`` as in
    :func:`rolling_law`. Shape ``broadcast_shape + (2, 2)``."""
    xb, yb = np.asarray(x, dtype=float)[..., None], np.asarray(y, dtype=float)[..., None]
    d = xb * c + yb * s - c_r
    dp = np.maximum(d, 0.0)
    kb = n * k * np.where(d > 0.0, dp ** (n - 1.0), 0.0)
    kxx = np.sum(kb * c * c, axis=-1)
    kxy = np.sum(kb * c * s, axis=-1)
    kyy = np.sum(kb * s * s, axis=-1)
    return np.stack([np.stack([kxx, kxy], -1), np.stack([kxy, kyy], -1)], -2)


def _state(q, cos, sin, k, c_r, n, load):
    """Potential sum K_n [delta]_+^(n+1)/(n+1) - L.q (convex), residual L - F and tangent H."""
    d = q[0] * cos + q[1] * sin - c_r
    dp = np.maximum(d, 0.0)
    qb = k * dp**n
    kb = n * k * np.where(d > 0.0, dp ** (n - 1.0), 0.0)
    h = np.array([[kb @ (cos * cos), kb @ (cos * sin)], [kb @ (cos * sin), kb @ (sin * sin)]])
    return qb @ dp / (n + 1.0) - load @ q, load - np.array([qb @ cos, qb @ sin]), h


def _newton(q, args, load_norm, rtol, max_iter, s_guess):
    """Damped Newton on the convex potential; returns (q, converged)."""
    c_r, tol = args[3], rtol * load_norm
    phi, r, h = _state(q, *args)
    for _ in range(max_iter):
        rn = math.hypot(r[0], r[1])
        if rn <= tol:
            return q, True
        # Newton step in the eigenbasis of the (semi-definite) tangent stiffness.  Along a
        # direction without stiffness (no ball loaded across it) move towards the unbalanced
        # load if it is significant, otherwise stay put (neutral direction).
        lam, vec = np.linalg.eigh(h)
        rv = vec.T @ r
        big = lam > 1e-12 * max(lam[-1], 0.0)
        pv = np.where(big, rv / np.where(big, lam, 1.0), 0.0)
        pv = np.where(~big & (np.abs(rv) > tol), rv / rn * s_guess, pv)
        p = vec @ pv
        if not np.any(pv):
            return q, False
        if math.hypot(p[0], p[1]) <= 16.0 * _EPS * (math.hypot(q[0], q[1]) + c_r):
            # the correction is below the round-off of delta = x cos + y sin - c_r: q is as
            # accurate as floating point allows (matters for tiny loads on large clearances)
            return q, True
        slope, alpha = r @ p, 1.0  # slope = -grad(phi).p > 0
        for _ in range(60):
            q_new = q + alpha * p
            phi_new, r_new, h_new = _state(q_new, *args)
            if (phi_new <= phi - 1e-4 * alpha * slope
                    or math.hypot(r_new[0], r_new[1]) < (1.0 - 1e-4) * rn):
                break
            alpha *= 0.5
        else:
            return q, False
        q, r, h, phi = q_new, r_new, h_new, phi_new
    return q, math.hypot(r[0], r[1]) <= tol


def static_displacement(load_x: float, load_y: float, angles, K_n: float, clearance: float,
                        exponent: float = BALL_EXPONENT, *, rtol: float = 1e-10,
                        max_iter: int = 100) -> tuple[float, float]:
    """Static ring displacement at which the bearing force equals the applied load.

    Solves ``bearing_force(x, y) = (load_x, load_y)`` (Eqs. 17-21) by Newton's method with the
    analytic tangent stiffness, started beyond the clearance in the load direction and damped
    by a line search on the convex potential ``sum K_n [delta_i]_+^(n+1)/(n+1) - L.q``; if
    that fails, a Brent bracket along the load direction gives a new start.  Where the
    solution is not unique (one ball loaded: the ring can slide sideways freely), the point
    on the load line is returned.

    Parameters
    ----------
    load_x, load_y : float
        External load on the inner ring [N].
    angles : array_like
        Ball angles [rad], shape (Z,), Z >= 3, spread so that the load can be carried.
    K_n, clearance, exponent
        As in :func:`bearing_force`.
    rtol : float, keyword-only
        Convergence tolerance on |F - L| / |L| (relaxed automatically to the round-off
        limit when the ball deflections are tiny compared with the clearance).
    max_iter : int, keyword-only
        Newton iterations per attempt.

    Returns
    -------
    x, y : float
        Displacement [m]; (0, 0) for a zero load.

    Raises
    ------
    BearingConvergenceError
        If no equilibrium was found (e.g. all balls on one side of the load).
    """
    lx, ly = _real("load_x", load_x), _real("load_y", load_y)
    k, c_r, n = _check_law(K_n, clearance, exponent)
    a = _angles(angles)
    if a.ndim != 1:
        raise ValueError(f"angles must have shape (Z,) for statics, got shape {a.shape}")
    if a.shape[0] < 3:
        raise ValueError(f"angles must hold at least 3 balls for statics, got {a.shape[0]}")
    rtol = _positive("rtol", rtol)
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 1:
        raise ValueError(f"max_iter must be an integer >= 1, got {max_iter!r}")
    load, w = np.array([lx, ly]), math.hypot(lx, ly)
    if w == 0.0:
        return 0.0, 0.0
    u = load / w
    cos, sin = np.cos(a), np.sin(a)
    args = (cos, sin, k, c_r, n, load)
    # start: beyond the clearance of the best-placed ball, with a deflection guess that
    # shares the load among about Z/4 balls.
    pmax = float(np.max(cos * u[0] + sin * u[1]))
    if pmax <= 0.0:
        raise BearingConvergenceError(f"no ball can carry a load in direction {u!r}; angles={a!r}")
    d_guess = (w / (k * max(1.0, a.shape[0] / 4.0))) ** (1.0 / n)
    s_guess = c_r / pmax + d_guess
    q, ok = _newton(s_guess * u, args, w, rtol, max_iter, s_guess)
    if ok:
        return float(q[0]), float(q[1])

    # fallback: bracket the load-direction component along the load line, restart Newton
    def g(s: float) -> float:
        return -(_state(s * u, *args)[1] @ u)  # = u.F(s u) - |L|, non-decreasing in s

    hi = s_guess
    for _ in range(200):
        if g(hi) > 0.0:
            break
        hi *= 2.0
    else:
        raise BearingConvergenceError(f"no bracket for the deflection, load ({lx!r}, {ly!r}) N")
    s_star = brentq(g, 0.0, hi, xtol=1e-16, rtol=1e-14, maxiter=500)
    q, ok = _newton(s_star * u, args, w, rtol, 10 * max_iter, s_guess)
    if ok:
        return float(q[0]), float(q[1])
    r = _state(q, *args)[1]
    raise BearingConvergenceError(
        f"static_displacement did not converge for load ({lx!r}, {ly!r}) N: "
        f"|F - L| / |L| = {math.hypot(r[0], r[1]) / w:.3e} > rtol = {rtol:.1e}"
    )


def linearised_stiffness(load_x: float, load_y: float, angles, K_n: float, clearance: float,
                         exponent: float = BALL_EXPONENT, **kwargs) -> np.ndarray:
    """Linearised bearing stiffness at a static load: the tangent stiffness at equilibrium.

    Parameters
    ----------
    load_x, load_y : float
        External load on the inner ring [N].
    angles, K_n, clearance, exponent
        As in :func:`static_displacement`.
    **kwargs
        Passed to :func:`static_displacement` (``rtol``, ``max_iter``).

    Returns
    -------
    ndarray
        (2, 2) stiffness matrix [N/m]; zero for a zero load.
    """
    x, y = static_displacement(load_x, load_y, angles, K_n, clearance, exponent, **kwargs)
    return bearing_tangent_stiffness(x, y, angles, K_n, clearance, exponent)
