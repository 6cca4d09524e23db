"""Figures of saved results drawn by a child process while the calling process goes on computing.

Drawing a figure (layout, rendering, PNG and SVG) is single-threaded Python work. At the end of the paper
study the 14 figures of the two frequency diagrams (about 14 s) would otherwise be drawn before the
primary-resonance sections (about 30 s, single-threaded too), one core idle all the while. A
:class:`FigureJob` draws them in a child process, ``python -m herringbone.studies.figure_job``, from the
results' netCDF files the study has already written: nothing but paths crosses the process boundary, and no
module of the calling program is imported again (a ``multiprocessing`` spawn would run the caller's
``__main__``). The figures are the same as those drawn in the calling process: the same plotting methods
on the dataset as :meth:`~herringbone.results.base.DatasetResult.from_netcdf` reads it back (as the study's
cache does), with the caller's changed matplotlib settings.

:meth:`FigureJob.finish` waits for the child. When the child could not start or failed (its error output is
logged as a warning), the figures are drawn in the calling process instead, so the result is the same
either way; the files are written atomically, so an interrupted child leaves no damaged figure.

A figure is named by a :data:`FigureSpec`: (file name without suffix, plotting method of the result, its
keyword arguments, caption).
"""

from __future__ import annotations

import logging
import os
import pickle
import subprocess
import sys
import tempfile
from pathlib import Path

__all__ = ["FigureJob", "FigureSpec", "draw", "main"]

log = logging.getLogger(__name__)

#: (name, method, kwargs, caption): the figure ``figures/NAME.png`` (and ``.svg``) of ``result.METHOD(**kwargs)``.
FigureSpec = tuple[str, str, dict, str]

#: The command that runs a job (a list: the interpreter and the module); tests replace it.
COMMAND = [sys.executable, "-m", "herringbone.studies.figure_job"]


def draw(out: str | Path, data: str | Path, specs: list[FigureSpec]) -> None:
    """Draw every figure of ``specs`` of the result saved in ``data`` into ``out/figures``."""
    from ..results.bifurcation import BifurcationResult
    from .output import Writer

    result = BifurcationResult.from_netcdf(data)
    w = Writer(Path(out))
    for name, method, kwargs, _ in specs:
        w.figure(getattr(result, method)(**kwargs), name)


def _changed_rc() -> dict:
    """The matplotlib settings this process has changed from the defaults (the child applies them too)."""
    import matplotlib

    out = {}
    for k, v in matplotlib.rcParams.items():
        try:
            if k != "backend" and v != matplotlib.rcParamsDefault[k]:
                out[k] = v
        except (KeyError, ValueError):
            pass
    return out


class FigureJob:
    """The figures of saved results, drawn by a child process (the module docstring).

    Parameters
    ----------
    out : Path
        The output folder (figures go to ``out/figures``).
    jobs : list of (data path, list of FigureSpec)
        Each result's netCDF file and its figures.
    """

    def __init__(self, out: str | Path, jobs: list[tuple[str | Path, list[FigureSpec]]]):
        self.out, self.jobs = Path(out), [(str(d), list(s)) for d, s in jobs]
        self._dir = tempfile.TemporaryDirectory(prefix="herringbone-figures-")
        task = Path(self._dir.name) / "task.pickle"
        with open(task, "wb") as f:
            pickle.dump({"out": str(self.out), "jobs": self.jobs, "rc": _changed_rc()}, f)
        self._err = open(Path(self._dir.name) / "stderr.txt", "w+b")
        env = {**os.environ, "MPLBACKEND": "Agg", "NUMBA_NUM_THREADS": "1"}
        try:
            self._proc = subprocess.Popen([*COMMAND, str(task)], stdin=subprocess.DEVNULL,
                                          stdout=subprocess.DEVNULL, stderr=self._err, env=env)
        except OSError as e:
            log.warning("the figure process could not start (%s); drawing the figures here", e)
            self._proc = None

    def finish(self) -> None:
        """Wait for the child; if it failed, draw the figures here."""
        try:
            code = self._proc.wait() if self._proc is not None else None
            if code != 0:
                if code is not None:
                    self._err.seek(0)
                    text = self._err.read().decode(errors="replace").strip()
                    log.warning("the figure process failed (exit %s); drawing its figures here. Its output:\n%s",
                                code, text[-4000:])
                for data, specs in self.jobs:
                    draw(self.out, data, specs)
        finally:
            self.close()

    def close(self) -> None:
        """Stop the child if it still runs (after an error or Ctrl-C) and remove the job's files."""
        if self._proc is not None and self._proc.poll() is None:
            self._proc.terminate()
            try:
                self._proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait()
        self._err.close()
        self._dir.cleanup()


def main(argv: list[str] | None = None) -> int:
    """The child: ``python -m herringbone.studies.figure_job TASK`` (a pickle written by :class:`FigureJob`)."""
    import matplotlib

    matplotlib.use("Agg")
    argv = sys.argv[1:] if argv is None else argv
    with open(argv[0], "rb") as f:
        task = pickle.load(f)
    with matplotlib.rc_context(task["rc"]):
        for data, specs in task["jobs"]:
            draw(task["out"], data, specs)
    return 0


if __name__ == "__main__":
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    sys.exit(main())
