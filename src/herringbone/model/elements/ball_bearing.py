"""Deep-groove ball bearing: radial clearance, Hertz point contact (exponent 3/2), cage (docs/model.md §5).

The contact constant comes from :func:`herringbone.model.bearing.hertz_contact_constant` (both
raceway contacts in series) unless given directly.
"""

from __future__ import annotations

from ..bearing import (BALL_EXPONENT, BallBearingGeometry, cage_angular_velocity, hertz_contact_constant,
                       radial_offset_from_clearance)
from .rolling import RollingBearing, build_block, observe, static_force, static_tangent, with_clearance_scale

__all__ = ["FAMILY", "ball_bearing", "build", "static_force", "static_tangent", "with_clearance_scale", "observe"]

FAMILY = "ball_bearing"


def ball_bearing(name: str, node: str, *, n_balls: int, ball_diameter: float, pitch_diameter: float,
                 inner_conformity: float, outer_conformity: float, contact_angle: float, clearance: float,
                 clearance_kind: str, youngs_modulus: float, poisson_ratio: float, shaft_speed_over_mesh: float,
                 frozen_cage: bool, cage_phase: float, contact_constant: float | None = None) -> RollingBearing:
    """One ball bearing (SI inputs; lengths in m, angles in rad).

    ``shaft_speed_over_mesh`` is the signed shaft speed over the reference mesh frequency (the cage
    turns at omega_c = (Omega/2)(1 - D_w cos(alpha0)/d_m), Eq. 14).
    """
    geom = BallBearingGeometry(n_balls=n_balls, ball_diameter=ball_diameter, pitch_diameter=pitch_diameter,
                               inner_conformity=inner_conformity, outer_conformity=outer_conformity,
                               contact_angle=contact_angle)
    k_n = contact_constant if contact_constant is not None else hertz_contact_constant(
        geom, youngs_modulus=youngs_modulus, poisson_ratio=poisson_ratio).K_n
    ratio = 0.0 if frozen_cage else cage_angular_velocity(shaft_speed_over_mesh, geom)
    return RollingBearing(name=name, node=node, contact_constant=float(k_n),
                          clearance=float(radial_offset_from_clearance(clearance, kind=clearance_kind)),
                          exponent=BALL_EXPONENT, n_elements=n_balls, cage_ratio=float(ratio),
                          cage_phase=float(cage_phase))


def build(bearings, topology, k_ref, length):
    """The family block (see :func:`herringbone.model.elements.rolling.build_block`)."""
    return build_block(FAMILY, bearings, topology, k_ref, length)


# the dynamic part of the contract: the radial rolling-element law of :mod:`.rolling`
from .rolling import force, jacobian, observe_dynamic  # noqa: E402

__all__ += ["force", "jacobian", "observe_dynamic"]
