"""Figures drawn by a child process from saved results (studies/figure_job.py), as the paper study draws the
figures of its frequency diagrams while its resonance sections compute. Expected by a second method: the same
figures drawn in this process from the same file, pixel for pixel (the PNG bytes)."""

from __future__ import annotations

import logging
import sys

import numpy as np
import pytest

from herringbone.config.run import load_run
from herringbone.results.bifurcation import bifurcation
from herringbone.studies import figure_job
from herringbone.studies.figure_job import FigureJob, draw
from herringbone.studies.paper import frequency_figure_specs


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    d = tmp_path_factory.mktemp("fig")
    b = bifurcation(load_run("reproduction"), "frequency", np.linspace(0.9, 1.1, 3), steps_per_period=64,
                    transient_periods=4, recorded_periods=8, lanes=1, lyapunov=True, spectra=True)
    return b.to_netcdf(d / "diagram.nc")


def _specs():
    specs = frequency_figure_specs("reproduction")
    return [s for s in specs if s[1] in ("plot_diagram", "plot_lyapunov")][:2]


def test_the_child_draws_the_figures_this_process_would(saved, tmp_path):
    specs = _specs()
    job = FigureJob(tmp_path / "child", [(saved, specs)])
    job.finish()
    draw(tmp_path / "here", saved, specs)
    for name, *_ in specs:
        child = (tmp_path / "child" / "figures" / f"{name}.png").read_bytes()
        assert child == (tmp_path / "here" / "figures" / f"{name}.png").read_bytes()
        assert (tmp_path / "child" / "figures" / f"{name}.svg").is_file()


def test_a_failed_child_is_reported_and_its_figures_drawn_here(saved, tmp_path, monkeypatch, caplog):
    monkeypatch.setattr(figure_job, "COMMAND", [sys.executable, "-c", "import sys; print('boom', file=sys.stderr); sys.exit(3)"])
    specs = _specs()
    with caplog.at_level(logging.WARNING, logger="herringbone.studies.figure_job"):
        FigureJob(tmp_path, [(saved, specs)]).finish()
    assert "failed (exit 3)" in caplog.text and "boom" in caplog.text
    for name, *_ in specs:
        assert (tmp_path / "figures" / f"{name}.png").is_file()


def test_a_child_still_running_is_stopped_by_close(saved, tmp_path, monkeypatch):
    monkeypatch.setattr(figure_job, "COMMAND", [sys.executable, "-c", "import time; time.sleep(60)"])
    job = FigureJob(tmp_path, [(saved, _specs())])
    job.close()  # as after an error or Ctrl-C in the study
    assert job._proc.poll() is not None
