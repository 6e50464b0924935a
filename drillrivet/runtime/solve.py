"""Runtime inverse kinematics of any derived machine: the generated closed form plus
joint-limit-aware branch selection (:mod:`drillrivet.runtime.branches`). numpy only.

Feasible: every checked axis (unlocked joints, virtual ones included, and support columns)
within its limits. None feasible -> :class:`JointLimitError` naming the most violated reported
axis of the branch nearest to feasible. A singular direction (the target direction along the free axis) gives a
solution flagged ``singular`` with the free axis at its current value (0 without ``current``);
if even that violates a limit, a :class:`SingularNormalError` says so.

Units: targets in mm (work frame); ``Solution.axes`` in mm and degrees (the user's units);
``Solution.q`` is the internal joint vector: every joint and column in mm and radians.

Example
-------
>>> from drillrivet.models.machine import load_machine
>>> sol = solve([-3009.117, 533.120, 522.966], [-0.0077771, -0.310949, 0.950395], load_machine())
>>> round(sol.axes["X"], 3), round(sol.axes["A2"], 4), sol.branch, sol.singular
(-199.387, 18.1164, 1, False)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from drillrivet.errors import InvalidTargetError, JointLimitError, SingularNormalError
from drillrivet.models.machine import Machine
from drillrivet.rotations import axis_label
from drillrivet.runtime.branches import (BRANCHES, SINGULAR_TOL, BranchValues, enumerate_branches,
                                         evaluate_branch, select, singular_mask, violations)
# solve_batch: vectorised solve over N targets, same selection rules (the fused batch path)
from drillrivet.runtime.batch import BatchSolution, _unit_key, solve_batch
from drillrivet.runtime.modules import Kinematics, kinematics
from drillrivet.runtime.reasons import LimitViolation
from drillrivet.units import to_user
from drillrivet.validate import as_current, as_normals, as_points

__all__ = ["Branch", "Solution", "BatchSolution", "solve", "solve_batch", "kernel_batch",
           "validate_targets", "check_current", "NORM_TOL", "NORMALIZE_TOL", "CHUNK"]

#: a normal within this distance of unit length is normalised, else rejected
NORM_TOL = 1e-6
#: rows per chunk in solve_batch and kernel_batch: keeps the temporaries in cache
CHUNK = 16384


def _as_targets(point, normal, copy: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(N, 3) float arrays; strings, mappings, ragged, complex, empty or huge input is an
    InvalidTargetError naming the argument (:mod:`drillrivet.validate`). ``copy=False``
    (the batch path, which never writes into its targets and keeps no reference to them):
    float64 arrays are used as given."""
    P2, O2 = as_points(point, "point", copy=copy), as_normals(normal, "normal", copy=copy)
    if P2.shape[0] != O2.shape[0]:
        raise InvalidTargetError(f"{P2.shape[0]} points but {O2.shape[0]} normals")
    return P2, O2


#: ``normalize=True``: a normal within this distance of unit length is accepted (with a warning)
NORMALIZE_TOL = 1e-3
_NORM2_LO, _NORM2_HI = (1 - NORM_TOL) ** 2, (1 + NORM_TOL) ** 2


def validate_targets(P: np.ndarray, O: np.ndarray, offset: int = 0, batch: bool | None = None,
                     normalize: bool = False) -> np.ndarray:
    """Check points and normals (N, 3); return the normalised normals. Errors name the target.

    ``offset`` is added to the reported index (chunks of a batch). ``normalize``: accept a
    normal off unit length by up to :data:`NORMALIZE_TOL` (instead of :data:`NORM_TOL`),
    with a :class:`~drillrivet.errors.NormalizedWarning` naming the worst one.
    """
    n2 = np.einsum("ij,ij->i", O, O)
    if np.isfinite(P.sum() + n2.sum()) and _NORM2_LO <= n2.min() and n2.max() <= _NORM2_HI:
        return O / np.sqrt(n2)[:, None]
    batch = len(P) > 1 or offset > 0 if batch is None else batch
    tol = NORMALIZE_TOL if normalize else NORM_TOL

    def fail(cls, i, msg):
        j = i + offset
        raise cls(f"target {j}: {msg}" if batch else msg, j)

    bad = ~np.isfinite(P).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        fail(InvalidTargetError, i, f"point has a non-finite component: {P[i].tolist()}")
    bad = ~np.isfinite(O).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        fail(InvalidTargetError, i, f"normal has a non-finite component: {O[i].tolist()}")
    norm = np.linalg.norm(O, axis=1)
    bad = norm == 0
    if bad.any():
        fail(InvalidTargetError, int(np.argmax(bad)), "normal is the zero vector")
    off = np.abs(norm - 1)
    if normalize and (off <= tol).all():
        import warnings

        from drillrivet.errors import NormalizedWarning

        i = int(np.argmax(off))
        where = f"target {i + offset}: " if batch else ""
        warnings.warn(f"{where}normal has norm {norm[i]:.9g}; normalised (normalize=True accepts up "
                      f"to {NORMALIZE_TOL:g}; {int((off > NORM_TOL).sum())} normal(s) normalised)",
                      NormalizedWarning, stacklevel=4)
        return O / norm[:, None]
    # the row to blame: beyond the tolerance by the fast path's own test (|n|^2 against
    # (1 +- tol)^2), not by |n| - 1, which rounds into the tolerance on its boundary (a row the
    # squared test refuses: blaming the first row by |n| - 1 named a unit normal before it)
    bad = off > tol if normalize else (n2 < _NORM2_LO) | (n2 > _NORM2_HI)
    i = int(np.argmax(bad))
    hint = "" if normalize else f"; --normalize / normalize=True accept up to {NORMALIZE_TOL:g}"
    fail(InvalidTargetError, i, f"normal has norm {norm[i]:.9g}; expected a unit vector (within {tol:g}{hint})")


def check_current(machine: Machine, current: Mapping[str, float] | None) -> dict[str, float] | None:
    """``current`` (mm, degrees) checked: a mapping of the machine's reported axes to finite
    numbers within the axes' limits; a rotary value outside its limits is taken to its
    360-degree equivalent inside them (2 pi-aware: a controller may report -210 deg for 150
    deg). Errors name the axis (:func:`drillrivet.validate.as_current`)."""
    if current is None:
        return None
    rotary = {a for a in machine.axes if machine.is_rotary(a)}
    limits = {}
    for a in machine.axes:
        lo, hi = machine.limits(a)
        limits[a] = (float(to_user(float(lo), rotary=a in rotary)), float(to_user(float(hi), rotary=a in rotary)))
    return as_current(current, limits, rotary, "current")


_check_current = check_current


@dataclass(frozen=True)
class Branch:
    """One root of the closed form: its axis values (mm, deg), feasibility and violations."""

    branch: int
    axes: dict[str, float]
    feasible: bool
    violations: list[LimitViolation] = field(default_factory=list)
    #: the internal joint vector of this branch (every joint and column, mm and rad)
    q: dict[str, float] = field(default_factory=dict)

    @property
    def reasons(self) -> list[str]:
        """The violations as text (:func:`drillrivet.runtime.reasons.render`)."""
        return [str(v) for v in self.violations]


@dataclass(frozen=True)
class Solution:
    """The chosen branch (``axes``: mm and degrees, the machine's reported axes) and every
    branch with its verdict. ``q``: the internal joint vector (every joint and column, mm and
    radians). ``singular``: the target direction is along the free axis ``free_axis``, which
    kept its current value (0 without ``current``)."""

    axes: dict[str, float]
    branch: int
    branches: list[Branch]
    q: dict[str, float]
    point: np.ndarray
    normal: np.ndarray                  # normalised
    singular: bool = False
    free_axis: str | None = None
    units: Mapping[str, str] = field(default_factory=dict)   # axis -> "mm" or "deg"

    def __getitem__(self, axis: str) -> float:
        return self.axes[axis]

    def __repr__(self) -> str:
        from drillrivet.display import num

        ax = ", ".join(f"{a}={num(v)} {self.units.get(a, '')}".rstrip() for a, v in self.axes.items())
        sing = f", singular: {self.free_axis} kept" if self.singular else ""
        return f"Solution({ax}; branch {self.branch:+d}{sing})"

    def _repr_html_(self) -> str:
        from drillrivet.display import html_table, num, vec

        feas = sum(b.feasible for b in self.branches)
        cap = (f"branch {self.branch:+d} ({feas} of {len(self.branches)} feasible); point "
               f"{vec(self.point, 3)} mm, normal {vec(self.normal, 6)}"
               + (f"; singular: {self.free_axis} kept at its current value" if self.singular else ""))
        return html_table([(a, num(v), self.units.get(a, "")) for a, v in self.axes.items()],
                          ["axis", "value", "unit"], cap)

    def to_dict(self) -> dict:
        """The result as data, units in the key names (``X_mm``, ``A2_deg``, ``point_mm``).

        >>> from drillrivet.models.machine import load_machine
        >>> d = solve([-3009.117, 533.120, 522.966], [-0.0077771, -0.310949, 0.950395], load_machine()).to_dict()
        >>> round(d["axes"]["X_mm"], 3), round(d["axes"]["A2_deg"], 4), d["branch"]
        (-199.387, 18.1164, 1)
        """
        def keyed(axes):
            return {_unit_key(a, self.units): float(v) for a, v in axes.items()}

        return {"branch": self.branch, "axes": keyed(self.axes), "point_mm": self.point.tolist(),
                "normal": self.normal.tolist(), "singular": self.singular, "free_axis": self.free_axis,
                "branches": [{"branch": b.branch, "feasible": b.feasible, "axes": keyed(b.axes),
                              "reasons": b.reasons, "violations": [v.as_dict() for v in b.violations]}
                             for b in self.branches]}


def _units(kin: Kinematics, axes) -> dict[str, str]:
    return {a: "deg" if a in kin.rotary else "mm" for a in axes}


def _user_value(kin: Kinematics, axis: str, v):
    return to_user(v, rotary=axis in kin.rotary)


def convention_hint(machine: Machine, O_row) -> str:
    """'' or a sentence on the tool-axis convention when the target direction points against
    the description's tool axis at the zero pose (an upward normal, a downward tool axis)."""
    ax = np.asarray(machine.tool_axis, float)
    if not float(np.asarray(O_row, float) @ ax) < 0:
        return ""
    return (f". Convention: the target direction is the tool axis's direction, and this "
            f"description's tool axis at the zero pose is {axis_label(ax)}, opposite to it: a tool "
            f"axis from the tip into the work needs the inward normal as target direction, one from "
            f"the tip back into the spindle (the shipped machines') the outward normal")


def unreachable_error(kin: Kinematics, O_row, index: int, batch: bool) -> InvalidTargetError:
    """The typed error of a direction the rotary axes cannot reach (subproblem 2 without a
    solution: tilted, non-orthogonal axes), naming the target."""
    a = kin.free_axis
    rot = [j for j in kin.checked if j in kin.rotary and kin.machine.joints[j].reported or j == a]
    msg = (f"direction {np.asarray(O_row).tolist()} cannot be reached: the rotary axes "
           f"{', '.join(dict.fromkeys(rot))} cannot turn the tool axis onto it (subproblem 2 has no solution)")
    msg += convention_hint(kin.machine, O_row)
    return InvalidTargetError(f"target {index}: {msg}" if batch else msg, index)


def _check_reachable(kin: Kinematics, ev: BranchValues, O: np.ndarray) -> None:
    """solve's one target: a direction the rotary axes cannot reach gives NaN angles, a typed
    error (index 0, as for a bad normal), never a NaN."""
    if not np.isfinite(ev.values[kin.free_axis][0]):
        raise unreachable_error(kin, O[0], 0, False)


def _raise_infeasible(kin: Kinematics, evs: list[BranchValues], i: int, O: np.ndarray, index=None):
    if evs[0].singular[i]:
        viol = violations(kin, evs[0], i)
        c = np.cross(O[i], kin.free_vector)
        where = f"target {index}: " if index is not None else ""
        raise SingularNormalError(
            f"{where}normal {O[i].tolist()} is parallel to the {kin.free_axis} axis "
            f"({axis_label(kin.free_vector)}): {kin.free_axis} is undetermined (|normal x axis| = "
            f"{float(np.linalg.norm(c)):.3g} < {SINGULAR_TOL:g}), and with {kin.free_axis} kept at its "
            f"current value no branch is feasible: {'; '.join(map(str, viol))}", index)
    branches = [Branch(s, {}, False, violations(kin, ev, i)) for s, ev in zip(BRANCHES, evs)]
    k, first = nearest_violation(kin.machine, branches)
    raise JointLimitError(first.axis, first.value, first.limits, first.unit, branches, index,
                          branch=BRANCHES[k])


def nearest_violation(machine: Machine, branches: list[Branch]) -> tuple[int, LimitViolation]:
    """(index of the branch nearest to feasible, its most violated user-visible axis).

    Nearest: the smallest sum over its violations of the excess in units of the axis's range;
    the axis named is the one of largest range-normalised excess (the first in the checked
    order on a tie), so a tilted target names B = -20 deg outside [-5, 5] deg rather than the
    columns it drags along. User-visible: an axis the machine reports (``machine.axes``; seed
    000's bracket height Z is a virtual joint realised by the columns and is named only when
    nothing else is violated).
    """
    def excess(v: LimitViolation) -> float:
        lo, hi = v.limits
        return max(lo - v.value, v.value - hi, 0.0) / (hi - lo)

    k = min(range(len(branches)), key=lambda j: (sum(map(excess, branches[j].violations)), j))
    viol = branches[k].violations
    visible = [v for v in viol if v.axis in machine.axes] or viol
    return k, max(visible, key=lambda v: (excess(v), -visible.index(v)))


def _keep_current(kin: Kinematics, axes: dict, values: dict, cur) -> None:
    """At a singular direction the free axis of solve's one target reports the current value
    exactly (no degree -> radian -> degree round off), where its internal value is that value."""
    a = kin.free_axis
    if cur is None or a not in cur or a not in axes:
        return
    if float(values[a][0]) == math.radians(cur[a]):
        axes[a] = float(cur[a])


def solve(point, normal, machine: Machine, current: Mapping[str, float] | None = None, *,
          normalize: bool = False) -> Solution:
    """Axis values for a target point and unit direction given in the work frame (mm).

    ``current``: the machine's present axis values (mm, degrees; any subset of the reported
    axes), used to choose among feasible branches and rotary 2 pi-equivalents, and kept by the
    free axis at a singular direction.
    """
    kin = kinematics(machine)
    P, O = _as_targets(point, normal)
    if len(P) != 1:
        raise InvalidTargetError("solve takes one target; use solve_batch for several")
    O = validate_targets(P, O, batch=False, normalize=normalize)
    cur = _check_current(machine, current)
    with np.errstate(invalid="ignore"):
        table = enumerate_branches(kin, P, O, cur)
    _check_reachable(kin, table[0], O)
    axes = machine.axes
    branches = [Branch(s, {a: float(_user_value(kin, a, ev.values[a][0])) for a in axes},
                       bool(ev.feasible[0]), violations(kin, ev, 0),
                       {a: float(v[0]) for a, v in ev.values.items()})
                for s, ev in zip(BRANCHES, table)]
    row, ok = select(table)
    if not ok[0]:
        _raise_infeasible(kin, table, 0, O)
    r = int(row[0])
    if table[r].singular[0]:
        for b, ev in zip(branches, table):
            _keep_current(kin, b.axes, ev.values, cur)
    q = {a: float(v[0]) for a, v in table[r].values.items()}
    sing = bool(table[r].singular[0])
    return Solution(dict(branches[r].axes), BRANCHES[r], branches, q, P[0], O[0], sing,
                    kin.free_axis if sing else None, _units(kin, axes))


def kernel_batch(points, normals, machine: Machine, s: int = 1, out: np.ndarray | None = None) -> np.ndarray:
    """The generated closed form alone, chunked: (N, len(INTO_OUTPUTS)) (mm, rad), columns in
    the order of the module's ``INTO_OUTPUTS``.

    No validation and no branch selection: the figure of merit of the closed form itself
    (benchmarks). Normals must already be unit vectors. Uses the three-address form
    ``inverse_into`` with buffers allocated once; ``out`` may be a preallocated
    (len(INTO_OUTPUTS), N) array (axis-major), in which case its transpose is returned.
    """
    kin = kinematics(machine)
    mod, params = kin.module, kin.params
    if mod.inverse_into is None:
        raise InvalidTargetError(f"machine {machine.name!r} has no three-address form")
    P = np.asarray(points, float)
    O = np.asarray(normals, float)
    n = len(P)
    if out is None:
        out = np.empty((len(mod.INTO_OUTPUTS), n))   # axis-major; returned transposed
    work = np.empty((mod.WORK_BUFFERS, min(CHUNK, n)))
    for i0 in range(0, n, CHUNK):
        i1 = min(i0 + CHUNK, n)
        m = i1 - i0
        views = {a: out[k, i0:i1] for k, a in enumerate(mod.INTO_OUTPUTS)}
        mod.inverse_into(params, P[i0:i1, 0], P[i0:i1, 1], P[i0:i1, 2],
                         O[i0:i1, 0], O[i0:i1, 1], O[i0:i1, 2], float(s), views,
                         [w[:m] for w in work])
    return out.T
