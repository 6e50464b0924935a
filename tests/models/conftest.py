"""The description edge tests' machines (test_machine_edges.py, test_machine_parse_edges.py):
the shipped seed 000 gantry (opposed tool, supports, named points and lengths) and the XYZAC
table-table (none of those), loaded once per module."""

import pytest

from drillrivet.models.machine import load_machine


@pytest.fixture(scope="module")
def seed():
    return load_machine()


@pytest.fixture(scope="module")
def xyzac():
    return load_machine("xyzac")
