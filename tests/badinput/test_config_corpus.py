"""A corpus of bad configuration inputs: files and ``--set`` values, through the CLI and the library.

Every case must end with exit code 2 from ``herringbone config check`` (typer's CliRunner), no
traceback, and a message that contains the FULL field path (or, for a file that cannot be read as
TOML, the file's path and what it is); the library (``load_config``, ``with_values``, and
``RunConfig.spec()``, which builds the train) must raise a ConfigError with the same path.

Three kinds of cases:

* hand-made files (``HAND_MADE``): typos, wrong types, ranges, cross-field and derived checks,
  huge and deeply nested values;
* hand-made ``--set`` values (``SET_CASES``), including inline tables merged into a section;
* for EVERY configuration field, found from the schema so that a new field is covered too: a value
  of the wrong type, a non-finite value (numbers) and a value beyond the upper bound (numbers);
* files that are not UTF-8 TOML (``FILE_CASES``): binary, UTF-16, Latin-1, a BOM, a directory, a
  FIFO, empty, too large.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import pytest
import tomli_w
from typer.testing import CliRunner

from herringbone.cli import app
from herringbone.config import HerringboneConfig, get_value, load_config, parameter_paths, with_values
from herringbone.config.schema import _expected_kind
from herringbone.errors import ConfigError
from herringbone.config.run import as_run_config, load_run

runner = CliRunner()
PAPER = load_config("paper")


def _check_cli(args: list[str], expected: list[str]) -> str:
    result = runner.invoke(app, args)
    text = result.output + (result.stderr if result.stderr_bytes is not None else "")
    flat = " ".join(text.split())
    assert result.exit_code == 2, (args, result.exit_code, text)
    assert result.exception is None or isinstance(result.exception, SystemExit), (args, repr(result.exception))
    assert "Traceback" not in text, text
    for piece in expected:
        assert piece in flat, (piece, flat[:2000])
    return flat


def _check_library(fn, expected: list[str]) -> str:
    with pytest.raises(ConfigError) as e:
        fn()
    flat = " ".join(str(e.value).split())
    for piece in expected:
        assert piece in flat, (piece, flat[:2000])
    return flat


def _load_and_build(path):
    return load_run(path).spec()


# --------------------------------------------------------------------------- hand-made files
HAND_MADE = {
    # unknown keys and sections
    "typo_key": ("[gears]\nface_widht_mm = 50.0\n", ["gears.face_widht_mm", "did you mean 'gears.face_width_mm'"]),
    "typo_section": ("[gear]\nteeth_pinion = 22\n", ["gear: unknown key", "did you mean 'gears'"]),
    "unknown_bearing": ("[bearings.C]\nbore_mm = 40.0\n", ["bearings.C: unknown key"]),
    "typo_shaft": ("[shafts.pinon]\nlateral_stiffness_N_per_m = 1e9\n", ["shafts.pinon", "did you mean 'shafts.pinion'"]),
    "typo_integration": ("[integration]\nstep_per_period = 256\n", ["integration.step_per_period"]),
    # strict types
    "int_as_string": ('[gears]\nteeth_pinion = "22"\n', ["gears.teeth_pinion = '22'", "expected an integer"]),
    "int_with_fraction": ("[gears]\nteeth_pinion = 22.5\n", ["gears.teeth_pinion = 22.5", "expected an integer"]),
    "float_as_string": ('[gears]\nface_width_mm = "60"\n', ["gears.face_width_mm = '60'", "expected a finite number"]),
    "float_as_bool": ("[gears]\nmass_pinion_kg = true\n", ["gears.mass_pinion_kg = True", "expected a finite number"]),
    "bool_as_string": ('[mesh]\ndamping_in_contact_only = "yes"\n', ["mesh.damping_in_contact_only", "expected a boolean"]),
    "bool_as_int": ("[stiffness]\nlow_load_correction = 0\n", ["stiffness.low_load_correction = 0", "expected a boolean"]),
    "choice_case": ('[stiffness]\ncb_variant = "ISO"\n', ["stiffness.cb_variant = 'ISO'", "one of 'iso', 'paper'"]),
    "choice_wave": ('[stiffness]\nwave = "Paper"\n', ["stiffness.wave = 'Paper'"]),
    "table_for_number": ("[gears]\nface_width_mm = {a = 1}\n", ["gears.face_width_mm", "got a table"]),
    "array_for_int": ("[bearings.A]\nn_balls = [16]\n", ["bearings.A.n_balls", "got an array"]),
    "section_as_number": ("gears = 5\n", ["gears", "expected a table of settings, got an integer"]),
    "section_as_array": ("mesh = [1, 2]\n", ["mesh", "expected a table of settings, got an array"]),
    "array_of_tables": ("[[gears]]\nteeth_pinion = 22\n", ["gears", "got an array"]),
    "name_as_number": ("name = 5\n", ["name = 5", "expected a string"]),
    "name_empty": ('name = ""\n[mesh]\ndamping_ratio = 0.1\n', ["name = ''"]),
    "date_for_number": ("[gears]\nface_width_mm = 1979-05-27\n", ["gears.face_width_mm", "got a date/time"]),
    # non-finite values
    "nan_mass": ("[gears]\nmass_gear_kg = nan\n", ["gears.mass_gear_kg = nan", "expected a finite number"]),
    "inf_stiffness": ("[shafts.gear]\naxial_stiffness_N_per_m = inf\n", ["shafts.gear.axial_stiffness_N_per_m = inf"]),
    "inf_torque": ("[load]\ninput_torque_Nm = inf\n", ["load.input_torque_Nm = inf"]),
    "inf_speed": ("[excitation]\ninput_speed_rpm = inf\n", ["excitation.input_speed_rpm = inf"]),
    "inf_node_mass": ("[bearings.B]\nnode_mass_kg = inf\n", ["bearings.B.node_mass_kg = inf"]),
    "inf_contact": ("[bearings.A]\ncontact_constant_N_per_m1p5 = inf\n", ["bearings.A.contact_constant_N_per_m1p5 = inf"]),
    "minus_inf_phase": ("[mesh]\nte_phase_line2_deg = -inf\n", ["mesh.te_phase_line2_deg = -inf"]),
    # ranges (lower and upper bounds, with units)
    "huge_mass": ("[gears]\nmass_pinion_kg = 1e300\n", ["gears.mass_pinion_kg = 1e+300", "<= 100000.0 [kg]"]),
    "huge_speed": ("[excitation]\ninput_speed_rpm = 1e7\n", ["excitation.input_speed_rpm = 10000000.0", "[rpm]"]),
    "tiny_length": ("[scaling]\nlength_um = 1e-300\n", ["scaling.length_um = 1e-300", ">= 0.001", "[um]"]),
    "huge_torque": ("[load]\ninput_torque_Nm = 1e12\n", ["load.input_torque_Nm = 1000000000000.0", "[N m]"]),
    "negative_damping": ("[mesh]\ndamping_ratio = -0.5\n", ["mesh.damping_ratio = -0.5", ">= 0.0"]),
    "few_balls": ("[bearings.A]\nn_balls = 1\n", ["bearings.A.n_balls = 1", ">= 3"]),
    "fourier_negative": ("[stiffness]\nfourier_order = -1\n", ["stiffness.fourier_order = -1"]),
    "fourier_huge": ("[stiffness]\nfourier_order = 41\n", ["stiffness.fourier_order = 41", "<= 40"]),
    "phase_one": ("[stiffness]\nmesh_phase_line1 = 1.0\n", ["stiffness.mesh_phase_line1 = 1.0", "< 1.0"]),
    "te_phase_big": ("[mesh]\nte_phase_line1_deg = 400.0\n", ["mesh.te_phase_line1_deg = 400.0", "[deg]"]),
    "few_steps": ("[integration]\nsteps_per_period = 8\n", ["integration.steps_per_period = 8", ">= 16"]),
    "steps_float_huge": ("[integration]\nsteps_per_period = 1e9\n", ["integration.steps_per_period = 1000000000"]),
    "transient_negative": ("[integration]\ntransient_periods = -1\n", ["integration.transient_periods = -1"]),
    "recorded_zero": ("[integration]\nrecorded_periods = 0\n", ["integration.recorded_periods = 0"]),
    "rtol_big": ("[integration]\nrtol = 0.1\n", ["integration.rtol = 0.1"]),
    "method_unknown": ('[integration]\nmethod = "euler"\n', ["integration.method = 'euler'", "one of 'rk4', 'dop853'"]),
    "initial_unknown": ('[integration]\ninitial_state = "rest"\n', ["integration.initial_state = 'rest'"]),
    "cage_unknown": ('[bearings]\ncage = "spinning"\n', ["bearings.cage = 'spinning'"]),
    "clearance_kind": ('[bearings.B]\nclearance_kind = "axial"\n', ["bearings.B.clearance_kind = 'axial'"]),
    "rolling_unknown": ('[bearings.A]\nrolling_element = "needle"\n', ["bearings.A.rolling_element = 'needle'"]),
    "contact_angle": ("[bearings.A]\ncontact_angle_deg = 45.0\n", ["bearings.A.contact_angle_deg = 45.0"]),
    "conformity_degenerate": ("[bearings.B]\ninner_conformity = 0.5000001\n", ["bearings.B.inner_conformity"]),
    "poisson_half": ("[material]\npoisson_ratio = 0.5\n", ["material.poisson_ratio = 0.5", "< 0.5"]),
    "youngs_one": ("[material]\nyoungs_modulus_GPa = 1\n", ["material.youngs_modulus_GPa = 1", "[GPa]"]),
    "gravity_negative": ("[load]\ngravity_m_s2 = -9.81\n", ["load.gravity_m_s2 = -9.81"]),
    "fluctuation_unknown": ('[load]\nfluctuation = "both"\n', ["load.fluctuation = 'both'"]),
    "ratio_zero": ("[excitation]\nfrequency_ratio = 0.0\n", ["excitation.frequency_ratio = 0.0"]),
    "ratio_above": ("[excitation]\nfrequency_ratio = 51.0\n", ["excitation.frequency_ratio = 51.0", "<= 50.0"]),
    # cross-field
    "both_loads": ("[load]\ninput_torque_Nm = 500.0\nmean_load = 0.1\n",
                   ["exactly one of load.input_torque_Nm and load.mean_load"]),
    "both_frequencies": ("[excitation]\ninput_speed_rpm = 3000.0\nfrequency_ratio = 1.0\n",
                         ["exactly one of excitation.frequency_ratio and excitation.input_speed_rpm"]),
    "record_every": ("[integration]\nsteps_per_period = 256\nrecord_every = 3\n",
                     ["integration.record_every = 3 must divide integration.steps_per_period = 256"]),
    "pitch_outside": ("[bearings.A]\npitch_diameter_mm = 100.0\n", ["bearings.A.pitch_diameter_mm = 100.0"]),
    "pitch_outside_b": ("[bearings.B]\nbore_mm = 80.0\n", ["bearings.B.pitch_diameter_mm = 75.0", "bearings.B.bore_mm = 80.0"]),
    # derived (building the train)
    "ball_does_not_fit": ("[bearings.A]\nball_diameter_mm = 13.0\n", ["bearings.A.ball_diameter_mm"]),
    "roller_needs_constant": ('[bearings.B]\nrolling_element = "roller"\n', ["bearings.B.contact_constant_N_per_m1p5"]),
    "speed_too_low": ("[excitation]\ninput_speed_rpm = 0.01\n",
                      ["excitation.input_speed_rpm = 0.01", "outside the range of excitation.frequency_ratio"]),
    "speed_too_high_heavy": ("[gears]\nmass_pinion_kg = 1e5\nmass_gear_kg = 1e5\n[excitation]\ninput_speed_rpm = 1e5\n",
                             ["excitation.input_speed_rpm = 100000", "outside the range of excitation.frequency_ratio"]),
    # huge and deep values
    "huge_array": ("[gears]\nmass_pinion_kg = [" + ", ".join(["1"] * 200_000) + "]\n",
                   ["gears.mass_pinion_kg = [1, 1, 1, 1, ...]", "got an array"]),
    "long_string": ('name = "' + "x" * 100_000 + '"\n', ["name = 'xxxx", "at most 200 characters"]),
    "many_unknown_keys": ("[gears]\n" + "".join(f"k{i} = {i}\n" for i in range(300)) + "\n",
                          ["gears.k0: unknown key", "... and 280 more problems"]),
}
#: Cases whose error comes from building the model (the library half builds the train).
BUILD_CASES = {"ball_does_not_fit", "roller_needs_constant", "speed_too_low", "speed_too_high_heavy"}


@pytest.mark.parametrize("name", sorted(HAND_MADE))
def test_hand_made_file_is_refused_with_its_field_path(name, tmp_path):
    text, expected = HAND_MADE[name]
    path = tmp_path / f"{name}.toml"
    path.write_text(text, encoding="utf-8")
    flat = _check_cli(["config", "check", str(path)], expected)
    assert len(flat) < 5000, len(flat)  # a huge value is shortened in the message
    loader = _load_and_build if name in BUILD_CASES else load_config
    _check_library(lambda: loader(path), expected)


def test_deeply_nested_array_gives_no_recursion_error(tmp_path):
    path = tmp_path / "deep.toml"
    path.write_text("[gears]\nface_width_mm = " + "[" * 5000 + "]" * 5000 + "\n")
    _check_cli(["config", "check", str(path)], [str(path), "nested too deeply"])
    _check_library(lambda: load_config(path), ["nested too deeply"])
    # nested inside a value that did parse (below the parser's depth): shortened, no recursion in the message
    deep: list = [1.0]
    for _ in range(200):
        deep = [deep]
    _check_library(lambda: with_values(PAPER, {"gears.face_width_mm": deep}), ["gears.face_width_mm = [[[...]]]"])


# --------------------------------------------------------------------------- --set values
SET_CASES = {
    # id: (CLI text after --set, path, Python value for with_values, expected)
    "merge_bad_type": ('gears={teeth_pinion="22"}', "gears", {"teeth_pinion": "22"}, ["gears.teeth_pinion = '22'"]),
    "merge_typo": ("gears={face_widht_mm=40.0}", "gears", {"face_widht_mm": 40.0},
                   ["gears.face_widht_mm", "did you mean 'gears.face_width_mm'"]),
    "merge_nested": ("shafts={pinion={lateral_stiffness_N_per_m=inf}}", "shafts",
                     {"pinion": {"lateral_stiffness_N_per_m": math.inf}}, ["shafts.pinion.lateral_stiffness_N_per_m = inf"]),
    "merge_record_every": ("integration={record_every=3}", "integration", {"record_every": 3},
                           ["integration.record_every = 3 must divide integration.steps_per_period = 256"]),
    "merge_few_balls": ("bearings.A={n_balls=2}", "bearings.A", {"n_balls": 2}, ["bearings.A.n_balls = 2"]),
    "nan": ("mesh.damping_ratio=nan", "mesh.damping_ratio", math.nan, ["mesh.damping_ratio = nan"]),
    "inf": ("gears.mass_gear_kg=inf", "gears.mass_gear_kg", math.inf, ["gears.mass_gear_kg = inf"]),
    "word_for_int": ("gears.teeth_pinion=abc", "gears.teeth_pinion", "abc", ["gears.teeth_pinion = 'abc'", "expected an integer"]),
    "int_for_bool": ("mesh.damping_in_contact_only=1", "mesh.damping_in_contact_only", 1,
                     ["mesh.damping_in_contact_only = 1", "expected a boolean"]),
    "bool_for_float": ("mesh.damping_ratio=true", "mesh.damping_ratio", True, ["mesh.damping_ratio = True"]),
    "negative_torque": ("load.input_torque_Nm=-5.0", "load.input_torque_Nm", -5.0, ["load.input_torque_Nm = -5.0"]),
    "unknown_path": ("nonsense.key=1", "nonsense.key", 1, ["'nonsense.key' is not a configuration parameter"]),
    "table_for_scalar": ("mesh.damping_ratio={a=1}", "mesh.damping_ratio", {"a": 1}, ["mesh.damping_ratio", "got a table"]),
    "array_for_choice": ('bearings.cage=["frozen"]', "bearings.cage", ["frozen"], ["bearings.cage", "got an array"]),
}


@pytest.mark.parametrize("name", sorted(SET_CASES))
def test_bad_set_value_is_refused_with_its_field_path(name):
    text, path, value, expected = SET_CASES[name]
    _check_cli(["config", "check", "paper", "--set", text], expected)
    _check_library(lambda: with_values(PAPER, {path: value}), expected)


def test_speed_set_outside_the_derived_frequency_range():
    expected = ["excitation.input_speed_rpm = 0.001", "outside the range of excitation.frequency_ratio"]
    _check_cli(["config", "check", "paper", "--set", "excitation.input_speed_rpm=0.001"], expected)
    _check_library(lambda: as_run_config(with_values(PAPER, {"excitation.input_speed_rpm": 0.001})).spec(), expected)


# --------------------------------------------------------------------------- every field, from the schema
def _field(path):
    section, _, name = path.rpartition(".")
    cls = type(get_value(HerringboneConfig(), section)) if section else HerringboneConfig
    return cls.model_fields[name]


def _upper(path):
    for meta in _field(path).metadata:
        for attr in ("le", "lt"):
            if getattr(meta, attr, None) is not None:
                return float(getattr(meta, attr)), attr
    return None, None


WRONG_TYPE = {"float": True, "int": "22", "bool": 1, "choice": 1, "str": 5}
EXPECTED_TEXT = {"float": "expected a finite number", "int": "expected an integer", "bool": "expected a boolean",
                 "choice": "expected a string", "str": "expected a string"}
FIELD_CASES = {}
for _path in parameter_paths():
    _kind, _ = _expected_kind(_field(_path).annotation)
    FIELD_CASES[f"{_path}:type"] = (_path, WRONG_TYPE[_kind], [f"{_path} = ", EXPECTED_TEXT[_kind]])
    if _kind in ("float", "int"):
        hi, attr = _upper(_path)
        over = (hi if attr == "lt" else (hi + 1 if _kind == "int" else hi * 10 + 1)) if hi is not None else None
        FIELD_CASES[f"{_path}:above"] = (_path, over, [f"{_path} = ", "<"])
    if _kind == "float":
        FIELD_CASES[f"{_path}:nan"] = (_path, math.nan, [f"{_path} = nan", "expected a finite number"])


def _toml_for(path, value) -> str:
    data: dict = {}
    node = data
    keys = path.split(".")
    for k in keys[:-1]:
        node = node.setdefault(k, {})
    node[keys[-1]] = value
    return tomli_w.dumps(data)


def test_every_numeric_field_has_a_finite_upper_bound_and_a_unit():
    for path in parameter_paths():
        field = _field(path)
        kind, _ = _expected_kind(field.annotation)
        if kind in ("float", "int"):
            hi, _ = _upper(path)
            assert hi is not None and math.isfinite(hi), path
            assert any(getattr(m, a, None) is not None for m in field.metadata for a in ("ge", "gt")), path
            assert (field.json_schema_extra or {}).get("unit"), path


@pytest.mark.parametrize("case", sorted(FIELD_CASES))
def test_every_field_refuses_a_bad_value_in_a_file_and_in_set(case, tmp_path):
    path, value, expected = FIELD_CASES[case]
    assert value is not None, f"{path} has no upper bound"
    file = tmp_path / "case.toml"
    file.write_text(_toml_for(path, value), encoding="utf-8")
    _check_cli(["config", "check", str(file)], expected)
    _check_library(lambda: load_config(file), expected)
    _check_library(lambda: with_values(PAPER, {path: value}), expected)


def test_the_corpus_covers_every_field_and_is_large():
    covered = {c.split(":")[0] for c in FIELD_CASES}
    assert covered == set(parameter_paths())
    assert len(HAND_MADE) + len(SET_CASES) + len(FIELD_CASES) + len(FILE_CASES) >= 150


# --------------------------------------------------------------------------- files that are not UTF-8 TOML
def _write(data: bytes):
    def make(tmp_path: Path) -> Path:
        p = tmp_path / "config.toml"
        p.write_bytes(data)
        return p

    return make


def _directory(tmp_path: Path) -> Path:
    p = tmp_path / "folder.toml"
    p.mkdir()
    return p


def _fifo(tmp_path: Path) -> Path:
    p = tmp_path / "pipe.toml"
    os.mkfifo(p)
    return p


VALID = b"[gears]\nface_width_mm = 40.0\n"
FILE_CASES = {
    "empty": (_write(b""), ["is empty", "'paper'"]),
    "whitespace": (_write(b"  \n\n\t\n"), ["is empty"]),
    "comments_only": (_write(b"# nothing here\n# still nothing\n"), ["contains no settings"]),
    "png": (_write(b"\x89PNG\r\n\x1a\n" + bytes(range(256))), ["is a PNG image"]),
    "gzip": (_write(b"\x1f\x8b\x08\x00" + bytes(100)), ["is a gzip archive"]),
    "binary_nul": (_write(b"\x01\x02\x00\x03\xff\xfe\x00garbage" * 20), ["is a binary file"]),
    "utf16_bom": (_write(VALID.decode().encode("utf-16")), ["UTF-16 text", "must be UTF-8"]),
    "utf16_no_bom": (_write(VALID.decode().encode("utf-16-le")), ["looks like UTF-16 text"]),
    "utf32": (_write(VALID.decode().encode("utf-32")), ["UTF-32 text"]),
    "latin1": (_write('name = "Zürich"\n'.encode("latin-1")), ["is not UTF-8 text", "line 1", "Latin-1"]),
    "utf8_bom": (_write(b"\xef\xbb\xbf" + VALID), ["byte-order mark"]),
    "not_toml": (_write(b"[gears\nface_width_mm = 40.0\n"), ["is not valid TOML"]),
    "duplicate_key": (_write(b"[gears]\nteeth_pinion = 22\nteeth_pinion = 23\n"), ["is not valid TOML"]),
    "too_large": (_write(b"# padding\n" * 200_000), ["too large for a configuration file"]),
    "directory": (_directory, ["is a directory"]),
    "missing": (lambda tmp_path: tmp_path / "missing.toml", ["does not exist"]),
}
if hasattr(os, "mkfifo"):
    FILE_CASES["fifo"] = (_fifo, ["is a named pipe (FIFO)"])


@pytest.mark.parametrize("name", sorted(FILE_CASES))
def test_a_file_that_is_not_utf8_toml_is_named_and_described(name, tmp_path):
    make, expected = FILE_CASES[name]
    path = make(tmp_path)
    _check_cli(["config", "check", str(path)], [str(path)] + expected)
    _check_library(lambda: load_config(path), [str(path)] + expected)


@pytest.mark.skipif(not Path("/dev/null").exists() or sys.platform == "win32", reason="needs /dev/null")
def test_a_device_is_not_read():
    _check_cli(["config", "check", "/dev/null"], ["/dev/null", "is a character device"])


def test_too_few_steps_for_the_model_are_refused_by_config_check():
    # omega_e = 0.05 needs far more than 256 steps per period (tests/config/test_steps.py derives the minimum)
    flat = _check_cli(["config", "check", "paper", "--set", "excitation.frequency_ratio=0.05"],
                      ["integration.steps_per_period = 256", "the minimum is"])
    assert "too few RK4 steps" in flat


def test_a_table_set_on_the_command_line_merges_and_passes():
    result = runner.invoke(app, ["config", "check", "paper", "--set", "gears={face_width_mm=40.0}",
                                 "--set", "bearings.B={clearance_um=20.0}"])
    assert result.exit_code == 0, result.output
