"""ISO 6336-1 fidelity: the plane of c' and c_gamma, the resonance speed n_E1, validity limits,
and the mesh-stiffness wave for contact ratios of 2 or more (issue 16).

Independent sources:
* [ISO] ISO 6336-1:2019 (third edition), clauses quoted one line per test;
* [HAND] formulas written out in this file with plain ``math``/``numpy`` (ISO's Formulae (6)-(8)
  for n_E1 and m_red, the transverse contact ratio, the n/(n+1)-pair durations);
* [QUAD] numerical Fourier integrals with scipy.integrate.quad.
"""

from __future__ import annotations

import logging
import math

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import quad

from herringbone.config import load_config, with_values
from herringbone.errors import ConfigError
from tests.model.si import si_pair
from herringbone.model.geometry import gear_pair_geometry
from herringbone.model.iso6336 import iso6336_stiffness, specific_load_warnings
from herringbone.model.mesh_stiffness import (
    RectangularMeshStiffness,
    consistent_pair_factor,
    mesh_stiffness_wave,
    normal_line_factor,
)
from herringbone.model.stiffness_report import model_warnings, stiffness_report

DEG = math.pi / 180.0

#: a second pair for the n_E1 check: shifted, other module, helix and inertias
SECOND_PAIR = {
    "gears.teeth_pinion": 30, "gears.teeth_gear": 67, "gears.normal_module_mm": 3.0,
    "gears.helix_angle_deg": 15.0, "gears.face_width_mm": 40.0,
    "gears.profile_shift_pinion": 0.3, "gears.profile_shift_gear": -0.1,
    "gears.inertia_pinion_kg_m2": 4.0e-3, "gears.inertia_gear_kg_m2": 9.5e-2,
}


def _two_disc_speed(model) -> float:
    """Pinion speed (rpm) at which the mesh frequency meets the torsional mesh mode of the
    two-disc model (gear 1 and gear 2, shafts and bearings rigid): the library's mean
    normal-line mesh stiffness on the library's levers and inertias, solved with eigh."""
    k = model.waves[0].mean
    l1, l2 = model.G[0, 3], -model.G[0, 7]
    j1, j2 = model.masses[3], model.masses[7]
    K = k * np.array([[l1 * l1, -l1 * l2], [-l1 * l2, l2 * l2]])
    w2 = scipy.linalg.eigh(K, np.diag([j1, j2]), eigvals_only=True)
    omega = math.sqrt(max(w2))  # the other eigenvalue is the rigid rotation (0)
    return 60.0 * omega / (2.0 * math.pi * model.geometry.z1)


def _rigid_support_speed(model) -> float:
    """The same speed from the assembled 24-DOF matrices: translations and bearing nodes locked
    (shafts and bearings rigid), the two halves of each shaft joined rigidly (theta1 = theta3,
    theta2 = theta4), both mesh lines at their mean stiffness k_i G_i^T G_i."""
    T = np.zeros((24, 2))
    T[[3, 11], 0] = 1.0  # theta1 = theta3 = pinion rotation
    T[[7, 15], 1] = 1.0  # theta2 = theta4 = wheel rotation
    K = model.K + sum(w.mean * np.outer(model.G[i], model.G[i]) for i, w in enumerate(model.waves))
    w2 = scipy.linalg.eigh(T.T @ K @ T, T.T @ model.M @ T, eigvals_only=True)
    return 60.0 * math.sqrt(max(w2)) / (2.0 * math.pi * model.geometry.z1)


def _iso_n_e1(model) -> float:
    """[ISO] Formulae (6)-(8) in the standard's units: n_E1 = 30000/(pi z1) sqrt(c_ga/m_red),
    m_red = J1* J2*/(J1* rb2^2 + J2* rb1^2), J* per mm of face width, rb in mm [HAND]."""
    cfg = model.config.gears
    z1, z2 = cfg.teeth_pinion, cfg.teeth_gear
    mn, b = cfg.normal_module_mm, cfg.face_width_mm
    beta, an = cfg.helix_angle_deg * DEG, cfg.normal_pressure_angle_deg * DEG
    at = math.atan(math.tan(an) / math.cos(beta))
    rb1 = z1 * mn / math.cos(beta) / 2 * math.cos(at)  # mm
    rb2 = z2 * mn / math.cos(beta) / 2 * math.cos(at)
    j1 = model.masses[3] * 1e6 / b  # kg mm^2 per mm of face width
    j2 = model.masses[7] * 1e6 / b
    m_red = j1 * j2 / (j1 * rb2**2 + j2 * rb1**2)  # kg/mm
    c_ga = model.iso.c_gamma_alpha / 1e9  # N/(mm um)
    return 30000.0 / (math.pi * z1) * math.sqrt(c_ga / m_red)


def _iso_config(extra: dict) -> dict:
    return {"stiffness.plane": "transverse", "stiffness.wave": "consistent", **extra}


@pytest.mark.parametrize("pair", [{}, SECOND_PAIR], ids=["paper_pair", "second_pair"])
def test_transverse_reading_reproduces_iso_resonance_speed(pair):
    # [ISO] 6.5.3: "m_red is the relative mass of a gear pair, i.e. of the mass per unit face
    # width of each gear, referred to its base radius or to the line of action" (Formula (7)).
    model = si_pair(with_values(load_config("paper"), _iso_config(pair)))
    assert model.waves[0].mean == pytest.approx(
        model.iso.c_gamma_alpha * model.geometry.face_width / math.cos(model.geometry.beta_b) ** 2,
        rel=1e-13)
    assert _two_disc_speed(model) == pytest.approx(_iso_n_e1(model), rel=1e-6)
    assert _rigid_support_speed(model) == pytest.approx(_iso_n_e1(model), rel=1e-6)


@pytest.mark.parametrize("pair", [{}, SECOND_PAIR], ids=["paper_pair", "second_pair"])
def test_normal_reading_misses_iso_resonance_by_cos_beta_b(pair):
    # [ISO] 9.1: "The value c' for helical gears is the maximum stiffness calculated in the
    # transverse plane"; read on the normal line it lowers the mode by cos(beta_b) [HAND].
    model = si_pair(with_values(load_config("paper"), {**_iso_config(pair), "stiffness.plane": "normal"}))
    ratio = _two_disc_speed(model) / _iso_n_e1(model)
    assert ratio == pytest.approx(math.cos(model.geometry.beta_b), rel=1e-6)
    assert ratio < 0.97  # 0.936 (paper pair) and 0.940: a real difference, not round-off


def test_plane_defaults_and_paper_preset():
    # [ISO] 9.3.2.6 a): "c_gamma_beta and c_gamma_alpha are defined in the transverse direction
    # in the plane of action." -> default 'transverse'; the paper preset keeps 'normal'.
    from herringbone.config import parse_config

    assert parse_config({}).stiffness.plane == "transverse"
    paper = load_config("paper")
    assert paper.stiffness.plane == "normal"
    # paper preset numbers unchanged: k_bar = 880.73 N/um (docs/model.md §3, paper wave, ISO forms)
    m = si_pair(paper)
    assert m.k_ref / 1e6 == pytest.approx(880.73, abs=0.005)
    user = si_pair(with_values(paper, {"stiffness.plane": "transverse"}))
    bb = math.asin(math.sin(22 * DEG) * math.cos(20 * DEG))  # [HAND] 20.6106 deg
    assert user.k_ref / m.k_ref == pytest.approx(1 / math.cos(bb) ** 2, rel=1e-13)
    assert 1 / math.cos(bb) ** 2 == pytest.approx(1.1414, abs=1e-4)  # the 14 % of docs/model.md §12
    with pytest.raises(ValueError, match="plane"):
        normal_line_factor(bb, "axial")  # type: ignore[arg-type]


# ---------------------------------------------------------------------------
# validity range of method B
# ---------------------------------------------------------------------------


def test_helix_angle_above_30_deg_warns(caplog):
    # [ISO] 9.3.3.1: "for spur gears with eps_alpha >= 1,2 and helical gears with beta <= 30 deg,
    # the mesh stiffness: c_gamma_alpha = c'(0,75 eps_alpha + 0,25)"
    geo = gear_pair_geometry(22, 41, 5e-3, 20 * DEG, 35 * DEG, 60e-3)
    with caplog.at_level(logging.WARNING, logger="herringbone.model.iso6336"):
        iso = iso6336_stiffness(geo)
    (w,) = [w for w in iso.warnings if w.quantity == "helix_angle"]
    assert w.value == pytest.approx(35.0) and "9.3.3.1" in w.clause
    assert "9.3.3.1" in caplog.text and "30 deg" in caplog.text
    assert not iso6336_stiffness(gear_pair_geometry(22, 41, 5e-3, 20 * DEG, 30 * DEG, 60e-3)).warnings


def test_profile_shift_outside_q_fit_warns():
    # [ISO] 9.3.2.2 NOTE: "Formulae (83) and (84) apply for the range x1 >= x2; -0,5 <= x1 + x2 <= 2,0"
    geo = gear_pair_geometry(22, 41, 5e-3, 20 * DEG, 22 * DEG, 60e-3, x1=-0.2, x2=0.3)
    (w,) = iso6336_stiffness(geo).warnings
    assert w.quantity == "profile_shift" and "x1 >= x2" in w.message
    ok = gear_pair_geometry(22, 41, 5e-3, 20 * DEG, 22 * DEG, 60e-3, x1=0.3, x2=-0.2)
    assert not iso6336_stiffness(ok).warnings


def test_specific_load_range():
    # [ISO] 9.3.1 g): "specific load (F_t K_A)/b >= 100 N/mm"; 9.3.2.2 NOTE: deviations stated
    # "in range 100 <= F_bt/b <= 1600 N/mm"
    awt = 20 * DEG
    (low,) = specific_load_warnings(99.9e3, False, awt)
    assert low.value == pytest.approx(99.9) and low.unit == "N/mm" and "9.3.1 g)" in low.clause
    assert "low_load_correction" in low.message
    assert specific_load_warnings(100e3, False, awt) == []
    # F_bt = F_t/cos(alpha_wt): 1503.5 N/mm of F_t is 1600.0 N/mm on the line of action [HAND]
    assert specific_load_warnings(1600e3 * math.cos(awt) * 0.9999, False, awt) == []
    (high,) = specific_load_warnings(1600e3 * math.cos(awt) * 1.0001, False, awt)
    assert high.value == pytest.approx(1600.16, abs=0.01) and "9.3.2.2" in high.clause
    # in the stiffness result and the report: the paper preset runs at 1.68 N/mm per helix
    geo = gear_pair_geometry(22, 41, 5e-3, 20 * DEG, 22 * DEG, 60e-3)
    iso = iso6336_stiffness(geo, tangential_load_per_width=50e3)
    assert [w.quantity for w in iso.warnings] == ["specific_load"]
    assert iso.to_dict()["warnings"][0].startswith("specific load")
    paper = si_pair(load_config("paper"))
    # [HAND] T_p/2/r1/b with T_p = 11.99 N m (docs/model.md §11), r1 = 59.3194 mm, b = 60 mm
    (w,) = model_warnings(paper.spec)
    assert w.value == pytest.approx(paper.input_torque / 2 / 59.3194e-3 / 60e-3 * 1e-3, rel=1e-5)
    assert w.value == pytest.approx(1.68, abs=0.01)
    rows = stiffness_report(paper.spec)["validity (ISO 6336-1 method B, ISO 21771)"]
    assert rows[0][0] == "specific_load" and "9.3.1 g)" in rows[0][3]


# ---------------------------------------------------------------------------
# contact ratios of 2 or more
# ---------------------------------------------------------------------------

HCR = dict(z1=60, z2=90, normal_module=2e-3, normal_pressure_angle=15 * DEG, helix_angle=30 * DEG,
           face_width=60e-3, addendum_coeff=1.2, dedendum_coeff=1.45)


def _hand_eps(z1, z2, mn, an, beta, ha):
    """[HAND] transverse contact ratio of an unshifted pair at the reference centre distance."""
    mt = mn / math.cos(beta)
    at = math.atan(math.tan(an) / math.cos(beta))
    r1, r2 = z1 * mt / 2, z2 * mt / 2
    rb1, rb2 = r1 * math.cos(at), r2 * math.cos(at)
    ra1, ra2 = r1 + ha * mn, r2 + ha * mn
    g = math.sqrt(ra1**2 - rb1**2) + math.sqrt(ra2**2 - rb2**2) - (r1 + r2) * math.sin(at)
    return g / (math.pi * mt * math.cos(at))


def test_high_contact_ratio_wave_against_hand_calculation():
    # [ISO] 9.2.3: "By superposition of the single stiffness of all tooth pairs simultaneously in
    # contact, an expression for the calculation of c_gamma was developed." (Formula (93))
    geo = gear_pair_geometry(**HCR)
    eps = _hand_eps(60, 90, 2e-3, 15 * DEG, 30 * DEG, 1.2)
    assert geo.eps_alpha == pytest.approx(eps, rel=1e-12)
    assert 2.0 < eps < 3.0  # 2.0754 [HAND]
    iso = iso6336_stiffness(geo)
    b = HCR["face_width"]
    w = mesh_stiffness_wave(iso, b, variant="consistent", phase=0.3)
    assert w.pairs_low == 2
    # levels: two pairs 1.75 c' b, three pairs 2.5 c' b [HAND: 0.75 m + 0.25]
    assert w.k_single == pytest.approx(1.75 * iso.c_prime * b, rel=1e-14)
    assert w.k_double == pytest.approx(2.5 * iso.c_prime * b, rel=1e-14)
    assert w.mean == pytest.approx(iso.c_gamma_alpha * b, rel=1e-13)
    assert w.mean == pytest.approx(iso.c_prime * b * (0.75 * eps + 0.25), rel=1e-12)
    T = 1.0e-3
    assert w.contact_duration(2, T) == pytest.approx((3 - eps) * T, rel=1e-12)
    assert w.contact_duration(3, T) == pytest.approx((eps - 2) * T, rel=1e-12)
    assert w.contact_duration(1, T) == 0.0 == w.single_contact_duration(T)
    assert w.double_contact_duration(T) == pytest.approx((3 - eps) * T, rel=1e-12)
    # sampled wave: three pairs for a fraction eps - 2 of the period, starting at the phase
    tt = (np.arange(200000) + 0.5) / 200000
    assert np.mean(w.value(tt) == w.k_double) == pytest.approx(eps - 2, abs=1e-5)
    assert w.value(0.3) == w.k_double and w.value(0.3 + (eps - 2) + 1e-9) == w.k_single
    # Fourier coefficients against quadrature [QUAD]
    a, bb = w.fourier(6)
    edges = [0.3, 0.3 + eps - 2]
    mean_q = quad(lambda t: w.value(t), 0, 1, points=edges, limit=200)[0]
    assert mean_q == pytest.approx(w.mean, rel=1e-10)
    for ell in range(1, 7):
        aq = 2 * quad(lambda t: w.value(t) * math.cos(2 * math.pi * ell * t), 0, 1, points=edges, limit=200)[0]
        bq = 2 * quad(lambda t: w.value(t) * math.sin(2 * math.pi * ell * t), 0, 1, points=edges, limit=200)[0]
        assert a[ell - 1] == pytest.approx(aq, abs=1e-9 * w.delta_k)
        assert bb[ell - 1] == pytest.approx(bq, abs=1e-9 * w.delta_k)
    # the paper's one/two-pair reading does not exist here
    with pytest.raises(ValueError, match="stiffness.wave"):
        mesh_stiffness_wave(iso, b, variant="paper")


def test_integer_contact_ratio_is_a_constant_wave():
    # [HAND] eps_alpha = 2 exactly: always two pairs, the wave is constant at k_single
    w = RectangularMeshStiffness(k_single=1.75e9, k_double=2.5e9, eps_alpha=2.0, phase=0.2)
    assert w.pairs_low == 2 and w.high_contact_fraction == 0.0
    assert w.mean == 1.75e9
    np.testing.assert_array_equal(w.value(np.linspace(0, 1, 11)), 1.75e9)
    assert np.all(w.fourier(5)[0] == 0.0)
    assert [consistent_pair_factor(m) for m in (1, 2, 3)] == [1.0, 1.75, 2.5]


def test_high_contact_ratio_model_builds_with_consistent_wave():
    cfg = {"gears.teeth_pinion": 60, "gears.teeth_gear": 90, "gears.normal_module_mm": 2.0,
           "gears.normal_pressure_angle_deg": 15.0, "gears.helix_angle_deg": 30.0,
           "gears.addendum_coeff": 1.2, "gears.dedendum_coeff": 1.45}
    paper = load_config("paper")
    with pytest.raises(ConfigError, match="stiffness.wave"):
        si_pair(with_values(paper, cfg))
    m = si_pair(with_values(paper, {**cfg, "stiffness.wave": "consistent"}))
    assert m.waves[0].pairs_low == 2
    assert m.k_ref == pytest.approx(m.iso.c_gamma_alpha * 60e-3, rel=1e-13)  # plane 'normal' (preset)
    rows = dict((r[0], r[1]) for r in stiffness_report(m.spec)["mesh stiffness wave (Eq. 9)"])
    T = m.mesh_period
    eps = m.geometry.eps_alpha
    assert rows["contact_duration_2_pairs"] == pytest.approx((3 - eps) * T, rel=1e-12)
    assert rows["contact_duration_3_pairs"] == pytest.approx((eps - 2) * T, rel=1e-12)


def test_general_wave_keeps_the_documented_coefficients_below_two():
    # docs/model.md §3 table (default ISO forms, gamma = 0, N/um), printed before the wave was
    # generalised to n/(n+1) pairs: for 1 <= eps_alpha < 2 (n = 1) the coefficients are unchanged
    geo = gear_pair_geometry(22, 41, 5e-3, 20 * DEG, 22 * DEG, 60e-3)
    iso = iso6336_stiffness(geo)
    table = {
        "paper": ([6.363, -6.346, 6.318, -6.278, 6.228], [173.971, 0.465, 57.372, 0.925, 33.690]),
        "consistent": ([13.029, -12.995, 12.937, -12.856, 12.752], [356.233, 0.952, 117.479, 1.894, 68.985]),
    }
    for variant, (a_ref, b_ref) in table.items():
        w = mesh_stiffness_wave(iso, 60e-3, variant=variant)
        assert w.pairs_low == 1 and w.high_contact_fraction == w.eps_alpha - 1.0
        a, b = w.fourier(5)
        np.testing.assert_allclose(a / 1e6, a_ref, atol=1e-3)
        np.testing.assert_allclose(b / 1e6, b_ref, atol=1e-3)
    assert mesh_stiffness_wave(iso, 60e-3).mean / 1e6 == pytest.approx(880.73, abs=0.005)
