"""The map store verifies what it trusts, and a map refuses bad input before any work (serial, no cluster).

Damage is made by hand on a copy of a finished store (a flipped byte, a truncated or deleted
chunk file, a deleted done flag or checksum); each must be detected on read, and a resume
must restore a store whose files are byte for byte those of the untouched serial run.
"""

from __future__ import annotations

import math
import shutil
import socket
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import zarr

from herringbone.config.run import load_run
from herringbone.distributed.evaluate import REGIME_CODES, MapSettings
from herringbone.distributed.map import MapSpec, open_map, run_map
from herringbone.distributed.store import FORMAT, MapStore, MapStoreError, block_shape
from herringbone.errors import ConfigError, HerringboneError, OutputError
from tests.distributed.conftest import CFG, SETTINGS, assert_same, spec
from tests.conftest import variant


def tree_bytes(path: Path) -> dict[str, bytes]:
    return {str(p.relative_to(path)): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}


# ------------------------------------------------------------------ layout
def test_block_shape_by_hand():
    # 100 columns in chunks of 64: two blocks of 50 (not 64 + 36); 6 columns in chunks of 4: two of 3
    assert block_shape(100, 100, 64) == (1, 50)
    assert block_shape(6, 4, 4) == (1, 3)
    assert block_shape(6, 4, 2) == (1, 2)
    # 12 points of a 6-wide grid: 2 whole rows; 4 rows in blocks of at most 3 rows: 2 + 2
    assert block_shape(6, 4, 12) == (2, 6)
    assert block_shape(6, 4, 18) == (2, 6)
    assert block_shape(6, 4, 1000) == (4, 6)


def test_xarray_open_zarr_gives_a_labelled_dataset(serial_path, serial):
    ds = xr.open_zarr(serial_path)
    assert ds.regime.dims == ("y", "x") and ds.rms_mesh_force.dims == ("y", "x", "helix")
    assert ds.rms_bearing_force.dims == ("y", "x", "bearing")
    np.testing.assert_allclose(ds.x.values, np.linspace(0.6, 2.2, 6), rtol=0, atol=0)
    np.testing.assert_allclose(ds.y.values, np.linspace(0.05, 0.15, 4), rtol=0, atol=0)
    assert ds.x.attrs["parameter"] == "frequency" and ds.y.attrs["config_paths"] == "mesh.damping_ratio"
    assert ds.rms_mesh_force.attrs["units"] == "N" and ds.lyapunov.attrs["units"] == "1/period"
    assert list(ds.bearing.values) == ["A1", "A2", "B1", "B2"] and list(ds.helix.values) == ["main.1", "main.2"]
    assert ds.attrs["format"] == FORMAT
    assert_same(ds.load(), serial)  # the same numbers as the verified reader
    assert serial.attrs["chunks_done"] == serial.attrs["chunks_total"] == 8


def test_map_finds_period_one_where_the_paper_and_floquet_analysis_do(tmp_path):
    # Independent knowledge: Mo et al. (2023), Fig. 17, and this project's harmonic-balance Floquet analysis
    # (README, "Primary resonance": first period doubling at omega_e = 0.641) put stable period-1 motion
    # without tooth separation below omega_e ~ 0.64 in this configuration (frozen cage, TE 0.2 um).
    sp = MapSpec(CFG, "frequency", (0.3, 0.45), 2, "mesh_damping", (0.1, 0.2), 2,
                 MapSettings(32, 100, 16, 20, 8), chunk=4)
    run_map(sp, tmp_path / "p1.zarr", scheduler="serial")
    ds = open_map(tmp_path / "p1.zarr")
    assert np.all(ds.regime.values == REGIME_CODES["periodic"])
    assert np.all(ds.period.values == 1)
    assert np.all(ds.contact.values == 0)  # no separation
    assert np.all(ds.diverged.values == 0)


def test_two_stage_map_balances_the_torque_of_each_stage_and_does_not_depend_on_chunking(tmp_path):
    """A 2 x 2 map of the two-stage reducer (frequency x input torque), outputs named by element.

    Independent check (torque balance, derived here): the normal force of a helical stage carries the
    torque T of its pinion on the lever r_b cos(beta_b) = r cos(alpha_t) cos(beta_b) = r cos(alpha_n) cos(beta)
    with r = m_n z / (2 cos beta), so that the sum over the stage's helices of
    F = T / (r_b cos beta_b) = 2 T / (m_n z_pinion cos alpha_n), with
    T_1 = T_in and T_2 = T_in z_wheel1 / z_pinion1 (preset: m_n 3 and 4 mm, z 23/71 and 21/67,
    alpha_n = 20 deg). Averaged over the recorded periods, the shafts' angular accelerations average
    to their change of speed over the record divided by its length and the load fluctuation (at the
    mesh frequency) to zero, so the mean mesh forces satisfy the balance to that residual: below
    0.3 % for 32 recorded periods of this quasi-periodic state (1 % asserted).
    """
    run = load_run("two-stage")
    settings = MapSettings(32, 20, 32, 10, 8)
    sp = MapSpec(run, "frequency", (0.8, 1.2), 2, "torque", (100.0, 200.0), 2, settings, chunk=4)
    run_map(sp, tmp_path / "a.zarr", scheduler="serial")
    run_map(MapSpec(run, "frequency", (0.8, 1.2), 2, "torque", (100.0, 200.0), 2, settings, chunk=1),
            tmp_path / "b.zarr", scheduler="serial")
    ds = open_map(tmp_path / "a.zarr")
    assert_same(ds, open_map(tmp_path / "b.zarr"))  # one block of four points or four blocks of one
    assert list(ds.helix.values) == ["stage1.1", "stage1.2", "stage2.1", "stage2.2"]
    assert list(ds.bearing.values) == ["input-A", "input-B", "intermediate-A", "intermediate-B", "output-A",
                                       "output-B"]
    assert ds.y.attrs["config_paths"] == "load.input_torque_Nm" and ds.rms_bearing_force.dims == ("y", "x", "bearing")
    assert np.all(ds.diverged.values == 0)
    cos_a = math.cos(math.radians(20.0))
    torque = ds.y.values[:, None]  # (y, 1)
    f1 = 2 * torque / (0.003 * 23 * cos_a)
    f2 = 2 * torque * (71 / 23) / (0.004 * 21 * cos_a)
    mean = ds.mean_mesh_force
    np.testing.assert_allclose(mean.sel(helix=["stage1.1", "stage1.2"]).sum("helix").values, np.broadcast_to(f1, (2, 2)),
                               rtol=1e-2)
    np.testing.assert_allclose(mean.sel(helix=["stage2.1", "stage2.2"]).sum("helix").values, np.broadcast_to(f2, (2, 2)),
                               rtol=1e-2)


def test_a_diverging_map_point_is_flagged_not_mistaken_for_an_interrupt():
    """The diverging point of tests/results/test_train_analysis.py (RK4 far beyond its stability limit, so it
    diverges in the transient, before any record): diverged = 1, unresolved, NaN forces, contact unknown."""
    from herringbone.distributed.evaluate import CONTACT_CODES, evaluate_points

    run = load_run("two-stage", {"meshes.*.stiffness_scale": 100.0, "excitation.frequency_ratio": 0.05})
    out = evaluate_points([run], MapSettings(16, 2, 4, 10, 16))
    assert out["diverged"].tolist() == [1] and out["regime"].tolist() == [REGIME_CODES["unresolved"]]
    assert np.all(out["contact"] == CONTACT_CODES["?"]) and np.all(np.isnan(out["rms_bearing_force"]))
    assert out["rms_mesh_force"].shape == (1, 4) and out["rms_bearing_force"].shape == (1, 6)


# ------------------------------------------------------------------ damage
def _chunk_file(path: Path, name: str, by: int, bx: int) -> Path:
    f = path / name / "c" / str(by) / str(bx)
    while f.is_dir():  # arrays with trailing dimensions have more (zero) chunk indices
        f = f / "0"
    assert f.is_file(), f
    return f


def _flip(f: Path):
    b = bytearray(f.read_bytes())
    b[len(b) // 2] ^= 0x40
    f.write_bytes(bytes(b))


def _truncate(f: Path):
    f.write_bytes(f.read_bytes()[: len(f.read_bytes()) // 2])


DAMAGE = {
    # name: (array, action, block (by, bx)) on the 4 x 2 blocks of the map
    "flipped byte in lyapunov": ("lyapunov", _flip, (1, 0)),
    "truncated regime chunk": ("regime", _truncate, (2, 1)),
    "deleted rms_mesh_force chunk": ("rms_mesh_force", Path.unlink, (0, 1)),
    "flipped byte in a checksum": ("_status/checksum", _flip, (3, 0)),
}


@pytest.mark.parametrize("damage", list(DAMAGE))
def test_damaged_chunk_is_reported_on_read_and_recomputed_on_resume(damage, serial_path, serial, tmp_path):
    path = tmp_path / "map.zarr"
    shutil.copytree(serial_path, path)
    name, action, (by, bx) = DAMAGE[damage]
    action(_chunk_file(path, name, by, bx))
    cid = by * 2 + bx
    with pytest.raises(MapStoreError) as e:
        open_map(path)
    assert f"chunk {cid} (" in str(e.value) and "run the same map command again" in str(e.value)
    if not name.startswith("_"):
        assert name in str(e.value)
    res = run_map(spec(), path, scheduler="serial")
    assert res.repaired == (cid,) and res.chunks_computed == 1
    assert_same(open_map(path), serial)
    assert tree_bytes(path) == tree_bytes(serial_path)


def test_deleted_done_flag_is_not_trusted_and_resume_restores_it(serial_path, serial, tmp_path):
    path = tmp_path / "map.zarr"
    shutil.copytree(serial_path, path)
    (path / "_status" / "done" / "c" / "1" / "1").unlink()
    ds = open_map(path)
    assert ds.attrs["chunks_done"] == 7 and ds.attrs["complete"] == 0
    # block 3 = rows 1, columns 3-5: shown as the fill value, not as the (unverified) data on disk
    assert np.all(np.isnan(ds.lyapunov.values[1, 3:])) and np.all(ds.regime.values[1, 3:] == -1)
    np.testing.assert_array_equal(ds.lyapunov.values[1, :3], serial.lyapunov.values[1, :3])
    res = run_map(spec(), path, scheduler="serial")
    assert res.chunks_computed == 1 and res.repaired == ()
    assert tree_bytes(path) == tree_bytes(serial_path)


def test_store_of_another_configuration_is_refused(tmp_path, serial_path, serial):
    path = tmp_path / "a.zarr"
    shutil.copytree(serial_path, path)
    other = spec(config=variant(**{"bearings.cage": "frozen", "mesh.te_amplitude_um": 0.3}))
    with pytest.raises(MapStoreError) as e:
        run_map(other, path, scheduler="serial")
    assert "another specification" in str(e.value) and "config_toml" in str(e.value)
    with pytest.raises(MapStoreError) as e:
        run_map(spec(chunk=2), path, scheduler="serial")
    assert "chunk" in str(e.value)
    assert tree_bytes(path) == tree_bytes(serial_path)  # untouched


def test_damaged_or_foreign_store_is_refused(tmp_path, serial_path):
    junk = tmp_path / "junk.zarr"
    junk.mkdir()
    (junk / "zarr.json").write_text("{not json")
    with pytest.raises(MapStoreError) as e:
        run_map(spec(), junk, scheduler="serial")
    assert "not a readable Zarr store" in str(e.value)
    foreign = tmp_path / "foreign.zarr"
    zarr.open_group(str(foreign), mode="w").attrs["hello"] = 1
    with pytest.raises(MapStoreError) as e:
        run_map(spec(), foreign, scheduler="serial")
    assert "not a herringbone map store" in str(e.value)
    old = tmp_path / "old.zarr"
    zarr.open_group(str(old), mode="w").attrs["format"] = "herringbone-map/1"
    with pytest.raises(MapStoreError) as e:
        open_map(old)
    assert "older herringbone" in str(e.value)
    # a store whose array was deleted (the consolidated metadata still lists it: it must not be trusted)
    path = tmp_path / "broken.zarr"
    shutil.copytree(serial_path, path)
    shutil.rmtree(path / "lyapunov")
    with pytest.raises(MapStoreError) as e:
        run_map(spec(), path, scheduler="serial")
    assert "damaged" in str(e.value) and "lyapunov" in str(e.value)
    with pytest.raises(MapStoreError):
        open_map(tmp_path / "absent.zarr")


def test_store_appears_whole_or_not_at_all(tmp_path, monkeypatch):
    # an interruption while the store is being created leaves nothing under the final name
    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(zarr, "consolidate_metadata", boom)
    with pytest.raises(KeyboardInterrupt):
        MapStore.open(tmp_path / "m.zarr", spec().to_dict())
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ refused before any work
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


BAD_SPECS = {
    "same parameter twice": (dict(y_param="excitation.frequency_ratio"), ["--x 'frequency'", "--y", "both vary"]),
    "same short name twice": (dict(y_param="frequency", y_range=(0.1, 0.2)), ["both vary excitation.frequency_ratio"]),
    "reversed x range": (dict(x_range=(2.2, 0.6)), ["--x frequency", "reversed", "2.2 0.6"]),
    "empty y range": (dict(y_range=(0.1, 0.1)), ["--y mesh_damping", "empty"]),
    "NaN in a range": (dict(x_range=(math.nan, 1.0)), ["--x frequency", "finite"]),
    "infinite range": (dict(y_range=(0.1, math.inf)), ["--y mesh_damping", "finite"]),
    "zero points": (dict(nx=0), ["--x frequency", "count 0", "[2, 10000]"]),
    "negative points": (dict(ny=-3), ["--y mesh_damping", "count -3"]),
    "one point": (dict(nx=1), ["count 1"]),
    "too many points": (dict(nx=10_001), ["count 10001"]),
    "float count": (dict(nx=2.5), ["count 2.5", "integer"]),
    "zero chunk": (dict(chunk=0), ["--chunk = 0"]),
    "unknown parameter": (dict(x_param="frequence"), ["--x 'frequence'", "did you mean 'frequency'"]),
}


@pytest.mark.parametrize("case", list(BAD_SPECS))
def test_bad_map_is_refused_naming_the_option(case, tmp_path):
    kw, needles = BAD_SPECS[case]
    args = dict(config=CFG, x_param="frequency", x_range=(0.6, 2.2), nx=6, y_param="mesh_damping",
                y_range=(0.05, 0.15), ny=4, settings=SETTINGS, chunk=3) | kw
    with pytest.raises(ConfigError) as e:
        MapSpec(**args)
    for needle in needles:
        assert needle in str(e.value), (needle, str(e.value))


def test_bad_settings_name_the_option():
    with pytest.raises(ConfigError) as e:
        MapSettings(steps_per_period=32, samples_per_period=5)
    assert "--samples-per-period 5 must divide --steps-per-period 32" in str(e.value)
    with pytest.raises(ConfigError) as e:
        MapSettings(steps_per_period=8, recorded_periods=True)
    assert "--steps-per-period = 8 is outside [16, 4096]" in str(e.value) and "--recorded = True" in str(e.value)


def test_value_outside_a_fields_range_is_refused_before_any_work(tmp_path):
    sp = MapSpec(CFG, "frequency", (0.6, 2.2), 6, "mesh_damping", (-0.1, 0.15), 4, SETTINGS, 3)
    t0 = time.perf_counter()
    with pytest.raises(ConfigError) as e:
        run_map(sp, tmp_path / "m.zarr", scheduler="serial")
    assert time.perf_counter() - t0 < 5
    assert "--y mesh_damping=-0.1" in str(e.value) and "mesh.damping_ratio" in str(e.value)
    assert not (tmp_path / "m.zarr").exists()


def test_output_that_is_a_file_is_refused_before_any_work(tmp_path):
    f = tmp_path / "m.zarr"
    f.write_text("x")
    with pytest.raises(OutputError) as e:
        run_map(spec(), f, scheduler="serial")
    assert str(f) in str(e.value) and "--output" in str(e.value)
    g = tmp_path / "file"
    g.write_text("x")
    with pytest.raises(OutputError) as e:
        run_map(spec(), g / "m.zarr", scheduler="serial")
    assert str(g) in str(e.value) and "existing file" in str(e.value)


def test_scheduler_that_does_not_answer_is_refused_quickly(tmp_path):
    address = f"tcp://127.0.0.1:{_free_port()}"
    t0 = time.perf_counter()
    with pytest.raises(HerringboneError) as e:
        run_map(spec(), tmp_path / "m.zarr", scheduler=address)
    assert time.perf_counter() - t0 < 6
    assert f"--scheduler '{address}': no Dask scheduler answers" in str(e.value)
    assert not (tmp_path / "m.zarr").exists()
    for bad in ("foo", "http://127.0.0.1:8786", "tcp://127.0.0.1"):
        with pytest.raises(ConfigError) as e:
            run_map(spec(), tmp_path / "m.zarr", scheduler=bad)
        assert f"--scheduler '{bad}' is not an address" in str(e.value)
    with pytest.raises(ConfigError) as e:
        run_map(spec(), tmp_path / "m.zarr", scheduler="tls://127.0.0.1:8786")
    assert "--tls-ca-file" in str(e.value)
