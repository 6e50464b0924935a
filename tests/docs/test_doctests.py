"""The docstring examples (input and output) are tests too: every module of the package.

Modules are discovered (not listed), so a new module's examples run without anyone
remembering to add it; ``__main__`` modules are skipped (importing them runs them).
"""

import doctest
import importlib
import pkgutil

import pytest

import drillrivet


#: subpackages that live in root folders (package-dir mapping): an editable install does not
#: show them as folders of drillrivet/, so they are walked from their own __path__
MAPPED = ("models", "symbolic", "optimization", "calibration")
#: the notebooks are package data that happen to be .py files: importing one runs it
SKIP = ("drillrivet.notebooks",)


def _modules():
    names = {"drillrivet"}
    roots = [("drillrivet", drillrivet.__path__)]
    roots += [(f"drillrivet.{m}", importlib.import_module(f"drillrivet.{m}").__path__) for m in MAPPED]
    for prefix, path in roots:
        names.add(prefix)
        for info in pkgutil.walk_packages(path, prefix + "."):
            if info.name.rsplit(".", 1)[-1] != "__main__" and not info.name.startswith(SKIP):
                names.add(info.name)
    return sorted(names)


def _has_examples(name: str) -> bool:
    """Whether the module's source holds a ``>>>`` line (read, not imported)."""
    import importlib.util

    spec = importlib.util.find_spec(name)
    origin = getattr(spec, "origin", None)
    if not origin or not origin.endswith(".py"):
        return False
    with open(origin, encoding="utf-8") as fh:
        return any(line.lstrip().startswith(">>>") for line in fh)


MODULES = _modules()
#: only the modules that have examples are test cases (a module without any would pass vacuously)
WITH_EXAMPLES = [m for m in MODULES if _has_examples(m)]
#: modules whose examples must exist (a module losing all its examples is a regression)
MUST_HAVE_EXAMPLES = [
    "drillrivet.calibration.planes", "drillrivet.calibration.normal",
    "drillrivet.runtime.solve", "drillrivet.application.adjust", "drillrivet.reports.tables", "drillrivet.models.fields",
    "drillrivet.runtime.fk", "drillrivet.io.files", "drillrivet.application.workspace",
    "drillrivet.models.machine", "drillrivet.models.machine_core", "drillrivet.models.machine_parts",
    "drillrivet.models.machine_values", "drillrivet.models.machine_serial", "drillrivet.symbolic.screw", "drillrivet.symbolic.subproblems",
    "drillrivet.foundation.units", "drillrivet.foundation.rotations", "drillrivet.runtime.modules", "drillrivet.runtime.reasons",
    "drillrivet.runtime.branches", "drillrivet.application.api", "drillrivet.models.urdf", "drillrivet.foundation.subproblems",
    "drillrivet.symbolic.chains", "drillrivet.runtime.batch", "drillrivet.io.batch", "drillrivet.io.batch_blocks",
    "drillrivet.io.batch_writer", "drillrivet.symbolic.fused", "drillrivet.runtime.batch_result",
    "drillrivet.io.strict", "drillrivet.io.validate", "drillrivet.foundation.errors", "drillrivet.cli.commands.options",
    "drillrivet.calibration.frames", "drillrivet.cli.commands.report",
    "drillrivet.io.strict_yaml", "drillrivet.calibration.surface", "drillrivet.calibration.surface_fit",
    "drillrivet.calibration.calibrate", "drillrivet.optimization.table2_bounds", "drillrivet.reports.document",
    "drillrivet.symbolic.derive_algebra", "drillrivet.symbolic.derive_measured",
    "drillrivet.symbolic.codegen_write", "drillrivet.symbolic.families.codegen6r_one",
    "drillrivet.symbolic.families.sixr_steps"]


def test_discovery_reaches_every_subpackage():
    for sub in ("foundation", "io", "models", "runtime", "symbolic", "optimization", "calibration",
                "application", "cli.commands", "reports", "docs"):
        assert any(m.startswith(f"drillrivet.{sub}.") for m in MODULES), sub


def test_the_modules_that_must_have_examples_have_them():
    assert set(MUST_HAVE_EXAMPLES) <= set(WITH_EXAMPLES), set(MUST_HAVE_EXAMPLES) - set(WITH_EXAMPLES)
    assert set(MUST_HAVE_EXAMPLES) <= set(MODULES)


@pytest.mark.parametrize("name", WITH_EXAMPLES)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.failed == 0
    assert result.attempted > 0, f"{name}: its '>>>' lines are not in docstrings doctest finds"
