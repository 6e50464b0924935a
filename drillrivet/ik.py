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


_CHECKED: dict[int, tuple[Machine, dict[str, float]]] = {}


def check_machine(machine: Machine) -> dict[str, float]:
    """The closed form's parameters for a machine, after checking it fits the derivation.

    The result is cached per machine object (a Machine is immutable).
    """
    hit = _CHECKED.get(id(machine))
    if hit is not None and hit[0] is machine:
        return hit[1]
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
    if len(_CHECKED) > 64:
        _CHECKED.clear()
    _CHECKED[id(machine)] = (machine, params)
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
class Evaluated:
    """Both branches for N validated targets; row 0 is s = +1, row 1 is s = -1."""

    values: dict[str, np.ndarray]        # axis -> (2, N), internal units
    violated: dict[str, np.ndarray]      # axis -> (2, N) bool
    feasible: np.ndarray                 # (2, N) bool
    cost: np.ndarray                     # (2, N) selection metric (0 without current)


_S = np.array([[1.0], [-1.0]])           # BRANCHES as a column, broadcast against (N,)


def evaluate(machine: Machine, params, P: np.ndarray, O: np.ndarray, current=None) -> Evaluated:
    """Both branches: values (rotary 2 pi-equivalents chosen), limit violations, feasibility
    and the selection cost against ``current`` (mm, deg)."""
    raw = closed_form.inverse(params, P[:, 0], P[:, 1], P[:, 2], O[:, 0], O[:, 1], O[:, 2], _S)
    shape = (2, len(P))
    values, violated = {}, {}
    cost = np.zeros(shape)
    for axis in _checked_axes(machine):
        v = np.broadcast_to(raw[axis], shape)
        lo, hi = machine.limits(axis)
        has_ref = current is not None and axis in current
        if axis in ROTARY:
            # the 2 pi-equivalent inside the limits nearest the reference (current, else 0)
            ref = math.radians(current[axis]) if has_ref else 0.0
            k_lo = np.ceil((lo - v) * _INV_2PI)
            k_hi = np.floor((hi - v) * _INV_2PI)
            k = np.clip(np.round((ref - v) * _INV_2PI), k_lo, np.maximum(k_lo, k_hi))
            v = v + _2PI * k
        values[axis] = v
        violated[axis] = (v < lo) | (v > hi)
        if has_ref:
            ref = math.radians(current[axis]) if axis in ROTARY else current[axis]
            cost += ((v - ref) / (hi - lo)) ** 2
    feasible = ~np.logical_or.reduce(list(violated.values()))
    return Evaluated(values, violated, feasible, cost)


_2PI = 2 * math.pi
_INV_2PI = 1 / _2PI


def _reasons(machine: Machine, ev: Evaluated, b: int, i: int) -> list[str]:
    out = []
    for axis, mask in ev.violated.items():
        if mask[b, i]:
            lo, hi = machine.limits(axis)
            unit = "deg" if axis in ROTARY else "mm"
            out.append(f"{axis} = {_user(axis, ev.values[axis][b, i]):.6g} {unit} outside "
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


def _select(ev: Evaluated) -> np.ndarray:
    """Row index (0: s = +1, 1: s = -1) of the chosen branch per target, -1 where none is feasible.

    Lowest cost among feasible rows; ties (and no ``current``: all costs 0) keep the principal.
    """
    score = np.where(ev.feasible, ev.cost, np.inf)
    row = np.argmin(score, axis=0)
    row[~ev.feasible.any(axis=0)] = -1
    return row


def _raise_infeasible(machine: Machine, ev: Evaluated, i: int, index=None):
    branches = [Branch(s, {}, False, _reasons(machine, ev, b, i)) for b, s in enumerate(BRANCHES)]
    first = next(a for a, m in ev.violated.items() if m[0, i])
    lo, hi = machine.limits(first)
    unit = "deg" if first in ROTARY else "mm"
    raise JointLimitError(first, float(_user(first, ev.values[first][0, i])),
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
    ev = evaluate(machine, params, P, O, _check_current(current))
    row = int(_select(ev)[0])
    branches = [Branch(s, {a: float(_user(a, ev.values[a][b, 0])) for a in AXES},
                       bool(ev.feasible[b, 0]), _reasons(machine, ev, b, 0))
                for b, s in enumerate(BRANCHES)]
    if row < 0:
        _raise_infeasible(machine, ev, 0)
    q = {a: float(v[row, 0]) for a, v in ev.values.items()}
    return Solution(dict(branches[row].axes), BRANCHES[row], branches, q, P[0], O[0])


#: rows per chunk in solve_batch: keeps the temporaries of the closed form in cache
CHUNK = 4096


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
    n = len(P)
    axes_q = _checked_axes(machine)
    q = {a: np.empty(n) for a in axes_q}
    branch = np.empty(n, dtype=np.int8)
    cols = np.arange(min(CHUNK, n))
    for i0 in range(0, n, CHUNK):
        sl = slice(i0, min(i0 + CHUNK, n))
        ev = evaluate(machine, params, P[sl], O[sl], cur)
        row = _select(ev)
        if (row < 0).any():
            i = int(np.argmax(row < 0))
            _raise_infeasible(machine, ev, i, index=i0 + i)
        c = cols[:len(row)]
        for a in axes_q:
            q[a][sl] = ev.values[a][row, c]
        branch[sl] = 1 - 2 * row
    axes = {a: _user(a, q[a]) for a in AXES}
    return BatchSolution(axes, branch, q)
