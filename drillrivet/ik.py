"""Runtime inverse kinematics: the generated closed form plus joint-limit-aware branch selection.

Imports numpy and the generated module only (no sympy).

Branches. The closed form has two roots: s = +1 (A2 = atan2(-dy, +sqrt(dx^2 + dz^2)),
the principal one) and s = -1 (A2 -> pi - A2 paired with B -> B + pi). For each branch every
rotary axis (A1, A2, B) may also take its 2 pi-equivalents; the one inside the limits nearest
the current value (nearest 0 without ``current``) is used.

Feasible: every joint (X, Y1, Y2, Z5, A1, A2 and the bracket's Z, B) and every POGO column
Z1-Z4 within its limits.

Selection: among feasible branches, with ``current`` given, the one minimising
``sum_i ((q_i - current_i) / (hi_i - lo_i))^2`` over the axes present in ``current``
(range-normalised squared distance, so mm and degrees weigh alike); without ``current``, the
principal branch if feasible, else the other one. None feasible -> :class:`JointLimitError`
naming the principal branch's first violated axis.

Example
-------
>>> sol = solve([-3009.117, 533.120, 522.966], [-0.0077771, -0.310949, 0.950395])
>>> round(sol.axes["X"], 3), round(sol.axes["A2"], 4), sol.branch
(-199.387, 18.1164, 1)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Mapping

import numpy as np

from drillrivet import closed_form
from drillrivet.errors import DescriptionError, InvalidTargetError, JointLimitError, SingularNormalError
from drillrivet.models.machine import AXES, Machine, load_machine

#: a normal within this distance of unit length is normalised, else rejected
NORM_TOL = 1e-6
#: sqrt(dx^2 + dz^2) below this: the normal is parallel to the B axis (A2 = +-90 deg)
SINGULAR_TOL = 1e-9
#: residual (mm) of the derived compatibility condition a machine must meet
COMPAT_TOL = 1e-9
#: joints checked against limits, besides the reported axes
ROTARY = ("A1", "A2", "B")
BRANCHES = (1, -1)


@lru_cache(maxsize=1)
def default_machine() -> Machine:
    return load_machine()


def check_machine(machine: Machine) -> dict[str, float]:
    """The closed form's parameters for a machine, after checking it fits the derivation."""
    if machine.structure() != closed_form.STRUCTURE:
        raise DescriptionError(
            "joints", "the machine's structure (joint types, axes, axis points, chains or tool axes) "
            "differs from the one drillrivet/closed_form.py was derived for; derive a closed form for "
            "it with `python -m drillrivet.symbolic.codegen --machine FILE --out MODULE.py`",
            machine.source)
    params = machine.flat_parameters()
    for expr, value in closed_form.compatibility(params):
        if abs(value) > COMPAT_TOL:
            raise DescriptionError(
                "points.P_A1", f"the upper tool cannot reach the bucking bar: {expr} = {value:.6g} mm, "
                "the closed form requires 0 (the coaxial assumption of Eq. 15)", machine.source)
    return params


def _as_targets(point, normal) -> tuple[np.ndarray, np.ndarray]:
    P = np.asarray(point, dtype=float)
    O = np.asarray(normal, dtype=float)
    P2, O2 = np.atleast_2d(P), np.atleast_2d(O)
    if P2.ndim != 2 or P2.shape[1] != 3:
        raise InvalidTargetError(f"point must have 3 components (x, y, z), got shape {P.shape}")
    if O2.ndim != 2 or O2.shape[1] != 3:
        raise InvalidTargetError(f"normal must have 3 components (dx, dy, dz), got shape {O.shape}")
    if P2.shape[0] != O2.shape[0]:
        raise InvalidTargetError(f"{P2.shape[0]} points but {O2.shape[0]} normals")
    return P2, O2


def validate_targets(P: np.ndarray, O: np.ndarray) -> np.ndarray:
    """Check points and normals (N, 3); return the normalised normals. Errors name the target."""
    def where(i):
        return f"target {i}: " if len(P) > 1 else ""

    bad = ~np.isfinite(P).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise InvalidTargetError(f"{where(i)}point has a non-finite component: {P[i].tolist()}", i)
    bad = ~np.isfinite(O).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise InvalidTargetError(f"{where(i)}normal has a non-finite component: {O[i].tolist()}", i)
    norm = np.linalg.norm(O, axis=1)
    bad = norm == 0
    if bad.any():
        i = int(np.argmax(bad))
        raise InvalidTargetError(f"{where(i)}normal is the zero vector", i)
    bad = np.abs(norm - 1) > NORM_TOL
    if bad.any():
        i = int(np.argmax(bad))
        raise InvalidTargetError(
            f"{where(i)}normal has norm {norm[i]:.9g}; expected a unit vector (within {NORM_TOL:g})", i)
    On = O / norm[:, None]
    h = np.hypot(On[:, 0], On[:, 2])
    bad = h < SINGULAR_TOL
    if bad.any():
        i = int(np.argmax(bad))
        raise SingularNormalError(
            f"{where(i)}normal {On[i].tolist()} is parallel to the B axis (y): A2 = +-90 deg and B is "
            f"undetermined (sqrt(dx^2 + dz^2) = {h[i]:.3g} < {SINGULAR_TOL:g})", i)
    return On


def _user(axis: str, value):
    return np.degrees(value) if axis in ROTARY else value


def _checked_axes(machine: Machine) -> tuple[str, ...]:
    return tuple(a for a in ("X", "Y1", "Y2", "Z", "Z1", "Z2", "Z3", "Z4", "Z5", "A1", "A2", "B")
                 if a in machine.joints or a in machine.columns)


@dataclass
class BranchValues:
    values: dict[str, np.ndarray]        # internal units, (N,)
    violated: dict[str, np.ndarray]      # axis -> (N,) bool
    feasible: np.ndarray                 # (N,) bool
    cost: np.ndarray                     # (N,) selection metric


def evaluate_branch(machine, params, P, O, s, current) -> BranchValues:
    """Branch s for validated targets: values (rotary 2 pi-equivalents chosen), limit violations,
    feasibility and the selection cost against ``current`` (mm, deg)."""
    raw = closed_form.inverse(params, P[:, 0], P[:, 1], P[:, 2], O[:, 0], O[:, 1], O[:, 2], s)
    values, violated = {}, {}
    n = len(P)
    cost = np.zeros(n)
    for axis in _checked_axes(machine):
        v = np.broadcast_to(raw[axis], (n,)).astype(float)
        lo, hi = machine.limits(axis)
        if axis in ROTARY:
            # the 2 pi-equivalent inside the limits nearest the reference (current, else 0)
            ref = np.radians(current[axis]) if current and axis in current else 0.0
            k_lo = np.ceil((lo - v) / (2 * np.pi))
            k_hi = np.floor((hi - v) / (2 * np.pi))
            k = np.clip(np.round((ref - v) / (2 * np.pi)), k_lo, np.maximum(k_lo, k_hi))
            v = v + 2 * np.pi * k
        values[axis] = v
        violated[axis] = (v < lo) | (v > hi)
        if current and axis in current:
            ref = np.radians(current[axis]) if axis in ROTARY else current[axis]
            cost += ((v - ref) / (hi - lo)) ** 2
    feasible = ~np.any(np.array(list(violated.values())), axis=0)
    return BranchValues(values, violated, feasible, cost)


def _reasons(machine: Machine, ev: BranchValues, i: int) -> list[str]:
    out = []
    for axis, mask in ev.violated.items():
        if mask[i]:
            lo, hi = machine.limits(axis)
            unit = "deg" if axis in ROTARY else "mm"
            out.append(f"{axis} = {_user(axis, ev.values[axis][i]):.6g} {unit} outside "
                       f"[{_user(axis, lo):g}, {_user(axis, hi):g}] {unit}")
    return out


def _check_current(current: Mapping[str, float] | None) -> dict[str, float] | None:
    if current is None:
        return None
    out = {}
    for k, v in current.items():
        if k not in AXES:
            raise InvalidTargetError(f"current: unknown axis {k!r} (axes: {', '.join(AXES)})")
        try:
            fv = float(v)
        except (TypeError, ValueError):
            raise InvalidTargetError(f"current: axis {k} is not a number: {v!r}") from None
        if not math.isfinite(fv):
            raise InvalidTargetError(f"current: axis {k} is not finite: {v!r}")
        out[k] = fv
    return out


@dataclass(frozen=True)
class Branch:
    """One root of the closed form: its axis values (mm, deg), feasibility and reasons."""

    branch: int
    axes: dict[str, float]
    feasible: bool
    reasons: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class Solution:
    """The chosen branch (``axes``: mm and degrees) and every branch with its verdict."""

    axes: dict[str, float]
    branch: int
    branches: list[Branch]
    q: dict[str, float]                 # joints and columns, mm and radians (incl. bracket Z)
    point: np.ndarray
    normal: np.ndarray                  # normalised

    def __getitem__(self, axis: str) -> float:
        return self.axes[axis]


@dataclass(frozen=True)
class BatchSolution:
    """Chosen values for N targets: ``axes[name]`` arrays (mm, deg); ``branch`` (N,) of +-1."""

    axes: dict[str, np.ndarray]
    branch: np.ndarray
    q: dict[str, np.ndarray]

    def as_array(self) -> np.ndarray:
        """(N, 11) in the order of :data:`drillrivet.models.machine.AXES`."""
        return np.column_stack([self.axes[a] for a in AXES])


def _select(machine, params, P, O, current):
    evs = {s: evaluate_branch(machine, params, P, O, s, current) for s in BRANCHES}
    n = len(P)
    chosen = np.zeros(n, dtype=int)
    best = np.full(n, np.inf)
    for s in BRANCHES:                      # principal first: ties keep it
        ev = evs[s]
        score = ev.cost if current else np.zeros(n)
        take = ev.feasible & (score < best)
        chosen[take] = s
        best[take] = score[take]
    return evs, chosen


def _raise_infeasible(machine, evs, i, index=None):
    branches = [Branch(s, {}, False, _reasons(machine, evs[s], i)) for s in BRANCHES]
    first = next(a for a, m in evs[1].violated.items() if m[i])
    lo, hi = machine.limits(first)
    unit = "deg" if first in ROTARY else "mm"
    raise JointLimitError(first, float(_user(first, evs[1].values[first][i])),
                          (float(_user(first, lo)), float(_user(first, hi))), unit, branches, index)


def solve(point, normal, machine: Machine | None = None,
          current: Mapping[str, float] | None = None) -> Solution:
    """Axis values for a rivet point and unit normal given in the bracket frame (mm).

    ``current``: the machine's present axis values (mm, degrees; any subset of the axes), used
    to choose among feasible branches and rotary 2 pi-equivalents.
    """
    machine = machine or default_machine()
    params = check_machine(machine)
    P, O = _as_targets(point, normal)
    if len(P) != 1:
        raise InvalidTargetError("solve takes one target; use solve_batch for several")
    O = validate_targets(P, O)
    cur = _check_current(current)
    evs, chosen = _select(machine, params, P, O, cur)
    branches = []
    for s in BRANCHES:
        ev = evs[s]
        axes = {a: float(_user(a, ev.values[a][0])) for a in AXES}
        branches.append(Branch(s, axes, bool(ev.feasible[0]), _reasons(machine, ev, 0)))
    if chosen[0] == 0:
        _raise_infeasible(machine, evs, 0)
    s = int(chosen[0])
    ev = evs[s]
    q = {a: float(v[0]) for a, v in ev.values.items()}
    return Solution(dict(next(b.axes for b in branches if b.branch == s)), s, branches, q, P[0], O[0])


def solve_batch(points, normals, machine: Machine | None = None,
                current: Mapping[str, float] | None = None) -> BatchSolution:
    """Vectorised :func:`solve` over N targets ((N, 3) arrays), same selection rules.

    The first infeasible or invalid target raises its typed error with ``index`` set.
    """
    machine = machine or default_machine()
    params = check_machine(machine)
    P, O = _as_targets(points, normals)
    O = validate_targets(P, O)
    cur = _check_current(current)
    evs, chosen = _select(machine, params, P, O, cur)
    bad = chosen == 0
    if bad.any():
        i = int(np.argmax(bad))
        _raise_infeasible(machine, evs, i, index=i)
    q = {}
    for a in evs[1].values:
        q[a] = np.where(chosen == 1, evs[1].values[a], evs[-1].values[a])
    axes = {a: _user(a, q[a]) for a in AXES}
    return BatchSolution(axes, chosen, q)
