"""Static equilibrium and linear modes of the paper train against hand statics and a simulated frequency sweep.

The two-stage train's statics (torque balance) and modes (hand-assembled matrices), the floating pinion's
load sharing and the paper preset against the stored pre-redesign numbers are checked in tests/train/ and
tests/reference/; here: the hand statics of the paper's bearings under load variants, the rest position
inside the backlash, the rigid rotation, the mesh energy share, and the modes against a response sweep.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from herringbone.config.run import load_run
from herringbone.integrate.fixed_step import integrate_rk4
from herringbone.model.bearing import static_displacement
from herringbone.systems.train_batch import train_batch
from herringbone.systems.train_statics import modal_analysis, static_equilibrium

BETA, ALPHA_N = math.radians(22.0), math.radians(20.0)
ALPHA_T = math.atan(math.tan(ALPHA_N) / math.cos(BETA))
BETA_B = math.asin(math.sin(BETA) * math.cos(ALPHA_N))
S_A, LAM = math.sin(ALPHA_T) * math.cos(BETA_B), math.cos(ALPHA_T) * math.cos(BETA_B)  # docs/model.md §4
LEVER1 = 22 * 5e-3 / (2 * math.cos(BETA)) * LAM  # r_1 cos(alpha_t) cos(beta_b) = 51.68 mm


@pytest.mark.parametrize(
    "overrides",
    [{}, {"mesh.half_backlash_um": 0.0}, {"load.input_torque_Nm": 800.0}, {"bearings.A.clearance_um": 0.0},
     {"bearings.B.clearance_kind": "diametral", "mesh.half_backlash_um": 20.0}],
)
def test_static_equilibrium_by_hand(overrides):
    spec = load_run("paper", overrides).spec()
    eq = static_equilibrium(spec)
    assert eq.success, eq.message
    # Torque balance of the pinion: F_n = T1/(2 r_b1 cos beta_b) per helix; delta = b_m + F_n/k_bar (in contact)
    helix = spec.info["helices"][0]
    f_n = spec.info["input_torque"] / 2 / LEVER1
    delta = helix.half_backlash + f_n / helix.wave.mean
    np.testing.assert_allclose(eq.outputs["helical_mesh"]["mesh_deflection"] * spec.scales.length, delta, rtol=1e-9)
    # Each bearing node carries its gear's mesh force and the weight of gear and node (statics by hand)
    grav = 9.81
    fb = eq.outputs["ball_bearing"]["bearing_force"] * spec.scales.force  # N, force the node exerts on the balls
    m_p, m_g, m_a, m_b = 5.35, 14.87, 1.5, 2.0
    for k in (0, 1):  # A1, A2
        np.testing.assert_allclose(fb[k], [-S_A * f_n, -LAM * f_n - (m_p + m_a) * grav], rtol=1e-8, atol=1e-9)
    for k in (2, 3):  # B1, B2
        np.testing.assert_allclose(fb[k], [S_A * f_n, LAM * f_n - (m_g + m_b) * grav], rtol=1e-8, atol=1e-9)
    # Second method: the bearing module's own statics gives the same node displacement for that load
    q_si = spec.to_si(eq.q)
    for k, bearing in enumerate(spec.info["ball_bearings"]):
        z = bearing.n_elements
        angles = bearing.cage_phase + 2 * np.pi * np.arange(z) / z  # the balls at t = 0
        x, y = static_displacement(fb[k, 0], fb[k, 1], angles, bearing.contact_constant, bearing.clearance)
        got = [q_si[spec.dof_names.index(f"{bearing.node}.{d}")] for d in "xy"]
        np.testing.assert_allclose(got, [x, y], rtol=1e-7, atol=1e-13)


def test_unloaded_mesh_rests_inside_its_backlash():
    spec = load_run("paper", {"load.mean_load": 0.0}).spec()
    eq = static_equilibrium(spec)
    assert eq.success, eq.message
    b = spec.families["helical_mesh"].per_point["b"]
    assert np.all(np.abs(eq.outputs["helical_mesh"]["mesh_deflection"]) <= b + 1e-12)


def test_modes_rigid_rotation_and_grounded_torsion():
    res = modal_analysis(load_run("paper").spec())
    assert res.rigid.sum() == 1 and res.rigid[0]
    grounded = load_run("paper", {"shafts.pinion.grounded_torsional_stiffness_Nm_per_rad": 1e5}).spec()
    assert not modal_analysis(grounded).rigid.any()
    # mesh energy shares are fractions
    assert np.all(res.mesh_energy_share >= 0) and np.all(res.mesh_energy_share.sum(axis=1) <= 1 + 1e-9)


def test_mesh_energy_share_is_the_log_derivative_of_the_eigenvalue():
    """Second method for the mesh strain-energy share. For K = K_rest + sum_i kappa_i g_i g_i^T and
    mass-normalised modes (phi^T K phi = lambda), the eigenvalue derivative of a simple mode is
    d lambda / d kappa_i = (g_i . phi)^2 (Rayleigh quotient / Hellmann-Feynman), so the share of
    helix i, kappa_i (g_i . phi)^2 / lambda, equals d ln lambda / d ln kappa_i. That derivative is
    taken here by central differences of the natural frequencies with kappa_i scaled by 1 +- 1e-4
    (the bearing loads, hence their tangent stiffness, are fixed by statics; truncation ~1e-8)."""
    spec = load_run("paper").spec()
    eq = static_equilibrium(spec)
    res = modal_analysis(spec, eq)
    lam = res.omega**2
    elastic = ~res.rigid
    mesh = spec.families["helical_mesh"]
    h = 1e-4
    for i in range(len(mesh)):
        lam_pm = []
        for sgn in (1, -1):
            kap = mesh.per_point["kap0"].copy()
            kap[i] *= 1 + sgn * h
            families = {**spec.families, "helical_mesh": mesh.with_per_point(kap0=kap)}
            varied = dataclasses.replace(spec, families=families)
            lam_pm.append(modal_analysis(varied, eq).omega ** 2)
        dlog = (np.log(lam_pm[0][elastic]) - np.log(lam_pm[1][elastic])) / (2 * h)
        np.testing.assert_allclose(res.mesh_energy_share[elastic, i], dlog, rtol=0, atol=1e-6)
    assert res.mesh_energy_share[elastic].max() > 0.1     # the check covers modes the mesh drives
    assert np.all(res.mesh_energy_share[res.rigid] == 0.0)
    assert lam[elastic].min() > 0


def _sweep_amplitude(run, omegas, spp=128, transient=600, recorded=60):
    """Steady amplitude of G q of helix 1 in a batched frequency sweep (direct integration)."""
    specs = [run.with_values({"excitation.frequency_ratio": float(w)}).spec() for w in omegas]
    batch = train_batch(specs)
    y0 = static_equilibrium(specs[0]).state
    traj = integrate_rk4(batch, y0, steps_per_period=spp, transient_periods=transient, recorded_periods=recorded,
                         record_every=4)
    mesh = specs[0].families["helical_mesh"]
    gq = np.einsum("k,rkp->rp", mesh.per_point["g"][0], traj.y[:, mesh.dof[0], :])
    return 0.5 * (gq.max(axis=0) - gq.min(axis=0))


def test_linear_modes_match_response_peaks_of_a_small_forcing_sweep():
    """Natural frequencies of the linearisation = response peaks of the nonlinear model under tiny forcing.

    Second method: direct integration of the full nonlinear model. Time-invariant setting
    (constant mesh stiffness, frozen cage), a transmission error of 0.002 um as the only
    forcing, so the teeth and the loaded balls never change contact state. The two modes
    with the largest mesh strain-energy share are checked.
    """
    run = load_run("paper", {"stiffness.fourier_order": 0, "bearings.cage": "frozen", "mesh.te_amplitude_um": 0.002,
                             "load.fluctuation_ratio": 0.0, "load.mean_load": 0.5, "mesh.damping_ratio": 0.01,
                             "shafts.structural_damping_ratio": 0.005, "bearings.A.damping_ratio": 0.005,
                             "bearings.B.damping_ratio": 0.005})  # light damping: peaks at the undamped frequencies
    res = modal_analysis(run.spec())
    band = (res.omega > 0.3) & (res.omega < 2.5)
    share = np.where(band, res.mesh_energy_share[:, 0], 0.0)
    targets = np.argsort(-share)[:2]
    assert np.all(share[targets] > 0.15)
    for k in targets:
        w0 = res.omega[k]
        omegas = np.linspace(0.96 * w0, 1.04 * w0, 41)
        amp = _sweep_amplitude(run, omegas)
        peak = omegas[np.argmax(amp)]
        assert 0 < np.argmax(amp) < len(omegas) - 1, "the peak must lie inside the sweep"
        assert abs(peak - w0) <= 0.004 * w0, (peak, w0)  # two grid steps
