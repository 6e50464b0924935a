"""Paden–Kahan subproblems 1 to 4 for sympy expressions (the derivation's form). The float
forms (with least-squares solutions, the random-instance generators and error functions) are
:mod:`drillrivet.foundation.subproblems`.

Each returns :class:`SymbolicSolutions`: the formulas for the roots and ``exact_if``, the sympy
condition under which they are exact (real) solutions -- not a least-squares flag.

Example
-------
>>> t = sp.Symbol("t", real=True)
>>> sp1(sp.Matrix([1, 0, 0]), sp.Matrix([0, 1, 0]), sp.Matrix([0, 0, 1])).thetas
[(pi/2,)]
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import sympy as sp

__all__ = ["SymbolicSolutions", "sp1", "sp2", "sp3", "sp4", "sp4_terms"]


@dataclass
class SymbolicSolutions:
    """Root formulas and the condition under which they are exact."""

    thetas: list[tuple[Any, ...]]
    exact_if: Any        # a sympy condition: the roots are real, exact solutions iff it holds


def _dot(a, b):
    return (a.T * b)[0]


def sp1(p, q, k) -> SymbolicSolutions:
    """theta with R(k, theta) p = q: theta = atan2(k . (p' x q'), p' . q') (p', q' the
    projections on the plane normal to k; seed 000's Eq. 9-10 print k . z' for the second
    argument, identically zero: an erratum)."""
    p, q, k = sp.Matrix(p), sp.Matrix(q), sp.Matrix(k)
    pp = p - k * _dot(k, p)
    qp = q - k * _dot(k, q)
    theta = sp.atan2(_dot(k, pp.cross(qp)), _dot(pp, qp))
    cond = sp.Eq(_dot(k, p), _dot(k, q)) & sp.Eq(_dot(pp, pp), _dot(qp, qp))
    return SymbolicSolutions([(theta,)], cond)


def sp2(p1, p2, k1, k2, root_sign=None) -> SymbolicSolutions:
    """(theta1, theta2) with R(k1, theta1) p1 = R(k2, theta2) p2 = z (Eq. 8; see
    :func:`drillrivet.foundation.subproblems.sp2`). ``root_sign`` (e.g. a symbol s = +-1) selects
    gamma = s sqrt(gamma^2) and one solution is returned; otherwise both roots are."""
    p1, p2, k1, k2 = (sp.Matrix(x) for x in (p1, p2, k1, k2))
    c = _dot(k1, k2)
    a1, a2 = _dot(k1, p1), _dot(k2, p2)
    alpha = (a1 - c * a2) / (1 - c**2)
    beta = (a2 - c * a1) / (1 - c**2)
    k12 = k1.cross(k2)
    gamma2 = sp.simplify((_dot(p2, p2) - alpha**2 - beta**2 - 2 * alpha * beta * c) / _dot(k12, k12))
    sols = []
    for sign in ((1, -1) if root_sign is None else (root_sign,)):
        z = alpha * k1 + beta * k2 + sign * sp.sqrt(gamma2) * k12
        th1 = sp1(p1, z, k1).thetas[0][0]
        th2 = sp1(p2, z, k2).thetas[0][0]
        sols.append((th1, th2))
    return SymbolicSolutions(sols, gamma2 >= 0)


def sp4_terms(h, p, k, d):
    """(a, b, c): h . R(k, theta) p = d is a sin(theta) + b cos(theta) = c (see
    :func:`drillrivet.foundation.subproblems.sp4`)."""
    h, p, k = sp.Matrix(h), sp.Matrix(p), sp.Matrix(k)
    kp = _dot(k, p)
    a = _dot(h, k.cross(p))
    b = _dot(h, p) - _dot(h, k) * kp
    c = d - _dot(h, k) * kp
    return a, b, c


def sp4(h, p, k, d, root_sign=None) -> SymbolicSolutions:
    """theta with h . R(k, theta) p = d: (sin, cos) = (c (a, b) + s xi (b, -a)) / (a^2 + b^2),
    xi = sqrt(a^2 + b^2 - c^2), s = +-1 (``root_sign`` picks one; both otherwise). Exact iff
    a^2 + b^2 >= c^2 (and a^2 + b^2 > 0)."""
    a, b, c = sp4_terms(h, p, k, d)
    xi = sp.sqrt(a**2 + b**2 - c**2)
    sols = [(sp.atan2(c * a + s * xi * b, c * b - s * xi * a),)
            for s in ((1, -1) if root_sign is None else (root_sign,))]
    return SymbolicSolutions(sols, sp.And(a**2 + b**2 - c**2 >= 0, a**2 + b**2 > 0))


def sp3(p1, p2, k, d, root_sign=None) -> SymbolicSolutions:
    """theta with |R(k, theta) p1 - p2| = d: subproblem 4 with h = p2, p = p1,
    d' = (|p1|^2 + |p2|^2 - d^2) / 2."""
    p1, p2 = sp.Matrix(p1), sp.Matrix(p2)
    return sp4(p2, p1, k, (_dot(p1, p1) + _dot(p2, p2) - d**2) / 2, root_sign)
