"""drillrivet: posture IK and rangefinder calibration for gantry drilling-riveting machines and six-axis drilling robots.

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
    drillrivet.solve_drilling_panel(points, axes, machine="irb6640") # a panel: roll and branch per hole, continuous

``machine``: a Machine, a description file, a shipped machine's name ('xyzac', ...) or None
(seed 000's gantry). Units: mm and degrees at the API's edges (``Solution.axes``), mm and
radians inside (``Solution.q``, the internal joint vector). Every error is a
`DrillrivetError` of one of three families: `InputError`, `KinematicsError`,
`CalibrationError`.

Subpackages (one folder per layer; a module's layer is its folder)
------------------------------------------------------------------
- `drillrivet.foundation`: errors, units, rotations, float subproblems, display helpers;
- `drillrivet.io`: every file format and the one strict reader (`io.strict`), the one atomic
  writer (`io.files`), batch files (`io.batch`), validation (`io.validate`);
- `drillrivet.models`: machine (YAML, URDF), robot and rig descriptions, loaded and validated;
- `drillrivet.runtime`: the numpy runtime (solve, batches, branches, forward kinematics);
- `drillrivet.generated`: the generated closed forms of the shipped machines and robots;
- `drillrivet.symbolic`: the sympy derivation families, their proof, code generation, formula checks;
- `drillrivet.calibration`: rangefinder calibration and normal measurement (seed 001, Drake);
- `drillrivet.optimization`: the Drake side: plant, numerical IK, cross-check, 3-D view;
- `drillrivet.application`: the public API, posture adjustment, the cross-check, workspaces;
- `drillrivet.cli`: the `drillrivet` command line (`cli.main`) and its subcommands (`cli.commands`);
- `drillrivet.reports`: tables and provenance, report building, notebook templating, figures;
- `drillrivet.docs`: the documentation site and the computed numbers of the Markdown docs.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING

__version__ = "0.1.0"

#: public name -> the module that defines it (every one is also imported under TYPE_CHECKING
#: below, for static tools; tests/application/test_public_api.py keeps the two in sync)
_LAZY = {
    "solve": "drillrivet.application.api",
    "solve_batch": "drillrivet.application.api",
    "solve_columns": "drillrivet.application.api",
    "forward": "drillrivet.application.api",
    "derive_machine": "drillrivet.application.api",
    "Solution": "drillrivet.application.api",
    "BatchSolution": "drillrivet.application.api",
    "solve_pose": "drillrivet.application.api",
    "solve_pose_batch": "drillrivet.application.api",
    "solve_drilling": "drillrivet.application.api",
    "solve_drilling_panel": "drillrivet.application.api",
    "PoseSolution": "drillrivet.application.api",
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
    "CalibrationResult": "drillrivet.calibration.result",
    "points_in_head_frame": "drillrivet.calibration.frames",
    "adjust": "drillrivet.application.adjust",
    "Adjustment": "drillrivet.application.adjust",
    "simulate_readings": "drillrivet.application.adjust",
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
    from drillrivet.application.adjust import Adjustment as Adjustment
    from drillrivet.application.adjust import adjust as adjust
    from drillrivet.application.adjust import simulate_readings as simulate_readings
    from drillrivet.application.api import BatchSolution as BatchSolution
    from drillrivet.application.api import Solution as Solution
    from drillrivet.application.api import derive_machine as derive_machine
    from drillrivet.application.api import forward as forward
    from drillrivet.application.api import solve as solve
    from drillrivet.application.api import solve_batch as solve_batch
    from drillrivet.application.api import solve_columns as solve_columns
    from drillrivet.application.api import PoseSolution as PoseSolution
    from drillrivet.application.api import solve_drilling as solve_drilling
    from drillrivet.application.api import solve_drilling_panel as solve_drilling_panel
    from drillrivet.application.api import solve_pose as solve_pose
    from drillrivet.application.api import solve_pose_batch as solve_pose_batch
    from drillrivet.calibration.calibrate import CalibrationOptions as CalibrationOptions
    from drillrivet.calibration.result import CalibrationResult as CalibrationResult
    from drillrivet.calibration.calibrate import calibrate as calibrate
    from drillrivet.calibration.frames import points_in_head_frame as points_in_head_frame
    from drillrivet.calibration.normal_fit import NormalMeasurement as NormalMeasurement
    from drillrivet.calibration.normal import measure_normal as measure_normal
    from drillrivet.foundation.errors import ArgumentError as ArgumentError
    from drillrivet.foundation.errors import CalibrationError as CalibrationError
    from drillrivet.foundation.errors import ConvergenceError as ConvergenceError
    from drillrivet.foundation.errors import DegenerateFitError as DegenerateFitError
    from drillrivet.foundation.errors import DescriptionError as DescriptionError
    from drillrivet.foundation.errors import DesignNotIdentifiableError as DesignNotIdentifiableError
    from drillrivet.foundation.errors import DrillrivetError as DrillrivetError
    from drillrivet.foundation.errors import FaultyReadingError as FaultyReadingError
    from drillrivet.foundation.errors import FormulaError as FormulaError
    from drillrivet.foundation.errors import InputError as InputError
    from drillrivet.foundation.errors import InputFileError as InputFileError
    from drillrivet.foundation.errors import InvalidTargetError as InvalidTargetError
    from drillrivet.foundation.errors import JointLimitError as JointLimitError
    from drillrivet.foundation.errors import KinematicsError as KinematicsError
    from drillrivet.foundation.errors import MeasurementError as MeasurementError
    from drillrivet.foundation.errors import NormalizedWarning as NormalizedWarning
    from drillrivet.foundation.errors import NotDerivedError as NotDerivedError
    from drillrivet.foundation.errors import NotIdentifiableError as NotIdentifiableError
    from drillrivet.foundation.errors import OptionError as OptionError
    from drillrivet.foundation.errors import OutputFileError as OutputFileError
    from drillrivet.foundation.errors import PoorFitError as PoorFitError
    from drillrivet.foundation.errors import ReportError as ReportError
    from drillrivet.foundation.errors import SingularNormalError as SingularNormalError
    from drillrivet.foundation.errors import StructureError as StructureError
    from drillrivet.foundation.errors import SurfaceModelError as SurfaceModelError
    from drillrivet.foundation.errors import DerivationTimeoutError as DerivationTimeoutError
    from drillrivet.foundation.errors import NameRuleError as NameRuleError
    from drillrivet.foundation.errors import CacheIntegrityError as CacheIntegrityError
    from drillrivet.foundation.errors import CacheSecurityError as CacheSecurityError
    from drillrivet.foundation.errors import PrintedCheckError as PrintedCheckError
    from drillrivet.foundation.errors import DescriptionWarning as DescriptionWarning
    from drillrivet.foundation.errors import ResidualError as ResidualError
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
        return getattr(import_module("drillrivet.foundation.errors"), name)
    raise AttributeError(f"module 'drillrivet' has no attribute {name!r}")


def __dir__() -> list[str]:
    """The module's globals and the lazily imported API, so ``dir()`` and tab completion show it."""
    return sorted(set(globals()) | set(__all__))
