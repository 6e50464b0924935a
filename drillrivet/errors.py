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


class StructureError(DescriptionError):
    """The machine's structure is outside what the derivation solves in closed form; the
    message names what it lacks or has too much of (e.g. "prismatic axes X and Y are parallel:
    the target cannot be reached along z", "1 revolute joint (C): ...")."""


class NotDerivedError(DrillrivetError):
    """No generated module exists yet for a machine's structure (run ``drillrivet derive``)."""


class InvalidTargetError(DrillrivetError, ValueError):
    """A rivet point or normal is not usable (not finite, zero, or not of unit length).

    ``index`` is the 0-based target of a batch, where the error concerns one.
    """

    def __init__(self, message: str, index: int | None = None):
        self.index = index
        super().__init__(message)


class SingularNormalError(InvalidTargetError):
    """The target direction is parallel to the axis that then turns freely (seed 000: the B axis,
    A2 = ±90°) and the singular solution (free axis at its current value) violates a limit."""


class JointLimitError(DrillrivetError):
    """No branch of the inverse solution keeps every axis within its limits.

    ``axis``, ``value`` and ``limits`` describe the most violated user-visible axis of the
    branch nearest to feasible (``branch``; mm or degrees); ``branches`` holds every branch
    with its reasons, all of which the message lists.
    """

    def __init__(self, axis: str, value: float, limits: tuple[float, float], unit: str,
                 branches=None, index: int | None = None, branch: int | None = None):
        self.axis, self.value, self.limits, self.unit = axis, value, limits, unit
        self.branches = branches or []
        self.index = index
        self.branch = branch
        where = f"target {index}: " if index is not None else ""
        reasons = ""
        if self.branches:
            reasons = " (" + "; ".join(f"branch {b.branch:+d}: {', '.join(b.reasons)}"
                                       for b in self.branches if b.reasons) + ")"
        super().__init__(
            f"{where}no feasible branch: axis {axis} = {value:.6g} {unit} is outside its limits "
            f"[{limits[0]:g}, {limits[1]:g}] {unit}{reasons}")


class InputFileError(DrillrivetError):
    """A CSV, JSON or YAML input file is malformed or unreadable.

    ``line`` is 1-based where known; ``byte`` the 0-based offset of an undecodable byte in
    the file; ``field`` the column or key at fault.
    """

    def __init__(self, path: str, message: str, line: int | None = None, *,
                 byte: int | None = None, field: str | None = None):
        self.path, self.line, self.byte, self.field = path, line, byte, field
        self.reason = message
        where = f"{path}, line {line}" if line is not None else path
        if byte is not None:
            where += f", byte {byte}"
        super().__init__(f"{where}: {message}")


class OutputFileError(DrillrivetError):
    """An output file cannot be written (a directory, a bad name, a full disk, no permission,
    or the same file as an input); ``path`` names it and nothing partial is left behind."""

    def __init__(self, path: str, message: str):
        self.path = path
        super().__init__(f"cannot write {path}: {message}")


class OptionError(DrillrivetError, ValueError):
    """A bad option value (CLI option or keyword argument); ``option`` names it.

    >>> str(OptionError("--samples", "must be at least 1, got 0"))
    '--samples: must be at least 1, got 0'
    """

    def __init__(self, option: str, message: str):
        self.option = option
        super().__init__(f"{option}: {message}")


class ArgumentError(DrillrivetError, TypeError):
    """An API argument has the wrong type or shape (a string for an array, a ragged list, a
    complex array, an empty array, a path for a machine); ``argument`` names it."""

    def __init__(self, argument: str, message: str):
        self.argument = argument
        super().__init__(f"{argument}: {message}")


class NotIdentifiableError(DrillrivetError):
    """A calibration design cannot determine the beam parameters (names what it lacks)."""


class MeasurementError(DrillrivetError, ValueError):
    """Measurement arrays are malformed: wrong shape, not finite, a non-unit plane normal, a
    reading that is not positive or a beam parallel to a plane (the message names row and beam)."""


class DegenerateFitError(DrillrivetError, ValueError):
    """A plane fit is undetermined: fewer than 3 points, collinear or coincident points, or an
    outlier loop that would leave fewer than 3 points."""


class DesignNotIdentifiableError(NotIdentifiableError):
    """A calibration design lacks what identifies a beam; ``lacks`` says what, ``rank`` is the
    rank the beam's Jacobian reached out of ``needed`` (5 per beam), ``beam`` names the beam
    (``None`` when the whole design is at fault)."""

    def __init__(self, lacks: str, rank: int, needed: int = 5, beam: str | None = None,
                 detail: str = ""):
        self.lacks, self.rank, self.needed, self.beam = lacks, rank, needed, beam
        who = f"beam '{beam}': " if beam is not None else ""
        more = f"; {detail}" if detail else ""
        super().__init__(f"{who}design not identifiable: {lacks} (Jacobian rank {rank} of "
                         f"{needed}){more}")


class ConvergenceError(DrillrivetError):
    """A solver did not reach the optimum; ``solver`` and ``status`` name the solver and the
    status it returned (``None`` where not known, e.g. a solver that is not available)."""

    def __init__(self, message: str, solver: str | None = None, status: str | None = None):
        self.solver, self.status = solver, status
        super().__init__(message)


class PoorFitError(DrillrivetError):
    """A calibration's residuals are inconsistent with the stated reading noise.

    ``statistic``, ``threshold``, ``dof`` and ``alpha`` are the chi-square test, ``beam`` and
    ``pose`` name the worst reading and ``residual_mm`` its residual; ``fit`` holds the full
    :class:`drillrivet.calibration.goodness.FitTest`.
    """

    def __init__(self, message: str, fit=None):
        self.fit = fit
        for k in ("statistic", "threshold", "dof", "alpha", "beam", "pose", "residual_mm"):
            setattr(self, k, getattr(fit, k, None))
        super().__init__(message)


class FaultyReadingError(DrillrivetError):
    """The readings of a normal measurement are inconsistent with one plane.

    ``statistic`` and ``threshold`` are the chi-square test values, ``residuals`` the
    perpendicular residuals (mm) per beam and ``beams`` the beam names.
    """

    def __init__(self, message: str, statistic: float, threshold: float,
                 residuals=None, beams=None):
        self.statistic, self.threshold = statistic, threshold
        self.residuals, self.beams = residuals, beams
        super().__init__(message)


class SurfaceModelError(FaultyReadingError):
    """The readings do not fit the surface model in use (a plane) within the noise, and a
    curved surface may explain them: pass the curvature. A subclass of
    :class:`FaultyReadingError` (same fields) because with few beams the two cannot always be
    told apart; the message says which explanations remain."""


class FormulaError(DrillrivetError, ValueError):
    """A printed formula cannot be checked: a syntax error, an unknown symbol, function or axis,
    or a refused construct (attribute access, keywords, a huge power); ``formula_id`` names the
    formula of the PRINTED.yaml file."""

    def __init__(self, formula_id: str, message: str, source: str | None = None):
        self.formula_id, self.source = formula_id, source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}formula '{formula_id}': {message}")


class NormalizedWarning(UserWarning):
    """``normalize=True`` accepted a normal off unit length (by more than 1e-6, at most 1e-3)
    and normalised it; the message names the worst one."""


class DescriptionWarning(UserWarning):
    """A description was accepted with a repair the message names (field and file): an axis
    off unit length by at most 1e-4 (e.g. ``[0, 0.7071, 0.7071]``) is normalised."""
