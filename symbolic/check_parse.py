"""Safe parsing of a printed formula: Python's ``ast``, a whitelist, no ``eval``
(:mod:`drillrivet.symbolic.check` describes the file format and the verdicts)."""

from __future__ import annotations

import ast
import math
import re
import warnings
from typing import Any, Mapping

import sympy as sp

from drillrivet.foundation.errors import FormulaError

__all__ = ["FUNCTIONS", "CONSTANTS", "TARGET", "TOL", "MAX_LENGTH", "MAX_POWER", "MAX_DIGITS", "parse_formula"]

#: the whitelist of functions a formula may call (name -> (sympy function, argument count))
FUNCTIONS: dict[str, tuple[Any, int]] = {
    "sin": (sp.sin, 1), "cos": (sp.cos, 1), "tan": (sp.tan, 1), "asin": (sp.asin, 1),
    "acos": (sp.acos, 1), "atan": (sp.atan, 1), "atan2": (sp.atan2, 2), "sqrt": (sp.sqrt, 1),
    "Abs": (sp.Abs, 1), "sign": (sp.sign, 1),
}
CONSTANTS = {"pi": sp.pi}
TARGET = ("px", "py", "pz", "dx", "dy", "dz")
#: |difference| (mm, rad or unit-vector component) under which a formula holds numerically
TOL = 1e-9
MAX_LENGTH = 4000
MAX_POWER = 64
#: the most digits of a number in a formula, written or computed (10**30 is the integer bound)
MAX_DIGITS = 40
_BINOPS = {ast.Add: sp.Add, ast.Sub: lambda a, b: a - b, ast.Mult: sp.Mul,
           ast.Div: lambda a, b: a / b, ast.Pow: None}


def parse_formula(text: Any, symbols: Mapping[str, sp.Symbol], formula_id: str = "?", *,
                  targets: tuple[str, ...] = TARGET) -> sp.Expr:
    """Parse ``text`` into a sympy expression over ``symbols``, without ``eval``.

    >>> x = sp.Symbol("x")
    >>> parse_formula("2*sin(x)^2 + pi", {"x": x})
    2*sin(x)**2 + pi
    >>> parse_formula("x.__class__", {"x": x}, "Eq. 1")
    Traceback (most recent call last):
    ...
    drillrivet.foundation.errors.FormulaError: formula 'Eq. 1': attribute access is not allowed ('.__class__')
    """
    if isinstance(text, bool) or not isinstance(text, (str, int, float)):
        raise FormulaError(formula_id, f"expected a formula string, got {type(text).__name__}")
    text = str(text)
    if len(text) > MAX_LENGTH:
        raise FormulaError(formula_id, f"formula longer than {MAX_LENGTH} characters")
    if not text.strip():
        raise FormulaError(formula_id, "empty formula")
    run = re.search(r"\d{%d,}" % (MAX_DIGITS + 1), text)
    if run:
        raise FormulaError(formula_id, f"a number with more than {MAX_DIGITS} digits (column {run.start() + 1})")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            tree = ast.parse(text.strip().replace("^", "**"), mode="eval")   # ^ is power (as sympy)
    except SyntaxError as exc:
        raise FormulaError(formula_id, f"syntax error at column {exc.offset}: {exc.msg}") from None
    except (ValueError, RecursionError, MemoryError):
        raise FormulaError(formula_id, "formula could not be parsed") from None
    try:
        return _build(tree.body, symbols, formula_id, targets)
    except RecursionError:
        raise FormulaError(formula_id, "formula nested too deeply") from None


def _build(node: ast.AST, symbols: Mapping[str, sp.Symbol], fid: str, targets: tuple = TARGET) -> sp.Expr:
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            raise FormulaError(fid, f"only numbers are allowed as constants, got {node.value!r}")
        if isinstance(node.value, float):
            if not math.isfinite(node.value):
                raise FormulaError(fid, "number is not finite")
            return sp.nsimplify(node.value, rational=True)
        if abs(node.value) > 10**30:
            raise FormulaError(fid, "integer constant too large")
        return sp.Integer(node.value)
    if isinstance(node, ast.Name):
        if node.id in symbols:
            return symbols[node.id]
        if node.id in CONSTANTS:
            return CONSTANTS[node.id]
        if node.id in FUNCTIONS:
            raise FormulaError(fid, f"function '{node.id}' used without arguments")
        others = sorted(s for s in symbols if s not in targets)
        raise FormulaError(fid, f"unknown symbol '{node.id}' (known: target {', '.join(targets)}, "
                                f"pi, and {len(others)} machine names: {', '.join(others)})")
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        v = _build(node.operand, symbols, fid, targets)
        return -v if isinstance(node.op, ast.USub) else v
    if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
        a, b = _build(node.left, symbols, fid, targets), _build(node.right, symbols, fid, targets)
        if isinstance(node.op, ast.Pow):
            if b.is_number and (not b.is_real or abs(float(b)) > MAX_POWER):
                raise FormulaError(fid, f"power {_short(b)} refused (|exponent| <= {MAX_POWER})")
            if a.is_number and b.is_number and a != 0:
                # a power of numbers is evaluated exactly: bound its size (a tower of powers
                # each <= 64 would otherwise build numbers of millions of digits)
                digits = abs(float(b)) * abs(math.log10(abs(complex(a)))) if a.is_real else 0.0
                if digits > MAX_DIGITS:
                    raise FormulaError(fid, f"power of numbers refused: about {digits:.3g} digits "
                                            f"(at most {MAX_DIGITS})")
            r = a ** b
            for p in (r.atoms(sp.Pow) if isinstance(r, sp.Basic) else ()):
                e = p.exp
                if e.is_number and e.is_real and abs(float(e)) > MAX_POWER:
                    raise FormulaError(fid, f"power refused: the exponents multiply to {_short(e)} "
                                            f"(|exponent| <= {MAX_POWER})")
            return r
        if isinstance(node.op, ast.Div) and b == 0:
            raise FormulaError(fid, "division by zero")
        return _BINOPS[type(node.op)](a, b)
    if isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name):
            raise FormulaError(fid, "only the whitelisted functions may be called "
                                    f"({', '.join(FUNCTIONS)})")
        name = node.func.id
        if name not in FUNCTIONS:
            raise FormulaError(fid, f"function '{name}' is not allowed (allowed: {', '.join(FUNCTIONS)})")
        if node.keywords:
            raise FormulaError(fid, f"keyword arguments are not allowed in {name}()")
        fn, nargs = FUNCTIONS[name]
        if len(node.args) != nargs or any(isinstance(a, ast.Starred) for a in node.args):
            raise FormulaError(fid, f"{name}() takes {nargs} argument{'s' if nargs > 1 else ''}, "
                                    f"got {len(node.args)}")
        return fn(*(_build(a, symbols, fid, targets) for a in node.args))
    if isinstance(node, ast.Attribute):
        raise FormulaError(fid, f"attribute access is not allowed ('.{node.attr}')")
    what = {ast.Subscript: "subscripts", ast.Lambda: "lambda", ast.Compare: "comparisons",
            ast.BoolOp: "boolean operators", ast.IfExp: "conditional expressions",
            ast.List: "lists", ast.Tuple: "tuples", ast.Dict: "dicts", ast.Set: "sets",
            ast.JoinedStr: "f-strings", ast.NamedExpr: "assignment expressions"}.get(type(node))
    raise FormulaError(fid, f"{what or type(node).__name__ + ' expressions'} not allowed")


def _short(v: Any, n: int = 40) -> str:
    t = str(v)
    return t if len(t) <= n else t[:n - 3] + "..."
