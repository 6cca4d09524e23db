"""RK4 steps per excitation period judged against the train's fastest linearised mode.

What validation (``check_steps_per_period``, called by ``config check`` and ``simulate``) accepts
must not diverge in ``simulate``; what diverges must be refused first.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from herringbone.config.run import load_run
from herringbone.errors import ConfigError, SimulationDiverged
from herringbone.results.simulation import simulate
from herringbone.systems.stepping import (
    MIN_STEPS,
    RK4_IMAGINARY_LIMIT,
    check_steps_per_period,
    minimum_steps_per_period,
    steps_needed,
    train_max_rate,
)
from herringbone.systems.train_statics import modal_analysis

STIFF = {"shafts.pinion.intermediate_axial_stiffness_N_per_m": 1e13}


def test_rk4_limit_and_step_count_by_hand():
    # |R(iy)|^2 = 1 - y^6/72 + y^8/576 for R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24: equal to 1 at y^2 = 8
    y = RK4_IMAGINARY_LIMIT
    assert y == pytest.approx(math.sqrt(8.0), rel=1e-15)
    assert 1 - y**6 / 72 + y**8 / 576 == pytest.approx(1.0, abs=1e-12)
    # rate 100 over a period 2 pi with |lambda| h <= sqrt(2): ceil(100 * 2 pi / sqrt(2)) = ceil(444.288) = 445
    assert steps_needed(100.0, 2 * math.pi) == 445
    assert steps_needed(1.0, 1.0) == MIN_STEPS
    assert steps_needed(math.inf, 1.0) > 10**12


def test_fastest_mode_of_a_stiff_axial_coupling_by_hand():
    """The two pinion halves coupled axially by k = 1e13 N/m, each on its axial support k_z = 1e8 N/m,
    mass m = 5.35 kg: the antisymmetric axial mode has omega^2 = (k_z + 2 k)/m (two-mass hand
    calculation), far above every other mode; damping (2 % structural) leaves |lambda| = omega to
    O(zeta^2) for this lightly coupled mode."""
    spec = load_run("paper", STIFF).spec()
    k, k_z, m = 1e13, 1e8, 5.35
    expected = math.sqrt((k_z + 2 * k) / m)
    omega_n = spec.scales.omega_n
    assert train_max_rate(spec) * omega_n == pytest.approx(expected, rel=1e-4)
    assert minimum_steps_per_period(spec) == math.ceil(expected / omega_n * 2 * math.pi / math.sqrt(2))


def test_two_stage_fastest_rate_is_the_largest_undamped_frequency():
    """Second method on the two-stage train (ball and roller bearings, two stages): with every damping term
    zero the first-order system's eigenvalues are +-i omega_k, so |lambda|_max must equal the largest natural
    frequency of the undamped modal analysis (constant mesh stiffness, fourier_order 0, so the peak of each
    wave is its mean; no backlash, so the helices are in contact as the rule assumes)."""
    undamped = {f"{table}.*.damping_ratio": 0.0 for table in ("meshes", "springs", "ball_bearings", "roller_bearings")}
    run = load_run("two-stage", {**undamped, "structural_damping_ratio": 0.0, "meshes.*.fourier_order": 0,
                                 "meshes.*.half_backlash_um": 0.0})
    spec = run.spec()
    assert not spec.C.any()
    w_max = float(modal_analysis(spec).omega.max())
    assert train_max_rate(spec) == pytest.approx(w_max, rel=1e-9)
    assert minimum_steps_per_period(spec) == math.ceil(w_max * 2 * math.pi / spec.omega / math.sqrt(2))


def test_too_few_steps_are_refused_with_field_value_and_minimum():
    run = load_run("paper", STIFF)
    need = minimum_steps_per_period(run.spec())
    with pytest.raises(ConfigError) as e:
        check_steps_per_period(run)  # the configuration's 256
    assert "integration.steps_per_period = 256: too few RK4 steps" in str(e.value)
    assert f"the minimum is {need}" in str(e.value)
    with pytest.raises(ConfigError, match="--steps-per-period = 64"):
        check_steps_per_period(run, 64, source="--steps-per-period")
    assert check_steps_per_period(run, need) == need
    assert check_steps_per_period(run.spec(), need) == need
    for name in ("paper", "floating-pinion", "single-helical", "two-stage"):  # the presets pass as shipped
        assert check_steps_per_period(load_run(name)) <= 256


@pytest.mark.parametrize(
    "overrides",
    [
        STIFF,
        {"excitation.frequency_ratio": 0.05},
        # overdamped stiff element: |lambda| = (zeta + sqrt(zeta^2 - 1)) omega, 3.7 omega at zeta = 2, which a
        # criterion on the undamped natural frequencies misses
        {"shafts.structural_damping_ratio": 2.0, "shafts.pinion.intermediate_axial_stiffness_N_per_m": 1e12},
    ],
    ids=["stiff", "slow", "overdamped"],
)
def test_accepted_step_counts_do_not_diverge_and_diverging_ones_are_refused(overrides):
    run = load_run("paper", overrides)
    spec = run.spec()
    need = minimum_steps_per_period(spec)
    simulate(run, steps_per_period=need, transient_periods=20, recorded_periods=2, record_every=1)
    unstable = int(need * 0.45)  # beyond RK4's own limit (a factor 2 above the safety margin)
    with pytest.raises(SimulationDiverged):
        simulate(run, steps_per_period=unstable, transient_periods=20, recorded_periods=2, record_every=1)
    with pytest.raises(ConfigError):
        check_steps_per_period(run, unstable)
    if "shafts.structural_damping_ratio" in overrides:
        undamped = float(modal_analysis(spec).omega.max())
        assert undamped * 2 * np.pi / spec.omega / math.sqrt(2) < unstable  # the undamped criterion would accept it
