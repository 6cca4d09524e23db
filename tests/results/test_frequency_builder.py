"""A frequency sweep's builder (results.parameters.train_builder) and its cold starts (StaticStarts) against the
path they replace: every spec equal to ``configuration.with_values(frequency).spec()`` to the last bit, and every
cold start equal to the point's own static solve (results.parameters.static_initial), for the flat paper
configuration (one static problem for all frequencies: one solve) and a train with journal bearings, whose
statics depend on the shaft speed (a solve per frequency); a frequency outside its field's range is refused as
before."""

from __future__ import annotations

import numpy as np
import pytest

from herringbone.analysis import pipeline
from herringbone.config.run import load_run
from herringbone.errors import ConfigError
from herringbone.results.parameters import STUDY_PARAMETERS, configs_for, static_initial, train_builder
from tests.distributed.test_specs_on_grid import _journal_run, _same

FREQ = STUDY_PARAMETERS["frequency"]


@pytest.mark.parametrize("which", ["paper", "journal"])
def test_specs_and_cold_starts_equal_the_configuration_path(which, monkeypatch):
    run = load_run("paper", {"bearings.cage": "frozen"}) if which == "paper" else _journal_run()
    values = np.array([0.9, 0.5, 1.7, 2.5, 1.1])
    build = train_builder(run, FREQ)
    system = build(values[:2])
    system = build(values)  # the first two from the cache, three new
    for v, spec, cfg in zip(values, system.specs, configs_for(run, FREQ, values)):
        _same(spec, cfg.spec(), f"spec at {v}")
    solves = []
    real = pipeline.static_start
    monkeypatch.setattr(pipeline, "static_start", lambda specs, guess=None: solves.append(len(specs)) or real(specs))
    starts = build.initial(system)
    assert np.array_equal(starts, real(system.specs))  # each point's own solve, bit for bit
    assert np.array_equal(build.initial(build(values[::-1])), starts[:, ::-1])  # from the cache, any order
    assert solves == ([1] if which == "paper" else [len(values)])
    assert np.array_equal(static_initial(system), starts)


def test_a_frequency_out_of_range_is_refused():
    build = train_builder(load_run("paper"), FREQ)
    build([1.0])
    with pytest.raises(ConfigError, match="frequency_ratio"):
        build([-1.0])


def test_static_start_solves_each_static_problem_once_with_the_same_bits(monkeypatch):
    """Three frequencies of one spec and a spec with another mesh damping (which statics does not read) share a
    solve; a spec with another backlash gets its own; every state equals the point's own solve (train_statics,
    one spec a call)."""
    from herringbone.systems import train_statics

    run = load_run("paper", {"bearings.cage": "frozen"})
    base = run.spec()
    damped = run.with_values({"mesh.damping_ratio": 0.11}).spec()
    other = run.with_values({"mesh.half_backlash_um": 3.0}).spec()
    specs = [base.at_excitation(w) for w in (0.7, 1.3, 2.1)] + [damped, other]
    guess = train_statics.static_equilibrium(base).q * 0.9
    own = np.stack([train_statics.static_equilibrium(s, q0=guess).state for s in specs], axis=1)
    calls = []
    real = train_statics.static_equilibrium
    monkeypatch.setattr(train_statics, "static_equilibrium", lambda s, **kw: calls.append(s) or real(s, **kw))
    assert np.array_equal(pipeline.static_start(specs, guess), own)
    assert len(calls) == 2
