"""Why a target gets no answer: the branch table's rows (:class:`Branch`) and the typed error of
a target no branch solves -- a direction the rotary axes cannot reach, a solution that fails
the forward-kinematics check (:class:`~drillrivet.foundation.errors.ResidualError`), a singular direction
whose solution violates a limit, or limits alone (:class:`~drillrivet.foundation.errors.JointLimitError`).
Used by :mod:`drillrivet.runtime.solve` and :mod:`drillrivet.runtime.batch` alike. numpy only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from drillrivet.foundation.errors import InvalidTargetError, JointLimitError, ResidualError, SingularNormalError
from drillrivet.models.machine import Machine
from drillrivet.foundation.rotations import axis_label
from drillrivet.runtime.branches import BRANCHES, SINGULAR_TOL, BranchValues, violations
from drillrivet.runtime.modules import Kinematics
from drillrivet.runtime.reasons import LimitViolation
from drillrivet.runtime.residual import DIRECTION_TOL, POSITION_TOL

__all__ = ["Branch", "unreachable_error", "check_reachable", "raise_infeasible", "nearest_violation"]


@dataclass(frozen=True)
class Branch:
    """One root of the closed form: its axis values (mm, deg), feasibility and violations."""

    branch: int
    axes: dict[str, float]
    feasible: bool
    violations: list[LimitViolation] = field(default_factory=list)
    #: the internal joint vector of this branch (every joint and column, mm and rad)
    q: dict[str, float] = field(default_factory=dict)
    #: the values reproduce the target by the forward kinematics (position within
    #: POSITION_TOL mm, direction within DIRECTION_TOL rad); an unverified branch is not feasible
    verified: bool = True
    #: (position mm, direction rad) residuals of that check
    residual: tuple[float, float] = (0.0, 0.0)

    @property
    def reasons(self) -> list[str]:
        """The violations as text (:func:`drillrivet.runtime.reasons.render`), and the residual
        check's verdict where it failed."""
        out = [str(v) for v in self.violations]
        if not self.verified:
            out.append(_residual_text(*self.residual))
        return out


def _residual_text(pos: float, ang: float) -> str:
    if pos != pos or ang != ang:
        return "no solution of the closed form (NaN)"
    return (f"does not reproduce the target: residual {pos:.3g} mm, {ang:.3g} rad (tolerances "
            f"{POSITION_TOL:g} mm, {DIRECTION_TOL:g} rad)")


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


def check_reachable(kin: Kinematics, evs: list[BranchValues], O: np.ndarray, i: int = 0,
                     index=None, batch: bool = False):
    """The typed error of a target no branch solves (every branch NaN: a direction the rotary
    axes cannot reach; finite but failing the residual check: a :class:`ResidualError`), or
    None when some branch is verified."""
    if any(bool(ev.verified[i]) for ev in evs):
        return None
    if all(not np.isfinite(ev.values[kin.free_axis][i]) for ev in evs):
        return unreachable_error(kin, O[i], 0 if index is None else index, batch)
    k = min(range(len(evs)), key=lambda j: (float(np.nan_to_num(evs[j].residual[0][i], nan=np.inf)), j))
    pos, ang = float(evs[k].residual[0][i]), float(evs[k].residual[1][i])
    where = f"target {index}: " if batch else ""
    return ResidualError(f"{where}no branch of the closed form reproduces the target by the forward kinematics "
                         f"(best: branch {BRANCHES[k]:+d}, {_residual_text(pos, ang)}); not returned as an answer",
                         index, pos, ang, BRANCHES[k])


def raise_infeasible(kin: Kinematics, evs: list[BranchValues], i: int, O: np.ndarray, index=None):
    err = check_reachable(kin, evs, O, i, index, index is not None)
    if err is not None:
        raise err
    if evs[0].singular[i]:
        viol = violations(kin, evs[0], i)
        c = np.cross(O[i], kin.free_vector)
        where = f"target {index}: " if index is not None else ""
        first = nearest_violation(kin.machine, [Branch(BRANCHES[0], {}, False, viol)])[1]
        raise SingularNormalError(
            f"{where}normal {O[i].tolist()} is parallel to the {kin.free_axis} axis "
            f"({axis_label(kin.free_vector)}): {kin.free_axis} is undetermined (|normal x axis| = "
            f"{float(np.linalg.norm(c)):.3g} < {SINGULAR_TOL:g}), and with {kin.free_axis} kept at its "
            f"current value no branch is feasible: {'; '.join(map(str, viol))}", index,
            axis=first.axis, value=first.value, limits=first.limits, unit=first.unit,
            branches=[Branch(BRANCHES[0], {}, False, viol)], branch=BRANCHES[0])
    # limit failures among the verified branches (an unverified one is no candidate)
    branches = [Branch(s, {}, False, violations(kin, ev, i)) for s, ev in zip(BRANCHES, evs)
                if ev.verified[i]]
    k, first = nearest_violation(kin.machine, branches)
    raise JointLimitError(first.axis, first.value, first.limits, first.unit, branches, index,
                          branch=branches[k].branch)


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
