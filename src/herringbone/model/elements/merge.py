"""One block of a family from two: the elements of ``a`` then those of ``b``.

Used where two builders make elements of one family for one train (the helices of parallel-axis
meshes and the meshes of a planetary stage, both ``helical_mesh``). Per-point and shared arrays are
concatenated along the element axis; a trailing axis of different widths (Fourier orders of
``kap_a``/``kap_b``, TE-curve harmonics of ``te_a``/``te_b``) is padded with zeros, which add nothing
to a series; an array only one block has is filled for the other's elements with 0 (float), False
(bool) or -1 (integer: "no such kind"). Each element keeps its own DOF row, so its slots stay distinct.
"""

from __future__ import annotations

import numpy as np

from .base import FamilyBlock

__all__ = ["merge_blocks"]


def _fill(like: np.ndarray, n: int) -> np.ndarray:
    value = -1 if like.dtype.kind in "iu" else (False if like.dtype.kind == "b" else 0.0)
    return np.full((n,) + like.shape[1:], value, dtype=like.dtype)


def _cat(x: np.ndarray | None, y: np.ndarray | None, nx: int, ny: int) -> np.ndarray:
    x = _fill(y, nx) if x is None else np.asarray(x)
    y = _fill(x, ny) if y is None else np.asarray(y)
    if x.ndim != y.ndim:
        raise ValueError(f"arrays of {x.ndim} and {y.ndim} dimensions cannot be merged")
    width = tuple(max(a, b) for a, b in zip(x.shape[1:], y.shape[1:]))

    def pad(a):
        return np.pad(a, [(0, 0)] + [(0, w - s) for w, s in zip(width, a.shape[1:])])

    return np.concatenate([pad(x), pad(y)]).astype(np.result_type(x, y))


def merge_blocks(a: FamilyBlock, b: FamilyBlock) -> FamilyBlock:
    """The block of ``a``'s elements followed by ``b``'s (one family; DOF rows of equal width)."""
    if a.family != b.family or a.dof.shape[1] != b.dof.shape[1]:
        raise ValueError(f"blocks of '{a.family}' ({a.dof.shape[1]} DOFs per element) and '{b.family}' "
                         f"({b.dof.shape[1]}) cannot be merged")
    na, nb = len(a), len(b)
    return FamilyBlock(
        family=a.family, names=a.names + b.names, dof=np.concatenate([a.dof, b.dof]).astype(np.int64),
        per_point={k: _cat(a.per_point.get(k), b.per_point.get(k), na, nb) for k in {**a.per_point, **b.per_point}},
        shared={k: _cat(a.shared.get(k), b.shared.get(k), na, nb) for k in {**a.shared, **b.shared}})
