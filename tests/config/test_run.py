"""RunConfig: one entry for both input formats, and ``--set`` paths that name a train's elements (issue 9).

Expected values are the preset files' own numbers (src/herringbone/config/presets/two-stage.toml) and
the flat schema's defaults, read independently of the code under test.
"""

from __future__ import annotations

import tomllib

import pytest

from herringbone.config import load_config, with_values
from herringbone.config.run import RunConfig, as_run_config, builtin_names, load_run, train_paths
from herringbone.config.train import PRESET_DIR, load_train
from herringbone.errors import ConfigError

TWO_STAGE = tomllib.loads((PRESET_DIR / "two-stage.toml").read_text(encoding="utf-8"))


def test_builtin_names_cover_both_formats():
    assert builtin_names() == ("paper", "reproduction", "floating-pinion", "single-helical", "two-stage", "planetary-spur",
                             "planetary", "planetary-parallel")
    assert load_run("paper").flat is not None
    assert load_run("two-stage").flat is None


def test_a_path_names_the_element_and_a_wildcard_every_element():
    run = load_run("two-stage", {"meshes.stage2.damping_ratio": 0.11, "ball_bearings.*.clearance_um": 4.0})
    by_name = {m.name: m for m in run.train.meshes}
    assert by_name["stage2"].damping_ratio == 0.11
    assert by_name["stage1"].damping_ratio == next(m for m in TWO_STAGE["meshes"] if m["name"] == "stage1").get(
        "damping_ratio", 0.075)
    assert [b.clearance_um for b in run.train.ball_bearings] == [4.0] * len(TWO_STAGE["ball_bearings"])
    # roller bearings untouched
    assert [b.clearance_um for b in run.train.roller_bearings] == [
        b.get("clearance_um", 0.0) for b in TWO_STAGE.get("roller_bearings", [])]
    assert run.get("meshes.stage2.damping_ratio") == 0.11


def test_nested_station_path_and_integration_setting():
    run = load_run("two-stage", {"shafts.input.stations.iA.mass_kg": 3.25, "integration.steps_per_period": 300})
    assert run.train.station("iA").mass_kg == 3.25
    assert run.integration.steps_per_period == 300
    assert "shafts.input.stations.iA.mass_kg" in train_paths(run.train)


def test_torque_replaces_the_mean_load_and_back():
    run = load_run("paper")
    assert run.train.load.mean_load == 0.1 and run.train.load.input_torque_Nm is None  # schema default f_m = 0.1
    train = RunConfig(run.train).with_values({"load.input_torque_Nm": 250.0}).train
    assert train.load.input_torque_Nm == 250.0 and train.load.mean_load is None
    back = RunConfig(train).with_values({"load.mean_load": 0.2}).train
    assert back.load.mean_load == 0.2 and back.load.input_torque_Nm is None


@pytest.mark.parametrize("path, fragments", [
    ("meshes.stage3.helix_angle_deg", ["'meshes.stage3.helix_angle_deg'", "did you mean", "meshes.stage1.helix_angle_deg"]),
    ("meshes.stage1.helix_angle", ["'meshes.stage1.helix_angle'", "meshes.stage1.helix_angle_deg"]),
    ("nonsense", ["'nonsense' is not a parameter of this train"]),
])
def test_unknown_paths_are_refused_with_suggestions(path, fragments):
    with pytest.raises(ConfigError) as err:
        load_run("two-stage", {path: 1.0})
    for f in fragments:
        assert f in str(err.value)


def test_a_bad_value_names_the_element_not_its_index():
    with pytest.raises(ConfigError) as err:
        load_run("two-stage", {"meshes.stage2.helix_angle_deg": 50.0})
    assert "meshes.stage2.helix_angle_deg = 50.0" in str(err.value)


def test_flat_paths_keep_working_and_build_the_same_train():
    run = load_run("paper", {"mesh.damping_ratio": 0.12})
    assert run.flat.mesh.damping_ratio == 0.12 and run.train.meshes[0].damping_ratio == 0.12
    assert as_run_config(with_values(load_config("paper"), {"mesh.damping_ratio": 0.12})).train == run.train
    assert as_run_config(load_train("two-stage")).train == load_run("two-stage").train


def test_file_format_is_detected(tmp_path):
    train_file = tmp_path / "mine.toml"
    train_file.write_text((PRESET_DIR / "single-helical.toml").read_text(encoding="utf-8"), encoding="utf-8")
    assert load_run(train_file).flat is None
    flat_file = tmp_path / "flat.toml"
    flat_file.write_text("[mesh]\ndamping_ratio = 0.09\n", encoding="utf-8")
    run = load_run(flat_file)
    assert run.flat is not None and run.train.meshes[0].damping_ratio == 0.09


def test_flat_build_errors_name_flat_fields():
    with pytest.raises(ConfigError) as err:
        load_run("paper", {"bearings.A.ball_diameter_mm": 13.0}).spec()
    text = str(err.value)
    assert "bearings.A.ball_diameter_mm" in text and "ball_bearings" not in text
    with pytest.raises(ConfigError) as err:
        load_run("paper", {"gears.teeth_pinion": 8}).spec()
    assert "gears.teeth_pinion" in str(err.value) and "pinion-right" not in str(err.value)
