"""Three-address form of the closed form for batch evaluation: every numpy operation writes into
a preallocated buffer (``out=``), scalar sub-expressions of the geometry are folded once into
Python floats, and aliases (A1 = A2) become copies. The arithmetic is the derivation's
algebraic form, operation for operation; only the evaluation order and storage change.

``emit_into(derivation, outputs)`` returns the body of ``inverse_into`` for
``drillrivet/closed_form.py`` (see :mod:`drillrivet.symbolic.codegen`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp
from sympy.printing.numpy import NumPyPrinter

ARRAY_INPUTS = ("px", "py", "pz", "dx", "dy", "dz")


def _printer() -> NumPyPrinter:
    from drillrivet.symbolic.codegen import _printer as printer   # floats as the nearest double

    return printer()


@dataclass
class _State:
    arrays: set[str]                      # names holding arrays (inputs and computed)
    lines: list[str] = field(default_factory=list)
    consts: dict[sp.Expr, str] = field(default_factory=dict)
    const_lines: list[str] = field(default_factory=list)
    free_tmps: list[str] = field(default_factory=list)
    n_tmps: int = 0
    reach_tol: float = 0.0
    printer: NumPyPrinter = field(default_factory=lambda: _printer())

    def is_scalar(self, e: sp.Expr) -> bool:
        return not any(str(s) in self.arrays for s in e.free_symbols)

    def const(self, e: sp.Expr) -> str:
        if e.is_Float:                   # a measured machine's coefficient: the nearest double
            return repr(float(e))
        e = sp.nsimplify(e) if e.is_Number else e
        if e.is_Number:
            return repr(float(e))
        if e.is_Symbol:
            return str(e)
        if e not in self.consts:
            name = f"k{len(self.consts)}"
            self.consts[e] = name
            self.const_lines.append(f"    {name} = {self.printer.doprint(e)}")
        return self.consts[e]

    def tmp(self) -> str:
        if self.free_tmps:
            return self.free_tmps.pop()
        name = f"t{self.n_tmps}"
        self.n_tmps += 1
        return name

    def release(self, name: str) -> None:
        if name.startswith("t") and name[1:].isdigit() and name not in self.free_tmps:
            self.free_tmps.append(name)


def _split(e: sp.Expr, st: _State, op) -> tuple[list[sp.Expr], list[sp.Expr]]:
    scal, arr = [], []
    for a in op.make_args(e):
        (scal if st.is_scalar(a) else arr).append(a)
    return scal, arr


def _operand(e: sp.Expr, st: _State) -> tuple[str, bool]:
    """A name holding e: an existing array, or a temporary computed now (second: is temporary)."""
    if e.is_Symbol and str(e) in st.arrays:
        return str(e), False
    t = st.tmp()
    _emit(e, t, st)
    return t, True


def _emit(e: sp.Expr, target: str, st: _State) -> None:
    """Lines computing array expression e into buffer ``target``."""
    w = st.lines.append
    if e.is_Symbol:
        w(f"    copyto({target}, {e})")
        return
    if isinstance(e, sp.Add):
        scal, arr = _split(e, st, sp.Add)
        terms = []
        for a in arr:
            coeff, _ = a.as_coeff_Mul()
            terms.append((-1, -a) if coeff < 0 else (1, a))
        terms.sort(key=lambda t: (t[0] < 0, not t[1].is_Symbol))   # a plain positive symbol first
        sign0, first = terms[0]
        start = 1
        if first.is_Symbol and sign0 > 0 and len(terms) > 1:
            name, is_tmp = _operand(terms[1][1], st)
            w(f"    {'add' if terms[1][0] > 0 else 'subtract'}({first}, {name}, out={target})")
            if is_tmp:
                st.release(name)
            start = 2
        else:
            _emit(first if sign0 > 0 else -first, target, st)
        for sign, term in terms[start:]:
            name, is_tmp = _operand(term, st)
            w(f"    {'add' if sign > 0 else 'subtract'}({target}, {name}, out={target})")
            if is_tmp:
                st.release(name)
        if scal:
            w(f"    add({target}, {st.const(sp.Add(*scal))}, out={target})")
        return
    if isinstance(e, sp.Mul):
        scal, arr = _split(e, st, sp.Mul)
        num = [a for a in arr if not (a.is_Pow and a.exp.is_negative)]
        den = [a.base ** -a.exp for a in arr if a.is_Pow and a.exp.is_negative]
        c = sp.Mul(*scal)
        if not num:  # c / (den0 den1 ...)
            name, is_tmp = _operand(den[0], st)
            w(f"    divide({st.const(c)}, {name}, out={target})")
            if is_tmp:
                st.release(name)
            den, c, num = den[1:], sp.Integer(1), []
        elif num[0].is_Symbol:
            if len(num) > 1:
                second, is_tmp = _operand(num[1], st)
                w(f"    multiply({num[0]}, {second}, out={target})")
                if is_tmp:
                    st.release(second)
                num = num[1:]
            elif c == -1 and not den:
                w(f"    negative({num[0]}, out={target})")
                return
            else:
                w(f"    multiply({num[0]}, {st.const(c)}, out={target})")
                c = sp.Integer(1)
        else:
            _emit(num[0], target, st)
        for f in num[1:]:
            name, is_tmp = _operand(f, st)
            w(f"    multiply({target}, {name}, out={target})")
            if is_tmp:
                st.release(name)
        for f in den:
            name, is_tmp = _operand(f, st)
            w(f"    divide({target}, {name}, out={target})")
            if is_tmp:
                st.release(name)
        if c == -1:
            w(f"    negative({target}, out={target})")
        elif c != 1:
            w(f"    multiply({target}, {st.const(c)}, out={target})")
        return
    if isinstance(e, sp.Pow):
        if e.exp == 2:
            name, is_tmp = _operand(e.base, st)
            w(f"    multiply({name}, {name}, out={target})")
            if is_tmp:
                st.release(name)
            return
        if e.exp == sp.Rational(1, 2):
            from drillrivet.symbolic.codegen import clamped_radicand
            _emit_into_or_copy(e.base, target, st)
            if st.reach_tol and clamped_radicand(e) is not None:   # codegen.clamped_radicand
                t = st.tmp()
                st.lines += [f"    add({target}, {st.reach_tol!r}, out={t})", f"    minimum({t}, 0.0, out={t})",
                             f"    maximum({target}, 0.0, out={target})", f"    add({target}, {t}, out={target})"]
                st.release(t)
            w(f"    sqrt({target}, out={target})")
            return
    if isinstance(e, sp.atan2):
        y, x = e.args
        ny, ty = _operand(y, st)
        nx, tx = _operand(x, st)
        w(f"    arctan2({ny}, {nx}, out={target})")
        for n, t in ((ny, ty), (nx, tx)):
            if t:
                st.release(n)
        return
    raise NotImplementedError(f"no three-address form for {e!r}")


def _emit_into_or_copy(e: sp.Expr, target: str, st: _State) -> None:
    if e.is_Symbol:
        st.lines.append(f"    copyto({target}, {e})")
    else:
        _emit(e, target, st)


def emit_into(assignments, outputs, parameters, reach_tol: float = 0.0) -> tuple[list[str], int, list[str]]:
    """(body lines, number of work buffers, names of the named work buffers).

    ``assignments``: the algebraic (variable, expression) list; ``outputs``: variables written
    to ``out[name]``; ``parameters``: the geometry names read from ``p``.
    """
    st = _State(arrays=set(ARRAY_INPUTS), reach_tol=reach_tol)
    aliases: dict[str, str] = {}
    named: list[str] = []
    body: list[str] = []
    for v, e in assignments:
        name = str(v)
        e = e.subs({sp.Symbol(a, real=True): sp.Symbol(b, real=True) for a, b in aliases.items()})
        if isinstance(e, sp.Add):  # one product per array variable: c*x + d*x -> (c + d)*x
            arr = sorted((x for x in e.free_symbols if str(x) in st.arrays), key=str)
            e = sp.collect(sp.expand(e), arr)
        if e.is_Symbol and str(e) in st.arrays:
            if name in outputs:
                st.lines.append(f"    copyto(out[{name!r}], {e})")
            aliases[name] = str(e)
            continue
        if name in outputs:
            target = name
            st.lines.append(f"    {name} = out[{name!r}]")
        else:
            target = name
            named.append(name)
        _emit(e, target, st)
        st.arrays.add(name)
    body = st.const_lines + st.lines
    return body, st.n_tmps, named
