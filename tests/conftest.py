import sys
from pathlib import Path

import numpy as np
import pytest

# test files import helpers of other test folders by basename (unique across folders), e.g.
# ``from test_surface_edges import _sphere_L``: every folder is importable whichever files a
# run selects (a single file, ``-k``, an xdist worker), not only after pytest collected it
for _folder in sorted(p for p in Path(__file__).parent.iterdir() if p.is_dir() and any(p.glob("test_*.py"))):
    if str(_folder) not in sys.path:
        sys.path.append(str(_folder))

from drillrivet.models.machine import load_example, load_machine


@pytest.fixture(scope="session", autouse=True)
def _generated_cache(tmp_path_factory):
    """Modules derived during the tests go to a fresh cache, not the user's."""
    import os
    old = os.environ.get("DRILLRIVET_CACHE")
    os.environ["DRILLRIVET_CACHE"] = str(tmp_path_factory.mktemp("drillrivet-cache"))
    yield
    if old is None:
        os.environ.pop("DRILLRIVET_CACHE", None)
    else:
        os.environ["DRILLRIVET_CACHE"] = old


@pytest.fixture(scope="session")
def machine():
    return load_machine()


@pytest.fixture(scope="session")
def example():
    return load_example()


@pytest.fixture(scope="session")
def wide_machine(machine):
    """Wide rotary (and linear) limits: both branches of A2 are feasible in the workspace."""
    from drillrivet.application.workspace import wide_limits
    return wide_limits(machine)


@pytest.fixture
def rng():
    return np.random.default_rng(20261212)


#: markers by test file (registered in pyproject.toml): ``pytest -m "not slow"`` is the fast
#: loop; a file's own ``pytestmark`` may add more. One table, so a new slow file is one line.
_DRAKE = ("test_drake_ik", "test_crosscheck", "test_plant", "test_urdf_drake", "test_table2", "test_view", "test_view_robot",
          "test_calibration", "test_calibration_points", "test_cli_calibration", "test_calibrate_edges",
          "test_design")
_NOTEBOOK = ("test_notebooks", "test_report_command", "test_robot_gallery")
_SLOW = _DRAKE + _NOTEBOOK + ("test_docs", "test_wheel_install", "test_derivation", "test_readme",
                              "test_layers", "test_benchmarks", "test_lazy_imports", "test_check",
                              "test_check_errata", "test_machines", "test_doctests", "test_normal",
                              "test_docnumbers", "test_static_api")
#: single slow tests of otherwise fast files (file stem, test name without parameters)
_SLOW_TESTS = {("test_subproblems", "test_sp1_least_squares_random_instances"),
               ("test_subproblems", "test_sp2_least_squares_random_instances"),
               ("test_adjust", "test_noisy_readings_within_the_stated_uncertainty")}
FILE_MARKERS = {}
for _names, _marker in ((_SLOW, "slow"), (_DRAKE, "drake"), (_NOTEBOOK, "notebook")):
    for _n in _names:
        FILE_MARKERS.setdefault(_n, set()).add(_marker)


def pytest_collection_modifyitems(config, items):
    for item in items:
        stem = item.path.stem
        markers = set(FILE_MARKERS.get(stem, ()))
        if (stem, item.name.split("[")[0]) in _SLOW_TESTS:
            markers.add("slow")
        if stem.startswith("test_fuzz_"):
            markers.add("fuzz")
        if stem.startswith("test_hostile_"):
            markers.add("hostile")
        for name in sorted(markers):
            item.add_marker(name)
