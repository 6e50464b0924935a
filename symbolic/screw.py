"""Twists, hat maps and exponentials (seed 000, Eq. 1), in sympy.

A twist is xi = (v, w): for a revolute joint w is the unit axis and v = -w x q for a point q on
the axis; for a prismatic joint w = 0 and v is the unit direction. ``exp_twist`` returns the
4x4 rigid transform exp(xi^ theta) of Eq. (1).

Example
-------
>>> import sympy as sp
>>> t = sp.Symbol("t")
>>> exp_twist(revolute_twist(sp.Matrix([1, 0, 0]), sp.Matrix([0, 0, 0])), t)[1:3, 1:3]
Matrix([
[cos(t), -sin(t)],
[sin(t),  cos(t)]])
"""

from __future__ import annotations

import sympy as sp


def hat(w: sp.Matrix) -> sp.Matrix:
    """3x3 skew matrix with hat(w) * x = w x x."""
    return sp.Matrix([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def rotation(w: sp.Matrix, theta) -> sp.Matrix:
    """Rodrigues: exp(hat(w) theta) = I + hat(w) sin(theta) + hat(w)^2 (1 - cos(theta)), |w| = 1."""
    W = hat(w)
    return sp.eye(3) + W * sp.sin(theta) + W * W * (1 - sp.cos(theta))


def revolute_twist(w: sp.Matrix, q: sp.Matrix) -> tuple[sp.Matrix, sp.Matrix]:
    """xi = (v, w) with v = -w x q."""
    return (-w.cross(q), w)


def prismatic_twist(v: sp.Matrix) -> tuple[sp.Matrix, sp.Matrix]:
    """xi = (v, 0)."""
    return (v, sp.zeros(3, 1))


def exp_twist(xi: tuple[sp.Matrix, sp.Matrix], theta) -> sp.Matrix:
    """exp(xi^ theta) as in Eq. (1) of seed 000 (which is correct as printed)."""
    v, w = xi
    g = sp.eye(4)
    if w == sp.zeros(3, 1):
        g[:3, 3] = v * theta
        return g
    R = rotation(w, theta)
    g[:3, :3] = R
    g[:3, 3] = (sp.eye(3) - R) * w.cross(v) + w * (w.T * v)[0] * theta
    return g


def transform_point(g: sp.Matrix, p: sp.Matrix) -> sp.Matrix:
    """g * (p, 1), first three rows."""
    return (g * sp.Matrix([p[0], p[1], p[2], 1]))[:3, 0]


def transform_vector(g: sp.Matrix, d: sp.Matrix) -> sp.Matrix:
    """g * (d, 0), first three rows."""
    return g[:3, :3] * d
