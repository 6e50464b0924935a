"""How a printed formula is wrong, where a class applies: undefined, the other branch,
atan2's arguments swapped or negated, a constant offset, a term's sign flipped, a missing or an
extra term (else the terms that differ)."""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np
import sympy as sp

from drillrivet.symbolic.check_eval import (BoundFormula, all_close, angle_diff, branch_text, env_at, fmt_expr,
                                            numeric, sym)
from drillrivet.symbolic.check_model import CheckModel
from drillrivet.symbolic.check_parse import TOL
from drillrivet.symbolic.check_targets import Targets

__all__ = ["compared", "diagnose"]


def _aliases(cm: CheckModel, env: Mapping[str, np.ndarray]) -> dict[sp.Symbol, sp.Symbol]:
    """Axes equal to an earlier axis on every target (A1 = A2, Z1 = Z): mapped to it."""
    out: dict[sp.Symbol, sp.Symbol] = {}
    names = list(cm.axes)
    for i, a in enumerate(names):
        for b in names[:i]:
            if sym(b) in out:
                continue
            angle = a in cm.rotary and b in cm.rotary
            if (a in cm.rotary) == (b in cm.rotary) and all_close(env[a], env[b], angle, 1e-9):
                out[sym(a)] = sym(b)
                break
    return out


def _values(e: sp.Expr, env: Mapping[str, np.ndarray], n: int) -> np.ndarray:
    args = sorted(e.free_symbols, key=str)
    with np.errstate(all="ignore"):
        v = np.asarray(sp.lambdify(args, e, "numpy")(*[env[str(a)] for a in args]))
    if np.iscomplexobj(v):
        v = np.where(np.abs(v.imag) < 1e-12, v.real, np.nan)
    return np.broadcast_to(v.astype(float), (n,))


def _truth_expr(b: BoundFormula, s: int) -> sp.Expr:
    cm = b.cm
    if b.f.output:
        return cm.outputs[b.f.output]
    asg = dict(cm.assignments)
    e = asg[b.f.axis].xreplace(cm.sign_subs(s))
    if "h" in asg:
        e = e.xreplace({sym("h"): asg["h"]})
    if cm.kind == "robot" and type(e).__name__ == "Where":     # the free joint: its regular form
        e = e.args[2]
    return e


def compared(b: BoundFormula, s: int, env: Mapping[str, np.ndarray]) -> tuple[sp.Expr, sp.Expr]:
    """(printed, reference) at the level of the axes: axes equal on every target are one symbol
    (A1 = A2, Z1 = Z), and an IK reference is written in the axes the printed formula uses: a
    linear axis the printed formula does not use is replaced by its derivation (Z1 = Z -> Z's
    formula); angles are kept."""
    alias = _aliases(b.cm, env)
    pe = b.expr.xreplace(alias)
    te = _truth_expr(b, s).xreplace(alias)
    if b.f.axis:
        asg = {sym(k): v.xreplace(b.cm.sign_subs(s)).xreplace(alias) for k, v in b.cm.assignments
               if k not in b.cm.rotary and b.cm.kind == "machine"}
        for _ in range(len(asg)):
            extra_axes = {x for x in te.free_symbols if x in asg and x not in pe.free_symbols}
            if not extra_axes:
                break
            te = te.xreplace({x: asg[x] for x in extra_axes})
    return pe, te


def diagnose(b: BoundFormula, targets: Targets, r: dict, s: int, cache: dict) -> str | None:
    """Name how the printed formula is wrong, where a class applies (None otherwise)."""
    P, T, env = r["P"], r["T"], r["env"]
    n = len(targets)
    angle = b.angle
    tol = 1e-7 * max(1.0, float(np.nanmax(np.abs(T))))
    fin = np.isfinite(P)
    if not fin.all():
        k = int((~fin).sum())
        if k == n:
            return "undefined at every target (the printed formula evaluates to nan)"
        other = int((np.abs(angle_diff(P, T, angle))[fin] > TOL).sum())
        if b.cm.kind == "robot" and other:
            return f"undefined (not real) at {k} of {n} targets, and different at {other} others"
        return f"undefined (not real) at {k} of {n} targets"
    # the other branch
    for s2 in b.cm.branches:
        if s2 != s:
            env2 = env_at(targets, numeric(b.cm), s2, cache)
            if all_close(b.printed(env2, n), b.reference(env2, numeric(b.cm)), angle, tol):
                return f"the other branch: holds on branch {branch_text(s2)}"
    pe, te = compared(b, s, env)
    # atan2's arguments
    if isinstance(pe, sp.atan2) and isinstance(te, sp.atan2):
        a, bb = (_values(x, env, n) for x in pe.args)
        c, d = (_values(x, env, n) for x in te.args)
        for name, (c2, d2) in (("swapped", (d, c)), ("negated (first)", (-c, d)),
                               ("negated (second)", (c, -d)), ("both negated", (-c, -d)),
                               ("swapped and the first negated", (-d, c)),
                               ("swapped and the second negated", (d, -c))):
            scale = (np.abs(a) + np.abs(bb)) * (np.abs(c2) + np.abs(d2)) + 1e-300
            if np.all(np.abs(a * d2 - bb * c2) <= 1e-9 * scale) and np.all(a * c2 + bb * d2 > 0):
                return {"negated (first)": "atan2's first argument negated",
                        "negated (second)": "atan2's second argument negated",
                        "both negated": "atan2's arguments both negated (an offset of pi)",
                        }.get(name, f"atan2's arguments {name}")
        for i, (x, y) in enumerate(((a, c), (bb, d))):
            if np.all(x * y > 0) or np.all(np.abs(x - y) <= tol * (1 + np.abs(y))):
                j = 1 - i
                return (f"atan2's {('first', 'second')[i]} argument agrees, the {('first', 'second')[j]} "
                        f"differs: printed {fmt_expr(pe.args[j])}, derived {fmt_expr(te.args[j])}")
    # a constant offset
    dd = angle_diff(P, T, angle)
    if np.ptp(dd) <= tol and abs(float(np.mean(dd))) > TOL:
        c = float(np.mean(dd))
        if angle:
            return f"a constant offset of {c:+.9g} rad ({math.degrees(c):+.6g} deg)"
        return f"a constant offset of {c:+.9g} {'mm' if not (b.f.output and 'axis' in b.f.output) else ''}".rstrip()
    if b.cm.kind == "robot":
        return _robot_terms(b, P, T, env, n, tol)
    # terms: sign flipped, missing, extra
    tt = list(sp.Add.make_args(sp.expand(te)))
    pt = list(sp.Add.make_args(sp.expand(pe)))
    tv = [_values(t, env, n) for t in tt]
    pv = [_values(p, env, n) for p in pt]

    def same(x):
        return all_close(P, x, angle, tol)
    for t, v in zip(tt, tv):
        if same(T - 2 * v):
            return f"the sign of the term {fmt_expr(t)} is flipped"
    for i in range(len(tt)):
        for j in range(i + 1, len(tt)):
            if same(T - 2 * (tv[i] + tv[j])):
                return f"the signs of the terms {fmt_expr(tt[i])} and {fmt_expr(tt[j])} are flipped"
    for t, v in zip(tt, tv):
        if same(T - v):
            return f"a missing term: {fmt_expr(t)}"
    for p, v in zip(pt, pv):
        if all_close(P - v, T, angle, tol):
            return f"an extra term: {fmt_expr(p)}"
    missing = [t for t in tt if t not in pt]
    extra = [p for p in pt if p not in tt]
    if (missing or extra) and len(missing) + len(extra) <= 12:
        parts = []
        if missing:
            parts.append("missing " + fmt_expr(sp.Add(*missing)))
        if extra:
            parts.append("extra " + fmt_expr(sp.Add(*extra)))
        return "terms differ: " + "; ".join(parts)
    return None


def _robot_terms(b: BoundFormula, P, T, env, n: int, tol: float) -> str | None:
    """A robot's reference is a step of a program of subproblems (its terms are the program's
    intermediates, not the paper's): the classes are stated on the printed formula's own terms,
    as written (the file's definitions kept by name)."""
    if all_close(P, -T, b.angle, tol):
        return "the derived value negated (the joint's direction or sign convention reversed)"
    if len(b.terms) > 1:
        for shown, t in b.terms:
            v = _values(t, env, n)
            if all_close(P - 2 * v, T, b.angle, tol):
                return f"the sign of the printed term {sp.sstr(shown)} is flipped"
            if all_close(P - v, T, b.angle, tol):
                return f"an extra term: {sp.sstr(shown)}"
    return None
