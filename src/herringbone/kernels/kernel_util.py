"""Helpers shared by the per-family kernel functions and the generated train kernel.

Plain numba functions and constants only (see :mod:`herringbone.kernels.codegen`).
"""

from __future__ import annotations

from numba import njit

__all__ = ["FASTMATH", "cols"]

#: Fast-math flags of every generated-kernel function: no FMA contraction ("contract") and no
#: reassociation ("reassoc"), so a point's arithmetic is the same IEEE operations in any block.
FASTMATH = {"nsz", "arcp", "afn"}


@njit(cache=True)
def cols(a, p0, nb):
    """A contiguous COPY of columns p0..p0+nb-1 of the trailing axis (never a view: callers rescale it)."""
    return a[..., p0:p0 + nb].copy()
