"""Kernel side of the roller bearing family: the rolling-element law of
:mod:`herringbone.model.elements.rolling_kernel`.
"""

from __future__ import annotations

from .rolling_kernel import FIELDS, accumulate, block_local, fill, levels, n_rates, pack, rates

__all__ = ["FIELDS", "pack", "block_local", "n_rates", "rates", "levels", "fill", "accumulate"]
