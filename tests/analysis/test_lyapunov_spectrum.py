"""Lyapunov spectra (QR method on finite-difference tangent flows) on systems with known answers.

Tolerances: for the chaotic Lorenz attractor, three standard errors of the block means of the run
(the statistical error of a run of this length); for the sum of all exponents of a flow with
constant divergence, the RK4 truncation of ln det (module text of each test); for a linear system,
ln cond(V) / (N T) after N periods (see tests/analysis/test_lyapunov.py).
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from herringbone.analysis.lyapunov import kaplan_yorke_dimension, largest_lyapunov, lyapunov_spectrum
from herringbone.errors import ConfigError
from herringbone.systems.ode import ODESystem

from .flows import forced_linear, lorenz


SIGMA, RHO, BETA = 10.0, 28.0, 8.0 / 3.0


def _lorenz_system(n_points=1):
    return ODESystem(lorenz, params=np.tile([[SIGMA], [RHO], [BETA]], (1, n_points)), period=0.5,
                     state_names=("x", "y", "z"))


def test_lorenz_spectrum_matches_published_values_and_exact_sum():
    """sigma = 10, rho = 28, beta = 8/3: (0.9056, 0, -14.5723) (Sprott, Chaos and Time-Series Analysis,
    2003, table of Lyapunov exponents of common systems); tolerance three standard errors of the 20
    block means of this 1000-time-unit run.

    The divergence of the Lorenz flow is the constant -(sigma + 1 + beta) = -13.6667, so the sum of the
    three exponents is exactly that (Liouville). The only error is the RK4 step's: its stability function
    R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24 gives ln R(h mu) - h mu = -(h mu)^5/120 + O(h^6) per eigenvalue
    mu of the Jacobian per step, 1.7e-5 per unit time for mu = lambda_3 and h = 0.005; the tolerance is
    three times that (the Jacobian's eigenvalues along the orbit exceed their mean at times).
    """
    r = lyapunov_spectrum(_lorenz_system(), np.array([1.0, 1.0, 20.0]), k=3, steps_per_period=100, renorm_every=20,
                          transient_periods=100, periods=2000, n_blocks=20)
    assert r.success.all(), r.message
    lam, err = r.exponents[:, 0], r.error[:, 0]
    assert np.all((err > 0) & (err < 0.02)), err
    np.testing.assert_array_less(np.abs(lam - [0.9056, 0.0, -14.5723]), 3 * err)
    h = 0.5 / 100
    assert abs(r.total[0] + (SIGMA + 1 + BETA)) < 3 * (h * 14.5723) ** 5 / 120 / h, r.total
    # Kaplan-Yorke: 2 + (l1 + l2) / |l3| = 2.0621 for the published values
    assert r.kaplan_yorke[0] == pytest.approx(2 + (lam[0] + lam[1]) / abs(lam[2]), rel=1e-12)
    assert abs(r.kaplan_yorke[0] - (2 + 0.9056 / 14.5723)) < 3 * (err[0] + err[1]) / 14.5


def test_linear_oscillator_spectrum_is_exact():
    """x'' + d x' + x = cos(1.3 t): the exponents are the real parts of the eigenvalues of
    A = [[0, 1], [-1, -d]]: -d/2 twice when underdamped (d = 0.2), -d/2 +- sqrt(d^2/4 - 1) when
    overdamped (d = 2.5: -0.5 and -2). After N periods the QR estimate of the largest is within
    ln cond(V) / (N T) of it (V the eigenvectors of A); the sum is the trace -d to rounding (finite
    differences are exact for a linear system) and RK4's (h mu)^5/120 per step (about 1e-7 here)."""
    d = np.array([0.2, 2.5])
    N, w, spp = 200, 1.3, 128
    T = 2 * np.pi / w
    sys = ODESystem(forced_linear, params=np.stack([d, np.ones(2), np.full(2, w)]), period=T, state_names=("x", "v"))
    r = lyapunov_spectrum(sys, np.zeros(2), k=2, steps_per_period=spp, renorm_every=16, periods=N)
    assert r.success.all()
    for i, di in enumerate(d):
        ev, V = np.linalg.eig(np.array([[0.0, 1.0], [-1.0, -di]]))
        exact = np.sort(ev.real)[::-1]
        bound = math.log(np.linalg.cond(V)) / (N * T) + 1e-6
        np.testing.assert_allclose(r.exponents[:, i], exact, rtol=0, atol=bound)
        assert abs(r.total[i] + di) < 1e-6, (di, r.total[i])
    assert r.kaplan_yorke == pytest.approx([0.0, 0.0])  # all exponents negative: a point attractor


def test_spectrum_of_a_point_does_not_depend_on_its_batch():
    """Reductions in a fixed order: a point alone and among others gives the same bits."""
    y0 = np.array([[1.0, -3.0, 0.5], [1.0, 2.0, 0.1], [20.0, 25.0, 30.0]])
    kw = dict(k=3, steps_per_period=50, periods=20, n_blocks=4)
    alone = lyapunov_spectrum(_lorenz_system(1), y0[:, 1], **kw)
    batch = lyapunov_spectrum(_lorenz_system(3), y0, **kw)
    np.testing.assert_array_equal(batch.history[:, :, 1], alone.history[:, :, 0])


def test_kaplan_yorke_dimension_by_hand():
    """D = j + S_j / |l_{j+1}|: (1, 0, -2) -> 2 + 1/2; (0.5, -1, -3) -> 1.5; (-1, -2, -3) -> 0; (1, 1, -0.5) -> undetermined."""
    got = kaplan_yorke_dimension(np.array([[1.0, 0.5, -1.0, 1.0], [0.0, -1.0, -2.0, 1.0], [-2.0, -3.0, -3.0, -0.5]]))
    np.testing.assert_allclose(got[:3], [2.5, 1.5, 0.0])
    assert np.isnan(got[3])


@pytest.mark.parametrize("option, value, text", [
    ("k", 4, "k = 4: must be an integer in [1, 3]"),
    ("renorm_every", 7, "renorm_every = 7: must be a positive integer dividing steps_per_period = 50"),
    ("periods", 3, "periods = 3: must be an integer >= n_blocks = 10"),
    ("d0", 0.5, "d0 = 0.5: must lie in (0, 1e-2)"),
    ("y0", np.zeros(2), "y0: shape (2,); must be (3,) or (3, 1) (n_state, P)"),
    ("transient_periods", -1, "transient_periods = -1: must be an integer >= 0"),
])
def test_bad_options_are_refused_by_name(option, value, text):
    kw = dict(y0=np.array([1.0, 1.0, 20.0]), k=2, steps_per_period=50, periods=20)
    kw[option] = value
    with pytest.raises(ConfigError, match=re.escape(text)):
        lyapunov_spectrum(_lorenz_system(), **kw)


def test_gear_spectrum_leading_exponent_agrees_with_the_two_trajectory_method():
    """Gear model (frozen cage, TE 0.2 um, omega_e = 1.4, from the static equilibrium after 200 periods):
    the first exponent of the spectrum (k = 3, rigid rotation projected out, its own random directions:
    seed 1) and the two-trajectory largest exponent (seed 0) estimate the same number; they agree within
    three combined standard errors of this short (100-period) run."""
    from herringbone.config.run import load_run
    from herringbone.systems.train_batch import train_batch
    from herringbone.systems.train_statics import static_equilibrium

    spec = load_run("paper", {"bearings.cage": "frozen", "mesh.te_amplitude_um": 0.2,
                              "excitation.frequency_ratio": 1.4}).spec()
    batch = train_batch([spec])
    assert batch.neutral_directions() is not None
    y0 = static_equilibrium(spec).state
    kw = dict(steps_per_period=128, transient_periods=200, periods=100)
    one = largest_lyapunov(batch, y0, **kw)
    spec = lyapunov_spectrum(batch, y0, k=3, seed=1, **kw)
    assert one.success.all() and spec.success.all()
    assert spec.exponents.shape == (3, 1) and spec.history.shape == (100, 3, 1)
    diff = abs(spec.exponents[0, 0] - one.exponent[0])
    assert diff < 3 * math.hypot(spec.error[0, 0], one.error[0]), (spec.exponents[:, 0], one.exponent, spec.error)
    with pytest.raises(ConfigError, match=r"k = 47: must be an integer in \[1, 46\] \(48 states less 2 neutral"):
        lyapunov_spectrum(batch, y0, k=47, steps_per_period=128, periods=20)
