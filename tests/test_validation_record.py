"""The validation page's record (tests/_validation.py): it records each check's tolerance and measured deviation
as computed by hand here, and changes no test's outcome."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

SAMPLE = '''
"""Sample module: the source line."""
import numpy as np
import pytest
from numpy.testing import assert_allclose


def test_close():
    """Hand value: 1 + 1e-9 against 1."""
    assert_allclose([1.0 + 1e-9, 2.0], [1.0, 2.0], rtol=1e-8)


def test_approx():
    assert 0.5 + 2e-7 == pytest.approx(0.5, rel=1e-6)
    assert [1.0, 3.0] == pytest.approx([1.0, 3.0])
'''

SAMPLE_B = '''
import numpy as np
import pytest


def test_fails():
    np.testing.assert_allclose(1.1, 1.0, rtol=1e-3)


def test_approx_fails():
    assert 2.0 == pytest.approx(1.0)
'''


@pytest.mark.parametrize("workers", [[], ["-n", "2", "--dist", "loadfile"]], ids=["one process", "two xdist workers"])
def test_the_record_holds_tolerances_deviations_sources_and_outcomes(pytester, monkeypatch, workers):
    """The same record whether the tests run in this process or in pytest-xdist workers (``make test`` runs two)."""
    out = pytester.path / "checks.json"
    monkeypatch.setenv("HERRINGBONE_VALIDATION", str(out))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(ROOT), str(ROOT / "src"), os.environ.get("PYTHONPATH", "")]))
    pytester.makepyfile(test_sample=SAMPLE, test_sample_b=SAMPLE_B)  # two files: two workers
    result = pytester.runpytest_subprocess("-p", "tests._validation", "-q", "-p", "no:cacheprovider", *workers)
    result.assert_outcomes(passed=2, failed=2)  # the recorders change no outcome
    data = json.loads(out.read_text())
    tests = {t["name"]: t for t in data["tests"]}
    close = tests["test_close"]
    assert close["outcome"] == "passed" and close["doc"] == "Hand value: 1 + 1e-9 against 1."
    assert close["module_doc"] == "Sample module: the source line."
    (c,) = close["checks"]
    assert c["kind"] == "assert_allclose" and c["rtol"] == 1e-8 and c["atol"] == 0.0 and c["ok"] is True
    assert abs(c["max_abs"] - 1e-9) < 1e-15 and abs(c["max_rel"] - 1e-9) < 1e-15 and c["n"] == 2
    a1, a2 = tests["test_approx"]["checks"]
    assert a1["rel"] == 1e-6 and a1["ok"] is True and abs(a1["measured"] - (0.5 + 2e-7)) < 1e-15
    assert abs(a1["max_rel"] - 4e-7) < 1e-12
    assert a2["rel"] is None and a2["n"] == 2 and a2["max_abs"] == 0.0
    fail = tests["test_fails"]
    assert fail["outcome"] == "failed" and fail["checks"][0]["ok"] is False
    assert abs(fail["checks"][0]["max_rel"] - 0.1) < 1e-12
    assert tests["test_approx_fails"]["outcome"] == "failed" and tests["test_approx_fails"]["checks"][0]["ok"] is False
    assert "assert_allclose([1.0 + 1e-9, 2.0], [1.0, 2.0], rtol=1e-8)" in close["asserts"]
    assert data["run"]["exit_status"] == 1
