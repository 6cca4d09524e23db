"""Kernel side of the planet bearings: the helical mesh family's packer and compiled functions.

A planet bearing (:mod:`.planet_bearing`) is a line element with the arithmetic of a helix (delta = G q
over eight DOFs; no backlash, stiffness series or error), so its block is packed and integrated by the
functions of :mod:`.helical_mesh_kernel`, re-exported here under the family kernel contract of
:mod:`herringbone.kernels.codegen`.
"""

from .helical_mesh_kernel import (FIELDS, accumulate, block_local, fill, levels, n_rates, pack,  # noqa: F401
                                  rates)

__all__ = ["FIELDS", "pack", "block_local", "n_rates", "rates", "levels", "fill", "accumulate"]
