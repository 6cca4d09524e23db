"""bifurcations() integrates the values of several parameter studies as one batch; source of truth: bifurcation()
run for each study alone (the per-point arithmetic does not depend on the batch), to the last bit, datasets and
attributes; and with continuation (lanes below the value count) it runs them one after the other, the same way."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from herringbone.config.run import load_run
from herringbone.results.bifurcation import bifurcation, bifurcations

KW = dict(directions=("up",), steps_per_period=64, transient_periods=12, recorded_periods=6, lanes=8)
STUDIES = [("mesh_damping", np.linspace(0.05, 0.12, 3)), ("backlash", np.linspace(0.5, 2.0, 4)),
           ("mean_load", np.array([0.08, 0.12]))]


@pytest.fixture(scope="module")
def config():
    return load_run("paper", {"bearings.cage": "frozen", "excitation.frequency_ratio": 1.3})


def test_one_batch_equals_each_study_alone(config):
    together = bifurcations(config, STUDIES, **KW)
    assert len(together) == len(STUDIES)
    for (name, values), got in zip(STUDIES, together):
        alone = bifurcation(config, name, values, **KW)
        xr.testing.assert_identical(got.dataset, alone.dataset)
        assert got.dataset.attrs["parameter"] == name and np.array_equal(got.dataset.value.values, values)
        assert got.dataset.attrs["lanes"] == KW["lanes"]


def test_with_continuation_the_studies_run_alone(config):
    kw = {**KW, "lanes": 2}  # chains of two values: the state is carried, so no common batch
    got = bifurcations(config, STUDIES[1:2], **kw)
    xr.testing.assert_identical(got[0].dataset, bifurcation(config, *STUDIES[1], **kw).dataset)
