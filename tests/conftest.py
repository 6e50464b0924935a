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
    big = 20000.0
    return machine.with_limits(
        A1=(-200, 200), A2=(-200, 200), B=(-200, 200),
        X=(-big, big), Y1=(-big, big), Y2=(-big, big), Z5=(-big, big), Z=(-big, big),
        Z1=(-big, big), Z2=(-big, big), Z3=(-big, big), Z4=(-big, big))


@pytest.fixture
def rng():
    return np.random.default_rng(20261212)
