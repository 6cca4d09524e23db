"""The compiled scalar law of the one-DOF oscillators (herringbone.resonance.scalar_oscillator): its flow and
monodromy against the NumPy RK4 of the Floquet module on the same system (a second implementation, the one
used before), against the matrix exponential of a linear oscillator (analytic), and its guard on divergence."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.linalg import expm

from herringbone.resonance.floquet import _integrate
from herringbone.resonance.hb import SecondOrderSystem, dead_zone_system, duffing_system
from herringbone.resonance.scalar_oscillator import ScalarLaw, variational_flow

SYSTEMS = {
    "duffing": duffing_system(0.2, 1.0, 0.5, 0.4),
    "dead zone, modulated": dead_zone_system(0.05, 0.93, 0.3, 0.1, kappa=0.2, backlash=1.0),
}


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_compiled_flow_equals_the_numpy_rk4(name):
    """Orbits and monodromy matrices of 7 random states at 7 frequencies: the compiled law and the NumPy RK4 of
    the same system's callables (scalar_law removed) take the same RK4 steps, so they agree to round-off."""
    system = SYSTEMS[name]
    rng = np.random.default_rng(3)
    w = rng.uniform(0.4, 1.4, 7)
    y0 = rng.normal(0.0, 1.5, (2, 7))
    y0[0] += system.q_static[0] if system.q_static is not None else 0.0
    YT, Phi = _integrate(system, w, y0, 2, 300)
    Yn, Phin = _integrate(dataclasses.replace(system, scalar_law=None), w, y0, 2, 300)
    assert_allclose(YT, Yn, rtol=1e-12, atol=1e-12 * np.abs(Yn).max())
    assert_allclose(Phi, Phin, rtol=1e-11, atol=1e-11 * np.abs(Phin).max())


def test_cubic_fit_law_equals_its_callables():
    """The study's cubic fit (c, a1, a3, f0, f) as a SecondOrderSystem with and without its law."""
    from herringbone.studies.resonance import _cubic_system

    system = _cubic_system(0.05, 0.93, 0.3, 0.1, 0.4, 0.2)
    w = np.array([0.7, 0.9, 1.1])
    y0 = np.array([[0.5, -0.2, 1.1], [0.1, 0.3, -0.4]])
    YT, Phi = _integrate(system, w, y0, 1, 256)
    Yn, Phin = _integrate(dataclasses.replace(system, scalar_law=None, batch_w=True), w, y0, 1, 256)
    assert_allclose(YT, Yn, rtol=1e-12, atol=1e-13)
    assert_allclose(Phi, Phin, rtol=1e-11, atol=1e-13)


def test_linear_monodromy_is_the_matrix_exponential():
    """x'' + c x' + k x = f cos(w t): the monodromy is expm(A T) with A = [[0, 1], [-k, -c]] whatever the forcing
    (analytic). RK4's error is of fourth order: below 1e-8 with 512 steps per period, and 16 times smaller (within
    14-18) with twice the steps."""
    law = ScalarLaw(c=0.1, k=1.3, f=0.7)
    w = np.array([0.8, 1.2])
    A = np.array([[0.0, 1.0], [-1.3, -0.1]])
    exact = np.stack([expm(A * 2 * np.pi / wj) for wj in w])
    err = [np.abs(variational_flow(law, w, np.zeros((2, 2)), 1, n)[1] - exact).max(axis=(1, 2)) for n in (512, 1024)]
    assert np.all(err[0] < 1e-8)
    assert np.all((err[0] / err[1] > 14.0) & (err[0] / err[1] < 18.0))


def test_a_diverging_orbit_is_nan_not_a_partial_flow():
    """A strongly unstable law (k = -1e12, 16 steps) overflows; the flow must be NaN, never the state where the
    loop stopped."""
    YT, Phi = variational_flow(ScalarLaw(k=-1e12), np.array([1.0]), np.array([[1.0], [0.0]]), 1, 16)
    assert np.isnan(YT).all() and np.isnan(Phi).all()


def test_scalar_law_needs_one_dof_of_unit_mass():
    def nl(psi, q, v, w):
        return 0 * q

    with pytest.raises(ValueError, match="scalar_law describes one DOF of unit mass"):
        SecondOrderSystem(M=[[2.0]], C=[[0.0]], K=[[1.0]], nonlinear=nl, jacobian=nl, forcing=nl,
                          scalar_law=ScalarLaw(k=1.0))
