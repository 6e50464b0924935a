"""The symbolic proof of a formula that holds numerically: the difference simplifies to 0."""

from __future__ import annotations

import sympy as sp

from drillrivet.symbolic.check_eval import BoundFormula, sym
from drillrivet.symbolic.check_model import CheckModel

__all__ = ["MAX_OPS", "symbolic_holds"]

MAX_OPS = 600


def _target_level(cm: CheckModel, s: int) -> dict[sp.Symbol, sp.Expr]:
    env = dict(cm.sign_subs(s))
    out = {}
    for n, e in cm.assignments:
        v = e.xreplace(env)
        env[sym(n)] = v
        out[sym(n)] = v
    return out


def _is_zero(e: sp.Expr, angle: bool) -> bool:
    if sp.count_ops(e) > MAX_OPS:
        return False
    try:
        z = sp.simplify(e)
    except Exception:   # noqa: BLE001 - sympy may fail on exotic input: then inconclusive
        return False
    if z == 0:
        return True
    if angle:
        k = sp.simplify(z / (2 * sp.pi))
        return bool(k.is_integer)
    return False


def symbolic_holds(b: BoundFormula) -> bool:
    """The difference simplifies to 0: IK formulas on each of their branches and both
    half-spaces of the unit normal, FK formulas for every pose."""
    cm = b.cm
    if cm.kind == "robot":      # a program of subproblems: inlined, beyond simplification
        return False
    if b.f.output:
        dep = {sym(k): v for k, v in cm.dependent.items()}
        e = b.expr
        for _ in range(len(dep) + 1):
            e2 = e.xreplace(dep)
            if e2 == e:
                break
            e = e2
        if {str(x) for x in e.free_symbols} - set(cm.independent):
            return False
        return _is_zero(sp.expand(e - cm.outputs[b.f.output]), False)
    dx, dy, dz = (sym(k) for k in ("dx", "dy", "dz"))
    for s in b.branches:
        tl = _target_level(cm, s)
        diff = b.expr.xreplace(tl) - tl[sym(b.f.axis)]
        for sigma in (1, -1):
            if not _is_zero(diff.xreplace({dz: sigma * sp.sqrt(1 - dx**2 - dy**2)}), b.angle):
                return False
    return True
