"""The settling test for motion locked to the excitation with a modulation (analysis/settle.py).

Source of truth: the exact solution of a linear oscillator forced at two incommensurate frequencies,
x'' + 2 zeta x' + x = cos(t) + eps cos(w2 t), sampled once per excitation period 2 pi. Its samples are the
steady-state part x_p(2 pi k) = C + B cos(2 pi nu k + phi) (nu = w2, cycles per excitation period: a
closed curve of the forcing phase) plus the free remnant exp(-zeta t)(a cos(w_d t) + b sin(w_d t)) fixed
by the initial state, all in closed form. The test must not pass while the remnant is larger than the
tolerance, and must pass soon after it has decayed below it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from herringbone.analysis.settle import modulated_window, settled_modulated, settled_period

ZETA, EPS, W2 = 0.02, 0.3, math.sqrt(2.0) - 1.0  # nu = 0.4142 cycles per excitation period


def _steady(t, w, amp):
    """x_p of x'' + 2 zeta x' + x = amp cos(w t): H cos(w t - phase)."""
    h = amp / complex(1.0 - w * w, 2.0 * ZETA * w)
    return (h * np.exp(1j * w * t)).real, (1j * w * h * np.exp(1j * w * t)).real


def _samples(k_max: int, x0: float = 2.0, v0: float = 0.0):
    """Exact samples at t = 2 pi k, k = 0..k_max-1, and the remnant's envelope at each."""
    t = 2.0 * math.pi * np.arange(k_max)
    wd = math.sqrt(1.0 - ZETA**2)
    xp0 = _steady(0.0, 1.0, 1.0)[0] + _steady(0.0, W2, EPS)[0]
    vp0 = _steady(0.0, 1.0, 1.0)[1] + _steady(0.0, W2, EPS)[1]
    a = x0 - xp0
    b = (v0 - vp0 + ZETA * a) / wd
    remnant = np.exp(-ZETA * t) * (a * np.cos(wd * t) + b * np.sin(wd * t))
    x = _steady(t, 1.0, 1.0)[0] + _steady(t, W2, EPS)[0] + remnant
    return x[:, None], np.exp(-ZETA * t) * math.hypot(a, b)


def test_passes_only_once_the_remnant_is_below_the_tolerance_and_soon_after():
    x, envelope = _samples(600)
    span = float(np.ptp(x[-200:]))
    rtol = 1e-3
    tol = rtol * span
    nus = np.array([W2])
    w = modulated_window(nus, 1)
    passed = next(k for k in range(3 * w, 600) if settled_modulated(x[:k], span, nus, rtol=rtol, max_period=16))
    # when it passes, the true remnant at the newest sample is within the tolerance ...
    assert envelope[passed - 1] <= tol
    # ... and it passes within one window of the envelope's falling below the tolerance (measured: 3 samples)
    below = int(np.flatnonzero(envelope <= tol)[0])
    assert below <= passed <= below + w
    # the periodic test never passes on these samples (the modulation is not periodic)
    assert not any(settled_period(x[:k], span, rtol=rtol, block=8, max_period=16) for k in range(40, 600, 20))


def test_a_frequency_outside_the_forcing_lattice_never_settles():
    """Quasi-periodic samples: a line at 0.2371 cycles per period that no combination of nu = 0.17 explains
    (the nearest, 0.17 and 2 x 0.17 = 0.34, are farther than the fit can absorb)."""
    k = np.arange(400)
    x = (np.cos(2 * np.pi * 0.17 * k) + 0.3 * np.cos(2 * np.pi * 0.2371 * k))[:, None]
    assert not any(settled_modulated(x[:m], float(np.ptp(x)), np.array([0.17]), rtol=1e-3, max_period=16)
                   for m in range(100, 400, 10))


@pytest.mark.parametrize("n", [2, 3])
def test_a_locked_period_n_motion_with_a_modulation_settles_at_n(n):
    """x_k = G_{k mod n}(2 pi nu k): n curves of the forcing phase (hand-made, exactly of order 1 and 2)."""
    k = np.arange(600)
    base = np.array([1.0, -0.7, 0.4])[k % n]
    x = (base + 0.05 * np.cos(2 * np.pi * 0.3 * k + k % n) + 0.01 * np.sin(4 * np.pi * 0.3 * k))[:, None]
    assert settled_modulated(x, float(np.ptp(x)), np.array([0.3]), rtol=1e-6, max_period=16) == n


def test_a_non_finite_history_is_not_settled():
    x, _ = _samples(300)
    x[-5] = np.nan
    assert settled_modulated(x, 1.0, np.array([W2]), rtol=1e-3, max_period=16) == 0
