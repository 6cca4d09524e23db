"""static_key: specs that differ only in arrays the static contract never reads share one static solve.

Source of truth: each spec's own static solve (static_equilibrium), and the family's static functions evaluated
directly on blocks with those arrays changed; a changed array that statics does read must change the key."""

from __future__ import annotations

import numpy as np
import pytest

from herringbone.analysis import pipeline
from herringbone.config.run import load_run
from herringbone.model.elements import helical_mesh
from herringbone.systems import train_statics
from herringbone.systems.train_statics import static_equilibrium, static_key


@pytest.fixture(scope="module")
def paper():
    return load_run("paper", {"mesh.te_amplitude_um": 0.2})


def _changed(a: np.ndarray) -> np.ndarray:
    return ~a if a.dtype == bool else 1.7 * a + 0.3


def _static_numbers(blk, q, n):
    obs = helical_mesh.observe(blk, q)
    return [helical_mesh.static_force(blk, q), helical_mesh.static_tangent(blk, q, n),
            helical_mesh.static_force(helical_mesh.with_clearance_scale(blk, 0.5), q), *obs.values()]


def test_the_mesh_arrays_statics_ignores_leave_every_static_number_unchanged(paper):
    spec = paper.spec()
    blk = spec.families[helical_mesh.FAMILY]
    q = static_equilibrium(spec).q + np.random.default_rng(3).normal(scale=1e-3, size=spec.n_dof)
    ref = _static_numbers(blk, q, spec.n_dof)
    for name in helical_mesh.STATIC_UNUSED:
        where = "per_point" if name in blk.per_point else "shared"
        arrays = getattr(blk, where)
        assert name in arrays, name
        other = type(blk)(blk.family, blk.names, blk.dof, **{**{"per_point": blk.per_point, "shared": blk.shared},
                                                               where: {**arrays, name: _changed(arrays[name])}})
        for a, b in zip(ref, _static_numbers(other, q, spec.n_dof)):
            assert np.array_equal(a, b), name
    for name in set(blk.per_point) - set(helical_mesh.STATIC_UNUSED):  # the others: statics reads them
        other = blk.with_per_point(**{name: _changed(blk.per_point[name])})
        assert not all(np.array_equal(a, b) for a, b in zip(ref, _static_numbers(other, q, spec.n_dof))), name


def test_a_damping_sweep_shares_one_solve_that_equals_each_points_own(paper, monkeypatch):
    specs = [paper.with_values({"mesh.damping_ratio": 0.11}).spec(),
             paper.with_values({"bearings.A.damping_ratio": 0.05, "bearings.B.damping_ratio": 0.05}).spec(),
             paper.spec().at_excitation(1.7), paper.spec()]
    assert len({static_key(s) for s in specs}) == 1
    own = [static_equilibrium(s).q for s in specs]
    for q in own[1:]:
        assert np.array_equal(q, own[0])
    calls = []
    solve = train_statics.static_equilibrium
    monkeypatch.setattr(train_statics, "static_equilibrium", lambda s, **kw: calls.append(1) or solve(s, **kw))
    states = pipeline.static_start(specs)
    assert len(calls) == 1
    n = specs[0].n_dof
    assert np.array_equal(states[:n, 2], own[2]) and not states[n:].any()


@pytest.mark.parametrize("change", [{"load.mean_load": 0.2}, {"mesh.half_backlash_um": 8.0},
                                    {"stiffness.scale": 1.2}, {"bearings.A.clearance_um": 20.0}])
def test_what_statics_reads_changes_the_key(paper, change):
    assert static_key(paper.with_values(change).spec()) != static_key(paper.spec())
