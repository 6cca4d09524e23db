"""side_by_side: computations in threads of one process, one numba thread each. Source of truth: the same
computations one after the other (results equal to the last bit), and the thread-local numba thread count."""

from __future__ import annotations

import threading
import time

import numba
import numpy as np
import pytest
import xarray as xr

from herringbone.config.run import load_run
from herringbone.integrate.fixed_step import DeferredInterrupt
from herringbone.integrate.side_by_side import request_stop, side_by_side, stop_requested
from herringbone.results.bifurcation import bifurcation

pytestmark = pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs two numba threads")


def test_results_in_order_each_on_one_numba_thread_and_the_count_restored():
    before = numba.get_num_threads()
    seen = []

    def call(k):
        def f():
            seen.append((k, numba.get_num_threads(), threading.current_thread() is threading.main_thread()))
            return k * k
        return f

    assert side_by_side([call(k) for k in range(3)]) == [0, 1, 4]
    assert numba.get_num_threads() == before
    assert sorted(s[:2] for s in seen) == [(0, 1), (1, 1), (2, 1)]
    assert [s[2] for s in seen if s[0] == 0] == [True]  # the first runs in the calling thread


def test_an_error_stops_the_others_and_is_raised():
    stopped = []

    def waits():  # a sweep's loop: it ends at the next block once a stop is requested
        with DeferredInterrupt() as sigint:
            t0 = time.monotonic()
            while not sigint.requested and time.monotonic() - t0 < 30.0:
                time.sleep(0.01)
            stopped.append(sigint.requested)

    def fails():
        time.sleep(0.1)
        raise ValueError("bad point")

    with pytest.raises(ValueError, match="bad point"):
        side_by_side([fails, waits])
    assert stopped == [True]
    assert not stop_requested()
    request_stop()  # outside side_by_side nothing is asked to stop
    assert not stop_requested() and not DeferredInterrupt().requested


def test_two_sweeps_side_by_side_equal_the_sweeps_alone():
    kw = dict(directions=("up", "down"), steps_per_period=64, transient_periods=12, recorded_periods=6, lanes=3)
    runs = [(load_run("paper", {"bearings.cage": "frozen"}), np.linspace(0.8, 1.6, 6)),
            (load_run("paper"), np.linspace(1.0, 2.0, 5))]
    together = side_by_side([lambda c=c, v=v: bifurcation(c, "frequency", v, **kw) for c, v in runs])
    for (c, v), got in zip(runs, together):
        xr.testing.assert_identical(got.dataset, bifurcation(c, "frequency", v, **kw).dataset)
