"""Figures drawn in a worker process (herringbone.studies.output.Writer(background=True)).

The reference for every check is the same figure drawn in this process by the same Writer without the
worker: the PNGs must have identical pixels (matplotlib's own reader), and the files must be there after
the ``with`` block, also when the figure cannot be pickled or the worker dies.
"""

from __future__ import annotations

import os
import signal
import time
import xml.etree.ElementTree as ET
from functools import partial

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.image import imread  # noqa: E402
from matplotlib.ticker import FuncFormatter  # noqa: E402

from herringbone.errors import OutputError  # noqa: E402
from herringbone.plotting.response import _over, _times  # noqa: E402
from herringbone.studies.output import Writer  # noqa: E402


def _figure():
    fig, ax = plt.subplots(1, 2, figsize=(6, 3), constrained_layout=True)
    x = np.linspace(0.0, 4.0, 400)
    ax[0].plot(x, np.sin(3 * x), lw=0.8, label="sin 3x")
    ax[0].legend()
    ax[0].set_title("Poincaré and a line")
    top = ax[0].secondary_xaxis("top", functions=(partial(_over, scale=2.0), partial(_times, scale=2.0)))
    top.set_xlabel("order")
    ax[1].pcolormesh(np.arange(30.0), np.arange(20.0), np.outer(np.arange(19.0), np.arange(29.0)), rasterized=True)
    fig.suptitle("a figure with constrained layout")
    return fig


def test_the_workers_figure_has_the_same_pixels(tmp_path):
    Writer(tmp_path / "here").figure(_figure(), "f")
    with Writer(tmp_path / "there", background=True) as w:
        assert w.figure(_figure(), "f") == "figures/f.png"
    a, b = (imread(tmp_path / d / "figures" / "f.png") for d in ("here", "there"))
    assert a.shape == b.shape and np.array_equal(a, b)
    assert ET.parse(tmp_path / "there" / "figures" / "f.svg").getroot().tag.endswith("svg")
    assert w.figures == [tmp_path / "there" / "figures" / "f.png"]


def test_a_figure_that_cannot_be_pickled_is_drawn_here(tmp_path):
    fig = _figure()
    fig.axes[0].xaxis.set_major_formatter(FuncFormatter(lambda v, pos: f"{v:.1f}"))  # a lambda: not picklable
    with Writer(tmp_path, background=True) as w:
        w.figure(fig, "lam")
        assert w._pending == []  # nothing went to the worker
    assert (tmp_path / "figures" / "lam.png").stat().st_size > 0 and (tmp_path / "figures" / "lam.svg").exists()


def test_a_file_the_worker_cannot_write_is_an_output_error_naming_it(tmp_path):
    (tmp_path / "figures").write_text("a file where the folder should be")
    with pytest.raises(OutputError) as e:
        with Writer(tmp_path, background=True) as w:
            w.figure(_figure(), "f")
    assert e.value.path == str(tmp_path / "figures" / "f.png")


def test_the_figures_of_a_dead_worker_are_drawn_here(tmp_path):
    with Writer(tmp_path, background=True) as w:
        w.figure(_figure(), "first")
        w._collect()
        (pid,) = list(w._pool._processes)  # the one worker process (a private attribute of concurrent.futures)
        os.kill(pid, signal.SIGKILL)
        deadline = time.monotonic() + 30
        while w._pool._processes.get(pid) is not None and w._pool._processes[pid].is_alive():
            assert time.monotonic() < deadline
            time.sleep(0.05)
        w.figure(_figure(), "second")
    for name in ("first", "second"):
        assert (tmp_path / "figures" / f"{name}.png").stat().st_size > 0
    ref = tmp_path / "ref"
    Writer(ref).figure(_figure(), "second")
    assert np.array_equal(imread(tmp_path / "figures" / "second.png"), imread(ref / "figures" / "second.png"))


def test_at_most_max_pending_figures_wait_for_the_worker(tmp_path):
    from herringbone.studies.output import MAX_PENDING

    with Writer(tmp_path, background=True) as w:
        for k in range(MAX_PENDING + 3):
            w.figure(_figure(), f"f{k}")
            assert len(w._pending) <= MAX_PENDING  # the pickles of a burst do not pile up
    assert sorted(p.name for p in (tmp_path / "figures").glob("*.png")) == [f"f{k}.png" for k in range(MAX_PENDING + 3)]
    assert w._pending == []
