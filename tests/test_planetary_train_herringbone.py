"""A herringbone planetary stage (two helices of opposite hand per mesh, an axial DOF on every body).

Sources of truth, derived here independently of the code:
* decoupling: a helix of base helix angle beta_b acts on cos(beta_b) times Lin and Parker's transverse
  deflection plus a sin(beta_b) times the axial one, a = +-1 on the two helices; at equal mean
  stiffness k/2 per helix the cross terms cancel, so the transverse modes are Lin and Parker's with
  the mesh stiffness k cos^2(beta_b) (:func:`natural_modes`, itself checked against their Table 2) and
  the axial modes are those of the axial chain K_z = sum k sin^2(beta_b) (z_central - z_n)^2 + the
  axial supports and planet bearings, assembled below by hand;
* the stagger's phase s tan(beta_b) / p_bt with p_bt = 2 pi r_s / Z_s (the parallel-axis rule of
  docs/trains.md), evaluated by hand;
* the compiled right-hand side against the NumPy forces;
* statics by hand: the sun's moment balance over N planets and two helices, F_h = T_s / (2 N r_s cos beta_b)
  per helix along its normal line; the helices' axial components cancel on every body.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from herringbone.config.train import load_train, parse_train
from herringbone.errors import ConfigError
from herringbone.model.elements import helical_mesh
from herringbone.model.mesh_stiffness import RectangularMeshStiffness
from herringbone.model.planetary import natural_modes, parse_stage
from herringbone.model.train import build_train
from herringbone.systems.train_batch import train_batch
from herringbone.systems.train_statics import modal_analysis, static_equilibrium

from .planetary._benchmark import lin_parker_data
from .test_planetary_train import TEETH

BETA = 20.0
K_AX = {"sun": 0.0, "ring": 2e8, "carrier": 3e8}   # axial supports [N/m]
K_PZ = 4e7                                          # planet bearings, axial


def _data(n, stagger=0.0, **stage):
    st = lin_parker_data(n, teeth=TEETH)
    for m, k in K_AX.items():
        st[m] = {**st[m], "support": {**st[m]["support"], "axial_N_per_m": "free" if k == 0.0 else k}}
    st["planets"] = {**st["planets"], "bearing_axial_N_per_m": K_PZ}
    st.update(name="h", kind="herringbone", base_helix_angle_deg=BETA, stagger_mm=stagger, **stage)
    return {"name": "hb", "gravity_m_s2": 0.0, "load": {"input_stations": ["h.sun"], "output_stations": ["h.carrier"],
                                   "input_torque_Nm": 0.0}, "planetary": [st]}


def _axial_frequencies(n):
    """The axial chain (z_c, z_r, z_s, z_1..z_N) by hand: masses of Table 1, k_sp = k_rp = 5e8 N/m."""
    m = np.diag([5.43, 2.35, 0.4] + [0.66] * n)
    k = np.zeros((n + 3, n + 3))
    s2 = math.sin(math.radians(BETA)) ** 2

    def spring(i, j, kk):
        k[i, i] += kk
        if j is not None:
            k[j, j] += kk
            k[i, j] -= kk
            k[j, i] -= kk

    for c, name in enumerate(("carrier", "ring", "sun")):
        spring(c, None, K_AX[name])
    for p in range(3, n + 3):
        spring(2, p, 5e8 * s2)   # sun mesh
        spring(1, p, 5e8 * s2)   # ring mesh
        spring(0, p, K_PZ)       # planet bearing
    return np.sqrt(np.clip(scipy.linalg.eigh(k, m, eigvals_only=True), 0, None)) / (2 * np.pi)


@pytest.mark.parametrize("n", [3, 4])
def test_transverse_lin_parker_and_axial_chain(n):
    spec = build_train(parse_train(_data(n, half_backlash_um=4.0, stiffness_variation=0.3)))
    f = modal_analysis(spec.with_clearance_scale(0.0)).frequency_hz
    c2 = math.cos(math.radians(BETA)) ** 2
    lp = lin_parker_data(n, meshes={"sun_planet_N_per_m": 5e8 * c2, "ring_planet_N_per_m": 5e8 * c2})
    want = np.sort(np.concatenate([natural_modes(parse_stage(lp)).frequencies_Hz, _axial_frequencies(n)]))
    assert len(f) == len(want) == 4 * (n + 3)
    assert f[0] < 1e-3 and want[0] < 1e-3
    np.testing.assert_allclose(f[1:], want[1:], rtol=1e-9)


def test_stagger_phase_of_helix_two():
    """Helix 2 of every mesh: its mesh phase plus s tan(beta_b) / (2 pi r_s / Z_s), mod 1.

    s = 3 mm, beta_b = 20 deg, r_s = 38.7 mm, Z_s = 26: 3 tan 20 / (2 pi 38.7 / 26) = 0.116753; sun mesh 2 at
    gamma = 2/3, ring mesh 3 at frac(1/2 + 1/3) = 5/6 (tests/test_planetary_train.py).
    """
    d = _data(3, stagger=3.0, stiffness_variation=0.5, fourier_order=4)
    with pytest.raises(ConfigError, match="stagger_mm = 3 needs one transverse base pitch.*sun 9.3523 mm, ring 9.19"):
        parse_train(d)  # Table 1's radii: 2 pi r_b / Z differs between the gears
    st = d["planetary"][0]
    st["ring"] = {**st["ring"], "base_radius_m": 0.0387 * 94 / 26}        # one base pitch 2 pi 38.7 / 26 mm
    st["planets"] = {**st["planets"], "base_radius_m": 0.0387 * 34 / 26}
    spec = build_train(parse_train(d))
    blk = spec.families["helical_mesh"]
    dphi = 3e-3 * math.tan(math.radians(20.0)) / (2 * math.pi * 0.0387 / 26)
    psi = np.linspace(0.0, 2 * np.pi, 17)
    kap = helical_mesh.stiffness(blk, psi) * spec.scales.k_ref
    for name, eps, gamma in (("h.sun-p2.1", 1.6, 2 / 3), ("h.sun-p2.2", 1.6, 2 / 3 + dphi),
                             ("h.ring-p3.1", 1.8, 5 / 6), ("h.ring-p3.2", 1.8, (5 / 6 + dphi) % 1.0)):
        e = eps - 1.0
        ks = 2.5e8 * (1 - 0.5 * e)  # per helix: k / 2
        wave = RectangularMeshStiffness(k_single=ks, k_double=ks + 0.5 * 2.5e8, eps_alpha=eps, phase=gamma)
        np.testing.assert_allclose(kap[blk.names.index(name)], wave.series(psi / (2 * np.pi), 4), rtol=1e-12)


def test_preset_statics_share_equally_and_cancel_the_thrust():
    """Without gravity (the preset's planets weigh 51 N each, which the sharing would feel)."""
    cfg = parse_train({**load_train("planetary").model_dump(), "gravity_m_s2": 0.0})
    spec = build_train(cfg)
    eq = static_equilibrium(spec)
    assert eq.success, eq.message
    p = cfg.planetary[0]
    blk = spec.families["helical_mesh"]
    force = eq.outputs["helical_mesh"]["mesh_force"] * spec.scales.force
    per_helix = 400.0 / (2 * 3 * p.sun.base_radius_m * math.cos(math.radians(p.base_helix_angle_deg)))
    for k in (1, 2, 3):
        for h in (1, 2):
            assert force[blk.names.index(f"stage1.sun-p{k}.{h}")] == pytest.approx(per_helix, rel=1e-9)
    z = [spec.dof_names.index(f"stage1.{b}.z") for b in ("sun", "carrier", "p1", "p2", "p3")]
    assert np.abs(eq.q[z]).max() * spec.scales.length < 1e-15  # thrusts cancel: nothing moves axially


def test_kernel_rhs_equals_numpy_forces_herringbone():
    base = load_train("planetary").model_dump()
    specs = []
    for b in (0.0, 10.0):
        d = {**base, "planetary": [{**base["planetary"][0], "half_backlash_um": b}]}
        specs.append(build_train(parse_train(d)))
    batch = train_batch(specs)
    n = specs[0].n_dof
    y = np.random.default_rng(7).normal(scale=8.0, size=(2 * n, len(specs)))
    for psi in (0.0, 1.3):
        got = batch.rhs(psi, y)
        for k, spec in enumerate(specs):
            q, v = y[:n, k:k + 1], y[n:, k:k + 1]
            a = (spec.external_force(np.array([psi])) - spec.dynamic_force(np.array([psi]), q, v))[:, 0] / spec.mass
            np.testing.assert_allclose(got[n:, k], a, rtol=1e-12, atol=1e-12 * np.abs(a).max())


def test_gravity_on_the_stage():
    """Gravity along -y: the bodies' weights (sum m g) are carried by the ring's and carrier's lateral supports
    (the sun floats): their spring forces k y sum to the weight (statics by hand)."""
    spec = build_train(load_train("planetary"))
    eq = static_equilibrium(spec)
    assert eq.success, eq.message
    weight = 9.81 * (3.502 + 14.11 + 12.0 + 3 * 5.234)
    y = {b: eq.q[spec.dof_names.index(f"stage1.{b}.y")] * spec.scales.length for b in ("ring", "carrier")}
    assert -1e9 * (y["ring"] + y["carrier"]) == pytest.approx(weight, rel=1e-9)
