"""Bad input to a train's [[planetary]] section: each refused with a ConfigError naming the field (or the
elements), the value and the valid range or the condition violated (issue 15's rules: overlapping
planets, the assembly condition, a ring smaller than the sun; and the train's own: loads on central
members, the held member, tooth numbers, the stiffness wave).

Sources: the conditions themselves, evaluated by hand in each test (centre distance
2 r_c sin(gap/2) against twice the planet radius; (Z_s + Z_r) psi / 360 an integer).
"""

from __future__ import annotations

import copy

import pytest

from herringbone.config.train import load_train, parse_train
from herringbone.errors import ConfigError
from herringbone.model.train import build_train

from .test_planetary_train import train_data


def _refused(data, *fragments):
    with pytest.raises(ConfigError) as err:
        build_train(parse_train(data))
    text = str(err.value)
    for f in fragments:
        assert f in text, text
    assert "Traceback" not in text
    return text


def _with(**stage):
    d = train_data(3)
    d["planetary"][0] = {**d["planetary"][0], **stage}
    return d


def test_overlapping_planets():
    # r_c = 88.4 mm: planets 60 degrees apart are 2 r_c sin(30 deg) = 88.4 mm apart < 2 r_p = 100.3 mm
    d = _with()
    d["planetary"][0]["planets"] = {**d["planetary"][0]["planets"], "angles_deg": [0.0, 60.0, 240.0]}
    _refused(d, "planetary.s", "planets at 0.0 and 60.0 degrees overlap", "0.0884", "0.1003")


def test_assembly_condition():
    # (26 + 94) * 100 / 360 = 33.33..., not an integer
    d = _with()
    d["planetary"][0]["planets"] = {**d["planetary"][0]["planets"], "angles_deg": [0.0, 100.0, 240.0]}
    _refused(d, "planetary.s", "planet 2 at 100.0 degrees does not assemble", "(26 + 94) * 100.0 / 360 = 33.3333")


def test_ring_smaller_than_sun():
    d = _with()
    d["planetary"][0]["ring"] = {**d["planetary"][0]["ring"], "base_radius_m": 0.03}
    _refused(d, "ring.base_radius_m = 0.03 must exceed sun.base_radius_m = 0.0387")


def test_field_ranges_and_required_teeth():
    d = _with()
    d["planetary"][0]["planets"] = {**d["planetary"][0]["planets"], "mass_kg": -1.0}
    _refused(d, "planetary.s.planets.mass_kg = -1.0", "greater than 0")
    d = _with(half_backlash_um=2000.0)
    _refused(d, "planetary.s.half_backlash_um = 2000.0", "less than or equal to 1000")
    d = _with()
    del d["planetary"][0]["teeth"]
    _refused(d, "planetary.s.teeth", "required")


def test_stiffness_wave_with_a_non_positive_single_contact_stiffness():
    # v (eps - 1) = 2.0 * 0.6 = 1.2 >= 1: k_single = k (1 - 1.2) < 0
    _refused(_with(stiffness_variation=2.0), "stiffness_variation = 2.0 with sun_planet_contact_ratio = 1.6",
             "must be < 1")


def test_loads_on_central_members_and_the_held_member():
    d = train_data(3)
    d["load"]["input_stations"] = ["s.p1"]
    _refused(d, "load.input_stations = ['s.p1']", "s.carrier, s.ring, s.sun")
    d = train_data(3)
    d["load"]["output_stations"] = ["s.ring"]  # the carrier is then held, but Table 1's carrier turns freely
    _refused(d, "planetary.s.carrier.support.torsional_Nm_per_rad = 'free'", "must be held")
    d = train_data(3)
    d["load"]["output_stations"] = ["s.sun"]
    _refused(d, "input and output are both 's.sun'")


def test_a_stage_beside_unjoined_shafts_is_refused():
    """A stage beside shafts is a train (tests/planetary/test_beside_shafts.py); shafts that nothing joins to the
    input or the stage have no speed and are refused, naming them."""
    d = train_data(3)
    two = load_train("two-stage").model_dump()
    for k in ("shafts", "gears", "meshes"):
        d[k] = copy.deepcopy(two[k])
    with pytest.raises(ConfigError) as err:
        build_train(parse_train(d))
    assert "no chain of meshes and torsional couplings joins them" in str(err.value)
    assert all(sh["name"] in str(err.value) for sh in two["shafts"])


def test_a_stage_without_any_lateral_support():
    d = train_data(3)
    for m in ("sun", "ring", "carrier"):
        d["planetary"][0][m] = {**d["planetary"][0][m], "support": {**d["planetary"][0][m]["support"],
                                                                    "translational_N_per_m": "free"}}
    text = _refused(d, "planetary.s: the whole stage translates freely along x", "support.translational_N_per_m")
    assert "along y" not in text  # one line for the lateral plane


def test_pin_errors_one_pair_per_planet():
    _refused(_with(pin_errors_um=[(1.0, 0.0)]), "pin_errors_um has 1 entries", "each of the 3 planets")
    _refused(_with(pin_errors_um=[(1.0, 0.0), (0.0, 2000.0), (0.0, 0.0)]), "must lie in [-1000, 1000] um")


def test_scaling_of_a_train_without_meshes_is_refused():
    d = train_data(3)
    d["scaling"] = {"stiffness_N_per_m": 1e8}
    _refused(d, "scaling.stiffness_N_per_m = 100000000.0", "sun-planet mesh")
