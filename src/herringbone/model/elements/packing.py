"""Helpers of the family packers: per-point arrays stacked over points, shared arrays checked equal.

A packer (the ``pack`` function of a family's kernel module, see :mod:`herringbone.kernels.codegen`)
turns the family's :class:`~herringbone.model.elements.base.FamilyBlock` of every point of a batch
into the tuple of plain arrays its kernel functions read: per-point arrays get a trailing points
axis, shared arrays must be equal for every point.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

__all__ = ["stack", "same"]


def stack(arrays: Sequence[np.ndarray], dtype=float) -> np.ndarray:
    """The arrays of every point stacked on a new trailing axis, C-contiguous: shape (..., P)."""
    return np.ascontiguousarray(np.stack([np.asarray(a, dtype=dtype) for a in arrays], axis=-1))


def same(items: Sequence, what: str, get: Callable, dtype=None) -> np.ndarray:
    """``get(items[0])`` after checking that every item gives an equal array (C-contiguous).

    Raises
    ------
    ValueError
        Naming the first point that differs and ``what``.
    """
    first = get(items[0])
    ref = np.asarray(first)
    for k, s in enumerate(items[1:], start=1):
        value = get(s)
        if value is not first and not np.array_equal(np.asarray(value), ref):  # points of one spec share the object
            raise ValueError(f"point {k} differs from point 0 in '{what}', which all points of a batch must share; "
                             "integrate such points in separate batches")
    return np.array(ref, dtype=dtype, order="C")
