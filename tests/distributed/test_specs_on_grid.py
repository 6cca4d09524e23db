"""The map's specs on a grid with a frequency axis (one configuration and spec build per value of the other axis,
the frequency by DynamicsSpec.at_excitation) against the configuration path point by point
(``[c.spec() for c in configs_on_grid(...)]``): every array, number and record of every spec equal to the last bit,
for the flat paper configuration, the planetary stage with its carrier frame's terms (the carrier speed follows
omega_e) and a train with journal bearings (their shaft speeds do too); a frequency outside its field's range is
refused by the configuration as before."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from herringbone.config.run import load_run
from herringbone.distributed.evaluate import configs_on_grid, specs_on_grid
from herringbone.errors import ConfigError

F = ("excitation.frequency_ratio",)


def _same(a, b, path="spec"):
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        for f in dataclasses.fields(a):
            _same(getattr(a, f.name), getattr(b, f.name), f"{path}.{f.name}")
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            _same(a[k], b[k], f"{path}[{k}]")
    elif isinstance(a, np.ndarray):
        assert a.shape == b.shape and np.array_equal(a, b, equal_nan=True), path
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{path}[{i}]")
    else:
        assert a == b, (path, a, b)


def _journal_run():
    """single-helical on four journal bearings (as tests/train/test_journal_bearing.py builds it)."""
    from herringbone.config.run import RunConfig
    from herringbone.config.train import load_train, parse_train

    data = load_train("single-helical").model_dump()
    data["excitation"] = {"frequency_ratio": 1.0}
    data["journal_bearings"] = [{"name": f"j-{b['station']}", "station": b["station"], "diameter_mm": 45.0,
                                 "length_mm": 18.0, "radial_clearance_um": 60.0, "viscosity_Pa_s": 0.004}
                                for b in data["ball_bearings"]]
    data["ball_bearings"] = []
    return RunConfig(parse_train(data))


@pytest.mark.parametrize("name, over, other", [
    ("paper", {"bearings.cage": "frozen"}, ("mesh.damping_ratio",)),
    ("planetary", {"planetary.stage1.carrier_frame_terms": True}, ("planetary.stage1.mesh_damping_ratio",)),
])
def test_specs_equal_the_configuration_path(name, over, other):
    run = load_run(name, over)
    xy = np.array([[f, d] for d in (0.03, 0.05) for f in np.linspace(0.5, 2.5, 7)])
    for axes in ((F, other), (other, F)):
        grid = xy if axes[0] == F else xy[:, ::-1]
        got = specs_on_grid(run, *axes, grid)
        want = [c.spec() for c in configs_on_grid(run, *axes, grid)]
        for a, b in zip(got, want):
            _same(a, b)
    if name == "planetary":  # the carrier frame's statics follow omega_e
        speeds = {float(s.families["carrier_frame"].per_point["speed"][0]) for s in got}
        assert len(speeds) == 7


def test_journal_bearings_follow_the_frequency():
    run = _journal_run()
    xy = np.array([[f, 0.05] for f in (0.6, 1.0, 1.7)])
    got = specs_on_grid(run, F, ("meshes.*.damping_ratio",), xy)
    want = [c.spec() for c in configs_on_grid(run, F, ("meshes.*.damping_ratio",), xy)]
    for a, b in zip(got, want):
        _same(a, b)
    assert len({float(s.families["journal_bearing"].per_point["speed"][0]) for s in got}) == 3


def test_a_frequency_out_of_range_is_refused():
    run = load_run("paper")
    with pytest.raises(ConfigError, match="frequency_ratio"):
        specs_on_grid(run, F, ("mesh.damping_ratio",), np.array([[1.0, 0.05], [-1.0, 0.05]]))


def test_force_statistics_of_grouped_points_equal_each_point_alone():
    """The map's force statistics evaluate the points that share their family blocks together; every point's sums
    equal those of its own spec's observe_dynamic on its own records (the definition), to the last bit."""
    from herringbone.analysis.pipeline import ROLLING_FAMILIES
    from herringbone.distributed.evaluate import _Forces
    from herringbone.systems.train_batch import train_batch

    run = load_run("two-stage", {"cage": "frozen"})
    xy = np.array([[f, d] for d in (0.03, 0.06) for f in (0.8, 1.3, 2.0)])
    specs = specs_on_grid(run, F, ("meshes.*.damping_ratio",), xy)
    batch = train_batch(specs)
    forces = _Forces(batch)
    assert len(forces.groups) == 2  # one per damping value
    rng = np.random.default_rng(5)
    n = specs[0].n_dof
    psi = rng.uniform(0.0, 30.0, 9)
    Y = rng.normal(scale=20.0, size=(len(psi), 2 * n, len(specs)))
    forces(psi, Y)
    for p, spec in enumerate(specs):
        out = spec.observe_dynamic(psi, np.ascontiguousarray(Y[:, :n, p].T), np.ascontiguousarray(Y[:, n:, p].T))
        f = out["helical_mesh"]["mesh_force"]
        assert np.array_equal(forces.fm[0, :, p], f.sum(axis=1)) and np.array_equal(forces.fm[1, :, p], (f * f).sum(axis=1))
        b = np.hypot(*np.moveaxis(np.concatenate([out[k]["bearing_force"] for k in ROLLING_FAMILIES if k in out]), 1, 0))
        assert np.array_equal(forces.fb[0, :, p], b.sum(axis=1)) and np.array_equal(forces.fb[1, :, p], (b * b).sum(axis=1))
        assert np.abs(b).max() > 0.0
