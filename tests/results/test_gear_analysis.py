"""The analysis layer on the gear model: spectra of known states, classification, symmetry, sweep directions."""

from __future__ import annotations

import numpy as np
import pytest

from herringbone.config.run import as_run_config
from herringbone.integrate.fixed_step import integrate_dop853, integrate_rk4
from herringbone.results.bifurcation import bifurcation
from herringbone.results.response import response
from herringbone.systems.train_batch import train_batch
from herringbone.systems.train_statics import static_equilibrium
from tests.conftest import variant

# frozen cage (so strict period-1 exists) and a TE amplitude of 0.2 um (model-notes §6.5)
BASE = {"bearings.cage": "frozen", "mesh.te_amplitude_um": 0.2}


def test_period_one_state_peaks_at_the_excitation_frequency():
    r = response(variant(**BASE, **{"excitation.frequency_ratio": 2.2}), transient_periods=400, recorded_periods=100,
                 lyapunov=False)
    assert r.regime == "P1"
    f_peak, _ = r.dominant_frequencies(helix="main.1", n=1)[0]
    f_exc = 2.2 / (2 * np.pi)  # cycles per unit tau (model-notes §6.1: the paper's "0.35" at omega_e = 2.2)
    assert abs(f_peak - f_exc) <= 0.5 / (100 * 2 * np.pi / 2.2)  # within half a bin


def _dop853_strobe(w, periods=20):
    """Stroboscopic mesh deflections (line 1) of a second integrator: a different RK4 step (128 per
    period, not the default 256) for 400 transient periods from the static equilibrium, then
    ``periods`` periods of SciPy's adaptive DOP853 (rtol 1e-9) on the compiled right-hand side."""
    spec = as_run_config(variant(**BASE, **{"excitation.frequency_ratio": w})).spec()
    batch = train_batch([spec])
    tr = integrate_rk4(batch, static_equilibrium(spec).state, steps_per_period=128, transient_periods=400,
                       recorded_periods=1, record_every=128)
    dp = integrate_dop853(batch, tr.y[-1][:, 0], steps_per_period=128, transient_periods=0, recorded_periods=periods,
                          record_every=128, rtol=1e-9, atol=1e-9)
    assert dp.success, dp.message
    n = spec.n_dof
    y = dp.y[:, :, 0].T  # (2 n, records)
    return spec.observe_dynamic(dp.psi, y[:n], y[n:])["helical_mesh"]["dynamic_te"][0]  # G q of helix 1


def test_period_two_state_is_classified_and_has_the_half_frequency():
    """omega_e = 1.2 is period 2 by a second integrator (DOP853 after an RK4 transient at another
    step): its stroboscopic points repeat every second period (to 5e-6 of their spread over the last
    8 periods, the remnant of the transient from the RK4 start, which shrinks every period) and
    alternate between two values 0.5 apart; the response's stroboscopic points are those two values."""
    strobe = _dop853_strobe(1.2)
    rep = np.abs(strobe[2:] - strobe[:-2])
    assert rep[-6:].max() < 5e-6 * np.ptp(strobe) and rep[-6:].max() < rep[:6].max()
    assert np.abs(strobe[1:] - strobe[:-1]).min() > 0.3
    r = response(variant(**BASE, **{"excitation.frequency_ratio": 1.2}), transient_periods=400, recorded_periods=100,
                 lyapunov=False)
    assert r.regime == "P2"
    x_strobe = r.dataset.poincare.sel(helix="main.1").values[:, 0]
    np.testing.assert_allclose(np.sort(x_strobe[-2:]), np.sort(strobe[-2:]), rtol=0, atol=1e-4 * np.ptp(strobe))
    ds = r.dataset
    f_half = 1.2 / (4 * np.pi)
    k = int(np.argmin(np.abs(ds.frequency.values - f_half)))
    amp = ds.spectrum.sel(helix="main.1").values
    assert abs(ds.frequency.values[k] - f_half) < 1e-9
    assert amp[k] > 0.05 * amp.max()  # a real subharmonic line, not leakage
    # the stroboscopic points alternate between two distinct clusters
    pts = ds.poincare.sel(helix="main.1").values
    assert np.abs(pts[1::2] - pts[::2][: len(pts[1::2])]).max() > 1e-2


def test_sweep_symmetric_lines_and_up_down_agree_where_unique():
    vals = np.linspace(1.9, 2.5, 8)  # period-1 region: a unique attractor
    r = bifurcation(variant(**BASE), "frequency", vals, transient_periods=400, recorded_periods=40,
                    steps_per_period=128, lanes=4)
    ds = r.dataset
    # the paper's two helices are mirror images with equal phases: equal deflections (to round-off)
    np.testing.assert_allclose(ds.poincare_delta.sel(helix="main.1").values,
                               ds.poincare_delta.sel(helix="main.2").values, atol=1e-10)
    assert set(ds.regime.values.ravel()) == {"P1"}
    up = ds.poincare_delta.sel(direction="up", helix="main.1").values
    down = ds.poincare_delta.sel(direction="down", helix="main.1").values
    np.testing.assert_allclose(up, down, atol=1e-4 * np.abs(up).max())
    assert len(r.hysteresis()) == 0
    table = r.regime_table()
    assert "P1" in table


def test_bad_sweep_parameter_is_named():
    from herringbone.errors import ConfigError

    with pytest.raises(ConfigError) as e:
        bifurcation(variant(), "mesh.damping_ratoi", [0.1, 0.2], transient_periods=1, recorded_periods=1)
    assert "did you mean" in str(e.value)
    with pytest.raises(ConfigError) as e:
        bifurcation(variant(), "mesh_damping", [-0.1, 0.2], transient_periods=1, recorded_periods=1)
    assert "mesh.damping_ratio = -0.1" in str(e.value)
