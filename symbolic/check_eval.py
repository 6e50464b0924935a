"""A checked formula's numbers: the lambdified derivation and forward model of a
:class:`~drillrivet.symbolic.check_model.CheckModel`, a printed formula bound to it, and the
angle-aware difference of two values."""

from __future__ import annotations

import re
from typing import TYPE_CHECKING, Mapping

import numpy as np
import sympy as sp

from drillrivet.foundation.errors import FormulaError
from drillrivet.symbolic.check_model import CheckModel
from drillrivet.symbolic.check_parse import TARGET, parse_formula
from drillrivet.symbolic.check_printed import Formula

if TYPE_CHECKING:
    from drillrivet.symbolic.check_targets import Targets

__all__ = ["sym", "Numeric", "numeric", "wrap", "angle_diff", "all_close", "fmt_expr", "BoundFormula", "env_at"]


def sym(name: str) -> sp.Symbol:
    return sp.Symbol(name, real=True)


class Numeric:
    """Lambdified derivation and forward model of one CheckModel (cached per model)."""

    def __init__(self, cm: CheckModel):
        self.cm = cm
        self._asg = [(n, e, sorted(e.free_symbols, key=str)) for n, e in cm.assignments]
        self._asg = [(n, sp.lambdify(a, e, "numpy"), a) for n, e, a in self._asg]
        self._out = {}

    def derived(self, target: Mapping[str, np.ndarray], s: int) -> dict[str, np.ndarray]:
        n = len(next(iter(target.values())))
        env = {sym(k): v for k, v in target.items()}
        env[self.cm.root_sign] = np.full(n, float(s))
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


class BoundFormula:
    """A parsed formula bound to a model: printed expression and numeric reference."""

    def __init__(self, f: Formula, cm: CheckModel):
        self.f, self.cm = f, cm
        syms = cm.symbols
        if f.axis is not None and f.axis not in cm.axes:
            raise FormulaError(f.id, f"unknown axis '{f.axis}' (known: {', '.join(cm.axes)})")
        if f.output is not None and f.output not in cm.outputs:
            raise FormulaError(f.id, f"unknown output '{f.output}' (known: {', '.join(cm.outputs)})")
        expr = parse_formula(f.printed, syms, f.id)
        free = {str(x) for x in expr.free_symbols}
        if f.axis is not None and f.axis in free:
            raise FormulaError(f.id, f"the formula for {f.axis} uses {f.axis} itself")
        if f.output is not None and free & set(TARGET):
            raise FormulaError(f.id, f"an FK formula is written in the axes; it uses the target "
                                     f"symbol(s) {', '.join(sorted(free & set(TARGET)))}")
        gsubs = {sym(k): v for k, v in cm.geometry.items()}
        self.expr = expr.xreplace(gsubs)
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
