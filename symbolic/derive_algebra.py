"""The algebra of the derivation: sympy rewrites of its expressions.

The direction's angles without their positive factor (:func:`_strip_positive`), simplification
under a unit target normal (:func:`_unit_normal`, :func:`_norm_reduced`), the algebraic form
of the solution (cos/sin of each derived angle as x/r, y/r: :func:`_algebraic`), the position's
linear solve by Cramer's rule (:func:`_cramer`) with its removable trigonometric factors
cancelled (:func:`_trig_cancel`), and the collected form of an assignment (:func:`_tidy`).

>>> dx, dy, dz = TARGET_NORMAL
>>> _norm_reduced(25 * dx**2 + 25 * dy**2 + 25 * dz**2 - 16)     # |O| = 1
9
"""

from __future__ import annotations

import sympy as sp

from drillrivet.symbolic.chains import is_measured
from drillrivet.symbolic.derive_measured import TARGET_NORMAL, S, chop


def _strip_positive(expr: sp.Expr, h: sp.Symbol) -> sp.Expr:
    """atan2(h*a, h*b) -> atan2(a, b) for a positive symbol h."""
    def repl(y, x):
        y2, x2 = sp.cancel(y / h), sp.cancel(x / h)
        if not (y2.has(h) or x2.has(h)):
            return sp.atan2(y2, x2)
        return sp.atan2(y, x)
    return expr.replace(sp.atan2, repl)


def _unit_normal(expr: sp.Expr, root: sp.Expr | None) -> sp.Expr:
    """Simplify with s^2 = 1 and dx^2 + dy^2 + dz^2 = 1 (normalised input), h = root."""
    dx, dy, dz = TARGET_NORMAL
    h = sp.Symbol("h", real=True)
    e = sp.expand(expr).subs(S**2, 1)
    if root is not None:
        e = e.subs(h, root)
    e = sp.expand(e).subs(dx**2 + dy**2 + dz**2, 1)
    if root is not None:
        e = e.subs(root, h)
    e = sp.simplify(e)
    # radicands the substitution above misses: a multiple of |O|^2 (25 dx^2 + 25 dy^2 + 25 dz^2
    # - 16 -> 9) and perfect squares (sqrt(dx^4 + 2 dx^2 dz^2 + dz^4) -> dx^2 + dz^2)
    return e.replace(lambda t: t.is_Pow and t.exp == sp.Rational(1, 2) and t.base.has(dx, dy, dz),
                     lambda t: sp.sqrt(sp.factor(_norm_reduced(t.base))))


def _norm_reduced(a: sp.Expr) -> sp.Expr:
    """a with any c (dx^2 + dy^2 + dz^2) of a constant c replaced by c (|O| = 1)."""
    dx, dy, dz = TARGET_NORMAL
    a = sp.expand(a)
    try:
        poly = sp.Poly(a, dx, dy, dz)
    except sp.PolynomialError:
        return a
    c = [poly.coeff_monomial(m) for m in (dx**2, dy**2, dz**2)]
    if c[0] != 0 and c[0] == c[1] == c[2] and not c[0].free_symbols:
        return sp.expand(a - c[0] * (dx**2 + dy**2 + dz**2) + c[0])
    return a


def _algebraic(assignments, angles, root, measured=False) -> list[tuple[sp.Symbol, sp.Expr]]:
    """Replace cos/sin of derived angles by symbols cX, sX defined as x/r, y/r of atan2(y, x).

    An angle whose cosine and sine equal an earlier angle's is assigned that angle (A1 = A2).
    A measured derivation (float directions) keeps the radius as its own variable ``rX`` =
    sqrt(x^2 + y^2): its simplification under |O| = 1 needs exact coefficients.
    """
    out, trig, exprs, seen = [], {}, {}, {}
    for v, e in assignments:
        e = e.subs(trig)
        if str(v) in angles and measured:
            y, x = e.args if isinstance(e, sp.atan2) else (sp.sin(e), sp.cos(e))
            r = sp.Symbol(f"r{v}", positive=True)
            c, s_ = sp.Symbol(f"c{v}", real=True), sp.Symbol(f"s{v}", real=True)
            xv, yv = sp.Symbol(f"x{v}", real=True), sp.Symbol(f"y{v}", real=True)
            out += [(xv, x), (yv, y), (r, sp.sqrt(xv**2 + yv**2)), (c, xv / r), (s_, yv / r)]
            e = sp.atan2(yv, xv)
            trig.update({sp.cos(v): c, sp.sin(v): s_})
            out.append((v, e))
            continue
        if str(v) in angles:
            y, x = e.args if isinstance(e, sp.atan2) else (sp.sin(e), sp.cos(e))
            r = _unit_normal(sp.sqrt((x**2 + y**2).subs(exprs)), root)
            cs = (sp.cancel(x / r), sp.cancel(y / r))
            key = tuple(sp.simplify(t.subs(exprs)) for t in cs)
            c, s_ = sp.Symbol(f"c{v}", real=True), sp.Symbol(f"s{v}", real=True)
            out += [(c, cs[0]), (s_, cs[1])]
            exprs.update({c: cs[0].subs(exprs), s_: cs[1].subs(exprs)})
            e = seen.get(key, sp.atan2(s_, c))
            seen.setdefault(key, v)
            trig.update({sp.cos(v): c, sp.sin(v): s_})
        out.append((v, e))
    return out


def _cramer(N: sp.Matrix, eqs: sp.Matrix, unknowns, angles) -> dict:
    """The linear system eqs = N x + e0 = 0 by Cramer's rule, cos/sin of the angles as
    polynomial symbols (det and the three minors of a 3x3 polynomial matrix; the removable
    factors are cancelled afterwards by :func:`_trig_cancel`)."""
    cs = {f(a): sp.Dummy(f"{f.__name__}{a}") for a in angles for f in (sp.cos, sp.sin)}
    Np = N.xreplace(cs)
    b = -eqs.subs({x: 0 for x in unknowns}).xreplace(cs)
    det = sp.expand(Np.det(method="berkowitz"))
    back = {v: k for k, v in cs.items()}
    out = {}
    for i, x in enumerate(unknowns):
        Ni = Np.copy()
        Ni[:, i] = b
        out[x] = (sp.expand(Ni.det(method="berkowitz")) / det).xreplace(back)
    return out


def _trig_cancel(expr: sp.Expr, angles) -> sp.Expr:
    """expr with the removable factors of its denominator cancelled: cos/sin of each angle as
    c, s with c^2 + s^2 = 1 (numerator and denominator reduced modulo it, to degree <= 1 in s,
    then their gcd cancelled), so sin(C1)^2 + cos(C1)^2 + cos(C1) becomes 1 + cos(C1) and
    cancels against the same factor of the numerator; a denominator that reduces to a number
    disappears. An expression without a trigonometric denominator is returned as it is.

    >>> C = sp.Symbol("C", real=True)
    >>> _trig_cancel(sp.cos(C) / (sp.sin(C)**2 + sp.cos(C)**2), [C])
    cos(C)
    """
    num, den = sp.fraction(sp.together(expr))
    if not any(den.has(sp.cos(a), sp.sin(a)) for a in angles):
        return expr
    cs = {a: (sp.Dummy(f"c{a}"), sp.Dummy(f"s{a}")) for a in angles}
    fwd = {f(a): v for a in angles for f, v in zip((sp.cos, sp.sin), cs[a])}
    ideal = [s_**2 + c**2 - 1 for c, s_ in cs.values()]
    gens = [s_ for _, s_ in cs.values()] + [c for c, _ in cs.values()]

    def red(p):
        p = sp.expand(p.xreplace(fwd))
        if not p.has(*gens):
            return p
        return sp.reduced(p, ideal, *gens, order="lex")[1]

    n, dn = red(num), red(den)
    q = sp.cancel(n / dn)
    n, dn = sp.fraction(q)
    n, dn = red(n), red(dn)
    back = {v: k for k, v in fwd.items()}
    return (n / dn).xreplace(back)


def _tidy(expr: sp.Expr, angles) -> sp.Expr:
    trig = [f(a) for a in angles for f in (sp.cos, sp.sin)]
    if is_measured(expr):
        return sp.collect(chop(sp.expand(expr)), trig)
    return sp.collect(sp.expand(expr), trig, sp.factor)


def _record_opposed(d, ju: str, unknown, x, compat) -> None:
    """The opposed tool's step in ``d``: its compatibility conditions (the nonzero entries of
    ``compat``), the step (its prismatic joints ``unknown`` = ``x``) and the decomposition line
    (``ju`` by subproblem 1)."""
    d.compatibility = [e for e in compat if e != 0]
    d.steps.append(("opposed tip", r"g_O\,p_o = g_T\,p_t + \mathrm{on}\; g_T u", dict(zip(unknown, x))))
    d.decomposition.append(
        f"opposed tool: {ju} by subproblem 1 (axis opposite to the tool's), "
        f"{', '.join(unknown)} by a linear solve; compatibility: "
        f"{', '.join(str(e) + ' = 0' for e in d.compatibility) or 'none'}")
