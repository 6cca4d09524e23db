"""Element families of a gear train (see :mod:`herringbone.model.elements.base` for the contract).

:data:`FAMILIES` maps a family name to its module; the statics, modes and kernels loop over it,
so a new family is registered here and nowhere else.
"""

from __future__ import annotations

from . import ball_bearing, carrier_frame, helical_mesh, journal_bearing, planet_bearing, planet_rolling, roller_bearing

__all__ = ["FAMILIES"]

#: Family name -> module with static_force, static_tangent, with_clearance_scale, observe.
FAMILIES = {
    helical_mesh.FAMILY: helical_mesh,
    ball_bearing.FAMILY: ball_bearing,
    roller_bearing.FAMILY: roller_bearing,
    journal_bearing.FAMILY: journal_bearing,
    planet_bearing.FAMILY: planet_bearing,
    planet_rolling.FAMILY: planet_rolling,
    carrier_frame.FAMILY: carrier_frame,
}
