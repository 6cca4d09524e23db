"""The bifurcation, response and resonance commands, checked against independent computations.

Operating point: the reproduction set (TE amplitude 0.2 um, frozen cage) at omega_e near 0.5,
where the motion is period-1 (README, "Nonlinear analysis": period-1 below omega_e = 0.64).
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

import herringbone.integrate.fixed_step as fixed_step
from herringbone.cli import app
from herringbone.config import load_config, with_values

runner = CliRunner()

REPRO = ["--set", "bearings.cage=frozen", "--set", "mesh.te_amplitude_um=0.2"]


def flat(text: str) -> str:
    return " ".join(text.split())


def _config(frequency: float):
    return with_values(load_config("paper"), {"bearings.cage": "frozen", "mesh.te_amplitude_um": 0.2,
                                              "excitation.frequency_ratio": frequency})


def _simulate(frequency, transient, recorded, record_every, monkeypatch=None):
    """The library's single-point simulation: another chunking, and the mesh deflections of the SI dataset."""
    from herringbone.results.simulation import simulate

    if monkeypatch is not None:
        monkeypatch.setattr(fixed_step, "_CHUNK_POINT_STEPS", 7 * 256)  # 7 periods per kernel call
    return simulate(_config(frequency), transient_periods=transient, recorded_periods=recorded,
                    record_every=record_every).dataset


def test_response_command_against_a_simulation_and_the_harmonics_of_a_period_1_motion(tmp_path, monkeypatch):
    r = runner.invoke(app, ["response", "paper", "-o", str(tmp_path), "--transient", "300", "--recorded", "32",
                            "--set", "excitation.frequency_ratio=0.5", *REPRO])
    assert r.exit_code == 0, r.output
    ds = xr.open_dataset(tmp_path / "response.nc").load()
    assert ds.attrs["regime"] == "P1"
    # 1) second computation: the same point by hb.simulate with 64 records per period (record_every = 4), run in
    #    chunks of 7 periods, its mesh deflections computed by the element family's NumPy observation
    #    (DynamicsSpec.observe_dynamic), not by the streaming observables the response command uses
    ref = _simulate(0.5, 300, 32, 4, monkeypatch)
    for line in ("main.1", "main.2"):
        x = ref.mesh_deflection_nd.sel(helix=line).values
        v = ref.mesh_velocity_nd.sel(helix=line).values
        np.testing.assert_allclose(ds.delta.sel(helix=line).values, x, rtol=0, atol=1e-10 * np.ptp(x))
        np.testing.assert_allclose(ds.velocity.sel(helix=line).values, v, rtol=0, atol=1e-10 * np.ptp(v))
    np.testing.assert_allclose(ds.tau.values, ref.tau.values, rtol=1e-14)
    # 2) analytic: a motion of period T = 2 pi/omega_e has spectral lines only at k/T cycles per unit tau; over
    #    exactly 32 periods they fall on bins, so every peak the command prints is an integer order of the
    #    excitation f_e = 0.5/(2 pi) = 0.0795775 cycles per unit tau
    peaks = re.findall(r"peak at ([0-9.]+) cycles per unit tau \(([0-9.]+) x excitation\)", flat(r.output))
    assert len(peaks) == 3
    f_e = 0.5 / (2 * math.pi)
    for f, order in peaks:
        k = round(float(f) / f_e)
        assert k >= 1 and abs(float(f) - k * f_e) < 5e-5 and abs(float(order) - k) < 5e-4
    fr = ds.frequency.values
    amp = ds.spectrum.sel(helix="main.1").values
    top = fr[np.argsort(amp)[-3:]]
    np.testing.assert_allclose(top / f_e, np.round(top / f_e), atol=1e-9)


def test_bifurcation_command_against_single_point_simulations(tmp_path):
    values = np.linspace(0.45, 0.55, 3)
    r = runner.invoke(app, ["bifurcation", "paper", "--range", "0.45", "0.55", "--points", "3", "--lanes", "3",
                            "--transient", "300", "--recorded", "16", "--no-lyapunov", "--no-down",
                            "-o", str(tmp_path), *REPRO])
    assert r.exit_code == 0, r.output
    ds = xr.open_dataset(tmp_path / "bifurcation.nc").load()
    np.testing.assert_allclose(ds.value.values, values, rtol=1e-15)
    regimes = (tmp_path / "regimes.txt").read_text().strip()
    assert ds.attrs["partial"] == 0 and regimes == "0.45 <= omega_e <= 0.55: P1" and regimes in r.output
    # three lanes for three values: each value starts cold from its static equilibrium, as hb.simulate does.
    # Second computation: each value alone, records once per period (record_every = 256 steps = the
    # Poincaré instants psi = 2 pi k) and 32 per period, mesh deflections of the SI dataset
    for i, w in enumerate(values):
        strobe = _simulate(w, 300, 16, 256).mesh_deflection_nd
        fine = _simulate(w, 300, 16, 8).mesh_deflection_nd
        for line in ("main.1", "main.2"):
            s = strobe.sel(helix=line).values
            span = np.ptp(fine.sel(helix=line).values)
            got = ds.poincare_delta.sel(direction="up", helix=line).values[i]
            np.testing.assert_allclose(got, s, rtol=0, atol=1e-10 * span)
            up = dict(direction="up", helix=line)
            assert abs(float(ds.delta_max.sel(**up)[i]) - fine.sel(helix=line).values.max()) < 1e-10 * span
            assert abs(float(ds.delta_min.sel(**up)[i]) - fine.sel(helix=line).values.min()) < 1e-10 * span
        # the independent run is period-1: its 16 stroboscopic samples agree to 1e-6 of the attractor's size
        s1 = strobe.sel(helix="main.1").values
        assert np.ptp(s1) < 1e-6 * np.ptp(fine.sel(helix="main.1").values)
        assert str(ds.regime.sel(direction="up").values[i]) == "P1"


def _mms_rows(output: str) -> dict[str, list[list[str]]]:
    """The first table of each multiple-scales section, as printed by the resonance command (a rich table:
    body rows between vertical bars, the header row between heavy bars)."""
    rows, current = {}, None
    for line in output.splitlines():
        m = re.match(r"Fig\. (2[234]):", line)
        if m:
            if m.group(1) != current:
                rows[m.group(1)] = []
            current = m.group(1)
        elif current and line.startswith("\u2502"):
            rows[current].append([c.strip() for c in line.strip("\u2502").split("\u2502")])
        elif not line or line[0] not in "\u250f\u2503\u2521\u2514":
            current = None
    return rows


def _check_peak_amplitudes(output: str) -> None:
    """Peak amplitudes against Nayfeh & Mook, Nonlinear Oscillations (1979), Sec. 4.1: the first-order
    multiple-scales primary resonance of a forced Duffing oscillator peaks at a_p = F/(2 omega0 mu),
    whatever the cubic coefficient. Reproduction set (normalised): omega0 = 1, mu = xi p with
    p = cos(alpha_t), tan(alpha_t) = tan(20 deg)/cos(22 deg); xi = 0.05, f0 = f = 0.3 unless swept; the
    effective forcing F = f - kappa f0."""
    p = math.cos(math.atan(math.tan(math.radians(20.0)) / math.cos(math.radians(22.0))))
    assert abs(p - 0.9308473) < 1e-7
    rows = _mms_rows(output)
    expected = {
        "22": {xi: 0.3 / (2 * xi * p) for xi in (0.05, 0.07, 0.09, 0.12)},
        "23": {f: f / (2 * 0.05 * p) for f in (0.0, 0.1, 0.4, 0.9)},
        "24": {k: (0.3 - k * 0.3) / (2 * 0.05 * p) for k in (0.4, 0.6, 0.8, 1.0)},
    }
    for fig, table in expected.items():
        got = {float(r[0]): float(r[2]) for r in rows[fig]}
        assert set(got) == set(table), (fig, rows[fig])
        for v, a in table.items():
            assert abs(got[v] - a) <= 5e-4 * max(a, 1.0), (fig, v, got[v], a)  # 4 significant digits printed


def test_resonance_command_multiple_scales_sections(tmp_path, monkeypatch):
    """The command's output path, tables, summary and report, with only its multiple-scales part run
    (the numerical cross-validation is the slow test below)."""
    import herringbone.studies.resonance as res

    monkeypatch.setattr(res, "resonance_sections", lambda w, config, bif, fast: res.mms_sections(w, n_grid=40))
    r = runner.invoke(app, ["resonance", "paper", "-o", str(tmp_path), "--fast"])
    assert r.exit_code == 0, r.output
    _check_peak_amplitudes(r.output)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert [s["title"].split(":")[0] for s in summary["sections"]] == ["Fig. 22", "Fig. 23", "Fig. 24"]
    html = (tmp_path / "report.html").read_text()
    assert "Fig. 22" in html and html.rstrip().endswith("</html>")
    for name in ("mms_damping_family", "mms_stiffness_fluctuation_vs_parameter"):
        assert xr.open_dataset(tmp_path / "data" / f"{name}.nc").sizes


@pytest.mark.slow  # about 35 s on the idle 2-core machine since 0.5.0 (2 minutes before): harmonic balance, continuation and the 24-DOF branch
def test_resonance_command_full(tmp_path):
    r = runner.invoke(app, ["resonance", "paper", "-o", str(tmp_path), "--fast"])
    assert r.exit_code == 0, r.output
    _check_peak_amplitudes(r.output)
    text = flat(r.output)
    assert "Train 'paper' (24 DOF): harmonic balance, continuation and Floquet stability" in text
    assert (tmp_path / "report.html").is_file() and (tmp_path / "data" / "gear_hb_branch.nc").is_file()
