"""The paper's train, assembled from elements, against hand calculations (model-notes §2 formulation).

Ported from the 24-DOF assembly tests (tests/model/test_assembly.py before issue 9): the same hand
numbers, now read from the train built from the flat ``paper`` configuration.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from herringbone.config.run import load_run


@pytest.fixture(scope="module")
def spec():
    return load_run("paper").spec()


def _i(spec, name):
    return spec.dof_names.index(name)


def test_equivalent_mass_and_mesh_damping_by_hand(spec):
    # solid-disc inertias J = m r^2/2 give m_e = (1/2) m1 m2/(m1 + m2) (Eq. 31 by hand)
    m1, m2 = 5.35, 14.87
    assert math.isclose(spec.scales.m_e, 0.5 * m1 * m2 / (m1 + m2), rel_tol=1e-12)
    h = spec.info["helices"][0]
    # Eq. 12 corrected: c_m = 2 xi sqrt(k_bar m_e)
    assert math.isclose(h.damping, 2 * 0.075 * math.sqrt(h.wave.mean * spec.scales.m_e), rel_tol=1e-12)
    # dimensionless: c_bar = c_m/(m_e omega_n) = 2 xi for the reference helix
    assert math.isclose(spec.families["helical_mesh"].per_point["c"][0], 0.15, rel_tol=1e-12)


def test_reference_scales_match_hand_iso_numbers(spec):
    # ISO 6336-1 forms + the paper's wave: k_bar = b [c_ga (eps-1) + c' (2-eps)], with the
    # ISO numbers c' = 12.4515 and c_ga = 17.0122 N/(mm um) of this pair (eps 1.48836)
    eps = spec.info["helices"][0].geometry.eps_alpha
    k_hand = 60.0 * (17.0122 * (eps - 1) + 12.4515 * (2 - eps)) * 1e6  # N/m
    assert math.isclose(spec.scales.k_ref, k_hand, rel_tol=2e-5)
    assert math.isclose(spec.scales.omega_n, math.sqrt(k_hand / spec.scales.m_e), rel_tol=2e-5)
    # f_m = 0.1 = lam F/(k_bar L) with F = T1/r1 and T_p = 2 T1 (model-notes §2.9, §4 row 21)
    lam = math.cos(math.radians(20)) * math.cos(math.radians(22))
    r1 = 22 * 5e-3 / math.cos(math.radians(22)) / 2
    assert math.isclose(spec.info["input_torque"], 2 * 0.1 * k_hand * 1e-6 * r1 / lam, rel_tol=2e-5)


def test_stiffness_symmetric_with_rigid_rotation_null_space(spec):
    K = spec.static_tangent(np.zeros(spec.n_dof))
    np.testing.assert_allclose(spec.K, spec.K.T)
    # rigid rotation: theta1 = theta3 = phi, theta2 = theta4 = phi r1/r2 (model-notes §2.8); in the scaled
    # coordinates theta_bar = r theta / L every pitch-arc entry is equal
    mode = np.zeros(spec.n_dof)
    for g in ("g1", "g2", "g3", "g4"):
        mode[_i(spec, f"{g}.theta")] = 0.5
    np.testing.assert_allclose(np.abs(spec.rigid_modes[:, 0]), np.abs(mode), atol=1e-15)
    assert np.abs(spec.K @ mode).max() < 1e-12 * np.abs(spec.K).max()
    mesh = spec.families["helical_mesh"]
    assert np.abs(np.einsum("ek,ek->e", mesh.per_point["g"], mode[mesh.dof])).max() < 1e-15
    assert np.all(np.linalg.eigvalsh(0.5 * (K + K.T)) > -1e-9 * np.abs(K).max())


def test_mesh_rows_have_opposite_axial_signs_and_cancel_axial_force(spec):
    mesh = spec.families["helical_mesh"]
    G = np.zeros((2, spec.n_dof))
    for e in range(2):
        G[e, mesh.dof[e]] = mesh.per_point["g"][e]
    z1, z3, z2, z4 = (_i(spec, f"{g}.z") for g in ("g1", "g3", "g2", "g4"))
    assert G[0, z1] == -G[1, z3] and G[0, z2] == -G[1, z4]
    f = -G.T @ np.array([123.0, 123.0])  # equal mesh forces: no net axial force on either body
    assert f[z1] + f[z3] == 0.0 and f[z2] + f[z4] == 0.0
    # direction cosines form a unit vector (x, y, z scale alike); theta entry lever/r = cos(alpha_t) cos(beta_b)
    x1, y1, t1 = (_i(spec, f"g1.{d}") for d in ("x", "y", "theta"))
    assert math.isclose(G[0, x1] ** 2 + G[0, y1] ** 2 + G[0, z1] ** 2, 1.0, rel_tol=1e-12)
    alpha_t = math.atan(math.tan(math.radians(20)) / math.cos(math.radians(22)))
    beta_b = math.asin(math.sin(math.radians(22)) * math.cos(math.radians(20)))
    assert math.isclose(G[0, t1], math.cos(alpha_t) * math.cos(beta_b), rel_tol=1e-12)


def test_loads_balanced_torque_and_gravity(spec):
    S = spec.topology.scale
    f = spec.f_const * spec.scales.k_ref * spec.scales.length / S  # SI: N and N m
    t1 = spec.info["input_torque"] / 2
    assert math.isclose(f[_i(spec, "g1.theta")], t1) and math.isclose(f[_i(spec, "g3.theta")], t1)
    assert math.isclose(f[_i(spec, "g2.theta")], -t1 * 41 / 22, rel_tol=1e-12)
    assert math.isclose(f[_i(spec, "g4.theta")], -t1 * 41 / 22, rel_tol=1e-12)
    weight = -sum(f[i] for i, n in enumerate(spec.dof_names) if n.endswith(".y"))
    assert math.isclose(weight, 9.81 * (2 * 5.35 + 2 * 14.87 + 2 * 1.5 + 2 * 2.0), rel_tol=1e-12)


def test_cage_ratio_follows_eq14(spec):
    # omega_c = (Omega/2)(1 - D_w/d_m), Omega1 = omega_m/z1, output shaft turns the other way
    ratio = spec.families["ball_bearing"].shared["cage_ratio"]
    assert math.isclose(ratio[0], 0.5 * (1 - 10 / 65) / 22, rel_tol=1e-12)
    assert math.isclose(ratio[2], -0.5 * (1 - 11.5 / 75) / 41, rel_tol=1e-12)
    frozen = load_run("paper", {"bearings.cage": "frozen"}).spec()
    assert np.all(frozen.families["ball_bearing"].shared["cage_ratio"] == 0.0)


def test_diametral_clearance_halves_the_offset():
    b = load_run("paper", {"bearings.A.clearance_kind": "diametral"}).spec().info["ball_bearings"]
    assert math.isclose(b[0].clearance, 15e-6) and math.isclose(b[2].clearance, 30e-6)


def test_zero_backlash_is_allowed():
    spec = load_run("paper", {"mesh.half_backlash_um": 0.0}).spec()
    assert np.all(spec.families["helical_mesh"].per_point["b"] == 0.0) and np.all(np.isfinite(spec.f_const))
