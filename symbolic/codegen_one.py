"""The one-pose forms of a machine's generated module (printed by :func:`render_one`, called by
:func:`drillrivet.symbolic.codegen.render`):

* ``inverse_one(p, px, py, pz, dx, dy, dz, s)``: the closed form of ``inverse`` on Python
  floats -- the same expressions through the same printer, squares as products (what numpy's
  ``x**2`` computes on arrays), square roots by ``math.sqrt``, ``arctan2`` numpy's: the doubles
  of ``inverse`` on arrays. ``p`` is the tuple of ``PARAMETERS``' values; it returns the
  ``ONE_OUTPUTS`` (the machine's checked axes) as a tuple. A negative radicand or a zero
  denominator raises (ValueError, ZeroDivisionError) where the array form gives NaN or inf:
  the runtime then takes the general path. Left out (``inverse_one = None``) where a radicand
  is clamped or a power is neither 2 nor 1/2.
* ``residual_one(k, q, px, py, pz, dx, dy, dz)``: the forward-kinematics residual check of one
  target (:mod:`drillrivet.runtime.residual_one`'s straight-line program, ``RESIDUAL_KEY`` its
  hash), ``k`` the geometry constants, ``q`` the joint values in ``RESIDUAL_INPUTS`` order.

Both are built of sympy expressions printed by the module's code printer: no number and no
name of the description is formatted into their text (the geometry comes as data).
"""

from __future__ import annotations

import sympy as sp
from sympy.printing.precedence import PRECEDENCE

from drillrivet.runtime.residual import Plan
from drillrivet.runtime.residual_program import _build, checked_order, program_key

__all__ = ["render_one", "render_inverse_one", "render_residual"]

#: math's names as a machine module imports them (check_source's machine profile)
MATH_IMPORT = "from math import cos as mcos, sin as msin, sqrt as msqrt  # noqa: E402 (the one-pose forms)"


class MCos(sp.Function):
    nargs = 1


class MSin(sp.Function):
    nargs = 1


class _Unsupported(Exception):
    pass


def _scalar_printer():
    from drillrivet.symbolic.codegen import _Printer

    class _ScalarPrinter(_Printer):
        """The module's printer on Python floats: squares as products, math's square root."""

        def _print_Pow(self, expr, rational=False):
            if expr.exp == 2:
                b = self.parenthesize(expr.base, PRECEDENCE["Pow"], strict=True)
                return f"{b}*{b}"
            if expr.exp == sp.S.Half:
                return f"msqrt({self._print(expr.base)})"
            raise _Unsupported(f"power {expr.exp}")

        def _print_MCos(self, e):
            return f"mcos({self._print(e.args[0])})"

        def _print_MSin(self, e):
            return f"msin({self._print(e.args[0])})"

    return _ScalarPrinter({"fully_qualified_modules": False, "allow_unknown_functions": False})


def render_inverse_one(d, params) -> list[str]:
    """The lines of ``inverse_one`` (or ``inverse_one = None`` with the reason)."""
    from drillrivet.symbolic.codegen import clamped_radicand

    m = d.sm.machine
    outputs = checked_order(m)
    variables = {str(v) for v, _ in d.algebraic}
    head = ["\n\n#: the checked axes inverse_one() returns, in this order",
            f"ONE_OUTPUTS = {outputs!r}"]
    why = None
    if any(clamped_radicand(t) is not None for _, e in d.algebraic for t in sp.preorder_traversal(e)):
        why = "a radicand is clamped (floating-point reachability)"
    elif not set(outputs) <= variables:
        why = "a checked axis is not a derived variable"
    body = []
    if why is None:
        pr = _scalar_printer()
        try:
            body = [f"    {v} = {pr.doprint(e)}" for v, e in d.algebraic]
        except _Unsupported as exc:
            why = str(exc)
    if why is not None:
        return head + [f"#: no one-pose form: {why}", "inverse_one = None"]
    out = head + ["\n\ndef inverse_one(p, px, py, pz, dx, dy, dz, s):",
                  '    """inverse() on Python floats: the checked axes of branch s as a tuple (ONE_OUTPUTS);',
                  '    p the values of PARAMETERS in their order."""']
    if params:
        out.append(f"    {_tuple(params)} = p")
    out += body
    out.append(f"    return {_tuple(outputs)}")
    return out


def _tuple(names) -> str:
    """``a, b, c`` of identifiers, printed as a sympy Tuple of symbols (``(a,)`` for one)."""
    return _scalar_printer()._print(sp.Tuple(*(sp.Symbol(n) for n in names)))


def _sym(tree):
    if isinstance(tree, str):
        return sp.Symbol(tree, real=True)
    op = tree[0]
    if op == "cos":
        return MCos(_sym(tree[1]))
    if op == "sin":
        return MSin(_sym(tree[1]))
    a, b = _sym(tree[1]), _sym(tree[2])
    if op == "+":
        return sp.Add(a, b, evaluate=False)
    if op == "-":
        return sp.Add(a, sp.Mul(sp.S.NegativeOne, b, evaluate=False), evaluate=False)
    if op == "*":
        return sp.Mul(a, b, evaluate=False)
    raise ValueError(f"unknown operation {op!r}")


def render_residual(machine) -> list[str]:
    """The lines of ``residual_one`` and its ``RESIDUAL_KEY`` / ``RESIDUAL_INPUTS``."""
    prog, _ = _build(Plan(machine), checked_order(machine))
    pr = _scalar_printer()
    used: set = set()
    for _, tree in prog.lines:
        _collect(tree, used)
    out = ["\n\n#: the one-pose residual check: the joint values it takes (q, in this order), and the hash",
           "#: of its program (drillrivet.runtime.residual_one.program_key) the runtime compares",
           f"RESIDUAL_INPUTS = {prog.inputs!r}",
           f"RESIDUAL_KEY = {program_key(prog)!r}",
           "\n\ndef residual_one(k, q, px, py, pz, dx, dy, dz):",
           '    """The forward kinematics of joint values q against the target (P, O): position and',
           "    direction residual squared (then the opposed tool's), then each column's height error;",
           '    k the geometry (drillrivet.runtime.residual_one.constants)."""']
    out.append(f"    {_tuple([f'k{i}' for i in range(prog.n_consts)])} = k")
    out.append(f"    {_tuple([f'v{i}' for i in range(len(prog.inputs))])} = q")
    if "one" in used:
        out.append("    one = 1.0")
    if "zero" in used:
        out.append("    zero = 0.0")
    for name, tree in prog.lines:
        out.append(f"    {name} = {pr.doprint(_sym(tree))}")
    out.append(f"    return {_tuple(prog.returns)}")
    return out


def _collect(tree, out: set) -> None:
    if isinstance(tree, str):
        out.add(tree)
    else:
        for t in tree[1:]:
            _collect(t, out)


def render_one(d, params) -> list[str]:
    """Both one-pose forms, with the math import they use."""
    return ["\n" + MATH_IMPORT] + render_inverse_one(d, params) + render_residual(d.sm.machine)
