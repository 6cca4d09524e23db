"""Harmonic balance of the paper's train against direct integration (HB vs RK4 steady state, Floquet period
doubling vs the direct sweep). The variational-vs-kernel Floquet and the linear-limit checks are in
tests/resonance/test_train_resonance.py."""

from __future__ import annotations

import numpy as np

from herringbone.config.run import load_run
from herringbone.resonance.continuation import continue_branch
from herringbone.resonance.hb import solve_hb
from herringbone.resonance.train import train_branch_stability, train_second_order
from herringbone.results.bifurcation import bifurcation
from herringbone.results.response import response

REPRO = {"bearings.cage": "frozen", "mesh.te_amplitude_um": 0.2}


def _run(w):
    return load_run("paper", {**REPRO, "excitation.frequency_ratio": w})


def test_hb_periodic_orbit_equals_direct_integration():
    """At omega_e = 1.8 (period 1, teeth separating) HB with 15 harmonics equals the RK4 steady state."""
    run = _run(1.8)
    spec = run.spec()
    sol = solve_hb(train_second_order(spec), 1.8, 15, N=256)
    assert sol.success
    psi, Q = sol.time_series(512)
    delta = spec.observe_dynamic(psi, Q, np.zeros_like(Q))["helical_mesh"]["mesh_deflection"][0]
    r = response(run, transient_periods=600, recorded_periods=10, lyapunov=False)
    x = r.dataset.delta.sel(helix="main.1").values
    assert abs(delta.max() - x.max()) < 2e-3 * np.ptp(x) and abs(delta.min() - x.min()) < 2e-3 * np.ptp(x)


def test_period_doubling_from_floquet_matches_the_sweep():
    """The HB branch loses stability by period doubling where the direct sweep turns from P1 to P2 (near 1.71)."""
    spec = _run(1.8).spec()
    br = continue_branch(train_second_order(spec), 1.8, 1.6, 5, N=96, max_step=0.01)
    br = train_branch_stability(spec, br)
    pds = [b["w"] for b in br.bifurcations if b["kind"] == "period_doubling"]
    assert len(pds) == 1
    vals = np.linspace(1.6, 1.8, 41)
    bif = bifurcation(load_run("paper", REPRO), "frequency", vals, directions=("down",), transient_periods=400,
                      recorded_periods=40, steps_per_period=128, lanes=1)
    labels = bif.dataset.regime.sel(direction="down").values
    edge = vals[np.flatnonzero(labels != "P1").max()]  # highest frequency that is not period-1
    assert abs(pds[0] - edge) < 0.012, (pds, edge)
