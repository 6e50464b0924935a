"""drillrivet: posture IK and rangefinder calibration for gantry drilling-riveting machines.

The public API is the names of ``drillrivet.__all__``, below. They load on first use, so
that the command line starts fast, and static tools (pdoc, pyright, an IDE) see them through
this file's ``TYPE_CHECKING`` imports:

    drillrivet.solve(point, normal, machine=None, current=None)      # one target
    drillrivet.solve_batch(points, normals, machine=None)            # N targets
    drillrivet.solve_batch(df)                # DataFrame x, y, z, dx, dy, dz
    drillrivet.forward(machine, q)                                   # numeric FK
    drillrivet.load_machine(path_or_name=None)                       # a machine
    drillrivet.load_rig(path=None)                                   # a rig
    drillrivet.measure_normal(rig, distances)                        # -> normal
    drillrivet.calibrate(datum, distances, nominal)                  # -> rig
    drillrivet.adjust(rig, distances, point, current, machine=None)  # -> axes
    drillrivet.solve_pose(rotation, position, machine="irb6640")     # six-axis robot, every branch
    drillrivet.solve_drilling(point, axis, machine="irb6640")        # the 5-D drilling task (roll chosen)

``machine``: a Machine, a description file, a shipped machine's name ('xyzac', ...) or None
(seed 000's gantry). Units: mm and degrees at the API's edges (``Solution.axes``), mm and
radians inside (``Solution.q``, the internal joint vector). Every error is a
`DrillrivetError` of one of three families: `InputError`, `KinematicsError`,
`CalibrationError`.

Subpackages and modules
-----------------------
- `drillrivet.models`: machine (YAML, URDF) and rig descriptions, loaded and validated;
- `drillrivet.runtime`: the numpy runtime (solve, batches, branches, forward kinematics);
- `drillrivet.generated`: the generated closed forms of the shipped machines;
- `drillrivet.symbolic`: the sympy derivation, its proof, code generation, formula checks;
- `drillrivet.calibration`: rangefinder calibration and normal measurement (seed 001, Drake);
- `drillrivet.optimization`: the Drake side: plant, numerical IK, cross-check, 3-D view;
- `drillrivet.commands`: the subcommands of the `drillrivet` command line (`drillrivet.cli`);
- reports: `drillrivet.reporting` (executes notebooks), `drillrivet.notebook` (templating),
  `drillrivet.reports` (tables, provenance), `drillrivet.figures` (matplotlib figures);
- foundation: `drillrivet.errors`, `drillrivet.io`, `drillrivet.strict`, `drillrivet.validate`,
  `drillrivet.units`, `drillrivet.rotations`, `drillrivet.subproblems`.
"""

from __future__ import annotations

import sys
import types
from importlib import import_module
from typing import TYPE_CHECKING

__version__ = "0.1.0"

#: public name -> the module that defines it (every one is also imported under TYPE_CHECKING
#: below, for static tools; tests/test_public_api.py keeps the two in sync)
_LAZY = {
    "solve": "drillrivet.api",
    "solve_batch": "drillrivet.api",
    "solve_columns": "drillrivet.api",
    "forward": "drillrivet.api",
    "derive_machine": "drillrivet.api",
    "Solution": "drillrivet.api",
    "BatchSolution": "drillrivet.api",
    "solve_pose": "drillrivet.api",
    "solve_pose_batch": "drillrivet.api",
    "solve_drilling": "drillrivet.api",
    "PoseSolution": "drillrivet.api",
    "load_robot": "drillrivet.models.robot",
    "Robot": "drillrivet.models.robot",
    "load_machine": "drillrivet.models.machine",
    "Machine": "drillrivet.models.machine",
    "load_rig": "drillrivet.models.rig",
    "Rig": "drillrivet.models.rig",
    "measure_normal": "drillrivet.calibration.normal",
    "NormalMeasurement": "drillrivet.calibration.normal_fit",
    "calibrate": "drillrivet.calibration.calibrate",
    "CalibrationOptions": "drillrivet.calibration.calibrate",
    "CalibrationResult": "drillrivet.calibration.calibrate",
    "points_in_head_frame": "drillrivet.calibration.frames",
    "adjust": "drillrivet.adjust",
    "Adjustment": "drillrivet.adjust",
    "simulate_readings": "drillrivet.adjust",
}
#: the typed errors (and the one warning), importable from the top level
_ERRORS = ("DrillrivetError", "InputError", "KinematicsError", "CalibrationError",
           "DescriptionError", "StructureError", "InvalidTargetError", "InputFileError", "OptionError",
           "ArgumentError", "FormulaError", "ReportError", "OutputFileError",
           "JointLimitError", "SingularNormalError", "NotDerivedError",
           "MeasurementError", "NotIdentifiableError", "DesignNotIdentifiableError", "DegenerateFitError",
           "ConvergenceError", "PoorFitError", "FaultyReadingError", "SurfaceModelError",
           "NormalizedWarning",
           "NameRuleError", "CacheIntegrityError", "CacheSecurityError", "PrintedCheckError", "DescriptionWarning", "ResidualError",
           "DerivationTimeoutError")

__all__ = list(_LAZY) + list(_ERRORS)

if TYPE_CHECKING:  # what pyright, pdoc and IDEs see; at run time the names load on first use
    from drillrivet.adjust import Adjustment as Adjustment
    from drillrivet.adjust import adjust as adjust
    from drillrivet.adjust import simulate_readings as simulate_readings
    from drillrivet.api import BatchSolution as BatchSolution
    from drillrivet.api import Solution as Solution
    from drillrivet.api import derive_machine as derive_machine
    from drillrivet.api import forward as forward
    from drillrivet.api import solve as solve
    from drillrivet.api import solve_batch as solve_batch
    from drillrivet.api import solve_columns as solve_columns
    from drillrivet.api import PoseSolution as PoseSolution
    from drillrivet.api import solve_drilling as solve_drilling
    from drillrivet.api import solve_pose as solve_pose
    from drillrivet.api import solve_pose_batch as solve_pose_batch
    from drillrivet.calibration.calibrate import CalibrationOptions as CalibrationOptions
    from drillrivet.calibration.calibrate import CalibrationResult as CalibrationResult
    from drillrivet.calibration.calibrate import calibrate as calibrate
    from drillrivet.calibration.frames import points_in_head_frame as points_in_head_frame
    from drillrivet.calibration.normal_fit import NormalMeasurement as NormalMeasurement
    from drillrivet.calibration.normal import measure_normal as measure_normal
    from drillrivet.errors import ArgumentError as ArgumentError
    from drillrivet.errors import CalibrationError as CalibrationError
    from drillrivet.errors import ConvergenceError as ConvergenceError
    from drillrivet.errors import DegenerateFitError as DegenerateFitError
    from drillrivet.errors import DescriptionError as DescriptionError
    from drillrivet.errors import DesignNotIdentifiableError as DesignNotIdentifiableError
    from drillrivet.errors import DrillrivetError as DrillrivetError
    from drillrivet.errors import FaultyReadingError as FaultyReadingError
    from drillrivet.errors import FormulaError as FormulaError
    from drillrivet.errors import InputError as InputError
    from drillrivet.errors import InputFileError as InputFileError
    from drillrivet.errors import InvalidTargetError as InvalidTargetError
    from drillrivet.errors import JointLimitError as JointLimitError
    from drillrivet.errors import KinematicsError as KinematicsError
    from drillrivet.errors import MeasurementError as MeasurementError
    from drillrivet.errors import NormalizedWarning as NormalizedWarning
    from drillrivet.errors import NotDerivedError as NotDerivedError
    from drillrivet.errors import NotIdentifiableError as NotIdentifiableError
    from drillrivet.errors import OptionError as OptionError
    from drillrivet.errors import OutputFileError as OutputFileError
    from drillrivet.errors import PoorFitError as PoorFitError
    from drillrivet.errors import ReportError as ReportError
    from drillrivet.errors import SingularNormalError as SingularNormalError
    from drillrivet.errors import StructureError as StructureError
    from drillrivet.errors import SurfaceModelError as SurfaceModelError
    from drillrivet.errors import DerivationTimeoutError as DerivationTimeoutError
    from drillrivet.errors import NameRuleError as NameRuleError
    from drillrivet.errors import CacheIntegrityError as CacheIntegrityError
    from drillrivet.errors import CacheSecurityError as CacheSecurityError
    from drillrivet.errors import PrintedCheckError as PrintedCheckError
    from drillrivet.errors import DescriptionWarning as DescriptionWarning
    from drillrivet.errors import ResidualError as ResidualError
    from drillrivet.models.machine import Machine as Machine
    from drillrivet.models.machine import load_machine as load_machine
    from drillrivet.models.robot import Robot as Robot
    from drillrivet.models.robot import load_robot as load_robot
    from drillrivet.models.rig import Rig as Rig
    from drillrivet.models.rig import load_rig as load_rig


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(import_module(_LAZY[name]), name)
    if name in _ERRORS:
        return getattr(import_module("drillrivet.errors"), name)
    raise AttributeError(f"module 'drillrivet' has no attribute {name!r}")


def __dir__() -> list[str]:
    """The module's globals and the lazily imported API, so ``dir()`` and tab completion show it."""
    return sorted(set(globals()) | set(__all__))


class _Package(types.ModuleType):
    """``drillrivet.adjust`` is the function, though a module of that name exists: importing
    the module ``drillrivet.adjust`` (``from drillrivet.adjust import ...``) records it on the
    package, which this property ignores (the module stays in ``sys.modules``)."""

    @property
    def adjust(self):
        return getattr(import_module("drillrivet.adjust"), "adjust")

    @adjust.setter
    def adjust(self, value) -> None:
        pass


sys.modules[__name__].__class__ = _Package
