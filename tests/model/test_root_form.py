"""Root form circle, undercut, the cut of the path of contact, and the tip-clearance check.

Independent sources:
* [ISO53] ISO 53:1998 basic rack profile A: alpha_P = 20 deg, h_aP = 1 m, h_fP = 1.25 m,
  rho_fP = 0.38 m;
* [HAND] the rack-generation relations written out here with plain ``math``: the rack's
  straight flank ends h_FfP = h_fP - rho_fP (1 - sin alpha_n) below the datum line; that point,
  shifted by x m_n, lies rho_Ff = r sin(alpha_t) - (h_FfP - x m_n)/sin(alpha_t) from the
  tangency point on the line of action; undercut iff rho_Ff < 0 (for a spur gear with
  h_FfP = m: the classical z_min = 2/sin^2(alpha) = 17.1).
"""

from __future__ import annotations

import logging
import math

import pytest

from herringbone.config import load_config, with_values
from herringbone.errors import ConfigError
from tests.model.si import si_pair
from herringbone.model.geometry import gear_pair_geometry

DEG = math.pi / 180.0


def _hand_form(z, mn, an, beta, hf, rho, x):
    """[HAND] (rho_Ff, r_form) in m for a rack-generated gear."""
    mt = mn / math.cos(beta)
    at = math.atan(math.tan(an) / math.cos(beta))
    r = z * mt / 2
    rb = r * math.cos(at)
    h_ffp = (hf - rho * (1 - math.sin(an))) * mn
    rho_ff = r * math.sin(at) - (h_ffp - x * mn) / math.sin(at)
    return rho_ff, math.hypot(rb, rho_ff)


def test_paper_pair_form_circles_do_not_cut():
    # [ISO53] profile A: h_FfP = 1.25 - 0.38 (1 - sin 20 deg) = 0.99997 m, just below h_aP = 1 m,
    # so a mating tip stops just short of the form circle and eps_alpha is unchanged.
    geo = gear_pair_geometry(22, 41, 5e-3, 20 * DEG, 22 * DEG, 60e-3)
    assert geo.root_radius_coeff == 0.38
    for z, r_form in ((22, geo.r_form1), (41, geo.r_form2)):
        rho_ff, r_hand = _hand_form(z, 5e-3, 20 * DEG, 22 * DEG, 1.25, 0.38, 0.0)
        assert r_form == pytest.approx(r_hand, rel=1e-12)
        assert rho_ff > 0
    assert math.sqrt(geo.r_form1**2 - geo.rb1**2) * 1e3 == pytest.approx(7.9929, abs=1e-4)
    assert not geo.undercut1 and not geo.undercut2 and geo.warnings == ()
    assert geo.g_alpha == geo.g_alpha_uncut
    assert geo.eps_alpha == pytest.approx(1.48836, abs=1e-5)  # docs/model.md §2


def _hand_undercut_start(z, mn, an, hf, x, beta=0.0):
    """[HAND] gear cut by a sharp-cornered rack (rho_fP = 0): the radius where the trochoid of the
    rack's corner crosses the involute, by root finding on the corner's path (a second method,
    independent of the swept-region search of herringbone.model.undercut). Transverse section:
    m_t, alpha_t, and the corner's distance from the tooth centre over cos(beta)."""
    from scipy.optimize import brentq

    mt = mn / math.cos(beta)
    at = math.atan(math.tan(an) / math.cos(beta))
    r = z * mt / 2
    rb = r * math.cos(at)
    u_c = (math.pi * mn / 4 - hf * mn * math.tan(an)) / math.cos(beta)
    d_c, datum = hf * mn, r + x * mn
    s_t = mt * (math.pi / 2 + 2 * x * math.tan(an))

    def corner(phi):  # the corner in the gear frame when the rack has rolled by r phi
        qx, qy = u_c + r * phi, datum - d_c
        return math.cos(phi) * qx - math.sin(phi) * qy, math.sin(phi) * qx + math.cos(phi) * qy

    def mismatch(phi):  # polar angle of the corner minus that of the involute at its radius
        px, py = corner(phi)
        a = math.acos(min(rb / math.hypot(px, py), 1.0))
        return math.atan2(px, py) - (math.pi / z - s_t / (2 * r) + inv_(a) - inv_(at))

    grid = [-1.0 + 2.0 * k / 20000 for k in range(20001)]
    for p0, p1 in zip(grid, grid[1:]):
        if math.hypot(*corner(p0)) > rb and math.hypot(*corner(p1)) > rb and mismatch(p0) * mismatch(p1) < 0:
            return math.hypot(*corner(brentq(mismatch, p0, p1, xtol=1e-15)))
    raise AssertionError("no crossing")


def inv_(a):
    return math.tan(a) - a


def test_undercut_detected_at_the_classical_limit(caplog):
    # [HAND] spur, alpha 20 deg, h_FfP = 0.99997 m: undercut iff z < 2 (0.99997)/sin^2(20 deg) = 17.097
    for z, expect in ((17, True), (18, False)):
        rho_ff, _ = _hand_form(z, 2e-3, 20 * DEG, 0.0, 1.25, 0.38, 0.0)
        assert (rho_ff < 0) is expect
    with caplog.at_level(logging.WARNING, logger="herringbone.model.geometry"):
        geo = gear_pair_geometry(17, 80, 2e-3, 20 * DEG, 0.0, 20e-3, addendum_coeff=0.8)
    assert geo.undercut1 and not geo.undercut2
    assert geo.r_form1 > geo.rb1  # the involute starts above the base circle
    assert [w.quantity for w in geo.warnings if w.quantity.startswith("undercut")] == ["undercut1"]
    assert "undercut" in caplog.text and "x1" in caplog.text
    assert not gear_pair_geometry(18, 80, 2e-3, 20 * DEG, 0.0, 20e-3, addendum_coeff=0.8).undercut1
    # a positive shift x = (17.097 - 17)/17.097 = 0.0057 removes it [HAND]
    assert not gear_pair_geometry(17, 80, 2e-3, 20 * DEG, 0.0, 20e-3, x1=0.01, x2=-0.01,
                                  addendum_coeff=0.8).undercut1


@pytest.mark.parametrize(("z", "x", "beta_deg"), [(12, 0.0, 0.0), (14, 0.0, 0.0), (10, 0.2, 0.0), (10, 0.0, 20.0)])
def test_undercut_start_of_involute_against_the_corner_trochoid(z, x, beta_deg):
    # sharp-cornered rack (root_radius_coeff = 0), spur: the involute starts where the corner's
    # trochoid crosses it [HAND, second method]. The wheel's tip is shortened so that contact
    # starts 0.05 mm (along the line of action) above the pinion's start of involute.
    mn, an, beta = 2e-3, 20 * DEG, beta_deg * DEG
    hand = _hand_undercut_start(z, mn, an, 1.25, x, beta)
    at = math.atan(math.tan(an) / math.cos(beta))
    r1, r2 = z * mn / math.cos(beta) / 2, 100 * mn / math.cos(beta) / 2
    rb1, rb2 = r1 * math.cos(at), r2 * math.cos(at)
    line = (r1 + r2) * math.sin(at)  # x1 + x2 = 0: reference centre distance
    start = math.sqrt(hand**2 - rb1**2) + 0.05e-3
    ra1, ra2 = r1 + mn * (1 + x), math.hypot(rb2, line - start)
    geo = gear_pair_geometry(z, 100, mn, an, beta, 20e-3, x1=x, x2=-x, root_radius_coeff=0.0,
                             tip_diameters=(2 * ra1, 2 * ra2))
    assert geo.undercut1
    assert hand > geo.rb1 * 1.001
    assert geo.r_form1 == pytest.approx(hand, rel=1e-8)
    assert geo.g_alpha == pytest.approx(math.sqrt(ra1**2 - rb1**2) - start, rel=1e-9)  # no cut
    # a wheel tip reaching 0.05 mm below it: the path is cut at the start of the involute
    deeper = gear_pair_geometry(z, 100, mn, an, beta, 20e-3, x1=x, x2=-x, root_radius_coeff=0.0,
                                tip_diameters=(2 * ra1, 2 * math.hypot(rb2, line - start + 0.1e-3)))
    assert deeper.g_alpha == pytest.approx(math.sqrt(ra1**2 - rb1**2) - math.sqrt(hand**2 - rb1**2), rel=1e-7)
    assert "tip2_in_fillet1" in [w.quantity for w in deeper.warnings]
    (w,) = [w for w in geo.warnings if w.quantity == "undercut1"]
    assert f"{geo.r_form1 * 1e3:.6g} mm" in w.message


def test_tip_into_fillet_cuts_the_path_of_contact():
    # h_fP = 1.1 m and rho_fP = 0.45 m raise the form point to h_FfP = 1.1 - 0.45 (1 - sin 20)
    # = 0.804 m, below the mating tips (h_aP = 1 m): both tips run into the mating fillets, and
    # contact runs only on the involutes [HAND]
    z1, z2, mn, an, beta, b = 22, 41, 5e-3, 20 * DEG, 22 * DEG, 60e-3
    geo = gear_pair_geometry(z1, z2, mn, an, beta, b, dedendum_coeff=1.1, root_radius_coeff=0.45)
    mt = mn / math.cos(beta)
    at = math.atan(math.tan(an) / math.cos(beta))
    r1, r2 = z1 * mt / 2, z2 * mt / 2
    rb1, rb2 = r1 * math.cos(at), r2 * math.cos(at)
    ta1 = math.sqrt((r1 + mn) ** 2 - rb1**2)
    ta2 = math.sqrt((r2 + mn) ** 2 - rb2**2)
    line = (r1 + r2) * math.sin(at)
    f1, _ = _hand_form(z1, mn, an, beta, 1.1, 0.45, 0.0)
    f2, _ = _hand_form(z2, mn, an, beta, 1.1, 0.45, 0.0)
    assert line - ta2 < f1 and line - ta1 < f2  # both tips reach into the mating fillet
    g_cut = min(ta1, line - f2) - max(line - ta2, f1)
    p_bt = math.pi * mt * math.cos(at)
    assert geo.g_alpha == pytest.approx(g_cut, rel=1e-12)
    assert geo.eps_alpha == pytest.approx(g_cut / p_bt, rel=1e-12)
    assert geo.g_alpha_uncut == pytest.approx(ta1 + ta2 - line, rel=1e-12)
    assert geo.eps_alpha == pytest.approx(1.39507, abs=1e-5)  # instead of 1.48836 uncut
    names = sorted(w.quantity for w in geo.warnings)
    assert names == ["tip1_in_fillet2", "tip2_in_fillet1"]
    assert all("form circle" in w.message and "root_radius_coeff" in w.message for w in geo.warnings)
    d = geo.to_dict()
    assert "warnings" not in d and d["undercut1"] == 0


def test_root_radius_must_fit_the_rack():
    # [HAND] largest fillet of the profile-A rack: (pi/2 - 2 (1.25) tan 20)(cos 20)/(2 (1 - sin 20)) = 0.4719
    rho_max = (math.pi / 2 - 2 * 1.25 * math.tan(20 * DEG)) * math.cos(20 * DEG) / (2 * (1 - math.sin(20 * DEG)))
    assert rho_max == pytest.approx(0.4719, abs=1e-4)
    with pytest.raises(ValueError, match=r"root_radius_coeff = 0\.48 .*0\.47"):
        gear_pair_geometry(22, 41, 5e-3, 20 * DEG, 22 * DEG, 60e-3, root_radius_coeff=0.48)
    with pytest.raises(ValueError, match="root_radius_coeff"):
        gear_pair_geometry(22, 41, 5e-3, 20 * DEG, 22 * DEG, 60e-3, root_radius_coeff=-0.1)
    # the default falls back to the largest fillet when 0.38 does not fit (25 deg, h_fP = 1.4 m)
    geo = gear_pair_geometry(17, 53, 4e-3, 25 * DEG, 15 * DEG, 40e-3, dedendum_coeff=1.4)
    full = (math.pi / 2 - 2 * 1.4 * math.tan(25 * DEG)) * math.cos(25 * DEG) / (2 * (1 - math.sin(25 * DEG)))
    assert geo.root_radius_coeff == pytest.approx(full, rel=1e-14)


def test_tip_reaching_the_mating_root_is_refused():
    # issue 8: dedendum below the mate's addendum plus a minimum clearance (0.1 m_n):
    # h_fP = 1.05 m with h_aP = 1.0 m leaves c = 0.05 m_n = 0.25 mm at the reference distance [HAND]
    with pytest.raises(ValueError, match="tip clearance") as info:
        gear_pair_geometry(22, 41, 5e-3, 20 * DEG, 22 * DEG, 60e-3, dedendum_coeff=1.05)
    text = str(info.value)
    assert "0.25 mm" in text and "0.5 mm" in text
    assert "dedendum_coeff" in text and "addendum_coeff" in text
    # exactly 0.1 m_n is accepted
    ok = gear_pair_geometry(22, 41, 5e-3, 20 * DEG, 22 * DEG, 60e-3, dedendum_coeff=1.1)
    assert ok.tip_clearance1 == pytest.approx(0.5e-3, rel=1e-9)
    # a large positive shift sum at its zero-backlash centre distance eats the clearance:
    # c = (a_w - a) - m (x1 + x2) + 0.25 m < 0.1 m for x1 = x2 = 0.9 (z 22/41) [HAND]
    from scipy.optimize import brentq

    at = math.atan(math.tan(20 * DEG) / math.cos(22 * DEG))
    target = math.tan(at) - at + 2 * math.tan(20 * DEG) * 1.8 / 63
    awt = brentq(lambda q: math.tan(q) - q - target, 1e-3, 1.4, xtol=1e-15)
    a = 63 * 5e-3 / math.cos(22 * DEG) / 2
    c = a * math.cos(at) / math.cos(awt) - a - 5e-3 * 1.8 + 0.25 * 5e-3
    assert c / 5e-3 == pytest.approx(0.0382, abs=1e-4)
    with pytest.raises(ValueError, match="tip clearance a_w - ra1 - rf2") as info:
        gear_pair_geometry(22, 41, 5e-3, 20 * DEG, 22 * DEG, 60e-3, x1=0.9, x2=0.9)
    assert f"{c * 1e3:.6g} mm" in str(info.value)
    # through the configuration: a ConfigError naming the configuration fields
    with pytest.raises(ConfigError) as cinfo:
        si_pair(with_values(load_config("paper"), {"gears.dedendum_coeff": 1.05}))
    msg = str(cinfo.value)
    assert "gears.dedendum_coeff" in msg and "gears.addendum_coeff" in msg
    with pytest.raises(ConfigError, match="gears.root_radius_coeff"):
        si_pair(with_values(load_config("paper"), {"gears.root_radius_coeff": 0.55}))
