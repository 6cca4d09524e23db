"""First-use polish of the command line (issue 12): ``--version``, plain progress off a terminal, no mid-word wraps."""

from __future__ import annotations

import importlib.metadata
import re

import pytest

import herringbone
from typer.testing import CliRunner

from herringbone import cli, console
from herringbone.cli import app

runner = CliRunner()


class _FakeClock:
    """A clock that advances ``step`` seconds at every reading (so a short run looks like a long one)."""

    def __init__(self, step: float):
        self.t, self.step, self.reads = 0.0, step, 0

    def __call__(self) -> float:
        self.t += self.step
        self.reads += 1
        return self.t


def test_version_prints_the_installed_package_version():
    """Source: the installed distribution's metadata (importlib.metadata), not the module attribute alone."""
    r = runner.invoke(app, ["--version"])
    assert r.exit_code == 0, r.output
    assert r.output == f"herringbone {importlib.metadata.version('herringbone')}\n"
    assert importlib.metadata.version("herringbone") == herringbone.__version__


def test_plain_progress_writes_a_line_every_interval_and_a_last_one(monkeypatch, capsys):
    """300 updates 0.5 s apart (150 s): by hand, a line at 10, 20, ..., 140 s (14; the one at 150 s is the
    finish, said once by the last line) plus the last line -> 15 lines.

    The clock is read once at the start and once per update, so update k is at t = 0.5 (k + 1) s after the start
    at t = 0.5 s, and once more at the end; the line at 10 s elapsed falls on update 19 (completed 20 of 300 -> 7 %, 2 periods/s, 140 s left).
    """
    monkeypatch.setattr(console, "_clock", _FakeClock(0.5))
    with console.PlainProgress("simulate", "periods") as bar:
        task = bar.add_task("simulate", total=None)
        for k in range(300):
            bar.update(task, completed=k + 1, total=300)
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 14 + 1, lines
    assert lines[0] == "simulate: 7 % (20 of 300 periods), 10 s elapsed, 2 periods/s, about 2 min 20 s left"
    assert lines[-1] == "simulate: 100 % (300 of 300 periods) done in 2 min 30 s"


def test_plain_progress_is_quiet_for_a_short_run(monkeypatch, capsys):
    """Under one interval (100 updates 0.05 s apart = 5 s < 10 s): no line at all, not even the last one."""
    monkeypatch.setattr(console, "_clock", _FakeClock(0.05))
    with console.PlainProgress("map", "points") as bar:
        task = bar.add_task("map", total=100, rate="")
        for k in range(100):
            bar.update(task, completed=k + 1, rate="3 points/s")
    assert capsys.readouterr().err == ""


def test_simulate_off_a_terminal_prints_plain_progress_lines_without_flooding(tmp_path, monkeypatch):
    """CliRunner's stderr is not a terminal: plain lines (clock 30 s per reading), at most one per 10 s of clock."""
    clock = _FakeClock(30.0)
    monkeypatch.setattr(console, "_clock", clock)
    r = runner.invoke(app, ["simulate", "paper", "-o", str(tmp_path / "o"), "--transient", "20", "--periods", "10"])
    assert r.exit_code == 0, r.output
    lines = [ln for ln in r.output.splitlines() if ln.startswith("simulate: ")]
    assert lines, (clock.reads, r.output)
    assert len(lines) <= clock.t / console.PROGRESS_INTERVAL_S + 1, (clock.reads, lines)
    assert all(re.fullmatch(r"simulate: \d+ % \(\d+ of 30 periods\).*", ln) for ln in lines), lines
    assert "\x1b[" not in r.output and "━" not in r.output  # no rich bar, no control codes in a log


def test_a_long_message_is_not_broken_inside_a_word(capsys, monkeypatch):
    """A 300-character message on a non-terminal stdout comes out as one line (rich broke it at 80 columns)."""
    monkeypatch.delenv("COLUMNS", raising=False)
    message = " ".join(f"mesh force mean 2080 N, rms dynamic 2002 N ({k})" for k in range(8))
    assert len(message) > 300
    console.out.print(message)
    assert capsys.readouterr().out == message + "\n"


def test_console_width_off_a_terminal(monkeypatch):
    """Off a terminal the width is COLUMNS when set (read at each write), else 120 characters."""
    monkeypatch.delenv("COLUMNS", raising=False)
    assert not console.out.is_terminal
    assert console.out.width == 120 and console.err.width == 120
    monkeypatch.setenv("COLUMNS", "200")
    assert console.out.width == 200


def test_a_table_wider_than_80_columns_keeps_its_rows(capsys, monkeypatch):
    """A 3-column table of 100 characters: each row stays on one line (header, 3 rows and the rules)."""
    from rich.table import Table

    monkeypatch.delenv("COLUMNS", raising=False)
    table = Table("quantity", "value", "note")
    for k in range(3):
        table.add_row(f"mesh force number {k} of the train", f"{2080.125 + k:.3f} N", "x" * 40)
    console.out.print(table)
    text = capsys.readouterr().out
    for k in range(3):
        assert re.search(rf"mesh force number {k} of the train .*{2080.125 + k:.3f} N .*x{{40}}", text), text


@pytest.mark.parametrize("columns", ["0", "abc"])
def test_a_meaningless_columns_falls_back_to_120(monkeypatch, columns):
    monkeypatch.setenv("COLUMNS", columns)
    assert console.out.width == 120
