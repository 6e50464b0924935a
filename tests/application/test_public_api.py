"""The curated public API: ``drillrivet.__all__`` holds every public callable and every error
class (no internal module, no seed fixture), static tools see each name (the ``TYPE_CHECKING``
imports of ``drillrivet/__init__.py`` agree with the lazy table), and the errors form three
families. The rendered signatures and docstrings are checked in tests/docs/test_docs.py."""

import ast
import importlib
import inspect
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

import drillrivet
import drillrivet.foundation.errors as errors

INIT = Path(drillrivet.__file__)


def _type_checking_imports() -> dict[str, str]:
    """name -> module of the ``from M import N as N`` lines under ``if TYPE_CHECKING:``."""
    tree = ast.parse(INIT.read_text())
    out: dict[str, str] = {}
    for node in tree.body:
        if isinstance(node, ast.If) and getattr(node.test, "id", None) == "TYPE_CHECKING":
            for imp in node.body:
                assert isinstance(imp, ast.ImportFrom), ast.dump(imp)
                for alias in imp.names:
                    assert alias.asname == alias.name, f"{alias.name} must be re-exported as itself"
                    out[alias.name] = imp.module
    return out


def test_the_static_imports_are_the_lazy_table():
    static = _type_checking_imports()
    runtime = {**drillrivet._LAZY, **{e: "drillrivet.foundation.errors" for e in drillrivet._ERRORS}}
    assert static == runtime
    assert sorted(static) == sorted(drillrivet.__all__)
    assert len(set(drillrivet.__all__)) == len(drillrivet.__all__)


@pytest.mark.parametrize("name", drillrivet.__all__)
def test_every_public_name_is_importable_documented_and_from_its_module(name):
    obj = getattr(drillrivet, name)
    assert not isinstance(obj, types.ModuleType), f"{name} is a module"
    assert callable(obj), name
    doc = inspect.getdoc(obj)
    assert doc and len(doc) > 20, f"{name} has no docstring"
    src = drillrivet._LAZY.get(name, "drillrivet.foundation.errors")
    assert getattr(importlib.import_module(src), name) is obj
    ns: dict = {}
    exec(f"from drillrivet import {name} as x", ns)
    assert ns["x"] is obj


def test_the_main_entry_points_are_at_the_top_level():
    want = {"solve", "solve_batch", "forward", "load_machine", "load_rig", "measure_normal",
            "calibrate", "adjust", "Machine", "Solution", "Rig", "CalibrationResult", "NormalMeasurement"}
    assert want <= set(drillrivet.__all__)
    internal = {"io", "strict", "validate", "errors", "AXES", "load_example"}
    assert not internal & set(drillrivet.__all__)
    # still importable from their own modules
    from drillrivet.io.files import write_atomic  # noqa: F401
    from drillrivet.models.machine import AXES, load_example  # noqa: F401
    from drillrivet.io.strict import load_json  # noqa: F401


def test_adjust_stays_the_function_after_its_module_is_imported():
    code = ("import drillrivet, drillrivet.application.adjust, sys\n"
            "from drillrivet.application.adjust import Adjustment\n"
            "print(callable(drillrivet.adjust), type(sys.modules['drillrivet.application.adjust']).__name__,"
            " drillrivet.adjust is sys.modules['drillrivet.application.adjust'].adjust)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.stdout.split() == ["True", "module", "True"], r.stderr


def test_every_error_class_is_public_and_in_one_family():
    classes = {n: c for n, c in vars(errors).items()
               if inspect.isclass(c) and issubclass(c, (errors.DrillrivetError, Warning))
               and c.__module__ == errors.__name__}
    assert set(classes) <= set(drillrivet.__all__), set(classes) - set(drillrivet.__all__)
    families = (errors.InputError, errors.KinematicsError, errors.CalibrationError)
    loose = {n for n, c in classes.items() if issubclass(c, errors.DrillrivetError)
             and not issubclass(c, families)}
    assert loose == {"DrillrivetError", "OutputFileError"}
    assert issubclass(errors.DesignNotIdentifiableError, errors.CalibrationError)
    assert issubclass(errors.StructureError, errors.InputError)
    assert issubclass(errors.JointLimitError, errors.KinematicsError)


def test_a_singular_target_with_a_limit_violated_is_a_joint_limit_error():
    """The same exception is caught by ``except JointLimitError`` and ``except InvalidTargetError``
    (its old base), keeps its index and names the free axis."""
    point = [-3009.117, 533.120, 522.966]
    with pytest.raises(errors.JointLimitError) as e:
        drillrivet.solve(point, [0, 1, 0])
    assert type(e.value) is errors.SingularNormalError
    assert isinstance(e.value, errors.InvalidTargetError) and isinstance(e.value, ValueError)
    assert "parallel to the B axis" in str(e.value)
    with pytest.raises(errors.JointLimitError) as e:
        drillrivet.solve_batch(np.tile(point, (3, 1)),
                               [[-0.0077771, -0.310949, 0.950395], [0, 1, 0], [0, 0, 1]])
    assert e.value.index == 1 and isinstance(e.value, errors.SingularNormalError)
    # a plain limit violation is no InvalidTargetError
    with pytest.raises(errors.JointLimitError) as e:
        drillrivet.solve(np.add(point, [0, 0, 5000]), [-0.0077771, -0.310949, 0.950395])
    assert not isinstance(e.value, errors.InvalidTargetError)


def test_families_catch_real_failures(tmp_path):
    bad = tmp_path / "m.yaml"
    bad.write_text("name: x\njoints: {}\n")
    with pytest.raises(errors.InputError):
        drillrivet.load_machine(bad)
    with pytest.raises(errors.CalibrationError):
        drillrivet.points_in_head_frame([[0, 0, 0]], [[0, 0, 0], [1, 0, 0]], [[0, 0, 0], [1, 0, 0]])
