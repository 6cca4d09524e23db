"""The study's content-addressed cache (issue 12): an unchanged computation is read back, a changed input or a
changed package source recomputes, a damaged entry is never trusted. Expected values by construction: the
computation counts its own calls, and the datasets read back equal those written."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from herringbone.config.run import load_run
from herringbone.results.base import DatasetResult
from herringbone.studies import cache as cache_mod
from herringbone.studies.cache import StudyCache, input_digest


def _compute(calls: list, value: float):
    def run():
        calls.append(value)
        return [DatasetResult(xr.Dataset({"x": ("t", np.arange(4.0) * value)})) for _ in range(2)]
    return run


def test_an_unchanged_computation_is_read_back_and_a_changed_one_recomputes(tmp_path):
    calls: list = []
    c = StudyCache(tmp_path)
    inputs = {"config": load_run("paper"), "values": np.linspace(0.5, 2.5, 5), "transient": 10}
    a = c.results("bif", inputs, _compute(calls, 1.0), DatasetResult)
    b = c.results("bif", dict(inputs), _compute(calls, 1.0), DatasetResult)
    assert calls == [1.0] and c.hits == ["bif"] and c.misses == ["bif"]
    for x, y in zip(a, b):
        xr.testing.assert_identical(x.dataset, y.dataset)
    changed = {**inputs, "values": np.linspace(0.5, 2.5, 5) + 1e-12}  # the smallest change counts
    c.results("bif", changed, _compute(calls, 2.0), DatasetResult)
    other = {**inputs, "config": load_run("reproduction")}
    c.results("bif", other, _compute(calls, 3.0), DatasetResult)
    assert calls == [1.0, 2.0, 3.0]


def test_a_damaged_entry_is_recomputed(tmp_path):
    calls: list = []
    c = StudyCache(tmp_path)
    c.results("r", {"n": 1}, _compute(calls, 1.0), DatasetResult)
    (entry,) = (tmp_path / ".cache").iterdir()
    f = entry / "0001.nc"
    data = bytearray(f.read_bytes())
    data[len(data) // 2] ^= 0xFF  # one flipped byte
    f.write_bytes(bytes(data))
    again = c.results("r", {"n": 1}, _compute(calls, 1.0), DatasetResult)
    assert calls == [1.0, 1.0]
    np.testing.assert_array_equal(again[1].dataset.x.values, np.arange(4.0))
    (entry / "manifest.json").unlink()  # a missing manifest: a miss too
    c.results("r", {"n": 1}, _compute(calls, 1.0), DatasetResult)
    assert calls == [1.0, 1.0, 1.0]


def test_the_key_covers_the_package_source(monkeypatch):
    k1 = input_digest("x", {"a": 1.0})
    monkeypatch.setattr(cache_mod, "code_digest", lambda: "another source")
    assert input_digest("x", {"a": 1.0}) != k1


def test_a_disabled_cache_always_computes_and_stores_nothing(tmp_path):
    calls: list = []
    c = StudyCache(tmp_path, enabled=False)
    c.results("r", {"n": 1}, _compute(calls, 1.0), DatasetResult)
    c.results("r", {"n": 1}, _compute(calls, 1.0), DatasetResult)
    assert calls == [1.0, 1.0] and not (tmp_path / ".cache").exists()


def test_an_input_it_cannot_key_is_refused():
    with pytest.raises(TypeError, match="cannot key"):
        input_digest("x", {"f": object()})


def test_one_entry_is_kept_per_computation(tmp_path):
    c = StudyCache(tmp_path)
    for n in (1, 2, 3):
        c.results("r", {"n": n}, _compute([], 1.0), DatasetResult)
    c.results("other", {"n": 1}, _compute([], 1.0), DatasetResult)
    names = sorted(p.name.rsplit("-", 1)[0] for p in (tmp_path / ".cache").iterdir())
    assert names == ["other", "r"]


@pytest.mark.slow  # two tiny studies, about 4 minutes on 2 shared cores
def test_a_rerun_of_the_study_reuses_every_computation(tmp_path):
    import json

    from typer.testing import CliRunner

    from herringbone.cli import app

    out = tmp_path / "paper"
    for _ in range(2):
        r = CliRunner().invoke(app, ["study", "paper", "--fidelity", "tiny", "-o", str(out)])
        assert r.exit_code == 0, r.output
    cache = json.loads((out / "summary.json").read_text())["cache"]
    assert cache["computed"] == [] and len(cache["reused"]) == 16
