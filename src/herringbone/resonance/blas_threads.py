"""One BLAS thread for the small dense linear algebra of harmonic balance and continuation.

The matrices of a continuation step are small (456 unknowns for the 24-DOF train with 9
harmonics: an LU is 1.5-2 ms on one core), and NumPy and SciPy each load their own OpenBLAS with
its own thread pool. On the shared 2-core machine under load, with numba's worker threads next
to them, the pools wait for each other: the LU of the continuation took 20-110 ms instead of 2 ms
and the train branch of ``benchmarks/bench_resonance.py`` 35 s instead of 6 s.
:func:`single_blas_thread` sets every loaded OpenBLAS to one thread for the enclosed code and
restores the previous counts afterwards (also on an exception), through OpenBLAS's own
``*_set_num_threads`` functions found in the libraries the process has loaded (Linux:
``/proc/self/maps``). Where none is found (another BLAS, another platform) it does nothing.
"""

from __future__ import annotations

import ctypes
from contextlib import contextmanager

__all__ = ["single_blas_thread", "openblas_controls"]

#: (getter, setter) symbol names of OpenBLAS builds: plain, 64-bit integer, and the scipy-openblas wheels'.
_SYMBOLS = (("openblas_get_num_threads", "openblas_set_num_threads"),
            ("openblas_get_num_threads64_", "openblas_set_num_threads64_"),
            ("scipy_openblas_get_num_threads", "scipy_openblas_set_num_threads"),
            ("scipy_openblas_get_num_threads64_", "scipy_openblas_set_num_threads64_"))
_controls: list | None = None


def openblas_controls() -> list:
    """(get, set) ctypes functions of every OpenBLAS loaded in this process (NumPy's and SciPy's are
    loaded first); empty if none is found."""
    global _controls
    if _controls is not None:
        return _controls
    import numpy  # noqa: F401  (load both libraries before looking)
    import scipy.linalg  # noqa: F401

    found = []
    try:
        with open("/proc/self/maps") as fh:
            paths = sorted({line.split()[-1] for line in fh if "openblas" in line.lower() and "/" in line})
    except OSError:
        paths = []
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for get_name, set_name in _SYMBOLS:
            get, put = getattr(lib, get_name, None), getattr(lib, set_name, None)
            if get is not None and put is not None:
                get.restype, get.argtypes = ctypes.c_int, []
                put.restype, put.argtypes = None, [ctypes.c_int]
                found.append((get, put))
                break
    _controls = found
    return found


@contextmanager
def single_blas_thread():
    """Run the enclosed code with every loaded OpenBLAS on one thread, then restore the counts."""
    controls = openblas_controls()
    before = [get() for get, _ in controls]
    for _, put in controls:
        put(1)
    try:
        yield
    finally:
        for (_, put), n in zip(controls, before):
            put(n)
