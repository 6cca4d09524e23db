"""The command line's console: standard output with write errors named, words never broken, progress.

* :data:`out` and :data:`err` are rich consoles that never break a message inside a word and are
  ``COLUMNS`` (else :data:`PLAIN_WIDTH`) wide off a terminal; writing to a full disk or a closed
  pipe raises :class:`~herringbone.errors.OutputError` naming the standard output.
* :func:`progress_bar`: a rich bar on a terminal, otherwise plain lines at most every
  :data:`PROGRESS_INTERVAL_S` seconds (:class:`PlainProgress`).
"""

from __future__ import annotations

import sys
import time

from rich.console import Console

from .errors import OutputError

__all__ = ["out", "err", "STDOUT", "PLAIN_WIDTH", "PROGRESS_INTERVAL_S", "PlainProgress", "progress_bar"]


class _Stdout:
    """The standard output as it is at the time of a write (so tests can capture it), with write errors named.

    An :class:`OSError` while writing (``> /dev/full``, a closed pipe) becomes an
    :class:`~herringbone.errors.OutputError` naming the standard output, instead of an internal error.
    """

    def __getattr__(self, name):
        return getattr(sys.stdout, name)

    def _guard(self, op, *args):
        try:
            return op(*args)
        except OSError as e:
            import errno
            import os

            if isinstance(e, BrokenPipeError):  # nobody reads any more: no second error when Python exits
                try:
                    os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
                except (OSError, ValueError, AttributeError):
                    pass
                reason = "the program reading it has closed it (broken pipe)"
            elif e.errno == errno.ENOSPC:
                reason = "no space left on the device it is redirected to"
            else:
                reason = e.strerror or str(e)
            raise OutputError("the standard output", reason) from None

    def write(self, text: str) -> int:
        return self._guard(sys.stdout.write, text)

    def flush(self) -> None:
        self._guard(sys.stdout.flush)


class _Console(Console):
    """A rich console that never breaks a message inside a word, and is wide enough off a terminal.

    Messages are printed with ``soft_wrap`` (no line breaks inserted: a terminal wraps them
    itself, a log keeps them whole). On a terminal the width is the terminal's; otherwise it is
    ``COLUMNS`` from the environment (read at each write) if set, else :data:`PLAIN_WIDTH`, so that
    tables written to a file or a pipe keep their columns instead of the 80 of rich's default.
    """

    @property
    def size(self):
        size = super().size
        if self.is_terminal:
            return size
        import os

        from rich.console import ConsoleDimensions

        columns = os.environ.get("COLUMNS", "")
        return ConsoleDimensions(int(columns) if columns.isdigit() and int(columns) > 0 else PLAIN_WIDTH, size.height)

    @size.setter
    def size(self, new_size):
        Console.size.fset(self, new_size)


#: Width of the console output when it is not a terminal and ``COLUMNS`` is not set (characters).
PLAIN_WIDTH = 120

STDOUT = _Stdout()
#: The standard output and error of the command line.
out = _Console(file=STDOUT, soft_wrap=True)
err = _Console(stderr=True, soft_wrap=True)

#: Least time between two plain progress lines when the standard error is not a terminal (s).
PROGRESS_INTERVAL_S = 10.0


def _clock() -> float:
    """The clock of the plain progress lines (s); a function so that tests can replace it."""
    return time.monotonic()


def _duration(seconds: float) -> str:
    """``seconds`` as ``"42 s"``, ``"3 min 05 s"`` or ``"2 h 07 min"``."""
    s = int(round(seconds))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


def _count(x: float) -> str:
    """A count as an integer ("1475200"), or with 4 significant digits if it is not one."""
    return f"{int(x)}" if float(x).is_integer() else f"{x:.4g}"


class PlainProgress:
    """Progress as plain lines on stderr, for a log file or a pipe, where a rich bar shows nothing useful.

    The same calls as :class:`rich.progress.Progress` (``add_task``, ``update``, a context manager).
    A line is written at most every :data:`PROGRESS_INTERVAL_S` seconds (none in the first
    interval, so a short run stays quiet), e.g. ``simulate: 40 % (120 of 300 periods), 12 s
    elapsed, 10 periods/s, about 18 s left``; if any was written, a last line says when it finished
    (``simulate: 100 % (300 of 300 periods) done in 30 s``).
    Extra fields of ``update`` (used by the rich columns) are ignored.
    """

    def __init__(self, label: str, unit: str = ""):
        self.label, self.unit = label, unit
        self.done, self.total = 0.0, None
        self.start = self.last = None
        self.lines = 0

    def __enter__(self):
        self.start = self.last = _clock()
        return self

    def __exit__(self, *exc):
        if self.lines and self.total and self.done >= self.total:
            err.print(f"{self.label}: {self._counts()} done in {_duration(_clock() - self.start)}",
                      markup=False, highlight=False)
        return False

    def add_task(self, description: str = "", total=None, **fields) -> int:
        self.total = total
        return 0

    def update(self, task_id: int = 0, *, completed=None, total=None, **fields) -> None:
        if total is not None:
            self.total = total
        if completed is not None:
            self.done = completed
        now = _clock()
        if self.start is None:
            self.start = self.last = now
        finished = bool(self.total) and self.done >= self.total  # said once, by the last line
        if now - self.last >= PROGRESS_INTERVAL_S and not finished:
            self.last = now
            self.lines += 1
            err.print(self._line(now - self.start), markup=False, highlight=False)

    def _counts(self) -> str:
        unit = f" {self.unit}" if self.unit else ""
        if not self.total:
            return f"{_count(self.done)}{unit}"
        return f"{100 * self.done / self.total:.0f} % ({_count(self.done)} of {_count(self.total)}{unit})"

    def _line(self, elapsed: float) -> str:
        parts = [f"{self.label}: {self._counts()}", f"{_duration(elapsed)} elapsed"]
        if self.done > 0 and elapsed > 0:
            rate = self.done / elapsed
            parts.append(f"{rate:.3g} {self.unit or 'done'}/s")
            if self.total and self.total > self.done:
                parts.append(f"about {_duration((self.total - self.done) / rate)} left")
        return ", ".join(parts)


def progress_bar(label: str, unit: str = "", columns: tuple | None = None):
    """Progress on stderr: a rich bar on a terminal, otherwise plain lines at most every 10 s.

    Parameters
    ----------
    label : str
        What is running, e.g. ``"simulate"``.
    unit : str
        What the counts count, e.g. ``"periods"`` (only in the plain lines).
    columns : tuple of rich progress columns, optional
        The bar's columns on a terminal (default: label, bar, percentage, elapsed and remaining time).
    """
    if not err.is_terminal:
        return PlainProgress(label, unit)
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    columns = columns or (TextColumn(f"[bold]{label}[/]"), BarColumn(), TextColumn("{task.percentage:>5.1f} %"),
                          TimeElapsedColumn(), TimeRemainingColumn())
    return Progress(*columns, console=err, transient=True)
