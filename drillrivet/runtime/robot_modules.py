"""Find and load a six-axis robot's generated closed-form module (numpy only): a committed one
for a shipped robot's structure (``drillrivet.generated.robot_index``), else the cache directory
of :mod:`drillrivet.runtime.modules` (``$DRILLRIVET_CACHE`` or the platform's user cache),
keyed by the structure of the robot's canonical form.

Example
-------
>>> from drillrivet.models.robot import load_robot
>>> r = load_robot("irb6640")
>>> mod = find_robot_module(r)
>>> mod.FAMILY, len(mod.BRANCHES)
('spherical_two_parallel', 8)
>>> Q, LS, SING = mod.inverse_all(robot_parameters(r), np.eye(3), [1662.5, 0, 2055])
>>> Q.shape, bool(LS.any())
((8, 6), False)
"""

from __future__ import annotations

import importlib
import importlib.util
import re
from pathlib import Path
from types import ModuleType

import numpy as np

from drillrivet.errors import NotDerivedError
from drillrivet.runtime.modules import cache_dir

__all__ = ["find_robot_module", "robot_parameters", "robot_module_name", "robot_cache_file",
           "ROBOT_CODEGEN_VERSION"]

#: the interface version of generated robot modules (drillrivet.symbolic.families.codegen6r)
ROBOT_CODEGEN_VERSION = 1

_LOADED: dict[Path, ModuleType] = {}


def robot_module_name(robot) -> str:
    """A module name for a robot: its name with non-identifier characters as '_'."""
    name = re.sub(r"\W", "_", robot.name).strip("_").lower() or "robot"
    return name if not name[0].isdigit() else f"r_{name}"


def robot_cache_file(robot) -> Path:
    key = robot.canonical().structure_key()
    return cache_dir() / f"robot_{robot_module_name(robot)}_{key}_v{ROBOT_CODEGEN_VERSION}.py"


def robot_parameters(robot) -> dict[str, float]:
    """The geometry mapping a robot's module reads (its canonical form's parameters)."""
    return robot.canonical().flat_parameters()


def find_robot_module(robot) -> ModuleType:
    """The generated module of the robot's structure; :class:`NotDerivedError` if none yet."""
    from drillrivet.generated.robot_index import ROBOT_MODULES

    canon = robot.canonical()
    key = canon.structure_key()
    if key in ROBOT_MODULES:        # the robot's own module, else one of its structure
        entries = ROBOT_MODULES[key]
        mod_name = next((m for m, name, _ in entries if name == robot.name), entries[0][0])
        mod = importlib.import_module(f"drillrivet.generated.{mod_name}")
    else:
        path = robot_cache_file(robot)
        if not path.exists():
            raise NotDerivedError(f"no generated module for robot {robot.name!r} (structure {key}) yet: "
                                  f"run `drillrivet derive {robot.source or 'ROBOT.yaml'}`")
        mod = _LOADED.get(path)
        if mod is None:
            spec = importlib.util.spec_from_file_location(f"drillrivet_generated_{path.stem}", path)
            mod = importlib.util.module_from_spec(spec)
            try:
                spec.loader.exec_module(mod)
            except Exception as exc:     # a damaged cache file: derive again
                raise NotDerivedError(f"cached module {path} does not load ({exc}); derive again") from None
            _LOADED[path] = mod
    if mod.STRUCTURE != canon.structure() or getattr(mod, "CODEGEN_VERSION", None) != ROBOT_CODEGEN_VERSION:
        raise NotDerivedError(f"the generated module {mod.__name__} was derived for another structure "
                              f"or generator version; derive {robot.name!r} again")
    return mod


def _np():       # keep numpy imported for the doctest namespace
    return np
