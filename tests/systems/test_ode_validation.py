"""ODESystem checks what a user passes before anything runs (the compiled kernel has no bounds checks).

Each bad input below used to run and return numbers read from or written to the wrong memory;
each must now give a ConfigError that names the argument and says what to do.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

from herringbone.analysis.lyapunov import largest_lyapunov
from herringbone.errors import ConfigError
from herringbone.integrate.fixed_step import integrate_rk4
from herringbone.systems.ode import ODESystem

DUFFING_P = [[0.3], [-1.0], [1.0], [0.5], [1.2]]  # delta, alpha, beta, gamma, omega
T = 2 * np.pi / 1.2


@numba.njit
def duffing(t, y, p, dy):
    dy[0] = y[1]
    dy[1] = -p[0] * y[1] - p[1] * y[0] - p[2] * y[0] ** 3 + p[3] * np.cos(p[4] * t)


def duffing_plain(t, y, p, dy):
    dy[0] = y[1]
    dy[1] = -p[0] * y[1] - p[1] * y[0] - p[2] * y[0] ** 3 + p[3] * np.cos(p[4] * t)


@numba.njit
def three_states(t, y, p, dy):
    dy[0] = y[1]
    dy[1] = -y[0]
    dy[2] = -p[0] * y[2]


@numba.njit
def reads_third_state(t, y, p, dy):
    dy[0] = y[1]
    dy[1] = -y[0] - y[2]


@numba.njit
def leaves_dy1(t, y, p, dy):
    dy[0] = y[1]


@numba.njit
def decay_by_length(t, y, p, dy):  # sizes from len(y): correct for any number of state names
    for i in range(len(y)):
        dy[i] = -p[0] * y[i]


@numba.njit
def two_arguments(t, y):
    return y


@numba.njit
def stiff_oscillator(t, y, p, dy):  # x'' = -k x: eigenvalues +- i sqrt(k)
    dy[0] = y[1]
    dy[1] = -p[0] * y[0]


def _refused(*args, **kwargs) -> str:
    with pytest.raises(ConfigError) as e:
        ODESystem(*args, **kwargs)
    return str(e.value)


def test_a_valid_system_passes_and_one_sized_by_len_is_not_flagged():
    s = ODESystem(duffing, DUFFING_P, T, ("x", "v"))
    assert s.n_state == 2 and s.size == 1
    assert ODESystem(decay_by_length, [0.5], 1.0, ("a", "b", "c")).n_state == 3


def test_a_plain_python_function_is_told_to_use_numba_njit():
    text = _refused(duffing_plain, DUFFING_P, T, ("x", "v"))
    assert "f = duffing_plain" in text and "decorate it with numba.njit" in text


def test_a_function_with_the_wrong_signature_is_refused():
    assert "must take four arguments f(t, y, p, dy)" in _refused(two_arguments, [1.0], 1.0, ("x", "v"))


def test_a_parameter_vector_shorter_than_the_function_reads():
    # duffing reads p[0] .. p[4]: four rows miss gamma's frequency p[4]
    text = _refused(duffing, DUFFING_P[:4], T, ("x", "v"))
    assert "params: f reads p[4], but params has 4 rows" in text and "at least 5 parameters" in text
    # two parameters for a function that reads five: p[2] is the first read beyond them
    assert "params: f reads p[2], but params has 2 rows" in _refused(duffing, [0.3, 0.5], T, ("x", "v"))


def test_too_few_state_names_for_what_the_function_writes_or_reads():
    text = _refused(duffing, DUFFING_P, T, ("x",))
    assert "state_names: f writes dy[1], but state_names has 1 name(s)" in text
    assert "f writes dy[2], but state_names has 2 name(s)" in _refused(three_states, [1.0], 1.0, ("x", "v"))
    assert "f reads y[2], but state_names has 2 name(s)" in _refused(reads_third_state, [1.0], 1.0, ("x", "v"))


def test_too_many_state_names_leave_a_derivative_unwritten():
    assert "f never writes dy[1]" in _refused(leaves_dy1, [1.0], 1.0, ("x", "v"))


def test_bad_params_period_and_names():
    assert "params: must be finite" in _refused(duffing, [[0.3], [-1.0], [np.nan], [0.5], [1.2]], T, ("x", "v"))
    assert "period = [nan]: must be positive and finite" in _refused(duffing, DUFFING_P, math.nan, ("x", "v"))
    assert "state_names = 'xv'" in _refused(duffing, DUFFING_P, T, "xv")
    assert "without repeats" in _refused(duffing, DUFFING_P, T, ("x", "x"))


def test_too_few_steps_per_period_are_refused_before_running():
    s = ODESystem(duffing, DUFFING_P, T, ("x", "v"))
    with pytest.raises(ConfigError) as e:
        largest_lyapunov(s, np.array([1.0, 0.0]), steps_per_period=8, periods=10)
    assert "steps_per_period = 8: too few RK4 steps per excitation period (the minimum is 16)" in str(e.value)


def test_steps_below_rk4_stability_of_the_fastest_mode_are_refused():
    """x'' = -1e4 x over a period 2 pi: |lambda| = sqrt(1e4) = 100, so with |lambda| h <= 2 sqrt(2) / 2
    (systems/stepping.py) the minimum is ceil(100 * 2 pi / sqrt(2)) = ceil(444.29) = 445 (hand calculation)."""
    s = ODESystem(stiff_oscillator, [1e4], 2 * np.pi, ("x", "v"))
    y0 = np.array([1.0, 0.0])
    with pytest.raises(ConfigError) as e:
        integrate_rk4(s, y0, steps_per_period=444, transient_periods=0, recorded_periods=1, record_every=1)
    text = str(e.value)
    assert "steps_per_period = 444" in text and "the minimum is 445" in text
    assert s.check_steps(445, y0[:, None]) == 445
    # refused before any compilation or step: the check runs in advance(), ahead of the kernel
    assert s.check_steps(10_000, y0[:, None]) == 445


def test_a_function_is_probed_once_per_sizes(monkeypatch):
    # the probe's verdict for (f, n_par, n_state) is kept: a second system of the same sizes is not probed,
    # other sizes are (and are still refused when wrong)
    from herringbone.systems import ode

    ODESystem(stiff_oscillator, [[1.0, 2.0]], 1.0, ("x", "v"))
    calls = []
    real = ode._probe
    monkeypatch.setattr(ode, "_probe", lambda *a: (calls.append(a[0]), real(*a)))
    ODESystem(stiff_oscillator, [[3.0, 4.0, 5.0]], 2.0, ("x", "v"))
    assert calls == []
    assert "f never writes dy[2]" in _refused(stiff_oscillator, [[1.0]], 1.0, ("x", "v", "w"))
    assert calls == [stiff_oscillator]
