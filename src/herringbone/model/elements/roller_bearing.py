"""Cylindrical roller bearing: radial clearance, line contact with exponent 10/9, cage.

Line contact (Palmgren; Harris & Kotzalas, *Rolling Bearing Analysis*, 5th ed., Vol. 1, Ch. 7):
each roller-raceway contact of effective length l deflects by delta = 3.84e-5 Q^0.9 / l^0.8
(delta in mm, Q in N, l in mm), i.e. Q = K_c delta^(10/9) with K_c = (l^0.8 / 3.84e-5)^(10/9)
N/mm^(10/9) (about 8.06e4 l^(8/9)). The inner and outer contacts act in series
(:func:`herringbone.model.bearing.series_contact_constant`), which for two equal contacts gives
K_n = K_c 2^(-10/9). The constant does not depend on the raceway radii (a property of the
empirical line-contact law).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..bearing import ROLLER_EXPONENT, cage_angular_velocity, radial_offset_from_clearance, series_contact_constant
from .rolling import RollingBearing, build_block, observe, static_force, static_tangent, with_clearance_scale

__all__ = ["FAMILY", "line_contact_constant", "roller_bearing", "build", "static_force", "static_tangent",
           "with_clearance_scale", "observe"]

FAMILY = "roller_bearing"

#: Palmgren's line-contact compliance [mm N^-0.9 mm^0.8].
PALMGREN = 3.84e-5


@dataclass(frozen=True)
class _CageKinematics:
    """What :func:`cage_angular_velocity` needs of a bearing: gamma = D cos(alpha0)/d_m."""

    gamma: float


def line_contact_constant(effective_length: float) -> float:
    """K_c [N/m^(10/9)] of one roller-raceway contact of effective length [m] (module docstring)."""
    if not effective_length > 0.0:
        raise ValueError(f"effective_length must be > 0 m, got {effective_length!r}")
    l_mm = effective_length * 1e3
    k_mm = (l_mm**0.8 / PALMGREN) ** (1.0 / 0.9)  # N/mm^(10/9)
    return k_mm * 1e3 ** ROLLER_EXPONENT


def roller_bearing(name: str, node: str, *, n_rollers: int, roller_diameter: float, pitch_diameter: float,
                   effective_length: float, clearance: float, clearance_kind: str, shaft_speed_over_mesh: float,
                   frozen_cage: bool, cage_phase: float, contact_constant: float | None = None) -> RollingBearing:
    """One cylindrical roller bearing (SI inputs).

    The cage turns at omega_c = (Omega/2)(1 - D/d_m) (Eq. 14 with alpha0 = 0).
    """
    if contact_constant is None:
        kc = line_contact_constant(effective_length)
        contact_constant = series_contact_constant(kc, kc, ROLLER_EXPONENT)
    if frozen_cage:
        ratio = 0.0
    else:
        ratio = cage_angular_velocity(shaft_speed_over_mesh, _CageKinematics(roller_diameter / pitch_diameter))
    return RollingBearing(name=name, node=node, contact_constant=float(contact_constant),
                          clearance=float(radial_offset_from_clearance(clearance, kind=clearance_kind)),
                          exponent=ROLLER_EXPONENT, n_elements=n_rollers, cage_ratio=float(ratio),
                          cage_phase=float(cage_phase))


def build(bearings, topology, k_ref, length):
    """The family block (see :func:`herringbone.model.elements.rolling.build_block`)."""
    return build_block(FAMILY, bearings, topology, k_ref, length)


# the dynamic part of the contract: the radial rolling-element law of :mod:`.rolling`
from .rolling import force, jacobian, observe_dynamic  # noqa: E402

__all__ += ["force", "jacobian", "observe_dynamic"]
