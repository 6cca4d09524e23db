"""Train configuration: presets, the Python API, and trains that do not hold together.

Each refusal must be a ConfigError whose message names the elements involved (issue 9, "Bad input").
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from herringbone.config.train import PRESETS, TrainConfig, load_train, parse_train
from herringbone.errors import ConfigError
from herringbone.model.elements.shaft import segment_properties
from herringbone.model.train import build_train


def _paper_data() -> dict:
    return load_train("paper").model_dump()


def _refused(data: dict, *fragments: str, build: bool = False) -> str:
    with pytest.raises(ConfigError) as err:
        cfg = parse_train(data)
        if build:
            build_train(cfg)
    text = str(err.value)
    for f in fragments:
        assert f in text, text
    assert "Traceback" not in text
    return text


@pytest.mark.parametrize("name", PRESETS)
def test_presets_load_and_build(name):
    spec = build_train(load_train(name))
    assert spec.n_dof == len(spec.dof_names) == len(set(spec.dof_names))
    assert np.all(spec.mass > 0)
    assert spec.rigid_modes.shape == (spec.n_dof, 1)  # every preset turns freely as a whole


def test_unknown_preset_or_file():
    with pytest.raises(ConfigError, match="does not exist.*paper"):
        load_train("no-such-train")


def test_mesh_between_gears_on_the_same_shaft():
    data = _paper_data()
    data["meshes"][0]["driven"] = ["pinion-left", "wheel-left"]
    data["meshes"][0]["driver"] = ["pinion-right", "wheel-right"]
    _refused(data, "mesh 'main'", "'pinion-right' and 'pinion-left' are both on shaft 'pinion'")


def test_gear_on_a_station_that_does_not_exist():
    data = _paper_data()
    data["gears"][0]["station"] = "g9"
    _refused(data, "gear 'pinion-right'", "station 'g9' does not exist")


def test_duplicate_names():
    data = _paper_data()
    data["springs"][1]["name"] = data["springs"][0]["name"]
    _refused(data, "duplicate name 'pinion-support-1'")
    data = _paper_data()
    data["ball_bearings"][0]["name"] = "g1"
    _refused(data, "duplicate name 'g1'", "station", "ball bearing")


def test_unrestrained_shaft_direction():
    """Without any axial spring both shafts can slide together along z (a common axial shift leaves
    every mesh deflection unchanged). One floating shaft alone is fine (the floating-pinion preset)."""
    data = _paper_data()
    data["springs"] = [s for s in data["springs"] if "axial" not in s["name"]]
    _refused(data, "shaft 'pinion' floats freely along z (stations g1, g3)",
             "shaft 'wheel' floats freely along z (stations g2, g4)", build=True)
    data = _paper_data()
    data["springs"] = [s for s in data["springs"] if not s["name"].startswith("wheel-axial")]
    build_train(parse_train(data))  # a floating wheel is held by the located pinion through the helices


def test_single_helix_cannot_float():
    """A single helix couples axial motion with rotation; with no axial support the pinion floats."""
    data = load_train("single-helical").model_dump()
    data["springs"] = [s for s in data["springs"] if s["name"] != "pinion-axial"]
    _refused(data, "shaft 'pinion' floats freely along", "z", build=True)


def test_disconnected_torque_path():
    data = _paper_data()
    data["shafts"].append({"name": "idler", "stations": [{"name": "s9", "dofs": "t", "inertia_kg_m2": 0.1}]})
    data["springs"].append({"name": "idler-ground", "between": ["s9", "ground"], "torsional_Nm_per_rad": 1e5})
    data["load"]["output_stations"] = ["s9"]
    _refused(data, "torque path does not connect", "shaft 'pinion'", "shaft 'idler'", "['g1', 'g3']")


def test_field_errors_name_field_and_value():
    data = _paper_data()
    data["meshes"][0]["helix_angle_deg"] = 60.0
    _refused(data, "meshes.main.helix_angle_deg = 60.0", "less than 45")  # the element by name, not index
    data = _paper_data()
    data["meshes"][0]["mesh_phase"] = [0.0, 0.2, 0.4]
    _refused(data, "mesh 'main'", "mesh_phase", "2 value(s)")
    data = _paper_data()
    data["springs"][0]["between"] = ["g1", "nowhere"]
    _refused(data, "spring 'pinion-support-1'", "station 'nowhere' does not exist")


def test_spring_direction_missing_on_a_station():
    data = _paper_data()
    data["springs"][0]["axial_N_per_m"] = 1e8  # nA1 has only x and y
    _refused(data, "spring 'pinion-support-1'", "station 'nA1' has no 'z' DOF", build=True)


def test_python_api_element_by_element_equals_the_file():
    """The single-helical train written in Python builds the same spec as its preset file."""
    ball_a = dict(n_balls=16, ball_diameter_mm=10.0, pitch_diameter_mm=65.0, clearance_um=30.0, damping_ratio=0.05)
    ball_b = dict(ball_a, ball_diameter_mm=11.5, pitch_diameter_mm=75.0)
    cfg = TrainConfig(
        name="single-helical",
        shafts=[{"name": "pinion", "stations": [{"name": "gp"}, {"name": "nA1", "dofs": "xy", "mass_kg": 1.5},
                                                {"name": "nA2", "dofs": "xy", "mass_kg": 1.5}]},
                {"name": "wheel", "stations": [{"name": "gw"}, {"name": "nB1", "dofs": "xy", "mass_kg": 2.0},
                                               {"name": "nB2", "dofs": "xy", "mass_kg": 2.0}]}],
        gears=[{"name": "pinion-gear", "station": "gp", "teeth": 22, "mass_kg": 10.7},
               {"name": "wheel-gear", "station": "gw", "teeth": 41, "mass_kg": 29.74}],
        meshes=[{"name": "main", "driver": ["pinion-gear"], "driven": ["wheel-gear"], "normal_module_mm": 5.0,
                 "helix_angle_deg": 22.0, "face_width_mm": 120.0}],
        springs=[{"name": "pinion-support-1", "between": ["gp", "nA1"], "lateral_N_per_m": 5.2e8},
                 {"name": "pinion-support-2", "between": ["gp", "nA2"], "lateral_N_per_m": 5.2e8},
                 {"name": "pinion-axial", "between": ["gp", "ground"], "axial_N_per_m": 2e8},
                 {"name": "wheel-support-1", "between": ["gw", "nB1"], "lateral_N_per_m": 9.8e8},
                 {"name": "wheel-support-2", "between": ["gw", "nB2"], "lateral_N_per_m": 9.8e8},
                 {"name": "wheel-axial", "between": ["gw", "ground"], "axial_N_per_m": 2e8}],
        ball_bearings=[{"name": "A1", "station": "nA1", **ball_a}, {"name": "A2", "station": "nA2", **ball_a},
                       {"name": "B1", "station": "nB1", **ball_b}, {"name": "B2", "station": "nB2", **ball_b}],
        load={"input_stations": ["gp"], "output_stations": ["gw"], "mean_load": 0.1},
    )
    a, b = build_train(cfg), build_train(load_train("single-helical"))
    assert a.dof_names == b.dof_names
    np.testing.assert_array_equal(a.K, b.K)
    np.testing.assert_array_equal(a.f_const, b.f_const)
    for fam in b.families:
        for k, v in b.families[fam].per_point.items():
            np.testing.assert_array_equal(a.families[fam].per_point[k], v)
    with pytest.raises(Exception, match="station 'gq' does not exist"):
        TrainConfig(**{**cfg.model_dump(), "gears": [{**cfg.gears[0].model_dump(), "station": "gq"},
                                                     cfg.gears[1].model_dump()]})


def test_segment_lumped_stiffness():
    """Hand values for a 50 mm x 100 mm steel segment: 12 E I / l^3, E A / l, G J / l, rho A l."""
    d, length, e, nu, rho = 0.05, 0.1, 206e9, 0.3, 7850.0
    p = segment_properties(d, length, e, nu, rho)
    assert p.k_lateral == pytest.approx(12 * e * (math.pi * d**4 / 64) / length**3, rel=1e-15)
    assert p.k_lateral == pytest.approx(7.5845e8, rel=1e-4)  # 12 x 206e9 x 3.0680e-7 / 1e-3
    assert p.k_axial == pytest.approx(e * math.pi * d**2 / 4 / length, rel=1e-15)
    assert p.k_torsion == pytest.approx(e / 2.6 * math.pi * d**4 / 32 / length, rel=1e-15)
    assert p.mass == pytest.approx(1.5413, rel=1e-4)
    with pytest.raises(ValueError, match="diameter must be > 0"):
        segment_properties(0.0, 0.1, e, nu, rho)


def test_topology_names_and_scaling():
    spec = build_train(load_train("two-stage"))
    topo = spec.topology
    assert topo.dof_names[:4] == ("iA.x", "iA.y", "iA.z", "p1a.x")
    i = topo.index("w1a", "theta")
    r_w1 = 71 * 3e-3 / (2 * math.cos(math.radians(25.0)))
    # the intermediate shaft's rotations are scaled by its first gear (the stage-1 wheel)
    assert topo.scale[i] == pytest.approx(1 / r_w1, rel=1e-12)
    assert topo.scale[topo.index("p2a", "theta")] == topo.scale[i]
    with pytest.raises(KeyError, match="node 'iA' has no 'theta'"):
        topo.index("iA", "theta")
