"""The straight-line program of a machine's one-pose residual check (numpy only): the steps of
:func:`drillrivet.runtime.residual_one.check_floats` written out once per machine *structure*
as abstract assignments of names (no number, no joint name in it: the geometry comes as the
data tuple :func:`constants`, the joint values as a sequence in the order of
``Program.inputs``). :mod:`drillrivet.symbolic.codegen_one` prints it into the generated module
as ``residual_one``; :func:`program_key` is the hash the runtime compares with the module's
``RESIDUAL_KEY`` before it uses that function.

Example
-------
>>> from drillrivet.models.machine import load_machine
>>> from drillrivet.runtime.residual import Plan
>>> prog = program(Plan(load_machine()))
>>> prog.inputs[:3], prog.opposed, prog.n_columns
(('X', 'Y1', 'Y2'), True, 4)
"""

from __future__ import annotations

import hashlib
import weakref
from dataclasses import dataclass

from drillrivet.runtime.residual import Plan, _aligned

__all__ = ["Program", "program", "constants", "program_key", "checked_order", "flat"]


# -- the steps of a plan's chains --------------------------------------------------------------
def _flat(chain, inverse=False):
    """(name, kind, data) per joint, kind 0 a prismatic joint along +-e_k, 1 a revolute joint
    about +-e_k, 2 a prismatic and 3 a revolute joint of any other axis; applied to a point last
    joint first (or, inverse, first joint first with negated values)."""
    out = []
    for j in (chain if inverse else list(reversed(chain))):
        al = _aligned(j.w)
        if al is not None:
            k, sign = al
            i, l = (k + 1) % 3, (k + 2) % 3
            out.append((j.name, 1 if j.revolute else 0, (k, i, l, sign, j.a[i], j.a[l])))
        else:
            out.append((j.name, 3 if j.revolute else 2, (j.w, j.a)))
    return out


_FLAT: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def flat(plan: Plan):
    """(tool forward, work inverse, opposed forward or None, work forward) steps (cached)."""
    f = _FLAT.get(plan)
    if f is None:
        ot = plan.opposed_chain
        f = _FLAT[plan] = (_flat(plan.tool), _flat(plan.work, inverse=True),
                           _flat(ot) if ot is not None else None, _flat(plan.work))
    return f



def checked_order(machine) -> tuple[str, ...]:
    """Every axis whose limits are checked (drillrivet.runtime.branches.checked_axes): the
    machine's checked axes, then the support columns not among them."""
    checked = tuple(machine.checked_axes)
    return checked + tuple(c for c in machine.columns if c not in checked)


# -- the straight-line program -----------------------------------------------------------------
@dataclass(frozen=True)
class Program:
    """The one-pose residual of a plan as assignments ``(name, tree)``: a tree is a name or
    ``(op, a, b)`` with op ``+ - *`` (evaluated as written: left operand first), or ``("cos", v)``
    / ``("sin", v)``. Names: ``k<i>`` the constants (:func:`constants`), ``v<i>`` the joint
    values in the order of ``inputs``, ``px py pz dx dy dz`` the target, ``one`` and ``zero``.
    ``returns``: position and direction residual squared, then (with an opposed tool) the
    opposed tool's two, then each column's signed height error. ``n_consts`` constants."""

    inputs: tuple[str, ...]
    lines: tuple
    returns: tuple[str, ...]
    n_consts: int
    opposed: bool
    n_columns: int


class _Builder:
    def __init__(self, index: dict[str, int]):
        self.consts: list[float] = []
        self.lines: list = []
        self.index = index
        self.n = 0
        self.trig: dict = {}

    def const(self, x) -> str:
        self.consts.append(float(x))
        return f"k{len(self.consts) - 1}"

    def let(self, tree) -> str:
        name = f"a{self.n}"
        self.n += 1
        self.lines.append((name, tree))
        return name

    def value(self, joint: str) -> str:
        return f"v{self.index[joint]}"

    def cs(self, joint: str) -> tuple[str, str]:
        i = self.index[joint]
        if i not in self.trig:
            self.lines.append((f"c{i}", ("cos", f"v{i}")))
            self.lines.append((f"s{i}", ("sin", f"v{i}")))
            self.trig[i] = (f"c{i}", f"s{i}")
        return self.trig[i]

    def run(self, steps, P: list, N: list | None, inverse: bool) -> None:
        """:func:`_run_floats` as assignments: P and N (lists of names) replaced in place."""
        for name, kind, d in steps:
            if kind == 0:
                k, _, _, sign, _, _ = d
                P[k] = self.let(("-" if (sign < 0) != inverse else "+", P[k], self.value(name)))
            elif kind == 1:
                k, i, l, sign, ai, al = d
                c, s = self.cs(name)
                neg = (sign < 0) != inverse
                ka, kb = self.const(ai), self.const(al)
                t0, t1 = self.let(("-", P[i], ka)), self.let(("-", P[l], kb))
                P[i], P[l] = self.let(("+", self._rot_a(c, s, t0, t1, neg), ka)), \
                    self.let(("+", self._rot_b(c, s, t0, t1, neg), kb))
                if N is not None:
                    ni, nl = N[i], N[l]
                    N[i], N[l] = self.let(self._rot_a(c, s, ni, nl, neg)), self.let(self._rot_b(c, s, ni, nl, neg))
            elif kind == 2:
                w = [self.const(x) for x in d[0]]
                v = self.value(name)
                for m in range(3):
                    P[m] = self.let(("-" if inverse else "+", P[m], ("*", w[m], v)))
            else:
                w = [self.const(x) for x in d[0]]
                a = [self.const(x) for x in d[1]]
                c, s = self.cs(name)
                u = [self.let(("-", P[m], a[m])) for m in range(3)]
                r = self._rodrigues(w, c, s, u, inverse)
                P[:] = [self.let(("+", r[m], a[m])) for m in range(3)]
                if N is not None:
                    N[:] = [self.let(t) for t in self._rodrigues(w, c, s, list(N), inverse)]

    @staticmethod
    def _rot_a(c, s, t0, t1, neg):      # c t0 - s' t1, s' = -s when neg
        return ("+", ("*", c, t0), ("*", s, t1)) if neg else ("-", ("*", c, t0), ("*", s, t1))

    @staticmethod
    def _rot_b(c, s, t0, t1, neg):      # s' t0 + c t1
        return ("-", ("*", c, t1), ("*", s, t0)) if neg else ("+", ("*", s, t0), ("*", c, t1))

    def _rodrigues(self, w, c, s, v, neg):
        """v + s' (w x v) + (1 - c) w x (w x v), s' = -s when neg: trees per component."""
        k1 = [self.let(("-", ("*", w[1], v[2]), ("*", w[2], v[1]))),
              self.let(("-", ("*", w[2], v[0]), ("*", w[0], v[2]))),
              self.let(("-", ("*", w[0], v[1]), ("*", w[1], v[0])))]
        k2 = [self.let(("-", ("*", w[1], k1[2]), ("*", w[2], k1[1]))),
              self.let(("-", ("*", w[2], k1[0]), ("*", w[0], k1[2]))),
              self.let(("-", ("*", w[0], k1[1]), ("*", w[1], k1[0])))]
        t = self.let(("-", "one", c))
        return [("+", ("-" if neg else "+", v[m], ("*", s, k1[m])), ("*", t, k2[m])) for m in range(3)]

    def sum3(self, a, b):
        return self.let(("+", ("+", ("*", a[0], b[0]), ("*", a[1], b[1])), ("*", a[2], b[2])))


def _inputs(plan: Plan, checked) -> tuple[str, ...]:
    locked = tuple(n for n, _, lk in plan.joint_list if lk is not None)
    return tuple(checked) + locked


def _build(plan: Plan, checked) -> tuple[Program, list[float]]:
    inputs = _inputs(plan, checked)
    b = _Builder({n: i for i, n in enumerate(inputs)})
    fl = flat(plan)
    P = [b.const(x) for x in plan.tool_point]
    N = [b.const(x) for x in plan.tool_axis]
    b.run(fl[0], P, N, False)
    pt, nt = list(P), list(N)
    b.run(fl[1], P, N, True)
    o = [b.const(x) for x in plan.origin]
    T, D = ("px", "py", "pz"), ("dx", "dy", "dz")
    d = [b.let(("-", ("-", P[m], o[m]), T[m])) for m in range(3)]
    e = [b.let(("-", N[m], D[m])) for m in range(3)]
    returns = [b.sum3(d, d), b.sum3(e, e)]
    if plan.opposed is not None:
        _, tip, axis, on = plan.opposed
        P, N = [b.const(x) for x in tip], [b.const(x) for x in axis]
        b.run(fl[2], P, N, False)
        kon = b.const(on)
        d = [b.let(("-", P[m], ("+", pt[m], ("*", kon, nt[m])))) for m in range(3)]
        e = [b.let(("+", N[m], nt[m])) for m in range(3)]
        returns += [b.sum3(d, d), b.sum3(e, e)]
    if plan.columns:
        kd = [b.const(x) for x in plan.direction]
        U = list(kd)
        b.run(fl[1], ["zero"] * 3, U, True)
        T0 = ["zero"] * 3
        b.run(fl[3], T0, None, False)
        dt = b.sum3(T0, kd)
        for name, at0, dat in plan.columns:
            ka = [b.const(x) for x in at0]
            kdat = b.const(dat)
            h = b.let(("+", ("+", ("+", ("*", U[0], ka[0]), ("*", U[1], ka[1])), ("*", U[2], ka[2])),
                       ("-", dt, kdat)))
            returns.append(b.let(("-", b.value(name), h)))
    lines = _live(b.lines, returns)
    return Program(inputs, tuple(lines), tuple(returns), len(b.consts), plan.opposed is not None,
                   len(plan.columns)), b.consts


def _names(tree, out: set) -> None:
    if isinstance(tree, str):
        out.add(tree)
    else:
        for t in tree[1:]:
            _names(t, out)


def _live(lines, returns) -> list:
    """The assignments a returned name depends on (dead ones dropped), in order."""
    need = set(returns)
    keep = []
    for name, tree in reversed(lines):
        if name in need:
            keep.append((name, tree))
            _names(tree, need)
    return keep[::-1]


_PROGRAMS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _cached(plan: Plan):
    hit = _PROGRAMS.get(plan)
    if hit is None:
        hit = _PROGRAMS[plan] = _build(plan, checked_order(plan.machine))
    return hit


def program(plan: Plan) -> Program:
    """The straight-line residual program of a plan (what codegen prints)."""
    return _cached(plan)[0]


def constants(plan: Plan) -> tuple[float, ...]:
    """The program's constants ``k<i>``: the plan's geometry, in the order the program reads it."""
    return tuple(_cached(plan)[1])


def program_key(prog: Program) -> str:
    """A hash of everything the printed function assumes (names, steps, returns; no number)."""
    text = repr((prog.inputs, prog.lines, prog.returns, prog.n_consts, prog.opposed, prog.n_columns))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]
