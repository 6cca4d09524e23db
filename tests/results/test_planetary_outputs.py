"""A planetary stage through the engineering commands: planet bearing reactions, order lines, speed sweep.

Sources: the planet's force balance by hand (sun and ring mesh forces F = T_s / (N r_bs) on each planet,
along lines of action at -alpha and +alpha from its tangent, so their radial components cancel and the pin
carries 2 F cos(alpha) tangentially); Willis' equation for the mesh frequency of a stage with the ring
held, f_m = Z_s (n_s - n_c) = Z_s Z_r / (Z_s + Z_r) per revolution of the sun.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from herringbone.cli import app
from herringbone.config.run import load_run
from herringbone.results.campbell import order_lines
from herringbone.results.simulation import simulate
from herringbone.systems.train_statics import static_equilibrium

runner = CliRunner()
# planetary-spur (Lin and Parker 1999, Table 1): sun input torque 200 N m, base radius 38.7 mm, three planets,
# pressure angle 24.6 deg; teeth 26 / 94 (the preset's)
T_S, R_BS, N, ALPHA, Z_S, Z_R = 200.0, 0.0387, 3, math.radians(24.6), 26, 94


def test_planet_bearing_reactions_at_the_static_equilibrium_are_the_hand_balance():
    spec = load_run("planetary-spur").spec()
    eq = static_equilibrium(spec)
    out = spec.observe_dynamic(np.zeros(1), eq.q[:, None], np.zeros((spec.n_dof, 1)))["planet_bearing"]
    f = out["bearing_force"][:, :, 0] * spec.scales.force  # (planet, x/y) [N]
    assert out["bearing_names"] == ("stage1.carrier-p1", "stage1.carrier-p2", "stage1.carrier-p3")
    hand = 2.0 * T_S / (N * R_BS) * math.cos(ALPHA)  # 3132.6 N
    np.testing.assert_allclose(np.hypot(*f.T), hand, rtol=1e-9)
    psi = 2.0 * math.pi * np.arange(N) / N  # equally spaced planets from the x axis: tangential direction
    tangential = -f[:, 0] * np.sin(psi) + f[:, 1] * np.cos(psi)
    np.testing.assert_allclose(tangential, hand, rtol=1e-9)


def test_simulate_reports_every_planet_bearing_and_the_stage_mesh_orders():
    run = load_run("planetary-spur")
    ds = simulate(run, transient_periods=10, recorded_periods=10).dataset
    assert list(ds.bearing.values) == ["stage1.carrier-p1", "stage1.carrier-p2", "stage1.carrier-p3"]
    mag = np.hypot(ds.bearing_force.sel(component="x"), ds.bearing_force.sel(component="y"))
    # the mean reaction about the hand value (the TE and the stiffness wave make it fluctuate by a few %)
    np.testing.assert_allclose(mag.mean("time").values, 2.0 * T_S / (N * R_BS) * math.cos(ALPHA), rtol=0.02)
    lines = {name: (kind, o) for name, kind, o in order_lines(run, run.spec())}
    assert lines["stage1 mesh x1"][0] == "mesh" and abs(lines["stage1 mesh x1"][1] - Z_S * Z_R / (Z_S + Z_R)) < 1e-12
    assert abs(lines["stage1 mesh x2"][1] - 2 * Z_S * Z_R / (Z_S + Z_R)) < 1e-12
    assert lines["stage1.sun"][0] == "shaft" and abs(lines["stage1.sun"][1] - 1.0) < 1e-12
    assert abs(lines["stage1.carrier"][1] - Z_S / (Z_S + Z_R)) < 1e-12


def test_speed_sweep_of_a_planetary_stage_runs_without_iso_and_says_why(tmp_path):
    out = tmp_path / "ss"
    r = runner.invoke(app, ["speed-sweep", "planetary-spur", "--rpm", "1000", "3000", "--points", "4",
                            "--transient", "20", "--recorded", "8", "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert "no ISO 6336 K_v: a planetary stage's meshes" in r.output.replace("\n", " ")
    ds = xr.open_dataset(out / "speed_sweep.nc")
    assert "iso_kv" not in ds and "iso_not_computed" in ds.attrs
    assert ds.sizes["bearing"] == 3 and np.all(ds.kv_mesh.values > 1.0)
    for var in ("planet_load_share", "planet_load_share_peak"):  # equally spaced, no errors: equal sharing
        np.testing.assert_allclose(ds[var].sum("planet").values, N, rtol=1e-12)
    np.testing.assert_allclose(ds.planet_load_share.values, 1.0, atol=0.01)
    ds.close()


def test_load_sharing_factor_equal_planets_and_a_pin_error_against_the_static_solution():
    """Equally spaced planets without errors share equally (L_n = 1 in both paths, hand); with a tangential pin
    position error of planet 1 the mean factors of a simulation equal the static load sharing of
    model/planetary's Lin-Parker core (``static_load_sharing``, an independent static solution), and the
    simulation's time-mean factor sums to N."""
    from herringbone.model.planetary.load_sharing import static_load_sharing

    ds = simulate(load_run("planetary-spur"), transient_periods=10, recorded_periods=10).dataset
    lsf = ds.planet_load_share
    assert list(lsf.planet.values) == ["p1", "p2", "p3"] and list(lsf.path.values) == ["sun", "ring"]
    np.testing.assert_allclose(lsf.sum("planet").values, N, rtol=1e-12)
    np.testing.assert_allclose(lsf.mean("time").values, 1.0, atol=2e-3)  # the phased waves average out
    # a pin error with the carrier held torsionally (one static equilibrium for both models), no TE and a
    # constant mesh stiffness: the simulated state stays static, and its factors are the core's
    errors = [[0.0, 4.0], [0.0, 0.0], [0.0, 0.0]]
    run = load_run("planetary-spur", {"planetary.stage1.pin_errors_um": errors,
                                      "planetary.stage1.carrier.support.torsional_Nm_per_rad": 2e6,
                                      "planetary.stage1.te_amplitude_um": 0.0,
                                      "planetary.stage1.stiffness_variation": 0.0})
    res = simulate(run, transient_periods=0, recorded_periods=4)
    ds = res.dataset
    ref = static_load_sharing(run.train.planetary[0], T_S, pin_errors_m=np.array(errors) * 1e-6)
    # the orbits of the central members: at rest where the core's static solution puts them (the error pushes
    # the sun off centre by tenths of a micrometre)
    orb = res.orbits()
    assert list(orb.body.values) == ["stage1.carrier", "stage1.ring", "stage1.sun"] and orb.attrs["units"] == "m"
    for member in ("sun", "carrier", "ring"):
        want = [ref.q[ref.dof_names.index(f"{member}.{c}")] for c in ("x", "y")]
        assert np.hypot(*want) > 1e-8
        np.testing.assert_allclose(orb.sel(body=f"stage1.{member}").values, np.broadcast_to(want, (ds.sizes["time"], 2)),
                                   rtol=1e-5, atol=1e-6 * np.hypot(*want))
    res.plot_orbits()
    for path, ref_force in (("sun", ref.sun_mesh_N), ("ring", ref.ring_mesh_N)):
        mine = ds.planet_load_share.sel(path=path).mean("time").values
        assert np.ptp(mine) > 0.02  # the error makes the sharing unequal (3.6 % here)
        np.testing.assert_allclose(mine, N * ref_force / ref_force.sum(), rtol=1e-6)


def test_order_lines_of_rolling_planet_bearings():
    """Ball planet bearings (9 balls, d = 9.525 mm, D = 46 mm, no contact angle): the planet turns on its pin at
    s = Z_s Z_r / ((Z_s + Z_r) Z_p) per sun revolution (Willis, ring held); with the pin (inner ring) fixed the
    cage turns at s (1 + d/D) / 2, the balls pass a point of the planet's bore at Z s (1 - d/D) / 2 and of the
    pin at Z s (1 + d/D) / 2 (by hand from the rolling kinematics: the cage runs at the mean of the two rings'
    speeds weighted by their contact radii)."""
    from herringbone.config.run import RunConfig
    from herringbone.config.train import parse_train

    from ..planetary.test_planet_rolling import BALL, rolling_data

    run = RunConfig(parse_train(rolling_data(BALL)))
    lines = {name: (kind, o) for name, kind, o in order_lines(run, run.spec())}
    s = Z_S * Z_R / ((Z_S + Z_R) * 34)
    g = 9.525 / 46.0
    for key, kind, want in (("FTF", "cage", s * (1 + g) / 2), ("BPFO", "ball_pass_outer", 9 * s * (1 - g) / 2),
                            ("BPFI", "ball_pass_inner", 9 * s * (1 + g) / 2)):
        got_kind, got = lines[f"stage1 planet bearings {key}"]
        assert got_kind == kind and got == pytest.approx(want, rel=1e-12)
