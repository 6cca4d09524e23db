"""ISO 6336-1:2019 method B dynamic factor K_v (issue 10).

Independent sources:
* [ISO] ISO 6336-1:2019 clause 6.5: Formulae (6)-(8) (n_E1, m_red), the ranges of 6.5.4 and the
  K_v formulae and C_v1..C_v7 of 6.5.9, written out by hand in this file with plain ``math``;
  C_v1..C_v7 and the range logic agree with the public implementation
  MATISO_6336.dynamic_factor_from_range (MATLAB, "Table 8, ISO 6336-1:2019"), which ISO/TR
  6336-30:2017 example 1 (K_v = 1.003) was run against; no worked example with the
  intermediate values (n_E1, B_p, B_f, B_k) was found in the stored public corpus, so the
  worked example below is a hand calculation;
* [TR] ISO/TR 6336-30:2017 example 1 (single helical case-carburized pair, m_n 8 mm, z 17/103,
  b 100 mm, x1 0.145, beta 15.8 deg, a_w 500 mm, accuracy grade 5, C_a 70 um, F_t 127 352 N,
  n1 360 min^-1): K_v = 1.003, c' = 12.37047 and c_gamma_alpha = 17.46485 N/(mm um), as quoted
  in gfsReboucas/Drivetrain MATISO_6336.m (example_01, the reference column);
* [FIDELITY] the n_E1 helper of tests/model/test_iso6336_fidelity.py (Formulae (6)-(8) in the
  standard's units) and the torsional mode of the 24-DOF model with rigid shafts and bearings.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from herringbone.config import load_config, with_values
from tests.model.si import si_pair
from herringbone.model.geometry import gear_pair_geometry
from herringbone.model.iso6336 import iso6336_stiffness
from herringbone.model.dynamic_factor import (
    GearAccuracy,
    dynamic_factor_constants,
    iso_dynamic_factor,
    iso_dynamic_factor_sweep,
    resonance_speed,
    running_in_allowance,
)
from tests.model.test_iso6336_fidelity import SECOND_PAIR, _iso_config, _iso_n_e1, _two_disc_speed


def _hand_cv(e):
    """[ISO] 6.5.9 C_v1..C_v7 for eps_gamma > 2 (the paper pair: 2.919)."""
    assert e > 2.5
    return (0.32, 0.57 / (e - 0.3), 0.096 / (e - 1.56), (0.57 - 0.05 * e) / (e - 1.44), 0.47,
            0.12 / (e - 1.74), 1.0)


def _model(pair=None):
    return si_pair(with_values(load_config("paper"), _iso_config(pair or {})))


def _pair_args(model, line_load_n_per_mm=300.0, k_a=1.25, helices=1):
    geo = model.geometry
    f_t = line_load_n_per_mm * 1e3 * helices * geo.face_width / k_a
    return dict(geometry=geo, stiffness=model.iso, inertia_pinion=helices * model.masses[3],
                inertia_gear=helices * model.masses[7], tangential_load=f_t,
                application_factor=k_a, helices=helices)


@pytest.mark.parametrize("pair", [{}, SECOND_PAIR], ids=["paper_pair", "second_pair"])
def test_resonance_speed_is_iso_formula_and_model_torsional_mode(pair):
    m = _model(pair)
    g = m.geometry
    w, m_red = resonance_speed(g.z1, g.rb1, g.rb2, m.masses[3], m.masses[7],
                               m.iso.c_gamma_alpha * g.face_width)
    assert w * 30 / math.pi == pytest.approx(_iso_n_e1(m), rel=1e-12)  # [FIDELITY] ISO units
    assert w * 30 / math.pi == pytest.approx(_two_disc_speed(m), rel=1e-6)  # model's mode
    # a herringbone pair (two helices, whole gears) has the same n_E1 as one helix with half
    # the inertias [HAND: b cancels in Formula (6)]
    both = iso_dynamic_factor(pinion_speed=10.0, **_pair_args(m, helices=2))
    assert both.n_E1 == pytest.approx(w, rel=1e-13)
    assert both.n_E1_rpm == pytest.approx(_iso_n_e1(m), rel=1e-12)
    assert both.m_red == pytest.approx(2 * m_red, rel=1e-13)


def test_hand_worked_example_in_each_range():
    m = _model()
    g, iso = m.geometry, m.iso
    args = _pair_args(m)  # (F_t K_A)/b = 300 N/mm, grade 6, case-hardened, sigma_Hlim 1500
    w_e1 = iso_dynamic_factor(pinion_speed=1.0, **args).n_E1
    # [HAND] ISO units: um, mm, N/mm
    s2 = math.sqrt(2.0)
    mn, d2 = g.normal_module * 1e3, 2e3 * g.r2
    f_pb, f_f = (0.001 * d2 + 0.4 * mn + 5) * s2, (0.55 * mn + 5) * s2  # ISO 1328-1:2013, A = 6
    y_p, y_f = min(0.075 * f_pb, 3.0), min(0.075 * f_f, 3.0)  # 8.3.5, Eh
    c_ay = (1500 / 97 - 18.45) ** 2 / 18 + 1.5
    cp, line = iso.c_prime / 1e9, 300.0
    bp, bf = cp * (f_pb - y_p) / line, cp * (f_f - y_f) / line
    bk = abs(1 - cp * c_ay / line)
    c1, c2, c3, c4, c5, c6, c7 = _hand_cv(g.eps_gamma)  # eps_gamma = 2.919: the > 2 branch
    k_sub = c1 * bp + c2 * bf + c3 * bk
    k_main = c1 * bp + c2 * bf + c4 * bk + 1
    k_sup = c5 * bp + c6 * bf + c7
    cases = {0.4: ("subcritical", 0.4 * k_sub + 1), 1.0: ("main_resonance", k_main),
             1.3: ("intermediate", k_sup + (k_main - k_sup) * (1.5 - 1.3) / 0.35),
             2.0: ("supercritical", k_sup)}
    n = np.array(list(cases))
    r = iso_dynamic_factor_sweep(pinion_speeds=n * w_e1, **args)
    assert list(r.range) == [c[0] for c in cases.values()]
    assert r.K_v == pytest.approx([c[1] for c in cases.values()], rel=1e-12)
    assert r.N == pytest.approx(n, rel=1e-14)
    assert r.N_S == 0.85
    assert (r.B_k, r.C_a) == pytest.approx((bk, c_ay * 1e-6), rel=1e-12)
    # the pitch line is above 5 m/s at N = 2 but the Eh cap (3 um) holds at all speeds
    assert r.y_p == pytest.approx(np.full(4, y_p * 1e-6), rel=1e-12)


def test_limits_and_continuity_at_the_range_boundaries():
    m = _model()
    args = _pair_args(m)
    w = iso_dynamic_factor(pinion_speed=1.0, **args).n_E1
    eps = 1e-9
    n = np.array([0.0, 1e-6, 1.15 - eps, 1.15 + eps, 1.5 - eps, 1.5, 0.85, 0.85 + eps])
    r = iso_dynamic_factor_sweep(pinion_speeds=n * w, **args)
    c1, c2, c3, c4, *_ = _hand_cv(m.geometry.eps_gamma)
    k_sub = c1 * r.B_p[0] + c2 * r.B_f[0] + c3 * r.B_k
    assert r.K_v[0] == 1.0  # [ISO] subcritical K_v = N K + 1 -> 1 as N -> 0
    assert (r.K_v[1] - 1) / 1e-6 == pytest.approx(k_sub, rel=1e-9)  # slope K
    assert r.K_v[3] == pytest.approx(r.K_v[2], abs=1e-8)  # continuous at 1.15 (interpolation)
    assert r.K_v[5] == pytest.approx(r.K_v[4], abs=1e-8)  # continuous at 1.5
    # [ISO] the standard's formulae jump at N_S: main resonance minus subcritical at N_S
    jump = (c1 * r.B_p[0] + c2 * r.B_f[0] + c4 * r.B_k + 1) - (0.85 * k_sub + 1)
    assert r.K_v[7] - r.K_v[6] == pytest.approx(jump, rel=1e-6)
    assert list(r.range[6:]) == ["subcritical", "main_resonance"]


def test_low_load_lowers_the_main_resonance_limit():
    m = _model()
    r = iso_dynamic_factor(pinion_speed=1.0, **_pair_args(m, line_load_n_per_mm=50.0))
    assert r.N_S == pytest.approx(0.5 + 0.35 * math.sqrt(0.5), rel=1e-14)  # [ISO] 6.5.4
    assert r.line_load == pytest.approx(50e3, rel=1e-13)


def test_contact_ratio_constants():
    assert dynamic_factor_constants(1.4) == (0.32, 0.34, 0.23, 0.90, 0.47, 0.47, 0.75)
    e = 3.0  # [ISO] eps_gamma > 2
    assert dynamic_factor_constants(e) == pytest.approx(
        (0.32, 0.57 / 2.7, 0.096 / 1.44, 0.42 / 1.56, 0.47, 0.12 / 1.26, 1.0), rel=1e-14)
    # C_v7 is continuous at eps_gamma = 1.5 and 2.5
    assert dynamic_factor_constants(1.5 + 1e-12)[6] == pytest.approx(0.75, abs=1e-9)
    assert dynamic_factor_constants(2.5)[6] == pytest.approx(1.0, abs=1e-14)
    with pytest.raises(ValueError, match="eps_gamma"):
        dynamic_factor_constants(1.0)


def test_running_in_allowance_velocity_limits():
    # [ISO] 8.3.5, St: y = 160/sigma_Hlim f_pb, <= 12800/sigma (5 < v <= 10), <= 6400/sigma (v > 10)
    y = running_in_allowance(100e-6, "St", 400e6, [4.0, 8.0, 12.0])
    assert y == pytest.approx([40e-6, 32e-6, 16e-6], rel=1e-13)
    assert running_in_allowance(100e-6, "GG", 1e9, [4.0, 8.0, 12.0]) == pytest.approx(
        [27.5e-6, 22e-6, 11e-6], rel=1e-13)
    assert running_in_allowance(20e-6, "Eh", 1.5e9, 1.0) == pytest.approx(1.5e-6, rel=1e-13)


def test_given_deviations_override_the_grade():
    m = _model()
    acc = GearAccuracy(base_pitch_deviation=10e-6, profile_form_deviation=8e-6, tip_relief=0.0,
                       running_in_pitch=1e-6, running_in_profile=0.0)
    r = iso_dynamic_factor(pinion_speed=50.0, accuracy=acc, **_pair_args(m))
    cp = m.iso.c_prime / 1e9
    assert (r.B_p, r.B_f, r.B_k) == pytest.approx((cp * 9 / 300, cp * 8 / 300, 1.0), rel=1e-12)


@pytest.mark.parametrize("change,field", [
    ({"helices": 3}, "helices"), ({"application_factor": 0.9}, "application_factor"),
    ({"tangential_load": -1.0}, "tangential_load"), ({"inertia_pinion": 0.0}, "inertia1"),
])
def test_bad_input_names_the_field(change, field):
    args = {**_pair_args(_model()), **change}
    with pytest.raises(ValueError, match=field):
        iso_dynamic_factor_sweep(pinion_speeds=[1.0], **args)
    with pytest.raises(ValueError, match="pinion_speeds"):
        iso_dynamic_factor_sweep(pinion_speeds=[-1.0], **_pair_args(_model()))
    with pytest.raises(ValueError, match="accuracy_grade"):
        GearAccuracy(accuracy_grade=12)
    with pytest.raises(ValueError, match="material"):
        GearAccuracy(material="steel")  # type: ignore[arg-type]


def test_iso_tr_6336_30_example_1():
    # [TR] inputs; the TR's c' and c_gamma_alpha are used (herringbone's C_B/C_R defaults give
    # c' = 13.40 for this rack); m_red as ISO's Formula (30) for solid steel gears:
    # J = rho pi b d_m^4/32, d_m = (d_a + d_f)/2, rho = 7.83e-6 kg/mm^3; f_pb, f_falpha from the
    # ISO 1328-1:2013 grade-5 tolerances (the TR's own deviations are not quoted).
    geo = gear_pair_geometry(17, 103, 8e-3, math.radians(20), math.radians(15.8), 0.1, x1=0.145,
                             working_centre_distance=0.5)
    iso = dataclasses.replace(iso6336_stiffness(geo), c_prime=12.37047e9, c_gamma_alpha=17.46485e9)
    j = [7830 * math.pi * 0.1 * (ra + rf) ** 4 / 32 for ra, rf in ((geo.ra1, geo.rf1), (geo.ra2, geo.rf2))]
    r = iso_dynamic_factor(geo, iso, inertia_pinion=j[0], inertia_gear=j[1], tangential_load=127352.0,
                           pinion_speed=360 * math.pi / 30,
                           accuracy=GearAccuracy(accuracy_grade=5, tip_relief=70e-6))
    assert r.range == "subcritical"
    assert r.B_k == pytest.approx(abs(1 - 12.37047 * 70 / 1273.52), rel=1e-5)  # [HAND]
    assert r.K_v == pytest.approx(1.003, abs=5e-4)  # the TR's value, printed to 4 digits


def test_table_constants_branch_eps_gamma_below_two():
    # [ISO] 6.5.9 for 1 < eps_gamma <= 2: C_v = 0.32 0.34 0.23 0.90 0.47 0.47, C_v7 by sine
    geo = gear_pair_geometry(22, 41, 5e-3, math.radians(20), math.radians(10), 20e-3)
    iso = iso6336_stiffness(geo)
    e = geo.eps_gamma
    assert 1.5 < e <= 2.0
    c7 = 0.125 * math.sin(math.pi * (e - 2)) + 0.875
    acc = GearAccuracy(base_pitch_deviation=50e-6, profile_form_deviation=9e-6, material="St",
                       sigma_h_lim=600e6, tip_relief=5e-6)
    args = dict(inertia_pinion=2e-3, inertia_gear=2.5e-2, tangential_load=4000.0,
                application_factor=1.5, accuracy=acc)
    w = iso_dynamic_factor(geo, iso, pinion_speed=1.0, **args).n_E1
    r = iso_dynamic_factor_sweep(geo, iso, pinion_speeds=[0.5 * w, 2.0 * w], **args)
    line = 4000 * 1.5 / 20.0  # 300 N/mm
    cp = iso.c_prime / 1e9
    v = np.array([0.5, 2.0]) * w * geo.r1
    cap = np.where(v <= 5, np.inf, np.where(v <= 10, 12800 / 600, 6400 / 600))  # [ISO] 8.3.5 St
    yp, yf = np.minimum(160 / 600 * 50, cap), np.minimum(160 / 600 * 9, cap)
    bp, bf, bk = cp * (50 - yp) / line, cp * (9 - yf) / line, abs(1 - cp * 5 / line)
    expected = [0.5 * (0.32 * bp[0] + 0.34 * bf[0] + 0.23 * bk) + 1, 0.47 * bp[1] + 0.47 * bf[1] + c7]
    assert r.K_v == pytest.approx(expected, rel=1e-12)
    assert r.y_p == pytest.approx([6400 / 600 * 1e-6] * 2, rel=1e-12)  # v > 10 m/s: the cap holds
    assert r.C_v == pytest.approx((0.32, 0.34, 0.23, 0.90, 0.47, 0.47, c7), rel=1e-15)
