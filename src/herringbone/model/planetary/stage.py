"""The record of one planetary stage (re-exported from :mod:`herringbone.config.planetary`).

The record is configuration (validated input, SI, ranges in the fields): it lives in the
configuration layer, so that a train's ``[[planetary]]`` section (:mod:`herringbone.config.train`)
validates with the same record without the configuration importing the model. This module keeps
the model-side name of it.
"""

from ...config.planetary import (CENTRAL, FREE, GROUNDED, CentralMember, PlanetaryStage, PlanetSet,  # noqa: F401
                                 StageMeshes, Support, ToothNumbers, parse_stage)

__all__ = ["Support", "CentralMember", "PlanetSet", "StageMeshes", "ToothNumbers", "PlanetaryStage",
           "parse_stage", "CENTRAL", "FREE", "GROUNDED"]
