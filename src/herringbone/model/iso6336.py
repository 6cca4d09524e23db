"""ISO 6336-1 method B tooth stiffness (clause "tooth stiffness parameters c' and c_gamma").

Implements paper Eqs. 6-8 of Mo et al. (2023) in the corrected form of the model
notes (section 1.2 and 3.3):

* Eq. 7:  q' = C1 + C2/zn1 + C3/zn2 + C4 x1 + C5 x1/zn1 + C6 x2 + C7 x2/zn2
  + C8 x1^2 + C9 x2^2  (mm um/N), c'_th = 1/q'   (the paper drops C8, C9);
* Eq. 6:  c' = c'_th C_M C_R C_B cos(beta)  (multiplied, no face width; the
  paper prints a division and a factor B);
* Eq. 8:  C_B = [1 + 0.5(1.2 - h_fP/m_n)][1 - 0.02(20 - alpha_Pn/deg)]  (the
  paper prints 1.25), c_gamma_alpha = c'(0.75 eps_alpha + 0.25) (the *mean*
  mesh stiffness per unit face width, not a double-contact stiffness),
  c_gamma_beta = 0.85 c_gamma_alpha.

Clauses of ISO 6336-1:2019 followed here (docs/model.md section 2):

* 9.1 and 9.3.2.6 a): c' and c_gamma are defined in the transverse plane ("c' for
  helical gears is the maximum stiffness calculated in the transverse plane";
  "c_gamma_beta and c_gamma_alpha are defined in the transverse direction in the plane
  of action"); the conversion to the model's normal mesh line is in
  :func:`herringbone.model.mesh_stiffness.normal_line_factor`.
* 9.3.3.1: the reduction of c_gamma_alpha by up to 10 % for eps_alpha < 1.2 is stated
  for spur gears only; it is applied (factor 0.9) to spur gears only.
* 9.3.1 and 9.3.3.1: validity (beta <= 30 deg for Formula (93), specific load
  (F_t K_A)/b >= 100 N/mm, the q' fit for x1 >= x2 and -0.5 <= x1 + x2 <= 2.0); outside it
  the values are still computed and a :class:`ValidityWarning` is recorded and logged.

The formulas are evaluated in the standard's units (mm, um, N) internally;
arguments and stored attributes are SI. 1 N/(mm um) = 1e9 N/m^2 and
1 mm um/N = 1e-9 m^2/N. Steel on steel is assumed (ISO's material factor
E/E_st = 1).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

from .geometry import GearPairGeometry, ValidityWarning

_LOG = logging.getLogger(__name__)

__all__ = [
    "ISO_Q_COEFFICIENTS",
    "ISO_STIFFNESS_UNIT",
    "ISO_UNITS",
    "Iso6336Stiffness",
    "iso6336_stiffness",
    "basic_rack_factor",
    "gear_blank_factor",
    "specific_load_warnings",
    "theoretical_single_stiffness",
    "ISO_SMALL_CONTACT_RATIO_FACTOR",
    "ISO_MAX_HELIX_ANGLE_MESH_STIFFNESS",
]

#: ISO 6336-1:2019 9.3.3.1: c_gamma_alpha "can be up to 10 % less" for spur gears with
#: eps_alpha < 1.2; the full reduction is applied (spur gears only).
ISO_SMALL_CONTACT_RATIO_FACTOR = 0.9

#: ISO 6336-1:2019 9.3.3.1: Formula (93) is given for helical gears with beta <= 30 deg (rad).
ISO_MAX_HELIX_ANGLE_MESH_STIFFNESS = math.radians(30.0)

#: ISO 6336-1:2019 NOTE of 9.3.2.2: stated accuracy of Formula (84) for 100 <= F_bt/b <= 1600 N/mm (N/m).
_UPPER_LOAD_PER_WIDTH = 1600e3

#: Coefficients C1..C9 of q' (ISO 6336-1 method B; C1..C7 are Table 1 of the paper).
ISO_Q_COEFFICIENTS: tuple[float, ...] = (
    0.04723,
    0.15551,
    0.25791,
    -0.00635,
    -0.11654,
    -0.00193,
    -0.24188,
    0.00529,
    0.00182,
)

#: 1 N/(mm um) expressed in N/m^2.
ISO_STIFFNESS_UNIT = 1e9

#: Reference specific load of the low-load correction, 100 N/mm, in N/m.
_REFERENCE_LOAD_PER_WIDTH = 100e3

#: Units of the values returned by :meth:`Iso6336Stiffness.as_iso_units`.
ISO_UNITS: dict[str, str] = {
    "q_prime": "mm um/N",
    "c_th": "N/(mm um)",
    "c_m_factor": "-",
    "c_r_factor": "-",
    "c_b_factor": "-",
    "low_load_factor": "-",
    "c_prime": "N/(mm um)",
    "c_gamma_alpha": "N/(mm um)",
    "c_gamma_beta": "N/(mm um)",
    "eps_alpha": "-",
    "face_width": "mm",
    "zn1": "-",
    "zn2": "-",
    "k_single": "N/um",
    "k_mean_iso": "N/um",
    "tangential_load_per_width": "N/mm",
}


@dataclass(frozen=True)
class Iso6336Stiffness:
    """ISO 6336-1 method B stiffness parameters of one helical mesh (SI units).

    Attributes
    ----------
    q_prime : float
        Minimum flexibility of a tooth pair q' (m^2/N); 1 mm um/N = 1e-9 m^2/N.
    c_th : float
        Theoretical single stiffness c'_th = 1/q' (N/m^2, i.e. N/m per m of face width).
    c_m_factor : float
        Correction factor C_M (-).
    c_r_factor : float
        Gear blank factor C_R (-).
    c_b_factor : float
        Basic rack factor C_B (-), the mean of pinion and gear values.
    low_load_factor : float
        (F_t K_A / b / 100 N/mm)^0.25 below 100 N/mm when the low-load correction
        is enabled, else 1 (-).
    c_prime : float
        Single stiffness c' = c'_th C_M C_R C_B cos(beta) [x low-load factor] (N/m^2).
    c_gamma_alpha : float
        Mean mesh stiffness per unit face width c'(0.75 eps_alpha + 0.25),
        x 0.9 for spur gears with eps_alpha < 1.2 (N/m^2).
    c_gamma_beta : float
        0.85 c_gamma_alpha (N/m^2).
    eps_alpha : float
        Transverse contact ratio used (-).
    face_width : float
        Face width b of one helix (m).
    zn1, zn2 : float
        Virtual numbers of teeth used in q' (-).
    cb_variant : {"iso", "paper"}
        C_B constant 1.2 ("iso") or 1.25 (paper's Eq. 8).
    virtual_teeth : {"iso", "cos3"}
        z/(cos^2(beta_b) cos(beta)) ("iso") or z/cos^3(beta) (paper variant).
    low_load_correction : bool
        Whether the low-load factor was requested.
    tangential_load_per_width : float or None
        F_t K_A / b (N/m) used for the low-load factor.
    warnings : tuple of ValidityWarning
        Where the pair lies outside the range ISO 6336-1 states for these formulas
        (also logged).
    """

    q_prime: float
    c_th: float
    c_m_factor: float
    c_r_factor: float
    c_b_factor: float
    low_load_factor: float
    c_prime: float
    c_gamma_alpha: float
    c_gamma_beta: float
    eps_alpha: float
    face_width: float
    zn1: float
    zn2: float
    cb_variant: str = "iso"
    virtual_teeth: str = "iso"
    low_load_correction: bool = False
    tangential_load_per_width: float | None = None
    warnings: tuple[ValidityWarning, ...] = field(default=())

    @property
    def k_single(self) -> float:
        """Single tooth-pair stiffness of the helix c' b (N/m)."""
        return self.c_prime * self.face_width

    @property
    def k_mean_iso(self) -> float:
        """ISO mean mesh stiffness of the helix c_gamma_alpha b (N/m)."""
        return self.c_gamma_alpha * self.face_width

    def as_iso_units(self) -> dict[str, float | None]:
        """Values in the standard's units, for printing.

        Returns
        -------
        dict
            Keys as in :data:`ISO_UNITS`, which gives the unit of each value
            (q' in mm um/N, stiffnesses per width in N/(mm um), k in N/um,
            face width in mm, load per width in N/mm).
        """
        u = ISO_STIFFNESS_UNIT
        load = self.tangential_load_per_width
        return {
            "q_prime": self.q_prime * u,
            "c_th": self.c_th / u,
            "c_m_factor": float(self.c_m_factor),
            "c_r_factor": float(self.c_r_factor),
            "c_b_factor": float(self.c_b_factor),
            "low_load_factor": float(self.low_load_factor),
            "c_prime": self.c_prime / u,
            "c_gamma_alpha": self.c_gamma_alpha / u,
            "c_gamma_beta": self.c_gamma_beta / u,
            "eps_alpha": float(self.eps_alpha),
            "face_width": self.face_width * 1e3,
            "zn1": float(self.zn1),
            "zn2": float(self.zn2),
            "k_single": self.k_single * 1e-6,
            "k_mean_iso": self.k_mean_iso * 1e-6,
            "tangential_load_per_width": None if load is None else load * 1e-3,
        }

    def to_dict(self) -> dict[str, float | str | bool | None]:
        """Plain JSON-ready ``dict`` in SI units (floats, the variant names and flags).

        Includes the derived ``k_single`` and ``k_mean_iso`` (N/m) and the warnings as
        text.
        """
        load = self.tangential_load_per_width
        return {
            "q_prime": float(self.q_prime),
            "c_th": float(self.c_th),
            "c_m_factor": float(self.c_m_factor),
            "c_r_factor": float(self.c_r_factor),
            "c_b_factor": float(self.c_b_factor),
            "low_load_factor": float(self.low_load_factor),
            "c_prime": float(self.c_prime),
            "c_gamma_alpha": float(self.c_gamma_alpha),
            "c_gamma_beta": float(self.c_gamma_beta),
            "eps_alpha": float(self.eps_alpha),
            "face_width": float(self.face_width),
            "zn1": float(self.zn1),
            "zn2": float(self.zn2),
            "k_single": float(self.k_single),
            "k_mean_iso": float(self.k_mean_iso),
            "cb_variant": str(self.cb_variant),
            "virtual_teeth": str(self.virtual_teeth),
            "low_load_correction": bool(self.low_load_correction),
            "tangential_load_per_width": None if load is None else float(load),
            "warnings": [str(w) for w in self.warnings],
        }


# ---------------------------------------------------------------------------
# individual factors (ISO units inside, documented)
# ---------------------------------------------------------------------------


def _finite(name: str, value: object) -> float:
    if isinstance(value, bool):
        raise ValueError(f"{name} = {value!r} must be a real number, not a bool")
    try:
        out = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} must be a real number") from None
    if not math.isfinite(out):
        raise ValueError(f"{name} = {value!r} must be finite")
    return out


def _pair(name: str, value: object) -> tuple[float, float]:
    """Scalar -> (v, v); pair -> (v1, v2)."""
    if isinstance(value, Sequence) and not isinstance(value, str):
        if len(value) != 2:
            raise ValueError(f"{name} = {value!r} must be a number or a pair (pinion, gear)")
        return (_finite(f"{name}[0]", value[0]), _finite(f"{name}[1]", value[1]))
    v = _finite(name, value)
    return (v, v)


def theoretical_single_stiffness(zn1: float, zn2: float, x1: float, x2: float) -> float:
    """Theoretical single stiffness c'_th = 1/q' (paper Eq. 7, ISO 6336-1 method B).

    Parameters
    ----------
    zn1, zn2 : float
        Virtual numbers of teeth (-), > 0.
    x1, x2 : float
        Profile-shift coefficients (-). ISO states the fit for x1 >= x2 and
        -0.5 <= x1 + x2 <= 2.0; it is evaluated outside that range too.

    Returns
    -------
    float
        q' in the standard's unit mm um/N (c'_th = 1/q' in N/(mm um)).
    """
    for name, zn in (("zn1", zn1), ("zn2", zn2)):
        if not zn > 0.0:
            raise ValueError(f"virtual number of teeth {name} = {zn!r} must be > 0")
    c1, c2, c3, c4, c5, c6, c7, c8, c9 = ISO_Q_COEFFICIENTS
    q = (
        c1
        + c2 / zn1
        + c3 / zn2
        + c4 * x1
        + c5 * x1 / zn1
        + c6 * x2
        + c7 * x2 / zn2
        + c8 * x1 * x1
        + c9 * x2 * x2
    )
    if not q > 0.0:
        raise ValueError(
            f"tooth flexibility q' = {q!r} mm um/N must be > 0; the profile shifts "
            f"x1 = {x1!r}, x2 = {x2!r} are far outside ISO's range -0.5 <= x1 + x2 <= 2"
        )
    return q


def basic_rack_factor(
    dedendum_coeff: float | tuple[float, float],
    pressure_angle: float | tuple[float, float],
    variant: Literal["iso", "paper"] = "iso",
) -> float:
    """Basic rack factor C_B (paper Eq. 8, ISO 6336-1 method B).

    C_B = [1 + 0.5 (K - h_fP/m_n)][1 - 0.02 (20 - alpha_Pn/deg)], with K = 1.2
    (ISO 6336-1:2006 and later, ``variant="iso"``) or 1.25 (as the paper's Eq. 8
    prints, ``variant="paper"``). For different racks on pinion and gear,
    C_B = 0.5 (C_B1 + C_B2).

    Parameters
    ----------
    dedendum_coeff : float or (float, float)
        Basic rack dedendum h_fP/m_n (-), > 0, for both gears or (pinion, gear).
    pressure_angle : float or (float, float)
        Basic rack pressure angle alpha_Pn (rad), 0 < alpha_Pn < 45 deg.
    variant : {"iso", "paper"}
        Constant 1.2 or 1.25.

    Returns
    -------
    float
        C_B (-).
    """
    if variant == "iso":
        k = 1.2
    elif variant == "paper":
        k = 1.25
    else:
        raise ValueError(f"cb_variant = {variant!r} must be 'iso' or 'paper'")
    hf = _pair("basic_rack_dedendum_coeff", dedendum_coeff)
    ap = _pair("basic_rack_pressure_angle", pressure_angle)
    values = []
    for i in range(2):
        if not hf[i] > 0.0:
            raise ValueError(
                f"basic_rack_dedendum_coeff = {hf[i]!r} (h_fP/m_n) must be > 0"
            )
        if not 0.0 < ap[i] < math.radians(45.0):
            raise ValueError(
                f"basic_rack_pressure_angle = {ap[i]!r} rad must satisfy 0 < alpha_Pn < 45 deg"
            )
        values.append((1.0 + 0.5 * (k - hf[i])) * (1.0 - 0.02 * (20.0 - math.degrees(ap[i]))))
    return 0.5 * (values[0] + values[1])


def gear_blank_factor(
    rim_thickness: float | None,
    web_thickness: float | None,
    face_width: float,
    normal_module: float,
) -> float:
    """Gear blank factor C_R (ISO 6336-1 method B).

    C_R = 1 for solid disc gears (both thicknesses ``None``), otherwise
    C_R = 1 + ln(b_s/b) / (5 exp(s_R/(5 m_n))), with b_s/b clamped to [0.2, 1.2]
    and s_R/m_n to >= 1 as the standard prescribes.

    Parameters
    ----------
    rim_thickness : float or None
        Rim thickness s_R (m), > 0.
    web_thickness : float or None
        Web (central plate) thickness b_s (m), > 0.
    face_width : float
        Face width b (m), > 0.
    normal_module : float
        Normal module m_n (m), > 0.

    Returns
    -------
    float
        C_R (-).
    """
    if rim_thickness is None and web_thickness is None:
        return 1.0
    if rim_thickness is None or web_thickness is None:
        raise ValueError(
            f"rim_thickness = {rim_thickness!r} and web_thickness = {web_thickness!r} must "
            "be given together (both None for a solid disc gear, C_R = 1)"
        )
    s_r = _finite("rim_thickness", rim_thickness)
    b_s = _finite("web_thickness", web_thickness)
    if not s_r > 0.0:
        raise ValueError(f"rim_thickness = {s_r!r} m must be > 0")
    if not b_s > 0.0:
        raise ValueError(f"web_thickness = {b_s!r} m must be > 0")
    ratio_b = min(max(b_s / face_width, 0.2), 1.2)
    ratio_s = max(s_r / normal_module, 1.0)
    return 1.0 + math.log(ratio_b) / (5.0 * math.exp(ratio_s / 5.0))


def specific_load_warnings(
    tangential_load_per_width: float, low_load_correction: bool, working_pressure_angle: float,
    setting: str = "stiffness.low_load_correction",
) -> list[ValidityWarning]:
    """Warnings for a specific load outside the range of ISO 6336-1 method B.

    Parameters
    ----------
    tangential_load_per_width : float
        F_t K_A / b (N/m), > 0: tangential load at the reference circle per face width.
    low_load_correction : bool
        Whether Formula (92)'s low-load factor is applied.
    working_pressure_angle : float
        alpha_wt (rad), for F_bt = F_t/cos(alpha_wt) on the line of action.
    setting : str
        The configuration setting that switches the low-load factor on, named in the message.

    Returns
    -------
    list of ValidityWarning
        Below 100 N/mm (9.3.1 g): method B then applies "approximately"; without the
        low-load factor c' is overestimated) and above F_bt/b = 1600 N/mm (the stated
        accuracy range of Formula (84), NOTE of 9.3.2.2).
    """
    load = _finite("tangential_load_per_width", tangential_load_per_width)
    out = []
    if load < _REFERENCE_LOAD_PER_WIDTH:
        what = ("the low-load factor of Formula (92) is applied" if low_load_correction else
                f"c' is not reduced (set {setting} = true for Formula (92))")
        out.append(ValidityWarning(
            "specific_load", load * 1e-3, "N/mm", "ISO 6336-1:2019 9.3.1 g), 9.3.2.6 e)",
            f"specific load (F_t K_A)/b = {load * 1e-3:.4g} N/mm is below 100 N/mm, where method B "
            f"applies only approximately; {what}",
        ))
    f_bt = load / math.cos(working_pressure_angle)
    if f_bt > _UPPER_LOAD_PER_WIDTH:
        out.append(ValidityWarning(
            "specific_load", f_bt * 1e-3, "N/mm", "ISO 6336-1:2019 9.3.2.2 NOTE",
            f"F_bt/b = {f_bt * 1e-3:.5g} N/mm is above 1600 N/mm, outside the range "
            "100 <= F_bt/b <= 1600 N/mm for which the accuracy of q' (Formula (84)) is stated",
        ))
    return out


def _range_warnings(geometry: GearPairGeometry) -> list[ValidityWarning]:
    """Helix angle and profile-shift range of the method B formulas (9.3.2.2, 9.3.3.1)."""
    out = []
    beta = geometry.helix_angle
    if beta > ISO_MAX_HELIX_ANGLE_MESH_STIFFNESS:
        out.append(ValidityWarning(
            "helix_angle", math.degrees(beta), "deg", "ISO 6336-1:2019 9.3.3.1",
            f"helix angle {math.degrees(beta):.4g} deg is above 30 deg: Formula (93) "
            "c_gamma_alpha = c'(0.75 eps_alpha + 0.25) is given for helical gears with beta <= 30 deg "
            "(the single stiffness c' itself covers beta <= 45 deg, 9.3.1 c))",
        ))
    x1, x2 = geometry.x1, geometry.x2
    if x1 < x2 or not -0.5 <= x1 + x2 <= 2.0:
        out.append(ValidityWarning(
            "profile_shift", x1 + x2, "-", "ISO 6336-1:2019 9.3.2.2 NOTE",
            f"profile shifts x1 = {x1!r}, x2 = {x2!r} are outside the range of q' (Formula (84)): "
            "x1 >= x2 and -0.5 <= x1 + x2 <= 2.0",
        ))
    return out


# ---------------------------------------------------------------------------
# main entry point
# ---------------------------------------------------------------------------


def iso6336_stiffness(
    geometry: GearPairGeometry,
    *,
    c_m_factor: float = 0.8,
    rim_thickness: float | None = None,
    web_thickness: float | None = None,
    basic_rack_dedendum_coeff: float | tuple[float, float] | None = None,
    basic_rack_pressure_angle: float | tuple[float, float] | None = None,
    low_load_correction: bool = False,
    tangential_load_per_width: float | None = None,
    cb_variant: Literal["iso", "paper"] = "iso",
    virtual_teeth: Literal["iso", "cos3"] = "iso",
) -> Iso6336Stiffness:
    """Tooth stiffness of a helical mesh by ISO 6336-1 method B (paper Eqs. 6-8).

    Parameters
    ----------
    geometry : GearPairGeometry
        Gear pair geometry (supplies z, x, beta, beta_b, m_n, b, eps_alpha).
    c_m_factor : float, optional
        Correction factor C_M (-), 0 < C_M <= 1. ISO: 0.8 (default).
    rim_thickness, web_thickness : float, optional
        Rim thickness s_R and web thickness b_s (m) of a webbed gear blank, for the
        gear blank factor C_R. Both ``None`` (default): solid disc, C_R = 1.
    basic_rack_dedendum_coeff : float or (float, float), optional
        h_fP/m_n of the basic rack (-), scalar or (pinion, gear); default
        ``geometry.dedendum_coeff``. With a pair, C_B = 0.5 (C_B1 + C_B2).
    basic_rack_pressure_angle : float or (float, float), optional
        alpha_Pn of the basic rack (rad); default ``geometry.normal_pressure_angle``.
    low_load_correction : bool, optional
        Multiply c' by (F_t K_A/b / 100 N/mm)^0.25 when the specific load is below
        100 N/mm (ISO 6336-1). Default False (paper practice).
    tangential_load_per_width : float, optional
        Specific load F_t K_A / b (N/m), > 0; required when ``low_load_correction``.
    cb_variant : {"iso", "paper"}, optional
        C_B with 1.2 (ISO, default) or 1.25 (paper's Eq. 8 as printed).
    virtual_teeth : {"iso", "cos3"}, optional
        Virtual teeth z/(cos^2(beta_b) cos(beta)) (ISO, default) or z/cos^3(beta)
        (paper variant; changes c' by about 0.35 % for the paper's pair).

    Returns
    -------
    Iso6336Stiffness
        Stiffness parameters in SI units; see also ``as_iso_units()``.

    Notes
    -----
    c' = c'_th C_M C_R C_B cos(beta) (paper Eq. 6 corrected: product, no face
    width), c_gamma_alpha = c'(0.75 eps_alpha + 0.25) (x 0.9 for spur gears with
    eps_alpha < 1.2, ISO 6336-1:2019 9.3.3.1), c_gamma_beta = 0.85 c_gamma_alpha (Eq. 8).
    Line stiffness: k_single = c' b, k_mean_iso = c_gamma_alpha b, both transverse-plane
    quantities (9.1, 9.3.2.6 a)). Validity: see :func:`specific_load_warnings`; a helix
    angle above 30 deg or profile shifts outside the q' fit are recorded in ``warnings``.
    """
    if not isinstance(geometry, GearPairGeometry):
        raise ValueError(
            f"geometry = {type(geometry).__name__} must be a GearPairGeometry "
            "(use gear_pair_geometry())"
        )
    c_m = _finite("c_m_factor", c_m_factor)
    if not 0.0 < c_m <= 1.0:
        raise ValueError(f"c_m_factor = {c_m!r} must satisfy 0 < C_M <= 1 (ISO: 0.8)")
    if virtual_teeth == "iso":
        zn1, zn2 = geometry.zn1, geometry.zn2
    elif virtual_teeth == "cos3":
        c3 = math.cos(geometry.helix_angle) ** 3
        zn1, zn2 = geometry.z1 / c3, geometry.z2 / c3
    else:
        raise ValueError(f"virtual_teeth = {virtual_teeth!r} must be 'iso' or 'cos3'")

    # Eq. 7 in mm um/N.
    q_iso = theoretical_single_stiffness(zn1, zn2, geometry.x1, geometry.x2)
    c_th_iso = 1.0 / q_iso

    c_r = gear_blank_factor(
        rim_thickness, web_thickness, geometry.face_width, geometry.normal_module
    )
    hf = geometry.dedendum_coeff if basic_rack_dedendum_coeff is None else basic_rack_dedendum_coeff
    ap = (
        geometry.normal_pressure_angle
        if basic_rack_pressure_angle is None
        else basic_rack_pressure_angle
    )
    c_b = basic_rack_factor(hf, ap, cb_variant)

    load: float | None = None
    if tangential_load_per_width is not None:
        load = _finite("tangential_load_per_width", tangential_load_per_width)
        if not load > 0.0:
            raise ValueError(
                f"tangential_load_per_width = {load!r} N/m (F_t K_A / b) must be > 0"
            )
    low = 1.0
    if low_load_correction:
        if load is None:
            raise ValueError(
                "tangential_load_per_width = None: F_t K_A / b (N/m, > 0) is required "
                "when low_load_correction=True"
            )
        if load < _REFERENCE_LOAD_PER_WIDTH:
            low = (load / _REFERENCE_LOAD_PER_WIDTH) ** 0.25

    # Eq. 6 (corrected) in N/(mm um).
    c_prime_iso = c_th_iso * c_m * c_r * c_b * math.cos(geometry.helix_angle) * low
    eps = geometry.eps_alpha
    c_ga_iso = c_prime_iso * (0.75 * eps + 0.25)
    if eps < 1.2 and geometry.helix_angle == 0.0:  # spur gears only (9.3.3.1)
        c_ga_iso *= ISO_SMALL_CONTACT_RATIO_FACTOR
    c_gb_iso = 0.85 * c_ga_iso

    warns = _range_warnings(geometry)
    if load is not None:
        warns += specific_load_warnings(load, bool(low_load_correction), geometry.alpha_wt)
    for w in warns:
        _LOG.warning("%s", w)

    u = ISO_STIFFNESS_UNIT
    return Iso6336Stiffness(
        q_prime=q_iso / u,
        c_th=c_th_iso * u,
        c_m_factor=c_m,
        c_r_factor=c_r,
        c_b_factor=c_b,
        low_load_factor=low,
        c_prime=c_prime_iso * u,
        c_gamma_alpha=c_ga_iso * u,
        c_gamma_beta=c_gb_iso * u,
        eps_alpha=eps,
        face_width=geometry.face_width,
        zn1=zn1,
        zn2=zn2,
        cb_variant=cb_variant,
        virtual_teeth=virtual_teeth,
        low_load_correction=bool(low_load_correction),
        tangential_load_per_width=load,
        warnings=tuple(warns),
    )
