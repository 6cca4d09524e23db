"""The carrier frame's gyroscopic and centripetal terms of a planetary train (``carrier_frame_terms``).

Sources of truth:
* the Lin-Parker core (:mod:`herringbone.model.planetary`, checked against Lin and Parker 1999 Table 2 and
  Cooley and Parker 2012 at rest, and against the first-order gyroscopic split and its sign in
  tests/planetary/test_lin_parker_modes.py), whose M, G and K_Omega are assembled from the DOF table,
  independently of the train's elements: the train's modes at speed equal its gyroscopic modes;
* mechanics by hand: a rigid rotation of carrier and planets is a steady state of the turning frame (the
  planet bearings' centripetal preload turns with the carrier), so it must carry no force; Lin and
  Parker's diag(m, m, 0) per body gives it the torque N m_p Omega^2 r_c^2 theta_c instead (derived in
  ``test_rigid_rotation_is_a_steady_state``);
* a held carrier does not turn: the terms vanish, the stationary model is recovered;
* the families' NumPy forces for the compiled right-hand side; central differences for the Jacobian;
* the core's modes at each speed for the Campbell diagram, and a root of f_mode(n) - n / 60 order found
  by bisection on the core for its crossings.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.optimize

from herringbone.config.train import parse_train
from herringbone.model.elements import carrier_frame
from herringbone.model.planetary import natural_modes
from herringbone.model.planetary.matrices import centripetal_matrix, mass_matrix
from herringbone.model.planetary.train_stage import classify_modes
from herringbone.model.train import build_train
from herringbone.results.campbell import campbell
from herringbone.systems.train_batch import train_batch
from herringbone.systems.train_statics import modal_analysis, static_equilibrium

from .test_planetary_train import train_data


def _frame_train(n: int, rpm: float, **stage):
    d = train_data(n, carrier_frame_terms=True, **stage)
    d["excitation"] = {"input_speed_rpm": rpm}
    cfg = parse_train(d)
    return cfg, build_train(cfg)


def _carrier_speed(spec, rpm: float) -> float:
    """Omega_c [rad/s] from Willis' speeds (sun input, ring held: Z_s / (Z_s + Z_r) of the sun's speed)."""
    return spec.info["planetary"]["member_speed"]["carrier"] * rpm * 2.0 * math.pi / 60.0


@pytest.mark.parametrize("n, rpm", [(3, 3000.0), (3, 30000.0), (4, 20000.0), (5, 12000.0)])
def test_modes_equal_the_gyroscopic_core(n, rpm):
    """Every elastic frequency at speed equals the core's gyroscopic modes to 1e-9, with Lin and Parker's classes."""
    cfg, spec = _frame_train(n, rpm)
    wc = _carrier_speed(spec, rpm)
    assert wc == pytest.approx(rpm * 2 * math.pi / 60 * 26 / 120, rel=1e-12)  # Z_s / (Z_s + Z_r), by hand
    modes = modal_analysis(spec.with_clearance_scale(0.0))
    ref = natural_modes(cfg.planetary[0], carrier_speed_rad_s=wc)
    assert modes.frequency_hz[0] < 1e-3 and ref.frequencies_Hz[0] < 1e-3
    np.testing.assert_allclose(modes.frequency_hz[1:], ref.frequencies_Hz[1:], rtol=1e-9, atol=0.0)
    at_rest = natural_modes(cfg.planetary[0]).frequencies_Hz
    assert np.max(np.abs(modes.frequency_hz - at_rest)) > 5.0  # the terms matter at this speed (Hz)
    got = classify_modes(spec, cfg.planetary[0], modes.frequency_hz, modes.shapes)
    assert got[1:] == ref.classes[1:]
    assert got.count("translational") == 12 and got.count("rotational") >= 5


def test_rigid_rotation_is_a_steady_state():
    """Carrier and planets turned together by theta_c (the planets carried along the tangent, u_c = r_c theta_c):
    no centripetal force in the corrected K_Omega, in the core and in the train; Lin and Parker's
    diag(m, m, 0) per body gives the generalised force N m_p u_c on u_c (per Omega^2), derived by hand: each
    planet's eta_n = u_c meets -m_p Omega^2 eta_n, transmitted to u_c by its bearing."""
    st = parse_train(train_data(4)).planetary[0]
    n = mass_matrix(st).shape[0]
    rot = np.zeros(n)
    rot[2] = 1.0                               # u_c
    for k in range(4):
        rot[9 + 3 * k + 1] = 1.0               # eta_n = u_c
    np.testing.assert_allclose(centripetal_matrix(st) @ rot, 0.0, atol=1e-15)
    lp = np.zeros((n, n))
    for j in range(7):
        lp[3 * j:3 * j + 2, 3 * j:3 * j + 2] = np.eye(2) * mass_matrix(st)[3 * j, 3 * j]
    assert rot @ lp @ rot == pytest.approx(4 * 0.66, rel=1e-12)
    # the train: its free rotation (sun, planets, carrier) carries no frame force, at any speed
    _, spec = _frame_train(4, 30000.0)
    k = spec.with_clearance_scale(0.0).static_tangent(np.zeros(spec.n_dof))
    k_plain = k - carrier_frame.static_tangent(spec.families[carrier_frame.FAMILY], None, spec.n_dof)
    lam, vec = np.linalg.eigh(0.5 * (k_plain + k_plain.T))
    assert lam[0] < 1e-9 * lam[-1] < lam[1]  # one free rotation (sun, planets, carrier; the ring held)
    phi = vec[:, 0]
    blk = spec.families[carrier_frame.FAMILY]
    f = carrier_frame.static_force(blk, phi)
    assert np.abs(f).max() <= 1e-13 * np.abs(carrier_frame.static_force(blk, np.ones(spec.n_dof))).max()


def test_a_held_carrier_gives_the_stationary_model():
    """Sun input, ring output, carrier held: the carrier does not turn, the frame terms are zero."""
    d = train_data(3, carrier_frame_terms=True)
    d["load"] = {**d["load"], "output_stations": ["s.ring"]}
    st = d["planetary"][0]
    st["ring"] = {**st["ring"], "support": {"translational_N_per_m": 1e8, "torsional_Nm_per_rad": "free"}}
    st["carrier"] = {**st["carrier"], "support": {"translational_N_per_m": 1e8, "torsional_Nm_per_rad": 1e9}}
    spec = build_train(parse_train(d))
    assert np.all(spec.families[carrier_frame.FAMILY].per_point["speed"] == 0.0)
    d["planetary"][0]["carrier_frame_terms"] = False
    plain = build_train(parse_train(d))
    f = modal_analysis(spec.with_clearance_scale(0.0)).frequency_hz
    f0 = modal_analysis(plain.with_clearance_scale(0.0)).frequency_hz
    assert f[0] < 1e-3 and f0[0] < 1e-3  # the free rotation (sun, planets, ring)
    np.testing.assert_allclose(f[1:], f0[1:], rtol=1e-12)


def test_jacobian_against_central_differences():
    """The family's analytic (dfdq, dfdv) against central differences of its force (linear: exact to round-off)."""
    _, spec = _frame_train(3, 20000.0)
    blk = spec.families[carrier_frame.FAMILY]
    n = spec.n_dof
    rng = np.random.default_rng(3)
    q, v = rng.normal(size=(n, 1)), rng.normal(size=(n, 1))
    dq, dv = carrier_frame.jacobian(blk, np.zeros(1), q, v, spec.omega)
    h = 1e-3
    for i in range(n):
        e = np.zeros((n, 1))
        e[i] = h
        fq = (carrier_frame.force(blk, 0, q + e, v, spec.omega) - carrier_frame.force(blk, 0, q - e, v, spec.omega))
        fv = (carrier_frame.force(blk, 0, q, v + e, spec.omega) - carrier_frame.force(blk, 0, q, v - e, spec.omega))
        np.testing.assert_allclose(dq[0, :, i], fq[:, 0] / (2 * h), rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(dv[0, :, i], fv[:, 0] / (2 * h), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(dv[0], -dv[0].T, atol=0)  # gyroscopic: skew


def test_kernel_rhs_equals_numpy_forces_with_the_frame():
    """The compiled right-hand side against M^-1 (f - forces) on random states, three points at different speeds
    (each point's carrier speed follows its own excitation frequency)."""
    specs = [_frame_train(3, rpm, half_backlash_um=2.0, stiffness_variation=0.3, te_amplitude_um=1.0)[1]
             for rpm in (5000.0, 20000.0, 40000.0)]
    batch = train_batch(specs)
    rng = np.random.default_rng(7)
    n = specs[0].n_dof
    y = rng.normal(scale=4.0, size=(2 * n, len(specs)))
    for psi in (0.0, 1.3):
        got = batch.rhs(psi, y)
        for p, spec in enumerate(specs):
            q, v = y[:n, p:p + 1], y[n:, p:p + 1]
            f = spec.external_force(np.array([psi]))[:, 0] - spec.dynamic_force(np.array([psi]), q, v)[:, 0]
            np.testing.assert_allclose(got[n:, p], f / spec.mass, rtol=1e-12, atol=1e-12 * np.abs(f / spec.mass).max())


def test_campbell_with_speed_dependent_modes():
    """mode_frequency (mode, rpm) equals the core's gyroscopic modes at each speed; a crossing of the first mesh
    order lies where the core's mode meets the line (bisection on the core), within the grid's interpolation
    error (41 speeds over 500-40000 rpm: the curves bend by < 0.1 Hz between grid speeds)."""
    cfg = parse_train({**train_data(3, torque=50.0, carrier_frame_terms=True),
                       "excitation": {"input_speed_rpm": 3000.0}})
    res = campbell(cfg, (500.0, 40000.0), points=41, mesh_harmonics=1)
    ds = res.dataset
    assert ds.attrs["speed_dependent"] == 1 and ds.mode_frequency.dims == ("mode", "rpm")
    st = cfg.planetary[0]
    per_rpm = 26 / 120 * 2 * math.pi / 60  # Omega_c per input rpm
    for k in (0, 20, 40):
        ref = natural_modes(st, carrier_speed_rad_s=per_rpm * float(ds.rpm[k])).frequencies_Hz
        np.testing.assert_allclose(ds.mode_frequency.values[1:, k], ref[1:], rtol=1e-7)
    mesh = [c for c in res.crossings() if c["kind"] == "mesh"]
    assert mesh
    order = float(ds.order.values[0])   # Z_s (1 - 26/120) per sun revolution
    assert order == pytest.approx(26 * 94 / 120, rel=1e-12)
    c = mesh[0]
    m = c["mode"] - 1

    def gap(rpm):
        return natural_modes(st, carrier_speed_rad_s=per_rpm * rpm).frequencies_Hz[m] - order * rpm / 60.0

    root = scipy.optimize.brentq(gap, c["rpm"] - 1000.0, c["rpm"] + 1000.0, xtol=1e-6)
    assert c["rpm"] == pytest.approx(root, abs=2.0)
    assert c["frequency_hz"] == pytest.approx(order * root / 60.0, abs=0.1)
    res.plot_campbell()


def test_static_equilibrium_at_speed_and_statics_unchanged_at_rest():
    """The loaded stage at 30000 rpm: the equilibrium converges, mesh forces keep F_sn = T_s / (N r_s) (the frame's
    forces act on translations and the free rotation carries none), and the free rotation stays rigid (0 Hz)."""
    d = train_data(3, torque=150.0, half_backlash_um=2.0, carrier_frame_terms=True)
    d["excitation"] = {"input_speed_rpm": 30000.0}
    spec = build_train(parse_train(d))
    eq = static_equilibrium(spec)
    assert eq.success, eq.message
    names = spec.families["helical_mesh"].names
    force = eq.outputs["helical_mesh"]["mesh_force"] * spec.scales.force
    sun = np.array([force[names.index(f"s.sun-p{k + 1}")] for k in range(3)])
    np.testing.assert_allclose(sun, 150.0 / (3 * 0.0387), rtol=1e-9)
    assert modal_analysis(spec, eq).frequency_hz[0] < 1e-3


@pytest.mark.slow  # the first run of this family set compiles the RK4 loop
def test_simulation_from_the_equilibrium_at_speed_stays_there():
    """planetary-spur at 20000 rpm with the frame's terms, no stiffness wave or TE: the loaded equilibrium (NumPy
    statics, centripetal softening included) is a fixed point of the kernel (its frame forces balance as the
    statics' do; the free rotation does not drift, as it would with Lin and Parker's K_Omega)."""
    from herringbone.config.run import load_run
    from herringbone.results.simulation import simulate

    run = load_run("planetary-spur", {"planetary.stage1.stiffness_variation": 0.0, "planetary.stage1.te_amplitude_um": 0.0,
                                      "planetary.stage1.carrier_frame_terms": True,
                                      "excitation.input_speed_rpm": 20000.0})
    res = simulate(run, transient_periods=0, recorded_periods=40)
    ds = res.dataset
    sun = [list(ds.helix.values).index(f"stage1.sun-p{k}") for k in (1, 2, 3)]
    np.testing.assert_allclose(ds.mesh_force.values[:, sun], 200.0 / (3 * 0.0387), rtol=1e-8)
    q = ds.q.values
    np.testing.assert_allclose(q, np.broadcast_to(q[:1], q.shape), rtol=0, atol=1e-8 * np.abs(q).max())
