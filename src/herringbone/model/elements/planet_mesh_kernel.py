"""Kernel side of the planetary line elements: the helical mesh family's packer and compiled functions.

A planetary stage's meshes and planet bearings (:mod:`.planet_mesh`) have the arithmetic of a helix
(delta = G q over eight DOFs, the dead zone, the stiffness series, the sinusoidal error), so their
block is packed and integrated by the functions of :mod:`.helical_mesh_kernel`, re-exported here
under the family kernel contract of :mod:`herringbone.kernels.codegen`.
"""

from .helical_mesh_kernel import (FIELDS, accumulate, block_local, fill, levels, n_rates, pack,  # noqa: F401
                                  rates)

__all__ = ["FIELDS", "pack", "block_local", "n_rates", "rates", "levels", "fill", "accumulate"]
