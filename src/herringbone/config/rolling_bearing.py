"""The fields of a rolling-element bearing as a user gives it (geometry, contact, clearance, damping).

The same fields, ranges and defaults as :class:`~herringbone.config.train.BallBearingSpec` and
:class:`~herringbone.config.train.RollerBearingSpec` (without their ``name`` and ``station``, which a
bearing placed by its context does not need): the planet bearings of a planetary stage
(``[planetary.planets] bearing = { kind = "ball", ... }``, :mod:`herringbone.config.planetary`) use
them. This module imports nothing of the configuration so that both :mod:`~herringbone.config.train`
and :mod:`~herringbone.config.planetary` (which the former imports) can build on it;
``tests/planetary/test_planet_rolling_config.py`` checks that the fields equal those of the two
station bearings field by field.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["BallBearingFields", "RollerBearingFields"]


class _Spec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)


class BallBearingFields(_Spec):
    """A deep-groove ball bearing: Hertz point contact (exponent 3/2), radial clearance, cage."""

    n_balls: int = Field(16, ge=3, le=100)
    ball_diameter_mm: float = Field(gt=0.0)
    pitch_diameter_mm: float = Field(gt=0.0)
    inner_conformity: float = Field(0.515, gt=0.5, le=0.6)
    outer_conformity: float = Field(0.525, gt=0.5, le=0.6)
    contact_angle_deg: float = Field(0.0, ge=0.0, lt=45.0)
    clearance_um: float = Field(30.0, ge=0.0, le=1000.0)
    clearance_kind: Literal["radial", "diametral"] = "radial"
    contact_constant_N_per_m1p5: float | None = Field(None, ge=1e6, le=1e13)
    damping_ratio: float = Field(0.0, ge=0.0, le=5.0, description="grounded damping c = 2 xi m_station omega_n")


class RollerBearingFields(_Spec):
    """A cylindrical roller bearing: line contact (exponent 10/9), radial clearance, cage."""

    n_rollers: int = Field(ge=3, le=200)
    roller_diameter_mm: float = Field(gt=0.0)
    pitch_diameter_mm: float = Field(gt=0.0)
    effective_length_mm: float = Field(gt=0.0)
    clearance_um: float = Field(0.0, ge=0.0, le=1000.0)
    clearance_kind: Literal["radial", "diametral"] = "radial"
    contact_constant_N_per_m10_9: float | None = Field(None, ge=1e6, le=1e13)
    damping_ratio: float = Field(0.0, ge=0.0, le=5.0, description="grounded damping c = 2 xi m_station omega_n")
