"""A structure's expressions compiled for instantiation: a measured machine's numbers put in
without rebuilding sympy trees of 30-digit Floats.

Each expression of a :class:`~drillrivet.symbolic.structure.StructureDerivation` becomes a
:class:`Template`: its largest sub-expressions of the directions alone (k1 . k2, 1/(1 - c^2),
...) replaced by placeholders, then expanded into monomials of everything else (the target, the
geometry parameters, named intermediates, cos/sin of the joints) with coefficients polynomial in
the placeholders; atan2 and square roots kept as wrappers. All placeholders and all
coefficients are two mpmath functions (``sympy.lambdify``, built once per structure from sympy
expressions: no text of a description is compiled). Instantiation evaluates them in
:data:`~drillrivet.symbolic.chains.MEASURED_DIGITS` + 5 digits and writes each expression as
its sum of Float coefficient times monomial, rounding residue below
:data:`~drillrivet.symbolic.derive_measured.CHOP` removed (the expanded form the machine-by-machine
derivation prints).

>>> import sympy as sp
>>> k, x = sp.Dummy("k"), sp.Symbol("x")
>>> book = Book({k})
>>> t = book.template((1 + k**2) * x + k)
>>> fn = book.compile([k])
>>> t.build(fn({k: sp.Float(0.5, 30)}))
1.25*x + 0.5
"""

from __future__ import annotations

import sympy as sp

from drillrivet.symbolic.chains import MEASURED_DIGITS
from drillrivet.symbolic.derive_measured import CHOP

__all__ = ["Book", "Template"]


class Template:
    """An expression as wrappers (atan2, sqrt) around sums of coefficient x monomial."""

    def __init__(self, kind, parts):
        self.kind, self.parts = kind, parts       # "sum": [(monomial, coefficient index)]

    def build(self, coeffs) -> sp.Expr:
        if self.kind == "atan2":
            return sp.atan2(*(p.build(coeffs) for p in self.parts), evaluate=False)
        if self.kind == "sqrt":
            return sp.sqrt(self.parts[0].build(coeffs))
        if self.kind == "collected":          # factor * (sum), factor a cosine, sine or 1
            return sp.Add(*(f * t.build(coeffs) for f, t in self.parts))
        terms = []
        for mono, i in self.parts:
            c = coeffs[i]
            if c == 0:
                continue
            terms.append(c if mono == 1 else sp.Mul(c, mono))
        return sp.Add(*terms)


class Book:
    """The placeholders and coefficients of one structure's templates."""

    def __init__(self, ks):
        self.ks = set(ks)
        self.found: dict = {}                      # direction-only sub-expression -> placeholder
        self.coeffs: list = []                     # coefficient expressions in the placeholders

    def _fold(self, e):
        fs = e.free_symbols
        if fs and fs <= self.ks:
            if e not in self.found:
                self.found[e] = sp.Dummy(f"c{len(self.found)}", real=True)
            return self.found[e]
        if not e.args or not fs:
            return e
        return e.func(*(self._fold(a) for a in e.args))

    def template(self, e, collect: bool = False) -> Template:
        """``collect``: the sum grouped by the cosines and sines it holds (a rotated vector in
        Rodrigues' factored form c (..) + s (..) + (..), the operations of the machine-by-machine
        derivation's module)."""
        if isinstance(e, sp.atan2):
            return Template("atan2", [self.template(a) for a in e.args])
        if e.is_Pow and e.exp == sp.S.Half:
            return Template("sqrt", [self.template(e.base)])
        if collect:
            x = sp.expand(e)
            trig = sorted(x.atoms(sp.cos, sp.sin), key=sp.default_sort_key)
            if trig:
                groups: dict = {}
                for term in sp.Add.make_args(x):
                    rest, f = term.as_independent(*trig, as_Add=False)
                    groups.setdefault(f, []).append(rest)
                return Template("collected", [(f, self.template(sp.Add(*ts))) for f, ts in groups.items()])
        holders = set()
        x = sp.expand(self._fold(e))
        holders = set(self.found.values())
        groups: dict = {}
        for term in sp.Add.make_args(x):
            gens = [s for s in term.free_symbols if s not in holders]
            coef, mono = term.as_independent(*gens, as_Add=False) if gens else (term, sp.S.One)
            groups[mono] = groups.get(mono, 0) + coef
        parts = []
        for mono, coef in groups.items():
            parts.append((mono, len(self.coeffs)))
            self.coeffs.append(coef)
        return Template("sum", parts)

    def compile(self, order):
        """f(env) -> [coefficient values] for the directions in ``env`` (30-digit Floats)."""
        import mpmath
        holders = list(self.found.values())
        consts = sp.lambdify(order, list(self.found), "mpmath")
        coeffs = sp.lambdify(holders, self.coeffs, "mpmath")
        digits = MEASURED_DIGITS + 5

        def run(env):
            with mpmath.workdps(digits):
                args = [sp.Float(_number(env[k], digits), digits)._to_mpmath(mpmath.mp.prec) for k in order]
                vals = consts(*args) if holders else []
                out = coeffs(*vals) if self.coeffs else []
                return [_chopped(v) for v in out]
        return run


def _number(v, digits):
    """A direction component (a Float, a rational or an exact surd such as sqrt(2)/2) as a
    number sympy's Float takes."""
    return v if (v.is_Float or v.is_Rational) else sp.N(v, digits)


def _chopped(v) -> sp.Expr:
    """A coefficient as the derivation keeps it: 0 below CHOP, an integer within CHOP of one,
    else a Float of MEASURED_DIGITS digits."""
    import mpmath
    v = mpmath.mpf(v) if not isinstance(v, mpmath.mpf) else v
    if abs(v) < CHOP:
        return sp.S.Zero
    r = int(mpmath.nint(v))
    if abs(v - r) < CHOP:
        return sp.Integer(r)
    return sp.Float(v, MEASURED_DIGITS)


def compiled(sd):
    """(templates by expression, coefficient function) of a structure's derivation, built on
    its first measured instantiation and kept with it."""
    got = getattr(sd, "_compiled", None)
    if got is not None:
        return got
    dirs = sd.ssm.directions()
    ks = [x for syms, _ in dirs.values() for x in syms]
    book = Book(ks)
    exprs = [e for _, e in sd.assignments] + [sd.singular_angle, *sd.N, *sd.b]
    exprs += [e for _, e, _ in sd.columns]
    if sd.opposed is not None:
        exprs += [sd.opposed["angle"], *sd.opposed["Nu"], *sd.opposed["r0"]]
    import re
    rotated = {e for v, e in sd.assignments if re.fullmatch(r"w\d+_[xyz]", str(v))}
    templates = {}
    for e in exprs:
        if e not in templates:
            templates[e] = book.template(e, collect=e in rotated)
    sd._compiled = (templates, book.compile(ks))
    return sd._compiled
