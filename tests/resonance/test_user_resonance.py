"""Harmonic balance of a user ODE written as a numba function (herringbone.resonance.user).

Source of the expected values: the single-harmonic balance of the Duffing oscillator
x'' + delta x' + alpha x + beta x^3 = gamma cos(w t), derived by hand: with x = a cos(w t) + b sin(w t),
A^2 = a^2 + b^2, cos^3 = (3 cos + cos 3)/4, the first-harmonic equations give the frequency-response
relation

    [(alpha - w^2 + 3/4 beta A^2)^2 + (delta w)^2] A^2 = gamma^2        (e.g. Nayfeh & Mook,
    Nonlinear Oscillations, 1979, Sec. 4.1; Kovacic & Brennan, The Duffing Equation, 2011, Ch. 4).

HB with H = 1 is exactly this balance (the AFT with N >= 5 samples integrates a cubic exactly), so
every branch point satisfies it to the Newton tolerance. Solving it for u = w^2 gives, for each A,
u^2 - (2 s - delta^2) u + s^2 - gamma^2 / A^2 = 0 with s = alpha + 3/4 beta A^2: the folds are the
local extrema of w(A) along these two roots, found here by a bounded scalar minimisation (an
independent computation of the branch's turning points). A second implementation: the built-in
:func:`herringbone.resonance.hb.duffing_system` (analytic forces and Jacobian).
"""

from __future__ import annotations

import numba
import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from herringbone.errors import ConfigError
from herringbone.resonance.continuation import continue_branch
from herringbone.resonance.hb import duffing_system, solve_hb
from herringbone.resonance.user import user_second_order
from herringbone.systems.ode import ODESystem

DELTA, ALPHA, BETA, GAMMA = 0.2, 1.0, 1.0, 0.5


@numba.njit
def duffing(t, y, p, dy):  # p = (delta, alpha, beta, gamma, omega)
    dy[0] = y[1]
    dy[1] = -p[0] * y[1] - p[1] * y[0] - p[2] * y[0] ** 3 + p[3] * np.cos(p[4] * t)


@numba.njit
def duffing_jac(t, y, p, J):
    J[0, 0] = 0.0
    J[0, 1] = 1.0
    J[1, 0] = -p[1] - 3.0 * p[2] * y[0] ** 2
    J[1, 1] = -p[0]


def _ode(w=1.2):
    return ODESystem(duffing, params=[DELTA, ALPHA, BETA, GAMMA, w], period=2 * np.pi / w, state_names=("x", "v"))


def _residual(w, A):
    """Relative defect of the single-harmonic frequency-response relation."""
    return ((ALPHA - w**2 + 0.75 * BETA * A**2) ** 2 + (DELTA * w) ** 2) * A**2 / GAMMA**2 - 1.0


def _w_of_A(A, sign):
    s = ALPHA + 0.75 * BETA * A**2
    b = 2 * s - DELTA**2
    disc = b * b - 4 * (s * s - GAMMA**2 / A**2)
    return np.sqrt(0.5 * (b + sign * np.sqrt(disc)))


def _analytic_folds():
    """Local extrema of w(A) on the two roots (the apex, where disc = 0, is a fold in A, not in w)."""
    A = np.linspace(0.05, 3.0, 6000)
    folds = []
    for sign in (1.0, -1.0):
        with np.errstate(invalid="ignore"):
            w = _w_of_A(A, sign)
        ok = np.isfinite(w)
        Aok, wok = A[ok], w[ok]
        d = np.diff(wok)
        for i in np.flatnonzero(np.sign(d[1:]) != np.sign(d[:-1])):
            lo, hi = Aok[i], Aok[i + 2]
            kind = 1.0 if d[i] > 0 else -1.0  # a maximum of w: minimise -w
            r = minimize_scalar(lambda a: -kind * _w_of_A(a, sign), bounds=(lo, hi), method="bounded",
                                options={"xatol": 1e-12})
            folds.append(float(_w_of_A(r.x, sign)))
    return sorted(folds)


@pytest.mark.parametrize("jac", [None, duffing_jac], ids=["finite-differences", "user-jacobian"])
def test_single_harmonic_branch_satisfies_the_frequency_response_relation(jac):
    system = user_second_order(_ode(), frequency_param=4, jacobian=jac)
    br = continue_branch(system, 0.5, 2.5, 1, N=16, max_step=0.05)
    assert br.success, br.message
    coef = br.coefficients.reshape(len(br.w), 3)
    assert np.abs(coef[:, 0]).max() < 1e-10  # no constant harmonic on the symmetric branch
    A = np.hypot(coef[:, 1], coef[:, 2])
    assert np.abs(_residual(br.w, A)).max() < 1e-8
    assert A.max() > 1.0  # the branch climbs the hardening resonance peak
    folds = sorted(f["w"] for f in br.folds)
    np.testing.assert_allclose(folds, _analytic_folds(), rtol=0, atol=1e-10)


def test_multi_harmonic_branch_equals_the_builtin_duffing():
    """H = 5: the user system (finite-difference Jacobian) and the built-in duffing_system give the same
    branch, point by point, and the same refined folds (the FD Jacobian only steers Newton and the tangent)."""
    ref = continue_branch(duffing_system(DELTA, ALPHA, BETA, GAMMA), 0.5, 2.5, 5, N=48, max_step=0.05)
    got = continue_branch(user_second_order(_ode(), frequency_param=4), 0.5, 2.5, 5, N=48, max_step=0.05)
    assert ref.success and got.success
    assert len(got.w) == len(ref.w)
    np.testing.assert_allclose(got.w, ref.w, rtol=0, atol=1e-9)
    np.testing.assert_allclose(got.coefficients, ref.coefficients, rtol=0, atol=1e-8)
    np.testing.assert_allclose([f["w"] for f in got.folds], [f["w"] for f in ref.folds], rtol=0, atol=1e-10)
    assert len(got.folds) == 2


def test_bad_user_systems_are_refused():
    with pytest.raises(ConfigError, match=r"frequency_param = 7: must be the index in \[0, 4\]"):
        user_second_order(_ode(), frequency_param=7)
    with pytest.raises(ConfigError, match=r"params\[3\] = 0.5 is not the excitation angular frequency"):
        user_second_order(_ode(), frequency_param=3)

    @numba.njit
    def first_order(t, y, p, dy):  # not y = (q, q'): dy[0] is not y[1]
        dy[0] = -y[0] + y[1]
        dy[1] = -y[1] + p[0] * np.cos(p[1] * t)

    ode = ODESystem(first_order, params=[1.0, 2.0], period=np.pi, state_names=("a", "b"))
    with pytest.raises(ConfigError, match=r"second-order form y = \(q, dq/dt\) with dy\[i\] = y\[1 \+ i\]"):
        user_second_order(ode, frequency_param=1)

    def plain(t, y, p, J):
        J[:, :] = 0.0

    with pytest.raises(ConfigError, match="jacobian = plain: a plain Python function"):
        user_second_order(_ode(), frequency_param=4, jacobian=plain)
