"""A checked formula's numbers: the lambdified derivation and forward model of a
:class:`~drillrivet.symbolic.check_model.CheckModel`, a printed formula bound to it, and the
angle-aware difference of two values."""

from __future__ import annotations

import ast
import itertools
import re
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np
import sympy as sp

from drillrivet.foundation.errors import FormulaError
from drillrivet.symbolic.check_model import CheckModel
from drillrivet.symbolic.check_parse import CONSTANTS, FUNCTIONS, parse_formula
from drillrivet.symbolic.check_printed import Formula

if TYPE_CHECKING:
    from drillrivet.symbolic.check_targets import Targets

__all__ = ["sym", "Numeric", "numeric", "branch_text", "wrap", "angle_diff", "all_close", "fmt_expr", "parse_definitions", "robot_branches",
           "BoundFormula", "env_at"]


def sym(name: str) -> sp.Symbol:
    return sp.Symbol(name, real=True)


class Numeric:
    """Lambdified derivation and forward model of one CheckModel (cached per model)."""

    def __init__(self, cm: CheckModel):
        self.cm = cm
        self._asg = [(n, e, sorted(e.free_symbols, key=str)) for n, e in cm.assignments]
        modules = [cm.functions, "numpy"] if cm.functions else "numpy"
        self._asg = [(n, sp.lambdify(a, e, modules), a) for n, e, a in self._asg]
        self._out = {}

    def derived(self, target: Mapping[str, np.ndarray], s) -> dict[str, np.ndarray]:
        """Every assignment of the derivation on branch ``s`` at the targets."""
        n = len(next(iter(target.values())))
        env = {sym(k): v for k, v in target.items()}
        for k, v in self.cm.sign_subs(s).items():
            env[k] = np.full(n, float(v))
        out = {}
        with np.errstate(all="ignore"):
            for name, fn, args in self._asg:
                v = np.broadcast_to(np.asarray(fn(*[env[a] for a in args]), float), (n,)).copy()
                env[sym(name)] = v
                out[name] = v
        return out

    def output(self, name: str, q: Mapping[str, np.ndarray]) -> np.ndarray:
        if name not in self._out:
            e = self.cm.outputs[name]
            args = sorted(e.free_symbols, key=str)
            self._out[name] = (sp.lambdify(args, e, "numpy"), args)
        fn, args = self._out[name]
        n = len(next(iter(q.values())))
        with np.errstate(all="ignore"):
            return np.broadcast_to(np.asarray(fn(*[q[str(a)] for a in args]), float), (n,)).copy()


_NUMERIC: dict[int, Numeric] = {}


def numeric(cm: CheckModel) -> Numeric:
    key = id(cm)
    if key not in _NUMERIC or _NUMERIC[key].cm is not cm:
        _NUMERIC[key] = Numeric(cm)
    return _NUMERIC[key]


def branch_text(s) -> str:
    """A branch as printed: ``+1`` (a machine's root sign) or ``(+1, -1, +1)`` (a robot's signs).

    >>> branch_text(-1), branch_text((1, -1, 1))
    ('-1', '(+1, -1, +1)')
    """
    if isinstance(s, tuple):
        return "(" + ", ".join(f"{x:+d}" for x in s) + ")"
    return f"{s:+d}"


def wrap(d: np.ndarray) -> np.ndarray:
    return (d + np.pi) % (2 * np.pi) - np.pi


def angle_diff(p: np.ndarray, t: np.ndarray, angle: bool) -> np.ndarray:
    with np.errstate(all="ignore"):
        d = p - t
        return wrap(d) if angle else d


def all_close(p, t, angle: bool, tol: float) -> bool:
    d = angle_diff(np.asarray(p, float), np.asarray(t, float), angle)
    return bool(np.all(np.isfinite(d)) and np.max(np.abs(d)) <= tol)


def fmt_expr(e: sp.Expr) -> str:
    """An expression with its exact rationals shown as short decimals."""
    if not any(not r.is_Integer for r in e.atoms(sp.Rational)):
        return sp.sstr(e)
    text = sp.sstr(sp.nfloat(e, n=12, exponent=False), full_prec=False)
    return re.sub(r"(?<![\d.])(\d+)\.0(?![\d])", r"\1", text)


def parse_definitions(definitions: Mapping[str, Any], symbols: Mapping[str, sp.Symbol], *,
                      targets: tuple[str, ...] | None = None) -> dict[str, sp.Expr]:
    """A file's named intermediate quantities (``definitions: {p05x: "tx - d6*R02", ...}``, each
    in the known symbols and the other definitions, in any order) -> name -> expression."""
    pending = dict(definitions or {})
    for name in pending:
        if name in symbols or name in CONSTANTS or name in FUNCTIONS:
            raise FormulaError(f"definitions.{name}", "the name is already a target, axis, geometry "
                                                      "or function name")
    kw = {"targets": targets} if targets is not None else {}
    out: dict[str, sp.Expr] = {}
    while pending:
        ready = [k for k, v in pending.items() if not (_names(v) & (set(pending) - {k}))]
        if not ready:
            raise FormulaError("definitions", f"the definitions {', '.join(sorted(pending))} refer to "
                                              "each other in a cycle")
        for name in ready:
            out[name] = parse_formula(pending.pop(name), {**symbols, **out}, f"definitions.{name}", **kw)
    return out


def _names(text: Any) -> set[str]:
    """The names a formula's text uses (none where it does not parse: the parser then says why)."""
    try:
        tree = ast.parse(str(text).strip().replace("^", "**"), mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return set()
    return {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}


def robot_branches(branches: tuple, n: int, fid: str) -> tuple[tuple[int, ...], ...]:
    """A robot formula's branches from the file's ``branch``: 1 (the principal one, every sign
    +1), ``both`` (every branch) or a list of ``n`` signs, each 1, -1 or ``both``.

    >>> robot_branches(((1, "both", -1),), 3, "F")
    ((1, 1, -1), (1, -1, -1))
    """
    if branches == (1,):
        return ((1,) * n,)
    if branches == (1, -1):
        return tuple(itertools.product((1, -1), repeat=n))
    spec = branches[0]
    if not isinstance(spec, tuple) or len(spec) != n:
        raise FormulaError(fid, f"a robot's branch is a list of {n} signs (each 1, -1 or 'both'), "
                                f"1 or 'both'; got {spec!r}")
    return tuple(itertools.product(*[(1, -1) if x == "both" else (x,) for x in spec]))


class BoundFormula:
    """A parsed formula bound to a model: printed expression, numeric reference, its branches."""

    def __init__(self, f: Formula, cm: CheckModel, definitions: Mapping[str, sp.Expr] | None = None):
        self.f, self.cm = f, cm
        syms = {**cm.symbols, **(definitions or {})}
        if f.axis is not None and f.axis not in cm.axes:
            raise FormulaError(f.id, f"unknown axis '{f.axis}' (known: {', '.join(cm.axes)})")
        if f.output is not None and f.output not in cm.outputs:
            raise FormulaError(f.id, f"unknown output '{f.output}' (known: {', '.join(cm.outputs)})")
        if cm.kind == "robot":
            self.branches = robot_branches(f.branches, len(cm.root_sign), f.id)
        elif any(isinstance(s, tuple) for s in f.branches):
            raise FormulaError(f.id, f"a machine's branch is 1, -1 or 'both', got {list(f.branches[0])!r}")
        else:
            self.branches = f.branches
        expr = parse_formula(f.printed, syms, f.id, targets=cm.target_names)
        free = {str(x) for x in expr.free_symbols}
        if f.axis is not None and f.axis in free:
            raise FormulaError(f.id, f"the formula for {f.axis} uses {f.axis} itself")
        targets = set(cm.target_names)
        if f.output is not None and free & targets:
            raise FormulaError(f.id, f"an FK formula is written in the axes; it uses the target "
                                     f"symbol(s) {', '.join(sorted(free & targets))}")
        gsubs = {sym(k): v for k, v in cm.geometry.items()}
        self.expr = expr.xreplace(gsubs)
        # the printed terms as written (the definitions' names kept), each with its value's form
        shown = parse_formula(f.printed, {**syms, **{k: sym(k) for k in (definitions or {})}}, f.id,
                              targets=cm.target_names)
        dsubs = {sym(k): v for k, v in (definitions or {}).items()}
        self.terms = [(t, t.xreplace(dsubs).xreplace(gsubs)) for t in sp.Add.make_args(shown)]
        self.angle = f.axis in cm.rotary if f.axis else False
        self.args = sorted(self.expr.free_symbols, key=str)
        self.fn = sp.lambdify(self.args, self.expr, "numpy")

    def printed(self, env: Mapping[str, np.ndarray], n: int) -> np.ndarray:
        with np.errstate(all="ignore"):
            v = np.asarray(self.fn(*[env[str(a)] for a in self.args]))
        if np.iscomplexobj(v):
            v = np.where(np.abs(v.imag) < 1e-12, v.real, np.nan)
        return np.broadcast_to(v.astype(float), (n,)).copy()

    def reference(self, env: Mapping[str, np.ndarray], num: Numeric) -> np.ndarray:
        if self.f.axis:
            return env[self.f.axis]
        return num.output(self.f.output, env)


def env_at(targets: Targets, num: Numeric, s: int, cache: dict) -> dict[str, np.ndarray]:
    key = (id(num.cm), s)
    if key not in cache:
        env = dict(targets.values)
        env.update(num.derived(targets.values, s))
        cache[key] = env
    return cache[key]
