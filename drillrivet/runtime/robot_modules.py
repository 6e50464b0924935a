"""Find and load a six-axis robot's generated closed-form module (numpy only): a committed one
for a shipped robot's structure (``drillrivet.generated.robot_index``), else the cache directory
of :mod:`drillrivet.runtime.modules` (``$DRILLRIVET_CACHE`` or the platform's user cache),
keyed by the structure of the robot's canonical form.

Verified before import exactly as a machine's module (the functions of
:mod:`drillrivet.runtime.modules`): the hash header (sha256 of the rest, generator version
ROBOT_CODEGEN_VERSION), a committed module's hash in ``robot_index.SHA256``, the cache
directory's owner and mode, the cached file opened once without following a link, its
statements checked by ``check_source`` (robot profile) before it is compiled.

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

import re
from pathlib import Path
from types import ModuleType

import numpy as np

from drillrivet.foundation.errors import CacheIntegrityError, NotDerivedError
from drillrivet.runtime import modules as _modules
from drillrivet.runtime.modules import cache_dir

__all__ = ["find_robot_module", "robot_parameters", "robot_module_name", "robot_cache_file",
           "ROBOT_CODEGEN_VERSION"]

#: the interface version of generated robot modules (drillrivet.symbolic.families.codegen6r)
ROBOT_CODEGEN_VERSION = 2

#: verified cached modules (the runtime's own table: one place to drop a healed one)
_LOADED = _modules._LOADED
_VERIFY = {"version": ROBOT_CODEGEN_VERSION, "kind": "robot"}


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
    """The generated module of the robot's structure, verified before it is imported;
    :class:`NotDerivedError` if none yet, :class:`CacheIntegrityError` (a NotDerivedError:
    derive again) if a cached one fails the check, :class:`CacheSecurityError` if the cache
    directory is unsafe."""
    from drillrivet.generated.robot_index import ROBOT_MODULES, SHA256

    canon = robot.canonical()
    key = canon.structure_key()
    if key in ROBOT_MODULES:        # the robot's own module, else one of its structure
        entries = ROBOT_MODULES[key]
        mod_name = next((m for m, name, _ in entries if name == robot.name), entries[0][0])
        mod = _modules._shipped(mod_name, SHA256, **_VERIFY)
    else:
        path = robot_cache_file(robot)
        mod = _LOADED.get(path)
        if mod is None:
            text = _modules.read_cached(path, **_VERIFY)
            if text is None:
                raise NotDerivedError(f"no generated module for robot {robot.name!r} (structure {key}) yet: "
                                      f"run `drillrivet derive {robot.source or 'ROBOT.yaml'}`")
            mod = _modules.load_verified(text, path)
    if mod.STRUCTURE != canon.structure() or getattr(mod, "CODEGEN_VERSION", None) != ROBOT_CODEGEN_VERSION:
        raise CacheIntegrityError(mod.__name__, "derived for another structure or generator version; "
                                  f"derive {robot.name!r} again")
    return mod


def _np():       # keep numpy imported for the doctest namespace
    return np
