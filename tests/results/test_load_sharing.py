"""Load sharing of a herringbone mesh's two helices in a simulation (the ``load_share`` and per-mesh outputs).

Hand derivation (as tests/train/test_floating_pinion.py for the statics): a pinion with no axial support
feels only the helices' axial forces, -s F_1 + s F_2, so over a periodic steady state, where the mean axial
acceleration vanishes, the time means of F_1 and F_2 are equal, whatever error one helix has. Their sum
balances the torque: mean(F_1 + F_2) lever = T_p (lever = r_b1 cos beta_b). An axially located pinion with a
3 um error on helix 2 cannot shift: statically helix 2 then carries nothing (3 um is more than its 0.13 um
compression; tests/train/test_floating_pinion.py), and in the simulation helix 1 carries nearly all the load.
Operating point: omega_e = 0.3, TE 0.2 um, frozen cage (period-1, teeth in contact).
"""

from __future__ import annotations

import numpy as np
import pytest

from herringbone.config.run import load_run
from herringbone.results.simulation import simulate

ERROR = {"meshes.main.static_error_um": [0.0, 3.0], "cage": "frozen", "excitation.frequency_ratio": 0.3,
         "meshes.main.te_amplitude_um": 0.2}


def _means(name, extra):
    run = load_run(name, {**ERROR, **extra})
    ds = simulate(run, transient_periods=300, recorded_periods=20, steps_per_period=128, record_every=1).dataset
    return run.spec(), ds


@pytest.mark.parametrize("name", ["floating-pinion"])
def test_floating_pinion_shares_equally_in_the_mean(name):
    spec, ds = _means(name, {})
    f = ds.mesh_force.mean("time").values
    assert abs(f[0] - f[1]) < 1e-6 * f.sum()  # equal means (periodic steady state)
    np.testing.assert_allclose(ds.load_share.mean("time").values, [0.5, 0.5], atol=1e-6)
    g = spec.info["meshes"]["main"].geometry
    total = float(ds.mesh_total_force.mean())
    assert total == pytest.approx(spec.info["input_torque"] / g.lever1, rel=1e-3)  # torque balance
    np.testing.assert_allclose(ds.mesh_total_force.values[:, 0], ds.mesh_force.values.sum(axis=1), rtol=1e-14)


def test_located_pinion_with_a_helix_error_shares_unequally():
    from herringbone.config.run import RunConfig

    run = RunConfig(load_run("paper").train).with_values(ERROR)  # the paper's train, its pinion located axially
    ds = simulate(run, transient_periods=300, recorded_periods=20, steps_per_period=128).dataset
    share = ds.load_share.mean("time").values
    assert share[0] > 0.95 and share[1] < 0.05
    f = ds.mesh_force.mean("time").values
    g = run.spec().info["meshes"]["main"].geometry
    assert f.sum() == pytest.approx(run.spec().info["input_torque"] / g.lever1, rel=1e-3)  # torque balance
