"""Ctrl-C keeps what was finished: simulate (RK4 transient and record phases, DOP853), response and bifurcation.

Each test interrupts a run at a known chunk boundary, then checks the exit code 130, the
``partial`` flag, that the data kept equals the same part of an uninterrupted run made
separately through the library (the reference), and that no file is half-written (no
temporary file left, every file opens).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

import herringbone.integrate.fixed_step as fixed_step
from herringbone.cli import app
from herringbone.config import load_config
from herringbone.integrate.fixed_step import run_chunked
from herringbone.config.run import load_run
from herringbone.io.atomic import TEMP_PREFIX
from herringbone.systems.train_batch import TrainBatch, train_batch
from herringbone.systems.train_statics import static_equilibrium

runner = CliRunner()


@pytest.fixture(autouse=True)
def _state_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("HERRINGBONE_STATE_DIR", str(tmp_path / "state"))


def _interrupt_at_call(monkeypatch, k: int) -> list:
    """Make the k-th (0-based) kernel call raise KeyboardInterrupt before it runs, as Ctrl-C there would."""
    calls = []
    original = TrainBatch.advance

    def advance(self, *args, **kwargs):
        calls.append(args[1])  # step0
        if len(calls) == k + 1:
            raise KeyboardInterrupt
        return original(self, *args, **kwargs)

    monkeypatch.setattr(TrainBatch, "advance", advance)
    return calls


def _no_temporaries(folder) -> None:
    left = [p.name for p in folder.rglob("*") if p.name.startswith(TEMP_PREFIX)]
    assert left == [], f"half-written files left: {left}"


def _simulate_cli(out, *extra):
    return runner.invoke(app, ["simulate", "paper", "-o", str(out), "--transient", "20", "--periods", "30", *extra])


def _reference(transient=20, recorded=30, **kwargs):
    from herringbone.results.simulation import simulate

    return simulate(load_run("paper"), transient_periods=transient, recorded_periods=recorded, **kwargs).dataset


def test_simulate_library_interrupted_in_record_phase_keeps_finished_records(monkeypatch):
    """The library call (no CLI): the records of the periods finished equal an uninterrupted run's."""
    from herringbone.results.simulation import simulate

    monkeypatch.setattr(fixed_step, "_CHUNK_POINT_STEPS", 5 * 256)
    calls = _interrupt_at_call(monkeypatch, 6)
    r = simulate(load_run("paper"), transient_periods=20, recorded_periods=30)
    assert len(calls) == 7 and r.interrupted and r.partial and "interrupted after 30 of 50" in r.message
    ds = r.dataset
    assert ds.attrs["periods_done"] == 30 and ds.sizes["time"] == 640
    monkeypatch.undo()
    ref = _reference()
    np.testing.assert_array_equal(ds.q.values, ref.q.values[:640])
    np.testing.assert_array_equal(ds.mesh_force.values, ref.mesh_force.values[:640])
    np.testing.assert_array_equal(ds.time.values, ref.time.values[:640])


def test_simulate_library_interrupted_in_transient_keeps_the_state_reached(monkeypatch):
    from herringbone.results.simulation import simulate

    monkeypatch.setattr(fixed_step, "_CHUNK_POINT_STEPS", 5 * 256)
    _interrupt_at_call(monkeypatch, 2)  # after 10 transient periods
    r = simulate(load_run("two-stage"), transient_periods=20, recorded_periods=30)
    ds = r.dataset
    assert r.partial and ds.attrs["periods_done"] == 10 and ds.sizes["time"] == 0
    assert ds.sizes["helix"] == 4 and ds.sizes["bearing"] == 6  # the labels are there even without records
    monkeypatch.undo()
    ref = simulate(load_run("two-stage"), transient_periods=9, recorded_periods=1).dataset
    np.testing.assert_array_equal(ds.state_final.values, ref.state_final.values)


def test_simulate_interrupted_in_record_phase_keeps_finished_records(tmp_path, monkeypatch):
    monkeypatch.setattr(fixed_step, "_CHUNK_POINT_STEPS", 5 * 256)  # 5 periods per kernel call
    # calls 0-3: the 20 transient periods; 4, 5: recorded periods 1-10; call 6 is interrupted
    calls = _interrupt_at_call(monkeypatch, 6)
    r = _simulate_cli(tmp_path)
    assert r.exit_code == 130, r.output
    assert "Traceback" not in r.output and "interrupted after 30 of 50" in r.output
    assert len(calls) == 7
    ds = xr.open_dataset(tmp_path / "result.nc").load()
    assert ds.attrs["partial"] == 1 and ds.attrs["interrupted"] == 1 and ds.attrs["periods_done"] == 30
    # 10 recorded periods x 256 steps / record_every 4 = 640 records, equal to an uninterrupted run's first 640
    assert ds.sizes["time"] == 640
    monkeypatch.undo()
    ref = _reference()
    np.testing.assert_allclose(ds.q.values, ref.q.values[:640], rtol=0, atol=1e-12 * float(abs(ref.q).max()))
    np.testing.assert_array_equal(ds.time.values, ref.time.values[:640])
    for name in ("mesh_response", "mesh_force", "bearing_forces"):
        assert (tmp_path / f"{name}.png").stat().st_size > 0 and (tmp_path / f"{name}.svg").stat().st_size > 0
    _no_temporaries(tmp_path)


def test_simulate_interrupted_in_transient_keeps_the_state_reached(tmp_path, monkeypatch):
    monkeypatch.setattr(fixed_step, "_CHUNK_POINT_STEPS", 5 * 256)
    _interrupt_at_call(monkeypatch, 2)  # after 10 transient periods
    r = _simulate_cli(tmp_path)
    assert r.exit_code == 130, r.output
    assert "Traceback" not in r.output
    ds = xr.open_dataset(tmp_path / "result.nc").load()
    assert ds.attrs["partial"] == 1 and ds.attrs["periods_done"] == 10 and ds.sizes["time"] == 0
    assert not list(tmp_path.glob("*.png"))  # no figure of nothing
    monkeypatch.undo()
    # reference: an uninterrupted run of exactly 10 periods (transient 9, one recorded period)
    ref = _reference(transient=9, recorded=1)
    np.testing.assert_allclose(ds.state_final.values, ref.state_final.values, rtol=1e-12, atol=1e-14)
    _no_temporaries(tmp_path)


def test_a_real_sigint_stops_on_a_chunk_boundary():
    """SIGINT delivered during the run (from the progress callback) stops after that chunk, nothing lost."""
    spec = load_run("paper").spec()
    batch = train_batch([spec])
    y = np.ascontiguousarray(static_equilibrium(spec).state.reshape(-1, 1))
    seen = []

    def progress(done, total):
        seen.append(done)
        if done == 6:
            signal.raise_signal(signal.SIGINT)  # handled by the integrator: a flag, no exception here

    st = run_chunked(batch, y, steps_per_period=64, transient_periods=20, recorded_periods=0, record_every=1,
                     progress=progress, chunk_periods=3)
    assert st.interrupted and st.periods_done == 6 and seen == [3, 6]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # restored


def test_bifurcation_interrupted_mid_sweep_keeps_what_both_directions_finished(tmp_path, monkeypatch):
    args = ["bifurcation", "paper", "--range", "0.8", "1.0", "--points", "4", "--lanes", "2", "--transient", "20",
            "--recorded", "10", "--no-lyapunov", "-o", str(tmp_path)]
    # both directions in one batch, blocks of 8 periods: the four cold starts (chains up [0, 1], [2, 3], down
    # [1, 0], [3, 2]) record periods 20-30, finished in call 3; call 4 would continue their successors
    _interrupt_at_call(monkeypatch, 4)
    r = runner.invoke(app, args)
    assert r.exit_code == 130, r.output
    assert "Traceback" not in r.output and "4 of 8 values finished" in r.output
    ds = xr.open_dataset(tmp_path / "bifurcation.nc").load()
    assert ds.attrs["interrupted"] == 1 and ds.attrs["partial"] == 1
    assert ds.computed.sel(direction="up").values.tolist() == [1, 0, 1, 0]
    assert ds.computed.sel(direction="down").values.tolist() == [0, 1, 0, 1]
    monkeypatch.undo()
    from herringbone.results.bifurcation import bifurcation

    ref = bifurcation(load_config("paper"), "frequency", np.linspace(0.8, 1.0, 4), transient_periods=20,
                      recorded_periods=10, lanes=2).dataset
    for d, done in (("up", [0, 2]), ("down", [1, 3])):
        got = ds.poincare_delta.sel(direction=d, helix="main.1").values
        assert np.all(np.isnan(np.delete(got, done, axis=0)))
        np.testing.assert_array_equal(got[done], ref.poincare_delta.sel(direction=d, helix="main.1").values[done])
    for name in ("bifurcation_main.1.png", "waterfall_main.2.svg", "regimes.txt"):
        assert (tmp_path / name).stat().st_size > 0
    _no_temporaries(tmp_path)


def test_bifurcation_interrupted_before_any_value_writes_nothing(tmp_path, monkeypatch):
    _interrupt_at_call(monkeypatch, 1)
    r = runner.invoke(app, ["bifurcation", "paper", "--points", "2", "--lanes", "2", "--transient", "20",
                            "--recorded", "10", "--no-lyapunov", "-o", str(tmp_path)])
    assert r.exit_code == 130, r.output
    assert "Traceback" not in r.output and "nothing unfinished was written" in r.output
    assert not (tmp_path / "bifurcation.nc").exists()
    _no_temporaries(tmp_path)


def test_simulate_sigint_to_a_subprocess(tmp_path):
    """A real Ctrl-C (SIGINT) to ``herringbone simulate`` in the record phase: exit 130, partial data kept."""
    env = {**os.environ, "HERRINGBONE_STATE_DIR": str(tmp_path / "state"), "NUMBA_NUM_THREADS": "1",
           "MPLBACKEND": "Agg", "PYTHONUNBUFFERED": "1"}
    out = tmp_path / "run"
    # no transient: wherever the signal lands (even while the kernel loads), the run is in its record phase
    cmd = [sys.executable, "-m", "herringbone.cli", "-v", "simulate", "paper", "-o", str(out), "--transient", "0",
           "--periods", "200000", "--set", "integration.record_every=256"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env, text=True)
    lines = []
    for line in proc.stdout:  # wait until the integration has started
        lines.append(line)
        if "integrating" in line:
            break
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    rest, _ = proc.communicate(timeout=120)
    text = "".join(lines) + rest
    assert proc.returncode == 130, text
    assert "Traceback" not in text
    ds = xr.open_dataset(out / "result.nc").load()
    assert ds.attrs["partial"] == 1 and 0 < ds.attrs["periods_done"] < 200000
    assert ds.sizes["time"] == ds.attrs["periods_done"]  # one record per period, every finished one kept
    _no_temporaries(out)


def test_response_interrupted_while_recording_keeps_the_periods_finished(tmp_path, monkeypatch):
    monkeypatch.setattr(fixed_step, "_CHUNK_POINT_STEPS", 5 * 256)  # 5 periods per kernel call
    # calls 0-3: the 20 transient periods; 4, 5: recorded periods 1-10; call 6 is interrupted
    calls = _interrupt_at_call(monkeypatch, 6)
    r = runner.invoke(app, ["response", "paper", "-o", str(tmp_path), "--transient", "20", "--recorded", "30"])
    assert r.exit_code == 130, r.output
    assert "Traceback" not in r.output and "interrupted after 30 of 50" in " ".join(r.output.split())
    assert len(calls) == 7
    ds = xr.open_dataset(tmp_path / "response.nc").load()
    assert ds.attrs["partial"] == 1 and ds.attrs["interrupted"] == 1 and ds.attrs["periods_done"] == 30
    # 10 recorded periods x 64 samples per period
    assert ds.sizes["tau"] == 640 and ds.sizes["strobe"] == 10
    monkeypatch.undo()
    # reference: an uninterrupted run of the same 20 + 10 periods, through the library (no Lyapunov: the
    # interrupted run skips it)
    from herringbone.results.response import response

    ref = response(load_config("paper"), transient_periods=20, recorded_periods=10, lyapunov=False).dataset
    assert ref.attrs["interrupted"] == 0 and ref.attrs["partial"] == 0 and ref.attrs["periods_done"] == 30
    np.testing.assert_array_equal(ds.tau.values, ref.tau.values)
    scale = float(abs(ref.delta).max())
    np.testing.assert_allclose(ds.delta.values, ref.delta.values, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(ds.spectrum.values, ref.spectrum.values, rtol=0, atol=1e-12 * scale)
    assert ds.attrs["regime"] == ref.attrs["regime"]
    for name in ("overview", "wavelet"):
        assert (tmp_path / f"{name}.png").stat().st_size > 0 and (tmp_path / f"{name}.svg").stat().st_size > 0
    _no_temporaries(tmp_path)


def test_response_interrupted_in_the_transient_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.setattr(fixed_step, "_CHUNK_POINT_STEPS", 5 * 256)
    _interrupt_at_call(monkeypatch, 2)  # after 10 of the 20 transient periods: no recorded period to analyse
    r = runner.invoke(app, ["response", "paper", "-o", str(tmp_path), "--transient", "20", "--recorded", "30"])
    assert r.exit_code == 130, r.output
    assert "Traceback" not in r.output and "nothing unfinished was written" in r.output
    assert not (tmp_path / "response.nc").exists()
    _no_temporaries(tmp_path)


def _interrupt_dop853_after(monkeypatch, periods: float) -> None:
    """Ctrl-C as the solver first evaluates the right-hand side at a phase past ``periods`` excitation periods."""
    original = TrainBatch.rhs

    def rhs(self, psi, y):
        if psi > 2 * np.pi * periods:
            raise KeyboardInterrupt
        return original(self, psi, y)

    monkeypatch.setattr(TrainBatch, "rhs", rhs)


def _check_dop853_partial(ds):
    """The 2 recorded periods finished (of 4, after 2 transient) equal the uninterrupted run's."""
    assert ds.attrs["partial"] == 1 and ds.attrs["interrupted"] == 1 and ds.attrs["periods_done"] == 4
    assert ds.attrs["method"] == "dop853"
    # 2 recorded periods finished x 256 steps / record_every 4 = 128 records
    assert ds.sizes["time"] == 128
    # reference: the uninterrupted 2 + 4 periods through the library; the solver takes the same steps up to the
    # interruption, so its first 128 records are the same numbers
    ref = _reference(2, 4, method="dop853")
    assert ref.attrs["partial"] == 0 and ref.sizes["time"] == 256
    np.testing.assert_array_equal(ds.time.values, ref.time.values[:128])
    np.testing.assert_array_equal(ds.q.values, ref.q.values[:128])
    # the state kept is the state after period 4, interpolated by the dense output: equal to the reference's
    # record at that time within the solver's tolerance (rtol = atol = 1e-9, from the configuration)
    spec = load_run("paper").spec()
    n = spec.n_dof
    y4 = np.concatenate([ref.q.values[127], ref.qdot.values[127]])
    si = np.concatenate([spec.to_si(ds.state_final.values[:n]),
                         spec.to_si(ds.state_final.values[n:]) * spec.scales.omega_n])
    np.testing.assert_allclose(si, y4, rtol=0, atol=1e-7 * np.abs(y4).max())


def test_simulate_dop853_library_interrupted_keeps_the_periods_finished(monkeypatch):
    from herringbone.results.simulation import simulate

    _interrupt_dop853_after(monkeypatch, 4.5)
    r = simulate(load_run("paper"), method="dop853", transient_periods=2, recorded_periods=4)
    assert "interrupted after 4 of 6" in r.message
    monkeypatch.undo()
    _check_dop853_partial(r.dataset)


def test_simulate_dop853_interrupted_keeps_the_periods_finished(tmp_path, monkeypatch):
    _interrupt_dop853_after(monkeypatch, 4.5)
    args = ["simulate", "paper", "-o", str(tmp_path), "--method", "dop853", "--transient", "2", "--periods", "4"]
    r = runner.invoke(app, args)
    assert r.exit_code == 130, r.output
    assert "Traceback" not in r.output and "interrupted after 4 of 6" in " ".join(r.output.split())
    ds = xr.open_dataset(tmp_path / "result.nc").load()
    monkeypatch.undo()
    _check_dop853_partial(ds)
    _no_temporaries(tmp_path)


def test_response_interrupted_in_the_lyapunov_phase_keeps_every_recorded_period(tmp_path, monkeypatch):
    import herringbone.analysis.pipeline as pipeline_module

    def interrupted(*a, **k):  # Ctrl-C while the Lyapunov exponent is computed
        raise KeyboardInterrupt

    monkeypatch.setattr(pipeline_module, "largest_lyapunov", interrupted)
    r = runner.invoke(app, ["response", "paper", "-o", str(tmp_path), "--transient", "0", "--recorded", "8"])
    assert r.exit_code == 130, r.output
    assert "Traceback" not in r.output and "before the Lyapunov exponent" in " ".join(r.output.split())
    ds = xr.open_dataset(tmp_path / "response.nc").load()
    assert ds.attrs["interrupted"] == 1 and ds.attrs["partial"] == 1 and ds.attrs["periods_done"] == 8
    assert np.isnan(ds.attrs["lyapunov_per_period"]) and ds.sizes["tau"] == 8 * 64
    monkeypatch.undo()
    from herringbone.results.response import response

    # reference: the same 8 periods without a Lyapunov exponent, uninterrupted (the paper point at omega_e = 1
    # is not periodic, so the interrupted run did reach the Lyapunov phase)
    ref = response(load_config("paper"), transient_periods=0, recorded_periods=8, lyapunov=False).dataset
    assert ref.attrs["motion_kind"] != "periodic"
    np.testing.assert_array_equal(ds.delta.values, ref.delta.values)
    _no_temporaries(tmp_path)


def test_bifurcation_interrupted_in_the_lyapunov_phase_keeps_the_sweep_without_exponents(tmp_path, monkeypatch):
    import herringbone.analysis.pipeline as pipeline_module

    def interrupted(*a, **k):  # Ctrl-C while the Lyapunov exponents of the up sweep are computed
        raise KeyboardInterrupt

    monkeypatch.setattr(pipeline_module, "largest_lyapunov", interrupted)
    args = ["bifurcation", "paper", "--range", "0.95", "1.0", "--points", "2", "--lanes", "1", "--transient", "20",
            "--recorded", "10", "-o", str(tmp_path)]
    r = runner.invoke(app, args)
    assert r.exit_code == 130, r.output
    assert "Traceback" not in r.output
    ds = xr.open_dataset(tmp_path / "bifurcation.nc").load()
    assert ds.attrs["interrupted"] == 1 and ds.attrs["partial"] == 1
    assert ds.computed.sel(direction="up").values.tolist() == [1, 1]
    monkeypatch.undo()
    from herringbone.results.bifurcation import bifurcation

    # reference: the same up sweep without exponents, uninterrupted; its points are not periodic (rotating cage),
    # so the interrupted run did reach the Lyapunov phase
    ref = bifurcation(load_config("paper"), "frequency", np.linspace(0.95, 1.0, 2), transient_periods=20,
                      recorded_periods=10, lanes=1, lyapunov=False, directions=("up",)).dataset
    assert all(label != "P1" for label in ref.regime.sel(direction="up").values.tolist())
    np.testing.assert_array_equal(ds.poincare_delta.sel(direction="up", helix="main.1").values,
                                  ref.poincare_delta.sel(direction="up", helix="main.1").values)
    _no_temporaries(tmp_path)


# --------------------------------------------------------------------------- run-up
def _run_up_reference():
    from herringbone.results.run_up import linear_profile, run_up

    return run_up(load_run("paper"), linear_profile(3000.0, 3300.0, 0.02), transient_periods=0, window_periods=2)


def test_run_up_interrupted_by_a_second_ctrl_c_keeps_the_finished_chunks_bit_for_bit(monkeypatch):
    """A KeyboardInterrupt at the 7th kernel call (0-based 6: six one-period chunks finished): the records of
    those six chunks equal the uninterrupted run-up's first 6 x 32 records exactly, the flags are set, and the
    order tracking covers the 3 whole two-period windows finished (the reference: the same call, not
    interrupted)."""
    ref = _run_up_reference().dataset
    calls = _interrupt_at_call(monkeypatch, 6)
    r = _run_up_reference()
    ds = r.dataset
    assert len(calls) == 7 and r.interrupted and ds.attrs["partial"] == 1
    assert ds.sizes["time"] == 6 * 32 and ds.sizes["window"] == 3
    np.testing.assert_array_equal(ds.mesh_te.values, ref.mesh_te.values[:6 * 32])
    np.testing.assert_array_equal(ds.te_order_amplitude.values, ref.te_order_amplitude.values[:3])
    # the profile time reached: the end of the sixth chunk, which is the time of its last record
    assert ds.attrs["time_done_s"] == pytest.approx(float(ref.time.values[6 * 32 - 1]), rel=1e-12)
    assert not ref.attrs["interrupted"] and ref.sizes["time"] > 6 * 32


def test_run_up_first_ctrl_c_finishes_the_chunk_under_way_then_stops(monkeypatch):
    """A real SIGINT raised while the 5th chunk runs (the first Ctrl-C is deferred): that chunk is finished and
    kept, no later one is started: 5 chunks, equal to the uninterrupted run-up's first 5 x 32 records."""
    import signal

    ref = _run_up_reference().dataset
    original = TrainBatch.advance
    calls = []

    def advance(self, *args, **kwargs):
        calls.append(args[1])
        out = original(self, *args, **kwargs)
        if len(calls) == 5:
            signal.raise_signal(signal.SIGINT)
        return out

    monkeypatch.setattr(TrainBatch, "advance", advance)
    r = _run_up_reference()
    assert len(calls) == 5 and r.interrupted and r.dataset.sizes["time"] == 5 * 32
    np.testing.assert_array_equal(r.dataset.mesh_te.values, ref.mesh_te.values[:5 * 32])


def test_run_up_cli_interrupted_writes_the_finished_part_and_exits_130(tmp_path, monkeypatch):
    _interrupt_at_call(monkeypatch, 4)
    out = tmp_path / "ru"
    r = runner.invoke(app, ["simulate", "paper", "-o", str(out), "--run-up", "3000", "3300", "--duration", "0.02",
                            "--transient", "0", "--window-periods", "2"])
    assert r.exit_code == 130, r.output
    assert "interrupted" in r.output and "128 records" in r.output.replace("\n", " ")
    ds = xr.open_dataset(out / "run_up.nc")
    assert ds.attrs["partial"] == 1 and ds.sizes["time"] == 4 * 32
    ds.close()
    _no_temporaries(out)


def test_run_up_interrupted_before_any_chunk_raises_keyboard_interrupt(monkeypatch):
    _interrupt_at_call(monkeypatch, 0)
    with pytest.raises(KeyboardInterrupt):
        _run_up_reference()
