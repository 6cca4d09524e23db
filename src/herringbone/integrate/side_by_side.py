"""Independent computations side by side in threads of this process, each on one numba thread.

Two sweeps of the paper train, 128 points a kernel call each, ran faster side by side on the two cores
(one numba thread each, in two threads of one process) than one after the other on both cores: 46.5-50.6 s
against 63.8-66.3 s for the study's two frequency diagrams, the same bits (2026-12-24). On one thread a call
keeps its 128 points in one block of the kernel instead of two of 64 (a block of 64 costs about 1.3 times as
much per point-step, benchmarks/README.md), and neither core waits for the other at the end of a call. The
train kernels release the GIL (``nogil``); what runs in Python between the calls takes turns. The memory of
the computations adds up: two frequency diagrams side by side peak at about 500 MiB against about 420 MiB for
one (version 0.7.3); the paper study computes its two that way (docs/analysis.md).

Ctrl-C: the sweep in the calling thread stops at its next block
(:class:`~herringbone.integrate.fixed_step.DeferredInterrupt`), and so do the sweeps in the other threads, which
watch the same request; each returns what it finished, as one sweep alone does. An exception in one computation
stops the others the same way and is raised. Not nested; netCDF/HDF5 files are read and written by the caller
(HDF5 is not thread-safe: a study that wrote its cache from two threads crashed).
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

import numba

__all__ = ["side_by_side", "stop_requested", "request_stop"]

T = TypeVar("T")

_ACTIVE = threading.Event()  # a side_by_side is running
_STOP = threading.Event()  # and its computations were asked to stop


def stop_requested() -> bool:
    """Whether the computations of a running :func:`side_by_side` were asked to stop (Ctrl-C, or an error in one)."""
    return _STOP.is_set()


def request_stop() -> None:
    """Ask the computations of a running :func:`side_by_side` to stop at their next block (nothing otherwise)."""
    if _ACTIVE.is_set():
        _STOP.set()


def side_by_side(calls: Sequence[Callable[[], T]]) -> list[T]:
    """The results of ``calls`` (no arguments each), computed concurrently, in their order.

    The first runs in the calling thread, the others in worker threads (at most one per numba thread besides
    the caller's); every one with numba's thread count set to 1 (the count is per thread; the caller's is
    restored). With one call, or one numba thread, they run one after the other.
    """
    n = numba.get_num_threads()
    if len(calls) < 2 or n < 2:
        return [c() for c in calls]

    def one(call):
        numba.set_num_threads(1)
        return call()

    _STOP.clear()
    _ACTIVE.set()
    try:
        with ThreadPoolExecutor(min(len(calls) - 1, n - 1), thread_name_prefix="herringbone-side") as pool:
            futures = [pool.submit(one, c) for c in calls[1:]]
            try:
                numba.set_num_threads(1)
                try:
                    first = calls[0]()
                finally:
                    numba.set_num_threads(n)
                return [first] + [f.result() for f in futures]
            except BaseException:
                _STOP.set()  # the other computations stop at their next block; the pool waits for them
                raise
    finally:
        _ACTIVE.clear()
        _STOP.clear()
