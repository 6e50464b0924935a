"""Branch enumeration and selection: two functions over one table.

A machine's closed form has two roots, s = +1 (principal) and s = -1 (the other root of
subproblem 2). For each branch every rotary axis may also take its 2 pi-equivalents; the one
inside the limits nearest the current value (nearest 0 without ``current``) is used. At a
singular direction (the target direction along the free axis) both branches are the singular
solution with the free axis at its current value (0 without ``current``).

* :func:`evaluate_branch` -- one branch (one row of the table) for N targets: values, limit
  violations, feasibility, the selection cost;
* :func:`enumerate_branches` -- the table: every branch;
* :func:`select` -- which branch each target takes: among feasible branches, with ``current``
  given, the one minimising ``sum_i w_i ((q_i - current_i) / (hi_i - lo_i))^2`` over the axes
  present in ``current`` (range-normalised, so mm and degrees weigh alike; the k support
  columns given weigh 1/k each, :func:`column_weight`; a rotary current outside its limits
  was taken to its 2 pi-equivalent inside them by the solver); without ``current``, the
  principal branch if feasible, else the other one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drillrivet.foundation.rotations import cross_rows
from drillrivet.runtime.modules import Kinematics
from drillrivet.runtime.reasons import LimitViolation
from drillrivet.runtime.refine import LIFT, solve_free
from drillrivet.runtime.residual import DIRECTION_TOL, check, plan_of
from drillrivet.foundation.units import to_user, unit_of

__all__ = ["BRANCHES", "SINGULAR_TOL", "NEAR_SINGULAR_TOL", "BranchValues", "evaluate_branch",
           "enumerate_branches", "column_weight", "select", "violations", "singular_mask", "equivalent",
           "checked_axes", "condition"]

BRANCHES = (1, -1)
#: |O x free axis| below this: the target direction is along the free axis (singular), and the
#: free axis keeps its current value. Derived from the residual check, not a snap: the solution
#: with the free axis at *any* value reproduces a direction delta = |O x k| from the axis within
#: delta (the other rotary axis by subproblem 1), so at delta <= DIRECTION_TOL the free-axis rule
#: meets the tolerance the check asserts; above it the free axis is solved and checked
SINGULAR_TOL = DIRECTION_TOL
#: |O x free axis| below this: ``near_singular`` -- the free axis moves by more than
#: 1 / NEAR_SINGULAR_TOL (its condition number) per radian of target direction, and the printed
#: closed form, which cancels like eps / delta^2 there, is solved again where the check fails
NEAR_SINGULAR_TOL = LIFT

_2PI = 2 * math.pi
_INV_2PI = 1 / _2PI


@dataclass
class BranchValues:
    """One branch for N validated targets (internal units)."""

    values: dict[str, np.ndarray]        # axis -> (N,)
    violated: dict[str, np.ndarray]      # axis -> (N,) bool
    feasible: np.ndarray                 # (N,) bool
    cost: np.ndarray | None              # (N,) selection metric; None without current
    singular: np.ndarray | None = None   # (N,) bool: the free axis was set, not solved
    #: (N,) bool: the values passed the forward-kinematics residual check
    verified: np.ndarray | None = None
    #: ((N,) mm, (N,) rad): the residuals of the check (position, direction)
    residual: tuple | None = None

    def take(self, idx) -> "BranchValues":
        return BranchValues({a: v[idx] for a, v in self.values.items()},
                            {a: v[idx] for a, v in self.violated.items()}, self.feasible[idx],
                            None if self.cost is None else self.cost[idx],
                            None if self.singular is None else self.singular[idx],
                            None if self.verified is None else self.verified[idx],
                            None if self.residual is None else (self.residual[0][idx], self.residual[1][idx]))


def equivalent(v, lo: float, hi: float, ref: float | None):
    """The 2 pi-equivalent of v inside [lo, hi] nearest ref (nearest 0 without ref).

    Where none lies inside, v itself is returned (the limit check rejects it). ``v`` is an
    array, or a Python float (one target: the same rules with ``math``).

    >>> round(equivalent(7.0, -math.pi, math.pi, None), 12)
    0.71681469282
    """
    if isinstance(v, float):
        if v != v:                  # NaN: an unreachable direction (reported by the solver)
            return v
        if hi - lo < _2PI and ref is None:
            w = lo + (v - lo) % _2PI
            return w if w <= hi else v
        r = 0.0 if ref is None else ref
        k_lo, k_hi = math.ceil((lo - v) * _INV_2PI), math.floor((hi - v) * _INV_2PI)
        return v + _2PI * min(max(round((r - v) * _INV_2PI), k_lo), max(k_lo, k_hi))
    if hi - lo < _2PI and ref is None:
        # at most one equivalent inside: wrap into [lo, lo + 2 pi)
        w = lo + np.mod(v - lo, _2PI)
        return np.where(w <= hi, w, v)
    ref = 0.0 if ref is None else ref
    k_lo = np.ceil((lo - v) * _INV_2PI)
    k_hi = np.floor((hi - v) * _INV_2PI)
    k = np.clip(np.round((ref - v) * _INV_2PI), k_lo, np.maximum(k_lo, k_hi))
    return v + _2PI * k


def singular_mask(kin: Kinematics, O: np.ndarray) -> np.ndarray:
    """(N,) bool: the unit target direction is along the free axis (|O x k| < SINGULAR_TOL)."""
    c = cross_rows(O, kin.free_vector)             # np.cross's doubles, without its overhead
    return np.einsum("ij,ij->i", c, c) < SINGULAR_TOL ** 2


_CHECKED: dict = {}


def checked_axes(kin: Kinematics) -> tuple[str, ...]:
    """Every axis whose limits are checked: the machine's checked axes and every support column,
    whatever ``report:`` lists (a column left out of the report is still a physical actuator)."""
    hit = _CHECKED.get(id(kin))
    if hit is not None and hit[0] is kin:
        return hit[1]
    out = tuple(kin.checked) + tuple(c for c in kin.machine.columns if c not in kin.checked)
    _CHECKED[id(kin)] = (kin, out)
    return out


def condition(kin: Kinematics, O: np.ndarray) -> np.ndarray:
    """(N,) the free axis's condition number 1 / |O x k| (rad of free axis per rad of target
    direction; inf along the free axis) of unit directions O (N, 3)."""
    c = cross_rows(O, kin.free_vector)
    with np.errstate(divide="ignore"):
        return 1.0 / np.sqrt(np.einsum("ij,ij->i", c, c))


def _free_value(kin: Kinematics, current) -> float:
    if current is not None and kin.free_axis in current:
        return math.radians(current[kin.free_axis])
    return 0.0


def _unreachable_to_nan(kin: Kinematics, raw: dict, O: np.ndarray) -> None:
    """O = sigma * free vector with a sigma the axes cannot reach: mark the free axis NaN (the
    solver turns it into a typed error)."""
    reach = getattr(kin.module, "FREE_REACHABLE", (1, -1))
    if len(reach) == 2:
        return
    sigma = np.sign(O @ kin.free_vector)
    bad = ~np.isin(sigma, reach)
    if bad.any():
        a = kin.free_axis
        v = np.array(np.broadcast_to(raw[a], (len(O),)), dtype=float)
        v[bad] = np.nan
        # one target keeps a float; several keep every row (a scalar free value made per row)
        raw[a] = float(v[0]) if np.ndim(raw[a]) == 0 and len(O) == 1 else v


def _raw(kin: Kinematics, P, O, s: int, current, one: bool):
    """The module's values for the targets, singular rows from inverse_singular."""
    mod, params = kin.module, kin.params
    if one:
        args = [float(v) for v in (*P[0], *O[0])]
        sing = bool(singular_mask(kin, O)[0])
        if sing:
            raw = dict(mod.inverse_singular(params, *args, _free_value(kin, current)))
            _unreachable_to_nan(kin, raw, O)
            return raw, np.array([True])
        return mod.inverse(params, *args, float(s)), np.array([False])
    sing = singular_mask(kin, O)
    args = [P[:, 0], P[:, 1], P[:, 2], O[:, 0], O[:, 1], O[:, 2]]
    if not sing.any():
        return mod.inverse(params, *args, float(s)), sing
    with np.errstate(divide="ignore", invalid="ignore"):
        raw = dict(mod.inverse(params, *args, float(s)))
    idx = np.flatnonzero(sing)
    fixed = mod.inverse_singular(params, *(a[idx] for a in args), _free_value(kin, current))
    _unreachable_to_nan(kin, fixed, O[idx])
    for k, v in fixed.items():
        full = np.array(np.broadcast_to(raw[k], (len(P),)), dtype=float) if k in raw else np.zeros(len(P))
        full[idx] = v
        raw[k] = full
    return raw, sing


def _wrapped(kin, raw, current, one, n, rows=None):
    """The checked axes' values of ``raw`` (rotary: the 2 pi-equivalent in the limits nearest
    ``current``), floats (one target) or (N,) arrays."""
    machine = kin.machine
    values = {}
    for axis in checked_axes(kin):
        v = float(raw[axis]) if one else raw[axis]
        if not one and np.ndim(v) == 0:
            v = np.full(n, float(v))
        if axis in kin.rotary:
            lo, hi = machine.limits(axis)
            has_ref = current is not None and axis in current
            v = equivalent(v, lo, hi, math.radians(current[axis]) if has_ref else None)
        values[axis] = v
    return values


def _verify(kin, P, O, s, current, one, sing, raw, values):
    """(values, verified, (position, direction) residuals): the residual check of every row,
    and the rows that fail it solved again by :func:`drillrivet.runtime.refine.solve_free` (not
    singular rows: their free axis is set by the rule) and checked again."""
    plan = plan_of(kin)
    if one:
        ok, pos, ang = check(plan, values, (float(P[0, 0]), float(P[0, 1]), float(P[0, 2])),
                             (float(O[0, 0]), float(O[0, 1]), float(O[0, 2])))
        if ok or sing[0]:
            return values, np.array([ok]), (np.array([pos]), np.array([ang]))
        arr = {a: np.array([v]) for a, v in values.items()}
        okv, posv, angv = _redo(kin, P, O, s, current, raw, arr, np.array([True]), np.array([False]),
                                np.array([pos]), np.array([ang]))
        return {a: float(v[0]) for a, v in arr.items()}, okv, (posv, angv)
    with np.errstate(invalid="ignore", over="ignore"):
        ok, pos, ang = check(plan, values, (P[:, 0], P[:, 1], P[:, 2]), (O[:, 0], O[:, 1], O[:, 2]))
    ok = np.asarray(ok, dtype=bool)
    bad = ~ok & ~sing
    if bad.any():
        ok, pos, ang = _redo(kin, P, O, s, current, raw, values, bad, ok, pos, ang)
    return values, ok, (pos, ang)


def _redo(kin, P, O, s, current, raw, values, bad, ok, pos, ang):
    """Rows ``bad`` solved again (in place in ``values``); the check's verdicts updated."""
    idx = np.flatnonzero(bad)
    free = np.array(np.broadcast_to(raw[kin.free_axis], (len(P),)), dtype=float)[idx]
    c0 = np.where(np.isfinite(free) & (condition(kin, O[idx]) < 1 / NEAR_SINGULAR_TOL), free, np.nan)
    q = solve_free(kin, P[idx], O[idx], s, c0)
    redo = _wrapped(kin, q, current, False, len(idx))
    plan = plan_of(kin)
    with np.errstate(invalid="ignore", over="ignore"):
        ok2, pos2, ang2 = check(plan, redo, (P[idx, 0], P[idx, 1], P[idx, 2]), (O[idx, 0], O[idx, 1], O[idx, 2]))
    ok, pos, ang = np.array(ok, dtype=bool), np.array(pos, dtype=float), np.array(ang, dtype=float)
    take = np.asarray(ok2, dtype=bool)          # only what passes replaces the closed form's values
    rows = idx[take]
    for a, v in redo.items():
        values[a][rows] = v[take]
    ok[rows], pos[rows], ang[rows] = ok2[take], pos2[take], ang2[take]
    return ok, pos, ang


def evaluate_branch(kin: Kinematics, P: np.ndarray, O: np.ndarray, s: int, current=None) -> BranchValues:
    """Branch s for validated targets: values (rotary 2 pi-equivalents chosen), the residual
    check (rows failing it solved again, :mod:`drillrivet.runtime.refine`), limit violations,
    feasibility (within every limit and verified) and the selection cost against ``current``
    (mm, deg).

    One target is evaluated on Python floats (the same rules, ~10x cheaper than 1-element
    arrays); the result always holds (N,) arrays.
    """
    machine = kin.machine
    n = len(P)
    one = n == 1
    raw, sing = _raw(kin, P, O, s, current, one)
    values = _wrapped(kin, raw, current, one, n)
    values, verified, residual = _verify(kin, P, O, s, current, one, sing, raw, values)
    violated = {}
    cost = 0.0 if current else None
    col_w = column_weight(machine, current)
    feasible = bool(verified[0]) if one else verified
    for axis, v in values.items():
        lo, hi = machine.limits(axis)
        if one:
            bad = v < lo or v > hi
            feasible = feasible and not bad
        else:
            bad = (v < lo) | (v > hi)
            feasible = feasible & ~bad
        violated[axis] = bad
        if current is not None and axis in current:
            ref = math.radians(current[axis]) if axis in kin.rotary else current[axis]
            w = col_w if axis in machine.columns else 1.0
            cost = cost + w * ((v - ref) / (hi - lo)) ** 2
    for axis, v in machine.locked.items():
        values[axis] = v if one else np.full(n, float(v))
    if one:
        names = list(values)
        vals = np.array([values[a] for a in names])
        values = {a: vals[k:k + 1] for k, a in enumerate(names)}
        violated = {a: np.array([violated[a]]) for a in violated}
        feasible = np.array([feasible])
        cost = None if cost is None else np.array([cost])
    return BranchValues(values, violated, np.asarray(feasible), cost, sing, verified, residual)


def column_weight(machine, current) -> float:
    """The selection-cost weight of each support column given in ``current``: 1/k for k
    columns, so that the columns together weigh as one axis (they all carry the work holder's
    height: a full ``current`` would otherwise count it k times, plus once for its joint).

    >>> from drillrivet.models.machine import load_machine
    >>> column_weight(load_machine(), {"Z1": 0.0, "Z2": 0.0, "Z3": 0.0, "Z4": 0.0, "X": 0.0})
    0.25
    """
    k = sum(1 for a in current or () if a in machine.columns)
    return 1.0 / max(k, 1)                 # no column given: 1.0 (the weight is then unused)


def enumerate_branches(kin: Kinematics, P: np.ndarray, O: np.ndarray, current=None) -> list[BranchValues]:
    """The branch table: :func:`evaluate_branch` for every branch in :data:`BRANCHES`."""
    return [evaluate_branch(kin, P, O, s, current) for s in BRANCHES]


def select(table: list[BranchValues]) -> tuple[np.ndarray, np.ndarray]:
    """(row (N,) index into the table, any_feasible (N,) bool): the chosen branch per target
    (feasible; with a cost, strictly cheaper wins; else the first feasible)."""
    first, second = table[0], table[1]
    if second.cost is None:
        take2 = second.feasible & ~first.feasible
    else:
        take2 = second.feasible & (~first.feasible | (second.cost < first.cost))
    return take2.astype(np.intp), first.feasible | second.feasible


def violations(kin: Kinematics, ev: BranchValues, i: int) -> list[LimitViolation]:
    """The limit violations of target i on a branch, in the checked order, user units."""
    out = []
    m = kin.machine
    for axis, mask in ev.violated.items():
        if mask[i]:
            lo, hi = m.limits(axis)
            rotary = axis in kin.rotary
            out.append(LimitViolation(axis, float(to_user(float(ev.values[axis][i]), rotary=rotary)),
                                      (float(to_user(float(lo), rotary=rotary)),
                                       float(to_user(float(hi), rotary=rotary))), unit_of(rotary=rotary),
                                      virtual=axis not in m.axes))
    return out
