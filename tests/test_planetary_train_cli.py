"""The planetary-spur preset on the command line and through the simulation the CLI runs.

Sources: Lin and Parker (1999) Table 2 for three planets (transcribed in
tests/planetary/test_lin_parker_modes.py) for ``modes``, which linearises at the loaded static
equilibrium (teeth in contact, so the tangent is the mean mesh stiffness); the static equilibrium
(NumPy statics) for a simulation started there without any time-dependent excitation, which must stay
there (the compiled kernel's forces balance the loads as the statics' do); the sun's moment balance
F_sn = T_s / (N r_s) by hand.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from herringbone.cli import app
from herringbone.config.run import load_run
from herringbone.model.planetary.modes import frequency_groups
from herringbone.results.simulation import simulate

from .planetary.test_lin_parker_modes import PUBLISHED

runner = CliRunner()


def test_cli_modes_are_the_benchmark():
    r = runner.invoke(app, ["modes", "planetary-spur", "--json"])
    assert r.exit_code == 0, r.output
    data = json.loads(r.stdout)
    f = np.array([m["frequency_hz"] for m in data["modes"]])
    assert len(f) == 18 and data["modes"][0]["rigid"]
    groups = frequency_groups(f, 1e-6)
    np.testing.assert_allclose([np.mean(f[g]) for g in groups], sorted(PUBLISHED[3]["rot"] + PUBLISHED[3]["tra"]),
                               rtol=4e-4, atol=0.05)
    assert sorted(data["helices"]) == sorted(f"stage1.{c}-p{k}" for c in ("sun", "ring") for k in (1, 2, 3))
    r = runner.invoke(app, ["config", "check", "planetary-spur"])
    assert r.exit_code == 0 and "18 DOFs" in r.output and "input speed 3000 rpm" in r.output, r.output
    r = runner.invoke(app, ["stiffness", "planetary-spur"])  # ISO 6336 report: parallel-axis meshes only
    assert r.exit_code == 2 and "is a planetary stage" in r.output and "Traceback" not in r.output, r.output


@pytest.mark.slow  # compiles the RK4 loop of the family set on its first run
def test_cli_response_runs(tmp_path):
    """``response`` on planetary-spur: every mesh stays in contact at 200 N m (static deflection 3.4 um beyond a
    5 um half backlash against a 1 um TE), so the steady motion is periodic at the mesh period (P1)."""
    r = runner.invoke(app, ["response", "planetary-spur", "-o", str(tmp_path), "--recorded", "20"])
    assert r.exit_code == 0, r.output
    assert "motion P1" in r.output and "separation" in r.output and (tmp_path / "response.nc").is_file()


@pytest.mark.slow  # the first run of this family set compiles the RK4 loop (60-110 s); later runs 1 s
def test_simulation_from_the_static_equilibrium_stays_there():
    """No stiffness wave, no TE: the loaded equilibrium is a fixed point of the kernel; mesh forces T_s / (N r_s)."""
    run = load_run("planetary-spur", {"planetary.stage1.stiffness_variation": 0.0,
                                      "planetary.stage1.te_amplitude_um": 0.0, "load.fluctuation_ratio": 0.0})
    res = simulate(run, transient_periods=0, recorded_periods=4)
    ds = res.dataset
    f = ds.mesh_force.values  # (time, helix) [N]
    sun = [list(ds.helix.values).index(f"stage1.sun-p{k}") for k in (1, 2, 3)]
    np.testing.assert_allclose(f[:, sun], 200.0 / (3 * 0.0387), rtol=1e-8)
    q = ds.q.values  # (time, dof) [m, rad]
    np.testing.assert_allclose(q, np.broadcast_to(q[:1], q.shape), rtol=0, atol=1e-8 * np.abs(q).max())


def test_cli_modes_of_the_herringbone_preset():
    """planetary: 4 (N + 3) - 1 = 23 modes (the ring held in rotation), one rigid; every helix's energy share
    reported."""
    r = runner.invoke(app, ["modes", "planetary", "--json"])
    assert r.exit_code == 0, r.output
    data = json.loads(r.stdout)
    assert len(data["modes"]) == 23 and data["modes"][0]["rigid"] and not data["modes"][1]["rigid"]
    assert sorted(data["helices"]) == sorted(f"stage1.{c}-p{k}.{h}" for c in ("sun", "ring") for k in (1, 2, 3)
                                             for h in (1, 2))
    for m in data["modes"]:
        assert 0.0 <= sum(m["mesh_energy"].values()) <= 1.0 + 1e-9
    # Lin and Parker's classes of the planar modes (N = 3: 6 rotational with 3 central rotations, here 5 with the
    # ring held; the rest translational pairs), and the 6 axial modes of the six bodies' z (the two helices'
    # cross terms cancel at equal mean stiffness: the planar and axial problems separate, docs/planetary.md)
    classes = [m["class"] for m in data["modes"]]
    assert (classes.count("rotational"), classes.count("translational"), classes.count("axial")) == (5, 12, 6)
    r = runner.invoke(app, ["modes", "planetary-spur", "--json"])
    classes = [m["class"] for m in json.loads(r.stdout)["modes"]]
    assert (classes.count("rotational"), classes.count("translational")) == (6, 12) and len(classes) == 18
    r = runner.invoke(app, ["modes", "planetary"])
    assert r.exit_code == 0 and "rotational" in r.output and "axial" in r.output, r.output
