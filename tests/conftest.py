import numpy as np
import pytest

from drillrivet.models.machine import load_example, load_machine


@pytest.fixture(scope="session")
def machine():
    return load_machine()


@pytest.fixture(scope="session")
def example():
    return load_example()


@pytest.fixture(scope="session")
def wide_machine(machine):
    """Wide rotary (and linear) limits: both branches of A2 are feasible in the workspace."""
    from drillrivet.workspace import wide_limits
    return wide_limits(machine)


@pytest.fixture
def rng():
    return np.random.default_rng(20261212)
