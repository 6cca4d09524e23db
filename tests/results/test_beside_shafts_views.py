"""The engineering views of a train with a planetary stage beside shafts (the planetary-parallel preset).

Sources: Willis' equation and the preset's tooth numbers by hand (carrier input, ring held: the sun at
1 + Z_r/Z_s = 1 + 90/24 = 4.75 carrier speeds; the stage's mesh at Z_s (w_s - w_c) = 24 x 3.75 = 90 per carrier
revolution; the parallel wheel (71 teeth) on the sun's quill shaft at 4.75: 71 x 4.75 = 337.25); ISO 6336-1
method B of the parallel pair through ``iso_dynamic_factor_sweep`` called directly on its mesh record (the
speed sweep must give the same numbers for it, and none for the stage's meshes, which have no ISO geometry).
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from herringbone.config.run import load_run
from herringbone.model.dynamic_factor import iso_dynamic_factor_sweep
from herringbone.model.stiffness_report import stiffness_report
from herringbone.results.campbell import order_lines
from herringbone.results.planetary import planet_paths


def test_planet_paths_skip_the_shaft_meshes():
    """A shaft mesh (with or without a dash in its name) is no planet's path."""
    spec = SimpleNamespace(info={"planetary": {"stage": "stage1"}})
    planets, where = planet_paths(spec, ["main", "is-hs", "stage1.sun-p1", "stage1.ring-p1", "stage1.sun-p2",
                                         "stage1.ring-p2"])
    assert planets == ["p1", "p2"] and where == {"sun": [2, 4], "ring": [3, 5]}


def test_order_lines_of_the_stage_and_the_shafts():
    run = load_run("planetary-parallel")
    lines = {name: (kind, o) for name, kind, o in order_lines(run, run.spec(), 2)}
    assert lines["stage1 mesh x1"] == ("mesh", pytest.approx(90.0, rel=1e-12))
    assert lines["stage1 mesh x2"] == ("mesh", pytest.approx(180.0, rel=1e-12))
    assert lines["is-hs x1"] == ("mesh", pytest.approx(337.25, rel=1e-12))
    assert lines["shaft hs"] == ("shaft", pytest.approx(4.75 * 71 / 25, rel=1e-12))
    assert lines["stage1.sun"][1] == pytest.approx(4.75, rel=1e-12)


def test_stiffness_report_of_the_parallel_meshes():
    """The ISO report covers the parallel pair and leaves the stage out (its meshes have no ISO geometry)."""
    spec = load_run("planetary-parallel").spec()
    report = stiffness_report(spec)
    assert report and all("stage1" not in title for title in report)
    assert any("geometry" in title for title in report)


def test_speed_sweep_iso_kv_of_the_parallel_mesh_only(tmp_path):
    from herringbone.results.speed_sweep import speed_sweep

    run = load_run("planetary-parallel")
    res = speed_sweep(run, (100.0, 400.0), points=4, directions=("up",), transient_periods=20, recorded_periods=10)
    ds = res.dataset
    iso = ds.iso_kv.isel(direction=0) if "direction" in ds.iso_kv.dims else ds.iso_kv
    assert np.all(np.isnan(iso.sel(mesh="stage1.sun-p1"))) and "iso_not_computed" in ds.attrs
    spec = run.spec()
    rec = spec.info["meshes"]["is-hs"]
    s_d = spec.info["shaft_speed"]["is"]
    j = spec.info["gear_inertia"]
    want = iso_dynamic_factor_sweep(rec.geometry, rec.iso, inertia_pinion=j[rec.spec.driver[0]],
                                    inertia_gear=j[rec.spec.driven[0]],
                                    tangential_load=spec.info["input_torque"] / s_d / rec.geometry.r1,
                                    pinion_speeds=ds.rpm.values * s_d * math.pi / 30.0, helices=rec.spec.n_helices)
    np.testing.assert_allclose(iso.sel(mesh="is-hs").values, want.K_v, rtol=1e-12)
    assert float(ds.iso_n_E1.sel(mesh="is-hs")) == pytest.approx(want.n_E1_rpm / s_d, rel=1e-12)
