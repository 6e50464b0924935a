"""The single-pose emission of a six-axis robot's module (:func:`_render_one`, called by
:func:`drillrivet.symbolic.families.codegen6r.render_robot`): ``inverse_one(p, R, t)`` on Python
floats, every branch unrolled; with the program as it is printed (:func:`_plan`, shared with the
numpy form), the sympy functions it is printed with and the scalar printer.

>>> import sympy as sp
>>> from drillrivet.symbolic.families.codegen6r_one import Hyp0, SinG, _ScalarPrinter
>>> x, y, h = sp.symbols("x y h", real=True)
>>> _ScalarPrinter().doprint(Hyp0(x, y))
'(x*x + y*y)**0.5'
>>> _ScalarPrinter().doprint(SinG(y, h))
'(y/h if h > 0.0 else 0.0)'
"""

from __future__ import annotations

import itertools
import re

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from drillrivet.symbolic.families.sixr import SG, RobotDerivation, Where

__all__ = ["ALGEBRAIC_LEVEL", "Hyp0", "IsZero", "InvZ", "CosG", "SinG"]

#: the cosine and sine of an angle computed on 2**ALGEBRAIC_LEVEL or more branches (the last
#: root's: 8 of them) are x / r and y / r of its atan2 arguments, not cos / sin; the earlier
#: angles keep cos / sin (q1..q3 and the wrist's matrix to the last bit as before: at an exactly
#: singular wrist its entry is +-1 to the last bit and the wrist angle exactly 0)
ALGEBRAIC_LEVEL = 3


class Hyp0(sp.Function):
    """sqrt(x**2 + y**2) of an angle's atan2 arguments (x, y)."""

    nargs = 2


class IsZero(sp.Function):
    """h == 0 (numpy form: a bool array added to floats as 0 / 1)."""

    nargs = 1


class InvZ(sp.Function):
    """1 / (h + z), z = (h == 0): the guarded reciprocal of a radius (numpy form)."""

    nargs = 2


class CosG(sp.Function):
    """x / h, 1 where h = 0 (cos atan2(y, x) = x / |(x, y)|; atan2(0, 0) = 0); scalar form."""

    nargs = 2


class SinG(sp.Function):
    """y / h, 0 where h = 0; scalar form."""

    nargs = 2


class _ScalarPrinter(PythonCodePrinter):
    """Python floats: atan2 from math (the module's only math import); square roots as ** 0.5;
    squares as products."""

    def __init__(self):
        super().__init__({"fully_qualified_modules": False})

    def _print_Sqrt0(self, e):
        a = self._print(e.args[0])
        return f"({a} if {a} > 0.0 else 0.0)**0.5"

    def _print_Where(self, e):
        return f"({self._print(e.args[1])} if {self._print(e.args[0])} else {self._print(e.args[2])})"

    def _print_Hyp0(self, e):
        x, y = (self._print(a) for a in e.args)
        return f"({x}*{x} + {y}*{y})**0.5"

    def _print_CosG(self, e):
        x, h = (self._print(a) for a in e.args)
        return f"({x}/{h} if {h} > 0.0 else 1.0)"

    def _print_SinG(self, e):
        y, h = (self._print(a) for a in e.args)
        return f"({y}/{h} if {h} > 0.0 else 0.0)"

    def _print_Pow(self, e, rational=False):
        if e.exp == 2 and e.base.is_Symbol:
            b = self._print(e.base)
            return f"{b}*{b}"
        return super()._print_Pow(e, rational)

    def doprint(self, expr, *args, **kwargs):     # math's cos and sin as imported: mcos, msin
        text = super().doprint(expr, *args, **kwargs).replace("math.", "")
        return re.sub(r"(?<![\w.])(cos|sin)\(", r"m\1(", text)


def _plan(d: RobotDerivation, form: str) -> list:
    """The program as it is printed: (symbol, expression) in order, with flags as ('ls', name,
    disc, scale) / ('sing', wsin) items; every angle's cosine and sine from its atan2 arguments
    (numpy form: a guarded reciprocal, scalar form: guarded quotients); what no output needs
    dropped."""
    prog = d.program
    ls_after = {disc: (name, scale) for name, disc, scale in prog.ls_flags}
    sing_after = {e: name for name, e in prog.sing_flags}
    angles = {}                                    # q -> (y, x, free flag or None)
    items = []
    free_sym = sp.Symbol("free", real=True)
    level: dict = {x: i + 1 for i, x in enumerate(SG)}
    for sym, e in prog.assignments:
        level[sym] = max((level.get(x, 0) for x in e.free_symbols), default=0)
        if (isinstance(e, Where) or isinstance(e, sp.atan2)) and level[sym] >= ALGEBRAIC_LEVEL:
            at = e.args[2] if isinstance(e, Where) else e
            flag = e.args[0] if isinstance(e, Where) else None
            y, x = at.args
            name = str(sym)
            ys = y if y.is_Symbol else sp.Symbol(f"y_{name}", real=True)
            xs = x if x.is_Symbol else sp.Symbol(f"x_{name}", real=True)
            items += [(a, b) for a, b in ((ys, y), (xs, x)) if a is not b]
            at = sp.atan2(ys, xs)
            items.append((sym, Where(flag, 0, at) if flag is not None else at))
            hs = sp.Symbol(f"h_{name}", real=True)
            items.append((hs, Hyp0(xs, ys)))
            if form == "numpy":
                zs, ins = sp.Symbol(f"z_{name}", real=True), sp.Symbol(f"i_{name}", real=True)
                items += [(zs, IsZero(hs)), (ins, InvZ(hs, zs))]
                cos_e, sin_e = (xs + zs) * ins, ys * ins
            else:
                cos_e, sin_e = CosG(xs, hs), SinG(ys, hs)
            if flag is not None:
                cos_e, sin_e = Where(flag, 1, cos_e), Where(flag, 0, sin_e)
            angles[sym] = (cos_e, sin_e)
            continue
        if isinstance(e, (sp.cos, sp.sin)) and e.args[0] in angles:
            items.append((sym, angles[e.args[0]][0 if isinstance(e, sp.cos) else 1]))
        else:
            items.append((sym, e))
        if sym in ls_after:
            name, scale = ls_after[sym]
            items.append(("ls", sp.Symbol(name), sym, scale))
        if sym in sing_after:
            items.append(("sing", sym))
    # dead code: keep what the outputs, flags and their dependencies need
    need = {sp.Symbol(f"q{i}", real=True) for i in range(1, 7)}
    for it in items:
        if it[0] == "ls":
            need |= {it[2]} | set(sp.sympify(it[3]).free_symbols)
        elif it[0] == "sing":
            need.add(it[1])
    kept = []
    for it in reversed(items):
        if isinstance(it[0], str):
            kept.append(it)
            continue
        sym, e = it
        if sym in need or (sym == free_sym):
            kept.append(it)
            need |= e.free_symbols
    kept.reverse()
    return kept


def _render_one(d: RobotDerivation) -> list[str]:
    """inverse_one(p, R, t): one pose in Python floats, every branch unrolled (a value is
    computed once per sign prefix it depends on: 1, 2, 4 or 8 times), the signs folded in."""
    pr = _ScalarPrinter()
    prog = d.program
    items = _plan(d, "scalar")
    level: dict = {s: i + 1 for i, s in enumerate(SG)}
    assigned = {str(it[0]) for it in items if not isinstance(it[0], str)} | {"sing", "free"}

    def lev(e) -> int:
        return max((level.get(x, 0) for x in sp.sympify(e).free_symbols), default=0)

    def tag(prefix) -> str:
        return "_" + "".join("P" if s > 0 else "M" for s in prefix) if prefix else ""

    def name(sym, prefix) -> str:
        return f"{sym}{tag(prefix[:level.get(sym, 0)])}"

    def subs(e, prefix):
        m = {}
        for x in sp.sympify(e).free_symbols:
            if x in SG:
                m[x] = sp.Integer(int(prefix[SG.index(x)]))
            elif level.get(x, 0):
                m[x] = sp.Symbol(name(x, prefix), real=True)
        return sp.sympify(e).xreplace(m)

    out = ["\n\ndef inverse_one(p, R, t):",
           '    """One pose in Python floats: (Q, LS, SING) as inverse_all gives them, as lists: Q one',
           '    tuple of joint values per branch, LS and SING one bool per branch."""',
           "    (R00, R01, R02), (R10, R11, R12), (R20, R21, R22) = asarray(R, dtype=float64).tolist()",
           "    tx, ty, tz = asarray(t, dtype=float64).tolist()"]
    out += [f"    {name} = p[{name!r}]" for name in d.parameters]
    free_sym, sing_sym = sp.Symbol("free", real=True), sp.Symbol("sing", real=True)
    for it in items:
        if it[0] == "ls":
            L = max(lev(it[2]), lev(it[3]))
            level[it[1]] = L
            for pre in itertools.product((1, -1), repeat=L):
                out.append(f"    {name(it[1], pre)} = {name(it[2], pre)} < -LS_TOL * {pr.doprint(subs(it[3], pre))}")
            continue
        if it[0] == "sing":
            L = lev(it[1])
            level[free_sym] = level[sing_sym] = L
            for pre in itertools.product((1, -1), repeat=L):
                w = name(it[1], pre)
                out.append(f"    {name(sing_sym, pre)} = {w} < SING_TOL")
                out.append(f"    {name(free_sym, pre)} = {w} < FREE_TOL")
            continue
        sym, e = it
        L = lev(e)
        level[sym] = L
        for pre in itertools.product((1, -1), repeat=L):
            nm = name(sym, pre)
            if L and nm in assigned:
                raise AssertionError(f"unrolled name {nm} clashes with a program symbol")
            out.append(f"    {nm} = {pr.doprint(subs(e, pre))}")
    ls_syms = [sp.Symbol(n_) for n_, _, _ in prog.ls_flags]
    rows, flags, sings = [], [], []
    for b in d.branches:
        rows.append("(" + ", ".join(name(sp.Symbol(f"q{i}", real=True), b) for i in range(1, 7)) + ")")
        flags.append(" | ".join(name(x, b) for x in ls_syms))
        sings.append(name(sing_sym, b))
    out.append("    Q = [" + ",\n         ".join(rows) + "]")
    out.append("    LS = [" + ",\n          ".join(flags) + "]")
    out.append("    SING = [" + ", ".join(sings) + "]")
    out.append("    return Q, LS, SING")
    return out
