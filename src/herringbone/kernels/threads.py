"""numba's thread count inside compiled code, without losing the on-disk cache.

The compiled kernels split their points into blocks by the current thread count. Calling
``numba.get_num_threads()`` from compiled code embeds a ctypes pointer, which disables caching;
:func:`num_threads` instead calls the threading layer's ``get_num_threads`` by symbol name, as
numba's own parfor code does. This relies on a numba internal (the symbol of the threading layer),
hence the upper bound on numba in pyproject.toml. Only used inside a ``parallel=True`` function,
whose loading launches the threading layer and registers the symbol.
"""

from __future__ import annotations

from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic

__all__ = ["num_threads"]


@intrinsic
def num_threads(typingctx):
    """The current numba thread count (an intp; mask with 0xFFFF for the count itself)."""

    def codegen(context, builder, signature, args):
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(cgutils.intp_t, []), "get_num_threads")
        return builder.call(fn, [])

    return types.intp(), codegen
