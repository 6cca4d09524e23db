"""Bearing kinematic orders (issue 10: cage and ball-pass orders for the Campbell diagram).

Independent sources:
* [HARRIS] Harris & Kotzalas, Rolling Bearing Analysis (5th ed., Vol. 1, ch. 7), written out by
  hand below with plain ``math``: FTF = (1 - g)/2, BPFO = Z (1 - g)/2, BPFI = Z (1 + g)/2,
  BSF = d_m/(2 D) (1 - g^2), g = D cos(alpha)/d_m;
* [CWRU] Case Western Reserve University Bearing Data Center, "Bearing information": drive-end
  bearing 6205-2RS JEM SKF (9 balls, ball 0.3126 in, pitch 1.537 in), defect frequencies in
  multiples of running speed: inner ring 5.4152, outer ring 3.5848, cage 0.39828, rolling
  element 4.7135 (= 2 BSF, the ball-defect frequency);
* [MODEL] the cage ratio the assembled model stores for its kernel (assembly._bearing_node).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from herringbone.config import load_config, with_values
from tests.model.si import si_pair
from herringbone.model.bearing import BallBearingGeometry
from herringbone.model.bearing_orders import RollingElementSet, bearing_frequencies, bearing_orders

INCH = 25.4e-3


def _harris(z, d, dm, alpha):
    g = d * math.cos(alpha) / dm
    return (1 - g) / 2, z * (1 - g) / 2, z * (1 + g) / 2, dm / (2 * d) * (1 - g * g)


@pytest.mark.parametrize("z,d,dm,alpha_deg", [(16, 10e-3, 65e-3, 0.0), (13, 12.7e-3, 60e-3, 25.0),
                                               (20, 9e-3, 80e-3, 40.0)])
def test_orders_match_textbook_formulas(z, d, dm, alpha_deg):
    o = bearing_orders(RollingElementSet(z, d, dm, math.radians(alpha_deg)))
    ftf, bpfo, bpfi, bsf = _harris(z, d, dm, math.radians(alpha_deg))
    assert (o.cage, o.ball_pass_outer, o.ball_pass_inner, o.ball_spin) == pytest.approx(
        (ftf, bpfo, bpfi, bsf), rel=1e-14)
    # [HAND] BPFO + BPFI = Z (the inner race passes Z balls per relative revolution)
    assert o.ball_pass_outer + o.ball_pass_inner == pytest.approx(z, rel=1e-14)


def test_published_cwru_6205_defect_frequencies():
    o = bearing_orders(RollingElementSet(9, 0.3126 * INCH, 1.537 * INCH))
    # [CWRU] values are given to 4-5 digits (cage 0.39828 vs 0.398309 here: their rounding)
    assert o.ball_pass_inner == pytest.approx(5.4152, abs=1e-4)
    assert o.ball_pass_outer == pytest.approx(3.5848, abs=1e-4)
    assert o.cage == pytest.approx(0.39828, abs=5e-5)
    assert 2 * o.ball_spin == pytest.approx(4.7135, abs=1e-4)


def test_frequencies_scale_with_shaft_speed_and_accept_model_geometry():
    geo = BallBearingGeometry(16, 10e-3, 65e-3, 0.515, 0.525, math.radians(10.0))
    o = bearing_orders(geo)
    assert o == bearing_orders(RollingElementSet(16, 10e-3, 65e-3, math.radians(10.0)))
    w = np.array([-100.0, 0.0, 2 * math.pi * 25.0])  # rad/s; 25 Hz shaft
    f = bearing_frequencies(geo, w)
    assert f["ball_pass_outer"] == pytest.approx(o.ball_pass_outer * np.abs(w) / (2 * math.pi), rel=1e-14)
    assert f["cage"][2] == pytest.approx(25.0 * o.cage, rel=1e-14)


@pytest.mark.parametrize("angle_deg", [0.0, 15.0])
def test_orders_agree_with_the_cage_speed_of_the_model_kernel(angle_deg):
    # [MODEL] cage_ratio = omega_c / omega_mesh with shaft speed / mesh = 1/z of that shaft
    cfg = with_values(load_config("paper"), {"bearings.A.contact_angle_deg": angle_deg,
                                             "bearings.B.contact_angle_deg": angle_deg})
    m = si_pair(cfg)
    z_of = {"A": m.geometry.z1, "B": m.geometry.z2}
    for node in m.bearings:
        bc = getattr(m.config.bearings, node.name[0])
        o = bearing_orders(RollingElementSet(bc.n_balls, bc.ball_diameter_mm * 1e-3,
                                             bc.pitch_diameter_mm * 1e-3, math.radians(angle_deg)))
        assert abs(node.cage_ratio) * z_of[node.name[0]] == pytest.approx(o.cage, rel=1e-13), node.name


@pytest.mark.parametrize("kwargs,field", [
    ({"n_elements": 2}, "n_elements"), ({"element_diameter": 0.0}, "element_diameter"),
    ({"element_diameter": 0.07}, "element_diameter"), ({"contact_angle": math.pi / 2}, "contact_angle"),
    ({"pitch_diameter": float("nan")}, "pitch_diameter"),
])
def test_bad_geometry_names_the_field(kwargs, field):
    base = {"n_elements": 9, "element_diameter": 0.01, "pitch_diameter": 0.05, "contact_angle": 0.0}
    with pytest.raises(ValueError, match=field):
        RollingElementSet(**{**base, **kwargs})
    with pytest.raises(ValueError, match="shaft_speed"):
        bearing_frequencies(RollingElementSet(9, 0.01, 0.05), [1.0, math.inf])
