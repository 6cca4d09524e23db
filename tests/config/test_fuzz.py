"""Fuzzing the configuration with hypothesis.

Every section is fuzzed, ``integration`` included. Every invalid configuration must give a
ConfigError in which every problem names the FULL dotted path of a field it concerns (never
another exception, never only the section); every configuration that validates must build a
model, pass or fail the RK4 step check with a message naming ``integration.steps_per_period``,
and, if it passes, run a short simulation without diverging: what validation calls valid,
``simulate`` must not reject.

Most examples are drawn inside each field's valid range (read from the schema), so most get
past parsing; the test asserts that.
"""

from __future__ import annotations

import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from herringbone.config import HerringboneConfig, get_value, parameter_paths, parse_config
from herringbone.config.schema import _expected_kind
from herringbone.errors import ConfigError

PATHS = [p for p in parameter_paths() if p != "name"]
DEFAULTS = {p: get_value(HerringboneConfig(), p) for p in PATHS}
UNKNOWN = {"gears.nonsense_key": "gears.nonsense_key", "nonsense.section": "nonsense",
           "integration.stepz_per_period": "integration.stepz_per_period"}


def _field(path):
    section, name = path.rsplit(".", 1)
    cls = type(get_value(HerringboneConfig(), section))
    return cls.model_fields[name]


def _bounds(path):
    lo, hi, lo_open, hi_open = -math.inf, math.inf, False, False
    for meta in _field(path).metadata:
        for attr in ("ge", "gt", "le", "lt"):
            v = getattr(meta, attr, None)
            if v is None:
                continue
            if attr in ("ge", "gt"):
                lo, lo_open = float(v), attr == "gt"
            else:
                hi, hi_open = float(v), attr == "lt"
    return lo, hi, lo_open, hi_open


garbage = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.floats(min_value=-1e3, max_value=1e3),
    st.integers(min_value=-10**6, max_value=10**6),
    st.sampled_from(["iso", "paper", "frozen", "ball", "radial", "nonsense", "", "1.0", "22"]),
    st.booleans(),
    st.lists(st.integers(), max_size=2),
    st.dictionaries(st.sampled_from(["a", "b"]), st.integers(), max_size=1),
)


def plausible(path):
    """A value inside the field's valid range, near its default (valid alone, maybe inconsistent)."""
    field = _field(path)
    kind, optional = _expected_kind(field.annotation)
    d = DEFAULTS[path]
    if kind == "bool":
        return st.booleans()
    if kind == "choice":
        ann = field.annotation
        choices = [a for a in ann.__args__ if isinstance(a, str)] if hasattr(ann, "__args__") else []
        return st.sampled_from(choices)
    lo, hi, lo_open, hi_open = _bounds(path)
    if kind == "int":
        a = max(int(math.ceil(lo)), (d // 2) if d else 0)
        b = min(int(math.floor(hi)), 2 * (d or 1) + 1)
        return st.integers(min_value=a, max_value=max(a, b))
    if d is None:  # an optional quantity left unset: keep it unset, or set one inside its range
        top = hi if math.isfinite(hi) else 1e3
        a = max(lo, 1e-3)
        return st.one_of(st.none(), st.floats(min_value=a, max_value=min(top, max(1e3, 100.0 * a)),
                                              exclude_min=lo_open, exclude_max=hi_open))
    a, b = (0.5 * d, 2.0 * d) if d else (lo, lo + 1.0)
    a, b = max(a, lo), min(b, hi)
    return st.floats(min_value=a, max_value=b, exclude_min=lo_open and a == lo, exclude_max=hi_open and b == hi)


@st.composite
def overrides(draw):
    n = draw(st.integers(min_value=1, max_value=3))
    paths = draw(st.lists(st.sampled_from(PATHS + list(UNKNOWN)), min_size=n, max_size=n, unique=True))
    out = {}
    for p in paths:
        bad = p in UNKNOWN or draw(st.sampled_from([False, False, False, False, False, True]))  # garbage: ~1 in 6
        out[p] = draw(garbage if bad else plausible(p))
    return out


def _nest(flat: dict) -> dict:
    out: dict = {}
    for path, v in flat.items():
        node = out
        keys = path.split(".")
        for k in keys[:-1]:
            node = node.setdefault(k, {})
        node[keys[-1]] = v
    return out


def _expected_paths(flat) -> list[str]:
    return [UNKNOWN.get(p, p) for p in flat]


def _check_one(flat, outcome: dict) -> None:
    from herringbone.config.run import as_run_config
    from herringbone.results.simulation import simulate
    from herringbone.systems.stepping import check_steps_per_period

    try:
        cfg = parse_config(_nest(flat))
    except ConfigError as e:
        outcome["parse"] += 1
        for problem in e.problems:
            if problem.startswith("... and"):
                continue
            assert any(p in problem for p in _expected_paths(flat)), (flat, problem)
        return
    assert isinstance(cfg, HerringboneConfig)
    outcome["parsed"] += 1
    try:
        model = as_run_config(cfg)
        model.spec()  # builds the train
    except ConfigError as e:
        outcome["model"] += 1
        for problem in e.problems:
            assert any(p in problem for p in PATHS), (flat, problem)
        return
    try:
        check_steps_per_period(model)
    except ConfigError as e:
        outcome["steps"] += 1
        assert f"integration.steps_per_period = {cfg.integration.steps_per_period}" in str(e), str(e)
        return
    outcome["ran"] += 1
    r = simulate(model, transient_periods=2, recorded_periods=2)  # SimulationDiverged here fails the test
    assert r.dataset.sizes["time"] > 0 and r.success


def test_any_configuration_is_rejected_with_its_field_path_or_runs():
    outcome = {"parse": 0, "parsed": 0, "model": 0, "steps": 0, "ran": 0}

    # derandomized: the same 80 examples every run (a random draw gave 7 invalid ones of 80 once, under the 10 %
    # this test asks for), so CI cannot fail by chance; the examples still span every field and bound
    @settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None,
              derandomize=True)
    @given(overrides())
    def run(flat):
        _check_one(flat, outcome)

    run()
    total = outcome["parse"] + outcome["parsed"]
    assert outcome["parsed"] > 0.5 * total, outcome  # most examples get past parsing
    assert outcome["ran"] > 0.25 * total, outcome
    assert outcome["parse"] > 0.1 * total, outcome  # and the invalid ones are exercised too


def test_every_section_is_fuzzed():
    sections = {p.split(".")[0] for p in PATHS}
    assert sections == {name for name in HerringboneConfig.model_fields if name != "name"}
    assert any(p.startswith("integration.") for p in PATHS)
