"""Typed errors of drillrivet.

Every error a user can provoke with bad input is a subclass of :class:`DrillrivetError`,
and its message names the cause: the field of a file, the axis and its limit, the line of a
batch file. The CLI turns any of them into a one-line message and a nonzero exit code.
"""

from __future__ import annotations


class DrillrivetError(Exception):
    """Base class of every error drillrivet raises on bad input."""


class DescriptionError(DrillrivetError, ValueError):
    """A machine or rig description is malformed; ``field`` names the offending entry."""

    def __init__(self, field: str, message: str, source: str | None = None):
        self.field = field
        self.source = source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}field '{field}': {message}")


class InvalidTargetError(DrillrivetError, ValueError):
    """A rivet point or normal is not usable (not finite, zero, or not of unit length)."""


class SingularNormalError(InvalidTargetError):
    """The normal is parallel to the B axis, so B is undetermined (A2 = ±90°)."""


class JointLimitError(DrillrivetError):
    """No branch of the inverse solution keeps every axis within its limits.

    ``axis``, ``value`` and ``limits`` describe the first violated limit of the principal
    branch (mm or degrees); ``branches`` holds every branch with its reasons.
    """

    def __init__(self, axis: str, value: float, limits: tuple[float, float], unit: str,
                 branches=None, index: int | None = None):
        self.axis, self.value, self.limits, self.unit = axis, value, limits, unit
        self.branches = branches or []
        self.index = index
        where = f"target {index}: " if index is not None else ""
        others = ""
        if len(self.branches) > 1:
            others = "; other branches: " + "; ".join(
                f"branch {b.branch}: {', '.join(b.reasons)}" for b in self.branches[1:] if b.reasons)
        super().__init__(
            f"{where}no feasible branch: axis {axis} = {value:.6g} {unit} is outside its limits "
            f"[{limits[0]:g}, {limits[1]:g}] {unit}{others}")


class InputFileError(DrillrivetError):
    """A CSV, JSON or YAML input file is malformed; ``line`` is 1-based where known."""

    def __init__(self, path: str, message: str, line: int | None = None):
        self.path, self.line = path, line
        where = f"{path}, line {line}" if line is not None else path
        super().__init__(f"{where}: {message}")


class NotIdentifiableError(DrillrivetError):
    """A calibration design cannot determine the beam parameters (names what it lacks)."""
