"""Order analysis of a simulation (issue 10, "Order analysis"): spectra in Hz and in orders of the input shaft.

Sources of the expected numbers:

* Synthetic signals: a sum of sinusoids A_j sin(2 pi o_j f_1 t + phi_j) of known orders o_j and amplitudes
  A_j; over a record of a whole number of cycles of every component the DFT of a sinusoid is one line
  (orthogonality of the DFT basis), so each order reads A_j to round-off and every other bin zero. An off-bin
  sinusoid under a Hann window reads at least 0.849 A in its nearest bin (the Hann window's scalloping loss
  of 1.42 dB: F. J. Harris, "On the use of windows for harmonic analysis with the discrete Fourier
  transform", Proc. IEEE 66(1), 1978, table 1).
* The paper configuration: pinion z_1 = 22 (read from the configuration), so the mesh order per pinion
  (input shaft) revolution is 22 and the input shaft frequency is f_m / 22 (gear kinematics). With the
  frozen cage at omega_e = 0.3 the teeth stay in contact and the steady motion is period-1 (the period of
  the mesh), so its spectrum over whole mesh periods holds only the multiples of the mesh order
  (Fourier series of a periodic function). The amplitude of the first mesh order is checked against a
  direct projection 2 |mean(x exp(-2 pi i f_m t))| (a second method, no FFT).
* The rotating cage: the varying compliance of a radially loaded ball bearing with Z balls, outer ring fixed,
  repeats at the ball-pass order BPFO = Z/2 (1 - D cos(alpha)/d_m) times its shaft's order (Harris &
  Kotzalas, Rolling Bearing Analysis, 5th ed., vol. 1, ch. 7), computed here by hand from the bearing's
  dimensions in the configuration; the wheel shaft turns at z_1/z_2 of the input shaft.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from herringbone.analysis.orders import OrderReference, order_spectrum
from herringbone.analysis.spectra import Spectrum
from herringbone.config.run import load_run
from herringbone.errors import ConfigError
from herringbone.results.simulation import simulate

PAPER = {"excitation.frequency_ratio": 0.3}


@pytest.fixture(scope="module")
def frozen():
    run = load_run("paper", {**PAPER, "bearings.cage": "frozen"})
    return simulate(run, transient_periods=300, recorded_periods=20, steps_per_period=128, record_every=1)


@pytest.fixture(scope="module")
def rotating():
    run = load_run("paper", {**PAPER, "bearings.cage": "rotating"})
    return simulate(run, transient_periods=300, recorded_periods=200, steps_per_period=128, record_every=1)


# ------------------------------------------------------------------ synthetic signals
F_IN = 25.0  # input shaft frequency [Hz]
MESH_ORDER = 22.0
COMPONENTS = [(1.5, 0.7e-6, 0.3), (7.0, 0.2e-6, 1.1), (22.0, 1.3e-6, -0.4), (44.0, 0.05e-6, 2.0)]  # order, A [m], phase


def _synthetic(components, samples_per_mesh=64, mesh_periods=44.37, mean=5e-6, t0=0.3):
    """Two elements ('a': the components, 'b': twice them) sampled over a non-whole number of mesh periods."""
    dt = 1.0 / (MESH_ORDER * F_IN * samples_per_mesh)
    t = t0 + dt * np.arange(int(mesh_periods * samples_per_mesh))
    x = mean + sum(a * np.sin(2 * np.pi * o * F_IN * t + p) for o, a, p in components)
    ds = xr.Dataset({"signal": (("time", "mesh"), np.stack([x, 2 * x], axis=1), {"units": "m"})},
                    coords={"time": ("time", t, {"units": "s"}), "mesh": ["a", "b"]})
    return ds


def _reference(excitation=(MESH_ORDER,), lines=(("a x1", "mesh", MESH_ORDER), ("a x2", "mesh", 2 * MESH_ORDER))):
    return OrderReference(input_frequency_hz=F_IN, mesh_period_s=1.0 / (MESH_ORDER * F_IN), lines=tuple(lines),
                          excitation_orders=tuple(excitation))


def test_synthetic_orders_and_amplitudes_are_exact_over_whole_periods():
    s = order_spectrum(_synthetic(COMPONENTS), "signal", _reference())
    # the last 44 whole mesh periods are kept: 44/22 = 2 input revolutions, 0.5 orders per bin
    assert s.attrs["periods"] == 44 and s.attrs["window"] == "rectangular"
    assert s.attrs["resolution_order"] == pytest.approx(0.5, rel=1e-12)
    assert s.attrs["record_s"] == pytest.approx(2.0 / F_IN, rel=1e-12)
    np.testing.assert_allclose(s.order.values, 0.5 * np.arange(s.sizes["order"]), rtol=0, atol=1e-9)
    np.testing.assert_allclose(s.frequency.values, s.order.values * F_IN, rtol=1e-14)
    for factor, name in ((1.0, "a"), (2.0, "b")):
        amp = s.amplitude.sel(mesh=name).values
        want = np.zeros_like(amp)
        for o, a, _ in COMPONENTS:
            want[int(round(o / 0.5))] = factor * a
        np.testing.assert_allclose(amp, want, rtol=0, atol=1e-12 * 1.3e-6)
        assert float(s["mean"].sel(mesh=name)) == pytest.approx(factor * 5e-6, rel=1e-12)
    np.testing.assert_allclose(s.line_amplitude.sel(mesh="a").values, [1.3e-6, 0.05e-6], rtol=1e-12)
    assert s.amplitude.attrs["units"] == "m"


def test_an_incommensurate_excitation_selects_the_hann_window():
    bpfo = 8 * (1 - 10 / 65)  # an order that is not a multiple of the 0.5-order bins
    ref = _reference(excitation=(MESH_ORDER, bpfo), lines=(("A BPFO", "ball_pass_outer", bpfo),))
    s = order_spectrum(_synthetic([(bpfo, 1e-6, 0.7)], mean=0.0), "signal", ref, element="a")
    assert s.attrs["window"] == "hann" and "mesh" not in s.amplitude.dims
    # Hann scalloping loss (Harris 1978): an off-bin line reads between 0.849 A and A
    assert 0.8488e-6 <= float(s.line_amplitude.sel(line="A BPFO")) <= 1e-6 * (1 + 1e-12)
    rect = order_spectrum(_synthetic([(bpfo, 1e-6, 0.7)], mean=0.0), "signal", ref, element="a", window="rectangular")
    assert rect.attrs["window"] == "rectangular"
    assert float(rect.line_amplitude.sel(line="A BPFO")) < float(s.line_amplitude.sel(line="A BPFO"))


# ------------------------------------------------------------------ the paper's transmission
def test_frozen_cage_dte_peaks_at_multiples_of_the_mesh_order(frozen):
    z1 = frozen.config.flat.gears.teeth_pinion
    assert z1 == 22
    s = frozen.order_spectrum("dynamic_te")
    assert s.attrs["window"] == "rectangular" and s.attrs["periods"] == 20
    f_m = 1.0 / (2 * np.pi / frozen.config.spec().scales.omega_m)  # mesh frequency [Hz]
    assert s.attrs["input_frequency_hz"] == pytest.approx(f_m / z1, rel=1e-12)
    assert s.attrs["input_speed_rpm"] == pytest.approx(60 * f_m / z1, rel=1e-12)
    res = s.attrs["resolution_order"]
    assert res == pytest.approx(z1 / 20, rel=1e-12)
    for helix in s.helix.values:
        amp = s.amplitude.sel(helix=helix)
        peaks = Spectrum(s.order.values, amp.values).peaks(n=10, min_relative=1e-6)
        assert len(peaks) >= 4
        assert peaks.frequency[0] == pytest.approx(z1, abs=0.5 * res)  # the largest: the first mesh order
        k = np.round(peaks.frequency / z1)
        np.testing.assert_allclose(peaks.frequency, k * z1, rtol=0, atol=0.5 * res)
        harmonic = np.isclose(s.order.values / z1, np.round(s.order.values / z1), atol=1e-9)
        assert amp.values[~harmonic].max() < 1e-8 * amp.values.max()  # period-1: nothing between the harmonics
        x = frozen.dataset.dynamic_te.sel(helix=helix).values
        t = frozen.dataset.time.values
        direct = 2 * abs(np.mean(x * np.exp(-2j * np.pi * f_m * t)))
        assert float(s.line_amplitude.sel(helix=helix, line="main x1")) == pytest.approx(direct, rel=1e-9)
    assert s.amplitude.attrs["units"] == "m"


def test_rotating_cage_bearing_force_shows_the_ball_pass_order(rotating):
    train = rotating.config.train
    flat = rotating.config.flat
    s = rotating.order_spectrum("bearing_force")
    assert s.attrs["window"] == "hann"  # the ball-pass orders are not commensurate with the mesh
    res = s.attrs["resolution_order"]
    mean = np.hypot(*s["mean"].transpose("component", "bearing").values)
    loaded = str(s.bearing.values[int(np.argmax(mean))])  # the loaded bearing: largest mean reaction
    shaft_order = {"A": 1.0, "B": flat.gears.teeth_pinion / flat.gears.teeth_gear}  # pinion; wheel z1/z2
    for name in (loaded, "B1"):
        b = next(b for b in train.ball_bearings if b.name == name)
        gamma = b.ball_diameter_mm * math.cos(math.radians(b.contact_angle_deg)) / b.pitch_diameter_mm
        bpfo = b.n_balls / 2 * (1 - gamma) * shaft_order[name[0]]
        assert float(s.line_order.sel(line=f"{name} BPFO")) == pytest.approx(bpfo, rel=1e-12)
        band = s.order.values < 0.5 * 22  # below half the mesh order
        for comp in ("x", "y"):
            amp = s.amplitude.sel(bearing=name, component=comp).values[band]
            top = Spectrum(s.order.values[band], amp).peaks(n=1)
            assert top.frequency[0] == pytest.approx(bpfo, abs=res)  # the largest peak there, within a bin
    assert loaded in ("A1", "A2")  # the pinion's bearings carry the larger share (paper configuration)


# ------------------------------------------------------------------ bad input and figures
@pytest.mark.parametrize("kwargs, words", [
    ({"variable": "mesh_tee"}, ["variable = 'mesh_tee'", "mesh_te", "bearing_force", "dynamic_te"]),
    ({"variable": "bearing_force", "element": "C1"}, ["element = 'C1'", "bearing", "A1, A2, B1, B2"]),
    ({"variable": "dynamic_te", "element": ["main.1", "main.3"]}, ["element = ", "helix", "main.1, main.2"]),
    ({"variable": "mesh_te", "window": "no-such-window"}, ["window = 'no-such-window'", "auto", "hann"]),
    ({"variable": "mesh_te", "whole": "cage"}, ["whole = 'cage'", "'mesh' or 'shaft'"]),
    ({"variable": "mesh_te", "mesh_harmonics": 0}, ["mesh_harmonics = 0", "integer from 1 to 20"]),
])
def test_bad_input_names_the_argument_and_the_choices(frozen, kwargs, words):
    with pytest.raises(ConfigError) as err:
        frozen.order_spectrum(**kwargs)
    for w in words:
        assert w in str(err.value)


def test_a_record_shorter_than_one_period_is_refused():
    ds = _synthetic(COMPONENTS, mesh_periods=0.5)
    with pytest.raises(ConfigError, match="less than one mesh period"):
        order_spectrum(ds, "signal", _reference())


def test_non_finite_records_are_refused():
    ds = _synthetic(COMPONENTS)
    ds["signal"][-3, 1] = np.nan
    with pytest.raises(ConfigError, match="variable = 'signal': the record holds NaN"):
        order_spectrum(ds, "signal", _reference())
    assert order_spectrum(ds, "signal", _reference(), element="a").attrs["periods"] == 44  # the finite element


def test_whole_shaft_revolutions():
    ds = _synthetic(COMPONENTS, mesh_periods=50.0)  # 50/22 = 2.27 input revolutions
    by_mesh = order_spectrum(ds, "signal", _reference(), element="a")
    assert by_mesh.attrs["periods"] == 50 and by_mesh.attrs["resolution_order"] == pytest.approx(22 / 50, rel=1e-12)
    s = order_spectrum(ds, "signal", _reference(), element="a", whole="shaft")
    assert s.attrs["periods"] == 2 and s.attrs["resolution_order"] == pytest.approx(0.5, rel=1e-12)
    for o, a, _ in COMPONENTS:  # order 1.5 is on a bin of 2 revolutions, not of 50 mesh periods
        assert float(s.amplitude.sel(order=o, method="nearest")) == pytest.approx(a, rel=1e-12)


def test_less_than_one_revolution_is_refused(frozen):
    with pytest.raises(ConfigError, match="less than one shaft period"):  # 20 mesh periods: 20/22 revolution
        frozen.order_spectrum("mesh_te", whole="shaft")


def test_the_figure_labels_units_and_lines(frozen, rotating):
    fig = frozen.plot_order_spectrum("dynamic_te")
    ax = fig.axes[0]
    assert ax.get_ylabel().endswith("[um]")
    peak = max(line.get_ydata().max() for line in ax.lines if line.get_label().startswith("main."))
    assert peak == pytest.approx(float(frozen.order_spectrum("dynamic_te").amplitude.max()) * 1e6, rel=1e-12)
    fig = rotating.plot_order_spectrum("bearing_force", max_order=30.0)
    ax = fig.axes[0]
    assert ax.get_ylabel().endswith("[N]") and "order" in ax.get_xlabel()
    styles = {line.get_label(): (line.get_color(), line.get_linestyle()) for line in ax.lines}
    assert styles["mesh"] == ("tab:red", "-")
    assert styles["ball pass outer"][1] == "--" and styles["cage"][1] == "--"
    labels = {n for t in ax.texts for n in t.get_text().strip().split(", ")}
    assert {"main x1", "A1 BPFO", "A2 BPFO", "B1 FTF"} <= labels and "main x2" not in labels  # 44 > max_order
