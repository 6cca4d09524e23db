"""The CLI's edges: output paths checked first, write errors named, internal errors logged, runs sized, files whole."""

from __future__ import annotations

import errno
import re

import netCDF4
import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from herringbone.cli import app
from herringbone.io.atomic import atomic_path, write_text

runner = CliRunner()


def flat(text: str) -> str:
    """The output with line wrapping undone (rich wraps at 80 columns when not on a terminal)."""
    return " ".join(text.split())


def _forbid(monkeypatch, target: str):
    """Make ``target`` (module:attr) fail loudly if the command reaches it."""
    import importlib

    mod, _, attr = target.partition(":")

    def boom(*a, **k):
        raise AssertionError(f"{target} must not be reached")

    monkeypatch.setattr(importlib.import_module(mod), attr, boom)


# ------------------------------------------------------------------ output paths, before any work
@pytest.mark.parametrize("command, target", [
    (["simulate", "paper"], "herringbone.results.simulation:simulate"),
    (["bifurcation", "paper", "--points", "3"], "herringbone.results.bifurcation:bifurcation"),
    (["response", "paper"], "herringbone.results.response:response"),
    (["resonance", "paper", "--fast"], "herringbone.studies.resonance:resonance_sections"),
    (["study", "paper", "--fidelity", "tiny"], "herringbone.studies.paper:run_paper_study"),
])
def test_an_existing_file_as_output_folder_is_refused_before_computing(tmp_path, monkeypatch, command, target):
    _forbid(monkeypatch, target)
    f = tmp_path / "taken"
    f.write_text("x")
    r = runner.invoke(app, [*command, "-o", str(f)])
    assert r.exit_code == 4, r.output
    text = flat(r.output)
    assert f"cannot write {f}" in text and "--output must be a folder" in text and "Traceback" not in text
    assert f.read_text() == "x"


@pytest.mark.parametrize("where, says", [
    ("file/sub", "its parent"),
    ("/proc/herringbone-out", "cannot be created"),
    ("/proc", "not writable"),
    ("/sys/herringbone-out", "cannot be created"),
])
def test_unusable_output_folders_are_named(tmp_path, monkeypatch, where, says):
    _forbid(monkeypatch, "herringbone.results.simulation:simulate")
    (tmp_path / "file").write_text("x")
    path = where if where.startswith("/") else str(tmp_path / where)
    r = runner.invoke(app, ["simulate", "paper", "-o", path])
    assert r.exit_code == 4, r.output
    text = flat(r.output)
    assert f"cannot write {path}" in text and says in text and "--output" in text and "Traceback" not in text


def test_a_full_disk_while_writing_names_the_file(tmp_path, monkeypatch):
    def full(self, path, *a, **k):
        with open(path, "wb") as f:  # half a file, then the disk is full
            f.write(b"CDF")
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(xr.Dataset, "to_netcdf", full)
    r = runner.invoke(app, ["simulate", "paper", "-o", str(tmp_path), "--transient", "2", "--periods", "2"])
    assert r.exit_code == 4, r.output
    text = flat(r.output)
    assert f"cannot write {tmp_path / 'result.nc'}: no space left on the device" in text and "Traceback" not in text
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # neither result.nc nor a temporary file


def test_a_failed_write_leaves_the_previous_file_untouched(tmp_path):
    path = write_text(tmp_path / "summary.json", "old")
    with pytest.raises(RuntimeError):
        with atomic_path(path) as tmp:
            tmp.write_text("new, half")
            raise RuntimeError("crash while writing")
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]


# ------------------------------------------------------------------ internal errors
def test_an_internal_error_is_one_paragraph_and_a_log_file(tmp_path, monkeypatch):
    import herringbone.model.stiffness_report as sr

    def broken(model):
        raise ValueError("an index went wrong deep inside")

    monkeypatch.setattr(sr, "stiffness_report", broken)
    monkeypatch.setenv("HERRINGBONE_LOG_DIR", str(tmp_path / "logs"))
    r = runner.invoke(app, ["stiffness", "paper"])
    assert r.exit_code == 70, r.output  # not 2: a plain ValueError is not the user's mistake
    text = flat(r.output)
    assert "Traceback" not in text
    assert "internal error: herringbone stiffness failed with ValueError: an index went wrong deep inside" in text
    assert "This is a bug in herringbone, not a mistake in your input" in text and "report it" in text
    logs = list((tmp_path / "logs").glob("crash-*.log"))
    assert len(logs) == 1 and str(logs[0]) in text
    log = logs[0].read_text()
    assert "Traceback (most recent call last)" in log and "an index went wrong deep inside" in log
    assert "in broken" in log  # the frame that raised


def test_a_config_error_is_still_a_user_error(tmp_path):
    r = runner.invoke(app, ["stiffness", "paper", "--set", "gears.teeth_pinion=0"])
    assert r.exit_code == 2 and "gears.teeth_pinion" in r.output and "internal error" not in r.output


# ------------------------------------------------------------------ size of a run
def test_a_run_that_cannot_fit_in_memory_is_refused_with_its_size(tmp_path, monkeypatch):
    _forbid(monkeypatch, "herringbone.results.simulation:simulate")
    r = runner.invoke(app, ["simulate", "paper", "-o", str(tmp_path), "--periods", "10000000",
                            "--set", "integration.record_every=1"])
    assert r.exit_code == 2, r.output
    text = flat(r.output)
    # by hand: 1e7 periods (the largest allowed) x 256 steps / record_every 1 = 2.56e9 records; each holds 48
    # states in the kernel buffer, its kept copy and its SI conversion, and the 72 values of the dataset twice:
    # 8 (3 x 48 + 2 x 72) = 2304 bytes; 2.56e9 x 2304 B = 5.898e12 B = 5.36 TiB
    assert "this run needs about 5.36 TiB of memory" in text
    assert "--periods, now 10000000" in text and "integration.record_every" in text and "Traceback" not in text


def test_the_estimate_is_printed_before_the_run(tmp_path, monkeypatch):
    monkeypatch.setenv("HERRINGBONE_STEP_RATE", "768")
    r = runner.invoke(app, ["simulate", "paper", "-o", str(tmp_path), "--transient", "10", "--periods", "20"])
    assert r.exit_code == 0, r.output
    text = flat(r.output)
    # 1 point x 30 periods x 256 steps = 7680 point-steps; at 768 point-steps/s: 10 s
    assert "estimate: 7.68e+03 RK4 point-steps (1 point(s) x 30 periods x 256 steps" in text
    assert "about 10 s at 768 point-steps/s (from HERRINGBONE_STEP_RATE)" in text
    assert text.index("estimate:") < text.index("integrated 30 excitation periods")


def test_the_rate_of_a_finished_run_is_remembered():
    from herringbone.integrate.budget import RunSize, record_rate, step_rate

    record_rate("single", 10_000_000, 4.0)
    assert step_rate("single") == 2.5e6
    size = RunSize("single", 5_000_000, 1024, "1 point", "less")
    assert size.seconds() == 2.0 and "measured by the last run on this machine" in size.describe()
    record_rate("single", 100, 0.5)  # too short to measure anything: ignored
    assert step_rate("single") == 2.5e6
    record_rate("single", 1024, 162.0)  # 4 periods that took minutes of set-up (seen): ignored, below 5e6
    before = step_rate("batch")
    record_rate("batch", 1_250_000, 40.0)  # a tiny study dominated by set-up (seen): ignored too
    assert step_rate("single") == 2.5e6 and step_rate("batch") == before


def test_an_implausible_rate_is_neither_remembered_nor_trusted_from_an_old_file():
    """A cold first run that compiled for minutes was once remembered as 3.2e4 point-steps/s for batches
    (seen on this machine: the next study estimated 4.7 h for 3 min of work). Below 5 % of the default rate
    a rate is not recorded, and such a value in an existing file is ignored."""
    import json

    from herringbone.integrate.budget import DEFAULT_RATES, _rate_file, record_rate, step_rate

    record_rate("batch", 10_000_000, 300.0)  # 3.3e4 point-steps/s, 1.7 % of the 2e6 default: not recorded
    assert step_rate("batch") == DEFAULT_RATES["batch"]
    _rate_file().parent.mkdir(parents=True, exist_ok=True)
    _rate_file().write_text(json.dumps({"batch": 31947.4, "single": 2.5e6}))
    assert step_rate("batch") == DEFAULT_RATES["batch"] and step_rate("single") == 2.5e6


def test_run_clock_leaves_numba_compilation_out():
    """A block that compiles a new function (its source unique to this run, so never cached) and then sleeps
    0.3 s: the clock's seconds are the sleep (time.sleep's own accuracy, a few ms), its compile time the
    first call's duration measured separately around the call (which includes the compilation)."""
    import time

    import numba

    from herringbone.integrate.budget import RunClock

    scope = {}
    exec(f"def f(x):\n    return x * {time.time_ns()} + 1.0", scope)  # a new function: compiled, not cached
    g = numba.njit(scope["f"])
    with RunClock() as clock:
        t0 = time.perf_counter()
        g(1.0)
        first = time.perf_counter() - t0
        time.sleep(0.3)
    assert clock.compile > 0.02 and clock.compile <= first + 1e-3
    assert clock.seconds == pytest.approx(0.3 + (first - clock.compile), abs=0.02)
    assert clock.wall == pytest.approx(clock.seconds + clock.compile, rel=1e-12)


# ------------------------------------------------------------------ netCDF: compressed, round trip
def test_result_nc_is_compressed_and_reads_back_equal(tmp_path):
    from herringbone.config import load_config
    from herringbone.results.simulation import simulate

    r = runner.invoke(app, ["simulate", "paper", "-o", str(tmp_path), "--transient", "5", "--periods", "10"])
    assert r.exit_code == 0, r.output
    path = tmp_path / "result.nc"
    with netCDF4.Dataset(path) as nc:
        for name in ("q", "qdot", "mesh_deflection", "mesh_force", "bearing_force", "time"):
            assert nc[name].filters()["zlib"] and nc[name].filters()["shuffle"], name
    ref = simulate(load_config("paper"), transient_periods=5, recorded_periods=10).dataset
    back = xr.open_dataset(path).load()
    for name in ref.data_vars:
        np.testing.assert_array_equal(back[name].values, ref[name].values, err_msg=name)
    raw = sum(v.nbytes for v in ref.variables.values())
    assert path.stat().st_size < raw  # the time-varying mesh stiffness, time and tau compress well


# ------------------------------------------------------------------ steps per period and divergence
def test_too_few_steps_per_period_is_refused_before_running(tmp_path, monkeypatch):
    _forbid(monkeypatch, "herringbone.results.simulation:simulate")
    args = ["--set", "integration.steps_per_period=16", "--set", "integration.record_every=1",
            "--set", "excitation.frequency_ratio=0.3"]
    for command in (["config", "check", "paper"], ["simulate", "paper", "-o", str(tmp_path)]):
        r = runner.invoke(app, [*command, *args])
        assert r.exit_code == 2, r.output
        text = flat(r.output)
        assert "integration.steps_per_period = 16: too few RK4 steps" in text and "Traceback" not in text


def _suggested(text: str) -> int:
    m = re.search(r"set integration\.steps_per_period = (\d+)", text)
    assert m, text
    return int(m.group(1))


def test_divergence_advice_never_exceeds_the_allowed_maximum():
    from herringbone.results.simulation import max_steps_per_period, suggested_steps_advice

    top = max_steps_per_period()
    assert top == 100000  # the schema's bound of integration.steps_per_period
    for spp, needed in [(16, 10.0), (256, 700.0), (256, float("nan")), (40000, 45000.0), (60000, float("nan")),
                        (99999, 1.0)]:
        advice = suggested_steps_advice(spp, needed)
        if max(2 * spp, needed if needed == needed else 0) > top:
            assert "No step count within the allowed maximum" in advice and str(top) in advice
        else:
            n = _suggested(advice)
            assert max(2 * spp, needed if needed == needed else 0) <= n <= top
    assert "No step count" in suggested_steps_advice(256, float("inf"))


def test_a_diverging_simulation_exits_3_with_sound_advice(tmp_path, monkeypatch):
    import herringbone.systems.stepping as stepping

    # pretend the linear check passed (a run that diverges for a nonlinear reason)
    monkeypatch.setattr(stepping, "check_steps_per_period", lambda *a, **k: 16)
    r = runner.invoke(app, ["simulate", "paper", "-o", str(tmp_path), "--transient", "30", "--periods", "2",
                            "--set", "stiffness.scale=100", "--set", "mesh.half_backlash_um=0",
                            "--set", "integration.steps_per_period=16", "--set", "integration.record_every=1"])
    assert r.exit_code == 3, r.output
    text = flat(r.output)
    assert "diverged at t =" in text and "Traceback" not in text
    assert 32 <= _suggested(text) <= 100000
    assert not (tmp_path / "result.nc").exists()


def test_a_bifurcation_where_every_point_diverges(tmp_path, monkeypatch):
    import herringbone.systems.stepping as stepping

    monkeypatch.setattr(stepping, "check_steps_per_period", lambda *a, **k: 16)
    r = runner.invoke(app, ["bifurcation", "paper", "--points", "2", "--lanes", "2", "--transient", "30",
                            "--recorded", "4", "--no-lyapunov", "-o", str(tmp_path), "--range", "0.3", "0.5",
                            "--set", "stiffness.scale=100", "--set", "mesh.half_backlash_um=0",
                            "--set", "integration.steps_per_period=32"])
    assert r.exit_code == 3, r.output
    text = flat(r.output)
    assert "every one of the 2 parameter values from 0.3 to 0.5 diverged" in text and "Traceback" not in text
    assert 64 <= _suggested(text) <= 100000
    assert not (tmp_path / "bifurcation.nc").exists()


def test_ctrl_c_in_any_command_exits_130_without_a_traceback(monkeypatch):
    import herringbone.systems.train_statics as modal

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(modal, "modal_analysis", interrupted)
    r = runner.invoke(app, ["modes", "paper"])
    assert r.exit_code == 130, r.output
    assert "Traceback" not in r.output and "interrupted" in r.output


# ------------------------------------------------------------------ estimates of the studies and the map
def _fake_study(monkeypatch, module: str, name: str, returns):
    """Replace the study function ``module:name`` by one that says it started (on stderr) and returns ``returns``."""
    import importlib
    import sys

    def fake(*a, **k):
        sys.stderr.write("STUDY STARTED\n")
        return returns

    monkeypatch.setattr(importlib.import_module(module), name, fake)


def test_study_paper_prints_its_estimate_before_it_starts(tmp_path, monkeypatch):
    monkeypatch.setenv("HERRINGBONE_STEP_RATE", "1e6")
    _fake_study(monkeypatch, "herringbone.studies.paper", "run_paper_study", tmp_path / "summary.json")
    monkeypatch.setattr("herringbone.report.write_report", lambda out: out / "report.html")
    r = runner.invoke(app, ["study", "paper", "--fidelity", "tiny", "-o", str(tmp_path)])
    assert r.exit_code == 0, r.output
    text = flat(r.output)
    # by hand, from the tiny fidelity (64 steps, 9 frequencies, 30 + 16 periods, 5 parameter values, responses
    # 30 + 16 periods, 20 Lyapunov periods) and the runs of run_paper_study, Lyapunov counted twice (two copies):
    #   5 parameter responses, 4 points x (30 + 16/2 + 2 x 20) x 64 = 19968 each        ->     99 840
    #   5 parameter bifurcations, 5 values x (30 + 8) x 64 = 12160 each               ->     60 800
    #   4 response batches, 3 points x (30 + 16 + 2 x 20) x 64 = 16512 each           ->     66 048
    #   2 frequency bifurcations, 9 x 2 directions x (30 + 16 + 2 x 200) x 64 = 513792 -> 1 027 584
    #   total 1 254 272 point-steps in batches; the reduced model (--fidelity quick grid): 5 forcings x 2
    #   directions x 41 frequencies x (150 + 40) x 64 = 4 985 600; at 1e6 point-steps/s: 6.24 s. Continuations at
    #   their limits: 10 x 120 s + 60 s (the train's branch) + 4 x 60 s (the reduced locus) + 3 x 60 s (the
    #   train's locus) = 1680 s = 28 min.
    assert "estimate: 17 runs, 1.25e+06 RK4 point-steps in batches at 1e+06 point-steps/s and 4.99e+06 RK4 " \
           "point-steps of the reduced 2-state model at 1e+06 point-steps/s (from HERRINGBONE_STEP_RATE)" in text
    assert "about 6.2 s of integration, plus at most 28 min for the harmonic-balance continuations" in text
    assert text.index("estimate:") < text.index("STUDY STARTED")


def test_study_paper_that_cannot_fit_in_memory_is_refused(tmp_path, monkeypatch):
    _forbid(monkeypatch, "herringbone.studies.paper:run_paper_study")
    monkeypatch.setattr("herringbone.integrate.budget.available_memory", lambda: 2**20)
    r = runner.invoke(app, ["study", "paper", "--fidelity", "quick", "-o", str(tmp_path / "out")])
    assert r.exit_code == 2, r.output
    text = flat(r.output)
    # the largest run of the quick study: a response batch of 3 points, 80 recorded periods x 64 samples = 5120
    # records x 8 B x (48 + 8) values, plus 2 wavelet maps of 160 x (60 x 64) values per point:
    # 3 x 5120 x 448 + 3 x 2 x 160 x 3840 x 8 = 36 372 480 B = 34.7 MiB, more than 0.8 x 1 MiB
    assert "this run needs about 34.7 MiB of memory" in text and "1 MiB are available" in text
    assert "use --fidelity tiny" in text and "Traceback" not in text
    assert not (tmp_path / "out").exists()


def test_resonance_prints_its_estimate_before_it_starts(tmp_path, monkeypatch):
    monkeypatch.setenv("HERRINGBONE_STEP_RATE", "1e6")
    _fake_study(monkeypatch, "herringbone.studies.resonance", "resonance_sections", [])
    monkeypatch.setattr("herringbone.report.write_report", lambda out: out / "report.html")
    r = runner.invoke(app, ["resonance", "paper", "--fast", "-o", str(tmp_path)])
    assert r.exit_code == 0, r.output
    text = flat(r.output)
    # by hand: 5 forcings x 2 directions x 41 frequencies x (150 + 40) periods x 64 steps = 4 985 600
    # point-steps, 5.0 s at 1e6/s; continuations at their limits: 5 forcings x 2 x 120 s + 60 s + 4 x 60 s (the
    # reduced locus) + 3 x 60 s (the train's locus) = 1680 s = 28 min
    assert "estimate: 1 run, 4.99e+06 RK4 point-steps of the reduced 2-state model at 1e+06 point-steps/s" in text
    assert "about 5 s of integration, plus at most 28 min for the harmonic-balance continuations" in text
    assert text.index("estimate:") < text.index("STUDY STARTED")


def test_resonance_that_cannot_fit_in_memory_is_refused(tmp_path, monkeypatch):
    _forbid(monkeypatch, "herringbone.studies.resonance:resonance_sections")
    monkeypatch.setattr("herringbone.integrate.budget.available_memory", lambda: 2**20)
    r = runner.invoke(app, ["resonance", "paper", "-o", str(tmp_path / "out")])
    assert r.exit_code == 2, r.output
    text = flat(r.output)
    # by hand: 5 forcings x 2 x 161 = 1610 swept values, each keeping 100 + 4 samples twice: 1610 x 104 x 16 B
    # = 2 679 040 B = 2.55 MiB
    assert "this run needs about 2.55 MiB of memory" in text and "use --fidelity quick" in text and "Traceback" not in text
    assert not (tmp_path / "out").exists()


MAP_SMALL = ["--x", "frequency", "0.9", "1.0", "2", "--y", "mesh_damping", "0.05", "0.1", "2", "--transient", "10",
             "--recorded", "4", "--lyapunov-periods", "10", "--scheduler", "serial"]


def test_map_prints_its_estimate_and_a_resumed_map_only_the_rest(tmp_path, monkeypatch):
    monkeypatch.setenv("HERRINGBONE_STEP_RATE", "1740.8")
    r = runner.invoke(app, ["map", "paper", *MAP_SMALL, "-o", str(tmp_path / "m.zarr")])
    assert r.exit_code == 0, r.output
    text = flat(r.output)
    # by hand: 2 x 2 points x (10 + 4 + 2 x 10 Lyapunov periods) x 128 steps = 17 408 point-steps: 10 s at
    # 1740.8/s. Memory: a worker's chunk of 4 points x 8 B x (2 x 4 x 4 strobe values + 48 x 16 buffered
    # samples + 3 x 48 states) = 30 208 B = 29.5 KiB (the map itself: 4 x 256 B)
    assert ("estimate: 1.74e+04 RK4 point-steps (4 points x (10 + 4 periods + 2 x 10 Lyapunov periods) x 128 steps, "
            "in chunks of 4 points), about 10 s at 1.74e+03 point-steps/s") in text
    assert "memory about 29.5 KiB" in text
    assert text.index("estimate:") < text.index("1 chunks computed now")
    r = runner.invoke(app, ["map", "paper", *MAP_SMALL, "-o", str(tmp_path / "m.zarr")])
    assert r.exit_code == 0, r.output
    assert "estimate: 0 RK4 point-steps (0 of the 4 points" in flat(r.output)  # resumed: nothing left


def test_a_map_that_cannot_fit_in_memory_is_refused_before_any_cluster(tmp_path, monkeypatch):
    _forbid(monkeypatch, "herringbone.distributed.map:_check_scheduler")
    r = runner.invoke(app, ["map", "paper", "--x", "frequency", "0.5", "2.5", "1000", "--y", "mesh_damping", "0.02",
                            "0.3", "100", "--chunk", "100000", "--recorded", "1000000", "-o", str(tmp_path / "m.zarr")])
    assert r.exit_code == 2, r.output
    text = flat(r.output)
    # by hand: one chunk of 1e5 points x 8 B x (2 x 4 x 1e6 + 48 x 16 + 3 x 48) = 6.4007e12 B = 5.82 TiB
    assert "this run needs about 5.82 TiB of memory" in text
    assert "use a smaller --chunk (now 100000) or fewer --recorded periods (now 1000000)" in text
    assert "Traceback" not in text and not (tmp_path / "m.zarr").exists()


def test_the_dop853_estimate_uses_the_adaptive_solvers_rate(tmp_path):
    r = runner.invoke(app, ["simulate", "paper", "-o", str(tmp_path), "--method", "dop853", "--transient", "1",
                            "--periods", "1"])
    assert r.exit_code == 0, r.output
    text = flat(r.output)
    # by hand: 1 point x 2 periods x 256 steps = 512 point-steps; at the default DOP853 rate of 500/s: 1.0 s
    assert "estimate: 512 RK4-equivalent point-steps of DOP853 (it chooses its own steps)" in text
    assert "about 1 s at 500 point-steps/s (default rate" in text
