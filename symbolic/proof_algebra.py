"""The proof's exact zero test at the angle level: a residual as a rational function of the
cosines and sines of the joint angles, reduced modulo c^2 + s^2 - 1.

A residual that does not depend on *which* angles the derivation chose -- the tool point, the
support heights and the opposed tip: the position step is a linear solve valid for every
angle -- is proved once for all of them. Each revolute joint's cos and sin become symbols
c_j, s_j; the prismatic joints and columns are substituted by their formulas (in c_j, s_j);
the residual's numerator is reduced modulo the ideal (s_j^2 + c_j^2 - 1)_j. Its leading terms
s_j^2 are pairwise coprime, so these generators are a Groebner basis (lex, s_j > c_j) and the
remainder is 0 exactly when the numerator lies in the ideal: the residual is then 0 wherever
c_j^2 + s_j^2 = 1 (and its denominator, a determinant of the formulas, is not), whatever
the values of every other symbol (target, geometry, s, dz).

The joint values the derivation assigns satisfy c_j^2 + s_j^2 = 1: a real angle (atan2 of
real numbers, or the singular form's free value) does by itself; the algebraic form, which
writes cos and sin of an angle atan2(sJ, cJ) as the expressions cJ, sJ, states the condition
as an obligation, cJ^2 + sJ^2 - 1 = 0 under |O| = 1, that :mod:`drillrivet.symbolic.proof` proves
for each branch and half-space before it accepts a residual proved here. An angle that is
atan2(y, x) of earlier angles' c, s with x^2 + y^2 = 1 modulo the ideal (seed 000's A1 from
A2) has c = x, s = y.

A remainder that is not 0 proves nothing either way (the residual may vanish only at the
derived angles): the caller then simplifies the fully substituted residual as before.

>>> c, s, x = sp.symbols("c s x", real=True)
>>> circle_reduce(s**3 + s * c**2 - s + x * c**2, [(c, s)])
c**2*x
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

__all__ = ["AngleLevel", "angle_level", "circle_reduce", "is_zero_on_circles", "reduce_on_circles"]


@dataclass
class AngleLevel:
    """One form's substitution at the angle level: ``subs`` maps the prismatic joints and
    columns to their formulas and cos/sin of each revolute joint to its symbols c_j, s_j;
    ``pairs`` the (c_j, s_j) of the ideal; ``obligations`` the (cJ, sJ) assignment symbols
    whose squares must sum to 1 (the algebraic form)."""

    subs: dict = field(default_factory=dict)
    pairs: list = field(default_factory=list)
    obligations: list = field(default_factory=list)
    #: c_j -> (angle name, None) for a real angle's pair, (cJ, sJ) for the algebraic form's
    origin: dict = field(default_factory=dict)

    def values(self, sol: dict) -> dict:
        """The true value of every c_j, s_j and kept symbol, from ``sol`` (the form's fully
        substituted assignments by name): cos and sin of the angle, or the pair's cJ, sJ."""
        out = {sp.Symbol(k, real=True): v for k, v in sol.items()}
        out.update({sp.Symbol(k, positive=True): v for k, v in sol.items()})
        for c, s in self.pairs:
            a, b = self.origin[c]
            if b is None:
                out[c], out[s] = sp.cos(sol[a]), sp.sin(sol[a])
            else:
                out[c], out[s] = sol[str(a)], sol[str(b)]
        return out


def circle_reduce(p: sp.Expr, pairs) -> sp.Expr:
    """The normal form of the polynomial ``p`` modulo (s^2 + c^2 - 1) for every (c, s) of
    ``pairs``: every power s^k becomes s^(k mod 2) (1 - c^2)^(k // 2) (expanded). Each step
    keeps the value wherever s^2 + c^2 = 1; a factor that is not a power of s (s inside a
    function) is left as it is (then 0 is still a proof, a nonzero result not a normal form).

    Where ``p`` is a polynomial in the pairs' symbols (coefficients in the others: the proof's
    residual numerators), the rewriting runs on its terms as a ``sympy.Poly`` (measured 5-10x
    faster than collecting powers in the expression); otherwise :func:`_collect_reduce`."""
    gens = [g for pair in pairs for g in pair]
    if not gens:
        return sp.expand(p)
    p = sp.sympify(p)
    # every other symbol a generator too: integer or algebraic coefficients are ~20x faster to
    # build than a polynomial ring of coefficients (measured); a pair's symbol or another
    # symbol inside a function makes Poly refuse, then the ring, then collection
    others = sorted(p.free_symbols - set(gens), key=str)
    for extra in (others, []):
        try:
            P = sp.poly(p, *gens, *extra)
            break
        except sp.PolynomialError:
            continue
    else:
        return _collect_reduce(p, pairs)
    acc: dict = {}
    n_rest = len(P.gens) - len(gens)
    for monom, coeff in P.terms():
        # the reduced monomial as {exponents: integer factor}, pair by pair
        parts = {(): 1}
        for k in range(len(pairs)):
            ec, es = monom[2 * k], monom[2 * k + 1]
            m = es // 2
            parts = {e + (ec + 2 * i, es % 2): f * (-1) ** i * int(sp.binomial(m, i))
                     for e, f in parts.items() for i in range(m + 1)}
        rest = tuple(monom[len(gens):]) if n_rest else ()
        for e, f in parts.items():
            key = e + rest
            acc[key] = acc.get(key, 0) + f * coeff
    acc = {k: v for k, v in acc.items() if v != 0}
    if not acc:
        return sp.Integer(0)
    return sp.expand(sp.Poly.from_dict(acc, *P.gens, domain=P.domain).as_expr())


def _collect_reduce(p: sp.Expr, pairs) -> sp.Expr:
    """:func:`circle_reduce` on any expression: the powers of each s collected and rewritten."""
    e = sp.expand(p)
    for c, s in pairs:
        if not e.has(s):
            continue
        parts = sp.collect(e, s, evaluate=False)
        out = []
        for mono, coeff in parts.items():
            if mono == 1:
                k = 0
            elif mono == s:
                k = 1
            elif mono.is_Pow and mono.base == s and mono.exp.is_Integer and mono.exp > 0:
                k = int(mono.exp)
            else:
                out.append(coeff * mono)
                continue
            out.append(coeff * s ** (k % 2) * (1 - c**2) ** (k // 2))
        e = sp.expand(sp.Add(*out))
    return e


def reduce_on_circles(e: sp.Expr, pairs) -> tuple[sp.Expr, sp.Expr]:
    """(remainder, denominator): the rational function ``e`` = num / den with num reduced
    modulo the ideal of ``pairs`` (remainder 0: ``e`` is 0 wherever the pairs are on their
    circles; otherwise ``e`` equals remainder / den there)."""
    if e == 0:
        return sp.Integer(0), sp.Integer(1)
    num, den = sp.fraction(sp.together(e))
    return circle_reduce(num, pairs), den


def is_zero_on_circles(e: sp.Expr, pairs) -> bool:
    """Whether the rational function ``e``'s numerator lies in the ideal of ``pairs``."""
    return reduce_on_circles(e, pairs)[0] == 0


def angle_level(assignments, *, s_value: int | None, angles: set[str], substituted: set[str],
                s_symbol: sp.Symbol, pair: bool = True) -> AngleLevel:
    """The angle-level substitution of one form's ordered ``assignments`` for branch
    ``s_value`` (None: s stays a symbol): ``angles`` are the revolute joints, ``substituted`` the prismatic joints and
    columns (replaced by their formulas). Another assigned symbol (h, cJ, sJ ...) is replaced
    by its formula when that is in the c_j, s_j alone (seed 000's cA1 = cA2), by c_J, s_J
    when it is the pair of an angle atan2(sJ, cJ) (with the obligation cJ^2 + sJ^2 = 1), and
    otherwise stays a symbol (the reduction then holds whatever its value). ``pair=False``:
    no pairs, every angle a real angle (no obligation; for when one cannot be proved)."""
    lv = AngleLevel()
    env: dict = {} if s_value is None else {s_symbol: sp.Integer(s_value)}
    pair_of: dict = {}                       # angle symbol -> its (c, s)
    level: set = set()                       # the c_j, s_j symbols
    intermediate: set = set()                # assigned symbols kept as symbols so far
    for v, e in assignments:
        name = str(v)
        e = e.xreplace(env)
        if name in angles:
            cs = None
            if isinstance(e, sp.Symbol) and e in pair_of:                     # A1 = A2
                cs = pair_of[e]
            elif isinstance(e, sp.atan2):
                y, x = e.args
                if pair and x in intermediate and y in intermediate and x != y:        # the algebraic form
                    cs = _new_pair(name, lv, level, (x, y))
                    env[x], env[y] = cs
                    intermediate -= {x, y}
                    lv.obligations.append((x, y))
                elif _on_circle(x, y, lv.pairs):                              # seed 000's A1
                    cs = (x, y)
            if cs is None:           # a real angle: its cos and sin are on the circle
                cs = _new_pair(name, lv, level, (name, None))
            pair_of[v] = cs
            env[sp.cos(v)], env[sp.sin(v)] = cs
            lv.subs[sp.cos(v)], lv.subs[sp.sin(v)] = cs
        elif name in substituted:
            env[v] = e
            lv.subs[v] = e
        elif e.free_symbols <= level:
            env[v] = e
        else:
            intermediate.add(v)
    return lv


def _new_pair(name: str, lv: AngleLevel, level: set, origin: tuple) -> tuple[sp.Symbol, sp.Symbol]:
    c, s = sp.Symbol(f"c_{name}", real=True), sp.Symbol(f"s_{name}", real=True)
    lv.pairs.append((c, s))
    lv.origin[c] = origin
    level |= {c, s}
    return c, s


def _on_circle(x: sp.Expr, y: sp.Expr, pairs) -> bool:
    """x^2 + y^2 = 1 modulo the ideal: cos(atan2(y, x)) = x and sin = y exactly."""
    level = {t for pair in pairs for t in pair}
    if not pairs or not (x.free_symbols | y.free_symbols) <= level:
        return False
    num, den = sp.fraction(sp.together(x**2 + y**2))
    return circle_reduce(num - den, pairs) == 0
