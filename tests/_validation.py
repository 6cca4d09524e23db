"""Record every check of a test run for the documentation's validation page (issue 12).

Enabled by the environment variable ``HERRINGBONE_VALIDATION`` (a JSON file to write; ``make test`` sets it to
``out/validation/checks.json``). While a test runs, every ``numpy.testing.assert_allclose`` and every
comparison with ``pytest.approx`` is recorded with its tolerance and the deviation measured (largest absolute
and relative difference, and the values themselves for a scalar); each test also contributes its docstring (the
independent source it states), the assertion lines of its source code, and its outcome. The docs build renders
the file (docs/_ext/validation_page.py); nothing here changes what a test asserts: the recorders call the
original functions with the original arguments and return or raise what they do.
"""

from __future__ import annotations

import datetime as _dt
import functools
import inspect
import json
import os
import platform
import re
import subprocess
import textwrap
from pathlib import Path

import numpy as np

ENV = "HERRINGBONE_VALIDATION"
_state: dict = {"node": None, "checks": {}, "tests": {}, "start": None}


def enabled() -> bool:
    return bool(os.environ.get(ENV))


def _finite_max(x: np.ndarray) -> float | None:
    x = x[np.isfinite(x)]
    return float(x.max()) if x.size else None


def _deviation(actual, desired) -> dict:
    """Largest absolute and relative difference of two array-likes (relative where the desired value is not 0)."""
    try:
        a, d = np.asarray(actual), np.asarray(desired)
        kind = complex if np.iscomplexobj(a) or np.iscomplexobj(d) else float
        a, d = np.broadcast_arrays(a.astype(kind), d.astype(kind))
    except (TypeError, ValueError):
        return {}
    diff = np.abs(a - d)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(d != 0, diff / np.abs(d), np.nan)
    out = {"n": int(a.size), "max_abs": _finite_max(diff), "max_rel": _finite_max(rel)}
    if a.size == 1 and kind is float:
        out["measured"], out["expected"] = float(a.reshape(-1)[0]), float(d.reshape(-1)[0])
    return out


def _record(check: dict) -> None:
    node = _state["node"]
    if node is not None:
        _state["checks"].setdefault(node, []).append(check)


def _wrap_allclose(orig):
    sig = inspect.signature(orig)

    @functools.wraps(orig)
    def assert_allclose(*args, **kwargs):
        __tracebackhide__ = True
        bound = sig.bind(*args, **kwargs)
        bound.apply_defaults()
        a = bound.arguments
        check = {"kind": "assert_allclose", "rtol": float(a["rtol"]), "atol": float(a["atol"]),
                 **_deviation(a["actual"], a["desired"])}
        try:
            orig(*args, **kwargs)
        except AssertionError:
            check["ok"] = False
            raise
        else:
            check["ok"] = True
        finally:
            _record(check)

    return assert_allclose


class _RecordedApprox:
    """``pytest.approx(expected)`` that records each comparison; it compares, prints and defers to numpy as the
    object it wraps does."""

    __array_ufunc__ = None
    __array_priority__ = 100
    __hash__ = None  # type: ignore[assignment]

    def __init__(self, inner, expected):
        self._inner = inner
        self._expected = expected

    def __eq__(self, actual):
        ok = self._inner == actual
        inner = self._inner
        check = {"kind": "approx", "rel": None if inner.rel is None else float(inner.rel),
                 "abs": None if inner.abs is None else float(inner.abs), "ok": bool(ok)}
        if not isinstance(self._expected, dict):
            check.update(_deviation(actual, self._expected))
        _record(check)
        return ok

    def __ne__(self, actual):
        return not self.__eq__(actual)

    def __repr__(self):
        return repr(self._inner)

    def __getattr__(self, name):
        return getattr(self._inner, name)


def _wrap_approx(orig):
    @functools.wraps(orig)
    def approx(expected, *args, **kwargs):
        return _RecordedApprox(orig(expected, *args, **kwargs), expected)

    return approx


def install() -> None:
    """Replace numpy.testing.assert_allclose and pytest.approx by the recorders (before test modules import)."""
    import numpy.testing
    import pytest

    if not getattr(numpy.testing.assert_allclose, "_herringbone_recorder", False):
        numpy.testing.assert_allclose = _wrap_allclose(numpy.testing.assert_allclose)
        numpy.testing.assert_allclose._herringbone_recorder = True
    if not getattr(pytest.approx, "_herringbone_recorder", False):
        pytest.approx = _wrap_approx(pytest.approx)
        pytest.approx._herringbone_recorder = True
    _state["start"] = _dt.datetime.now(_dt.timezone.utc)


_ASSERT = re.compile(r"^\s*(assert\b|np\.testing\.assert_|numpy\.testing\.assert_|assert_allclose\(|"
                     r"with pytest\.raises)")


def _assert_lines(fn) -> list[str]:
    try:
        src = textwrap.dedent(inspect.getsource(fn))
    except (OSError, TypeError):
        return []
    return [line.strip() for line in src.splitlines() if _ASSERT.match(line)][:12]


def _comments(fn) -> str:
    """The comment lines of a test's source (where a test without a docstring states its source)."""
    try:
        src = inspect.getsource(fn)
    except (OSError, TypeError):
        return ""
    found = [m.group(1).strip() for m in re.finditer(r"#\s?(.*)$", src, re.M) if "noqa" not in m.group(1)]
    return " ".join(found[:6])


def _doc(obj) -> str:
    return inspect.cleandoc(obj.__doc__) if getattr(obj, "__doc__", None) else ""


_KEY = "herringbone_validation"


def start_test(item) -> None:
    _state["node"] = item.nodeid
    fn = getattr(item, "function", None)
    module = getattr(item, "module", None)
    _state["info"] = {
        "module": module.__name__ if module else "", "module_doc": _doc(module).split("\n\n")[0] if module else "",
        "name": item.name, "doc": (_doc(fn) or _comments(fn)) if fn else "", "asserts": _assert_lines(fn) if fn else [],
        "markers": sorted({m.name for m in item.iter_markers()} - {"parametrize", "usefixtures", "filterwarnings"}),
    }


def end_test(item) -> None:
    """Hand the test's description and checks to its call report (``user_properties`` travel from a pytest-xdist
    worker to the controlling process, which writes the record)."""
    node, _state["node"] = _state["node"], None
    if node is not None:
        item.user_properties.append((_KEY, {"info": _state.pop("info", {}), "checks": _state["checks"].pop(node, [])}))


def record_report(rep) -> None:
    """Keep the outcome of each test: failed if any phase failed, skipped if skipped, else passed."""
    test = _state["tests"].setdefault(rep.nodeid, {"name": rep.nodeid.split("::")[-1], "doc": "", "asserts": []})
    for key, value in getattr(rep, "user_properties", ()):
        if key == _KEY and rep.when == "call":
            test.update(value["info"])
            _state["checks"].setdefault(rep.nodeid, []).extend(value["checks"])
    previous = test.get("outcome")
    if rep.failed:
        test["outcome"] = "failed"
    elif rep.skipped and previous != "failed":
        test["outcome"] = "skipped"
    elif rep.when == "call" and previous is None:
        test["outcome"] = "passed"
    if rep.when == "call":
        test["seconds"] = round(rep.duration, 3)


def _git_commit(root: Path) -> str | None:
    try:
        out = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def write(root: Path, exitstatus: int) -> Path:
    """Write the recorded run to the file named by ``HERRINGBONE_VALIDATION`` (atomically) and return its path."""
    import herringbone

    path = Path(os.environ[ENV])
    if not path.is_absolute():
        path = root / path
    tests = []
    for node, t in _state["tests"].items():
        tests.append({"id": node, **t, "checks": _state["checks"].get(node, [])})
    end = _dt.datetime.now(_dt.timezone.utc)
    run = {"date": end.isoformat(timespec="seconds"), "seconds": round((end - _state["start"]).total_seconds(), 1),
           "exit_status": int(exitstatus), "herringbone": herringbone.__version__, "commit": _git_commit(root),
           "python": platform.python_version(), "numpy": np.__version__, "machine": platform.machine(),
           "processor": platform.processor() or platform.machine(), "cpus": os.cpu_count()}
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps({"run": run, "tests": tests}, indent=0, allow_nan=False, default=str), encoding="utf-8")
    os.replace(tmp, path)
    return path


# ------------------------------------------------------------------ the pytest hooks
import pytest  # noqa: E402


def pytest_configure(config):
    if enabled():
        install()  # before the test modules import numpy.testing.assert_allclose / pytest.approx


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_call(item):
    if enabled():
        start_test(item)
    try:
        yield
    finally:
        if enabled():
            end_test(item)


def pytest_runtest_logreport(report):
    if enabled():
        record_report(report)


def pytest_sessionfinish(session, exitstatus):
    worker = hasattr(session.config, "workerinput")  # a pytest-xdist worker: the controlling process writes
    if enabled() and not worker and _state["start"] is not None:
        path = write(Path(str(session.config.rootpath)), exitstatus)
        reporter = session.config.pluginmanager.get_plugin("terminalreporter")
        if reporter is not None:
            reporter.write_line(f"validation record: {path}")
