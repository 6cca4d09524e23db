"""Shared fixtures: the built-in paper configuration and small variants."""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")

if os.environ.get("PYTEST_XDIST_WORKER"):
    # a pytest-xdist worker gets COLUMNS=80 from xdist; the tests expect the console of a plain run (off a terminal:
    # 120 columns unless the test sets COLUMNS itself, herringbone.console)
    os.environ.pop("COLUMNS", None)

import pytest

from herringbone.config import load_config, with_values


@pytest.fixture(scope="session")
def paper_config():
    return load_config("paper")


def variant(**overrides):
    """The paper configuration with dotted-path overrides, e.g. variant(**{"mesh.damping_ratio": 0.1})."""
    return with_values(load_config("paper"), overrides)



# the validation page's record of checks (tests/_validation.py; on when HERRINGBONE_VALIDATION names a file)
pytest_plugins = ["pytester", "tests._validation"]
