"""Paden–Kahan subproblems 1 and 2 for floats (numpy; foundation: imports only
:mod:`drillrivet.foundation.rotations`). The symbolic forms are :mod:`drillrivet.symbolic.subproblems`.

Each subproblem comes as a triad, after IK-Geo: a solver, a random-instance generator and an
error function; the tests drive all three.

* Subproblem 1: find theta with ``R(k, theta) p = q``.
* Subproblem 2: find (theta1, theta2) with ``R(k1, theta1) p1 = R(k2, theta2) p2``
  (the paper's Eq. 8 form ``e^{w_A th_A} u = z = e^{w_B th_B} v`` with k1 = w_A, p1 = u,
  k2 = w_B, p2 = v).
* Subproblem 3 (circle and sphere): find theta with ``|R(k, theta) p1 - p2| = d``.
* Subproblem 4 (circle and plane): find theta with ``h . R(k, theta) p = d``.

Every exact solution is returned; when none exists the least-squares one is returned with
``least_squares = True`` (never NaN): the flag always means "no exact solution, this is the
closest". SP1's least squares minimises |R p - q|; SP2's minimises the angle between R1 p1 and
R2 p2, which for the fixed norms of rotated vectors is the same as minimising |R1 p1 - R2 p2|.

Example
-------
>>> sol = sp1(np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), np.array([0, 0, 1.0]))
>>> round(float(sol.thetas[0][0]), 12), sol.least_squares
(1.570796326795, False)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drillrivet.foundation.rotations import rodrigues

__all__ = ["Solutions", "rot", "sp1", "sp1_error", "sp1_random", "sp2", "sp2_error", "sp2_random",
           "sp3", "sp3_error", "sp3_random", "sp4", "sp4_error", "sp4_random", "EXACT_TOL"]

#: relative tolerance for deciding that an instance has an exact solution
EXACT_TOL = 1e-9


@dataclass
class Solutions:
    """Solutions of a subproblem: a list of angle tuples and the least-squares flag."""

    thetas: list[tuple[float, ...]]
    least_squares: bool       # True: no exact solution exists, thetas minimise the error
    degenerate: bool = False  # infinitely many solutions (a zero projection or parallel axes)

    @property
    def is_ls(self) -> bool:
        """Former name of :attr:`least_squares`."""
        return self.least_squares


def rot(k, theta):
    """Rotation matrix about unit axis k (the one Rodrigues formula)."""
    return rodrigues(k, theta)


# ---------------------------------------------------------------- subproblem 1
def sp1(p, q, k) -> Solutions:
    """theta with R(k, theta) p = q: theta = atan2(k . (p' x q'), p' . q').

    p', q' are the projections of p, q on the plane normal to k. (Seed 000's Eq. 9-10 print
    the second argument as k . z', which is identically zero: an erratum.)
    """
    p, q, k = (np.asarray(x, float) for x in (p, q, k))
    pp = p - k * np.dot(k, p)
    qp = q - k * np.dot(k, q)
    npp, nqp = np.linalg.norm(pp), np.linalg.norm(qp)
    scale = max(np.linalg.norm(p), np.linalg.norm(q), 1.0)
    degenerate = npp < EXACT_TOL * scale or nqp < EXACT_TOL * scale
    theta = float(np.arctan2(np.dot(k, np.cross(pp, qp)), np.dot(pp, qp))) if not degenerate else 0.0
    is_ls = (abs(np.dot(k, p) - np.dot(k, q)) > EXACT_TOL * scale
             or abs(npp - nqp) > EXACT_TOL * scale)
    return Solutions([(theta,)], bool(is_ls), bool(degenerate))


def sp1_error(p, q, k, theta) -> float:
    """|R(k, theta) p - q|."""
    return float(np.linalg.norm(rot(k, theta) @ np.asarray(p, float) - np.asarray(q, float)))


def sp1_random(rng: np.random.Generator, exact: bool = True):
    """A random instance (p, q, k, theta_true); theta_true is None for an LS instance."""
    k = _unit(rng.normal(size=3))
    p = rng.normal(size=3)
    theta = rng.uniform(-np.pi, np.pi)
    if exact:
        return p, rot(k, theta) @ p, k, theta
    q = rng.normal(size=3)
    return p, q, k, None


# ---------------------------------------------------------------- subproblem 2
def sp2(p1, p2, k1, k2) -> Solutions:
    """(theta1, theta2) with R(k1, theta1) p1 = R(k2, theta2) p2 = z.

    z = alpha k1 + beta k2 + gamma (k1 x k2), with k1.z = k1.p1, k2.z = k2.p2, |z| = |p2|:
    alpha = (k1.p1 - c k2.p2) / (1 - c^2), beta = (k2.p2 - c k1.p1) / (1 - c^2), c = k1.k2,
    gamma^2 = (|p2|^2 - alpha^2 - beta^2 - 2 alpha beta c) / |k1 x k2|^2  (Eq. 8, with the
    roles of A and B as in the paper). Then theta_i from subproblem 1 on (p_i, z).
    """
    p1, p2, k1, k2 = (np.asarray(x, float) for x in (p1, p2, k1, k2))
    n1, n2 = np.linalg.norm(p1), np.linalg.norm(p2)
    if n1 == 0 or n2 == 0:
        return Solutions([(0.0, 0.0)], bool(abs(n1 - n2) > 0), True)
    u1, u2 = p1 / n1, p2 / n2
    c = float(np.dot(k1, k2))
    k12 = np.cross(k1, k2)
    s2 = float(np.dot(k12, k12))
    norm_ls = abs(n1 - n2) > EXACT_TOL * max(n1, n2)
    if s2 < EXACT_TOL**2:  # parallel axes: only theta1 -+ theta2 is determined; theta2 = 0
        th = sp1(u1, u2, k1)
        return Solutions([(th.thetas[0][0], 0.0)], bool(th.is_ls or norm_ls), True)
    a1, a2 = float(np.dot(k1, u1)), float(np.dot(k2, u2))
    alpha = (a1 - c * a2) / (1 - c * c)
    beta = (a2 - c * a1) / (1 - c * c)
    gamma2 = (1.0 - alpha**2 - beta**2 - 2 * alpha * beta * c) / s2
    if gamma2 > EXACT_TOL:
        gammas, is_ls = [np.sqrt(gamma2), -np.sqrt(gamma2)], False
    elif gamma2 >= -EXACT_TOL:
        gammas, is_ls = [0.0], False
    else:  # circles do not meet: closest points lie in the plane of k1 and k2
        return _sp2_ls(u1, u2, k1, k2)
    sols = []
    for g in gammas:
        z = alpha * k1 + beta * k2 + g * k12
        sols.append((sp1(u1, z, k1).thetas[0][0], sp1(u2, z, k2).thetas[0][0]))
    return Solutions(sols, bool(is_ls or norm_ls))


def _sp2_ls(u1, u2, k1, k2) -> Solutions:
    """Least squares when the two circles on the unit sphere do not meet.

    For x on circle 1, the nearest point of circle 2 is at angular distance
    |angle(k2, x) - phi2|, and angle(k2, x) is extremal at the two points of circle 1 in the
    plane of k1 and k2; so the optimum is one of the 4 pairs of in-plane points.
    """
    c = float(np.dot(k1, k2))
    w1, w2 = _unit(k2 - c * k1), _unit(k1 - c * k2)
    a1, a2 = float(np.dot(k1, u1)), float(np.dot(k2, u2))
    r1, r2 = np.sqrt(max(0.0, 1 - a1 * a1)), np.sqrt(max(0.0, 1 - a2 * a2))
    best = None
    for x in (a1 * k1 + r1 * w1, a1 * k1 - r1 * w1):
        for y in (a2 * k2 + r2 * w2, a2 * k2 - r2 * w2):
            err = float(np.linalg.norm(x - y))
            if best is None or err < best[0]:
                best = (err, x, y)
    _, x, y = best
    return Solutions([(sp1(u1, x, k1).thetas[0][0], sp1(u2, y, k2).thetas[0][0])], True)


def sp2_error(p1, p2, k1, k2, theta1, theta2) -> float:
    """|R(k1, theta1) p1 - R(k2, theta2) p2|."""
    return float(np.linalg.norm(rot(k1, theta1) @ np.asarray(p1, float)
                                - rot(k2, theta2) @ np.asarray(p2, float)))


def sp2_random(rng: np.random.Generator, exact: bool = True):
    """A random instance (p1, p2, k1, k2, (theta1, theta2) or None for an LS instance).

    LS instances are drawn until the two circles on the sphere do not meet (gamma^2 < 0).
    """
    while True:
        k1, k2 = _unit(rng.normal(size=3)), _unit(rng.normal(size=3))
        p1 = rng.normal(size=3)
        if exact:
            t1, t2 = rng.uniform(-np.pi, np.pi, size=2)
            p2 = rot(k2, t2).T @ rot(k1, t1) @ p1
            return p1, p2, k1, k2, (t1, t2)
        p2 = _unit(rng.normal(size=3)) * np.linalg.norm(p1)
        sol = sp2(p1, p2, k1, k2)
        if sol.is_ls and not sol.degenerate:
            return p1, p2, k1, k2, None


# ---------------------------------------------------------------- subproblem 4
def sp4(h, p, k, d) -> Solutions:
    """theta with h . R(k, theta) p = d (circle and plane; 0, 1 or 2 exact roots).

    With R p = (k.p) k + cos(theta) p' + sin(theta) (k x p), p' = p - (k.p) k, the equation is
    a sin(theta) + b cos(theta) = c with a = h . (k x p), b = h . p', c = d - (h.k)(k.p).
    For rho^2 = a^2 + b^2 >= c^2 the roots are (sin, cos) = (c (a, b) +- xi (b, -a)) / rho^2,
    xi = sqrt(rho^2 - c^2); otherwise the least-squares answer (a, b) sign(c) / rho, which
    minimises |h . R p - d| (flagged). Degenerate when rho = 0 (h . R p does not depend on theta).

    >>> sorted(round(t, 12) for (t,) in sp4([1, 0, 0], [1, 0, 0], [0, 0, 1], 0.0).thetas)
    [-1.570796326795, 1.570796326795]
    """
    h, p, k = (np.asarray(x, float) for x in (h, p, k))
    d = float(d)
    kxp = np.cross(k, p)
    kp = float(k @ p)
    a = float(h @ kxp)
    b = float(h @ p) - float(h @ k) * kp
    c = d - float(h @ k) * kp
    rho2 = a * a + b * b
    scale = max(float(np.linalg.norm(h)) * float(np.linalg.norm(p)), abs(d), 1e-300)
    if rho2 <= (EXACT_TOL * scale) ** 2:
        return Solutions([(0.0,)], bool(abs(c) > EXACT_TOL * scale), True)
    disc = rho2 - c * c
    if disc > EXACT_TOL * rho2:
        xi = np.sqrt(disc)
        return Solutions([(float(np.arctan2(c * a + xi * b, c * b - xi * a)),),
                          (float(np.arctan2(c * a - xi * b, c * b + xi * a)),)], False)
    if disc >= -EXACT_TOL * rho2:       # tangent: one (double) root
        return Solutions([(float(np.arctan2(c * a, c * b)),)], False)
    sgn = 1.0 if c > 0 else -1.0
    return Solutions([(float(np.arctan2(sgn * a, sgn * b)),)], True)


def sp4_error(h, p, k, d, theta) -> float:
    """|h . R(k, theta) p - d|."""
    return float(abs(np.asarray(h, float) @ rot(k, theta) @ np.asarray(p, float) - d))


def sp4_random(rng: np.random.Generator, exact: bool = True):
    """A random instance (h, p, k, d, theta_true); theta_true is None for an LS instance
    (|d| beyond the reach of h . R p)."""
    h, k = _unit(rng.normal(size=3)), _unit(rng.normal(size=3))
    p = rng.normal(size=3)
    if exact:
        theta = rng.uniform(-np.pi, np.pi)
        return h, p, k, float(h @ rot(k, theta) @ p), theta
    kp = float(k @ p)
    rho = float(np.hypot(h @ np.cross(k, p), h @ p - (h @ k) * kp))
    c = rho * (1.0 + rng.uniform(0.01, 1.0)) * rng.choice([-1.0, 1.0])
    return h, p, k, c + float(h @ k) * kp, None


# ---------------------------------------------------------------- subproblem 3
def sp3(p1, p2, k, d) -> Solutions:
    """theta with |R(k, theta) p1 - p2| = d (circle and sphere; 0, 1 or 2 exact roots).

    |R p1 - p2|^2 = |p1|^2 + |p2|^2 - 2 p2 . R p1, so it is subproblem 4 with h = p2, p = p1,
    d' = (|p1|^2 + |p2|^2 - d^2) / 2. Its least-squares answer (the extreme of p2 . R p1)
    minimises | |R p1 - p2| - d |.

    >>> sorted(round(t, 12) for (t,) in sp3([1, 0, 0], [0, 0, 0], [0, 0, 1], 1.0).thetas)
    [0.0]
    """
    p1, p2 = np.asarray(p1, float), np.asarray(p2, float)
    d = float(d)
    return sp4(p2, p1, k, 0.5 * (float(p1 @ p1) + float(p2 @ p2) - d * d))


def sp3_error(p1, p2, k, d, theta) -> float:
    """| |R(k, theta) p1 - p2| - d |."""
    return float(abs(np.linalg.norm(rot(k, theta) @ np.asarray(p1, float) - np.asarray(p2, float)) - d))


def sp3_random(rng: np.random.Generator, exact: bool = True):
    """A random instance (p1, p2, k, d, theta_true); theta_true is None for an LS instance
    (d outside the range of distances of the circle from p2)."""
    k = _unit(rng.normal(size=3))
    p1, p2 = rng.normal(size=3), rng.normal(size=3)
    if exact:
        theta = rng.uniform(-np.pi, np.pi)
        return p1, p2, k, float(np.linalg.norm(rot(k, theta) @ p1 - p2)), theta
    # the circle's distances from p2: |p1|^2 + |p2|^2 - 2 p2 . R p1 with p2 . R p1 = c + a cos t
    # + b sin t, so their extremes in closed form (c -+ hypot(a, b))
    c = (p2 @ k) * (k @ p1)
    a, b = p2 @ (p1 - (k @ p1) * k), p2 @ np.cross(k, p1)
    r, sq = math.hypot(a, b), p1 @ p1 + p2 @ p2
    lo, hi = math.sqrt(max(sq - 2 * (c + r), 0.0)), math.sqrt(sq - 2 * (c - r))
    d = hi * (1.0 + rng.uniform(0.05, 1.0)) if rng.random() < 0.5 or lo < 1e-3 else lo * rng.uniform(0.0, 0.9)
    return p1, p2, k, float(d), None


def _unit(v):
    return v / np.linalg.norm(v)
