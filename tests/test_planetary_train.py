"""A train that is one planetary stage, built from elements, against the validated Lin-Parker core.

Sources of truth:
* the Lin and Parker (1999) model of :mod:`herringbone.model.planetary` (its M and K assembled from
  the paper's deflections, checked against the published Table 2 for N = 3, 4, 5 in
  tests/planetary/test_lin_parker_modes.py) for the linear modes: the train's elements are a second,
  independent assembly (line elements in the carrier's x, y for the planets, a rotation by psi_n per
  planet away from Lin and Parker's radial and tangential coordinates, which leaves the frequencies);
* Lin and Parker 1999, Table 2 itself (as transcribed there), for the preset;
* the mode structure they proved: rotational simple, translational pairs, planet modes N - 3 times;
* the NumPy forces of the element families and the linear table for the compiled right-hand side;
* equal load sharing of equally spaced identical planets (symmetry), and the torque balance
  F_sn = T_s / (N r_s) of the sun (statics by hand).
"""

from __future__ import annotations

import numpy as np
import pytest

from herringbone.config.train import load_train, parse_train
from herringbone.model.elements import helical_mesh
from herringbone.model.mesh_stiffness import RectangularMeshStiffness
from herringbone.model.planetary import natural_modes
from herringbone.model.planetary.load_sharing import static_load_sharing
from herringbone.model.planetary.train_stage import classify_modes, stage_loads
from herringbone.model.planetary.modes import frequency_groups
from herringbone.model.train import build_train
from herringbone.systems.train_batch import train_batch
from herringbone.systems.train_statics import modal_analysis, static_equilibrium

from .planetary._benchmark import lin_parker_data
from .planetary.test_lin_parker_modes import PUBLISHED

TEETH = {"sun": 26, "ring": 94, "planet": 34}   # Z_s + Z_r = 120: assembles for N = 3, 4, 5, 6


def train_data(n_planets: int, torque: float = 0.0, **stage) -> dict:
    """A train of the Lin-Parker stage (Table 1), sun input, carrier output, ring held, no gravity."""
    st = {"name": "s", **lin_parker_data(n_planets, teeth=TEETH), **stage}
    return {"name": f"lp{n_planets}", "gravity_m_s2": 0.0,
            "load": {"input_stations": ["s.sun"], "output_stations": ["s.carrier"], "input_torque_Nm": torque},
            "planetary": [st]}


def _linear_frequencies(spec) -> np.ndarray:
    """Train frequencies [Hz] linearised at zero load, mean mesh stiffness, backlash closed."""
    return modal_analysis(spec.with_clearance_scale(0.0)).frequency_hz


@pytest.mark.parametrize("n", [3, 4, 5])
def test_modes_equal_lin_parker(n):
    """Every frequency equals the Lin-Parker model's to round-off; multiplicities 1, 2 and N - 3 by class."""
    cfg = parse_train(train_data(n, half_backlash_um=5.0, stiffness_variation=0.4))
    spec = build_train(cfg)
    modes = modal_analysis(spec.with_clearance_scale(0.0))
    f = modes.frequency_hz
    ref = natural_modes(cfg.planetary[0])
    assert classify_modes(spec, cfg.planetary[0], f, modes.shapes) == ref.classes  # Lin and Parker's classes
    assert len(f) == 3 * (n + 3) == spec.n_dof
    assert f[0] < 1e-3 and ref.frequencies_Hz[0] < 1e-3  # the free rotation (sun and carrier, ring held)
    np.testing.assert_allclose(f[1:], ref.frequencies_Hz[1:], rtol=1e-9, atol=0.0)
    sizes = sorted(len(g) for g in frequency_groups(f, 1e-6))
    want = sorted([1] * 6 + [2] * 6 + ([n - 3] * 3 if n > 3 else []))
    assert sizes == want
    pub = PUBLISHED[n]  # the published table to its digit (three N = 4 entries off by <= 0.27 Hz, as noted there)
    groups = [float(np.mean(f[g])) for g in frequency_groups(f, 1e-6)]
    np.testing.assert_allclose(groups, sorted(pub["rot"] + pub["tra"] + pub["pla"]), rtol=4e-4, atol=0.05)


def test_floating_sun_and_grounded_ring():
    """A floating sun (no lateral support) and a ring grounded in every direction (its DOFs removed in both
    models): the train's frequencies equal the Lin-Parker model's, N = 4."""
    d = train_data(4)
    st = d["planetary"][0]
    st["sun"] = {**st["sun"], "support": {"translational_N_per_m": "free", "torsional_Nm_per_rad": "free"}}
    st["ring"] = {**st["ring"], "support": {"translational_N_per_m": "grounded", "torsional_Nm_per_rad": "grounded"}}
    cfg = parse_train(d)
    spec = build_train(cfg)
    assert not any(name.startswith("s.ring.") for name in spec.dof_names) and spec.n_dof == 3 * 7 - 3
    f = _linear_frequencies(spec)
    ref = natural_modes(cfg.planetary[0]).frequencies_Hz
    assert f[0] < 1e-3 and ref[0] < 1e-3
    np.testing.assert_allclose(f[1:], ref[1:], rtol=1e-9)


def test_preset_is_the_benchmark():
    """planetary-spur: Table 2 for N = 3 (rotational simple, translational in pairs)."""
    spec = build_train(load_train("planetary-spur"))
    f = _linear_frequencies(spec)
    groups = frequency_groups(f, 1e-6)
    pub = PUBLISHED[3]
    np.testing.assert_allclose([np.mean(f[g]) for g in groups], sorted(pub["rot"] + pub["tra"]), rtol=4e-4,
                               atol=0.05)
    assert sorted(len(g) for g in groups) == [1] * 6 + [2] * 6


def test_equal_load_sharing_and_torque_balance():
    """Equally spaced planets share equally; F_sn = T_s / (N r_s) along the line of action (sun moment balance)."""
    T = 150.0
    for n in (3, 4, 5):
        spec = build_train(parse_train(train_data(n, torque=T, half_backlash_um=3.0)))
        eq = static_equilibrium(spec)
        assert eq.success, eq.message
        names = spec.families["helical_mesh"].names
        force = eq.outputs["helical_mesh"]["mesh_force"] * spec.scales.force
        sun = np.array([force[names.index(f"s.sun-p{k + 1}")] for k in range(n)])
        ring = np.array([force[names.index(f"s.ring-p{k + 1}")] for k in range(n)])
        np.testing.assert_allclose(sun, T / (n * 0.0387), rtol=1e-9)
        np.testing.assert_allclose(ring, ring[0], rtol=1e-9)
        np.testing.assert_allclose(n * sun / sun.sum(), 1.0, rtol=1e-12)


def test_kernel_rhs_equals_numpy_forces():
    """The compiled right-hand side of the batched kernel against M^-1 (f - K q - C v - family forces) on random states.

    Three points that differ in per-point values (backlash, load), mesh phase psi off zero, states that put
    some meshes inside their backlash and some in contact on either flank.
    """
    specs = [build_train(parse_train(train_data(3, torque=t, half_backlash_um=b, stiffness_variation=0.3,
                                                te_amplitude_um=1.0, mesh_damping_ratio=0.05)))
             for t, b in ((0.0, 0.0), (100.0, 2.0), (300.0, 5.0))]
    batch = train_batch(specs)
    rng = np.random.default_rng(15)
    n = specs[0].n_dof
    y = rng.normal(scale=4.0, size=(2 * n, len(specs)))
    for psi in (0.0, 0.37, 2.9):
        got = batch.rhs(psi, y)
        for p, spec in enumerate(specs):
            q, v = y[:n, p:p + 1], y[n:, p:p + 1]
            f = spec.external_force(np.array([psi]))[:, 0] - spec.dynamic_force(np.array([psi]), q, v)[:, 0]
            np.testing.assert_allclose(got[:n, p], v[:, 0], rtol=0, atol=0)
            np.testing.assert_allclose(got[n:, p], f / spec.mass, rtol=1e-12, atol=1e-12 * np.abs(f / spec.mass).max())


def test_mesh_phases_of_the_stiffness_waves_and_errors():
    """Each mesh's stiffness and TE are the stage's wave delayed by its phase, computed here by hand.

    N = 3 at 0, 120, 240 deg, Z_s = 26, Z_r = 94, Z_p = 34: gamma_sn = frac(26 k / 3) = 0, 2/3, 1/3;
    gamma_rn = frac(-94 k / 3) = 0, 2/3, 1/3; gamma_rs = frac(34/2 - 1/2) = 1/2 (Parker and Lin 2004 with the
    pitch-point reference of docs/planetary.md). Levels: v = 0.4, k = 5e8 N/m, sun eps 1.6:
    k_single = k (1 - 0.4 * 0.6) = 3.8e8, k_double = 5.8e8; ring eps 1.8: 3.4e8, 5.4e8.
    """
    spec = build_train(parse_train(train_data(3, stiffness_variation=0.4, te_amplitude_um=1.5, fourier_order=7)))
    blk = spec.families["helical_mesh"]
    psi = np.linspace(0.0, 4.0 * np.pi, 41)
    kap = helical_mesh.stiffness(blk, psi) * spec.scales.k_ref
    te, _ = helical_mesh.transmission_error(blk, psi, spec.omega)
    gam_s = [0.0, 2.0 / 3.0, 1.0 / 3.0]
    for k in range(3):
        for name, (ks, kd, eps), gamma in ((f"s.sun-p{k + 1}", (3.8e8, 5.8e8, 1.6), gam_s[k]),
                                           (f"s.ring-p{k + 1}", (3.4e8, 5.4e8, 1.8), (0.5 + gam_s[k]) % 1.0)):
            e = blk.names.index(name)
            wave = RectangularMeshStiffness(k_single=ks, k_double=kd, eps_alpha=eps, phase=gamma)
            np.testing.assert_allclose(kap[e], wave.series(psi / (2 * np.pi), 7), rtol=1e-12)
            np.testing.assert_allclose(te[e] * spec.scales.length, 1.5e-6 * np.sin(psi - 2 * np.pi * gamma),
                                       rtol=0, atol=1e-18)


@pytest.mark.parametrize("n", [3, 4, 5])
def test_mesh_phasing_suppression_on_the_trains_parametric_excitation(n):
    """Harmonic l of every mesh's stiffness wave times its static deflection (the parametric forcing of the
    loaded stage) excites rotational modes only if l Z_s / N is an integer, translational modes only if
    (l Z_s +- 1) / N is, planet modes otherwise (Parker and Lin 2004, the published rule in integer arithmetic
    of :mod:`herringbone.model.planetary.phasing`); here the forcing comes from the train's elements (their G,
    their phased waves) and the modes from the train, each group classified (Z_s = 26)."""
    from herringbone.model.planetary.phasing import (planet_modes_excited, rotational_excited,
                                                     translational_excited)

    cfg = parse_train(train_data(n, torque=150.0, stiffness_variation=0.4, fourier_order=2 * n))
    spec = build_train(cfg)
    eq = static_equilibrium(spec)
    modes = modal_analysis(spec, eq)
    classes = classify_modes(spec, cfg.planetary[0], modes.frequency_hz, modes.shapes)
    blk = spec.families["helical_mesh"]
    delta = eq.outputs["helical_mesh"]["mesh_deflection"]
    groups = [g for g in frequency_groups(modes.frequency_hz, 1e-6) if modes.frequency_hz[g[0]] > 1e-3]
    for ell in range(1, 2 * n + 1):
        force = np.zeros(spec.n_dof, dtype=complex)
        for h in range(len(blk)):
            amp = (blk.per_point["kap_a"][h, ell - 1] - 1j * blk.per_point["kap_b"][h, ell - 1]) * delta[h]
            np.add.at(force, blk.dof[h], blk.per_point["g"][h] * amp)
        modal = {cls: 0.0 for cls in ("rotational", "translational", "planet")}
        for g in groups:
            modal[classes[g[0]]] = max(modal[classes[g[0]]], np.linalg.norm(modes.shapes[:, g].T @ force))
        scale = max(modal.values())
        assert scale > 0.0
        for cls, rule in (("rotational", rotational_excited), ("translational", translational_excited),
                          ("planet", planet_modes_excited)):
            assert (modal[cls] > 1e-9 * scale) == rule(ell, 26, n), (ell, cls, modal)


@pytest.mark.parametrize("n", [3, 4])
def test_pin_errors_against_the_static_load_sharing(n):
    """Planet pin position errors: the train's static mesh and bearing forces equal those of
    :func:`static_load_sharing` (tests/planetary/test_load_sharing.py checks it against closed forms), with the
    carrier held by a torsional spring so that both models have one equilibrium; no torque, no gravity, no
    backlash (linear, both flanks)."""
    errors = [(5.0, -3.0), (0.0, 8.0), (-2.0, 0.0), (1.0, 1.0)][:n]
    d = train_data(n, pin_errors_um=errors)
    st = d["planetary"][0]
    st["carrier"] = {**st["carrier"], "support": {**st["carrier"]["support"], "torsional_Nm_per_rad": 2e6}}
    cfg = parse_train(d)
    spec = build_train(cfg)
    assert spec.rigid_modes.shape[1] == 0
    eq = static_equilibrium(spec)
    got = stage_loads(spec, eq.q)
    ref = static_load_sharing(cfg.planetary[0], 0.0, np.array(errors) * 1e-6)
    scale = np.abs(ref.sun_mesh_N).max()
    for a, b in ((got.sun_mesh_N, ref.sun_mesh_N), (got.ring_mesh_N, ref.ring_mesh_N),
                 (got.bearing_N[:, 0], ref.bearing_radial_N), (got.bearing_N[:, 1], ref.bearing_tangential_N)):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * scale)
    assert scale > 10.0  # micrometre errors: mesh forces of tens of newtons


def test_sharing_factor_under_load_with_a_pin_error():
    """Under a sun torque and a 10 um tangential pin error of planet 1: mesh forces and sharing factors equal
    static_load_sharing's. The train also applies the balancing output torque to the carrier, which
    static_load_sharing leaves to the supports; a very stiff torsional carrier spring (1e12 N m/rad) makes
    that torque's effect on the meshes vanish (below 1e-6)."""
    d = train_data(3, torque=120.0, pin_errors_um=[(0.0, 10.0), (0.0, 0.0), (0.0, 0.0)])
    st = d["planetary"][0]
    st["carrier"] = {**st["carrier"], "support": {**st["carrier"]["support"], "torsional_Nm_per_rad": 1e12}}
    cfg = parse_train(d)
    spec = build_train(cfg)
    got = stage_loads(spec, static_equilibrium(spec).q)
    ref = static_load_sharing(cfg.planetary[0], 120.0, np.array([(0.0, 10e-6), (0.0, 0.0), (0.0, 0.0)]))
    np.testing.assert_allclose(got.sun_mesh_N, ref.sun_mesh_N, rtol=1e-6)
    np.testing.assert_allclose(got.sharing_factor, ref.sharing_factor, rtol=1e-6)
    assert abs(got.sharing_factor[0] - 1.0) > 0.05  # the error is felt
