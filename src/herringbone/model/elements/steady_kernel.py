"""The time-level functions of the kernel contract (:mod:`herringbone.kernels.codegen`) for a family without
time-dependent terms: no phase angles, empty levels, nothing to fill. Re-exported by such families' kernels
(journal bearings, the carrier frame)."""

from __future__ import annotations

import numpy as np
from numba import njit

from ...kernels.kernel_util import FASTMATH

__all__ = ["n_rates", "rates", "levels", "fill"]


@njit(cache=True)
def n_rates(local):
    return 0


@njit(cache=True)
def rates(local, w, o, r0):
    return


@njit(cache=True)
def levels(nlev, nb, local):
    return (np.empty((nlev, 0)),)


@njit(inline="always", cache=True, fastmath=FASTMATH)
def fill(nb, lv, cc, cs, r0, local, lev):
    return
