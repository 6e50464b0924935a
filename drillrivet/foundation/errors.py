"""Typed errors of drillrivet.

Every error a user can provoke with bad input is a subclass of :class:`DrillrivetError`,
and its message names the cause: the field of a file, the axis and its limit, the line of a
batch file. The CLI turns any of them into a one-line message and a nonzero exit code.
"""

from __future__ import annotations


class DrillrivetError(Exception):
    """Base class of every error drillrivet raises on bad input.

    Three families group the errors by what went wrong (``except`` the family to catch them
    all): :class:`InputError` (a file, a description, an option, an argument or a target is
    unusable), :class:`KinematicsError` (the machine cannot take the pose asked for, or has no
    generated module), :class:`CalibrationError` (readings, designs and fits of the rangefinder
    rig). :class:`OutputFileError` belongs to none: an output could not be written.

    >>> issubclass(SingularNormalError, JointLimitError) and issubclass(JointLimitError, KinematicsError)
    True
    >>> [issubclass(MeasurementError, f) for f in (InputError, CalibrationError)]
    [True, True]
    """


class InputError(DrillrivetError):
    """The family of bad input: a machine or rig description, an input file, an option, an API
    argument, a target or a printed formula that cannot be used (each subclass names the field,
    line, option or target at fault)."""


class KinematicsError(DrillrivetError):
    """The family of kinematic failures: no branch within the joint limits
    (:class:`JointLimitError`, also at a singular direction), or no generated module for the
    machine's structure yet (:class:`NotDerivedError`)."""


class CalibrationError(DrillrivetError):
    """The family of rangefinder and calibration failures: malformed or inconsistent readings,
    a design that does not identify the beams, a fit that fails its test or does not converge."""


class DescriptionError(InputError, ValueError):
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


class NotDerivedError(KinematicsError):
    """No generated module exists yet for a machine's structure (run ``drillrivet derive``)."""


class InvalidTargetError(InputError, ValueError):
    """A rivet point or normal is not usable (not finite, zero, or not of unit length).

    ``index`` is the 0-based target of a batch, where the error concerns one.
    """

    def __init__(self, message: str, index: int | None = None):
        self.index = index
        super().__init__(message)


class JointLimitError(KinematicsError):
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


class SingularNormalError(InvalidTargetError, JointLimitError):
    """The target direction is parallel to the axis that then turns freely (seed 000: the B axis,
    A2 = ±90°) and the singular solution (free axis at its current value) violates a limit.

    Both an :class:`InvalidTargetError` (``index``) and a :class:`JointLimitError`
    (``except JointLimitError`` catches it): ``axis``, ``value``, ``limits``, ``unit``,
    ``branches`` and ``branch`` describe the violation where the raiser passes it, else None
    (the message always lists every violated axis).
    """

    def __init__(self, message: str, index: int | None = None, *, axis: str | None = None,
                 value: float | None = None, limits: tuple[float, float] | None = None,
                 unit: str | None = None, branches=None, branch: int | None = None):
        self.index = index
        self.axis, self.value, self.limits, self.unit = axis, value, limits, unit
        self.branches = branches or []
        self.branch = branch
        Exception.__init__(self, message)


class InputFileError(InputError):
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


class OptionError(InputError, ValueError):
    """A bad option value (CLI option or keyword argument); ``option`` names it.

    >>> str(OptionError("--samples", "must be at least 1, got 0"))
    '--samples: must be at least 1, got 0'
    """

    def __init__(self, option: str, message: str):
        self.option = option
        super().__init__(f"{option}: {message}")


class ArgumentError(InputError, TypeError):
    """An API argument has the wrong type or shape (a string for an array, a ragged list, a
    complex array, an empty array, a path for a machine); ``argument`` names it."""

    def __init__(self, argument: str, message: str):
        self.argument = argument
        super().__init__(f"{argument}: {message}")


class NotIdentifiableError(CalibrationError):
    """A calibration design cannot determine the beam parameters (names what it lacks)."""


class MeasurementError(InputError, CalibrationError, ValueError):
    """Measurement arrays are malformed: wrong shape, not finite, a non-unit plane normal, a
    reading that is not positive or a beam parallel to a plane (the message names row and beam)."""


class DegenerateFitError(CalibrationError, ValueError):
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


class ConvergenceError(CalibrationError):
    """A solver did not reach the optimum; ``solver`` and ``status`` name the solver and the
    status it returned (``None`` where not known, e.g. a solver that is not available)."""

    def __init__(self, message: str, solver: str | None = None, status: str | None = None):
        self.solver, self.status = solver, status
        super().__init__(message)


class PoorFitError(CalibrationError):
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


class FaultyReadingError(CalibrationError):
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


class FormulaError(InputError, ValueError):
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


class NameRuleError(DescriptionError):
    """A name in a description that would reach generated code is not a safe identifier (not
    ASCII ``[A-Za-z][A-Za-z0-9_]*``, a keyword, a builtin, one of the generated module's own
    names) or clashes with another name of the module; a machine ``name`` outside its charset.
    ``field`` names the entry, ``name`` the refused name, ``line`` its line in the file (when
    it can be found)."""

    def __init__(self, field: str, name: str, message: str, source: str | None = None,
                 line: int | None = None):
        self.name, self.line = name, line
        where = f"{source}, line {line}" if source and line else source
        super().__init__(field, message, where)
        self.source = source


class CacheIntegrityError(NotDerivedError):
    """A generated module fails its verification before import (hash header, generator version,
    owner, mode, a symbolic link, content that is not a generated module): it is never
    imported. A cached one is derived again (once)."""

    def __init__(self, path: str, message: str):
        self.path = path
        super().__init__(f"generated module {path}: {message}")


class CacheSecurityError(InputError):
    """The cache directory is unsafe (a symbolic link, owned by another user, or group- or
    world-writable): nothing is read from or written into it."""

    def __init__(self, path: str, message: str):
        self.path = path
        super().__init__(f"cache directory {path}: {message}")


class PrintedCheckError(KinematicsError):
    """The printed (generated) module disagrees with the proven sympy expressions on some
    input: the module is not written."""


class DescriptionWarning(UserWarning):
    """A description was accepted with a repair the message names (field and file): an axis
    off unit length by at most 1e-4 (e.g. ``[0, 0.7071, 0.7071]``) is normalised."""


class ResidualError(KinematicsError):
    """A solution of the closed form failed the forward-kinematics residual check (it does not
    reproduce the target within the stated tolerances) and could not be solved again: never
    returned as an answer. ``position`` (mm) and ``direction`` (rad) are the residuals of the
    best branch, ``index`` the target of a batch."""

    def __init__(self, message: str, index: int | None = None, position: float | None = None,
                 direction: float | None = None, branch: int | None = None):
        self.index, self.position, self.direction, self.branch = index, position, direction, branch
        super().__init__(message)


class ReportError(InputError):
    """A notebook cannot be run as a report (``drillrivet report``, ``drillrivet gallery``):
    unreadable, a ``-p NAME`` its cell tagged ``parameters`` does not assign, or a cell that
    failed; ``notebook`` names the file, ``cell`` the failing cell where there is one (1-based,
    counting the notebook's own cells, Markdown included)."""

    def __init__(self, notebook: str, message: str, cell: int | None = None):
        self.notebook, self.cell = notebook, cell
        where = f", cell {cell}" if cell is not None else ""
        super().__init__(f"{notebook}{where}: {message}")


class DerivationTimeoutError(KinematicsError):
    """The symbolic derivation of a machine exceeded its time budget (``timeout`` seconds;
    ``$DRILLRIVET_DERIVE_TIMEOUT``): named with the machine and the step it was in."""

    def __init__(self, machine: str, step: str, timeout: float):
        self.machine, self.step, self.timeout = machine, step, timeout
        super().__init__(f"deriving machine {machine!r} took over {timeout:g} s (in the {step} step): "
                         "the derivation is bounded; raise $DRILLRIVET_DERIVE_TIMEOUT, or describe "
                         "the machine's axes exactly where they are nominal")
