"""drillrivet: posture IK and rangefinder calibration for gantry drilling-riveting machines.

Public API (imported lazily, so that ``import drillrivet`` and ``drillrivet --help`` are fast)::

    drillrivet.solve(point, normal, machine=None, current=None)       # one target
    drillrivet.solve_batch(points, normals, machine=None, current=None, errors="raise")
    drillrivet.solve_batch(df)                     # DataFrame x, y, z, dx, dy, dz -> axes
    drillrivet.load_machine(path_or_name=None)                        # seed 000's machine
    drillrivet.forward(machine, q)                                    # numeric FK
    drillrivet.solve_pose(rotation, position, machine="irb6640")      # six-axis robot, every branch

``machine``: a Machine, a description file, a shipped machine's name ('xyzac', ...) or None
(seed 000's gantry). Units: mm and degrees at the API's edges (``Solution.axes``), mm and
radians inside (``Solution.q``, the internal joint vector).
"""

from __future__ import annotations

from importlib import import_module

__version__ = "0.1.0"

_LAZY = {
    "solve": "drillrivet.api",
    "solve_batch": "drillrivet.api",
    "Solution": "drillrivet.api",
    "BatchSolution": "drillrivet.api",
    "forward": "drillrivet.api",
    "solve_pose": "drillrivet.api",
    "solve_pose_batch": "drillrivet.api",
    "solve_drilling": "drillrivet.api",
    "PoseSolution": "drillrivet.api",
    "load_robot": "drillrivet.models.robot",
    "Robot": "drillrivet.models.robot",
    "load_machine": "drillrivet.models.machine",
    "load_example": "drillrivet.models.machine",
    "Machine": "drillrivet.models.machine",
    "AXES": "drillrivet.models.machine",
    "load_rig": "drillrivet.models.rig",
}
#: the typed errors, importable from the top level (``drillrivet.JointLimitError``)
_ERRORS = ("DrillrivetError", "DescriptionError", "InvalidTargetError", "SingularNormalError",
           "JointLimitError", "InputFileError", "OutputFileError", "OptionError", "ArgumentError",
           "MeasurementError", "ConvergenceError", "StructureError", "NotDerivedError")
_MODULES = ("errors", "io", "validate", "strict")

__all__ = sorted(_LAZY) + sorted(_ERRORS) + list(_MODULES)


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(import_module(_LAZY[name]), name)
    if name in _ERRORS:
        return getattr(import_module("drillrivet.errors"), name)
    if name in _MODULES:
        return import_module(f"drillrivet.{name}")
    raise AttributeError(f"module 'drillrivet' has no attribute {name!r}")


def __dir__() -> list[str]:
    """The module's globals and the lazily imported API, so ``dir()`` and tab completion show it."""
    return sorted(set(globals()) | set(__all__))
