"""Where a study's figures and data go: ``OUT/figures/NAME.{png,svg}`` and ``OUT/data/NAME.nc``.

Every file is written to a temporary name and renamed into place (:mod:`herringbone.io.atomic`).

Drawing a figure (layout, rendering, PNG encoding, SVG) is single-threaded Python work: about 23 s of
the paper study's 129 s on 2 cores (48 figures, 2026-12-24). A :class:`Writer` used as a context manager
with ``background=True`` hands each figure, pickled, to one worker process that draws and saves it while
the study goes on computing; leaving the ``with`` block waits for every figure and raises the first
error. A figure that cannot be pickled is drawn in the calling process, and so are the figures of a
worker that died. Either way the files are the same pixels. The worker is started with ``spawn`` (a fork
of a process running numba's threads is not safe), which imports the ``__main__`` module of the calling
program again: a script that uses it needs the ``if __name__ == "__main__":`` guard (the ``herringbone``
command has it; :func:`herringbone.studies.paper.run_paper_study` uses it only when asked).
"""

from __future__ import annotations

import gc
import logging
import pickle
from concurrent.futures import Future
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import OutputError
from ..io.atomic import save_figure, write_netcdf

__all__ = ["Writer", "render"]

log = logging.getLogger(__name__)

#: Figures handed to the worker and not yet drawn, at most: the study waits for the worker beyond that, so
#: that a burst of figures does not pile up their pickles in memory (about 16 MiB each for the largest).
MAX_PENDING = 2


def render(fig, png: Path) -> None:
    """Save ``fig`` as ``png`` (200 dpi) and as the SVG beside it, atomically, and close it."""
    import matplotlib.pyplot as plt

    try:
        save_figure(fig, png, dpi=200)
        fig.set_layout_engine("none")  # the layout computed for the PNG serves the SVG (figure fractions)
        save_figure(fig, png.with_suffix(".svg"))
    finally:
        plt.close(fig)


def _render_pickled(blob: bytes, png: str, rc: dict):
    """In the worker: draw a pickled figure; an OutputError comes back as its (path, reason)."""
    import matplotlib

    try:
        with matplotlib.rc_context(rc):
            render(pickle.loads(blob), Path(png))
    except OutputError as e:  # its two-argument constructor does not survive pickling
        return (e.path, e.reason)
    finally:
        del blob
        gc.collect()  # a closed figure is a web of reference cycles: free it before the next one arrives
        _trim()
    return None


def _trim() -> None:
    """Give the freed heap back to the system (glibc's malloc_trim; nothing elsewhere)."""
    import ctypes
    import ctypes.util

    try:
        ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):
        pass


def _worker_init() -> None:
    import signal

    import matplotlib

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the study's to handle; the pool is shut down
    matplotlib.use("Agg")


def _changed_rc() -> dict:
    """The matplotlib settings this process has changed from the defaults (the worker applies them too)."""
    import matplotlib

    out = {}
    for k, v in matplotlib.rcParams.items():
        try:
            if v != matplotlib.rcParamsDefault[k]:
                out[k] = v
        except (KeyError, ValueError):
            pass
    return out


@dataclass
class Writer:
    """Saves figures (PNG shown in the report, SVG linked) and data, returning report-relative paths.

    ``background``: draw figures in a worker process (the module docstring), when used as a context manager.
    """

    out: Path
    figures: list = field(default_factory=list)
    background: bool = False
    _pool: object = field(default=None, repr=False)
    _pending: list = field(default_factory=list, repr=False)

    def __enter__(self) -> "Writer":
        if self.background:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            self._pool = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"),
                                             initializer=_worker_init)
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        pool, self._pool = self._pool, None
        if pool is None:
            return
        if exc_type is not None:  # the study failed or was interrupted: nothing more to draw
            pool.shutdown(wait=True, cancel_futures=True)
            self._pending.clear()
            return
        try:
            self._collect()
        finally:
            pool.shutdown(wait=True)

    def figure(self, fig, name: str) -> str:
        png = self.out / "figures" / f"{name}.png"
        blob = None
        if self._pool is not None:
            try:
                blob = pickle.dumps(fig)
            except Exception as err:  # noqa: BLE001 - e.g. a lambda in a formatter: drawn here instead
                log.debug("figure %s cannot be pickled (%s); drawn in this process", name, err)
        if blob is None:
            render(fig, png)
        else:
            import matplotlib.pyplot as plt

            from concurrent.futures.process import BrokenProcessPool

            plt.close(fig)
            try:
                fut = self._pool.submit(_render_pickled, blob, str(png), _changed_rc())
            except BrokenProcessPool:
                log.warning("the figure worker died; drawing %s in this process", png.name)
                render(pickle.loads(blob), png)
            else:
                self._pending.append((png, blob, fut))
                self._collect(keep=MAX_PENDING)
        self.figures.append(png)
        return f"figures/{name}.png"

    def _collect(self, keep: int = 0) -> None:
        """Take the worker's finished figures, waiting (oldest first) until at most ``keep`` are still pending;
        a dead worker's figures are drawn here."""
        from concurrent.futures.process import BrokenProcessPool

        while self._pending and (len(self._pending) > keep or self._pending[0][2].done()):  # one worker: in order
            png, blob, fut = self._pending.pop(0)
            try:
                failed = fut.result()
            except BrokenProcessPool:
                log.warning("the figure worker died; drawing %s in this process", png.name)
                render(pickle.loads(blob), png)
                continue
            if failed is not None:
                raise OutputError(*failed)

    def data(self, result, name: str) -> str:
        """A Results object with ``to_netcdf``."""
        path = self.out / "data" / f"{name}.nc"
        result.to_netcdf(path)
        return f"data/{name}.nc"

    def data_ds(self, ds, name: str) -> str:
        """An xarray Dataset (attributes that netCDF cannot hold are written as text)."""
        import json

        path = self.out / "data" / f"{name}.nc"
        ds = ds.copy()
        for k, v in list(ds.attrs.items()):
            if not isinstance(v, (str, int, float)):
                ds.attrs[k] = json.dumps(v, default=str)
        write_netcdf(ds, path)
        return f"data/{name}.nc"
