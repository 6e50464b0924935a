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

from drillrivet.foundation.errors import InvalidTargetError, JointLimitError, ResidualError, SingularNormalError
from drillrivet.models.machine import Machine
from drillrivet.foundation.rotations import axis_label
from drillrivet.runtime.branches import (BRANCHES, NEAR_SINGULAR_TOL, SINGULAR_TOL, BranchValues,
                                         enumerate_branches, equivalent, evaluate_branch,
                                         select, singular_mask, violations)
from drillrivet.runtime.residual import DIRECTION_TOL, POSITION_TOL  # noqa: F401
from drillrivet.runtime.solve_one import _one_pose, _raw
# solve_batch: vectorised solve over N targets, same selection rules (the fused batch path)
from drillrivet.runtime.batch import solve_batch
from drillrivet.runtime.batch_result import BatchSolution, _unit_key
from drillrivet.runtime.failures import (Branch, _residual_text, convention_hint, nearest_violation,  # noqa: F401
                                         unreachable_error)
from drillrivet.runtime.failures import check_reachable as _check_reachable
from drillrivet.runtime.failures import raise_infeasible as _raise_infeasible
from drillrivet.runtime.targets import (_NORM2_HI, _NORM2_LO, CHUNK, NORM_TOL, NORMALIZE_TOL,  # noqa: F401
                                        as_targets as _as_targets, check_current, validate_targets)
from drillrivet.runtime.modules import Kinematics, kinematics
from drillrivet.runtime.reasons import LimitViolation
from drillrivet.io.strict import MAX_ABS
from drillrivet.foundation.units import to_user

__all__ = ["Branch", "Solution", "BatchSolution", "solve", "solve_batch", "kernel_batch",
           "validate_targets", "check_current", "NORM_TOL", "NORMALIZE_TOL", "CHUNK"]

_check_current = check_current


@dataclass(frozen=True)
class Solution:
    """The chosen branch (``axes``: mm and degrees, the machine's reported axes) and every
    branch with its verdict. ``q``: the internal joint vector (every joint and column, mm and
    radians). ``singular``: the target direction is along the free axis ``free_axis``, which
    kept its current value (0 without ``current``). ``near_singular``: the direction is within
    NEAR_SINGULAR_TOL rad of the free axis (solved, and checked, but the free axis moves by
    ``condition`` rad per rad of direction: ``condition`` = 1 / |normal x free axis|, inf at a
    singular direction). Every solution returned reproduces the target by the forward
    kinematics (:mod:`drillrivet.runtime.residual`)."""

    axes: dict[str, float]
    branch: int
    #: every branch (computed on first use where the chosen one did not need them)
    _branches: object = field(repr=False)
    q: dict[str, float] = field(default_factory=dict)
    point: np.ndarray = None
    normal: np.ndarray = None           # normalised
    singular: bool = False
    free_axis: str | None = None
    units: Mapping[str, str] = field(default_factory=dict)   # axis -> "mm" or "deg"
    near_singular: bool = False
    condition: float = 1.0

    @property
    def branches(self) -> list[Branch]:
        """Every branch of the closed form with its verdict (feasible, violations, verified)."""
        b = self._branches
        if callable(b):
            b = b()
            object.__setattr__(self, "_branches", b)
        return b

    def __getitem__(self, axis: str) -> float:
        return self.axes[axis]

    def __repr__(self) -> str:
        from drillrivet.foundation.display import num

        ax = ", ".join(f"{a}={num(v)} {self.units.get(a, '')}".rstrip() for a, v in self.axes.items())
        sing = f", singular: {self.free_axis} kept" if self.singular else ""
        return f"Solution({ax}; branch {self.branch:+d}{sing})"

    def _repr_html_(self) -> str:
        from drillrivet.foundation.display import html_table, num, vec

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
                "near_singular": self.near_singular, "condition": _finite_or_none(self.condition),
                "branches": [{"branch": b.branch, "feasible": b.feasible, "axes": keyed(b.axes),
                              "reasons": b.reasons, "violations": [v.as_dict() for v in b.violations]}
                             for b in self.branches]}


def _finite_or_none(x: float):
    """JSON has no inf: a singular direction's condition number is written as null."""
    return float(x) if math.isfinite(x) else None


_UNITS: dict = {}


def _units(kin: Kinematics, axes) -> dict[str, str]:
    hit = _UNITS.get(id(kin))
    if hit is None or hit[0] is not kin:
        hit = _UNITS[id(kin)] = (kin, {a: "deg" if a in kin.rotary else "mm" for a in axes})
    return dict(hit[1])


def _user_value(kin: Kinematics, axis: str, v):
    return to_user(v, rotary=axis in kin.rotary)


def _keep_current(kin: Kinematics, axes: dict, values: dict, cur) -> None:
    """At a singular direction the free axis of solve's one target reports the current value
    exactly (no degree -> radian -> degree round off), where its internal value is that value."""
    a = kin.free_axis
    if cur is None or a not in cur or a not in axes:
        return
    if float(values[a][0]) == math.radians(cur[a]):
        axes[a] = float(cur[a])


#: the last (machine, Kinematics) of solve(): one pose at a time for the same machine skips the
#: weak-keyed cache's lookup (a weakref per call)
_LAST: list = [None, None]
_MAX_ABS = MAX_ABS


def _kinematics(machine):
    kin = kinematics(machine)
    _LAST[0], _LAST[1] = machine, kin
    return kin


def _floats3(x):
    """Three Python floats of a list, tuple or (3,) float64 array of numbers each finite and
    within ``MAX_ABS``, else None (the general validation then decides, with its message)."""
    t = type(x)
    if t is list or t is tuple:                     # three Python floats: the common case
        if len(x) == 3:
            a, b, c = x
            if type(a) is float and type(b) is float and type(c) is float:
                if -_MAX_ABS <= a <= _MAX_ABS and -_MAX_ABS <= b <= _MAX_ABS and -_MAX_ABS <= c <= _MAX_ABS:
                    return [a, b, c]
                return None                         # NaN, inf, beyond the bound
    if t is np.ndarray:
        if x.shape == (3,) and x.dtype == np.float64:
            out = x.tolist()
        else:
            return None
    elif (t is list or t is tuple) and len(x) == 3:
        out = []
        for v in x:
            tv = type(v)
            if tv is float or tv is np.float64:
                out.append(float(v))
            elif tv is int and -_MAX_ABS <= v <= _MAX_ABS:
                out.append(float(v))
            else:
                return None
    else:
        return None
    for v in out:
        if not -_MAX_ABS <= v <= _MAX_ABS:          # NaN, inf, beyond the bound
            return None
    return out


def solve(point, normal, machine: Machine, current: Mapping[str, float] | None = None, *,
          normalize: bool = False) -> Solution:
    """Axis values for a target point and unit direction given in the work frame (mm).

    ``current``: the machine's present axis values (mm, degrees; any subset of the reported
    axes), used to choose among feasible branches and rotary 2 pi-equivalents, and kept by the
    free axis at a singular direction. Every solution returned is checked by the forward
    kinematics; a target no branch reproduces is a :class:`ResidualError`.

    One target given as three numbers each is validated, solved, checked and selected on Python
    floats (the principal branch first; the other one is computed when needed or when
    ``Solution.branches`` is read); the rules and doubles are those of the general path.
    """
    kin = _LAST[1] if _LAST[0] is machine else _kinematics(machine)
    p, o = _floats3(point), _floats3(normal)
    if p is not None and o is not None and current is None:
        sol = _solve_one(kin, p, o)
        if sol is not None:
            return sol
    return _solve(kin, point, normal, current, normalize)


_2PI = 2 * math.pi
_SING2 = SINGULAR_TOL ** 2


def _solve_one(kin: Kinematics, p, o):
    """solve() on floats, without ``current``: the principal branch when it is verified and
    feasible and the direction not along the free axis, else None (the general path decides)."""
    px, py, pz = p
    dx, dy, dz = o
    n2 = (dx * dx + dz * dz) + dy * dy          # einsum's order (validate_targets), bit for bit
    if not (_NORM2_LO <= n2 <= _NORM2_HI and math.isfinite(px + py + pz)):
        return None
    r = math.sqrt(n2)
    dx, dy, dz = dx / r, dy / r, dz / r
    t = kin.__dict__.get("_one_pose") or _one_pose(kin)
    k0, k1, k2 = t.free
    c0, c1, c2 = dy * k2 - dz * k1, dz * k0 - dx * k2, dx * k1 - dy * k0
    off2 = (c0 * c0 + c2 * c2) + c1 * c1
    if off2 < _SING2:
        return None
    raw = _raw(kin, t, px, py, pz, dx, dy, dz)
    if raw is None:
        return None
    values = []
    for v, (lo, hi, rot) in zip(raw, t.limits):
        v = float(v)
        if rot:
            if rot == 1:                    # equivalent(v, lo, hi, None) for a range < 2 pi, inlined
                if v == v:
                    w = lo + (v - lo) % _2PI
                    if w <= hi:
                        v = w
            else:
                v = equivalent(v, lo, hi, None)
        if not lo <= v <= hi:               # a NaN fails too
            return None
        values.append(v)
    if not t.check(values, (px, py, pz), (dx, dy, dz))[0]:
        return None
    q = dict(zip(t.checked, values)) if t.q_index is None else {a: values[i] for a, i in t.q_index}
    for axis, v in t.locked:
        q[axis] = v
    axes = {a: (math.degrees(values[i]) if rot else values[i]) for a, i, rot in t.reported}
    PO = np.array((px, py, pz, dx, dy, dz))     # one array, the point and the normal its halves
    P, O = PO[:3], PO[3:]

    def table():
        return _branch_table(kin, P[None], O[None], None)

    cond = 1.0 / math.sqrt(off2)
    # the dataclass's __init__ sets 11 frozen fields one object.__setattr__ at a time (~2 us):
    # the same fields, in one update of a fresh instance's __dict__
    sol = object.__new__(Solution)
    sol.__dict__.update(axes=axes, branch=1, _branches=table, q=q, point=P, normal=O, singular=False,
                        free_axis=None, units=dict(t.units),
                        near_singular=cond > 1.0 / NEAR_SINGULAR_TOL, condition=cond)
    return sol


def _branch_table(kin, P, O, cur, table=None) -> list[Branch]:
    table = table or enumerate_branches(kin, P, O, cur)
    axes = kin.machine.axes
    return [Branch(s, {a: float(_user_value(kin, a, ev.values[a][0])) for a in axes},
                   bool(ev.feasible[0]), violations(kin, ev, 0),
                   {a: float(v[0]) for a, v in ev.values.items()}, bool(ev.verified[0]),
                   (float(ev.residual[0][0]), float(ev.residual[1][0])))
            for s, ev in zip(BRANCHES, table)]


def _solve(kin: Kinematics, point, normal, current, normalize) -> Solution:
    """solve() by the general path (1-element arrays; any input the validation accepts)."""
    machine = kin.machine
    P, O = _as_targets(point, normal)
    if len(P) != 1:
        raise InvalidTargetError("solve takes one target; use solve_batch for several")
    O = validate_targets(P, O, batch=False, normalize=normalize)
    cur = _check_current(machine, current)
    with np.errstate(invalid="ignore"):
        table = enumerate_branches(kin, P, O, cur)
    err = _check_reachable(kin, table, O)
    if err is not None:
        raise err
    axes = machine.axes
    branches = _branch_table(kin, P, O, cur, table)
    row, ok = select(table)
    if not ok[0]:
        _raise_infeasible(kin, table, 0, O)
    r = int(row[0])
    if table[r].singular[0]:
        for b, ev in zip(branches, table):
            _keep_current(kin, b.axes, ev.values, cur)
    q = {a: float(v[0]) for a, v in table[r].values.items()}
    sing = bool(table[r].singular[0])
    c = np.cross(O[0], kin.free_vector)
    off = float(np.sqrt(c @ c))
    cond = 1.0 / off if off > 0 else math.inf
    return Solution(dict(branches[r].axes), BRANCHES[r], branches, q, P[0], O[0], sing,
                    kin.free_axis if sing else None, _units(kin, axes), off < NEAR_SINGULAR_TOL, cond)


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
